"""Blind predictions of the energy model (model/energy.py), for a lab to falsify: the tables of
docs/predictions.md.

    python -m benchmarks.predictions [--out docs/predictions.md] [--check]

The resin's modulus is the default resin's built-in calibration (the closed form fitted to
the paper's two coupons, what `dasper simulate --model energy` uses by default), and its
leave-one-out band moves it down and up; the strands' tensile modulus is taken equal to the
flexural one (no tensile sample yet), and at three times it, to show how much that unmeasured
number matters.
Everything else is the defaults. `--check` recomputes and fails if the file differs.
"""

from __future__ import annotations

import argparse
import dataclasses
import sys
from pathlib import Path

import numpy as np

from dasper.model.actuation import simulate
from dasper.model.balance import ActuationModel
from dasper.model.constants import DEFAULT_RESIN, RESINS
from dasper.model.energy import EnergyModel, blocked_force_N, outer_diameter_mm, solve_energy
from dasper.model.geometry import Actuator

ROOT = Path(__file__).resolve().parents[1]
PRESSURES_KPA = (20.0, 40.0, 60.0, 80.0)
TENSILE_SCALES = (1.0, 3.0)


def calibrated_modulus() -> tuple[float, float]:
    """(E_eff MPa, band) of the default resin's built-in calibration (the closed form's fit to
    the paper's coupons), the modulus `dasper simulate` uses by default."""
    from dasper.calibration_use import builtin_calibration

    cal = builtin_calibration(DEFAULT_RESIN, "linear")
    assert cal is not None and cal.resin_scale is not None and cal.resin_band is not None
    assert cal.E_nominal_Pa is not None
    return cal.E_nominal_Pa * cal.resin_scale * 1e-6, cal.resin_band


def _energy(act: Actuator, E_MPa: float, tensile_scale: float) -> EnergyModel:
    resin = dataclasses.replace(RESINS[DEFAULT_RESIN], E_Pa=E_MPa * 1e6)
    base = ActuationModel.of(act, resin=resin, lattice_law="linear", strand_model="none")
    return EnergyModel.of(base, tensile_E_MPa=E_MPa * tensile_scale)


def _fmt(v: float, digits: int = 1) -> str:
    return "lost" if not np.isfinite(v) else f"{v:.{digits}f}"


def tables(E_MPa: float, band: float) -> str:
    moduli = (E_MPa * (1 - band), E_MPa, E_MPa * (1 + band))
    lines = [
        "## 1. Blocked force of a straight, symmetric DAS-PER (d1 = d2 = 1.5 mm)",
        "",
        "Held at its length (both ends fixed, a scale under the cap), pressurised. Force in N;",
        "first principles for inextensible strands give p pi R_in^2 (1 - 2 tan^2 alpha) where",
        "the ring is free (R_in the lattice layer's inner face).",
        "",
        "| p kPa | " + " | ".join(
            f"E_t = {t:g} E: {E:.1f} MPa" for t in TENSILE_SCALES for E in moduli) + " |",
        "|---|" + "---|" * (len(TENSILE_SCALES) * len(moduli)),
    ]
    sym = Actuator(d1_mm=1.5, d2_mm=1.5)
    cols = []
    for t in TENSILE_SCALES:
        for E in moduli:
            cols.append(blocked_force_N(_energy(sym, E, t), PRESSURES_KPA)["force_N"][:, 0])
    for j, p in enumerate(PRESSURES_KPA):
        lines.append(f"| {p:g} | " + " | ".join(_fmt(c[j], 2) for c in cols) + " |")
    lines += [
        "",
        "## 2. Its outer diameter against pressure, free (mm, at rest 20.0)",
        "",
        "| p kPa | " + " | ".join(
            f"E_t = {t:g} E: {E:.1f} MPa" for t in TENSILE_SCALES for E in moduli) + " |",
        "|---|" + "---|" * (len(TENSILE_SCALES) * len(moduli)),
    ]
    cols = []
    for t in TENSILE_SCALES:
        for E in moduli:
            em = _energy(sym, E, t)
            cols.append(outer_diameter_mm(em, solve_energy(em, np.array(PRESSURES_KPA)))[:, 0])
    for j, p in enumerate(PRESSURES_KPA):
        lines.append(f"| {p:g} | " + " | ".join(_fmt(c[j], 2) for c in cols) + " |")
    lines += [
        "",
        "## 3. DAS-PER A and B: bend angle (deg), tip sideways and up (mm)",
        "",
        "Band: the calibrated modulus moved by its band, tensile modulus = flexural. "
        "\"lost\": no equilibrium there (the model's minimum is lost below that pressure).",
        "",
        "| design | p kPa | bend deg | tip sideways mm | tip up mm | sideways / up |",
        "|---|---|---|---|---|---|",
    ]
    for name, d1 in (("A", 1.5), ("B", 1.0)):
        act = Actuator(d1_mm=d1, d2_mm=2.0)
        runs = [simulate(act, PRESSURES_KPA, resin=dataclasses.replace(
            RESINS[DEFAULT_RESIN], E_Pa=E * 1e6), model="energy") for E in moduli]
        for j, p in enumerate(PRESSURES_KPA):
            mid = runs[1].states[j]

            def rng(key: str, j: int = j, runs: list = runs, act: Actuator = act) -> str:
                vals = []
                for r in runs:
                    s = r.states[j]
                    v = {"bend": s.bend_angle_deg, "x": s.tip_mm[0],
                         "up": s.tip_mm[1] - act.L_mm}[key]
                    vals.append(v)
                lo, hi = min(vals), max(vals)
                return f"{_fmt(vals[1])} ({_fmt(lo)}..{_fmt(hi)})"

            ratio = mid.tip_mm[0] / (mid.tip_mm[1] - act.L_mm) if mid.converged else float("nan")
            lines.append(f"| {name} | {p:g} | {rng('bend')} | {rng('x')} | {rng('up')} | "
                         f"{_fmt(ratio, 2)} |")
    return "\n".join(lines) + "\n"


HEAD = """# Blind predictions

What the energy model (`dasper simulate --model energy`; [model.md](model.md) sec. 12)
predicts for tests nobody has run yet, written down before anyone measures, so that a lab can
falsify it.
Every number below is produced by `python -m benchmarks.predictions`; the tests check that the
file matches what the command prints.

The resin's modulus is the default resin's built-in calibration, fitted to the paper's two
coupons (E_eff {E:.2f} MPa, band +-{band:.1%}); the strands' tensile modulus E_t has not been
measured, so the tables give it equal to the flexural E and at three times it. How to run each test:
[calibration.md](calibration.md).

"""


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--out", default=str(ROOT / "docs" / "predictions.md"))
    ap.add_argument("--check", action="store_true")
    args = ap.parse_args(argv)
    E, band = calibrated_modulus()
    text = HEAD.format(E=E, band=band) + tables(E, band)
    out = Path(args.out)
    if args.check:
        if not out.exists() or out.read_text() != text:
            print(f"{out} differs from what `python -m benchmarks.predictions` prints",
                  file=sys.stderr)
            return 1
        return 0
    out.write_text(text)
    print(f"wrote {out}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
