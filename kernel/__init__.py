"""fabkernel: turns shapes into things that can be made.

The kernel is pure Python and never imports FreeCAD. Its three capabilities
each have a façade: :mod:`kernel.joints` (print-in-place joints),
:mod:`kernel.mold_box` (castability and molds) and :mod:`kernel.shell_ribs`
(rib reinforcement). Internals live in packages named for what they are
(:mod:`kernel.core`, :mod:`kernel.mesh`, :mod:`kernel.brep`,
:mod:`kernel.pictures`, :mod:`kernel.print_in_place`, :mod:`kernel.casting`,
:mod:`kernel.reinforcement`, :mod:`kernel.samples`, :mod:`kernel.cli`) and
never import a façade. Importing the package loads nothing else.
"""

__version__ = "0.1.0"
