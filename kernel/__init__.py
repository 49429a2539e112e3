"""fabkernel: turns shapes into things that can be made.

The kernel is pure Python and never imports FreeCAD. Joints live in
:mod:`kernel.joints`; export in :mod:`kernel.export`; OpenSCAD twins in
:mod:`kernel.scad`; the command line in :mod:`kernel.cli`. Importing the
package loads nothing else: each module imports what it needs, and the
optional extras (:mod:`kernel.optional`) only when a capability first runs.
"""

__version__ = "0.1.0"
