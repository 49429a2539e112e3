"""Writing named bodies to STEP, BREP and STL, never leaving a partial file.

Every writer exports to a temporary file beside the target and renames it
over the target only when the export succeeded, so a failure (or an
interrupt) leaves either the old file or none. Temporaries are named
``.<name>.<random>.fabkernel-partial``, so a run killed outright (kill -9)
leaves nothing that looks like output. :func:`all_or_none` groups the files
of one command: if it fails or is interrupted, the ones already written go
too. STEP keeps each body as a named solid; STL holds all bodies in one
file, or one file per body.
"""

from __future__ import annotations

import os
import shutil
import tempfile
from collections.abc import Callable, Iterator, Mapping, Sequence
from contextlib import contextmanager
from pathlib import Path
from typing import TYPE_CHECKING

if TYPE_CHECKING:  # build123d (OCP) is imported by the writers that need it, not by atomic_write's users
    import build123d as bd

STEP_SUFFIXES = (".step", ".stp")
BREP_SUFFIXES = (".brep",)
STL_SUFFIXES = (".stl",)
EXPORT_SUFFIXES = STEP_SUFFIXES + BREP_SUFFIXES + STL_SUFFIXES

TEMPORARY_SUFFIX = ".fabkernel-partial"
"""Ending of every temporary file: never a format's suffix, so no reader or glob takes one for output."""

PREVIOUS_SUFFIX = ".fabkernel-previous"
"""Ending of the copy of a file that a grouped write replaced (``--force``), kept until the group finishes."""

_GROUPS: list[list[Path]] = []
"""The open :func:`all_or_none` blocks, innermost last, each with the files renamed into place in it."""

_PREVIOUS: dict[Path, Path] = {}
"""The files that grouped writes replaced: target -> its earlier content, restored if the group fails."""


class ExportError(OSError):
    """An exporter failed; no file was written at the target path."""


def temporary_path(path: Path) -> Path:
    """A new empty file ``.<name>.<random>.fabkernel-partial`` beside ``path``."""
    handle, name = tempfile.mkstemp(prefix=f".{path.name}.", suffix=TEMPORARY_SUFFIX, dir=path.parent)
    os.close(handle)
    return Path(name)


def atomic_write(path: Path, write: Callable[[Path], object]) -> Path:
    """Call ``write(temporary_path)`` and rename the result to ``path``.

    Parameters
    ----------
    path : Path
        Final file path; its folder must exist.
    write : callable
        Writes the file at the path it is given (whose suffix is
        :data:`TEMPORARY_SUFFIX`, so writers that pick a format by suffix
        must be told the format); a ``False`` return or an exception means
        failure.

    Raises
    ------
    ExportError
        The writer failed or wrote nothing. The temporary file is removed,
        as it is on an interrupt (KeyboardInterrupt, SystemExit).
    """
    path = Path(path)
    temporary = temporary_path(path)
    try:
        if write(temporary) is False or temporary.stat().st_size == 0:
            raise ExportError(f"exporting {path.name} failed: the writer produced nothing")
        os.chmod(temporary, 0o666 & ~_current_umask())  # mkstemp makes 0600; files get the usual mode
        if _GROUPS and path.is_file() and path not in _PREVIOUS:
            _PREVIOUS[path] = _kept_copy(path)
        os.replace(temporary, path)
        if _GROUPS:
            _GROUPS[-1].append(path)
    except ExportError:
        raise
    except Exception as err:
        raise ExportError(f"exporting {path.name} failed: {err}") from err
    finally:
        temporary.unlink(missing_ok=True)
    return path


@contextmanager
def all_or_none(folders: Sequence[Path] = ()) -> Iterator[list[Path]]:
    """A block whose files are kept only if it finishes.

    Creates the missing ``folders`` (their parents must exist). If the block
    raises or is interrupted, every file :func:`atomic_write` renamed into
    place inside it is removed (or, where it replaced a file, that file is
    put back), then the folders it created if empty, and the exception goes
    on. Yields the list of files written so far.
    """
    created = []
    written: list[Path] = []
    _GROUPS.append(written)
    try:
        for folder in map(Path, folders):
            if not folder.is_dir():
                folder.mkdir()
                created.append(folder)
        yield written
    except BaseException:
        for path in reversed(written):
            _restore(path)
        for folder in reversed(created):
            _remove_if_empty(folder)
        raise
    finally:
        del _GROUPS[next(index for index, group in enumerate(_GROUPS) if group is written)]
    if _GROUPS:
        _GROUPS[-1].extend(written)  # an enclosing block removes them too if it fails later
    else:  # the outermost block finished: the replaced files are gone for good
        for path in written:
            previous = _PREVIOUS.pop(path, None)
            if previous is not None:
                previous.unlink(missing_ok=True)


def _kept_copy(path: Path) -> Path:
    """A hard link (or, where links fail, a copy) of ``path`` beside it, ending in :data:`PREVIOUS_SUFFIX`."""
    handle, name = tempfile.mkstemp(prefix=f".{path.name}.", suffix=PREVIOUS_SUFFIX, dir=path.parent)
    os.close(handle)
    kept = Path(name)
    try:
        kept.unlink()
        os.link(path, kept)
    except OSError:
        shutil.copy2(path, kept)
    return kept


def _restore(path: Path) -> None:
    """Undo a grouped write of ``path``: put back the file it replaced, or remove it."""
    previous = _PREVIOUS.pop(path, None)
    if previous is None:
        path.unlink(missing_ok=True)
    else:
        os.replace(previous, path)


def _remove_if_empty(folder: Path) -> None:
    try:
        folder.rmdir()
    except OSError:
        pass


def _current_umask() -> int:
    mask = os.umask(0)
    os.umask(mask)
    return mask


def named_compound(bodies: Mapping[str, bd.Shape], label: str) -> bd.Compound:
    """Compound of ``bodies`` whose children carry the dict keys as labels."""
    import build123d as bd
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
    import build123d as bd

    compound = named_compound(bodies, label)
    return atomic_write(path, lambda temporary: bd.export_step(compound, temporary))


def write_brep(path: Path, bodies: Mapping[str, bd.Shape], label: str) -> Path:
    """One OCCT BREP file holding the compound of the bodies."""
    import build123d as bd

    compound = named_compound(bodies, label)
    return atomic_write(path, lambda temporary: bd.export_brep(compound, temporary))


def write_stl(path: Path, bodies: Mapping[str, bd.Shape]) -> Path:
    """One binary STL holding all bodies, ready to print in place."""
    import build123d as bd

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
    from kernel.brep.tessellate import solid_to_mesh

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
        ``bodies`` is empty, or the suffix is not one of :data:`EXPORT_SUFFIXES`.
    ExportError
        Writing failed; nothing was left at the target.
    """
    path = Path(path)
    if not bodies:
        raise ValueError(f"bodies = {{}}: nothing to write to {path.name}; pass at least one named body")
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
    import build123d as bd

    labelled = _labelled_solids(bd.import_step(Path(path)))
    return {label or str(index + 1): solid for index, (label, solid) in enumerate(labelled)}


def _labelled_solids(shape: bd.Shape) -> list[tuple[str, bd.Solid]]:
    """(label, solid) for every solid in the assembly tree under ``shape``."""
    import build123d as bd

    if isinstance(shape, bd.Solid):
        return [(shape.label, shape)]
    if shape.children:
        return [pair for child in shape.children for pair in _labelled_solids(child)]
    return [("", solid) for solid in shape.solids()]
