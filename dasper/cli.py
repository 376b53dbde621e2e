"""The `dasper` command: solve, simulate, lattice, check, mold, design."""

from __future__ import annotations

import importlib
import sys

try:  # Ctrl-C while starting: nothing done yet, no traceback (exit 130, dasper/errors.py)
    import click

    from dasper.errors import EXIT_INTERRUPTED, OneLineGroup
except KeyboardInterrupt:
    sys.stderr.write("error: interrupted\n")
    sys.exit(130)


@click.group(cls=OneLineGroup, context_settings={"help_option_names": ["-h", "--help"]})
@click.version_option(package_name="dasper")
def main() -> None:
    """DAS-PER: from a stiffness or bending target to printable lattice and mold files."""


# Each command lives in the module of its concept; the group only collects them.
for _module in ("dasper.cmd_model", "dasper.cmd_cad", "dasper.cmd_mold", "dasper.cmd_design",
                "dasper.cmd_coupon", "dasper.cmd_calibrate"):
    try:
        _mod = importlib.import_module(_module)
    except ModuleNotFoundError as _exc:  # a module not written yet
        if _exc.name != _module:
            raise
        continue
    except KeyboardInterrupt:  # Ctrl-C while starting: nothing done yet
        sys.stderr.write("error: interrupted\n")
        sys.exit(EXIT_INTERRUPTED)
    for _cmd in _mod.COMMANDS:
        main.add_command(_cmd)
