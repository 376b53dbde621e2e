"""`dasper lattice` (build and export the printable quad-helix) and `dasper check` (printability
checks on any STL)."""

from __future__ import annotations

import json
from pathlib import Path

import click

from dasper.errors import EXIT_CHECK_FAILED, InputError, reports_bad_input
from model.constants import DEFAULT_RESIN, DEFAULT_TOLERANCE_MM, PAPER, RESINS
from model.geometry import LatticeGeometry, lattice_for_length

_OPTION_OF = {
    "d1_mm": "--d1",
    "d2_mm": "--d2",
    "radius_mm": "--radius-mm",
    "Ris_mm": "--radius-mm",
    "alpha_deg": "--angle-deg",
    "layers": "--layers",
    "L_mm": "--length-mm",
    "tolerance_mm": "--tolerance-mm",
    "output": "-o",
}


def resolve_geometry(d1: float, d2: float, radius_mm: float, angle_deg: float,
                     layers: int | None, length_mm: float | None) -> LatticeGeometry:
    """The lattice the options describe: with --layers, n and alpha as given; otherwise the
    whole layers nearest the length, alpha adjusted to span it (model.geometry)."""
    if layers is not None and length_mm is not None:
        raise InputError("give --layers or --length-mm, not both")
    if layers is not None:
        return LatticeGeometry(radius_mm=radius_mm, alpha_deg=angle_deg, layers=layers,
                               d1_mm=d1, d2_mm=d2)
    return lattice_for_length(radius_mm, angle_deg,
                              PAPER.L_mm if length_mm is None else length_mm, d1, d2)


@click.command("lattice")
@click.option("--d1", "d1", type=float, default=PAPER.d1_mm, show_default=True,
              help="Strand diameter on side 1 (x > 0), mm.")
@click.option("--d2", "d2", type=float, default=PAPER.d2_mm, show_default=True,
              help="Strand diameter on side 2 (x < 0), mm.")
@click.option("--radius-mm", type=float, default=PAPER.Ris_mm, show_default=True,
              help="Lattice radius R (= Ris), mm.")
@click.option("--angle-deg", type=float, default=PAPER.alpha_deg, show_default=True,
              help="Strand angle to the horizontal, deg (adjusted to fit --length-mm).")
@click.option("--layers", type=int, default=None,
              help="Number of layer gaps n (uses --angle-deg as given).")
@click.option("--length-mm", type=float, default=None,
              help=f"Lattice length between end joints, mm [default: {PAPER.L_mm:g}].")
@click.option("--tolerance-mm", type=float, default=DEFAULT_TOLERANCE_MM, show_default=True,
              help="Chordal tolerance of the mesh, mm (default: Form 3 XY resolution).")
@click.option("--no-end-rings", is_flag=True, help="Leave out the end collars.")
@click.option("--material", type=click.Choice(sorted(RESINS)), default=DEFAULT_RESIN,
              show_default=True, help="Resin for the checks.")
@click.option("-o", "--output", type=click.Path(dir_okay=False, path_type=Path), required=True,
              help="Output file: .stl (binary, mm) or .3mf (millimetre, with metadata).")
@reports_bad_input(_OPTION_OF)
def lattice(d1: float, d2: float, radius_mm: float, angle_deg: float, layers: int | None,
            length_mm: float | None, tolerance_mm: float, no_end_rings: bool, material: str,
            output: Path) -> int:
    """Build the printable quad-helix lattice, write it and print the printability checks."""
    from cad.checks import check_mesh, format_results, slit_check, worst_status
    from cad.exchange import export_lattice, load_mesh
    from cad.lattice import build_lattice

    geom = resolve_geometry(d1, d2, radius_mm, angle_deg, layers, length_mm)
    built = build_lattice(geom, tolerance_mm=tolerance_mm, end_rings=not no_end_rings)
    path = export_lattice(output, built, resin=RESINS[material].name)
    click.echo(
        f"lattice: R {geom.radius_mm:g} mm, alpha {geom.alpha_deg:.4g} deg, n {geom.layers}, "
        f"L {geom.length_mm:.4g} mm, d1 {geom.d1_mm:g} mm, d2 {geom.d2_mm:g} mm, "
        f"genus {built.expected_genus}, {built.triangles} triangles, tolerance "
        f"{built.tolerance_mm:g} mm -> {path}"
    )
    # the checks read the written file back, as the printer software will
    results = [slit_check(geom), *check_mesh(load_mesh(path), material=material)]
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

    results = check_mesh(load_mesh(file), material=material)
    overall = worst_status(results)
    if as_json:
        click.echo(json.dumps({"file": str(file), "overall": overall,
                               "checks": [r.to_dict() for r in results]}, indent=2))
    else:
        click.echo(format_results(results))
    return EXIT_CHECK_FAILED if overall == "fail" else 0


COMMANDS = [lattice, check]
