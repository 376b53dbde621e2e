"""The CLI's shared option blocks: one name per quantity across commands, each number checked
against its range in `dasper.ranges.RANGES` (the spec keys use the same table).

Renamed options stay as hidden aliases that warn on stderr (README "Options").
"""

from __future__ import annotations

import functools
from collections.abc import Callable
from pathlib import Path
from typing import Any

import click

from dasper.errors import InputError, user_parameters
from dasper.law_range import InputNames
from dasper.model.constants import DEFAULT_RESIN, DEFAULT_TOLERANCE_MM, PAPER, RESINS, Material
from dasper.model.fidelity import DEFAULT_FIDELITY, FIDELITIES
from dasper.model.geometry import LatticeGeometry, lattice_for_length
from dasper.ranges import RANGES


class Quantity(click.ParamType):
    """A finite number inside RANGES[range_name]; out of it: "--d1 must be > 0 (got -1)"."""

    def __init__(self, range_name: str, integer: bool = False) -> None:
        self.range = RANGES[range_name]
        self.integer = integer
        self.name = "integer" if integer else "number"

    def convert(self, value: Any, param: Any, ctx: Any) -> Any:
        if isinstance(value, (int, float)) and not isinstance(value, bool):
            number = value
        else:
            try:
                number = int(value) if self.integer else float(value)
            except (TypeError, ValueError):
                kind = "an integer" if self.integer else "a number"
                raise InputError(f"{_opt(param)} must be {kind} (got {value!r})") from None
        try:
            broken = self.range.violation(number)
        except OverflowError:
            broken = f"must be finite (got {value!r})"
        if broken:
            raise InputError(f"{_opt(param)} {broken}")
        return number


def _opt(param: Any) -> str:
    if param is None:
        return "value"
    return max(param.opts, key=len) if getattr(param, "opts", None) else param.name


def check_range(range_name: str, value: float, option: str) -> float:
    """A number parsed by the command itself (lists, pairs) against its range."""
    try:
        broken = RANGES[range_name].violation(value)
    except OverflowError:
        broken = f"must be finite (got {value!r})"
    if broken:
        raise InputError(f"{option} {broken}")
    return value


def _apply(fn: Callable, options: list[Callable]) -> Callable:
    for option in reversed(options):
        fn = option(fn)
    return fn


def renamed(old: str, new: str, dest: str, type: Any = None) -> Callable:
    """A hidden alias `old` of the option `new` (whose parameter is `dest`, of click `type`):
    it still works, checked as `new` is, and says on stderr to use `new`."""
    alias_dest = f"_alias_{dest}"

    def decorate(fn: Callable) -> Callable:
        @functools.wraps(fn)
        def run(*args: Any, **kwargs: Any) -> Any:
            value = kwargs.pop(alias_dest, None)
            if value is not None:
                click.echo(f"warning: {old} is renamed {new}; {old} will go in a later "
                           "version", err=True)
                kwargs[dest] = value
            return fn(*args, **kwargs)

        return click.option(old, alias_dest, type=type, hidden=True, default=None,
                            help=f"Old name of {new}.")(run)

    return decorate


def diameter_options(d1_default: float | None = PAPER.d1_mm,
                     d2_default: float | None = PAPER.d2_mm,
                     d1_help: str = "Strand diameter of side 1 (x > 0), mm.",
                     d2_help: str = "Strand diameter of side 2 (x < 0), mm.",
                     d1_required: bool = False, printed: bool = True) -> Callable:
    """--d1 / --d2 (parameters d1_mm, d2_mm): inside RANGES["printable_d_mm"] for a command
    that prints them (`printed`), RANGES["d_mm"] for one that only analyses them."""
    rng = "printable_d_mm" if printed else "d_mm"
    return lambda fn: _apply(fn, [
        click.option("--d1", "d1_mm", type=Quantity(rng), default=d1_default,
                     required=d1_required, show_default=d1_default is not None, help=d1_help),
        click.option("--d2", "d2_mm", type=Quantity(rng), default=d2_default,
                     show_default=d2_default is not None, help=d2_help),
    ])


def lattice_options(layers: bool = True) -> Callable:
    """--radius-mm, --angle-deg, (--layers,) --length-mm: the lattice's geometry."""
    options = [
        click.option("--radius-mm", "radius_mm", type=Quantity("radius_mm"),
                     default=PAPER.Ris_mm, show_default=True,
                     help="Lattice radius R (= [actuator].Ris_mm), mm."),
        click.option("--angle-deg", "angle_deg", type=Quantity("alpha_deg"),
                     default=PAPER.alpha_deg, show_default=True,
                     help="Strand angle to the horizontal, deg (adjusted so whole layers span "
                     "--length-mm unless --layers is given)."),
    ]
    if layers:
        options.append(click.option(
            "--layers", type=Quantity("layers", integer=True), default=None,
            help="n, layer gaps in series (uses --angle-deg as given; not with --length-mm)."))
    options.append(click.option(
        "--length-mm", "length_mm", type=Quantity("length_mm"), default=None,
        help=f"Lattice (body) length, mm [default: {PAPER.L_mm:g}]."))
    return lambda fn: _apply(fn, options)


def body_options(fn: Callable) -> Callable:
    """--tis-mm, --ri-mm, --ro-mm: the silicone body around the lattice."""
    return _apply(fn, [
        click.option("--tis-mm", "tis_mm", type=Quantity("radius_mm"), default=PAPER.tis_mm,
                     show_default=True,
                     help="Thickness of the lattice tube the silicone loses (assumption 5)."),
        click.option("--ri-mm", "ri_mm", type=Quantity("radius_mm"), default=PAPER.ri_mm,
                     show_default=True, help="Air cavity radius, mm."),
        click.option("--ro-mm", "ro_mm", type=Quantity("radius_mm"), default=PAPER.ro_mm,
                     show_default=True, help="Outer radius of the body, mm."),
    ])


def tolerance_option(default: float | None = DEFAULT_TOLERANCE_MM,
                     help: str = "Chordal tolerance of the meshes, mm (default: the Form 3's "
                     "XY resolution).") -> Callable:
    return click.option("--tolerance-mm", "tolerance_mm", type=Quantity("tolerance_mm"),
                        default=default, show_default=default is not None, help=help)


def resin_options(fn: Callable) -> Callable:
    """--material, --E-mpa, --poisson: the lattice resin and overrides of its constants."""
    return _apply(fn, [
        click.option("--material", default=DEFAULT_RESIN, show_default=True,
                     type=click.Choice(sorted(RESINS)), help="Resin of the lattice."),
        click.option("--E-mpa", "E_mpa", type=Quantity("E_MPa"), default=None,
                     help="Override the resin's Young's modulus (MPa)."),
        click.option("--poisson", type=Quantity("poisson"), default=None,
                     help="Override the resin's Poisson ratio."),
    ])


def fidelity_option(default: str | None = DEFAULT_FIDELITY, help: str = "Stiffness method: "
                    "the closed form, the frame FE of the whole lattice, or the solid FE of the "
                    "printed part (fem extra).") -> Callable:
    return click.option("--fidelity", type=click.Choice(FIDELITIES), default=default,
                        show_default=default is not None, help=help)


def output_option(folder: bool, required: bool = True, help: str = "") -> Callable:
    """-o/--output: a file or a folder."""
    kind = (click.Path(file_okay=False, path_type=Path) if folder
            else click.Path(dir_okay=False, path_type=Path))
    return click.option("-o", "--output", "output", type=kind, required=required, default=None,
                        help=help or ("Output folder." if folder else "Output file."))


#: library parameter names -> the CLI option that sets them, for one-line error messages
OPTION_OF = {
    "d1_mm": "--d1",
    "d2_mm": "--d2",
    "radius_mm": "--radius-mm",
    "Ris_mm +- tis_mm/2": "--radius-mm/--tis-mm/--ri-mm/--ro-mm",
    "Ris_mm": "--radius-mm",
    "tis_mm": "--tis-mm",
    "ri_mm": "--ri-mm",
    "ro_mm": "--ro-mm",
    "cap_mm": "--cap-mm",
    "alpha_deg": "--angle-deg",
    "L_mm": "--length-mm",
    "tolerance_mm": "--tolerance-mm",
    "material": "--material",
}


def resolve_resin(material: str, E_mpa: float | None, poisson: float | None) -> Material:
    """The resin of --material with the --E-mpa and --poisson overrides (dasper.solve applies
    them; their ranges are checked by the options)."""
    from dasper.solve import resin_with_overrides

    with user_parameters({"material E_Pa": "--E-mpa", "material poisson": "--poisson"}):
        return resin_with_overrides(material, E_mpa, poisson)


def lattice_geometry(radius_mm: float, angle_deg: float, layers: int | None,
                     length_mm: float | None, d1_mm: float, d2_mm: float) -> LatticeGeometry:
    """The lattice the options describe: with --layers, n and alpha as given; otherwise the
    whole layers nearest the length, alpha adjusted to span it (dasper.model.geometry)."""
    if layers is not None and length_mm is not None:
        raise InputError("give --layers or --length-mm, not both")
    with user_parameters(OPTION_OF):
        if layers is not None:
            return LatticeGeometry(radius_mm=radius_mm, alpha_deg=angle_deg, layers=layers,
                                   d1_mm=d1_mm, d2_mm=d2_mm)
        # validate what the user typed first, so the message names it
        LatticeGeometry(radius_mm=radius_mm, alpha_deg=angle_deg, layers=1, d1_mm=d1_mm,
                        d2_mm=d2_mm)
    length = PAPER.L_mm if length_mm is None else length_mm
    with user_parameters({"layers": "--length-mm/--angle-deg", **OPTION_OF}):
        return lattice_for_length(radius_mm, angle_deg, length, d1_mm, d2_mm)


CALIBRATION_HELP = ("A calibration file from dasper calibrate: the fitted resin modulus, the "
                    "as-printed diameter offset, the silicone's C1, and the band every "
                    "prediction then carries. Default: the resin's built-in calibration "
                    "(flexible-resin: the paper's two coupons); 'none' for the data-sheet "
                    "modulus.")


def calibration_option(fn: Callable) -> Callable:
    """`--calibration FILE` (parameter calibration_file)."""
    return click.option("--calibration", "calibration_file", default=None,
                        metavar="FILE.toml", help=CALIBRATION_HELP)(fn)


#: what a refusal calls the geometry's inputs on the command line
CLI_NAMES = InputNames("--angle-deg", "--length-mm", "--radius-mm", "--d1", "--d2", None,
                       "--lattice-law linear")
