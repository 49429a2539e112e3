"""Picked elements and load settings to the kernel's problem: supports, loads, :func:`shell_problem`.

App side only (never imports FreeCADGui). Supports are vertex sets of the shell
mesh, the union of the vertices on picked edges, faces or vertices of any Part
object (within :data:`SELECTION_TOLERANCE`, by FreeCAD's ``distToShape``), the
boundary or the boundary loops nearest to given points, and the vertices near
given planes: loops and planes are the selectors of a mesh source, as FreeCAD
0.20 reports a click on a mesh as the whole object with the point, not a facet.
The load is a total force or a load per area along a direction, or a pressure
along the vertex normals, on the listed faces of a Part source (else the whole
shell), plus an optional weight of a layer over the whole shell.
"""

from __future__ import annotations

import math

import FreeCAD
import numpy as np
import Part

from kernel.reinforcement.problem import (
    ShellProblem,
    area_load,
    boundary_loop_vertices,
    gravity_load,
    vertex_areas,
    vertices_near_plane,
)
from kernel.reinforcement.settings import Material

from fabkernel_freecad.shell_ribs_inputs import FORCE_PER_AREA, LOAD_KINDS, NO_LOAD, TOTAL_FORCE, ShellRibsInputs, ShellSourceError
from fabkernel_freecad.shell_ribs_mesh import has_faces, selected_faces, shell_mesh

SELECTION_TOLERANCE = 1e-3
"""mm: a mesh vertex lies on a picked edge, face or vertex when it is this close to it.
The mesher puts vertices on the face's edges and surface to ~1e-7 mm; the next ones
are a triangle (> 0.1 mm) away."""


def vertices_on(element, vertices: np.ndarray, tolerance: float = SELECTION_TOLERANCE) -> np.ndarray:
    """(k,) int64: the vertices (n, 3) mm within ``tolerance`` mm of a Part edge, face or vertex
    (FreeCAD's ``distToShape``, on the vertices inside the element's enlarged bounding box)."""
    box = element.BoundBox
    lower = np.array([box.XMin, box.YMin, box.ZMin]) - tolerance
    upper = np.array([box.XMax, box.YMax, box.ZMax]) + tolerance
    candidates = np.flatnonzero(np.all((vertices >= lower) & (vertices <= upper), axis=1))
    near = [
        index for index in candidates.tolist()
        if element.distToShape(Part.Vertex(FreeCAD.Vector(*vertices[index])))[0] <= tolerance
    ]
    return np.asarray(near, dtype=np.int64)


def _element(obj, name: str):
    shape = getattr(obj, "Shape", None)
    if not isinstance(shape, Part.Shape) or shape.isNull():
        raise ShellSourceError(f"{obj.Label}: has no Part shape to pick supports on")
    try:
        element = shape.getElement(name)
    except Exception as err:  # FreeCAD raises Part.OCCError / ValueError for unknown names
        raise ShellSourceError(f"{obj.Label}: {name} is not one of its elements") from err
    if element.ShapeType not in ("Edge", "Face", "Vertex"):
        raise ShellSourceError(f"{obj.Label}.{name}: pick edges, faces or vertices as supports")
    return element


def support_vertices(inputs: ShellRibsInputs, vertices: np.ndarray, faces: np.ndarray) -> np.ndarray:
    """(k,) int64: the fixed vertices of the shell mesh, the union of every support of ``inputs``
    (empty when there is none: the kernel then refuses the problem).

    Raises
    ------
    ShellSourceError
        A picked element touches no vertex of the shell.
    ValueError
        A closed shell has no boundary loop, a plane has no vertex near it, or
        the plane points and normals don't pair up (the kernel's messages).
    """
    chosen = []
    for obj, names in inputs.support_elements:
        for name in names:
            on = vertices_on(_element(obj, name), vertices)
            if not len(on):
                raise ShellSourceError(
                    f"{obj.Label}.{name}: no vertex of the shell lies on it (within {SELECTION_TOLERANCE:g} mm); "
                    "pick edges or faces that touch the shell"
                )
            chosen.append(on)
    if inputs.support_boundary:
        chosen.append(boundary_loop_vertices(vertices, faces))
    for point in inputs.support_loop_points:
        chosen.append(boundary_loop_vertices(vertices, faces, near=np.asarray(point, dtype=np.float64)))
    if len(inputs.support_plane_points) != len(inputs.support_plane_normals):
        raise ValueError(
            f"{len(inputs.support_plane_points)} support plane points but {len(inputs.support_plane_normals)} "
            "normals: give one normal per point"
        )
    for point, normal in zip(inputs.support_plane_points, inputs.support_plane_normals):
        chosen.append(vertices_near_plane(vertices, point, normal, inputs.support_plane_tolerance))
    if not chosen:
        return np.zeros(0, dtype=np.int64)
    return np.unique(np.concatenate(chosen)).astype(np.int64)


def loaded_triangles(inputs: ShellRibsInputs, vertices: np.ndarray, faces: np.ndarray) -> np.ndarray:
    """(m,) bool: the triangles that carry the load: those with their three vertices on one
    of ``inputs.load_faces`` (a Part source), or all of them.

    Raises
    ------
    ShellSourceError
        Load faces on a mesh source, or a listed face with no triangle of the shell.
    """
    if not inputs.load_faces:
        return np.ones(len(faces), dtype=bool)
    if not has_faces(inputs.source) or inputs.source.isDerivedFrom("Mesh::Feature"):
        raise ShellSourceError(f"{inputs.source_label}: load faces need a Part source; a mesh is loaded as a whole")
    loaded = np.zeros(len(faces), dtype=bool)
    for name, face in zip(inputs.load_faces, selected_faces(inputs.source, inputs.load_faces)):
        on = np.zeros(len(vertices), dtype=bool)
        on[vertices_on(face, vertices)] = True
        inside = np.all(on[faces], axis=1)
        if not inside.any():
            raise ShellSourceError(f"{inputs.source_label}.{name}: no triangle of the shell lies on it; pick faces of the shell")
        loaded |= inside
    return loaded


def shell_loads(inputs: ShellRibsInputs, vertices: np.ndarray, faces: np.ndarray) -> np.ndarray:
    """(n, 3) float, N: the forces on the shell's vertices (:func:`kernel.reinforcement.problem.area_load`,
    :func:`kernel.reinforcement.problem.gravity_load`).

    Raises
    ------
    ValueError
        An unknown load kind, a zero direction, a negative value (the kernel's messages for directions).
    """
    if inputs.load_kind not in LOAD_KINDS:
        raise ValueError(f"load kind {inputs.load_kind!r}: must be one of {', '.join(LOAD_KINDS)}")
    for name in ("total_force", "force_per_area", "gravity_density", "gravity_thickness"):
        value = getattr(inputs, name)
        if not (math.isfinite(value) and value >= 0):
            raise ValueError(f"{name} = {value!r}: must be a finite number >= 0")
    loads = np.zeros_like(vertices)
    if inputs.load_kind != NO_LOAD:
        loaded = faces[loaded_triangles(inputs, vertices, faces)]
        if inputs.load_kind == TOTAL_FORCE:
            pressure = inputs.total_force / float(vertex_areas(vertices, loaded).sum())
            loads += area_load(vertices, loaded, pressure, np.asarray(inputs.load_direction, dtype=np.float64))
        elif inputs.load_kind == FORCE_PER_AREA:
            loads += area_load(vertices, loaded, inputs.force_per_area, np.asarray(inputs.load_direction, dtype=np.float64))
        else:
            loads += area_load(vertices, loaded, inputs.force_per_area)
    if inputs.gravity_density > 0:
        thickness = inputs.gravity_thickness or inputs.shell_thickness
        loads += gravity_load(vertices, faces, inputs.gravity_density, thickness,
                              np.asarray(inputs.gravity_direction, dtype=np.float64))
    return loads


def shell_problem(inputs: ShellRibsInputs) -> ShellProblem:
    """The kernel's problem of ``inputs``: the meshed shell, its supports and loads, the limits.

    Raises
    ------
    ShellSourceError, ValueError
        As :func:`shell_mesh`, :func:`support_vertices`, :func:`shell_loads`, and the
        kernel's rules (:class:`kernel.reinforcement.problem.ShellProblem`: no supports, thicknesses, cell size).
    """
    vertices, faces = shell_mesh(inputs.source, inputs.shell_faces, inputs.meshing_size)
    supports = support_vertices(inputs, vertices, faces)
    loads = shell_loads(inputs, vertices, faces)
    material = Material(inputs.youngs_modulus, inputs.allowed_stress)
    return ShellProblem(vertices, faces, inputs.shell_thickness, inputs.max_thickness, supports, loads,
                        inputs.cell_size, material, inputs.min_thickness)
