"""`dasper mold`: the casting mold of an actuator as STL parts, one 3MF plate and a section PNG."""

from __future__ import annotations

from pathlib import Path

import click

from dasper.cli.exits import reports_bad_input
from dasper.cli.options import (
    OPTION_OF,
    Quantity,
    body_options,
    diameter_options,
    lattice_options,
    output_option,
    renamed,
    tolerance_option,
)
from dasper.errors import EXIT_CHECK_FAILED, user_parameters, writing
from dasper.model.constants import PAPER
from dasper.model.geometry import Actuator

#: in mold the layer count follows from the length
_OPTION_OF = {**OPTION_OF, "layers": "--length-mm"}


@click.command("mold")
@diameter_options()
@lattice_options(layers=False)
@body_options
@click.option("--cap-mm", "cap_mm", type=Quantity("length_mm"), default=PAPER.cap_mm,
              show_default=True, help="Distal cap thickness, mm.")
@tolerance_option()
@output_option(folder=True, required=False,
               help="Output folder (created; files replaced).  [required]")
@renamed("--ris-mm", "--radius-mm", "radius_mm", type=Quantity("radius_mm"))
@renamed("--out", "-o/--output", "output", type=click.Path(file_okay=False, path_type=Path))
@reports_bad_input(_OPTION_OF)
def mold(d1_mm: float, d2_mm: float, radius_mm: float, angle_deg: float,
         length_mm: float | None, tis_mm: float, ri_mm: float, ro_mm: float, cap_mm: float,
         tolerance_mm: float, output: Path | None) -> int:
    """Write the two mold halves and the center pin (STL), the build plate (3MF), a section
    picture (PNG) and mold.json with the silicone to mix. Exit 1 if a check fails."""
    from dasper.molds.checks import check_mold
    from dasper.molds.files import write_mold
    from dasper.molds.mold import build_mold

    if output is None:
        raise click.UsageError("Missing option '-o' / '--output'.")
    with user_parameters(_OPTION_OF):
        act = Actuator(Ris_mm=radius_mm, tis_mm=tis_mm, alpha_deg=angle_deg,
                       L_mm=PAPER.L_mm if length_mm is None else length_mm, ri_mm=ri_mm,
                       ro_mm=ro_mm, d1_mm=d1_mm, d2_mm=d2_mm, cap_mm=cap_mm)
        act.lattice  # noqa: B018 - the layer count from the length is validated here
        parts = build_mold(act, tolerance_mm)
    checks = check_mold(parts)
    with writing(output):
        info = write_mold(parts, str(output), checks)
    for name, path in info["paths"].items():
        click.echo(f"{name:12s} {path}")
    click.echo(info["plate_message"] if info["plate_fits"]
               else f"3MF not written: {info['plate_message']}")
    click.echo(f"silicone {parts.silicone_volume_mm3 / 1000:.2f} cm3 ({parts.silicone}, "
               f"{parts.density_g_per_cm3:g} g/cm3): mix {parts.part_a_g:.1f} g part A + "
               f"{parts.part_b_g:.1f} g part B ({parts.pour_margin:.0%} pour margin included)")
    e = parts.concentricity_mm
    click.echo(f"pin concentric within {e['pin_at_tip']:.2f} mm at its tip, "
               f"{e['pin_at_floor']:.2f} mm at the floor (worst case); lattice within "
               f"{e['lattice']:.2f} mm")
    failed = [c for c in checks if not c.passed]
    for c in failed:
        click.echo(f"check failed: {c.name}: {c.value:.4g} {c.unit} (limit {c.limit:.4g}); "
                   f"{c.detail}", err=True)
    click.echo(f"checks: {len(checks) - len(failed)}/{len(checks)} passed")
    return EXIT_CHECK_FAILED if failed else 0


COMMANDS = [mold]
