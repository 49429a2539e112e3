"""Writing one built joint to files, the format chosen by each file's suffix.

``.step``/``.stp``, ``.brep`` and ``.stl`` come from the built solids
(:mod:`kernel.brep.export`); ``.scad`` is the OpenSCAD twin instantiated with the
joint's values (:mod:`kernel.print_in_place.openscad`).
"""

from __future__ import annotations

from collections.abc import Sequence
from pathlib import Path
from typing import TYPE_CHECKING

from kernel.brep.export import EXPORT_SUFFIXES, STL_SUFFIXES, write_bodies
from kernel.print_in_place.openscad import write_scad

if TYPE_CHECKING:  # the suffix rules import light, for the command line's parser
    from kernel.print_in_place.solids import JointResult

SCAD_SUFFIX = ".scad"
OUTPUT_SUFFIXES = EXPORT_SUFFIXES + (SCAD_SUFFIX,)
BODY_NAMES = ("A", "B")
"""The bodies of every joint (:meth:`kernel.print_in_place.solids.JointResult.bodies`), as ``--split`` names their files."""


def check_output_paths(paths: Sequence[Path], split_stl: bool = False) -> None:
    """Raise ``ValueError`` before any work if a path has an unknown suffix or no folder,
    or if ``split_stl`` is asked with no ``.stl`` among the paths."""
    for path in map(Path, paths):
        if path.suffix.lower() not in OUTPUT_SUFFIXES:
            raise ValueError(f"output {path}: unknown format {path.suffix!r}; use one of {', '.join(OUTPUT_SUFFIXES)}")
        if not path.parent.is_dir():
            raise ValueError(f"output {path}: folder {path.parent} does not exist")
    if split_stl and not any(Path(path).suffix.lower() in STL_SUFFIXES for path in paths):
        raise ValueError("split = True: needs an .stl output (it writes one STL per body), and no -o ends in .stl; "
                         "add -o <name>.stl or drop --split")


def joint_files(path: Path, split_stl: bool = False) -> list[Path]:
    """The files :func:`write_joint` writes for ``path``: ``<stem>_A.stl``, ``<stem>_B.stl`` for a split STL, else ``path``."""
    path = Path(path)
    if split_stl and path.suffix.lower() in STL_SUFFIXES:
        return [path.with_name(f"{path.stem}_{name}{path.suffix}") for name in BODY_NAMES]
    return [path]


def write_joint(path: Path, joint_name: str, joint: object, result: JointResult, split_stl: bool = False) -> list[Path]:
    """Write ``joint`` (parameters) / ``result`` (solids) to ``path``; return the files."""
    path = Path(path)
    if path.suffix.lower() == SCAD_SUFFIX:
        return [write_scad(path, joint, joint_name)]
    return write_bodies(path, result.bodies(), joint_name, split_stl=split_stl)
