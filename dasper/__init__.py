"""DAS-PER, design to print: from a stiffness or bending target to the printable lattice, its
casting mold and a report of what the model predicts.

The Python front door (dasper/api.py; the command line, `dasper ...`, runs the same services)::

    import dasper

    solution = dasper.solve(dasper.Problem(dasper.Target("stiffness", stiffness_N_per_m=25),
                                           dasper.LatticeGeometry(radius_mm=5, layers=10)))
    print(solution.d1_mm, solution.to_json()["stiffness_N_per_m"])

Functions: design, solve, simulate, coupon, calibrate, read_spec, build_lattice, build_mold,
check_mesh; each returns a typed result whose `.to_json()` is a JSON-able dict. Inputs: Target,
Problem, Materials, Actuator, LatticeGeometry. Bad input raises dasper.errors.InputError (a
ValueError) naming the parameter, the rule and the value.

Every name loads on first use (PEP 562): `import dasper.model.solid` imports this package first,
and the physics must not pay for the services, the geometry library or the CLI.

`dasper.solve` is both the function and the module dasper/solve.py (Problem, Target, Solution):
the import system binds a package's submodule to its attribute, so the module stays there and
is made callable, calling the front door's `solve` (`_SolveModule`). Everything a module does
(``from dasper.solve import Problem``, patching ``dasper.solve.estimate_stiffness``) works.
"""

from __future__ import annotations

import importlib
import sys
import types
from typing import TYPE_CHECKING, Any

if TYPE_CHECKING:
    from dasper.api import (
        build_lattice,
        build_mold,
        calibrate,
        check_mesh,
        coupon,
        design,
        read_spec,
        simulate,
        solve,
    )
    from dasper.model.geometry import Actuator, LatticeGeometry
    from dasper.model.progress import Progress
    from dasper.solve import Materials, Problem, Solution, Target

    __version__: str

__all__ = [
    "Actuator",
    "LatticeGeometry",
    "Materials",
    "Problem",
    "Target",
    "__version__",
    "build_lattice",
    "build_mold",
    "calibrate",
    "check_mesh",
    "coupon",
    "design",
    "read_spec",
    "simulate",
    "solve",
]

#: exported name -> the module that defines it
_HOME = {
    "design": "dasper.api",
    "simulate": "dasper.api",
    "coupon": "dasper.api",
    "calibrate": "dasper.api",
    "read_spec": "dasper.api",
    "build_lattice": "dasper.api",
    "build_mold": "dasper.api",
    "check_mesh": "dasper.api",
    "Target": "dasper.solve",
    "Problem": "dasper.solve",
    "Materials": "dasper.solve",
    "Actuator": "dasper.model.geometry",
    "LatticeGeometry": "dasper.model.geometry",
}


def _version() -> str:
    from importlib import metadata  # ~40 ms (email, calendar): only when asked

    try:
        return metadata.version("dasper")
    except metadata.PackageNotFoundError:  # a checkout that was never installed
        return "0+unknown"


if not TYPE_CHECKING:  # a type checker reads the imports above, and flags any other name

    def __getattr__(name: str) -> Any:
        """PEP 562: an exported name, imported on first use and kept."""
        if name == "solve":
            return importlib.import_module("dasper.solve")  # callable: see _SolveModule
        if name == "__version__":
            value = _version()
        elif name in _HOME:
            value = getattr(importlib.import_module(_HOME[name]), name)
        else:
            raise AttributeError(f"module 'dasper' has no attribute {name!r}")
        globals()[name] = value
        return value


def __dir__() -> list[str]:
    return sorted({*globals(), *__all__})


class _SolveModule(types.ModuleType):
    """The module dasper.solve, callable as the front door's solve (dasper.api.solve), whose
    docstring it shows first."""

    def __call__(self, problem: Problem, progress: Progress | None = None) -> Solution:
        from dasper.api import solve as front_door

        return front_door(problem, progress)

    @property
    def __doc__(self) -> str | None:  # type: ignore[override]
        from inspect import cleandoc

        from dasper.api import solve as front_door

        return (f"dasper.solve(problem, progress=None): {cleandoc(front_door.__doc__ or '')}"
                f"\n\nThe module dasper.solve: {cleandoc(self.__dict__.get('__doc__') or '')}")


class _Package(types.ModuleType):
    """The package dasper: binding its submodule dasper.solve makes that module callable."""

    def __setattr__(self, name: str, value: Any) -> None:
        if (name == "solve" and isinstance(value, types.ModuleType)
                and value.__name__ == "dasper.solve" and type(value) is types.ModuleType):
            value.__class__ = _SolveModule
        super().__setattr__(name, value)


sys.modules[__name__].__class__ = _Package
