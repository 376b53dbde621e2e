"""`dasper solve` and `dasper simulate`: the physics model on the command line."""

from __future__ import annotations

import dataclasses
import json
import math
from typing import Any

import click

from dasper.errors import InputError, reports_bad_input
from model.constants import PAPER, RESINS
from model.geometry import LatticeGeometry, alpha_for_length_deg, layer_spacing_mm
from model.stiffness import (
    diameter_for_stiffness_mm,
    lattice_stiffness,
    resolve_material,
)

#: library parameter names -> the CLI option that sets them, for one-line error messages
OPTION_OF = {
    "radius_mm": "--radius-mm",
    "alpha_deg": "--angle-deg",
    "layers": "--layers",
    "d1_mm": "--d1",
    "d2_mm": "--d2",
    "stiffness": "--stiffness",
    "half stiffness": "--half-stiffness",
    "material": "--material",
}


def geometry_options(fn: Any) -> Any:
    """Lattice geometry options of solve and simulate (defaults: the paper's actuator)."""
    options = [
        click.option("--radius-mm", type=float, default=PAPER.Ris_mm, show_default=True,
                     help="Lattice radius R (= Ris)."),
        click.option("--angle-deg", type=float, default=PAPER.alpha_deg, show_default=True,
                     help="Strand angle alpha to the horizontal."),
        click.option("--layers", type=int, default=None,
                     help="n, segments in series along the axis. Default: from --length-mm, "
                     "with alpha adjusted so n * h equals the length."),
        click.option("--length-mm", type=float, default=PAPER.L_mm, show_default=True,
                     help="Lattice length, used when --layers is not given."),
        click.option("--material", default="flexible-resin", show_default=True,
                     type=click.Choice(sorted(RESINS)), help="Resin of the lattice."),
        click.option("--E-mpa", "E_mpa", type=float, default=None,
                     help="Override the resin's Young's modulus (MPa)."),
        click.option("--poisson", type=float, default=None,
                     help="Override the resin's Poisson ratio."),
        click.option("--json", "as_json", is_flag=True, help="Print one JSON object on stdout."),
    ]
    for option in reversed(options):
        fn = option(fn)
    return fn


def resolve_geometry(radius_mm: float, angle_deg: float, layers: int | None, length_mm: float,
                     d1_mm: float, d2_mm: float) -> LatticeGeometry:
    """Layers given: use alpha as given. Otherwise round L / h and adjust alpha to span L."""
    if layers is None:
        if not (math.isfinite(length_mm) and length_mm > 0):
            raise InputError(f"--length-mm must be a finite number > 0 (got {length_mm:g})")
        if not (math.isfinite(radius_mm) and radius_mm > 0 and 0 < angle_deg < 90):
            # let the dataclass name the offending value
            LatticeGeometry(radius_mm, angle_deg, 1, d1_mm, d2_mm)
        n = max(1, round(length_mm / layer_spacing_mm(radius_mm, angle_deg)))
        angle_deg = alpha_for_length_deg(radius_mm, n, length_mm)
        layers = n
    return LatticeGeometry(radius_mm=radius_mm, alpha_deg=angle_deg, layers=layers,
                           d1_mm=d1_mm, d2_mm=d2_mm)


def resolve_resin(material: str, E_mpa: float | None, poisson: float | None):
    mat = resolve_material(material)
    changes: dict[str, Any] = {}
    if E_mpa is not None:
        if not (math.isfinite(E_mpa) and E_mpa > 0):
            raise InputError(f"--E-mpa must be a finite number > 0 (got {E_mpa:g})")
        changes["E_Pa"] = E_mpa * 1e6
        changes["E_source"] = "user override"
    if poisson is not None:
        if not (math.isfinite(poisson) and 0 <= poisson < 0.5):
            raise InputError(f"--poisson must be in [0, 0.5) (got {poisson:g})")
        changes["poisson"] = poisson
        changes["poisson_source"] = "user override"
    return dataclasses.replace(mat, **changes) if changes else mat


def geometry_dict(geo: LatticeGeometry) -> dict[str, Any]:
    return {
        "radius_mm": geo.radius_mm,
        "alpha_deg": geo.alpha_deg,
        "layers": geo.layers,
        "length_mm": geo.length_mm,
        "layer_spacing_mm": geo.layer_spacing_mm,
    }


def emit(result: dict[str, Any], as_json: bool, lines: list[str]) -> None:
    if as_json:
        click.echo(json.dumps(result, indent=2, allow_nan=False))
    else:
        for line in lines:
            click.echo(line)


def stiffness_lines(res: dict[str, Any]) -> list[str]:
    k1, k2 = res["half_stiffness_N_per_m"]
    return [
        f"lattice: R {res['radius_mm']:g} mm, alpha {res['alpha_deg']:.4g} deg, "
        f"n {res['layers']} layers, length {res['length_mm']:.4g} mm, "
        f"resin {res['material']}",
        f"d1 {res['d1_mm']:.4g} mm, d2 {res['d2_mm']:.4g} mm",
        f"stiffness {res['stiffness_N_per_m']:.5g} N/m "
        f"(side 1 {k1:.5g} N/m, side 2 {k2:.5g} N/m)",
    ]


def stiffness_result(geo: LatticeGeometry, mat) -> dict[str, Any]:
    ks = lattice_stiffness(geo.d1_mm, geo.d2_mm, geo.radius_mm, geo.alpha_deg, geo.layers, mat)
    return {
        "d1_mm": geo.d1_mm,
        "d2_mm": geo.d2_mm,
        "stiffness_N_per_m": ks.stiffness_N_per_m,
        "half_stiffness_N_per_m": list(ks.half_stiffness_N_per_m),
        **geometry_dict(geo),
        "material": mat.name,
        "E_Pa": mat.E_Pa,
        "poisson": mat.poisson,
    }


def parse_pair(text: str, option: str) -> list[float]:
    try:
        values = [float(v) for v in text.split(",")]
    except ValueError:
        raise InputError(f"{option} must be one or two numbers separated by a comma "
                         f"(got {text!r})") from None
    if not 1 <= len(values) <= 2:
        raise InputError(f"{option} must be one or two numbers (got {text!r})")
    return values


@click.command()
@click.option("--stiffness", type=float, default=None,
              help="Target axial stiffness of the whole symmetric lattice (N/m).")
@click.option("--half-stiffness", default=None, metavar="K1[,K2]",
              help="Target stiffness of side 1 (and side 2) of an asymmetric lattice (N/m).")
@geometry_options
@reports_bad_input(OPTION_OF)
def solve(stiffness, half_stiffness, radius_mm, angle_deg, layers, length_mm, material, E_mpa,
          poisson, as_json) -> None:
    """Inverse design: the strand diameter(s) that give a target stiffness."""
    if (stiffness is None) == (half_stiffness is None):
        raise InputError("give exactly one target: --stiffness or --half-stiffness")
    mat = resolve_resin(material, E_mpa, poisson)
    # the geometry is validated with a placeholder diameter; the solved one replaces it
    geo = resolve_geometry(radius_mm, angle_deg, layers, length_mm, 1e-3, 1e-3)
    args = (geo.radius_mm, geo.alpha_deg, geo.layers, mat)
    if stiffness is not None:
        if not (math.isfinite(stiffness) and stiffness > 0):
            raise InputError(f"--stiffness must be a finite number > 0 N/m (got {stiffness:g})")
        d = float(diameter_for_stiffness_mm(stiffness, *args, q=4))
        d1, d2 = d, d
    else:
        targets = parse_pair(half_stiffness, "--half-stiffness")
        for k in targets:
            if not (math.isfinite(k) and k > 0):
                raise InputError(f"--half-stiffness must be finite numbers > 0 N/m (got {k:g})")
        ds = [float(diameter_for_stiffness_mm(k, *args, q=2)) for k in targets]
        d1, d2 = ds[0], ds[-1]
    geo = dataclasses.replace(geo, d1_mm=d1, d2_mm=d2)
    result = stiffness_result(geo, mat)
    emit(result, as_json, stiffness_lines(result))


@click.command()
@click.option("--d1", "d1_mm", type=float, required=True, help="Strand diameter of side 1 (mm).")
@click.option("--d2", "d2_mm", type=float, default=None,
              help="Strand diameter of side 2 (mm). Default: d1 (symmetric).")
@geometry_options
@reports_bad_input(OPTION_OF)
def simulate(d1_mm, d2_mm, radius_mm, angle_deg, layers, length_mm, material, E_mpa, poisson,
             as_json) -> None:
    """Forward model: the stiffness of the whole lattice and of each half."""
    d2_mm = d1_mm if d2_mm is None else d2_mm
    mat = resolve_resin(material, E_mpa, poisson)
    geo = resolve_geometry(radius_mm, angle_deg, layers, length_mm, d1_mm, d2_mm)
    result = stiffness_result(geo, mat)
    emit(result, as_json, stiffness_lines(result))


COMMANDS = [solve, simulate]
