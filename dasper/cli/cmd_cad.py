"""`dasper lattice` (build and export the printable quad-helix) and `dasper check` (printability
checks on any STL, or on each part of a 3MF build plate, with the advice for printing it)."""

from __future__ import annotations

import json
from pathlib import Path

import click

from dasper.cli.exits import reports_bad_input
from dasper.cli.options import (
    OPTION_OF,
    diameter_options,
    lattice_geometry,
    lattice_options,
    output_option,
    renamed,
    tolerance_option,
)
from dasper.errors import (
    EXIT_CHECK_FAILED,
    InputError,
    user_parameters,
    writing,
)
from dasper.model.constants import DEFAULT_RESIN, PRINT_RESINS, RESINS, print_resin_key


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
    from dasper.cad.checks import check_mesh, format_results, slit_check, worst_status
    from dasper.cad.exchange import export_lattice, load_mesh
    from dasper.cad.lattice import build_lattice, check_printable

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
@click.option("--resin", type=click.Choice(sorted(PRINT_RESINS)), default=None,
              help="Resin the part is printed in, whose rules the checks apply (cups; flat on "
              "the platform or on supports). Default: for each part of a 3MF plate the resin "
              f"the plate names, else {DEFAULT_RESIN}.")
@click.option("--json", "as_json", is_flag=True, help="Print the results as JSON.")
@renamed("--material", "--resin", "resin", type=click.Choice(sorted(PRINT_RESINS)))
@reports_bad_input({"mesh file": "FILE"})
def check(file: Path, resin: str | None, as_json: bool) -> int:
    """Printability checks on FILE (STL, 3MF, OBJ, PLY in mm) as it stands (z up: the print
    orientation), and how to print it; a 3MF build plate part by part, each against its
    resin's rules. Exit 1 if any check fails."""
    from dasper.cad.checks import check_mesh, format_results, print_advice, worst_status
    from dasper.cad.exchange import read_plate, read_surface

    with writing(file):  # MeshFileError (bad file, exit 2) passes; OSError is 74
        if file.suffix.lower() == ".3mf":
            parts = [(p.name, p.resin, p.mesh) for p in read_plate(file)]
        else:
            parts = [(file.stem, None, read_surface(file))]
    checked = []
    for name, named, mesh in parts:
        key = resin or print_resin_key(named) or DEFAULT_RESIN
        source = ("--resin" if resin else "the plate's base material" if print_resin_key(named)
                  else "none named: the default; --resin sets it")
        results = check_mesh(mesh, material=key)
        checked.append((name, key, source, results, print_advice(name, results, key)))
    overall = worst_status(r for *_, results, _ in checked for r in results)
    if as_json:
        click.echo(json.dumps({
            "file": str(file), "overall": overall,
            "checks": [{"part": name, **r.to_dict()} for name, _, _, results, _ in checked
                       for r in results],
            "parts": [{"name": name, "resin_rules": key, "resin_from": source,
                       "overall": worst_status(results), **advice.to_dict()}
                      for name, key, source, results, advice in checked]}, indent=2))
        return EXIT_CHECK_FAILED if overall == "fail" else 0
    for i, (name, key, source, results, advice) in enumerate(checked):
        click.echo(f"{chr(10) if i else ''}part {name}: {PRINT_RESINS[key].name} ({key} "
                   f"rules; resin from {source})")
        click.echo(format_results(results, overall=False))
        click.echo("how to print it:")
        click.echo("\n".join(f"- {line}" for line in advice.lines))
        if len(checked) > 1:
            click.echo(f"part {name}: {worst_status(results).value}")
    click.echo(f"overall: {overall.value}" + (f" ({len(checked)} parts)" if len(checked) > 1
                                               else ""))
    return EXIT_CHECK_FAILED if overall == "fail" else 0


COMMANDS = [lattice, check]
