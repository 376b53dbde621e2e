"""Hand-made mutations of the product, one at a time, against the tests that should catch
them (issue 11: "tests that fail when the product is wrong"). Run by hand, not in CI:

    python -m benchmarks.mutations              # every mutation (~10-20 min on 2 cores)
    python -m benchmarks.mutations -k cups -v   # those whose name contains "cups", verbose
    python -m benchmarks.mutations --check      # only: does every snippet still apply?

Each mutation replaces one exact snippet (which must occur once) in a fresh copy of the
working tree as git sees it (tracked files and new ones not ignored: git ls-files --cached
--others --exclude-standard, so a test file not yet committed runs too) in a temporary
folder, runs its test files there with `python -m pytest -x -q` (the copy first on sys.path,
so the mutant is what gets imported), and counts the mutant killed when pytest fails. Prints
each outcome and the kill rate; exits 1 if a mutation no longer applies (the code it mutates
has changed: update the snippet).
"""

from __future__ import annotations

import argparse
import os
import shutil
import subprocess
import sys
import tempfile
import time
from dataclasses import dataclass
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent


@dataclass(frozen=True)
class Mutation:
    name: str
    path: str
    old: str
    new: str
    tests: tuple[str, ...]


CHECKS_T = ("tests/test_cad_checks.py",)
MOLD_T = ("tests/test_molds.py",)
DESIGN_T = ("tests/test_design.py", "tests/test_cli_cad.py")
OVERRIDE_T = ("tests/test_overrides.py",)
EXIT_T = ("tests/test_exit_codes.py",)
BEHAVIOUR_T = ("tests/test_behaviours.py",)

MUTATIONS = [
    # issue 11's list
    # the pipeline's own lattice now holds placeholders the solve service replaces (a swap
    # there is an equivalent mutant): the diameters are set in dasper/solve.py's solve
    Mutation("d1 and d2 swapped where the solve service sets the diameters", "dasper/solve.py",
             "    geometry = _with_diameters(geometry, d1, d2)\n",
             "    geometry = _with_diameters(geometry, d2, d1)\n",
             (*OVERRIDE_T, *DESIGN_T)),
    Mutation("a target override drops the spec's whole [target] (issue 11's bug)",
             "dasper/spec.py",
             "    for (section, key), value in merged.items():\n",
             "    if new_kinds:\n        data.pop(\"target\", None)\n"
             "    for (section, key), value in merged.items():\n", OVERRIDE_T),
    Mutation("a swallowed Ctrl-C is not raised again inside a stage", "dasper/errors.py",
             "            if InterruptState.armed and InterruptState.requested:\n"
             "                _thread.interrupt_main()",
             "            if False:\n                _thread.interrupt_main()",
             ("tests/test_interrupt.py",)),
    Mutation("every ValueError is bad input again", "dasper/cli/exits.py",
             "            except Exception as exc:\n                kind = classify(exc)",
             "            except ValueError as exc:\n                from dasper.errors import "
             "InputError\n\n                raise InputError(str(exc)) from None"
             "\n            except Exception as exc:\n                kind = classify(exc)",
             EXIT_T),
    Mutation("overhang check always passes", "cad/checks.py",
             '"overhangs", PASS if area == 0 and minima == 0 else WARN,',
             '"overhangs", PASS,', CHECKS_T),
    Mutation("degenerate-face check always passes", "cad/checks.py",
             '"degenerate faces", PASS if n == 0 else WARN,', '"degenerate faces", PASS,',
             CHECKS_T),
    Mutation("spec default fixed_side 2 -> 1", "dasper/spec.py",
             '"fixed_side": Key("int", 2,', '"fixed_side": Key("int", 1,',
             ("tests/test_design.py",)),
    Mutation("pin with zero clearance (socket radius = pin radius)", "molds/layout.py",
             "socket_r=a.ri_mm + c_pin,", "socket_r=a.ri_mm,", MOLD_T),
    Mutation("Cowper's coefficient 6 nu -> 5 nu in the denominator", "model/stiffness.py",
             "return 6.0 * (1.0 + nu) / (7.0 + 6.0 * nu)",
             "return 6.0 * (1.0 + nu) / (7.0 + 5.0 * nu)", ("tests/test_stiffness.py",)),
    Mutation("circle tessellation one side more than needed", "cad/tessellation.py",
             "    n = max(MIN_SIDES, n)\n", "    n = max(MIN_SIDES, n) + 1\n",
             ("tests/test_cad_lattice.py",)),
    # checks forced to pass, or held to a wrong limit
    Mutation("self-intersection check always passes", "cad/checks.py",
             '"self-intersection", PASS if depth <= res.value else FAIL,',
             '"self-intersection", PASS,', CHECKS_T),
    Mutation("watertight check always passes", "cad/checks.py",
             'return _edge_rule("watertight", c.edge_stats[0],',
             'return _edge_rule("watertight", 0,', CHECKS_T),
    Mutation("winding check always passes", "cad/checks.py",
             'return _edge_rule("consistent winding", c.edge_stats[1],',
             'return _edge_rule("consistent winding", 0,', CHECKS_T),
    Mutation("one-body check accepts several bodies", "cad/checks.py",
             '"one body", PASS if bodies == 1 else FAIL,', '"one body", PASS if bodies >= 1 '
             'else FAIL,', CHECKS_T),
    Mutation("positive-volume check always passes", "cad/checks.py",
             '"positive volume", PASS if ok else FAIL,', '"positive volume", PASS,', CHECKS_T),
    Mutation("build volume compared with the largest limit on every axis", "cad/checks.py",
             "    if np.all(ext <= box):\n", "    if np.all(ext <= box.max()):\n", CHECKS_T),
    Mutation("wall thickness never fails", "cad/checks.py",
             "status = FAIL if tmin < fail_lim.value else", "status = FAIL if tmin < 0 else",
             CHECKS_T),
    Mutation("stands-upright check always passes", "cad/checks.py",
             '"stands upright", PASS if margin > 0 else WARN,', '"stands upright", PASS,',
             CHECKS_T),
    Mutation("cups check always passes", "cad/checks.py",
             "        status = FAIL if own > lim.value else PASS\n",
             "        status = PASS\n", CHECKS_T),
    Mutation("cup voxels with the winding sign flipped", "cad/mesh_queries.py",
             "sgn = -nz_sign[t_idx]", "sgn = nz_sign[t_idx]", CHECKS_T),
    Mutation("ray hits closer than 0.5 mm ignored", "cad/mesh_queries.py",
             "& (t > 1e-5) \\\n", "& (t > 0.5) \\\n", CHECKS_T),
    Mutation("worst status is always pass", "cad/checks.py",
             "    return max((r.status for r in results), key=_ORDER.__getitem__, default=PASS)",
             "    return PASS", CHECKS_T),
    Mutation("slit check always passes", "cad/checks.py",
             "status=PASS if slit >= limit else WARN,", "status=PASS,", CHECKS_T),
    Mutation("casting vs assembly volume always passes", "molds/checks.py",
             '"silicone volume: casting vs assembly", _ok(diff <= rel * v_sealed),',
             '"silicone volume: casting vs assembly", _ok(True),', MOLD_T),
    Mutation("collar seat gap always passes", "molds/checks.py",
             "_ok(abs(gap - c_seat) <= b_seat)", "_ok(True)", MOLD_T),
    Mutation("collar seats without clearance", "molds/layout.py",
             "seat_in, seat_out = ring_in - c_seat, ring_out + c_seat",
             "seat_in, seat_out = ring_in, ring_out", MOLD_T),
    Mutation("pin polygon with other sides than its socket", "molds/mold.py",
             "    n = sides_for(lay.socket_r, tol)  # same sides as the socket: the gap is "
             "uniform\n",
             "    n = sides_for(lay.socket_r, tol) + 4\n", MOLD_T),
    Mutation("key sockets never checked against the cavity", "molds/checks.py",
             "_ok(gap >= wall.value)", "_ok(True)", MOLD_T),
    Mutation("inner silicone cover always passes", "molds/checks.py",
             '"silicone cover lattice to air cavity", _ok(g_in >= c.cover_min),',
             '"silicone cover lattice to air cavity", _ok(True),', MOLD_T),
    Mutation("gap search shorter than the gap it looks for", "molds/checks.py",
             "        return 2.0 * nominal_mm + 4.0 * self.tol\n",
             "        return 0.5 * nominal_mm\n", MOLD_T),
    Mutation("overlap limit a million times too loose", "molds/checks.py",
             "    eps = 1e-6 * c.parts.lattice_volume_mm3\n",
             "    eps = 1e6 * c.parts.lattice_volume_mm3\n", MOLD_T),
    Mutation("closed-form casting volume forgets the lattice", "molds/measure.py",
             "    v -= parts.lattice_volume_mm3\n    return v\n", "    return v\n", MOLD_T),
    Mutation("mold part build volume never fails", "molds/checks.py",
             'out.append(build_volume_check(f"{name}: fits the {FORM3.name} build volume", ext))',
             'out.append(build_volume_check(f"{name}: fits the {FORM3.name} build volume", '
             "0 * ext))", MOLD_T),
    Mutation("self-intersection limit ten times the printer resolution", "cad/checks.py",
             '"self-intersection", PASS if depth <= res.value else FAIL,',
             '"self-intersection", PASS if depth <= 10 * res.value else FAIL,', CHECKS_T),
    Mutation("casting vs assembly held to 1e-6 relative (the false-failing tolerance)",
             "molds/checks.py", "    rel = 1e-9\n", "    rel = 1e-6\n", MOLD_T),
    Mutation("fit gaps held to 2 x tolerance (the loose bound before)", "molds/checks.py",
             "    return clearance_mm * tol / radius_mm + 1e-6\n",
             "    return 2.0 * tol\n", MOLD_T),
    Mutation("wall thickness warns only where it fails", "cad/checks.py",
             "    warn_val = max(c.printer.unsupported_wall_mm.value, "
             "STRANDS.min_diameter_mm.value)\n", "    warn_val = fail_lim.value\n", CHECKS_T),
    Mutation("design exits 0 although a check failed", "dasper/pipeline.py",
             'c.get("status") == "fail" for c in design.checks',
             'c.get("status") == "FAIL" for c in design.checks', DESIGN_T),
    # "Behaviours no test pins": each a wrong number or a wrong file a user would get
    Mutation("coupon stroke at a strain interpolated from the wrong end", "model/coupon_pull.py",
             "        return float(s[i - 1] + (s[i] - s[i - 1]) * (strain - e[i - 1]) / "
             "(e[i] - e[i - 1]))",
             "        return float(s[i] - (s[i] - s[i - 1]) * (strain - e[i - 1]) / "
             "(e[i] - e[i - 1]))", BEHAVIOUR_T),
    Mutation("graded body's elongation leaves out its last zone", "model/zones.py",
             "        return float(sum(s.elongation_mm for s in self.zone_states))",
             "        return float(sum(s.elongation_mm for s in self.zone_states[:-1]))",
             BEHAVIOUR_T),
    Mutation("plate packer's next row overlaps the one before", "cad/exchange.py",
             "            x, y, row = gap_mm, y + row + gap_mm, 0.0",
             "            x, y, row = gap_mm, y + gap_mm, 0.0", BEHAVIOUR_T),
    Mutation("coupon grip blocks' stiffness in parallel, not in series", "cad/coupon.py",
             "    k_block = E_Pa * A / L / 2.0", "    k_block = E_Pa * A / L * 2.0", BEHAVIOUR_T),
    Mutation("stiffness scale: side 2 gets side 1's ratio", "dasper/solve.py",
             "        return (f1 / c1, f2 / c2)", "        return (f1 / c1, f1 / c1)",
             BEHAVIOUR_T),
    Mutation("CAD lattice: calibration diameter offset removed from d1 only",
             "dasper/calibration_use.py",
             "d2_mm=nominal_mm(lattice.d2_mm, cal, resin_key))", "d2_mm=lattice.d2_mm)",
             BEHAVIOUR_T),
    Mutation("design STL drawn at the solved diameters, not less the calibration's offset",
             "dasper/pipeline.py",
             "        mesh = build_lattice(cad_geometry(design.lattice, design.calibration,\n"
             '                                          design.spec.get("materials", "resin")),'
             "\n",
             "        mesh = build_lattice(design.lattice,\n", BEHAVIOUR_T),
    Mutation("atomic write turned into copy-then-unlink", "cad/exchange.py",
             "        os.replace(tmp, path)\n",
             "        shutil.copyfile(tmp, path)\n        os.unlink(tmp)\n", BEHAVIOUR_T),
    Mutation("calibrated actuation band divides C1 by its factor", "dasper/calibration_use.py",
             "dataclasses.replace(silicone, C1_Pa=silicone.C1_Pa * c))",
             "dataclasses.replace(silicone, C1_Pa=silicone.C1_Pa / c))", BEHAVIOUR_T),
]


def _copy_tree(dest: Path) -> None:
    files = subprocess.run(["git", "ls-files", "--cached", "--others", "--exclude-standard"],
                           cwd=ROOT, capture_output=True, text=True,
                           check=True).stdout.splitlines()
    for f in files:
        src = ROOT / f
        if src.is_file():
            (dest / f).parent.mkdir(parents=True, exist_ok=True)
            shutil.copy2(src, dest / f)


def run_one(m: Mutation, verbose: bool) -> str:
    """'killed', 'survived' or 'stale' (the snippet is not in the file exactly once)."""
    with tempfile.TemporaryDirectory(prefix="dasper-mut-") as tmp:
        tree = Path(tmp)
        _copy_tree(tree)
        target = tree / m.path
        text = target.read_text()
        if text.count(m.old) != 1:
            return "stale"
        target.write_text(text.replace(m.old, m.new))
        env = {**os.environ, "PYTHONPATH": str(tree)}
        probe = subprocess.run([sys.executable, "-c", "import cad; print(cad.__file__)"],
                               cwd=tree, env=env, capture_output=True, text=True)
        if not probe.stdout.strip().startswith(str(tree)):
            raise RuntimeError(f"the mutant tree is not what gets imported: {probe.stdout}")
        res = subprocess.run([sys.executable, "-m", "pytest", "-x", "-q", "-p",
                              "no:cacheprovider", *m.tests], cwd=tree, env=env,
                             capture_output=True, text=True)
        if verbose:
            print(res.stdout[-1500:])
        return "killed" if res.returncode != 0 else "survived"


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__)
    ap.add_argument("-k", default="", help="only mutations whose name contains this")
    ap.add_argument("-v", "--verbose", action="store_true")
    ap.add_argument("--check", action="store_true",
                    help="only say which mutations no longer apply (no tests run)")
    args = ap.parse_args()
    chosen = [m for m in MUTATIONS if args.k in m.name]
    if args.check:
        stale = [m for m in chosen if (ROOT / m.path).read_text().count(m.old) != 1]
        for m in stale:
            print(f"stale: {m.name} ({m.path})")
        print(f"{len(chosen) - len(stale)}/{len(chosen)} mutations apply")
        return 1 if stale else 0
    outcome: dict[str, int] = {"killed": 0, "survived": 0, "stale": 0}
    t0 = time.perf_counter()
    for i, m in enumerate(chosen, 1):
        t = time.perf_counter()
        got = run_one(m, args.verbose)
        outcome[got] += 1
        print(f"[{i}/{len(chosen)}] {got:<8} {m.name} ({m.path}; {', '.join(m.tests)}; "
              f"{time.perf_counter() - t:.0f} s)", flush=True)
    applied = outcome["killed"] + outcome["survived"]
    print(f"kill rate {outcome['killed']}/{applied} "
          f"({100.0 * outcome['killed'] / max(applied, 1):.0f} %); {outcome['stale']} stale; "
          f"{time.perf_counter() - t0:.0f} s")
    return 1 if outcome["stale"] else 0


if __name__ == "__main__":
    raise SystemExit(main())
