"""What the mold goes out as: the summary a user reads beside the files (mold.json) and
`write_mold`, which writes the printed parts (STL), their plate (3MF), the section picture
(PNG) and mold.json into one folder."""

from __future__ import annotations

from dasper.cad import kernel
from dasper.cad.checks import CheckResult
from dasper.cad.exchange import (
    OutputExistsError,
    add_to_manifest,
    foreign_entries,
    plate_file_name,
    staged_folder,
    stl_bytes,
    threemf_bytes,
    write_file_atomic,
    write_manifest,
)
from dasper.molds.mold import PRINTED, MoldParts
from dasper.molds.plates import PRINT_ORIENTATION, plate_layout


def summary(parts: MoldParts, checks: list[CheckResult] | None = None) -> dict:
    """What a user needs beside the files: volumes, masses, fits, concentricity, checks."""
    out = {
        "actuator": {k: getattr(parts.actuator, k) for k in (
            "Ris_mm", "tis_mm", "alpha_deg", "L_mm", "ri_mm", "ro_mm", "d1_mm", "d2_mm",
            "cap_mm")},
        "tolerance_mm": parts.tolerance_mm,
        "mold_resin": parts.rules.resin,
        "silicone": parts.silicone,
        "silicone_volume_mm3": parts.silicone_volume_mm3,
        "body_volume_mm3": parts.body_volume_mm3,
        "sprue_volume_mm3": parts.sprue_volume_mm3,
        "lattice_volume_mm3": parts.lattice_volume_mm3,
        "density_g_per_cm3": parts.density_g_per_cm3,
        "pour_margin": parts.pour_margin,
        "mix_mass_g": parts.mix_mass_g,
        "part_a_g": parts.part_a_g,
        "part_b_g": parts.part_b_g,
        "clearances_mm": parts.clearances_mm,
        "cover_mm": parts.cover_mm,
        "concentricity_mm": parts.concentricity_mm,
        "metal_rod_mm": 2.0 * parts.actuator.ri_mm,
        # chosen design (docs/molds.md): the collars' outer halves, seated in the mold, stand
        # proud of the cast body's end faces by this much
        "collar_proud_of_end_faces_mm": 0.5 * parts.layout.ring_h,
    }
    if checks is not None:
        out["checks"] = [c.to_dict() for c in checks]
    return out


def write_mold(parts: MoldParts, out_dir, checks: list[CheckResult] | None = None,
               plate: bool = True, section: bool = True) -> dict:
    """Write each printed part as STL, the build plate of the mold resin as 3MF (if `plate`
    and the parts fit), the section PNG (if `section`; else mold.json still names it and the
    caller draws it: `dasper design` does so in parallel) and mold.json into `out_dir`.

    A new `out_dir` appears whole (written in a temporary folder, then renamed); in an existing
    one each file is replaced atomically and other files are left alone.
    Returns a dict: paths by name, `plate_fits` and `plate_message`.

    Raises
    ------
    ValueError
        `out_dir` exists and is not a folder.
    OSError
        The folder cannot be written; the message names the path.
    """
    import json
    from pathlib import Path

    from dasper.molds.render import section_png

    out = Path(out_dir)
    if out.exists() and not out.is_dir():
        raise ValueError(f"output must be a directory (got {str(out)!r})")
    laid = plate_layout(parts)
    meta = parts.metadata()
    data: dict[str, bytes] = {}
    files: dict[str, str] = {}
    for name in PRINTED:
        verts, faces = kernel.arrays(parts.parts[name])
        desc = f"{name} mm " + " ".join(f"{k.split(':')[-1]}={v}" for k, v in meta.items())
        files[name] = f"{name}.stl"
        data[files[name]] = stl_bytes(verts, faces, desc)
    if plate and laid.fits:
        files["plate"] = plate_file_name(parts.rules.resin)
        data[files["plate"]] = threemf_bytes(
            laid, f"DAS-PER casting mold ({parts.rules.resin})",
            {"Description": "print as placed: " + "; ".join(
                f"{n}: {PRINT_ORIENTATION[n]}" for n in PRINTED), **meta})
    files["section"] = "mold_section.png"
    if section:
        data[files["section"]] = section_png(parts)
    info = summary(parts, checks)
    info["plate_fits"] = laid.fits
    info["plate_message"] = laid.message
    info["files"] = files
    files["summary"] = "mold.json"
    data["mold.json"] = (json.dumps(info, indent=2, default=float) + "\n").encode()
    if out.exists():
        empty = not any(out.iterdir())
        # never overwrite what dasper did not write: a file of the same name is replaced only
        # if the folder's manifest lists it unedited
        foreign = set(foreign_entries(out))
        clash = [f for f in data if f in foreign or f"{f} (edited)" in foreign]
        if clash:
            raise OutputExistsError(
                f"output folder {out} holds {', '.join(clash[:5])}, which dasper did not write "
                "(or which was edited since); nothing was written: choose another folder")
        for fname, blob in data.items():
            write_file_atomic(out / fname, blob)
        # keep a manifest true to what dasper wrote (what a later --force may replace): a
        # folder that was empty gets one, a folder dasper wrote has its own brought up to date
        if empty:
            write_manifest(out)
        else:
            add_to_manifest(out, list(data))
    else:
        with staged_folder(out) as work:
            for fname, blob in data.items():
                (work / fname).write_bytes(blob)
    return {"paths": {k: str(out / v) for k, v in files.items()}, "plate_fits": laid.fits,
            "plate_message": laid.message}
