"""Export for print: one STL holding both bodies of every selected joint (App side).

Also registered with FreeCAD's File > Export ("fabkernel joints, print in
place"). The mesh comes from the kernel (:func:`kernel.brep.export.write_stl`):
watertight, written to a temporary file and renamed.
"""

from __future__ import annotations

from pathlib import Path

from kernel.brep.export import write_stl

from fabkernel_freecad.shape_bridge import from_part_shape


def printable_solids(objects) -> dict:
    """Kernel solids of the objects' shapes, named ``<Label>_<n>``, in order.

    Raises
    ------
    ValueError
        No object holds a solid.
    """
    bodies = {}
    for obj in objects:
        shape = getattr(obj, "Shape", None)
        for index, solid in enumerate(shape.Solids if shape is not None else []):
            bodies[f"{obj.Label}_{index + 1}"] = from_part_shape(solid)
    if not bodies:
        raise ValueError("nothing to print: select joints (or other solids) first")
    return bodies


def export_for_print(objects, filename) -> Path:
    """Write one binary STL with every solid of ``objects`` (mm); return its path."""
    path = Path(filename)
    if path.suffix.lower() != ".stl":
        raise ValueError(f"output {path.name}: must end in .stl")
    return write_stl(path, printable_solids(objects))


def export(objects, filename):
    """FreeCAD exporter entry point (File > Export)."""
    export_for_print(objects, filename)
