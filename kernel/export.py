"""Writing named bodies to STEP, BREP and STL, never leaving a partial file.

Every writer exports to a temporary file beside the target and renames it
over the target only when the export succeeded, so a failure (or an
interrupt) leaves either the old file or none. STEP keeps each body as a
named solid; STL holds all bodies in one file, or one file per body.
"""

from __future__ import annotations

import os
import tempfile
from collections.abc import Callable, Mapping
from pathlib import Path

import build123d as bd

from kernel.tessellate import solid_to_mesh

STEP_SUFFIXES = (".step", ".stp")
BREP_SUFFIXES = (".brep",)
STL_SUFFIXES = (".stl",)
EXPORT_SUFFIXES = STEP_SUFFIXES + BREP_SUFFIXES + STL_SUFFIXES


class ExportError(OSError):
    """An exporter failed; no file was written at the target path."""


def atomic_write(path: Path, write: Callable[[Path], object]) -> Path:
    """Call ``write(temporary_path)`` and rename the result to ``path``.

    Parameters
    ----------
    path : Path
        Final file path; its folder must exist.
    write : callable
        Writes the file at the path it is given; a falsy return or an
        exception means failure.

    Raises
    ------
    ExportError
        The writer failed or wrote nothing. The temporary file is removed.
    """
    path = Path(path)
    handle, temporary_name = tempfile.mkstemp(prefix=f".{path.stem}.", suffix=path.suffix, dir=path.parent)
    os.close(handle)
    temporary = Path(temporary_name)
    try:
        if write(temporary) is False or temporary.stat().st_size == 0:
            raise ExportError(f"exporting {path.name} failed: the writer produced nothing")
        os.chmod(temporary, 0o666 & ~_current_umask())  # mkstemp makes 0600; files get the usual mode
        os.replace(temporary, path)
    except Exception as err:
        temporary.unlink(missing_ok=True)
        if isinstance(err, ExportError):
            raise
        raise ExportError(f"exporting {path.name} failed: {err}") from err
    return path


def _current_umask() -> int:
    mask = os.umask(0)
    os.umask(mask)
    return mask


def named_compound(bodies: Mapping[str, bd.Shape], label: str) -> bd.Compound:
    """Compound of ``bodies`` whose children carry the dict keys as labels."""
    children = []
    for name, body in bodies.items():
        child = body.moved(bd.Location())
        child.label = name
        children.append(child)
    compound = bd.Compound(children=children)
    compound.label = label
    return compound


def write_step(path: Path, bodies: Mapping[str, bd.Shape], label: str) -> Path:
    """One STEP file holding each body as a named solid (mm)."""
    compound = named_compound(bodies, label)
    return atomic_write(path, lambda temporary: bd.export_step(compound, temporary))


def write_brep(path: Path, bodies: Mapping[str, bd.Shape], label: str) -> Path:
    """One OCCT BREP file holding the compound of the bodies."""
    compound = named_compound(bodies, label)
    return atomic_write(path, lambda temporary: bd.export_brep(compound, temporary))


def write_stl(path: Path, bodies: Mapping[str, bd.Shape]) -> Path:
    """One binary STL holding all bodies, ready to print in place."""
    compound = bd.Compound(children=[body.moved(bd.Location()) for body in bodies.values()])
    return atomic_write(path, lambda temporary: _export_stl(compound, temporary))


def write_stl_per_body(path: Path, bodies: Mapping[str, bd.Shape]) -> list[Path]:
    """One binary STL per body, named ``<stem>_<body><suffix>`` beside ``path``."""
    path = Path(path)
    return [
        atomic_write(path.with_name(f"{path.stem}_{name}{path.suffix}"), lambda temporary, body=body: _export_stl(body, temporary))
        for name, body in bodies.items()
    ]


def _export_stl(shape: bd.Shape, path: Path) -> None:
    solid_to_mesh(shape).export(path, file_type="stl")


def write_bodies(path: Path, bodies: Mapping[str, bd.Shape], label: str, split_stl: bool = False) -> list[Path]:
    """Write ``bodies`` in the format of ``path``'s suffix; return the files written.

    Parameters
    ----------
    path : Path
        Target; its suffix picks the format (``.step``/``.stp``, ``.brep``, ``.stl``).
    bodies : mapping of str to build123d.Shape
        Bodies by name, e.g. ``{"A": part_a, "B": part_b}``.
    label : str
        Name of the assembly in STEP and BREP.
    split_stl : bool, default False
        For STL, one file per body instead of one file with all.

    Raises
    ------
    ValueError
        The suffix is not one of :data:`EXPORT_SUFFIXES`.
    ExportError
        Writing failed; nothing was left at the target.
    """
    path = Path(path)
    suffix = path.suffix.lower()
    if suffix in STEP_SUFFIXES:
        return [write_step(path, bodies, label)]
    if suffix in BREP_SUFFIXES:
        return [write_brep(path, bodies, label)]
    if suffix in STL_SUFFIXES:
        return write_stl_per_body(path, bodies) if split_stl else [write_stl(path, bodies)]
    raise ValueError(f"output {path.name}: unknown format {suffix!r}; use one of {', '.join(EXPORT_SUFFIXES)}")


def read_step_bodies(path: Path) -> dict[str, bd.Solid]:
    """Solids of a STEP file by label (``"1"``, ``"2"``, ... where unlabelled)."""
    labelled = _labelled_solids(bd.import_step(Path(path)))
    return {label or str(index + 1): solid for index, (label, solid) in enumerate(labelled)}


def _labelled_solids(shape: bd.Shape) -> list[tuple[str, bd.Solid]]:
    """(label, solid) for every solid in the assembly tree under ``shape``."""
    if isinstance(shape, bd.Solid):
        return [(shape.label, shape)]
    if shape.children:
        return [pair for child in shape.children for pair in _labelled_solids(child)]
    return [("", solid) for solid in shape.solids()]
