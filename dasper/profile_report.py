"""A bending profile in the design's report: its pictures (written into the report's
folder) and its "Bending profile" markdown section.
"""

from __future__ import annotations

from collections.abc import Sequence
from pathlib import Path
from typing import Any

from dasper.profile_plots import plot_body_shapes, plot_centreline, plot_pressure_profile
from dasper.profile_solve import ProfileSolution


def write_pictures(solution: ProfileSolution, out: Path,
                   pressures_kPa: Sequence[float]) -> list[str]:
    """The profile's pictures into `out`; returns their file names."""
    if solution.fit is not None:
        name = "profile_pressure.png"
        plot_pressure_profile(solution.fit, solution.forward, out / name, pressures_kPa)
    else:
        name = "centreline.png"
        plot_centreline(solution.length_profile(), out / name, pressures_kPa)
    return [name]


def profile_pictures(design: Any, work: Path) -> list[str]:
    """The report's profile pictures: for zones also `actuation.png` as the graded body's
    shapes over pressure (the uniform `plot_shapes` would draw one arc)."""
    sol = design.profile
    pressures = design.spec.get("simulation", "pressures_kPa")
    names = write_pictures(sol, work, pressures)
    if sol.length is not None and design.actuation is not None:
        plot_body_shapes(sol.length, design.actuation.states, work / "actuation.png")
    return names


def profile_markdown(design: Any) -> list[str]:
    """The report's "Bending profile" section."""
    sol = design.profile
    pic = "centreline.png" if sol.length is not None else "profile_pressure.png"
    lines = ["## Bending profile", "", f"![profile]({pic})", ""]
    lines += sol.report_lines()
    if sol.length is not None:
        lines += ["", "The solved-design table above lists each zone's diameters; its "
                  "stiffness is that of each side's largest strands (what the collars and the "
                  "mold are sized for); the lattice is graded zone by zone as in this table."]
        graded = sol.graded()
        from dasper.cad.graded import transitions

        for t in transitions(graded):
            a, b = t["between"]
            lines.append(f"- transition {a} -> {b} at z {t['z_mm']:.4g} mm: over "
                         f"{t['length_mm']:.3g} mm of strand ({t['layers']:.2f} layer), "
                         f"steepest wall {t['slope']:.2f}, crossing tubes "
                         f"{t['joint_gap_mm']:.3g} mm apart in radius at its joint")
    return [*lines, ""]
