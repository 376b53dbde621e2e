"""`dasper lattice` (build and export the printable quad-helix) and `dasper check` (printability
checks on any STL)."""

from __future__ import annotations

import json
from pathlib import Path

import click

from dasper.errors import (
    EXIT_CHECK_FAILED,
    InputError,
    reports_bad_input,
    user_parameters,
    writing,
)
from dasper.options import (
    OPTION_OF,
    diameter_options,
    lattice_geometry,
    lattice_options,
    output_option,
    tolerance_option,
)
from model.constants import DEFAULT_RESIN, RESINS


@click.command("lattice")
@diameter_options()
@lattice_options()
@tolerance_option(help="Chordal tolerance of the mesh, mm (default: Form 3 XY resolution).")
@click.option("--no-end-rings", is_flag=True, help="Leave out the end collars.")
@click.option("--material", type=click.Choice(sorted(RESINS)), default=DEFAULT_RESIN,
              show_default=True, help="Resin for the checks.")
@output_option(folder=False, help="Output file: .stl (binary, mm) or .3mf (millimetre, with "
               "metadata).")
@reports_bad_input(OPTION_OF)
def lattice(d1_mm: float, d2_mm: float, radius_mm: float, angle_deg: float,
            layers: int | None, length_mm: float | None, tolerance_mm: float,
            no_end_rings: bool, material: str, output: Path) -> int:
    """Build the printable quad-helix lattice, write it and print the printability checks."""
    from cad.checks import check_mesh, format_results, slit_check, worst_status
    from cad.exchange import export_lattice, load_mesh
    from cad.lattice import build_lattice, check_printable

    if output.suffix.lower() not in (".stl", ".3mf"):
        raise InputError(f"-o/--output must end in .stl or .3mf (got {output.name!r})")
    if not output.parent.is_dir():
        raise InputError(f"-o/--output: folder {output.parent} does not exist")
    geom = lattice_geometry(radius_mm, angle_deg, layers, length_mm, d1_mm, d2_mm)
    with_rings = not no_end_rings
    # before the build, so a lattice that cannot print is named by the option that made it
    with user_parameters({**OPTION_OF, "layers": "--layers" if layers else "--length-mm"}):
        check_printable(geom, with_rings)
    built = build_lattice(geom, tolerance_mm=tolerance_mm, end_rings=with_rings)
    with writing(output):
        path = export_lattice(output, built, resin=RESINS[material].name)
    click.echo(
        f"lattice: R {geom.radius_mm:g} mm, alpha {geom.alpha_deg:.4g} deg, n {geom.layers}, "
        f"L {geom.length_mm:.4g} mm, d1 {geom.d1_mm:g} mm, d2 {geom.d2_mm:g} mm, "
        f"genus {built.expected_genus}, {built.triangles} triangles, tolerance "
        f"{built.tolerance_mm:g} mm -> {path}"
    )
    # the checks read the written file back, as the printer software will
    with writing(path):
        mesh = load_mesh(path)
    results = [slit_check(geom), *check_mesh(mesh, material=material)]
    click.echo(format_results(results))
    return EXIT_CHECK_FAILED if worst_status(results) == "fail" else 0


@click.command("check")
@click.argument("file", type=click.Path(path_type=Path))
@click.option("--material", type=click.Choice(sorted(RESINS)), default=DEFAULT_RESIN,
              show_default=True, help="Resin the part is printed in.")
@click.option("--json", "as_json", is_flag=True, help="Print the results as JSON.")
@reports_bad_input({"mesh file": "FILE"})
def check(file: Path, material: str, as_json: bool) -> int:
    """Printability checks on FILE (STL, 3MF, OBJ, PLY in mm); exit 1 if any check fails."""
    from cad.checks import check_mesh, format_results, worst_status
    from cad.exchange import load_mesh

    with writing(file):  # MeshFileError (bad file, exit 2) passes; OSError is 74
        mesh = load_mesh(file)
    results = check_mesh(mesh, material=material)
    overall = worst_status(results)
    if as_json:
        click.echo(json.dumps({"file": str(file), "overall": overall,
                               "checks": [r.to_dict() for r in results]}, indent=2))
    else:
        click.echo(format_results(results))
    return EXIT_CHECK_FAILED if overall == "fail" else 0


COMMANDS = [lattice, check]
