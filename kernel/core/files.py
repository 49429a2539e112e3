"""Writing files safely: never a partial file, and a command's files all or none.

Every write goes to a temporary file beside the target and is renamed over
the target only when it succeeded, so a failure (or an interrupt) leaves
either the old file or none. Temporaries are named
``.<name>.<random>.fabkernel-partial``, so a run killed outright (kill -9)
leaves nothing that looks like output. :func:`all_or_none` groups the files
of one command: if it fails or is interrupted, the ones already written go
too. Standard library only: every layer (meshes, pictures, B-rep writers,
the command line) writes through it.
"""

from __future__ import annotations

import os
import shutil
import tempfile
from collections.abc import Callable, Iterator, Sequence
from contextlib import contextmanager
from pathlib import Path

TEMPORARY_SUFFIX = ".fabkernel-partial"
"""Ending of every temporary file: never a format's suffix, so no reader or glob takes one for output."""

PREVIOUS_SUFFIX = ".fabkernel-previous"
"""Ending of the copy of a file that a grouped write replaced (``--force``), kept until the group finishes."""

_GROUPS: list[list[Path]] = []
"""The open :func:`all_or_none` blocks, innermost last, each with the files renamed into place in it."""

_PREVIOUS: dict[Path, Path] = {}
"""The files that grouped writes replaced: target -> its earlier content, restored if the group fails."""


class ExportError(OSError):
    """A writer failed; no file was written at the target path."""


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
