"""The `dasper` command: solve, simulate, lattice, check, mold, design, coupon, calibrate."""

from __future__ import annotations

import importlib
import sys
from typing import Any

try:  # Ctrl-C while starting: nothing done yet, no traceback (exit 130, dasper/errors.py)
    import click

    from dasper.errors import OneLineGroup
except KeyboardInterrupt:
    sys.stderr.write("error: interrupted\n")
    sys.exit(130)

#: command -> the module of its concept, which defines it (in its COMMANDS). A command's module
#: is imported when that command runs, so `dasper solve` loads no mesh library, no nonlinear
#: frame and no plotting; `dasper --help` imports them all.
COMMAND_MODULES = {
    "solve": "dasper.cmd_model",
    "simulate": "dasper.cmd_model",
    "lattice": "dasper.cmd_cad",
    "check": "dasper.cmd_cad",
    "mold": "dasper.cmd_mold",
    "design": "dasper.cmd_design",
    "coupon": "dasper.cmd_coupon",
    "calibrate": "dasper.cmd_calibrate",
}


class LazyGroup(OneLineGroup):
    """A group that imports a command's module when the command is asked for (click's
    "lazily loading subcommands" pattern)."""

    def list_commands(self, ctx: Any) -> list[str]:
        return sorted({*super().list_commands(ctx), *COMMAND_MODULES})

    def get_command(self, ctx: Any, name: str) -> click.Command | None:
        if name not in self.commands and name in COMMAND_MODULES:
            for command in importlib.import_module(COMMAND_MODULES[name]).COMMANDS:
                self.add_command(command)
        return super().get_command(ctx, name)


@click.group(cls=LazyGroup, context_settings={"help_option_names": ["-h", "--help"]})
@click.version_option(package_name="dasper")
def main() -> None:
    """DAS-PER: from a stiffness or bending target to printable lattice and mold files."""


def all_commands() -> dict[str, click.Command]:
    """Every command by name (imports every command module)."""
    commands = {name: main.get_command(None, name) for name in main.list_commands(None)}
    return {name: cmd for name, cmd in commands.items() if cmd is not None}



if __name__ == "__main__":  # python -m dasper.cli (as the benchmarks time it)
    main()
