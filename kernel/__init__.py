"""fabkernel: turns shapes into things that can be made.

The kernel is pure Python and never imports FreeCAD. Joints live in
:mod:`kernel.joints`; export in :mod:`kernel.export`; OpenSCAD twins in
:mod:`kernel.scad`; the command line in :mod:`kernel.cli`.
"""

from __future__ import annotations

import os

# numba's parallel loops prefer Intel TBB, and the TBB they find is the
# system's (Debian's libtbb12, which FreeCAD brings). Once it is loaded,
# adobe-lagrange (the rib cross-field) can't be imported: its newer TBB
# symbols are missing ("undefined symbol ... get_thread_reference_vertex").
# OpenMP first, as numba's own fallback order allows, avoids the clash.
os.environ.setdefault("NUMBA_THREADING_LAYER_PRIORITY", "omp workqueue tbb")

__version__ = "0.1.0"
