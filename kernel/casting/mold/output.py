"""A built mold on disk: both halves as STL and 3MF, the JSON report and a picture.

Each half is written in its *print pose*: parting face up, outer face on the
bed (z = 0), centred on the origin, so it lies right in a slicer (the
cavity prints as an open bowl, the key bumps point up). The report gives
the 4x4 transform from the assembled pose to the print pose of each half,
and every position in the assembled pose (the cast's coordinates).
"""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import trimesh

from kernel.casting.analysis.castability import castability_energy, face_geometry, violating_area
from kernel.casting.mold.box import Mold
from kernel.casting.mold.demolding import RemovalProof
from kernel.casting.mold.file_names import MOLD_SUFFIXES, mold_files
from kernel.core.errors import GeometryError
from kernel.core.files import all_or_none, atomic_write
from kernel.core.tolerances import TOLERANCES
from kernel.mesh.io import single_precision_mesh
from kernel.mesh.manifold import to_arrays


def print_pose(mold: Mold, half: int) -> np.ndarray:
    """(4, 4) transform of half 1 or 2 from the assembled pose to its print pose."""
    frame = mold.frame
    rows = np.array([frame.across, -frame.up, -frame.normal]) if half == 1 else frame.rotation
    solid = mold.half_1 if half == 1 else mold.half_2
    turned = to_arrays(solid)[0] @ rows.T
    low, high = turned.min(axis=0), turned.max(axis=0)
    shift = -np.array([(low[0] + high[0]) / 2, (low[1] + high[1]) / 2, low[2]])
    transform = np.eye(4)
    transform[:3, :3] = rows
    transform[:3, 3] = shift
    return transform


def _volume(solid) -> float:
    return float(solid.volume())


def _channel_entry(mold: Mold, channel) -> dict:
    start, end = mold.frame.to_world(np.array([channel.start, channel.end]))
    return {"kind": channel.kind, "start": start.tolist(), "end": end.tolist(),
            "start_radius_mm": channel.start_radius, "end_radius_mm": channel.end_radius}


def mold_report(mold: Mold, demolding: dict[str, RemovalProof] | None = None) -> dict:
    """The mold's figures (mm, mm^3) and feature positions (assembled pose), JSON-ready: with
    how every cast body is reached from outside (``cavity_access``, ``cavities_reachable``)
    and why vents are missing (``vent_notes``)."""
    state, frame, box = mold.state, mold.frame, mold.box
    geometry = face_geometry(state)
    cavity_volume = sum(_volume(cavity) for cavity in mold.cavities)
    key_gap = sum(key.socket_volume - key.bump_volume for key in mold.keys)
    slit_volume = sum(slit.volume_in_block for slit in mold.slits)
    report = {
        "plane": {"normal": state.plane_normal.tolist(), "offset": state.plane_offset},
        "direction_1": state.direction_1.tolist(),
        "direction_2": state.direction_2.tolist(),
        "energy": castability_energy(state),
        "violating_area_fraction": violating_area(state, geometry, TOLERANCES.removability) / float(geometry.areas.sum()),
        "frame": {"origin": frame.origin.tolist(), "across": frame.across.tolist(), "up": frame.up.tolist(), "normal": frame.normal.tolist()},
        "parameters": {name: getattr(box, name) for name in box.__dataclass_fields__},
        "block_size_mm": mold.block_size.tolist(),
        "volumes_mm3": {
            "block": float(np.prod(mold.block_size)),
            "half_1": _volume(mold.half_1),
            "half_2": _volume(mold.half_2),
            "cavities": cavity_volume,
            "channels": _volume(mold.casting) - cavity_volume,
            "key_gaps": key_gap,
            "slits": slit_volume,
        },
        "minimum_wall_mm": min(mold.minimum_wall.values()),
        "minimum_wall_by_kind_mm": mold.minimum_wall,
        "cavity_centres": [frame.to_world(offset[None])[0].tolist() for offset in mold.cavity_offsets],
        "spouts": [_channel_entry(mold, channel) for channel in mold.channels if channel.kind != "vent"],
        "vents": [_channel_entry(mold, channel) for channel in mold.channels if channel.kind == "vent"],
        "vent_notes": list(mold.vent_notes),
        "bodies_per_cavity": len(mold.access.bodies) // len(mold.cavities),
        "cavities_reachable": mold.access.reachable,
        "cavity_access": mold.access.report(),
        "slits": [{"centre": slit.centre(frame).tolist(), "face": "+across" if slit.face_side > 0 else "-across",
                   "width_mm": slit.width, "depth_mm": slit.depth, "length_mm": slit.length} for slit in mold.slits],
        "keys": [{"centre": frame.to_world(key.centre[None])[0].tolist(), "bump_on": "half_2", "socket_in": "half_1",
                  "radius_mm": key.radius, "socket_radius_mm": key.socket_radius, "height_mm": key.height,
                  "clearance_mm": key.clearance, "taper_degrees": key.taper} for key in mold.keys],
        "print_pose": {"half_1": print_pose(mold, 1).tolist(), "half_2": print_pose(mold, 2).tolist()},
    }
    if demolding is not None:
        report["demolding"] = {name: {"direction": proof.direction.tolist(), "travel_mm": proof.travel,
                                      "swept_mm3": proof.swept, "unswept_bound_mm3": proof.unswept,
                                      "largest_interference_mm3": proof.largest_interference, "clear": proof.clear}
                               for name, proof in demolding.items()}
    return report


def _posed_mesh(mold: Mold, half: int) -> trimesh.Trimesh:
    """Half 1 or 2 in its print pose as STL and 3MF keep it (single precision, repaired
    before writing: :func:`kernel.mesh.io.single_precision_mesh`), checked to stay a
    closed manifold."""
    vertices, faces = to_arrays(mold.half_1 if half == 1 else mold.half_2)
    transform = print_pose(mold, half)
    posed = vertices @ transform[:3, :3].T + transform[:3, 3]
    mesh, problems = single_precision_mesh(posed, faces)
    if problems:
        raise GeometryError(f"mold half {half} does not survive single precision (STL, 3MF): {'; '.join(problems)}")
    return mesh


def _picture(mold: Mold, path: Path) -> Path:
    """Both halves on their parting faces, pour direction up, each titled with its files
    (:func:`kernel.casting.mold.file_names.mold_files` of ``path``'s folder and stem, ``path`` being ``<stem>_mold.png``)."""
    from kernel.casting.pictures import mold_figure
    from kernel.pictures.legends import save_png

    path = Path(path)
    files = mold_files(path.parent, path.name.removesuffix("_mold.png"))
    half_files = [[file.name for file in files if file.stem.endswith(f"_half_{half}")] for half in (1, 2)]
    return save_png(mold_figure(mold, half_files), path)


def write_mold(mold: Mold, out_dir: Path, stem: str, report: dict) -> list[Path]:
    """Write ``<stem>_half_1.stl/.3mf``, ``<stem>_half_2.stl/.3mf``, ``<stem>_mold.png``
    and ``<stem>_mold.json`` into ``out_dir`` (created if missing; its parent must
    exist); returns the paths (:func:`kernel.casting.mold.file_names.mold_files`). Both halves are checked before
    anything is written, and a failure or interrupt while writing leaves none of
    the files (nor the folder, if this made it)."""
    out_dir = Path(out_dir)
    if not out_dir.parent.is_dir():
        raise ValueError(f"output folder {out_dir}: its parent {out_dir.parent} does not exist")
    meshes = {half: _posed_mesh(mold, half) for half in (1, 2)}
    with all_or_none([out_dir]) as written:
        for half, mesh in meshes.items():
            for suffix in MOLD_SUFFIXES:
                atomic_write(out_dir / f"{stem}_half_{half}{suffix}",
                             lambda temporary, mesh=mesh, kind=suffix[1:]: mesh.export(temporary, file_type=kind))
        _picture(mold, out_dir / f"{stem}_mold.png")
        report_path = out_dir / f"{stem}_mold.json"
        atomic_write(report_path, lambda temporary: temporary.write_text(json.dumps(report, indent=2)))
    return list(written)
