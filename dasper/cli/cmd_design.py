"""`dasper design`: from a spec (or the built-in DAS-PER A) to a folder of print files."""

from __future__ import annotations

from pathlib import Path

import click

from dasper.calibration_use import NO_CALIBRATION, design_lines, design_section
from dasper.cli.console import Console
from dasper.cli.options import (
    calibration_option,
    diameter_options,
    fidelity_option,
    output_option,
    tolerance_option,
)
from dasper.design_record import Design, graded_zones
from dasper.errors import EXIT_CHECK_FAILED, EXIT_OK, writing
from dasper.model.progress import reporting
from dasper.pipeline import exit_code, invalid_states, run_design
from dasper.spec import parse, parse_assignment, read, with_overrides


@click.command()
@click.argument("spec_file", required=False, metavar="[SPEC.toml]")
@output_option(folder=True, required=False, help="Output folder. Default: outputs/<name>/.")
@click.option("--force", is_flag=True,
              help="Replace an existing output folder that dasper wrote (refused if it holds "
              "anything else).")
@click.option("--quiet", is_flag=True, help="No progress lines; only the summary.")
@diameter_options(None, None, d1_help="Override [target].d1_mm (side 1, x > 0), mm.",
                  d2_help="Override [target].d2_mm (side 2, x < 0), mm.")
@tolerance_option(None, help="Override [printer].tolerance_mm.")
@fidelity_option(None, help="Override [simulation].fidelity.")
@click.option("--name", default=None, help="Override the design name.")
@click.option("--set", "assignments", multiple=True, metavar="SECTION.KEY=VALUE",
              help="Override any spec key (repeatable), e.g. --set actuator.L_mm=60.")
@calibration_option
def design(spec_file, output, force, quiet, d1_mm, d2_mm, tolerance_mm, fidelity, name,
           assignments, calibration_file) -> int:
    """Run solve -> lattice -> mold -> checks -> report and write outputs/<name>/.

    Overrides (--d1, --d2, --tolerance-mm, --fidelity, --name, --set) are merged into the spec
    key by key and validated once (docs/spec.md "Overrides").

    Exit codes: 0 done; 1 done but a printability check failed or a model state is invalid
    (the report says which; an invalid state is also named on stderr); 2 bad input or an
    unreachable target; 3 a numerical method failed; 74 the output could not be written (the
    line names the path); 130 interrupted, 143 SIGTERM, 129 SIGHUP; 70 a bug in dasper
    (DASPER_DEBUG=1 shows the traceback). On any code but 0 and 1 nothing is written.
    """
    spec = read(spec_file) if spec_file else parse({}, source="built-in default (DAS-PER A)")
    overrides = [parse_assignment(text) for text in assignments]
    overrides += [(key, value) for key, value in (
        ("target.d1_mm", d1_mm), ("target.d2_mm", d2_mm), ("printer.tolerance_mm", tolerance_mm),
        ("simulation.fidelity", fidelity), ("name", name),
        # a command-line path is the caller's, not relative to the spec file
        ("materials.calibration", calibration_file and (
            calibration_file if calibration_file == NO_CALIBRATION
            else str(Path(calibration_file).absolute()))))
        if value is not None]
    if overrides:
        spec = with_overrides(spec, overrides)
    out_dir = Path(output) if output else Path("outputs") / spec.name
    with Console(quiet) as say, reporting(say), writing(out_dir):
        result = run_design(spec, out_dir, force=force, progress=say)
    failed = [c for c in result.checks if c.get("status") == "fail"]
    warned = [c for c in result.checks if c.get("status") == "warn"]
    click.echo(summary_line(result))
    click.echo(f"wrote {out_dir}/: {', '.join(sorted(result.files))}")
    click.echo(f"checks: {len(result.checks) - len(failed) - len(warned)} pass, {len(warned)} "
               f"warn, {len(failed)} fail"
               + (": " + ", ".join(f"{c['part']} {c['name']}" for c in failed) if failed else ""))
    # one line per kind of invalid state, on stderr: the reason for exit code 1
    for group in invalid_states(result):
        click.echo(f"invalid: actuation: {group.line()}", err=True)
    for note in dict.fromkeys(result.notes):
        click.echo(f"note: {note}")
    for line in design_lines(design_section(result)):
        click.echo(line)
    return EXIT_CHECK_FAILED if exit_code(result) else EXIT_OK


def summary_line(design: Design) -> str:
    """The design in one line: its diameters (a graded lattice's per zone), stiffness, layers
    and strand angle."""
    s = design.solved
    zones = graded_zones(design)
    k1, k2 = s["half_stiffness_N_per_m"]
    stiffness = f"stiffness {s['stiffness_N_per_m']:.4g} N/m"
    sides = f"(sides {k1:.4g}, {k2:.4g})"
    if zones:  # the stiffness of a graded lattice's largest strands, as report.md says
        what = (f"graded, {len(zones)} zones: "
                + "; ".join(f"{name} d1 {d1:.4g}, d2 {d2:.4g} mm" for name, d1, d2 in zones)
                + f"; {stiffness} at each side's largest strands {sides}")
    else:
        what = f"d1 {s['d1_mm']:.4g} mm, d2 {s['d2_mm']:.4g} mm, {stiffness} {sides}"
    return f"{design.spec.name}: {what}; n {s['layers']}, alpha {s['alpha_used_deg']:.4g} deg"


COMMANDS = [design]
