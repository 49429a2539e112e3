"""A folder of fTetWild results, so that repeated runs on one machine mesh alike.

fTetWild is not repeatable: its triangle insertion shuffles the input with a
generator seeded from ``std::random_device`` (fTetWild issue #72,
src/TriangleInsertion.cpp), and pytetwild exposes no seed. So
:func:`kernel.mesh.tetrahedra.tetrahedralize` stores fTetWild's raw result (vertices,
tetrahedra) under the sha256 of the surface it was given and its settings, and
reads it back next time: the same tetrahedra, the same deformation, and the
minutes of meshing saved. Runs on another machine, or with a cold cache, may
still mesh differently. The folder is ``$FABKERNEL_CACHE_DIR`` (``off`` turns
the cache off), else ``$XDG_CACHE_HOME/fabkernel/tetrahedra``, else
``~/.cache/fabkernel/tetrahedra``. Entries are written atomically and checked
when read; one that fails the check is ignored (and rewritten).
"""

from __future__ import annotations

import hashlib
import os
import tempfile
import zipfile
from importlib import metadata
from pathlib import Path

import numpy as np

CACHE_ENVIRONMENT = "FABKERNEL_CACHE_DIR"
"""The environment variable naming the cache folder; ``CACHE_OFF`` turns the cache off."""

CACHE_OFF = "off"
"""The value of ``CACHE_ENVIRONMENT`` (any case) that turns the cache off."""

CACHE_FORMAT = b"fabkernel tetrahedra cache 1"
"""Mixed into every key: change it when what an entry holds changes, and old entries are never read."""


def cache_folder() -> Path | None:
    """The folder of cached tetrahedra, or None when ``$FABKERNEL_CACHE_DIR`` is ``off``."""
    chosen = os.environ.get(CACHE_ENVIRONMENT, "")
    if chosen.lower() == CACHE_OFF:
        return None
    if chosen:
        return Path(chosen).expanduser()
    base = os.environ.get("XDG_CACHE_HOME", "")
    if not os.path.isabs(base):  # the XDG rule: a relative or empty value is ignored
        base = str(Path.home() / ".cache")
    return Path(base) / "fabkernel" / "tetrahedra"


def _mesher_version() -> str:
    """pytetwild's version (it pins the fTetWild it builds), without importing it."""
    try:
        return metadata.version("pytetwild")
    except metadata.PackageNotFoundError:
        return "absent"


def cache_key(vertices: np.ndarray, faces: np.ndarray, edge_length: float, epsilon: float, simplify: bool) -> str:
    """The sha256 (hex) of a surface, (n, 3) float64 and (m, 3) int64, and fTetWild's settings
    (``edge_length`` mm, ``epsilon`` relative to the diagonal) with the mesher's version.
    The thread count is not in it: every count gives an equally valid mesh."""
    digest = hashlib.sha256(CACHE_FORMAT)
    vertices = np.ascontiguousarray(vertices, dtype=np.float64)
    faces = np.ascontiguousarray(faces, dtype=np.int64)
    settings = f"|{_mesher_version()}|{float(edge_length).hex()}|{float(epsilon).hex()}|{bool(simplify)}"
    settings += f"|{vertices.shape}|{faces.shape}|"
    digest.update(settings.encode())
    digest.update(vertices.tobytes())
    digest.update(faces.tobytes())
    return digest.hexdigest()


def read_entry(path: Path) -> tuple[np.ndarray, np.ndarray] | None:
    """The cached vertices (n, 3) float64 and tetrahedra (t, 4) int64 at ``path``, or None
    when it is absent or fails the check (shapes, dtypes, finite, indices in range)."""
    try:
        with np.load(path, allow_pickle=False) as entry:
            vertices, tets = entry["vertices"], entry["tets"]
    except (OSError, ValueError, KeyError, EOFError, zipfile.BadZipFile):
        return None
    valid = (
        vertices.dtype == np.float64 and vertices.ndim == 2 and vertices.shape[1] == 3 and len(vertices) >= 4
        and tets.dtype == np.int64 and tets.ndim == 2 and tets.shape[1] == 4 and len(tets) >= 1
        and bool(np.isfinite(vertices).all()) and int(tets.min()) >= 0 and int(tets.max()) < len(vertices)
    )
    return (vertices, tets) if valid else None


def write_entry(path: Path, vertices: np.ndarray, tets: np.ndarray) -> bool:
    """Store ``vertices`` (n, 3) and ``tets`` (t, 4) at ``path`` atomically (a temporary file in the
    same folder, then ``os.replace``); False, and nothing left behind, where the folder is not writable."""
    temporary = None
    try:
        path.parent.mkdir(parents=True, exist_ok=True)
        with tempfile.NamedTemporaryFile(dir=path.parent, prefix=path.stem, suffix=".part", delete=False) as handle:
            temporary = Path(handle.name)
            np.savez(handle, vertices=np.asarray(vertices, dtype=np.float64), tets=np.asarray(tets, dtype=np.int64))
        os.replace(temporary, path)
        return True
    except OSError:
        if temporary is not None:
            temporary.unlink(missing_ok=True)
        return False
