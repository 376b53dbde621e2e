"""Kept for old imports: every writer and reader lives in dasper.cad.exchange."""

from dasper.cad.exchange import (
    SUFFIXES,
    export_lattice,
    export_mesh,
    load_mesh,
    stl_bytes,
    write_file_atomic,
)

write_atomic = write_file_atomic  # the old name

__all__ = ["SUFFIXES", "export_lattice", "export_mesh", "load_mesh", "stl_bytes",
           "write_atomic", "write_file_atomic"]
