"""fabkernel: turns shapes into things that can be made.

The kernel is pure Python and never imports FreeCAD. Joints live in
:mod:`kernel.joints`; export in :mod:`kernel.export`; OpenSCAD twins in
:mod:`kernel.scad`; the command line in :mod:`kernel.cli`.
"""

from __future__ import annotations

import ctypes
import importlib.util
from pathlib import Path


def _preload_lagrange_tbb() -> None:
    """Load adobe-lagrange's own TBB before anything loads the system's.

    numba's parallel loops use Intel TBB and, left alone, find the system's
    (Debian's libtbb12, which FreeCAD brings). Once that is loaded,
    adobe-lagrange (the rib cross-field) can't be imported: its newer TBB
    symbols are missing ("undefined symbol ... get_thread_reference_vertex").
    Loaded first, lagrange's newer TBB serves both (TBB keeps its old
    symbols). Preferring numba's OpenMP layer instead also avoided the clash
    but made Spot's ARAP step ten times slower on the loaded 2-core machine.
    """
    spec = importlib.util.find_spec("lagrange")
    if spec is None or spec.origin is None:
        return
    bundled = Path(spec.origin).parent / "libtbb.so.12"
    if bundled.is_file():
        ctypes.CDLL(str(bundled), mode=ctypes.RTLD_GLOBAL)


_preload_lagrange_tbb()

__version__ = "0.1.0"
