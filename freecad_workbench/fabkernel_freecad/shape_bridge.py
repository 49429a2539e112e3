"""Kernel shapes <-> FreeCAD ``Part.Shape``, placements <-> locations.

Shapes cross as in-memory BREP text (:mod:`kernel.brep.occt_text`): FreeCAD's OCCT
and OCP's OCCT are separate libraries in one process.
"""

from __future__ import annotations

import math

import build123d as bd
import FreeCAD
import Part

from kernel.brep.occt_text import from_brep_text, to_brep_text


def to_part_shape(shape: bd.Shape) -> Part.Shape:
    """A ``Part.Shape`` equal to the kernel ``shape``."""
    part_shape = Part.Shape()
    part_shape.importBrepFromString(to_brep_text(shape))
    return part_shape


def from_part_shape(part_shape: Part.Shape) -> bd.Shape:
    """The kernel shape equal to ``part_shape`` (its placement included)."""
    return from_brep_text(part_shape.exportBrepToString())


def single_solid(part_shape: Part.Shape, label: str) -> bd.Solid:
    """The one solid of an object's shape, as a kernel solid.

    Raises
    ------
    ValueError
        The shape holds no solid or several.
    """
    solids = part_shape.Solids
    if len(solids) != 1:
        raise ValueError(f"{label}: must be one solid, it has {len(solids)}")
    return from_part_shape(solids[0])


def placement_to_location(placement: FreeCAD.Placement) -> bd.Location:
    """The build123d location of a FreeCAD placement (mm, degrees)."""
    rotation = placement.Rotation
    base = placement.Base
    return bd.Location((base.x, base.y, base.z), tuple(rotation.Axis), math.degrees(rotation.Angle))


def placement_from_matrix(rows: list[list[float]]) -> FreeCAD.Placement:
    """FreeCAD placement of a 4x4 row-major homogeneous matrix."""
    return FreeCAD.Placement(FreeCAD.Matrix(*[value for row in rows for value in row]))
