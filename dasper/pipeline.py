"""Design to print: spec -> solve -> lattice -> mold -> checks -> report, written atomically.

Each stage is a function of the previous stages' results; `run_design` times them, reports
progress, and writes every file into a temporary folder beside the destination that is moved
into place only when everything has succeeded (a failure leaves no partial folder).
"""

from __future__ import annotations

import dataclasses
import time
from collections.abc import Callable
from pathlib import Path
from typing import Any

from dasper.calibration_use import spec_calibration_path
from dasper.design_record import Design, warning_groups
from dasper.errors import DasperError, InputError, interruptible, numerical
from dasper.law_range import SPEC_NAMES
from dasper.model.constants import PAPER
from dasper.model.geometry import Actuator, LatticeGeometry
from dasper.solve import Materials, Problem, Target, resolve_materials, solve
from dasper.spec import Spec, target_kind


class DesignError(InputError):
    """Bad input or an unreachable target found while running a design (exit code 2)."""


# ---------------------------------------------------------------------------------------------
# resolving the spec


def _materials(spec: Spec) -> Materials:
    m = spec.values["materials"]
    return Materials(resin=m["resin"], silicone=m["silicone"], resin_E_MPa=m["resin_E_MPa"],
                     resin_poisson=m["resin_poisson"], silicone_C1_kPa=m["silicone_C1_kPa"],
                     calibration_file=spec_calibration_path(m.get("calibration"), spec.source),
                     override_source="spec override",
                     override_names=("[materials].resin_E_MPa", "[materials].resin_poisson"),
                     calibration_name="[materials].calibration")


def _target(spec: Spec, kind: str) -> Target:
    """The service's target of a [target] table (not a profile)."""
    t = spec.values["target"]
    if kind == "diameters":
        # a diameter not given keeps DAS-PER A's (docs/spec.md "Target")
        return Target("diameters", d1_mm=t["d1_mm"] if t["d1_mm"] is not None else PAPER.d1_mm,
                      d2_mm=t["d2_mm"] if t["d2_mm"] is not None else PAPER.d2_mm)
    if kind == "stiffness":
        return Target("stiffness", stiffness_N_per_m=t["stiffness_N_per_m"])
    if kind == "half-stiffness":
        k1, k2 = t["half_stiffness_N_per_m"]
        return Target("half-stiffness", half_stiffness_N_per_m=(k1, k2))
    fixed_side, fixed_d = t["fixed_side"], t["fixed_d_mm"]
    two = t["tip_mm"] is not None or t["elongation_mm"] is not None
    fixed = {} if two else {"d1_mm": fixed_d} if fixed_side == 1 else {"d2_mm": fixed_d}
    return Target("bending", pressure_kPa=t["pressure_kPa"], bend_angle_deg=t["bend_angle_deg"],
                  bend_radius_mm=t["bend_radius_mm"], elongation_mm=t["elongation_mm"],
                  tip_mm=None if t["tip_mm"] is None else tuple(t["tip_mm"]),
                  stiffer_side=fixed_side, **fixed)


def _actuator(spec: Spec, d1: float, d2: float) -> Actuator:
    a = spec.values["actuator"]
    try:
        return Actuator(Ris_mm=a["Ris_mm"], tis_mm=a["tis_mm"], alpha_deg=a["alpha_deg"],
                        L_mm=a["L_mm"], ri_mm=a["ri_mm"], ro_mm=a["ro_mm"], d1_mm=d1, d2_mm=d2,
                        cap_mm=a["cap_mm"])
    except ValueError as exc:
        raise DesignError(f"[actuator].{exc}") from None


def _lattice_only(spec: Spec) -> bool:
    return spec.values["lattice"]["layers"] is not None


def _lattice_geometry(spec: Spec, actuator: Actuator | None, d1: float, d2: float
                      ) -> LatticeGeometry:
    lat = spec.values["lattice"]
    if lat["layers"] is None:
        if actuator is None:
            raise DesignError("[lattice].layers or an [actuator] is needed for the lattice")
        try:
            return dataclasses.replace(actuator.lattice, d1_mm=d1, d2_mm=d2)
        except ValueError as exc:
            raise DesignError(f"[actuator] lattice: {exc}") from None
    radius = lat["radius_mm"] if lat["radius_mm"] is not None else spec.get("actuator", "Ris_mm")
    alpha = lat["alpha_deg"] if lat["alpha_deg"] is not None else spec.get("actuator",
                                                                          "alpha_deg")
    try:
        return LatticeGeometry(radius_mm=radius, alpha_deg=alpha, layers=lat["layers"],
                               d1_mm=d1, d2_mm=d2)
    except ValueError as exc:
        raise DesignError(f"[lattice].{exc}") from None


def resolve(spec: Spec) -> Design:
    """Stage 'solve': materials, geometry and the strand diameters that meet the target."""
    kind = target_kind(spec)
    parts = tuple(spec.values["output"]["parts"])
    lattice_only = _lattice_only(spec)
    if lattice_only and "mold" in parts:
        raise DesignError("[output].parts: a lattice-only design ([lattice].layers given) has no "
                          "actuator to mold; use parts = [\"lattice\"]")
    if kind == "bending" and lattice_only:
        raise DesignError("[target]: a bending target needs an actuator; remove [lattice].layers")
    fidelity = spec.get("simulation", "fidelity")
    materials = _materials(spec)
    profile = None
    if kind == "profile":  # a bend over pressure or a shape along the length
        from dasper.profile_solve import resolve_spec_profile

        _, resin, silicone = resolve_materials(materials)
        with numerical("[target] profile", ArithmeticError):
            profile = resolve_spec_profile(spec, _actuator(spec, PAPER.d1_mm, PAPER.d2_mm),
                                           silicone, resin, DesignError)
        act = profile.actuator  # the zones set the length
        target = Target("diameters", d1_mm=act.d1_mm, d2_mm=act.d2_mm)
        geometry: LatticeGeometry | Actuator = act
    else:
        target = _target(spec, kind)
        # a diameters target's own; else placeholders the solved ones replace (a bending
        # target's: the fixed one, which the inverse keeps where neither side is given)
        d0 = spec.values["target"]["fixed_d_mm"] if kind == "bending" else 1.0
        d1, d2 = d0, d0
        if target.d1_mm is not None and target.d2_mm is not None and kind == "diameters":
            d1, d2 = target.d1_mm, target.d2_mm
        actuator = None if lattice_only else _actuator(spec, d1, d2)
        lattice = _lattice_geometry(spec, actuator, d1, d2)  # its errors name the spec keys
        geometry = lattice if actuator is None else actuator
    problem = Problem(target, geometry, materials, fidelity,
                      spec.get("simulation", "lattice_law"), fidelity_name="[simulation].fidelity",
                      names=SPEC_NAMES)
    try:
        solution = solve(problem)
    except DasperError:
        raise
    except ValueError as exc:  # an UnreachableTarget, or the model's checks of the targets
        raise DesignError(f"[target]: {exc}") from None
    solved = solution.report_json()
    if profile is not None:
        solved = {"target": "profile", "profile": profile.summary(),
                  **{k: v for k, v in solved.items() if k != "target"}}
    if fidelity == "closed-form":
        notes = [f"stiffness: {w}" for w in solution.warnings]
    else:
        stiff, closed = solution.stiffness, solution.closed_form
        notes = [f"stiffness by {fidelity}: {stiff.stiffness_N_per_m:.4g} N/m against the closed "
                 f"form's {closed.stiffness_N_per_m:.4g} N/m"]
        notes += [f"stiffness: {w}" for w in solution.warnings]
    return Design(spec=spec, resin=solution.resin, silicone=solution.silicone,
                  actuator=solution.actuator, lattice=solution.lattice,
                  tolerance_mm=spec.get("printer", "tolerance_mm"), parts=parts,
                  fidelity=fidelity, target=kind, solved=solved, solution=solution,
                  notes=notes, profile=profile, calibration=solution.calibration)


# ---------------------------------------------------------------------------------------------
# stages


def stage_simulate(design: Design) -> None:
    """Actuation over the spec's pressures (actuator designs only)."""
    if design.actuator is None:
        design.notes.append("lattice-only design: no actuation model (no silicone body)")
        return
    from dasper.model.actuation import simulate

    if design.profile is not None and design.profile.length is not None:
        from dasper.profile_solve import body_actuation

        design.actuation = body_actuation(design.profile,
                                          design.spec.get("simulation", "pressures_kPa"))
        design.notes += actuation_notes(design.actuation)
        return
    assert design.solution is not None  # resolve() sets it
    result = simulate(design.actuator, design.spec.get("simulation", "pressures_kPa"),
                      design.silicone, design.resin,
                      stiffness_scale=design.solution.stiffness_scale,
                      lattice_law=design.spec.get("simulation", "lattice_law"))
    design.actuation = result
    design.notes += actuation_notes(result)


def actuation_notes(result: Any) -> list[str]:
    """The notes of a sweep: each caution once, grouped by kind with its count, pressures and
    extreme value, then the design's own cautions. The invalid states are not notes: they are
    `invalid_states`, printed on stderr and at the top of report.md."""
    from dasper.model.states import group_warnings

    per_state = {f"{s.pressure_kPa:g} kPa: {w}" for s in result.states for w in s.warnings}
    groups = [g.line() for g in group_warnings(result.states) if not g.invalid]
    own = [w for w in result.warnings if w not in per_state]
    return [f"actuation: {w}" for w in (*groups, *own)]


def invalid_states(design: Design) -> list[Any]:
    """The kinds of warning that make an actuation state invalid (exit code 1)."""
    return [g for g in warning_groups(design) if g.invalid]


def stage_lattice(design: Design, out: Path) -> None:
    """Build, check and export the internal structure."""
    if "lattice" not in design.parts:
        return
    from dasper.cad.checks import slit_check
    from dasper.cad.exchange import export_lattice
    from dasper.cad.lattice import check_fits_actuator, check_printable

    end_rings = design.spec.get("lattice", "end_rings")
    try:
        check_printable(design.lattice, end_rings)
        if design.actuator is not None:
            check_fits_actuator(design.lattice, design.actuator, end_rings)
    except ValueError as exc:
        raise DesignError(f"lattice: {exc}") from None
    mesh = design.lattice_mesh = lattice_mesh(design, design.tolerance_mm)
    path = out / "internal_structure.stl"
    export_lattice(path, mesh, resin=design.resin.name)
    design.checks.append({"part": "internal_structure", **_check_dict(slit_check(design.lattice))})
    design.lattice_file = path


def stage_mold(design: Design) -> list[Any]:
    """Build the mold and run its checks but the STL round trip (which the checks' job runs:
    dasper/design_checks.py); returns their rows, which `stage_checks` completes."""
    if "mold" not in design.parts or design.actuator is None:
        return []
    from dasper.molds.checks import check_mold
    from dasper.molds.mold import build_mold

    try:
        parts = build_mold(design.actuator, tolerance_mm=design.tolerance_mm,
                           lattice=design.lattice_mesh,
                           silicone=design.spec.get("materials", "silicone"))
    except ValueError as exc:
        raise DesignError(f"mold: {exc}") from None
    design.mold = parts
    return check_mold(parts, round_trip=False)


def lattice_mesh(design: Design, tolerance_mm: float) -> Any:
    """The design's lattice (graded for a zones profile) at this chordal tolerance; a
    DesignError for a zone or transition that would not print."""
    from dasper.cad.lattice import build_lattice

    end_rings = design.spec.get("lattice", "end_rings")
    if design.profile is not None:  # a graded lattice for zones, None otherwise
        from dasper.profile_solve import build_profile_lattice

        try:
            mesh = build_profile_lattice(design.profile, tolerance_mm, end_rings)
        except ValueError as exc:
            raise DesignError(f"lattice: {exc}") from None
        if mesh is not None:
            return mesh
    from dasper.calibration_use import cad_geometry

    # the CAD strands: the solved (as-printed) ones less the calibration's diameter offset
    return build_lattice(cad_geometry(design.lattice, design.calibration,
                                      design.spec.get("materials", "resin")),
                         tolerance_mm, end_rings)


#: the chordal tolerance of the lattice drawn in parts.png: half a pixel there at DAS-PER A's
#: scale (~0.2 mm a pixel), where the printed one's 0.025 mm shows no difference; a third of
#: its triangles, so the picture draws in less time than the rebuild costs here
PICTURE_TOLERANCE_MM = 0.1


def picture_lattice(design: Design) -> Any:
    """A coarser build of the lattice for the parts picture, or the printed one where that is
    as coarse or the coarser build fails (it is only a picture)."""
    built = design.lattice_mesh
    if built is None or design.tolerance_mm >= PICTURE_TOLERANCE_MM:
        return built
    try:
        return lattice_mesh(design, PICTURE_TOLERANCE_MM)
    except (ValueError, RuntimeError, DasperError):  # the coarser mesh refused
        return built


def stage_checks(design: Design, out: Path, mold_rows: list[Any], checker: Any) -> float:
    """The checks' job's results (the lattice's printability checks on its file read back,
    where coincident vertices merge, and the mold parts' STL round trip) joined to the mold's
    own rows; then the mold's files, whose mold.json lists every mold check. Returns the
    job's own time (s)."""
    answer = checker.result()
    design.mesh_checks.update(answer["mesh"])
    if design.mold is not None:
        from dasper.molds.checks import with_round_trip
        from dasper.molds.files import summary, write_mold

        checks = with_round_trip(mold_rows, answer["round_trip"])
        # the report lays one plate per resin; the section picture is drawn beside the checks
        write_mold(design.mold, out, checks, plate=False, section=False)
        design.mold_summary = summary(design.mold, checks)
        design.checks += [{"part": "mold", **_check_dict(c)} for c in checks]
    for c in design.mesh_checks.get("internal_structure", []):
        design.checks.append({"part": "internal_structure", **_check_dict(c)})
    return float(answer["seconds"])


def _check_dict(c: Any) -> dict[str, Any]:
    """A report.json check row: part, name, status ("pass" | "warn" | "fail"), value, limit,
    unit, source, detail, axis (dasper.cad.checks.CheckResult.to_dict; the first seven keys
    stable)."""
    return c.to_dict()


# ---------------------------------------------------------------------------------------------
# running it


STAGES = ("solve", "simulate", "lattice", "mold", "checks", "report")


def run_design(spec: Spec, out_dir: Path, force: bool = False,
               progress: Callable[[str], None] | None = None) -> Design:
    """Run every stage and move the finished folder to `out_dir`; return the design."""
    from dasper.cad.exchange import OutputExistsError, staged_folder

    say = progress or (lambda _msg: None)
    note = spec.empty_note()
    if note is not None:  # an empty spec file builds the default: said, not silent
        say(note)
    try:
        # written in a temporary folder beside out_dir, renamed into place only when every
        # stage has succeeded; the rename is exclusive: without --force nothing is replaced,
        # also not a folder another run finished meanwhile
        with staged_folder(Path(out_dir), force=force) as work:
            design = _run_stages(spec, work, say)
    except OutputExistsError as exc:
        raise DesignError(str(exc)) from None
    return design


def _timed(design: Design | None, name: str, say: Callable[[str], None], fn: Callable,
           *args: Any) -> Any:
    index = STAGES.index(name) + 1
    say(f"[{index}/{len(STAGES)}] {name} ...")
    t0 = time.perf_counter()
    with interruptible():  # Ctrl-C stops a stage within a second (dasper/errors.py)
        value = fn(*args)
    dt = time.perf_counter() - t0
    target = design if design is not None else value
    target.timings_s[name] = dt
    say(f"[{index}/{len(STAGES)}] {name} done in {dt:.2f} s")
    return value


def _run_stages(spec: Spec, work: Path, say: Callable[[str], None]) -> Design:
    from dasper.background import Background
    from dasper.cad.exchange import BOOKKEEPING
    from dasper.design_checks import mesh_checks
    from dasper.report import pictures, write_report_files

    design = _timed(None, "solve", say, resolve, spec)
    _timed(design, "simulate", say, stage_simulate, design)
    # the pictures are drawn in a forked child while the lattice, the mold and the checks run
    # here (dasper/background.py): the plots of the solved design at once, the parts and the
    # mold section when the mold stage sends their meshes
    background = Background(lambda inbox: pictures(design, work, inbox))
    checker = None
    try:
        # the mesh checks (trimesh) in a second child: it loads trimesh while the lattice is
        # built, checks the lattice's file while the mold is, then the mold's parts
        checker = Background(lambda inbox: mesh_checks(design, inbox))
        _timed(design, "lattice", say, stage_lattice, design, work)
        checker.send(design.lattice_file)
        mold_rows = _timed(design, "mold", say, _mold_then_children, design, background,
                           checker)
        job_s = _timed(design, "checks", say, stage_checks, design, work, mold_rows, checker)
        design.timings_s["checks"] = job_s  # the job's own time: it ran beside the mold stage
        data = _timed(design, "report", say, _report, design, work, background)
    except BaseException:  # an error or Ctrl-C here: the children stop before the clean-up
        background.cancel()
        if checker is not None:
            checker.cancel()
        raise
    # the report stage cannot time itself: write its files again with its own time
    data["timings_s"] = dict(design.timings_s)
    write_report_files(design, work, data)
    for p in sorted(work.iterdir()):
        if p.name not in BOOKKEEPING:  # the folder's bookkeeping (cad/exchange.py), no output
            design.files[p.name] = p.stat().st_size
    return design


def _mold_then_children(design: Design, background: Any, checker: Any) -> list[Any]:
    from dasper.design_checks import check_inputs
    from dasper.report import picture_inputs

    rows = stage_mold(design)
    checker.send(check_inputs(design))
    background.send(picture_inputs(design, picture_lattice(design)))
    return rows


def _report(design: Design, work: Path, background: Any) -> dict[str, Any]:
    """The plates (here: the child has the longer line), then wait for the pictures (their
    error, if any, is raised here), then report.md and report.json."""
    from dasper.html_report import write_html
    from dasper.report import write_plates, write_report

    plates = write_plates(design, work)
    # the background job's own time: it ran beside lattice, mold and checks
    design.timings_s["pictures"] = background.result()
    data = write_report(design, work, plates)
    write_html(design, work, data)  # the parts in 3D, the pictures, the checks: one page
    return data


def exit_code(design: Design) -> int:
    """0: done; 1: done, but a printability check failed or a model state is invalid (the
    report says which)."""
    failed = any(c.get("status") == "fail" for c in design.checks)
    return 1 if failed or invalid_states(design) else 0
