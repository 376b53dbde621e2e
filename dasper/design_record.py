"""The record of one design: its resolved inputs, what each stage adds, and report.json's form.

The pipeline fills a `Design` stage by stage; the report reads it. Both import it from here,
so neither imports the other.
"""

from __future__ import annotations

import dataclasses
import json
import math
import platform
from dataclasses import dataclass, field
from pathlib import Path
from typing import TYPE_CHECKING, Any

from dasper.model.constants import FORM3, Material, Silicone
from dasper.model.geometry import Actuator, LatticeGeometry
from dasper.spec import Spec

if TYPE_CHECKING:  # the stages' results; their modules load only where a stage runs
    from dasper.cad.checks import CheckResult
    from dasper.cad.lattice import LatticeMesh
    from dasper.model.actuation import ActuationResult
    from dasper.model.calibration import Calibration
    from dasper.molds.mold import MoldParts
    from dasper.profile_solve import BodyActuation, ProfileSolution
    from dasper.solve import Solution


@dataclass
class Design:
    """The resolved inputs of one design and everything the stages add to it."""

    spec: Spec
    resin: Material
    silicone: Silicone
    actuator: Actuator | None  # None for a lattice-only design
    lattice: LatticeGeometry
    tolerance_mm: float
    parts: tuple[str, ...]
    fidelity: str
    target: str
    solved: dict[str, Any] = field(default_factory=dict)  # report.json's form of `solution`
    solution: Solution | None = None  # what the later stages read (typed, not the JSON)
    actuation: ActuationResult | BodyActuation | None = None  # BodyActuation: zones
    lattice_mesh: LatticeMesh | None = None
    mold: MoldParts | None = None
    checks: list[dict[str, Any]] = field(default_factory=list)  # report.json's rows
    # each printed part's mesh checks (dasper.cad.checks.check_mesh), typed, by part name:
    # what the plate advice reads (the rows above are their report form, never read back)
    mesh_checks: dict[str, list[CheckResult]] = field(default_factory=dict)
    notes: list[str] = field(default_factory=list)
    timings_s: dict[str, float] = field(default_factory=dict)
    files: dict[str, int] = field(default_factory=dict)
    mold_summary: dict[str, Any] | None = None
    lattice_file: Path | None = None
    calibration: Calibration | None = None  # from [materials] calibration
    profile: ProfileSolution | None = None  # of a profile target ([target] profile)

    def to_json(self) -> dict[str, Any]:
        """report.json's object (`report_dict`): inputs, solved values, checks, timings."""
        return report_dict(self)


def versions() -> dict[str, str]:
    """Python's and each dependency's version, for the report."""
    from importlib import metadata  # ~40 ms (email, calendar): only the report needs it

    out = {"python": platform.python_version()}
    for pkg in ("dasper", "numpy", "scipy", "manifold3d", "trimesh", "click", "matplotlib"):
        try:
            out[pkg] = metadata.version(pkg)
        except metadata.PackageNotFoundError:
            out[pkg] = "not installed"
    return out


def finite_json(value: Any) -> Any:
    """JSON cannot hold inf/nan: write them as null (and say so in the key's doc)."""
    if isinstance(value, float) and not math.isfinite(value):
        return None
    if isinstance(value, dict):
        return {k: finite_json(v) for k, v in value.items()}
    if isinstance(value, (list, tuple)):
        return [finite_json(v) for v in value]
    return value


def report_dict(design: Design) -> dict[str, Any]:
    """Everything report.json holds: inputs, solved values, checks, timings, versions."""
    act = dataclasses.asdict(design.actuator) if design.actuator is not None else None
    states = ([s.to_dict() for s in design.actuation.states]
              if design.actuation is not None else [])
    data = {
        "name": design.spec.name,
        "spec_source": design.spec.source,
        "inputs": {(k or "top"): v for k, v in design.spec.values.items()},
        "inputs_given": sorted(design.spec.given),
        "materials": {"resin": dataclasses.asdict(design.resin),
                      "silicone": dataclasses.asdict(design.silicone)},
        "printer": {"name": FORM3.name, "tolerance_mm": design.tolerance_mm},
        "actuator": act,
        "lattice": dataclasses.asdict(design.lattice),
        "solved": design.solved,
        "states": states,
        "checks": design.checks,
        "notes": design.notes,
        "model_state": model_state(design),
        "timings_s": design.timings_s,
        "versions": versions(),
    }
    if design.lattice_mesh is not None:
        m = design.lattice_mesh
        data["lattice_mesh"] = {"triangles": m.triangles, "volume_mm3": m.volume_mm3,
                                "resin_volume_mL": m.volume_mm3 / 1000.0,
                                "genus": m.expected_genus,
                                "predicted_deviation_mm": m.predicted_deviation_mm}
    if design.mold_summary is not None:
        data["mold"] = {k: v for k, v in design.mold_summary.items() if k != "checks"}
    from dasper.calibration_use import design_section

    data["calibration"] = design_section(design)
    return finite_json(data)


def graded_zones(design: Design) -> list[tuple[str, float, float]]:
    """(name, d1, d2) of each zone of a graded lattice; [] for a uniform one."""
    prof = design.profile
    if prof is None or prof.length is None:
        return []
    return [(z.name, z.d1_mm, z.d2_mm) for z in prof.length.zones]


def warning_groups(design: Design) -> list[Any]:
    """Every kind of warning of the design's actuation states, each once, in order of first
    appearance (dasper.model.states.WarningGroup)."""
    if design.actuation is None:
        return []
    from dasper.model.states import group_warnings

    return group_warnings(design.actuation.states)


def model_state(design: Design) -> dict[str, Any]:
    """report.json's "model_state": `valid` false when an actuation state is invalid (far
    outside what the model describes: exit code 1), and each kind of warning once, the
    invalidating ones and the cautions apart (dasper.model.states.model_state)."""
    from dasper.model.states import model_state as of_states

    return of_states(design.actuation.states if design.actuation is not None else ())


def write_json(path: Path, data: dict[str, Any]) -> None:
    path.write_text(json.dumps(data, indent=2, allow_nan=False, default=str) + "\n")
