"""The `dasper` command: solve, simulate, lattice, check, mold, design, coupon, calibrate."""

from __future__ import annotations

import importlib
import sys
from typing import Any

try:  # Ctrl-C while starting: nothing done yet, no traceback (exit 130, dasper/errors.py)
    import click

    from dasper.cli.exits import OneLineGroup
except KeyboardInterrupt:
    sys.stderr.write("error: interrupted\n")
    sys.exit(130)

#: command -> the module of its concept, which defines it (in its COMMANDS). A command's module
#: is imported when that command runs, so `dasper solve` loads no mesh library, no nonlinear
#: frame and no plotting; `dasper --help` imports them all.
COMMAND_MODULES = {
    "solve": "dasper.cli.cmd_model",
    "simulate": "dasper.cli.cmd_model",
    "lattice": "dasper.cli.cmd_cad",
    "check": "dasper.cli.cmd_cad",
    "mold": "dasper.cli.cmd_mold",
    "design": "dasper.cli.cmd_design",
    "coupon": "dasper.cli.cmd_coupon",
    "calibrate": "dasper.cli.cmd_calibrate",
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


#: the libraries whose behaviour a result depends on: `dasper --version` names them, so a bug
#: report carries them (report.json records the same and more)
VERSIONED = ("manifold3d", "trimesh", "numpy", "scipy")


def version_line() -> str:
    """One line: dasper's version, then the libraries', e.g.
    `dasper 0.1.0 (manifold3d 4.0.0, trimesh 5.2.5, numpy 2.4.6, scipy 1.17.1; Python 3.11.7)`."""
    import platform
    from importlib import metadata

    def of(pkg: str) -> str:
        try:
            return metadata.version(pkg)
        except metadata.PackageNotFoundError:
            return "not installed"

    libs = ", ".join(f"{pkg} {of(pkg)}" for pkg in VERSIONED)
    return f"dasper {of('dasper')} ({libs}; Python {platform.python_version()})"


def _print_version(ctx: click.Context, _param: click.Parameter, value: bool) -> None:
    if value and not ctx.resilient_parsing:
        click.echo(version_line())
        ctx.exit()


@click.group(cls=LazyGroup, context_settings={"help_option_names": ["-h", "--help"]})
@click.option("--version", is_flag=True, expose_value=False, is_eager=True,
              callback=_print_version,
              help="Show dasper's version and those of manifold3d, trimesh, numpy and scipy.")
def main() -> None:
    """DAS-PER: from a stiffness or bending target to printable lattice and mold files."""


def all_commands() -> dict[str, click.Command]:
    """Every command by name (imports every command module)."""
    commands = {name: main.get_command(None, name) for name in main.list_commands(None)}
    return {name: cmd for name, cmd in commands.items() if cmd is not None}



if __name__ == "__main__":  # python -m dasper.cli (as the benchmarks time it)
    main()
