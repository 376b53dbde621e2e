"""A design's printability checks on meshes (dasper.cad.checks.check_mesh and the mold's STL
round trip), as the background job `dasper design` runs beside its mold stage.

trimesh (the checker's mesh type, ~0.4 s to import with the scipy and networkx it loads) is
imported only where this job runs: in a forked child of `dasper design` (dasper/background.py)
the main process never loads it. The child starts with the pictures' one, before the lattice
is built, and imports trimesh meanwhile; it checks the lattice's file when the lattice stage
sends its path, then the mold's printed parts when the mold stage sends their arrays
(`check_inputs`; the child must not call manifold3d), and returns every result typed.
"""

from __future__ import annotations

import time
from collections.abc import Callable
from typing import Any

from dasper.design_record import Design

LATTICE = "internal_structure"


def resin_key(design: Design, part: Any) -> str:
    """The key of dasper.model.constants.PRINT_RESINS a printed part is checked against."""
    from dasper.model.constants import DEFAULT_RESIN, print_resin_key

    if part.name == LATTICE:
        return str(design.spec.get("materials", "resin"))
    return print_resin_key(part.resin) or DEFAULT_RESIN


def check_inputs(design: Design) -> dict[str, Any] | None:
    """What the job needs of the mold, as plain arrays (made where manifold3d is): each printed
    part as built (for its STL round trip) and as posed for its plate (for check_mesh)."""
    if design.mold is None:
        return None
    from dasper.cad import kernel
    from dasper.molds.mold import PRINTED
    from dasper.molds.plates import print_parts

    return {"round_trip": {n: kernel.arrays(design.mold.parts[n]) for n in PRINTED},
            "posed": [(p.name, p.posed(), p.faces, resin_key(design, p))
                      for p in print_parts(design.mold)]}


def mesh_checks(design: Design, inbox: Callable[[], Any]) -> dict[str, Any]:
    """The job: {"mesh": check_mesh rows by part, "round_trip": the mold parts' round-trip
    rows by part, "seconds": the job's own time (its wall time less the waits for the lattice
    and the mold)}. `inbox()` gives the lattice file's path (None: no lattice), then
    `check_inputs`."""
    t0 = time.perf_counter()
    import trimesh  # noqa: F401  (loaded while the main process builds the lattice)

    from dasper.cad.checks import check_mesh
    from dasper.cad.exchange import as_trimesh, read_surface
    from dasper.molds.checks import round_trip_rows

    seconds = time.perf_counter() - t0
    lattice_file = inbox()  # waits for the lattice stage: not the job's own time
    t0 = time.perf_counter()
    mesh: dict[str, Any] = {}
    if lattice_file is not None:  # on the file as the printer sees it: read back
        mesh[LATTICE] = check_mesh(read_surface(lattice_file),
                                   material=design.spec.get("materials", "resin"))
    seconds += time.perf_counter() - t0
    sent = inbox()  # waits for the mold stage
    t0 = time.perf_counter()
    round_trip = {}
    if sent is not None:
        round_trip = {n: round_trip_rows(n, v, f) for n, (v, f) in sent["round_trip"].items()}
        for name, v, f, key in sent["posed"]:
            mesh[name] = check_mesh(as_trimesh(v, f), material=key)
    return {"mesh": mesh, "round_trip": round_trip,
            "seconds": seconds + time.perf_counter() - t0}
