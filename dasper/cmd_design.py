"""`dasper design`: from a spec (or the built-in DAS-PER A) to a folder of print files."""

from __future__ import annotations

from pathlib import Path

import click

from dasper.errors import EXIT_CHECK_FAILED, EXIT_OK, InputError, one_line
from dasper.pipeline import DesignError, exit_code, run_design
from dasper.spec import SpecError, parse, parse_assignment, read, with_overrides
from model.fidelity import FIDELITIES


@click.command()
@click.argument("spec_file", required=False, metavar="[SPEC.toml]")
@click.option("-o", "--output", "out", default=None,
              help="Output folder. Default: outputs/<name>/.")
@click.option("--force", is_flag=True, help="Replace an existing output folder.")
@click.option("--quiet", is_flag=True, help="No progress lines; only the summary.")
@click.option("--d1", "d1_mm", type=float, default=None, help="Override [target].d1_mm.")
@click.option("--d2", "d2_mm", type=float, default=None, help="Override [target].d2_mm.")
@click.option("--tolerance-mm", type=float, default=None,
              help="Override [printer].tolerance_mm.")
@click.option("--fidelity", type=click.Choice(FIDELITIES), default=None,
              help="Override [simulation].fidelity.")
@click.option("--name", default=None, help="Override the design name.")
@click.option("--set", "assignments", multiple=True, metavar="SECTION.KEY=VALUE",
              help="Override any spec key (repeatable), e.g. --set actuator.L_mm=60.")
def design(spec_file, out, force, quiet, d1_mm, d2_mm, tolerance_mm, fidelity, name,
           assignments) -> int:
    """Run solve -> lattice -> mold -> checks -> report and write outputs/<name>/.

    Exit codes: 0 done; 1 done but a printability check failed (the report says which);
    2 bad input or an unreachable target (nothing is written); 70 a bug in dasper, reported in
    one line (DASPER_DEBUG=1 shows the traceback; nothing is written).
    """
    try:
        spec = read(spec_file) if spec_file else parse({}, source="built-in default (DAS-PER A)")
        overrides = dict(parse_assignment(a) for a in assignments)
        for key, value in (("target.d1_mm", d1_mm), ("target.d2_mm", d2_mm),
                           ("printer.tolerance_mm", tolerance_mm),
                           ("simulation.fidelity", fidelity), ("name", name)):
            if value is not None:
                overrides[key] = value
        if d2_mm is not None and d1_mm is None and not spec.is_given("target", "d1_mm"):
            overrides["target.d1_mm"] = spec.get("target", "d1_mm") or 1.5
        if d1_mm is not None and d2_mm is None and spec.is_given("target", "d2_mm"):
            overrides["target.d2_mm"] = spec.get("target", "d2_mm")
        if overrides:
            spec = with_overrides(spec, overrides)
        out_dir = Path(out) if out else Path("outputs") / spec.name
        say = (lambda _m: None) if quiet else (lambda m: click.echo(m, err=True))
        result = run_design(spec, out_dir, force=force, progress=say)
    except (SpecError, DesignError) as exc:
        raise InputError(one_line(str(exc))) from None
    failed = [c for c in result.checks if c.get("status") == "fail"]
    warned = [c for c in result.checks if c.get("status") == "warn"]
    s = result.solved
    click.echo(f"{spec.name}: d1 {s['d1_mm']:.4g} mm, d2 {s['d2_mm']:.4g} mm, stiffness "
               f"{s['stiffness_N_per_m']:.4g} N/m (sides {s['half_stiffness_N_per_m'][0]:.4g}, "
               f"{s['half_stiffness_N_per_m'][1]:.4g}); n {s['layers']}, alpha "
               f"{s['alpha_used_deg']:.4g} deg")
    click.echo(f"wrote {out_dir}/: {', '.join(sorted(result.files))}")
    click.echo(f"checks: {len(result.checks) - len(failed) - len(warned)} pass, {len(warned)} "
               f"warn, {len(failed)} fail"
               + (": " + ", ".join(f"{c['part']} {c['name']}" for c in failed) if failed else ""))
    for note in result.notes:
        click.echo(f"note: {note}")
    return EXIT_CHECK_FAILED if exit_code(result) else EXIT_OK


COMMANDS = [design]
