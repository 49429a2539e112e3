"""Writing one built joint to files, the format chosen by each file's suffix.

``.step``/``.stp``, ``.brep`` and ``.stl`` come from the built solids
(:mod:`kernel.export`); ``.scad`` is the OpenSCAD twin instantiated with the
joint's values (:mod:`kernel.scad`).
"""

from __future__ import annotations

from collections.abc import Sequence
from pathlib import Path

from kernel.export import EXPORT_SUFFIXES, write_bodies
from kernel.joints import JointResult
from kernel.scad import write_scad

SCAD_SUFFIX = ".scad"
OUTPUT_SUFFIXES = EXPORT_SUFFIXES + (SCAD_SUFFIX,)


def check_output_paths(paths: Sequence[Path]) -> None:
    """Raise ``ValueError`` before any work if a path has an unknown suffix or no folder."""
    for path in map(Path, paths):
        if path.suffix.lower() not in OUTPUT_SUFFIXES:
            raise ValueError(f"output {path}: unknown format {path.suffix!r}; use one of {', '.join(OUTPUT_SUFFIXES)}")
        if not path.parent.is_dir():
            raise ValueError(f"output {path}: folder {path.parent} does not exist")


def write_joint(path: Path, joint_name: str, joint: object, result: JointResult, split_stl: bool = False) -> list[Path]:
    """Write ``joint`` (parameters) / ``result`` (solids) to ``path``; return the files."""
    path = Path(path)
    if path.suffix.lower() == SCAD_SUFFIX:
        return [write_scad(path, joint, joint_name)]
    return write_bodies(path, result.bodies(), joint_name, split_stl=split_stl)
