"""The paper's pull test of a free lattice coupon, simulated on the nonlinear frame
(model/corotational.py): the coupon's boundary conditions and the force-stroke curve with the
strand strains and the contact check (model/contact.py) along the way.

Public API
----------
coupon_boundary(mesh, plate="clamped") -> Boundary; coupon_test(...) -> CouponCurve
    The paper's pull test: layer-0 joints clamped, layer-n joints on a rigid plate pulled
    along z (plate="clamped": no lateral motion, the paper's grips; "guided": free to slide
    in x, y), plate rotation held, every other node free (the radius may shrink).
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass, field, fields
from typing import Any

import numpy as np
from numpy.typing import NDArray

from dasper.model.constants import DEFAULT_RESIN, Material
from dasper.model.contact import contact_tracker
from dasper.model.corotational import Boundary, FrameModel, Path, no_values, solve_path
from dasper.model.frame import LatticeMesh, lattice_mesh
from dasper.model.geometry import layer_spacing_mm
from dasper.model.units import MM

#: plate conditions of the pulled end: "clamped" holds x and y (the paper's grips on a linear
#: stage), "guided" leaves the plate free to slide sideways; the plate never rotates.
COUPON_PLATES = ("clamped", "guided")


def coupon_boundary(mesh: LatticeMesh, plate: str = "clamped") -> Boundary:
    """The free coupon: layer-0 joints clamped, layer-n joints on a rigid plate pulled along z.

    lam is the plate's axial displacement in m, so a state's reaction is the pull in N.
    """
    if plate not in COUPON_PLATES:
        raise ValueError(f"plate must be one of {list(COUPON_PLATES)} (got {plate!r})")
    bottom = mesh.joints[0]
    top = mesh.joints[-1]
    fixed = [6 * bottom[:, None] + np.arange(6)]
    fixed.append(6 * top[:, None] + np.arange(3, 6))
    tied: tuple[NDArray, ...] = ()
    if plate == "clamped":
        fixed.append(6 * top[:, None] + np.arange(2))
    else:
        tied = (6 * top, 6 * top + 1)
    return Boundary(
        fixed=np.concatenate([f.ravel() for f in fixed]),
        prescribed=6 * top + 2,
        prescribed_per_unit=np.ones(len(top)),
        tied=tied,
    )


@dataclass(frozen=True)
class CouponCurve:
    """The simulated pull test of one lattice coupon.

    Attributes
    ----------
    stroke_mm : (k,) float          plate displacement at the reported states (0 first)
    force_N : (k,) float            pull force there
    tangent_N_per_m : (k,) float    d force / d stroke there
    converged : (k,) bool, residual : (k,) float
    small_strain_stiffness_N_per_m : float   tangent at zero stroke (the linear frame's)
    max_surface_strain : (k,) float largest strand fibre strain up to each reported state
                                    (over every accepted increment, not only the reported)
    max_axial_strain : (k,) float   the same for the strands' axial (membrane) strain
    contact_stroke_mm : float       first stroke where two strands touch (nan: none)
    contact_gap_mm : (k,) float     smallest surface gap between non-adjacent strands
    stroke_all_mm, surface_strain_all : (m,) float   stroke and largest fibre strain at every
                                    accepted increment (finer than the reported states)
    length_mm : float               lattice length n h
    elements : int
    path : Path
    """

    stroke_mm: NDArray
    force_N: NDArray
    tangent_N_per_m: NDArray
    converged: NDArray
    residual: NDArray
    small_strain_stiffness_N_per_m: float
    max_surface_strain: NDArray
    max_axial_strain: NDArray
    contact_stroke_mm: float
    contact_gap_mm: NDArray
    length_mm: float
    elements: int
    completed: bool
    message: str
    path: Path = field(repr=False)
    stroke_all_mm: NDArray = field(default_factory=no_values, repr=False)
    surface_strain_all: NDArray = field(default_factory=no_values, repr=False)

    def stroke_at_strain_mm(self, strain: float) -> float:
        """First stroke (interpolated between increments) where the largest fibre strain
        reaches `strain`; nan if it never does along the path."""
        s, e = self.stroke_all_mm, self.surface_strain_all
        above = np.flatnonzero(e >= strain)
        if not len(above):
            return math.nan
        i = int(above[0])
        if i == 0:
            return float(s[0])
        return float(s[i - 1] + (s[i] - s[i - 1]) * (strain - e[i - 1]) / (e[i] - e[i - 1]))

    def to_json(self) -> dict[str, Any]:
        """Every field but the solver's `path` as JSON values: arrays as lists, nan and inf
        as None (JSON has no such numbers; `contact_stroke_mm` None: the strands never
        touch)."""

        def plain(value: Any) -> Any:
            if isinstance(value, np.ndarray):
                return [plain(v) for v in value.tolist()]
            if isinstance(value, np.generic):
                value = value.item()
            if isinstance(value, float) and not math.isfinite(value):
                return None
            return value

        return {f.name: plain(getattr(self, f.name)) for f in fields(self) if f.name != "path"}


#: largest increment of a coupon pull, as a fraction of the lattice length. The elastic path
#: does not depend on it; its cost does: on the Table II coupons 0.1 took 19 increments and 67
#: Newton iterations to 30 mm, 0.3 takes 10 and 37, with no cut-back on the Table II, DAS-PER A
#: or a 5-layer coupon (stretch 3.9); the cut-back catches a lattice that needs smaller ones.
COUPON_MAX_INCREMENT = 0.3

#: elements per quarter-turn segment for the nonlinear coupon; docs/speed-accuracy.md
#: (benchmarks/bench_corotational.py) measures the force at 30 mm against finer meshes.
DEFAULT_COUPON_ELEMENTS = 8


def coupon_test(
    d1_mm: float,
    d2_mm: float,
    radius_mm: float,
    alpha_deg: float,
    layers: int,
    stroke_mm: float = 30.0,
    step_mm: float = 5.0,
    material: Material | str = DEFAULT_RESIN,
    elements_per_segment: int = DEFAULT_COUPON_ELEMENTS,
    plate: str = "clamped",
    max_increment_mm: float | None = None,
    raise_on_failure: bool = True,
    progress: Callable[[float, float], None] | None = None,
) -> CouponCurve:
    """Pull a lattice coupon to `stroke_mm` in `step_mm` increments (the paper's protocol).

    Returns the force at every step, the tangent there, the strand strains and the contact
    check along the way; see CouponCurve. Raises NonlinearFrameError if the path cannot be
    followed (raise_on_failure=False returns the partial curve, completed=False).
    """
    for name, v in (("d1_mm", d1_mm), ("d2_mm", d2_mm), ("radius_mm", radius_mm),
                    ("stroke_mm", stroke_mm), ("step_mm", step_mm)):
        if not (isinstance(v, int | float) and math.isfinite(v) and v > 0):
            raise ValueError(f"{name} must be a finite number > 0 (got {v!r})")
    if not radius_mm > max(d1_mm, d2_mm) / 2:
        raise ValueError(f"radius_mm must exceed d/2 = {max(d1_mm, d2_mm) / 2:g} "
                         f"(got {radius_mm:g})")
    if not 0.0 < alpha_deg < 90.0:
        raise ValueError(f"alpha_deg must be in (0, 90) (got {alpha_deg:g})")
    if isinstance(layers, bool) or int(layers) != layers or layers < 1:
        raise ValueError(f"layers must be a whole number >= 1 (got {layers!r})")
    if isinstance(elements_per_segment, bool) or int(elements_per_segment) != \
            elements_per_segment or elements_per_segment < 2:
        raise ValueError(
            f"elements_per_segment must be a whole number >= 2 (got {elements_per_segment!r})")
    if step_mm > stroke_mm:
        raise ValueError(f"step_mm must not exceed stroke_mm (got {step_mm:g} > {stroke_mm:g})")
    mesh = lattice_mesh(d1_mm, d2_mm, radius_mm, alpha_deg, int(layers),
                        int(elements_per_segment))
    model = FrameModel.from_mesh(mesh, material)
    bc = coupon_boundary(mesh, plate)
    n_steps = math.floor(stroke_mm / step_mm + 1e-9)
    targets_mm = [step_mm * (i + 1) for i in range(n_steps)]
    if stroke_mm - targets_mm[-1] > 1e-9 * stroke_mm:
        targets_mm.append(stroke_mm)
    length_mm = layers * layer_spacing_mm(radius_mm, alpha_deg)
    # increments of at most COUPON_MAX_INCREMENT of the lattice length (or the step); the
    # first is 2 % of it and grows by doubling while Newton finds it easy
    dmax_mm = max_increment_mm or min(step_mm, COUPON_MAX_INCREMENT * length_mm)
    path = solve_path(
        model, bc, [t * MM for t in targets_mm], first_increment=min(dmax_mm, 0.02 * length_mm)
        * MM, max_increment=dmax_mm * MM, raise_on_failure=raise_on_failure,
        progress=progress,
    )
    contact = contact_tracker(mesh, model)
    gaps = [contact(s.positions_m) for s in path.all]
    strokes_all = np.array([s.lam for s in path.all]) / MM
    gap_all = np.array(gaps)
    surf_all = np.array([np.max(s.surface_strain) for s in path.all])
    ax_all = np.array([np.max(np.abs(s.axial_strain)) for s in path.all])
    touching = np.flatnonzero(gap_all < 0)
    contact_stroke = math.nan
    if len(touching):
        i = touching[0]
        # linear interpolation of the gap between the last apart and the first touching state
        g0, g1 = gap_all[i - 1], gap_all[i]
        s0, s1 = strokes_all[i - 1], strokes_all[i]
        contact_stroke = float(s0 + (s1 - s0) * g0 / (g0 - g1))
    st = path.states
    idx = [int(np.searchsorted(strokes_all, s.lam / MM - 1e-12)) for s in st]
    return CouponCurve(
        stroke_mm=np.array([s.lam for s in st]) / MM,
        force_N=np.array([s.reaction for s in st]),
        tangent_N_per_m=np.array([s.tangent for s in st]),
        converged=np.array([s.converged for s in st]),
        residual=np.array([s.residual for s in st]),
        small_strain_stiffness_N_per_m=float(st[0].tangent),
        max_surface_strain=np.array([surf_all[: i + 1].max() for i in idx]),
        max_axial_strain=np.array([ax_all[: i + 1].max() for i in idx]),
        contact_stroke_mm=contact_stroke,
        contact_gap_mm=np.array([gap_all[: i + 1].min() for i in idx]),
        length_mm=float(length_mm),
        elements=len(mesh.elements),
        completed=path.completed,
        message=path.message,
        path=path,
        stroke_all_mm=strokes_all,
        surface_strain_all=surf_all,
    )
