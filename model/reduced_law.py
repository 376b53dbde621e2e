"""The reduced force-stretch law of a half lattice for the design loop: a small table of the
nonlinear frame's dimensionless force F R^2 / (E I) over stretch, strand angle and strand fill,
for the embedded half lattice (joints held on the cylinder, stretch imposed) and the free coupon.

`python -m dasper.model.reduced_law --regenerate` rebuilds the table (model/data/reduced_law.json)
from
model/corotational.py; `--validate` checks it against fresh frame solves off its grid and
`--chart FILE.png` draws that error. docs/model.md (sec. 7) states the law and its limits.
"""

from __future__ import annotations

import json
import math
import sys
import time
from collections.abc import Callable
from dataclasses import dataclass, field
from functools import lru_cache
from pathlib import Path
from typing import TypedDict

import numpy as np
from numpy.typing import ArrayLike, NDArray

from dasper.model.constants import DEFAULT_RESIN
from dasper.model.geometry import layer_spacing_mm
from dasper.model.units import MM

DATA_PATH = Path(__file__).with_name("data") / "reduced_law.json"

#: stretch nodes of the table: the issue's 0.8..2.2 in steps of 0.05
STRETCH_NODES = tuple(round(0.8 + 0.05 * i, 2) for i in range(29))
#: strand angles (deg) of the table
ALPHA_NODES = (8.0, 11.0, 14.0, 17.0, 20.0, 25.0, 30.0)
#: strand fill u = d / ((pi/2) R sin(alpha)): a strand's height d / cos(alpha) over the layer
#: spacing h; 1 is where the strands of adjacent layers touch. The printable strands of the
#: design space lie in 0.07..0.95.
FILL_NODES = (0.06, 0.1, 0.16, 0.25, 0.36, 0.5, 0.66, 0.82, 0.97)
#: the free coupon's table is for the paper's coupons' layer count
COUPON_LAYERS = 10
#: frame mesh of the generation: elements per segment (docs/speed-accuracy.md measures it)
ELEMENTS_PER_SEGMENT = 8
#: layer gaps of the embedded model; the force is read in the middle gap, away from the ends
EMBEDDED_LAYERS = 4
BOUNDARY_CASES = ("embedded", "coupon")
REGENERATE = "python -m dasper.model.reduced_law --regenerate"


def fill_scale_mm(R_mm: float, alpha_deg: ArrayLike) -> NDArray:
    """(pi/2) R sin(alpha): the layer spacing measured across the strands, the diameter of a
    fill of 1 (mm)."""
    return 0.5 * math.pi * R_mm * np.sin(np.radians(alpha_deg))


def fill_fraction(d_mm: ArrayLike, R_mm: float, alpha_deg: ArrayLike) -> NDArray:
    """u = d / ((pi/2) R sin(alpha)), the strand's share of the layer spacing."""
    return np.asarray(d_mm, float) / fill_scale_mm(R_mm, alpha_deg)


class LawRangeError(ValueError):
    """A design outside the reduced law's table: its strand angle (`quantity` "alpha_deg") or
    a strand fill ("fill") is not in `low`..`high`. A ValueError, so callers that name the
    input (the CLI options, the spec keys) can say which one and what covers it instead."""

    def __init__(self, message: str, quantity: str, value: float, low: float, high: float):
        super().__init__(message)
        self.quantity, self.value, self.low, self.high = quantity, value, low, high


def law_range(quantity: str) -> tuple[float, float]:
    """The table's range of "alpha_deg" (deg, the lattice's angle as built) or "fill"."""
    tab = _table()
    key = {"alpha_deg": "alpha_deg", "fill": "fill"}[quantity]
    return float(tab[key][0]), float(tab[key][-1])


def law_diameter_range_mm(R_mm: float, alpha_deg: float) -> tuple[float, float]:
    """The strand diameters whose fill the table covers at radius R and angle alpha (mm)."""
    lo, hi = law_range("fill")
    scale = float(fill_scale_mm(R_mm, alpha_deg))
    return lo * scale, hi * scale


def force_scale_N(d_mm: ArrayLike, R_mm: float, E_MPa: float) -> NDArray:
    """E I / R^2 (N) of a strand of diameter d on radius R: the law's unit of force."""
    d = np.asarray(d_mm, float)
    return E_MPa * math.pi * d**4 / 64.0 / R_mm**2


# --------------------------------------------------------------------------------------------
# the frame solves the table is made of


def embedded_boundary(mesh, hoop_free: bool = False):
    """The embedded half lattice: every joint held on its cylinder, its axial place imposed.

    The silicone bonds every joint to the body and the hoop load presses it out, so a joint
    keeps its radius (`radial_nodes`: it may still slide around the cylinder) and follows the
    body's stretch: z = lambda z0 (lam = lambda - 1 is the path parameter). Rotations and the
    strands between joints are free. Layer 0 is held in place (z = 0; it fixes the rigid
    rotation about the axis too). By the mirror symmetry of the right- and left-handed
    strands, the joints of a symmetric lattice do not turn about the axis; `hoop_free=False`
    (the default) holds them there, which removes the free rotation about the axis that makes
    the hoop-free path bifurcate (it fails near lambda 1.1 at alpha >= 25 deg) and leaves the
    symmetric path unchanged (tested).
    """
    from dasper.model.corotational import Boundary

    J = mesh.joints
    bottom, upper = J[0], J[1:].ravel()
    if hoop_free:
        return Boundary(
            fixed=(6 * bottom[:, None] + np.arange(3)).ravel(),
            prescribed=6 * upper + 2,
            prescribed_per_unit=mesh.nodes[upper, 2],
            radial_nodes=upper,
        )
    return Boundary(
        fixed=np.concatenate([(6 * bottom[:, None] + np.arange(3)).ravel(),
                              (6 * upper[:, None] + np.arange(2)).ravel()]),
        prescribed=6 * upper + 2,
        prescribed_per_unit=mesh.nodes[upper, 2],
    )


def gap_force_N(mesh, model, state, gap: int) -> float:
    """Axial force through one layer gap: the z forces of its segments' first elements."""
    from dasper.model.corotational import element_forces

    f = element_forces(model, state.positions_m, state.rotations)
    segs = np.flatnonzero(mesh.segment_gap == gap)
    first = np.searchsorted(mesh.segment, segs)  # elements are grouped by segment, in order
    return float(-f[first, 2].sum())


class FrameCurve(TypedDict):
    """`frame_curve`'s result: per stretch (the arrays, in the order asked), and the lattice."""

    stretch: NDArray
    f: NDArray  # F_half R^2 / (E I)
    surface_strain: NDArray  # largest strand fibre strain
    converged: NDArray  # bool
    d_mm: float
    length_mm: float


def frame_curve(
    case: str, alpha_deg: float, fill: float, stretches: ArrayLike, R_mm: float = 7.5,
    material=DEFAULT_RESIN, elements: int = ELEMENTS_PER_SEGMENT,
) -> FrameCurve:
    """Half-lattice force of the nonlinear frame at `stretches` (any order, 0.8..2.2).

    Returns ``stretch``, ``f`` (F_half R^2 / (E I)), ``surface_strain`` (largest strand fibre
    strain), ``converged``. A symmetric lattice (d1 = d2) is solved; a half carries half of it.
    Raises NonlinearFrameError when the path cannot be followed.
    """
    from dasper.model.corotational import FrameModel, solve_path
    from dasper.model.coupon_pull import coupon_boundary
    from dasper.model.frame import lattice_mesh
    from dasper.model.stiffness import resolve_material

    mat = resolve_material(material)
    d_mm = float(fill * fill_scale_mm(R_mm, alpha_deg))
    lam = np.asarray(stretches, float)
    layers = EMBEDDED_LAYERS if case == "embedded" else COUPON_LAYERS
    mesh = lattice_mesh(d_mm, d_mm, R_mm, alpha_deg, layers, elements)
    model = FrameModel.from_mesh(mesh, mat)
    L_m = layers * layer_spacing_mm(R_mm, alpha_deg) * MM
    f = np.full(lam.shape, np.nan)
    surf = np.full(lam.shape, np.nan)
    conv = np.zeros(lam.shape, dtype=bool)
    scale = float(force_scale_N(d_mm, R_mm, mat.E_Pa * 1e-6))
    for sign in (1.0, -1.0):
        sel = np.flatnonzero(sign * (lam - 1.0) > 1e-12)
        if not sel.size:
            continue
        order = sel[np.argsort(np.abs(lam[sel] - 1.0))]
        if case == "embedded":
            bc = embedded_boundary(mesh)
            per_unit = 1.0
        else:
            bc = coupon_boundary(mesh)
            per_unit = L_m  # the coupon's path parameter is the stroke in m
        if sign < 0:
            from dasper.model.corotational import Boundary

            bc = Boundary(bc.fixed, bc.prescribed, -bc.prescribed_per_unit, bc.tied,
                          bc.radial_nodes)
        targets = np.abs(lam[order] - 1.0) * per_unit
        path = solve_path(model, bc, list(targets), first_increment=0.02 * per_unit,
                          max_increment=0.05 * per_unit, with_tangent=False)
        for i, st in zip(order, path.states[1:], strict=True):
            if case == "embedded":
                F = gap_force_N(mesh, model, st, EMBEDDED_LAYERS // 2)
            else:
                F = sign * st.reaction
            f[i] = 0.5 * F / scale
            surf[i] = float(np.max(np.abs(st.surface_strain)))
            conv[i] = st.converged
    at1 = np.abs(lam - 1.0) <= 1e-12
    f[at1], surf[at1], conv[at1] = 0.0, 0.0, True
    return {"stretch": lam, "f": f, "surface_strain": surf, "converged": conv,
            "d_mm": d_mm, "length_mm": L_m * 1e3}


def regenerate(path: Path = DATA_PATH, say: Callable[[str], None] | None = None,
               cases: tuple[str, ...] = BOUNDARY_CASES) -> dict:
    """Solve the frame on the whole grid and write the table (JSON). Minutes; progress to `say`.

    `cases` rebuilds only those boundary cases and keeps the others of an existing table.
    """
    say = say or (lambda _m: None)
    lam = np.array(STRETCH_NODES)
    old = json.loads(path.read_text()) if path.exists() else {}
    table: dict = {
        "about": "F_half R^2 / (E I) of a half quad-helix lattice from the corotational frame "
                 "(model/corotational.py); docs/model.md sec. 7",
        "command": REGENERATE,
        "stretch": list(STRETCH_NODES), "alpha_deg": list(ALPHA_NODES),
        "fill": list(FILL_NODES), "elements_per_segment": ELEMENTS_PER_SEGMENT,
        "embedded_layers": EMBEDDED_LAYERS, "coupon_layers": COUPON_LAYERS,
        "material": "flexible-resin (poisson 0.45)", "cases": {},
    }
    same_grid = all(old.get(k) == table[k] for k in ("stretch", "alpha_deg", "fill",
                                                      "elements_per_segment"))
    if same_grid:
        table["cases"].update({k: v for k, v in old.get("cases", {}).items() if k not in cases})
    t0 = time.perf_counter()
    total = len(cases) * len(ALPHA_NODES) * len(FILL_NODES)
    k = 0
    for case in cases:
        F = np.zeros((len(ALPHA_NODES), len(FILL_NODES), lam.size))
        S = np.zeros_like(F)
        for i, a in enumerate(ALPHA_NODES):
            for j, u in enumerate(FILL_NODES):
                c = frame_curve(case, a, u, lam)
                if not c["converged"].all():
                    raise ArithmeticError(f"frame did not converge: {case} alpha {a} fill {u}")
                F[i, j], S[i, j] = c["f"], c["surface_strain"]
                k += 1
                say(f"reduced law: {k}/{total} curves ({case}, alpha {a:g} deg, fill {u:g}), "
                    f"{time.perf_counter() - t0:.0f} s")
        table["cases"][case] = {"f": np.round(F, 10).tolist(),
                                "surface_strain": np.round(S, 8).tolist()}
        path.parent.mkdir(parents=True, exist_ok=True)
        tmp = path.with_suffix(".tmp")
        tmp.write_text(json.dumps(table, separators=(",", ":")) + "\n")
        tmp.replace(path)  # after each case: a long run keeps what it finished
        _table.cache_clear()
        _interpolators.cache_clear()
    return table


# --------------------------------------------------------------------------------------------
# the law


@lru_cache(maxsize=1)
def _table() -> dict:
    if not DATA_PATH.exists():
        raise FileNotFoundError(f"the reduced law's table {DATA_PATH} is missing; run "
                                f"`{REGENERATE}`")
    return json.loads(DATA_PATH.read_text())


@dataclass(frozen=True)
class HalfLaw:
    """The law of a batch of half lattices, reduced to one curve each.

    `value`, `slope`: (designs, nodes) F (N) and dF/dlambda at the stretch nodes; `strain`:
    the strands' largest fibre strain there. Evaluate with `force`.
    """

    nodes: NDArray
    value: NDArray
    slope: NDArray
    strain: NDArray
    # derived in __post_init__: the Hermite coefficients (design * interval, 4) and the node step
    _coef: NDArray = field(init=False, repr=False, compare=False)
    _h: float = field(init=False, repr=False, compare=False)

    def __post_init__(self) -> None:
        # per-interval cubic coefficients in t = (lambda - node_j) / h (Hermite form), flat
        # over (design, interval): one gather per evaluation
        h = float(self.nodes[1] - self.nodes[0])
        v0, v1 = self.value[:, :-1], self.value[:, 1:]
        s0, s1 = self.slope[:, :-1] * h, self.slope[:, 1:] * h
        c = np.stack([v0, s0, -3 * v0 - 2 * s0 + 3 * v1 - s1, 2 * v0 + s0 - 2 * v1 + s1], -1)
        object.__setattr__(self, "_coef", c.reshape(-1, 4))
        object.__setattr__(self, "_h", h)

    @property
    def lo(self) -> float:
        return float(self.nodes[0])

    @property
    def hi(self) -> float:
        return float(self.nodes[-1])

    def force(self, stretch: NDArray) -> tuple[NDArray, NDArray]:
        """F (N) and dF/dlambda at `stretch` (design axis first, any trailing axes).

        Cubic Hermite between the nodes; beyond them, the end tangent (the caller flags it).
        """
        lam = np.asarray(stretch, float)
        n_int = self.nodes.size - 1
        h = self._h
        shape = lam.shape
        flat = lam.reshape(shape[0], -1)
        # the small shift puts a stretch on a node exactly on it (t = 0): lambda = 1 gives 0 N
        u = (flat - self.lo) / h
        j = np.clip(np.floor(u + 1e-9).astype(int), 0, n_int - 1)
        t = (flat - self.nodes[j]) / h  # exactly 0 on a node
        tc = np.clip(t, 0.0, 1.0)
        C = self._coef[np.arange(shape[0])[:, None] * n_int + j]
        dFdt = (3.0 * C[..., 3] * tc + 2.0 * C[..., 2]) * tc + C[..., 1]
        F = ((C[..., 3] * tc + C[..., 2]) * tc + C[..., 1]) * tc + C[..., 0]
        F = F + dFdt * (t - tc)  # straight on with the end slope beyond the table
        return F.reshape(shape), (dFdt / h).reshape(shape)

    def surface_strain(self, stretch: NDArray) -> NDArray:
        """Largest strand fibre strain of the flexure at `stretch` (linear between nodes,
        held at the ends)."""
        lam = np.asarray(stretch, float)
        flat = np.clip(lam.reshape(lam.shape[0], -1), self.lo, self.hi)
        u = (flat - self.lo) / self._h
        j = np.clip(np.floor(u).astype(int), 0, self.nodes.size - 2)
        t = u - j
        rows = np.arange(flat.shape[0])[:, None]
        s = self.strain[rows, j] * (1.0 - t) + self.strain[rows, j + 1] * t
        return s.reshape(lam.shape)


def dimensionless_law(case: str, alpha_deg: ArrayLike, fill: ArrayLike) -> tuple[NDArray,
                                                                                  NDArray]:
    """f = F_half R^2 / (E I) at the stretch nodes and the strands' largest strain, for every
    (alpha, fill) pair (broadcast): arrays (designs, nodes).

    Interpolation across the grid is local bicubic in (alpha, log fill) on the secant
    log(f / (lambda - 1)), which is smooth and positive where f is (the law is monotonic);
    at lambda = 1 the node carries no force.
    """
    if case not in BOUNDARY_CASES:
        raise ValueError(f"case must be one of {list(BOUNDARY_CASES)} (got {case!r})")
    tab = _table()
    a, u = np.broadcast_arrays(np.atleast_1d(np.asarray(alpha_deg, float)),
                               np.atleast_1d(np.asarray(fill, float)))
    a, u = a.ravel(), u.ravel()
    lo_a, hi_a = tab["alpha_deg"][0], tab["alpha_deg"][-1]
    lo_u, hi_u = tab["fill"][0], tab["fill"][-1]
    bad = ~((a >= lo_a) & (a <= hi_a))
    if bad.any():
        raise LawRangeError(f"alpha_deg must be in the reduced law's range {lo_a:g}..{hi_a:g} "
                            f"deg (got {a[bad][0]:g})", "alpha_deg", float(a[bad][0]), lo_a, hi_a)
    bad = ~((u >= lo_u * (1 - 1e-9)) & (u <= hi_u * (1 + 1e-9)))
    if bad.any():
        raise LawRangeError(f"strand fill d / ((pi/2) R sin alpha) must be in the reduced law's "
                            f"range {lo_u:g}..{hi_u:g} (got {u[bad][0]:.3g})", "fill",
                            float(u[bad][0]), lo_u, hi_u)
    u = np.clip(u, lo_u, hi_u)
    secant, strain = _interpolators(case)
    pts = np.column_stack([a, np.log(u)])
    dl = np.array(tab["stretch"]) - 1.0
    return np.exp(secant(pts)) * dl, strain(pts)


def _lagrange(nodes: NDArray, x: NDArray, order: int) -> tuple[NDArray, NDArray]:
    """Indices (n, order + 1) of the nodes nearest each x and the Lagrange weights on them:
    a local polynomial through those nodes (order 3: cubic; 1: linear), exact at the nodes."""
    k = order + 1
    i = np.searchsorted(nodes, x) - k // 2
    i = np.clip(i, 0, nodes.size - k)
    idx = i[:, None] + np.arange(k)[None, :]
    xn = nodes[idx]
    w = np.ones(idx.shape)
    for a in range(k):
        for b in range(k):
            if a != b:
                w[:, a] *= (x - xn[:, b]) / (xn[:, a] - xn[:, b])
    return idx, w


@lru_cache(maxsize=4)
def _interpolators(case: str):
    """The (alpha, log fill) interpolants of one case's secant log(f / (lambda - 1)) (local
    bicubic, through every node) and strain (bilinear), built once. numpy only: the design
    loop must not pay for importing scipy.interpolate (~0.3-1.5 s)."""
    tab = _table()
    if case not in tab["cases"]:
        raise FileNotFoundError(f"the reduced law's table has no {case!r} case; run "
                                f"`{REGENERATE} --case {case}`")
    lam = np.array(tab["stretch"])
    f = np.array(tab["cases"][case]["f"])
    s = np.array(tab["cases"][case]["surface_strain"])
    dl = lam - 1.0
    off = np.abs(dl) > 1e-12
    sec = np.full(f.shape, np.nan)
    sec[..., off] = np.log(f[..., off] / dl[off])
    # the node at lambda = 1: the tangent there, from the neighbours' secants (mean)
    k1 = int(np.flatnonzero(~off)[0])
    sec[..., k1] = 0.5 * (sec[..., k1 - 1] + sec[..., k1 + 1])
    ga, gu = np.array(tab["alpha_deg"]), np.log(np.array(tab["fill"]))

    def tensor(values: NDArray, order: int):
        def ev(pts: NDArray) -> NDArray:
            ia, wa = _lagrange(ga, pts[:, 0], order)
            iu, wu = _lagrange(gu, pts[:, 1], order)
            v = values[ia[:, :, None], iu[:, None, :]]  # (n, k, k, nodes)
            return np.einsum("ia,iu,iaun->in", wa, wu, v)
        return ev

    return tensor(sec, 3), tensor(s, 1)


def node_slopes(nodes: NDArray, F: NDArray) -> NDArray:
    """dF/dlambda at the (evenly spaced) nodes, second-order differences (ends one-sided)."""
    return np.gradient(F, nodes, axis=1, edge_order=2)


def half_law(case: str, d_mm: ArrayLike, R_mm: float, alpha_deg: float, E_MPa: float,
             scale: float | ArrayLike = 1.0) -> HalfLaw:
    """The law of the half lattices of strand diameters `d_mm` (any shape, flattened) at radius
    R and angle alpha: force in N, `scale` a factor on it (the fidelity correction)."""
    d = np.atleast_1d(np.asarray(d_mm, float)).ravel()
    u = fill_fraction(d, R_mm, alpha_deg)
    f, strain = dimensionless_law(case, np.full(d.shape, float(alpha_deg)), u)
    nodes = np.array(_table()["stretch"])
    F = f * (force_scale_N(d, R_mm, E_MPa) * np.broadcast_to(scale, d.shape))[:, None]
    return HalfLaw(nodes, F, node_slopes(nodes, F), strain)


# --------------------------------------------------------------------------------------------
# validation against fresh frame solves


#: validation designs: (alpha deg, fill), none on the table's grid, spanning the printable
#: space of the paper's actuator family (alpha 10..25 deg; 0.6..2.4 mm strands at R 5..10 mm)
VALIDATION_POINTS = ((9.5, 0.3), (12.5, 0.13), (12.5, 0.55), (14.856, 0.33), (14.856, 0.66),
                     (15.5, 0.2), (18.5, 0.42), (18.5, 0.9), (22.0, 0.12), (22.0, 0.7),
                     (27.0, 0.3), (27.0, 0.08))
VALIDATION_STRETCH = (0.825, 0.9, 1.125, 1.3, 1.475, 1.66, 1.825, 2.0, 2.175)


def validate(say: Callable[[str], None] | None = None, cases=BOUNDARY_CASES) -> list[dict]:
    """Relative error of the law against new frame solves (off the grid in alpha, fill and
    stretch). One row per (case, alpha, fill, stretch)."""
    say = say or (lambda _m: None)
    rows = []
    t0 = time.perf_counter()
    for case in cases:
        for k, (a, u) in enumerate(VALIDATION_POINTS):
            c = frame_curve(case, a, u, VALIDATION_STRETCH)
            lam = np.array(VALIDATION_STRETCH)
            f_tab, _ = dimensionless_law(case, a, u)
            nodes = np.array(_table()["stretch"])
            # evaluate the law between its nodes as the actuation does (Hermite)
            law = HalfLaw(nodes, f_tab, node_slopes(nodes, f_tab), np.zeros_like(f_tab))
            f_law, _ = law.force(lam[None, :])
            for i, l in enumerate(lam):
                rows.append({"case": case, "alpha_deg": a, "fill": u, "stretch": float(l),
                             "f_frame": float(c["f"][i]), "f_law": float(f_law[0, i]),
                             "rel_error": float(f_law[0, i] / c["f"][i] - 1.0)})
            say(f"validate: {case} {k + 1}/{len(VALIDATION_POINTS)}, "
                f"{time.perf_counter() - t0:.0f} s")
    return rows


def chart(rows: list[dict], path: str) -> None:
    """The validation error against stretch, one line per design and case, into a PNG."""
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure

    fig = Figure(figsize=(9.0, 4.0))
    FigureCanvasAgg(fig)
    cases = sorted({r["case"] for r in rows})
    for k, case in enumerate(cases):
        ax = fig.add_subplot(1, len(cases), k + 1)
        for a, u in VALIDATION_POINTS:
            sel = [r for r in rows if r["case"] == case and r["alpha_deg"] == a
                   and r["fill"] == u]
            if sel:
                ax.plot([r["stretch"] for r in sel], [100 * r["rel_error"] for r in sel],
                        marker="o", ms=3, lw=1, label=f"alpha {a:g}, fill {u:g}")
        ax.axhspan(-2, 2, color="0.9", zorder=0)
        ax.set_xlabel("stretch")
        ax.set_ylabel("law / frame - 1 (%)")
        ax.set_title(f"{case}: reduced law vs fresh frame solves", fontsize=9)
        ax.grid(True, lw=0.3)
    ax.legend(fontsize=6, loc="best")
    fig.tight_layout()
    fig.savefig(path, dpi=130)


def main(argv: list[str] | None = None) -> int:
    import argparse

    p = argparse.ArgumentParser(prog="python -m dasper.model.reduced_law", description=__doc__)
    p.add_argument("--regenerate", action="store_true", help="rebuild the table (minutes)")
    p.add_argument("--validate", action="store_true", help="check it against fresh solves")
    p.add_argument("--chart", metavar="FILE.png", help="with --validate: draw the error")
    p.add_argument("--rows", metavar="FILE.json", help="with --validate: write every point")
    p.add_argument("--case", choices=BOUNDARY_CASES, action="append",
                   help="only this boundary case (repeatable; default both)")
    p.add_argument("--quiet", action="store_true", help="no progress on stderr")
    args = p.parse_args(argv)

    def say(msg: str) -> None:
        if not args.quiet:
            sys.stderr.write(msg + "\n")
            sys.stderr.flush()

    if not (args.regenerate or args.validate):
        p.error("give --regenerate and/or --validate")
    cases = tuple(args.case) if args.case else BOUNDARY_CASES
    if args.regenerate:
        regenerate(say=say, cases=cases)
        say(f"wrote {DATA_PATH}")
    if args.validate:
        rows = validate(say=say, cases=cases)
        for case in cases:
            e = np.array([abs(r["rel_error"]) for r in rows if r["case"] == case])
            sys.stdout.write(f"{case}: {len(e)} points, max |error| {100 * e.max():.2f} %, "
                             f"mean {100 * e.mean():.2f} %\n")
            sub = sorted((r for r in rows if r["case"] == case),
                         key=lambda r: -abs(r["rel_error"]))
            for lo, hi in ((0.0, 0.15), (0.15, 1.0)):
                band = [abs(r["rel_error"]) for r in sub if lo <= r["fill"] < hi]
                if band:
                    sys.stdout.write(f"  fill {lo:g}..{hi:g}: {len(band)} points, max |error| "
                                     f"{100 * max(band):.2f} %\n")
            for r in sub[:6]:
                sys.stdout.write(f"  alpha {r['alpha_deg']:g} fill {r['fill']:g} stretch "
                                 f"{r['stretch']:g}: frame {r['f_frame']:.5g}, law "
                                 f"{r['f_law']:.5g}, {100 * r['rel_error']:+.2f} %\n")
        if args.rows:
            Path(args.rows).write_text(json.dumps(rows, indent=1) + "\n")
        if args.chart:
            chart(rows, args.chart)
            say(f"wrote {args.chart}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
