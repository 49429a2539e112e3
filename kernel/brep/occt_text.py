"""Shapes as OCCT BREP text: the in-memory bridge to FreeCAD's ``Part.Shape``.

FreeCAD's OCCT (7.6 in Debian's 0.20) and OCP's are different libraries in
one process; a shape crosses between them as BREP text
(``Part.Shape.importBrepFromString`` / ``exportBrepToString``), never as a
pointer.
"""

from __future__ import annotations

import io

import build123d as bd
from OCP.BRep import BRep_Builder
from OCP.BRepTools import BRepTools
from OCP.TopoDS import TopoDS_Shape

from kernel.core.errors import GeometryError


def to_brep_text(shape: bd.Shape) -> str:
    """OCCT BREP text of ``shape`` (locations included)."""
    buffer = io.BytesIO()
    bd.export_brep(shape, buffer)
    return buffer.getvalue().decode("ascii")


def from_brep_text(text: str) -> bd.Shape:
    """The shape held by OCCT BREP ``text``.

    Raises
    ------
    GeometryError
        ``text`` is not BREP or holds no shape.
    """
    shape = TopoDS_Shape()
    try:
        BRepTools.Read_s(shape, io.BytesIO(text.encode("ascii")), BRep_Builder())
    except Exception as err:  # OCP raises Standard_Failure subclasses
        raise GeometryError(f"unreadable BREP text ({err})") from err
    if shape.IsNull():
        raise GeometryError("the BREP text holds no shape")
    return bd.Shape.cast(shape)
