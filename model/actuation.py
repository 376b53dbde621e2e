"""Bending and elongation of the DAS-PER under pressure (paper Sec. III-B/C): one design's
pressure sweep (`simulate`) and the model vectorized over designs (`sweep`), the public entry.

The physics is in model/balance.py (the balance on the cap), the solver in
model/equilibrium.py, what a state means in model/states.py; the inverse design is in
model/inverse.py, the shape picture in dasper/render.py, the benchmark-only solvers in
benchmarks/naive_actuation.py. Interfaces: mm, kPa gauge, deg.
"""

from __future__ import annotations

import math
from typing import Unpack

import numpy as np
from numpy.typing import ArrayLike, NDArray

from dasper.model.balance import (
    DEFAULT_LATTICE_LAW,
    LATTICE_LAWS,
    STRAND_MODELS,
    ActuationModel,
    LawOptions,
    ModelOptions,
)
from dasper.model.constants import (
    DEFAULT_RESIN,
    DEFAULT_SILICONE,
    PAPER_PRESSURES_KPA,
    Material,
    Silicone,
)
from dasper.model.equilibrium import check_pressures, solve_equilibrium
from dasper.model.geometry import Actuator
from dasper.model.states import (
    ActuationResult,
    ActuationState,
    reduced_law_cautions,
    shape_quantities,
    states_from,
    strains,
    validity,
)

# the forward model's records and law names are part of this entry's interface: callers
# script against `from dasper.model.actuation import simulate, sweep, ActuationModel,
# ActuationState`
#: the actuation models `simulate` runs (docs/model.md sec. 1 and 12)
MODELS = ("balance", "energy", "paper")

__all__ = [
    "DEFAULT_LATTICE_LAW",
    "LATTICE_LAWS",
    "MODELS",
    "PAPER_PRESSURES_KPA",
    "STRAND_MODELS",
    "ActuationModel",
    "ActuationResult",
    "ActuationState",
    "simulate",
    "sweep",
]


def simulate(
    actuator: Actuator | None = None,
    pressures_kPa: ArrayLike = PAPER_PRESSURES_KPA,
    silicone: Silicone | str = DEFAULT_SILICONE,
    resin: Material | str = DEFAULT_RESIN,
    stiffness_scale: tuple[float, float] = (1.0, 1.0),
    model: str = "balance",
    tensile_scale: float = 1.0,
    **laws: Unpack[LawOptions],
) -> ActuationResult:
    """Bend and elongation of one design at each pressure (default: DAS-PER A at 0..80 kPa).

    Parameters
    ----------
    actuator : Actuator        geometry and strand diameters (mm); default the paper's A
    pressures_kPa : (n,) float, kPa gauge, >= 0, any order
    silicone, resin : material table keys or objects
    stiffness_scale : (2,) float, a factor on each half lattice's force (model/fidelity.py)
    lattice_law : "reduced" (default, the nonlinear frame's embedded law) or "linear"
    strand_model : "full" (default), "inextensible" or "none" (see STRAND_MODELS)
    model : one of MODELS: "balance" (default: the balance on the cap, with `lattice_law` and
        `strand_model`), "energy" (the total potential minimised, model/energy.py; the laws'
        keywords do not apply) or "paper" (the paper's model: linear springs, no strand load)
    tensile_scale : float > 0, the strands' tensile modulus over the resin's (energy model)

    Returns
    -------
    ActuationResult whose `states` follow the order of `pressures_kPa`; every state carries
    its convergence flag, residual and its warnings (those that make it physically invalid
    and the cautions, `ActuationState.valid`).
    """
    act = actuator if actuator is not None else Actuator()
    p = check_pressures(pressures_kPa)
    if model not in MODELS:
        raise ValueError(f"model must be one of {list(MODELS)} (got {model!r})")
    if model == "energy":
        return _simulate_energy(act, p, silicone, resin, stiffness_scale, tensile_scale)
    if model == "paper":
        laws = {"lattice_law": "linear", "strand_model": "none"}
    m = ActuationModel.of(act, silicone=silicone, resin=resin, stiffness_scale=stiffness_scale,
                          **laws)
    sol = solve_equilibrium(m, p)
    states = states_from(m, p, sol)
    lat = act.lattice
    notes = tuple(dict.fromkeys(
        f"{s.pressure_kPa:g} kPa: {w}" for s in states for w in s.warnings
    )) + tuple(reduced_law_cautions(m))
    return ActuationResult(
        actuator=act,
        half_stiffness_N_per_m=(float(m.k1L_N / act.L_mm * 1e3), float(m.k2L_N / act.L_mm * 1e3)),
        states=tuple(states),
        layers=lat.layers,
        alpha_used_deg=lat.alpha_deg,
        warnings=notes,
        lattice_law=m.lattice_law,
        strand_model=m.strand_model,
        model=model,
    )


def _simulate_energy(act: Actuator, p: NDArray, silicone: Silicone | str,
                     resin: Material | str, stiffness_scale: tuple[float, float],
                     tensile_scale: float) -> ActuationResult:
    from dasper.model.energy import (
        EnergyModel,
        blocked_force_N,
        energy_states,
        outer_diameter_mm,
        solve_energy,
    )

    if not (isinstance(tensile_scale, (int, float)) and math.isfinite(tensile_scale)
            and tensile_scale > 0):
        raise ValueError(f"tensile_scale must be a number > 0 (got {tensile_scale!r})")
    m = ActuationModel.of(act, silicone=silicone, resin=resin, stiffness_scale=stiffness_scale,
                          lattice_law="linear", strand_model="none")
    em = EnergyModel.of(m, tensile_E_MPa=m.E_MPa * float(tensile_scale))
    sol = solve_energy(em, p)
    states = energy_states(em, p, sol)
    # the two tests of the strands' tensile modulus, predicted for this design
    blocked = blocked_force_N(em, p)
    order = np.argsort(p, kind="stable")
    force = np.empty(p.size)
    force[order] = np.where(blocked["converged"][:, 0], blocked["force_N"][:, 0], np.nan)
    lab_tests = {"tensile_scale": float(tensile_scale),
                 "blocked_force_N": [float(v) for v in force],
                 "outer_diameter_mm": [float(v) for v in outer_diameter_mm(em, sol)[:, 0]]}
    lat = act.lattice
    notes = tuple(dict.fromkeys(
        f"{s.pressure_kPa:g} kPa: {w}" for s in states for w in s.warnings))
    return ActuationResult(
        actuator=act,
        half_stiffness_N_per_m=(float(m.k1L_N / act.L_mm * 1e3), float(m.k2L_N / act.L_mm * 1e3)),
        states=tuple(states), layers=lat.layers, alpha_used_deg=lat.alpha_deg, warnings=notes,
        lattice_law="linear", strand_model="helix", model="energy", lab_tests=lab_tests)


def sweep(
    d1_mm: ArrayLike,
    d2_mm: ArrayLike,
    pressures_kPa: ArrayLike = PAPER_PRESSURES_KPA,
    actuator: Actuator | None = None,
    **options: Unpack[ModelOptions],
) -> dict[str, NDArray]:
    """The model vectorized over designs: every quantity as an array (n_pressures, *designs).

    d1_mm, d2_mm broadcast to the design shape; the rest of the geometry is `actuator`'s;
    `options`: silicone, resin, stiffness_scale, lattice_law, strand_model as in `simulate`.
    Keys: those of `solve_equilibrium`, of the shape (bend_angle_deg, bend_angle_signed_deg,
    bend_radius_mm (inf when straight), elongation_mm, tip_x_mm, tip_z_mm), the strains
    (side_stretch_1/2, max_strain, resin_strain), ``valid`` (no warning but a caution),
    ``pressure_kPa``.
    """
    p = check_pressures(pressures_kPa)
    m = ActuationModel.of(actuator, d1_mm, d2_mm, **options)
    sol = solve_equilibrium(m, p)
    out = dict(sol)
    out.update(shape_quantities(sol["stretch_centre"], sol["theta_per_mm"], m.L_mm))
    out.update(strains(m, sol["stretch_centre"], sol["theta_per_mm"], p))
    Pb = p.reshape((-1,) + (1,) * m.k1L_N.ndim)
    out["valid"] = validity(m, Pb, out)
    out["pressure_kPa"] = p
    return out

