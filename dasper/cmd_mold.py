"""`dasper mold`: the casting mold of an actuator as STL parts, one 3MF plate and a section PNG."""

from __future__ import annotations

import click

from dasper.errors import EXIT_CHECK_FAILED, reports_bad_input
from model.constants import DEFAULT_TOLERANCE_MM, PAPER
from model.geometry import Actuator

#: library parameter names -> the CLI option that sets them, for one-line error messages
OPTION_OF = {
    "Ris_mm": "--ris-mm",
    "tis_mm": "--tis-mm",
    "alpha_deg": "--angle-deg",
    "L_mm": "--length-mm",
    "ri_mm": "--ri-mm",
    "ro_mm": "--ro-mm",
    "cap_mm": "--cap-mm",
    "d1_mm": "--d1",
    "d2_mm": "--d2",
    "tolerance_mm": "--tolerance-mm",
    "layers": "--length-mm",
}


@click.command("mold")
@click.option("--d1", "d1_mm", type=float, default=PAPER.d1_mm, show_default=True,
              help="Strand diameter of side 1 (x > 0), mm.")
@click.option("--d2", "d2_mm", type=float, default=PAPER.d2_mm, show_default=True,
              help="Strand diameter of side 2 (x < 0), mm.")
@click.option("--ris-mm", type=float, default=PAPER.Ris_mm, show_default=True,
              help="Lattice radius Ris.")
@click.option("--tis-mm", type=float, default=PAPER.tis_mm, show_default=True,
              help="Lattice thickness tis.")
@click.option("--angle-deg", type=float, default=PAPER.alpha_deg, show_default=True,
              help="Strand angle (adjusted so whole layers span the length).")
@click.option("--length-mm", type=float, default=PAPER.L_mm, show_default=True,
              help="Body length L.")
@click.option("--ri-mm", type=float, default=PAPER.ri_mm, show_default=True,
              help="Air cavity radius ri (the center pin).")
@click.option("--ro-mm", type=float, default=PAPER.ro_mm, show_default=True,
              help="Outer radius ro.")
@click.option("--cap-mm", type=float, default=PAPER.cap_mm, show_default=True,
              help="Distal cap thickness.")
@click.option("--tolerance-mm", type=float, default=DEFAULT_TOLERANCE_MM, show_default=True,
              help="Chordal tolerance of the meshes.")
@click.option("-o", "--out", "out_dir", required=True, type=click.Path(file_okay=False),
              help="Output folder (created; files replaced).")
@reports_bad_input(OPTION_OF)
def mold(d1_mm: float, d2_mm: float, ris_mm: float, tis_mm: float, angle_deg: float,
         length_mm: float, ri_mm: float, ro_mm: float, cap_mm: float, tolerance_mm: float,
         out_dir: str) -> int:
    """Write the two mold halves and the center pin (STL), the build plate (3MF), a section
    picture (PNG) and mold.json with the silicone to mix. Exit 1 if a check fails."""
    from molds.mold import build_mold, check_mold, write_mold

    act = Actuator(Ris_mm=ris_mm, tis_mm=tis_mm, alpha_deg=angle_deg, L_mm=length_mm,
                   ri_mm=ri_mm, ro_mm=ro_mm, d1_mm=d1_mm, d2_mm=d2_mm, cap_mm=cap_mm)
    parts = build_mold(act, tolerance_mm)
    checks = check_mold(parts)
    info = write_mold(parts, out_dir, checks)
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
