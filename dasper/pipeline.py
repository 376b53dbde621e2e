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

from cad.lattice import solid_surface
from dasper.design_record import Design
from dasper.errors import InputError, interruptible, numerical
from dasper.spec import Spec, target_kind
from model.constants import PAPER, RESINS, SILICONES, Material, Silicone
from model.fidelity import (
    closed_form_warnings,
    defect_correction,
    estimate_stiffness,
    stiffness_band,
)
from model.geometry import Actuator, LatticeGeometry
from model.stiffness import UnreachableTarget, diameter_for_stiffness_mm, lattice_stiffness


class DesignError(InputError):
    """Bad input or an unreachable target found while running a design (exit code 2)."""


# ---------------------------------------------------------------------------------------------
# resolving the spec


def _materials(spec: Spec) -> tuple[Material, Silicone]:
    m = spec.values["materials"]
    resin = RESINS[m["resin"]]
    changes: dict[str, Any] = {}
    if m["resin_E_MPa"] is not None:
        changes.update(E_Pa=m["resin_E_MPa"] * 1e6, E_source="spec override")
    if m["resin_poisson"] is not None:
        changes.update(poisson=m["resin_poisson"], poisson_source="spec override")
    resin = dataclasses.replace(resin, **changes) if changes else resin
    silicone = SILICONES[m["silicone"]]
    if m["silicone_C1_kPa"] is not None:
        silicone = dataclasses.replace(silicone, C1_Pa=m["silicone_C1_kPa"] * 1e3,
                                       C1_source="spec override")
    return resin, silicone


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
    from dasper.calibration_use import design_materials

    calibration, resin, silicone = design_materials(spec, *_materials(spec))
    kind = target_kind(spec)
    t = spec.values["target"]
    parts = tuple(spec.values["output"]["parts"])
    lattice_only = _lattice_only(spec)
    if lattice_only and "mold" in parts:
        raise DesignError("[output].parts: a lattice-only design ([lattice].layers given) has no "
                          "actuator to mold; use parts = [\"lattice\"]")
    if kind == "bending" and lattice_only:
        raise DesignError("[target]: a bending target needs an actuator; remove [lattice].layers")
    solved: dict[str, Any] = {"target": kind}
    fidelity = spec.get("simulation", "fidelity")
    placeholder = 1.0

    def lattice_of(d1: float, d2: float) -> LatticeGeometry:
        return _lattice_geometry(spec, None if lattice_only else _actuator(spec, d1, d2), d1, d2)

    profile = None
    try:
        if kind == "profile":  # issue 15: a bend over pressure or a shape along the length
            from dasper.profile_design import resolve_spec_profile

            with numerical("[target] profile", ArithmeticError):
                profile = resolve_spec_profile(spec, _actuator(spec, PAPER.d1_mm, PAPER.d2_mm),
                                               silicone, resin, DesignError)
            d1, d2 = profile.actuator.d1_mm, profile.actuator.d2_mm
            solved["profile"] = profile.summary()
        elif kind == "diameters":
            # a diameter not given keeps DAS-PER A's (docs/spec.md "Target")
            d1 = t["d1_mm"] if t["d1_mm"] is not None else PAPER.d1_mm
            d2 = t["d2_mm"] if t["d2_mm"] is not None else PAPER.d2_mm
        elif kind in ("stiffness", "half-stiffness"):
            geo = lattice_of(placeholder, placeholder)
            args = (geo.radius_mm, geo.alpha_deg, geo.layers, resin)

            def closed_inverse(scale: tuple[float, float]) -> tuple[float, float]:
                if kind == "stiffness":
                    d = float(diameter_for_stiffness_mm(
                        t["stiffness_N_per_m"] / (0.5 * sum(scale)), *args, q=4))
                    return d, d
                k1, k2 = t["half_stiffness_N_per_m"]
                return (float(diameter_for_stiffness_mm(k1 / scale[0], *args, q=2)),
                        float(diameter_for_stiffness_mm(k2 / scale[1], *args, q=2)))

            with numerical(f"[simulation].fidelity {fidelity} defect correction",
                           ArithmeticError):
                fixed = defect_correction(closed_inverse, lattice_of, resin, fidelity,
                                          surface=solid_surface)
            d1, d2 = fixed.d1_mm, fixed.d2_mm
        else:
            from model.inverse import inverse_design

            fixed_side, fixed_d = t["fixed_side"], t["fixed_d_mm"]
            act0 = _actuator(spec, fixed_d, fixed_d)
            fixed_d_arg = {}
            two = t["tip_mm"] is not None or t["elongation_mm"] is not None
            if not two:
                fixed_d_arg = {"d1_mm": fixed_d} if fixed_side == 1 else {"d2_mm": fixed_d}
            found: dict[str, Any] = {}

            def closed_inverse(scale: tuple[float, float]) -> tuple[float, float]:
                try:
                    found["inv"] = inverse_design(
                        t["pressure_kPa"], bend_angle_deg=t["bend_angle_deg"],
                        bend_radius_mm=t["bend_radius_mm"], elongation_mm=t["elongation_mm"],
                        tip_mm=t["tip_mm"], actuator=act0, silicone=silicone, resin=resin,
                        stiffer_side=fixed_side, stiffness_scale=scale,
                        lattice_law=spec.get("simulation", "lattice_law"), **fixed_d_arg)
                except UnreachableTarget:
                    raise
                except ValueError as exc:  # its checks of the targets and fixed diameter
                    raise DesignError(f"[target]: {exc}") from None
                return found["inv"].d1_mm, found["inv"].d2_mm

            with numerical(f"[simulation].fidelity {fidelity} defect correction",
                           ArithmeticError):
                defect_correction(closed_inverse, lattice_of, resin, fidelity,
                                  surface=solid_surface)
            d1, d2 = found["inv"].d1_mm, found["inv"].d2_mm
            solved["inverse"] = found["inv"].to_dict()
    except UnreachableTarget as exc:
        raise DesignError(f"[target]: {exc}") from None
    actuator = None if lattice_only else _actuator(spec, d1, d2)
    if profile is not None:
        actuator = profile.actuator  # the zones set the length
    lattice = _lattice_geometry(spec, actuator, d1, d2)
    # the frame and solid methods' failures are numerical (their own types, and the solid's
    # ArithmeticError when no interior is usable); the model's limits, not the input's
    with numerical(f"[simulation].fidelity {fidelity}", ArithmeticError):
        stiff = estimate_stiffness(lattice, resin, fidelity, surface=solid_surface)
    closed = lattice_stiffness(d1, d2, lattice.radius_mm, lattice.alpha_deg, lattice.layers,
                               resin)
    solved.update({
        "d1_mm": d1, "d2_mm": d2,
        "stiffness_N_per_m": stiff.stiffness_N_per_m,
        "half_stiffness_N_per_m": list(stiff.half_stiffness_N_per_m),
        "closed_form_stiffness_N_per_m": closed.stiffness_N_per_m,
        "closed_form_half_stiffness_N_per_m": list(closed.half_stiffness_N_per_m),
        "stiffness_band_N_per_m": stiffness_band(lattice, resin),
        "radius_mm": lattice.radius_mm, "layers": lattice.layers,
        "alpha_requested_deg": (spec.get("actuator", "alpha_deg") if actuator is not None
                                else lattice.alpha_deg),
        "alpha_used_deg": lattice.alpha_deg, "length_mm": lattice.length_mm,
        "layer_spacing_mm": lattice.layer_spacing_mm,
        "slit_mm": lattice.slit_mm(),
        "stiffness_method": fidelity,
        "stiffness_detail": stiff.detail,
        "stiffness_runtime_s": stiff.runtime_s,
        "stiffness_scale": [f / c for f, c in zip(stiff.half_stiffness_N_per_m,
                                                 closed.half_stiffness_N_per_m, strict=True)],
    })
    notes = [f"stiffness: {w}" for w in closed_form_warnings(lattice)]
    if fidelity != "closed-form":
        notes = [f"stiffness by {fidelity}: {stiff.stiffness_N_per_m:.4g} N/m against the closed "
                 f"form's {closed.stiffness_N_per_m:.4g} N/m"]
        notes += [f"stiffness: {w}" for w in stiff.warnings]
    return Design(spec=spec, resin=resin, silicone=silicone, actuator=actuator, lattice=lattice,
                  tolerance_mm=spec.get("printer", "tolerance_mm"), parts=parts,
                  fidelity=fidelity, target=kind, solved=solved, notes=notes, profile=profile,
                  calibration=calibration)


# ---------------------------------------------------------------------------------------------
# stages


def stage_simulate(design: Design) -> None:
    """Actuation over the spec's pressures (actuator designs only)."""
    if design.actuator is None:
        design.notes.append("lattice-only design: no actuation model (no silicone body)")
        return
    from model.actuation import simulate

    if design.profile is not None and design.profile.length is not None:
        from dasper.profile_design import body_actuation

        design.actuation = body_actuation(design.profile,
                                          design.spec.get("simulation", "pressures_kPa"))
        design.notes += [f"actuation: {w}" for w in design.actuation.warnings]
        return
    result = simulate(design.actuator, design.spec.get("simulation", "pressures_kPa"),
                      design.silicone, design.resin,
                      stiffness_scale=tuple(design.solved["stiffness_scale"]),
                      lattice_law=design.spec.get("simulation", "lattice_law"))
    design.actuation = result
    for w in result.warnings:
        design.notes.append(f"actuation: {w}")
    if not result.converged:
        bad = [s.pressure_kPa for s in result.states if not s.converged]
        design.notes.append(f"actuation: the solver did not converge at {bad} kPa")


def stage_lattice(design: Design, out: Path) -> None:
    """Build, check and export the internal structure."""
    if "lattice" not in design.parts:
        return
    from cad.checks import slit_check
    from cad.exchange import export_lattice
    from cad.lattice import build_lattice, check_fits_actuator, check_printable

    end_rings = design.spec.get("lattice", "end_rings")
    try:
        check_printable(design.lattice, end_rings)
        if design.actuator is not None:
            check_fits_actuator(design.lattice, design.actuator, end_rings)
    except ValueError as exc:
        raise DesignError(f"lattice: {exc}") from None
    if design.profile is not None:  # a graded lattice for zones, None otherwise
        from dasper.profile_design import build_profile_lattice

        try:
            mesh = build_profile_lattice(design.profile, design.tolerance_mm, end_rings)
        except ValueError as exc:
            raise DesignError(f"lattice: {exc}") from None
    if design.profile is None or mesh is None:
        from dasper.calibration_use import cad_geometry

        # the CAD strands: the solved (as-printed) ones less the calibration's diameter offset
        mesh = build_lattice(cad_geometry(design.lattice, design.calibration,
                                          design.spec.get("materials", "resin")),
                             design.tolerance_mm, end_rings)
    design.lattice_mesh = mesh
    path = out / "internal_structure.stl"
    export_lattice(path, mesh, resin=design.resin.name)
    design.checks.append({"part": "internal_structure", **_check_dict(slit_check(design.lattice))})
    design.lattice_file = path


def stage_checks(design: Design) -> None:
    """The lattice's printability checks, on the file as the printer sees it: read back, where
    coincident vertices merge (the mold's own checks ran with its build)."""
    if design.lattice_file is None:
        return
    from cad.checks import check_mesh
    from cad.exchange import read_surface

    material = design.spec.get("materials", "resin")
    for c in check_mesh(read_surface(design.lattice_file), material=material):
        design.checks.append({"part": "internal_structure", **_check_dict(c)})


def stage_mold(design: Design, out: Path) -> None:
    if "mold" not in design.parts or design.actuator is None:
        return
    from molds.mold import build_mold, check_mold, summary, write_mold

    try:
        parts = build_mold(design.actuator, tolerance_mm=design.tolerance_mm,
                           lattice=design.lattice_mesh,
                           silicone=design.spec.get("materials", "silicone"))
    except ValueError as exc:
        raise DesignError(f"mold: {exc}") from None
    design.mold = parts
    checks = check_mold(parts)
    # the report lays one plate per resin; the section picture is drawn beside the checks
    write_mold(parts, out, checks, plate=False, section=False)
    design.mold_summary = summary(parts, checks)
    for c in checks:
        design.checks.append({"part": "mold", **_check_dict(c)})


def _check_dict(c: Any) -> dict[str, Any]:
    """A report.json check row: part, name, status ("pass" | "warn" | "fail"), value, limit,
    unit, source, detail, axis (cad.checks.CheckResult.to_dict; the first seven keys stable)."""
    return c.to_dict()


# ---------------------------------------------------------------------------------------------
# running it


STAGES = ("solve", "simulate", "lattice", "mold", "checks", "report")


def run_design(spec: Spec, out_dir: Path, force: bool = False,
               progress: Callable[[str], None] | None = None) -> Design:
    """Run every stage and move the finished folder to `out_dir`; return the design."""
    from cad.exchange import OutputExistsError, staged_folder

    say = progress or (lambda _msg: None)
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
    from dasper.report import pictures, write_report_files

    design = _timed(None, "solve", say, resolve, spec)
    _timed(design, "simulate", say, stage_simulate, design)
    # the pictures are drawn in a forked child while the lattice, the mold and the checks run
    # here (dasper/background.py): the plots of the solved design at once, the parts and the
    # mold section when the mold stage sends their meshes
    background = Background(lambda inbox: pictures(design, work, inbox))
    try:
        _timed(design, "lattice", say, stage_lattice, design, work)
        _timed(design, "mold", say, _mold_then_pictures, design, work, background)
        _timed(design, "checks", say, stage_checks, design)
        data = _timed(design, "report", say, _report, design, work, background)
    except BaseException:  # an error or Ctrl-C here: the child stops before the clean-up
        background.cancel()
        raise
    # the report stage cannot time itself: write its files again with its own time
    data["timings_s"] = dict(design.timings_s)
    write_report_files(design, work, data)
    for p in sorted(work.iterdir()):
        design.files[p.name] = p.stat().st_size
    return design


def _mold_then_pictures(design: Design, work: Path, background: Any) -> None:
    from dasper.report import picture_inputs

    stage_mold(design, work)
    background.send(picture_inputs(design))


def _report(design: Design, work: Path, background: Any) -> dict[str, Any]:
    """The plates (here: the child has the longer line), then wait for the pictures (their
    error, if any, is raised here), then report.md and report.json."""
    from dasper.report import write_plates, write_report

    plates = write_plates(design, work)
    # the background job's own time: it ran beside lattice, mold and checks
    design.timings_s["pictures"] = background.result()
    return write_report(design, work, plates)


def exit_code(design: Design) -> int:
    """0: done; 1: done, but a printability check failed (the report says which)."""
    return 1 if any(c.get("status") == "fail" for c in design.checks) else 0
