"""Stiffness fidelities: the closed form's self-diagnosis, the corrected and frame estimates,
and the defect correction that carries a finer method into the inverse problems."""

import json

import pytest
from click.testing import CliRunner

from dasper.cli import main
from dasper.model.fidelity import (
    closed_form_warnings,
    defect_correction,
    estimate_stiffness,
    stiffness_band,
)
from dasper.model.geometry import LatticeGeometry
from dasper.model.stiffness import diameter_for_stiffness_mm

TABLE_II = LatticeGeometry(5.0, 15.0, 10, 1.11, 1.11)
SLENDER = LatticeGeometry(10.0, 45.0, 10, 0.6, 0.6)  # joint fraction 0.027


def test_closed_form_flags_dense_lattices_not_slender_ones():
    assert any("joint zones" in w for w in closed_form_warnings(TABLE_II))
    assert closed_form_warnings(SLENDER) == []
    # the lattice where the solid found the closed form least off (+20 %) is still flagged
    assert closed_form_warnings(LatticeGeometry(10.0, 30.0, 4, 1.0, 1.0))


@pytest.mark.parametrize("g", [TABLE_II, SLENDER, LatticeGeometry(7.5, 14.86, 16, 1.5, 2.0)])
def test_band_orders_the_methods(g):
    band = stiffness_band(g, "flexible-resin")
    frame = estimate_stiffness(g, fidelity="frame")
    # rigid joint cores only stiffen; the frame model shares the beam assumptions
    assert band["corrected_N_per_m"] > band["closed_form_N_per_m"]
    # ... within the clamped ends' effect (docs/model.md sec. 2: K_frame = 4 / (c (n - delta)),
    # delta 0.66 layers at alpha 45: 7 % at n 10)
    assert frame.stiffness_N_per_m == pytest.approx(band["closed_form_N_per_m"], rel=0.08)
    assert sum(frame.half_stiffness_N_per_m) == pytest.approx(frame.stiffness_N_per_m)


def test_corrected_refuses_where_joint_cores_meet():
    with pytest.raises(ValueError, match="rigid joint cores"):
        estimate_stiffness(LatticeGeometry(2.0, 3.0, 10, 1.0, 1.0), fidelity="corrected")


@pytest.mark.parametrize("fidelity", ["corrected", "frame"])
def test_defect_correction_hits_the_target_with_the_fine_method(fidelity):
    target = 25.0
    g = LatticeGeometry(5.0, 15.0, 10, 1.0, 1.0)

    def closed_inverse(scale):
        d = float(diameter_for_stiffness_mm(target / (0.5 * sum(scale)), 5.0, 15.0, 10))
        return d, d

    fixed = defect_correction(closed_inverse, lambda a, b: LatticeGeometry(5.0, 15.0, 10, a, b),
                              "flexible-resin", fidelity)
    k = estimate_stiffness(LatticeGeometry(5.0, 15.0, 10, fixed.d1_mm, fixed.d2_mm),
                           fidelity=fidelity).stiffness_N_per_m
    assert k == pytest.approx(target, rel=1e-3)
    assert 1 <= fixed.iterations <= 12
    assert (g.d1_mm, g.d2_mm) == (1.0, 1.0)  # the geometry itself is untouched


def test_cli_fidelity_and_band():
    res = CliRunner().invoke(main, ["solve", "--stiffness", "25", "--radius-mm", "5",
                                    "--layers", "10", "--fidelity", "corrected", "--json"])
    assert res.exit_code == 0, res.output
    out = json.loads(res.stdout)
    assert out["stiffness_method"] == "corrected"
    assert out["stiffness_N_per_m"] == pytest.approx(25, rel=1e-3)
    assert out["closed_form_stiffness_N_per_m"] < 25
    res = CliRunner().invoke(main, ["simulate", "--d1", "1.11", "--radius-mm", "5",
                                    "--layers", "10", "--calibration", "none"])
    assert "note: joint zones take 27%" in res.stdout and "band: closed form 6.923" in res.stdout


def test_solid_fidelity_solves_six_layers_and_repeats_the_middle_gaps(monkeypatch):
    """A long lattice is solved at SOLID_MAX_WHOLE_LAYERS; the missing layers are added in
    series with the middle gaps' compliance. The FE is replaced by a record here (its own
    checks live in test_solid.py), so this checks the bookkeeping exactly."""
    import dasper.model.solid as solid
    from dasper.model.fidelity import SOLID_MAX_WHOLE_LAYERS, solid_stiffness
    from dasper.model.stiffness import resolve_material

    asked = []
    gaps = (1e-3, 3e-3, 4e-3, 4e-3, 3e-3, 1e-3)  # m/N per gap, ends stiffened by the collars

    def surface(g, h):  # the caller's surface builder reaches the solve unchanged
        raise AssertionError("the fake solve builds no surface")

    def fake(g, material, *a, **k):
        assert k["surface"] is surface
        asked.append(g.layers)
        return solid.SolidResult(1 / sum(gaps), 1000, 1.0, 1.0, True, 1e-9, 1e-9, 2, 0.5, 1,
                                 1, "direct", 0, layer_compliance_m_per_N=gaps[:g.layers])

    monkeypatch.setattr(solid, "solid_stiffness_N_per_m", fake)
    mat = resolve_material("flexible-resin")
    k, detail = solid_stiffness(LatticeGeometry(5.0, 15.0, 10, 1.11, 1.11), mat, surface)
    assert asked == [SOLID_MAX_WHOLE_LAYERS] == [6]
    assert k == pytest.approx(1 / (sum(gaps) + 4 * 4e-3))
    assert "repeated to n 10" in detail
    k_short, _ = solid_stiffness(LatticeGeometry(5.0, 15.0, 4, 1.11, 1.11), mat, surface)
    assert asked[-1] == 4 and k_short == pytest.approx(1 / sum(gaps))


def test_corrected_form_says_where_the_solid_found_it_off():
    from dasper.model.fidelity import corrected_form_warnings

    assert "off by -13 %..+2 %" in corrected_form_warnings(SLENDER)[0]  # density 0.05
    mid = corrected_form_warnings(TABLE_II)  # density 0.55
    assert len(mid) == 1 and "-23 %..+47 %" in mid[0]
    dense = LatticeGeometry(5.0, 15.0, 10, 1.66, 1.66)  # density 0.82
    assert "only --fidelity solid" in corrected_form_warnings(dense)[0]
    assert "corrected form is also far off" in closed_form_warnings(dense)[-1]
    assert estimate_stiffness(dense, fidelity="corrected").warnings == tuple(
        corrected_form_warnings(dense))


def test_corrected_error_ranges_are_the_solid_records():
    """The ranges the corrected form's warnings quote are what the recorded solid solves give
    (benchmarks/results/results.json), band by band: the text cannot drift from the data."""
    import json

    from benchmarks.bench_solid import (
        MAT,
        interior_records,
        solid_reference,
        stiffness_falls_with_layers,
        summarize,
    )
    from benchmarks.speed_accuracy import RECORDS
    from dasper.model.correction import corrected_segment_compliance_m_per_N
    from dasper.model.fidelity import CORRECTED_ERROR_RANGES, corrected_band

    out = json.loads(RECORDS.read_text())
    summarize(out)
    interior = interior_records(out)
    errors = {band: [] for band in CORRECTED_ERROR_RANGES}
    for r in out:
        if r.get("part") != "fit-summary" or not stiffness_falls_with_layers(r):
            continue
        R, alpha, d = r["R_mm"], r["alpha_deg"], r["d_mm"]
        c_solid, _, _ = solid_reference(r, interior.get((R, alpha, d)))
        c_corr = float(corrected_segment_compliance_m_per_N(d, R, alpha, MAT.E_Pa, MAT.poisson))
        errors[corrected_band(LatticeGeometry(R, alpha, 10, d, d))].append(c_corr / c_solid - 1)
    for band, (lo, hi) in CORRECTED_ERROR_RANGES.items():
        assert (round(min(errors[band]), 2), round(max(errors[band]), 2)) == (lo, hi), band


def test_solid_fidelity_tries_the_next_length_when_one_does_not_mesh(monkeypatch):
    """TetGen fails on some lattice lengths and not the next (DAS-PER A: 6 layers); the solid
    estimate moves on to 7, then 5, then 8, and says which length it used."""
    import dasper.model.solid as solid
    from dasper.cad.lattice import solid_surface
    from dasper.model.fidelity import solid_stiffness
    from dasper.model.stiffness import resolve_material

    asked = []

    def fake(g, material, *a, **k):
        asked.append(g.layers)
        if g.layers in (6, 7):
            raise solid.SolidMeshError(f"no mesh at {g.layers}")
        gaps = (1e-3,) + (4e-3,) * (g.layers - 2) + (1e-3,)
        return solid.SolidResult(1 / sum(gaps), 1000, 1.0, 1.0, True, 1e-9, 1e-9, 2, 0.5, 1,
                                 1, "direct", 0, layer_compliance_m_per_N=gaps)

    monkeypatch.setattr(solid, "solid_stiffness_N_per_m", fake)
    mat = resolve_material("flexible-resin")
    k, detail = solid_stiffness(LatticeGeometry(7.5, 15.0, 16, 1.5, 2.0), mat, solid_surface)
    assert asked == [6, 7, 5]
    assert k == pytest.approx(1 / (2e-3 + 14 * 4e-3)) and "at 5 layers" in detail
    asked.clear()
    monkeypatch.setattr(solid, "solid_stiffness_N_per_m",
                        lambda g, *a, **k: (_ for _ in ()).throw(solid.SolidMeshError("x")))
    with pytest.raises(solid.SolidMeshError, match="no length of the lattice meshed"):
        solid_stiffness(LatticeGeometry(7.5, 15.0, 16, 1.5, 2.0), mat, solid_surface)


def test_corrected_error_on_unequal_halves_is_the_solid_records():
    """The range quoted for lattices with d1 != d2 is what the recorded solves give."""
    import json
    import re

    from benchmarks.bench_solid import asymmetric_table
    from benchmarks.speed_accuracy import RECORDS
    from dasper.model.fidelity import CORRECTED_ASYMMETRIC_RANGE, corrected_form_warnings

    rows = [line for line in asymmetric_table(json.loads(RECORDS.read_text())).splitlines()
            if re.match(r"\| \d", line)]
    errors = [float(line.split("|")[-2].strip().rstrip("%")) / 100 for line in rows]
    assert len(errors) == 2
    assert (round(min(errors), 2), round(max(errors), 2)) == CORRECTED_ASYMMETRIC_RANGE
    das_per_a = LatticeGeometry(7.5, 14.86, 16, 1.5, 2.0)
    assert "unequal halves" in corrected_form_warnings(das_per_a)[0]
    assert not any("unequal" in w for w in corrected_form_warnings(TABLE_II))


@pytest.fixture
def solid_recording(monkeypatch):
    """The solid FE replaced by 1.2 x the closed form (uniform layer gaps), recording the
    surface builder each call was handed; the estimate cache emptied before and after."""
    import dasper.model.fidelity as fidelity
    import dasper.model.solid as solid
    from dasper.model.stiffness import lattice_stiffness_N_per_m

    surfaces: list = []

    def fake(g, material, *a, **k):
        surfaces.append(k["surface"])
        K = 1.2 * sum(lattice_stiffness_N_per_m(d, g.radius_mm, g.alpha_deg, g.layers, material,
                                                q=2) for d in (g.d1_mm, g.d2_mm))
        gaps = (1 / (K * g.layers),) * g.layers
        return solid.SolidResult(K, 1000, 1.0, 1.0, True, 1e-9, 1e-9, 2, 0.5, 1, 1, "direct", 0,
                                 layer_compliance_m_per_N=gaps)

    monkeypatch.setattr(solid, "solid_stiffness_N_per_m", fake)
    fidelity._estimate_cached.cache_clear()
    yield surfaces
    fidelity._estimate_cached.cache_clear()


def test_dasper_hands_the_cad_surface_to_the_solid_fidelity(solid_recording):
    """model builds no geometry: `--fidelity solid` works because dasper passes cad's surface
    builder, in the CLI commands and in the design pipeline alike."""
    from dasper.cad.lattice import solid_surface
    from dasper.pipeline import resolve
    from dasper.spec import parse

    surfaces = solid_recording
    res = CliRunner().invoke(main, ["simulate", "--d1", "1.0", "--radius-mm", "5", "--layers",
                                    "4", "--fidelity", "solid", "--json"])
    assert res.exit_code == 0, res.output
    assert json.loads(res.stdout)["stiffness_method"] == "solid"
    assert surfaces and all(s is solid_surface for s in surfaces)
    surfaces.clear()
    res = CliRunner().invoke(main, ["solve", "--stiffness", "25", "--radius-mm", "5",
                                    "--layers", "4", "--fidelity", "solid", "--json"])
    assert res.exit_code == 0, res.output
    assert json.loads(res.stdout)["stiffness_N_per_m"] == pytest.approx(25, rel=1e-3)
    assert surfaces and all(s is solid_surface for s in surfaces)
    surfaces.clear()
    design = resolve(parse({"target": {"stiffness_N_per_m": 25.0},
                            "simulation": {"fidelity": "solid"}}))
    assert design.fidelity == "solid"
    assert surfaces and all(s is solid_surface for s in surfaces)


def test_solid_fidelity_without_a_surface_is_a_callers_bug():
    with pytest.raises(TypeError, match="needs surface="):
        estimate_stiffness(TABLE_II, fidelity="solid")
