"""fabkernel's FreeCAD workbench: App-side features and their Gui.

Modules without ``_gui`` in their name never import FreeCADGui, so documents
open and recompute headless (``freecadcmd``). The geometry is the kernel's
(:mod:`kernel`); this package converts properties to kernel parameters and
kernel solids to ``Part.Shape``.
"""
