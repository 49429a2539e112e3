"""fabkernel: turns shapes into things that can be made.

The kernel is pure Python and never imports FreeCAD. Joints live in
:mod:`kernel.joints`; export in :mod:`kernel.export`; OpenSCAD twins in
:mod:`kernel.scad`; the command line in :mod:`kernel.cli`.
"""

from __future__ import annotations

__version__ = "0.1.0"
