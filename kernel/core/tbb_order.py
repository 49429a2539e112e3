"""Which Intel TBB the process loads: adobe-lagrange's, before anything else's.

numba's parallel loops (``parallel=True`` in arap, visibility, the exact
directions' stages, rotation_smoothing and cell_local_step) run on TBB and, left alone, load the
system's (Debian's libtbb12, which FreeCAD brings). Once that is loaded,
adobe-lagrange (the rib cross-field of :mod:`kernel.reinforcement.cross_field`) can't be
imported: its newer TBB symbols are missing ("undefined symbol ...
get_thread_reference_vertex"). So those modules call
:func:`prefer_bundled_tbb` right before they import numba, and cross_field
right before it imports lagrange; ``import kernel`` alone loads nothing.
The FreeCAD workbench does the same at start-up, before OCCT loads its TBB
(``freecad_workbench/fabkernel_freecad/environment.py``).
"""

from __future__ import annotations

import ctypes
import importlib.util
from pathlib import Path

BUNDLED_TBB = "libtbb.so.12"
"""The file name (and SONAME) of the TBB that adobe-lagrange ships beside its extension."""


def bundled_tbb_path() -> Path | None:
    """adobe-lagrange's own TBB library, or None when lagrange (the ribs extra) or its TBB is absent.

    Finds lagrange's package folder without importing it.
    """
    spec = importlib.util.find_spec("lagrange")
    if spec is None or spec.origin is None:
        return None
    bundled = Path(spec.origin).parent / BUNDLED_TBB
    return bundled if bundled.is_file() else None


def prefer_bundled_tbb() -> Path | None:
    """Load adobe-lagrange's TBB into the process, globally, if it is installed; return its path.

    Loaded first, lagrange's newer TBB serves both numba and lagrange (TBB
    keeps its old symbols). Preferring numba's OpenMP layer instead also
    avoids the clash but made Spot's ARAP step ten times slower on a loaded
    2-core machine. Calling it again is harmless (the loader keeps one copy).
    Without the ribs extra it does nothing: numba then takes whatever TBB or
    OpenMP the system has, and nothing needs lagrange's.
    """
    bundled = bundled_tbb_path()
    if bundled is not None:
        ctypes.CDLL(str(bundled), mode=ctypes.RTLD_GLOBAL)
    return bundled
