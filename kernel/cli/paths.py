"""The command line's file rules, checked before any work.

Every command knows up front every file it will write; :func:`check_outputs`
refuses (``ValueError``, so exit 2, nothing written) a folder that is
missing or can't be written, a target that is a folder or one of the
command's inputs, a name given twice, and an existing file unless
``--force``. :func:`check_inputs` refuses missing or unreadable inputs,
including the files that options name (``--weight-faces``,
``--support file:``, ``--load file:``), instead of failing late.
"""

from __future__ import annotations

import os
from collections.abc import Iterable, Sequence
from pathlib import Path

FORCE_ADVICE = "pass --force to replace it, or choose another output"
"""What to change when an output file exists already."""


def referenced_files(arguments) -> list[Path]:
    """Every file a command reads: ``arguments.mesh``, ``--weight-faces`` and the ``file:`` supports and loads.

    Parameters
    ----------
    arguments : argparse.Namespace
        Parsed command line; absent options count as not given.
    """
    files = [Path(arguments.mesh)] if getattr(arguments, "mesh", None) is not None else []
    if getattr(arguments, "weight_faces", None) is not None:
        files.append(Path(arguments.weight_faces))
    for spec in [*(getattr(arguments, "support", None) or []), *(getattr(arguments, "load", None) or [])]:
        kind, _, rest = spec.partition(":")
        if kind == "file":
            files.append(Path(rest))
    return files


def check_inputs(paths: Iterable[Path]) -> None:
    """Raise ``ValueError`` unless every path is an existing, readable file.

    Parameters
    ----------
    paths : iterable of Path
        The input mesh and every file an option refers to.
    """
    for path in map(Path, paths):
        if not path.exists():
            raise ValueError(f"input {str(path)!r}: no such file; check the name and the folder")
        if path.is_dir():
            raise ValueError(f"input {str(path)!r}: is a folder; name a file")
        if not os.access(path, os.R_OK):
            raise ValueError(f"input {str(path)!r}: can't be read (permissions); make it readable")


def check_outputs(files: Sequence[Path], inputs: Iterable[Path], force: bool = False,
                  folders: Sequence[Path] = ()) -> None:
    """Raise ``ValueError`` if any of ``files`` may not be written.

    Parameters
    ----------
    files : sequence of Path
        Every file the command will write.
    inputs : iterable of Path
        Every file the command reads; none may be overwritten, even with ``force``.
    force : bool, default False
        Whether existing files may be replaced (``--force``).
    folders : sequence of Path
        Folders the command creates if missing (``mold -o``, ``demo -o``):
        each must be a folder if it exists, else its parent must exist and be writable.
    """
    files, inputs = [Path(path) for path in files], [Path(path) for path in inputs]
    for folder in map(Path, folders):
        _check_folder(folder)
    seen: dict[Path, Path] = {}
    for path in files:  # what no option can allow, first
        key = _resolved(path)
        if key in seen:
            raise ValueError(f"output {str(path)!r}: named twice (also as {str(seen[key])!r}); give each output its own name")
        seen[key] = path
        if any(_same_file(path, source) for source in inputs):
            raise ValueError(f"output {str(path)!r}: is one of the inputs and would be overwritten; choose another output")
        if path.is_dir():
            raise ValueError(f"output {str(path)!r}: is a folder; name a file in it")
    for path in files:
        _check_file(path, force, created=any(path.parent == Path(folder) for folder in folders))


def _check_folder(folder: Path) -> None:
    if folder.exists() and not folder.is_dir():
        raise ValueError(f"output folder {str(folder)!r}: is a file; name a folder (created if missing)")
    existing = folder if folder.is_dir() else folder.parent
    if not existing.is_dir():
        raise ValueError(f"output folder {str(folder)!r}: its parent {str(existing)!r} does not exist; create it first")
    _check_writable(existing, f"output folder {str(folder)!r}")


def _check_file(path: Path, force: bool, created: bool) -> None:
    name = f"output {str(path)!r}"
    if (path.exists() or path.is_symlink()) and not force:
        raise ValueError(f"{name}: exists; {FORCE_ADVICE}")
    if created and not path.parent.exists():
        return  # its folder is checked by _check_folder and made by the command
    if not path.parent.is_dir():
        raise ValueError(f"{name}: folder {str(path.parent)!r} does not exist; create it first")
    _check_writable(path.parent, name)


def _check_writable(folder: Path, name: str) -> None:
    if not os.access(folder, os.W_OK | os.X_OK):
        raise ValueError(f"{name}: folder {str(folder)!r} can't be written (permissions); choose a writable folder")


def _same_file(path: Path, source: Path) -> bool:
    """Whether ``path`` names ``source`` (same resolved path, or the same file through a link)."""
    if _resolved(path) == _resolved(source):
        return True
    try:
        return os.path.samefile(path, source)
    except OSError:
        return False


def _resolved(path: Path) -> Path:
    try:
        return Path(path).resolve()
    except (OSError, RuntimeError):
        return Path(os.path.abspath(path))
