"""`dasper calibrate`: fit the resin's modulus (and diameter offset) and the silicone's C1 from
the lab's pull tests, and write the calibration file every prediction can use."""

from __future__ import annotations

import json
import shlex
from pathlib import Path

import click

from dasper.cad.exchange import write_file_atomic
from dasper.calibration_io import (
    calibration_toml,
    fit_dict,
    fit_tensile_samples,
    read_samples,
)
from dasper.cli.console import Console
from dasper.cli.exits import reports_bad_input
from dasper.errors import InputError, numerical, one_line, writing
from dasper.model.calibration import (
    DEFAULT_PREDICTOR,
    MAX_BAND,
    PREDICTORS,
    WIDE_BAND,
    CalibrationError,
    ResinFit,
    SiliconeFit,
    fit_resin,
    fit_silicone,
    predictor_named,
)
from dasper.model.progress import reporting
from dasper.model.tensile import TensileFit


def _pct(v: float | None) -> str:
    return "-" if v is None else f"{v:+.1%}"


def _num(v: float | None, fmt: str = ".4g") -> str:
    return "-" if v is None else format(v, fmt)


def resin_lines(fit: ResinFit) -> list[str]:
    off = (f"as-printed diameter offset {fit.diameter_offset_mm:+.3f} mm"
           + (f" (+-{fit.offset_std_mm:.3f})" if fit.offset_std_mm is not None else "")
           + " from the calipered diameters" if fit.offset_fitted
           else "diameter offset not fitted (no calipered diameters)")
    lines = [
        f"resin {fit.resin}: model {fit.predictor}",
        f"  fitted modulus scale {fit.scale:.4g}: E_eff {fit.E_effective_Pa / 1e6:.4g} MPa "
        f"(data sheet {fit.E_nominal_Pa / 1e6:.4g} MPa); {off}",
        f"  {'coupon':<16} {'d mm':>6} {'trials':>6} {'measured':>9} {'raw model':>9} "
        f"{'fitted':>9} {'residual':>8} {'LOO pred':>9} {'LOO err':>8}  (N/m)",
    ]
    for c in fit.coupons:
        lines.append(
            f"  {c.name:<16} {c.d_mm:6.3g} {c.trials:6d} {c.measured_N_per_m:9.4g} "
            f"{c.raw_N_per_m:9.4g} {c.fitted_N_per_m:9.4g} {_pct(c.residual):>8} "
            f"{_num(c.loo_N_per_m):>9} {_pct(c.loo_error):>8}")
        if c.curve_residual is not None:
            lines.append(f"  {'':<16} curve residual {c.curve_residual:.1%} of the peak force "
                         f"(RMS over the trials' points); trial scatter {c.trial_scatter:.1%}")
    if fit.band is not None and fit.single_diameter:
        lines.append(f"  band for a new design: +-{fit.band:.1%} (RMS of the leave-one-out "
                     f"errors over {len(fit.coupons)} repeats of one diameter, d "
                     f"{fit.diameters_mm[0]:g} mm: their spread, valid at that diameter)")
    elif fit.band is not None:
        lines.append(f"  band for a new design: +-{fit.band:.1%} (RMS of the leave-one-out "
                     f"errors over {len(fit.coupons)} coupons, d {fit.d_range_mm[0]:g}.."
                     f"{fit.d_range_mm[1]:g} mm)")
    else:
        lines.append("  band for a new design: not estimated (one coupon)")
    return lines


def silicone_lines(fit: SiliconeFit) -> list[str]:
    lines = [
        f"silicone {fit.silicone}: neo-Hookean uniaxial F = A0 2 C1 (lambda - lambda^-2)",
        f"  fitted C1 {fit.C1_Pa / 1e3:.4g} kPa (data sheet/paper {fit.C1_nominal_Pa / 1e3:.4g} "
        f"kPa), R^2 {fit.r_squared:.4f}",
        f"  {'cylinder':<16} {'C1 alone kPa':>12} {'residual':>9} {'max stretch':>11} "
        f"{'LOO err':>8}",
    ]
    for c in fit.cylinders:
        lines.append(f"  {c.name:<16} {c.C1_alone_kPa:12.4g} {c.residual_rms:9.1%} "
                     f"{c.max_stretch:11.3g} {_pct(c.loo_error):>8}")
    lines.append("  band on C1: " + ("not estimated (one cylinder)" if fit.band is None
                                     else f"+-{fit.band:.1%} (leave-one-out RMS)"))
    return lines


def fit_chart_png(fit: ResinFit, label: str) -> bytes:
    """Measured, raw-model, fitted and leave-one-out stiffness of every coupon against d."""
    import io

    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure

    fig = Figure(figsize=(6.0, 4.2), dpi=120)
    FigureCanvasAgg(fig)
    ax = fig.add_subplot(1, 1, 1)
    c = sorted(fit.coupons, key=lambda r: r.d_mm)
    d = [r.d_mm for r in c]
    ax.plot(d, [r.measured_N_per_m for r in c], "ko", label="measured")
    ax.plot(d, [r.raw_N_per_m for r in c], "s--", color="grey",
            label="raw model (data-sheet E)")
    ax.plot(d, [r.fitted_N_per_m for r in c], "^-", color="tab:blue",
            label=f"fitted (modulus x {fit.scale:.3g})")
    loo = [r.loo_N_per_m for r in c if r.loo_N_per_m is not None]
    if len(loo) == len(c):
        ax.plot(d, loo, "v", color="tab:red",
                label=f"leave-one-out (band +-{fit.band:.1%})")
    ax.set_yscale("log")
    ax.set_xlabel("strand diameter d (mm)")
    ax.set_ylabel("protocol stiffness (N/m)")
    ax.set_title(f"{label}: {fit.predictor}", fontsize=8)
    ax.grid(alpha=0.3, which="both")
    ax.legend(fontsize=8)
    fig.tight_layout()
    buf = io.BytesIO()
    fig.savefig(buf, format="png")
    return buf.getvalue()


def tensile_lines(fit: TensileFit) -> list[str]:
    """The tensile fit, a line for the scale and one per robot."""
    if not fit.fitted:
        return [f"tensile modulus: not fitted, the flexural one ({fit.E_tensile_Pa / 1e6:.4g} "
                "MPa); see the warning"]
    band = f", band +-{fit.band:.1%}" if fit.band is not None else ""
    lines = [f"tensile modulus: scale {fit.scale:.4g} on the flexural {fit.E_flexural_Pa / 1e6:.4g}"
             f" MPa: E_t {fit.E_tensile_Pa / 1e6:.4g} MPa (energy model{band})"]
    for r in fit.robots:
        unit = "mm" if r.kind == "diameter" else "N"
        pairs = ", ".join(f"{p:g} kPa {m:.4g}/{f:.4g} {unit}"
                          for p, m, f in zip(r.pressures_kPa, r.measured, r.fitted, strict=True))
        lines.append(f"  {r.name} ({r.kind}, d {r.d_mm:g} mm): measured/fitted {pairs}; "
                     f"RMS {r.rms_error:.2%}")
    return lines


@click.command()
@click.argument("samples_file", metavar="SAMPLES.toml")
@click.option("-o", "--output", "out", default="calibration.toml", show_default=True,
              metavar="FILE.toml", help="The calibration file to write.")
@click.option("--model", "model_name", type=click.Choice(sorted(PREDICTORS)),
              default=DEFAULT_PREDICTOR, show_default=True,
              help="The coupon model the scale is fitted to; predictions should use the same.")
@click.option("--plot", "plot_path", default=None, metavar="FILE.png",
              help="Chart the coupons: measured, raw model, fitted and leave-one-out, "
              "against d.")
@click.option("--force", is_flag=True, help="Replace an existing calibration file.")
@click.option("--allow-wide-band", is_flag=True,
              help=f"Keep a leave-one-out band wider than +-{WIDE_BAND.value:.0%} (refused "
              f"otherwise; a band of {MAX_BAND:.0%} or more always is). Samples file: [fit] "
              "allow_wide_band = true.")
@click.option("--json", "as_json", is_flag=True, help="Print one JSON object on stdout.")
@click.option("--quiet", is_flag=True, help="No progress lines on stderr.")
@reports_bad_input()
def calibrate(samples_file, out, model_name, plot_path, force, allow_wide_band, as_json,
              quiet) -> None:
    """Fit the resin's modulus scale (and the as-printed diameter offset, from calipered
    diameters) and the silicone's C1 from pull tests, and the strands' tensile modulus from
    cast robots (diameter against pressure, or blocked force); write a calibration file.

    Exit codes: 0 fitted; 2 bad input or a fit refused as ill-posed or unphysical (stiffness
    not rising with d, a band too wide to serve): nothing is written.
    """
    say = Console(quiet or as_json)
    out_path = Path(out)
    if out_path.exists() and not force:
        raise InputError(f"-o: {out} exists; pass --force to replace it")
    if not out_path.parent.exists():
        raise InputError(f"-o: directory {str(out_path.parent)!r} does not exist")
    if plot_path is not None and not Path(plot_path).suffix.lower() == ".png":
        raise InputError(f"--plot must name a .png file (got {plot_path!r})")
    try:
        with writing(samples_file):
            coupons, cylinders, robots, options = read_samples(samples_file)
        wide = allow_wide_band or options.get("allow_wide_band", False)
        resin = silicone = None
        if coupons:
            say(f"fitting the resin to {len(coupons)} coupons ({model_name} model)")
            with numerical(f"the {model_name} coupon model", ArithmeticError), say, \
                    reporting(say):
                resin = fit_resin(coupons, predictor_named(model_name, progress=say),
                                  diameter_offset=options.get("diameter_offset", "auto"),
                                  allow_wide_band=wide)
        if cylinders:
            say(f"fitting C1 to {len(cylinders)} cylinders")
            silicone = fit_silicone(cylinders, allow_wide_band=wide)
        if robots:
            say(f"fitting the strands' tensile modulus to {len(robots)} robots (energy model)")
        with numerical("the energy model", ArithmeticError):
            tensile = fit_tensile_samples(robots, resin)
    except CalibrationError as exc:
        raise InputError(one_line(str(exc))) from None
    command = (f"dasper calibrate {shlex.quote(str(samples_file))} -o {shlex.quote(str(out))} "
               f"--model {model_name}" + (" --allow-wide-band" if allow_wide_band else ""))
    text = calibration_toml(Path(samples_file), resin, silicone, command, tensile=tensile)
    if plot_path is not None and resin is not None:
        with writing(plot_path):
            write_file_atomic(Path(plot_path), fit_chart_png(resin, str(out_path)))
    with writing(out_path):
        write_file_atomic(out_path, text.encode())
    warnings = [*(resin.warnings if resin else ()), *(silicone.warnings if silicone else ()),
                *(tensile.warnings if tensile else ())]
    if as_json:
        click.echo(json.dumps({**fit_dict(resin, silicone, tensile),
                               "calibration_file": str(out_path)}, indent=2, allow_nan=False))
        return
    lines = [*(resin_lines(resin) if resin else []),
             *(silicone_lines(silicone) if silicone else []),
             *(tensile_lines(tensile) if tensile else [])]
    lines += [f"warning: {w}" for w in warnings]
    lines.append(f"wrote {out_path}" + (f" and {plot_path}" if plot_path and resin else ""))
    for line in lines:
        click.echo(line)


COMMANDS = [calibrate]
