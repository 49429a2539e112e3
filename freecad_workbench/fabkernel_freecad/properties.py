"""Between FreeCAD's property values and the kernel's arrays: vectors, points, meshes, read-only groups.

App side (never imports FreeCADGui) and free of the kernel. Every feature
module reads its vector and quantity properties into numpy arrays (mm) and
writes the kernel's results back through these, so that a value is checked
and converted one way everywhere.
"""

from __future__ import annotations

import FreeCAD
import Mesh
import numpy as np

READ_ONLY = 1
"""``setEditorMode`` value: shown, not editable."""
HIDDEN = 2
"""``setEditorMode`` value: not shown in the property editor."""


def number(quantity_or_number) -> float:
    """A FreeCAD quantity's ``Value`` (internal units: mm, degrees) or a plain number, as a float."""
    return float(getattr(quantity_or_number, "Value", quantity_or_number))


def vector_array(vector) -> np.ndarray:
    """(3,) float64 of a FreeCAD.Vector."""
    return np.array([vector.x, vector.y, vector.z], dtype=np.float64)


def checked_array(vector, name: str, length: int = 3) -> np.ndarray | None:
    """``vector`` (a FreeCAD.Vector or a sequence) as a (length,) float array; None stays None.

    Raises
    ------
    ValueError
        Not ``length`` finite numbers (``name`` in the message).
    """
    if vector is None:
        return None
    if isinstance(vector, FreeCAD.Vector):
        vector = (vector.x, vector.y, vector.z)
    values = np.asarray(vector, dtype=np.float64).reshape(-1)
    if values.shape != (length,) or not np.all(np.isfinite(values)):
        raise ValueError(f"{name} = {vector!r}: must be {length} finite numbers")
    return values


def checked_points(points, name: str) -> np.ndarray:
    """``points`` (FreeCAD.Vectors or (p, 3) numbers) as a (p, 3) float array; None gives (0, 3).

    Raises
    ------
    ValueError
        A point that is not 3 finite numbers (``name`` in the message).
    """
    if points is None:
        return np.zeros((0, 3))
    rows = [(point.x, point.y, point.z) if isinstance(point, FreeCAD.Vector) else point for point in points]
    values = np.asarray(rows, dtype=np.float64).reshape(-1, 3) if len(rows) else np.zeros((0, 3))
    if not np.all(np.isfinite(values)):
        raise ValueError(f"{name}: every point must be 3 finite numbers (mm)")
    return values


def freecad_vector(values) -> FreeCAD.Vector:
    """A FreeCAD.Vector of three numbers (an array row, a tuple)."""
    return FreeCAD.Vector(*(float(value) for value in values))


def point_array(points) -> np.ndarray:
    """(n, 3) float64 of FreeCAD.Vectors (a mesh's or a tessellation's points), mm."""
    return np.array([(point.x, point.y, point.z) for point in points], dtype=np.float64).reshape(-1, 3)


def topology_arrays(points, triangles) -> tuple[np.ndarray, np.ndarray]:
    """``(V, F)``: (n, 3) float64 mm and (m, 3) int64 of a ``Mesh.Topology`` or a ``tessellate`` result."""
    return point_array(points), np.asarray(triangles, dtype=np.int64).reshape(-1, 3)


def freecad_mesh(vertices: np.ndarray, faces: np.ndarray) -> Mesh.Mesh:
    """A FreeCAD mesh of vertices (n, 3) mm and faces (m, 3) indices."""
    return Mesh.Mesh(([FreeCAD.Vector(*row) for row in np.asarray(vertices).tolist()], [tuple(row) for row in np.asarray(faces).tolist()]))


def add_read_only_properties(obj, properties, group: str) -> None:
    """Add ``properties`` ((type, name, tooltip) triples) to ``obj`` in ``group``, read-only."""
    for property_type, name, tooltip in properties:
        obj.addProperty(property_type, name, group, tooltip)
        obj.setEditorMode(name, READ_ONLY)
