"""Sweep the design space and report every check that fails on a design the builders accept
(issue 11: no false failures). Run by hand; the suite keeps a few-example property test
(tests/test_molds.py::test_no_check_fails_on_an_accepted_design).

    python -m benchmarks.sweep_checks                 # 24 designs, default tolerance
    python -m benchmarks.sweep_checks --designs 60 --tolerance-mm 0.05

Designs are drawn (seeded) over d1, d2 in 0.6..2.0 mm, Ris 6.5..8.5 mm, alpha 12..30 deg,
L 30..80 mm, with DAS-PER A's ri, ro, cap; one the lattice or the mold refuses (ValueError,
naming its parameter) is counted as refused, not checked. For each accepted design the
lattice is read back from its STL and checked (check_mesh), the mold built and checked
(check_mold). A check that fails there is a false failure unless the row's detail shows a
real defect: the script prints each, and exits 1 if there is any. The worst-case cover rows
are the one gate on the tolerance stack (mold_layout refuses only a nominal cover below the
minimum), so their failures are real ones: the script recomputes them from the layout, lists
them apart, and does not count them as false.
"""

from __future__ import annotations

import argparse
import tempfile
import time
from pathlib import Path

import numpy as np

from dasper.cad.checks import FAIL, check_mesh
from dasper.cad.exchange import export_lattice, load_mesh
from dasper.cad.lattice import build_lattice
from dasper.model.constants import DEFAULT_TOLERANCE_MM, MIN_SILICONE_COVER_MM
from dasper.model.geometry import Actuator
from dasper.molds.checks import check_mold
from dasper.molds.mold import build_mold

GENUINE = ("worst-case cover inside (pin tilt + lattice seat)",
           "worst-case cover outside (lattice seat + parting step)")


def _worst_cover_mm(parts, name: str) -> float:
    """The worst-case cover recomputed from the layout (not from the check)."""
    lay, e = parts.layout, parts.concentricity_mm
    if name == GENUINE[0]:
        return (lay.ring_in - lay.ri) - e["pin_at_tip"] - e["lattice"]
    return (lay.ro - lay.ring_out) - e["lattice"] - e["parting_step"]

RANGES = {"d1_mm": (0.6, 2.0), "d2_mm": (0.6, 2.0), "Ris_mm": (6.5, 8.5),
          "alpha_deg": (12.0, 30.0), "L_mm": (30.0, 80.0)}


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__)
    ap.add_argument("--designs", type=int, default=24)
    ap.add_argument("--tolerance-mm", type=float, default=DEFAULT_TOLERANCE_MM)
    ap.add_argument("--seed", type=int, default=11)
    args = ap.parse_args()
    rng = np.random.default_rng(args.seed)
    # the paper's four failing reproductions first, then random draws
    designs = [{"d1_mm": d, "d2_mm": d} for d in (0.8, 1.0, 1.2, 1.4)]
    while len(designs) < args.designs:
        designs.append({k: float(rng.uniform(*r)) for k, r in RANGES.items()})
    checked = refused = 0
    false, genuine = [], []
    t0 = time.perf_counter()
    with tempfile.TemporaryDirectory() as tmp:
        for i, kw in enumerate(designs):
            try:
                act = Actuator(**kw)
                lat = build_lattice(act.lattice, args.tolerance_mm, actuator=act)
                parts = build_mold(act, args.tolerance_mm, lattice=lat)
            except ValueError as exc:
                refused += 1
                print(f"{i:3d} refused {kw}: {str(exc)[:80]}")
                continue
            mesh = load_mesh(export_lattice(Path(tmp) / f"{i}.stl", lat))
            rows = [*check_mesh(mesh), *check_mold(parts)]
            bad = [r for r in rows if r.status is FAIL]
            checked += 1
            label = ", ".join(f"{k} {v:.3g}" for k, v in kw.items())
            print(f"{i:3d} {label}: {len(rows)} checks, {len(bad)} fail")
            for r in bad:
                real = (r.name in GENUINE
                        and _worst_cover_mm(parts, r.name) < MIN_SILICONE_COVER_MM.value)
                (genuine if real else false).append((label, r))
                print(f"      {'real' if real else 'FALSE'} FAIL {r.name}: {r.value!r} vs "
                      f"{r.limit!r} {r.unit} {r.axis} {r.detail}")
    print(f"{checked} designs checked, {refused} refused; {len(false)} false failures, "
          f"{len(genuine)} real (worst-case cover); tolerance {args.tolerance_mm:g} mm, "
          f"{time.perf_counter() - t0:.0f} s")
    return 1 if false else 0


if __name__ == "__main__":
    raise SystemExit(main())
