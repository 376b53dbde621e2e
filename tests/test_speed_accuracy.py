"""The speed/accuracy chart data: the solid reference is the finest converged P2 solve, and
every cheaper method is placed against it on the same lattice."""

import json

from benchmarks.speed_accuracy import RECORDS, solid_references, stiffness_points


def test_reference_is_the_finest_converged_p2():
    records = json.loads(RECORDS.read_text())
    refs = solid_references(records)
    assert refs
    for key, ref in refs.items():
        same = [r for r in records if r.get("order") == 2 and r.get("converged")
                and (r["R_mm"], r["alpha_deg"], r["layers"], r["d_mm"]) == key]
        assert ref["mesh_size_mm"] == min(r["mesh_size_mm"] for r in same)


def test_points_place_cheap_methods_against_the_solid():
    rows = stiffness_points(json.loads(RECORDS.read_text()), quick=True)
    methods = {r["method"].split(" ")[0] for r in rows}
    assert {"closed-form", "corrected", "frame", "solid"} <= methods
    for r in rows:
        if "(reference)" in r["method"]:
            assert r["error"] == 0
    # on every lattice measured the beam models are too soft, the corrected one less so
    by_lattice = {}
    for r in rows:
        by_lattice.setdefault(r["lattice"], {})[r["method"]] = r["error"]
    for errs in by_lattice.values():
        assert errs["closed-form"] < errs["corrected"] and errs["closed-form"] < 0
