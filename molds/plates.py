"""The printed parts on the printer: the print orientation of each, the build plate they
share (dasper.cad.exchange.pack_plate) and whether a box fits the build volume."""

from __future__ import annotations

import numpy as np

from dasper.cad import kernel
from dasper.cad.checks import FAIL, build_volume_check
from dasper.cad.exchange import Plate, PrintPart, pack_plate
from dasper.model.constants import FORM3, MOLD
from dasper.molds.mold import PRINTED, MoldParts
from dasper.molds.primitives import M

#: print orientation of each printed part, as a rotation of its assembly coordinates: the
#: halves lie on their outer face with the split face up (the sealing face and the cavity print
#: without support marks); the pin stands on its base (round in the XY plane, where the Form 3
#: is most accurate)
PRINT_ROTATION = {
    "mold_half_1": np.array([[0.0, 0.0, 1.0], [0.0, 1.0, 0.0], [-1.0, 0.0, 0.0]]),  # -x -> +z
    "mold_half_2": np.array([[0.0, 0.0, -1.0], [0.0, 1.0, 0.0], [1.0, 0.0, 0.0]]),  # +x -> +z
    "center_pin": np.eye(3),
}
PRINT_ORIENTATION = {
    "mold_half_1": "on its outer face, split face up; flat on the platform, no supports",
    "mold_half_2": "on its outer face, split face up; flat on the platform, no supports",
    "center_pin": "standing on its base (foot down); flat on the platform, no supports",
}


def print_part(name: str, part: M, resin: str = MOLD.resin) -> PrintPart:
    """A printed part of the mold with its print orientation, for the plate and the picture."""
    verts, faces = kernel.arrays(part)
    return PrintPart(name, verts, faces, resin, PRINT_ROTATION[name], PRINT_ORIENTATION[name])


def print_parts(parts: MoldParts) -> list[PrintPart]:
    return [print_part(n, parts.parts[n], parts.rules.resin) for n in PRINTED]


def plate_layout(parts: MoldParts, gap_mm: float = 5.0, printer=FORM3) -> Plate:
    """The printed parts side by side on one build plate (dasper.cad.exchange.pack_plate)."""
    return pack_plate(print_parts(parts), gap_mm, printer)


def fits_build_volume(extent_mm, printer=FORM3) -> bool:
    """Whether a box of these extents fits the build volume in some axis-aligned orientation."""
    return build_volume_check("", extent_mm, printer).status is not FAIL
