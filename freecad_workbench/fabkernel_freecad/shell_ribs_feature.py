"""Reinforce a shell with stress-optimal ribs: the FabShellRibs feature and its network mesh.

App side only (never imports FreeCADGui). Implements thesis
``003_f7a2dd4ed5d9d5f1`` ch. 3 through the kernel: the problem of §3.4.1
(:class:`kernel.reinforcement.problem.ShellProblem`), the field, the cell network and
the cell optimization of §3.5-3.7 (:func:`kernel.reinforcement.pipeline.reinforce`)
and the solid of §3.7 "Inflation" (:func:`kernel.reinforcement.brep.rib_solid_brep`).

The shell is a ``Mesh::Feature`` (its facets, placement applied) or faces of
a Part shape (the listed faces, or all of them), meshed by FreeCAD's
MeshPart (Mefisto) into triangles of at most ``MeshSize`` mm, a fifth of the
cell size by default: the kernel needs a triangle mesh ``(V, F)`` in mm, and
OCCT's own tessellation leaves a plane as two triangles.

Supports are vertex sets of that mesh, the union of

- the vertices lying on picked edges, faces or vertices of any Part object
  (``SupportElements``: within :data:`SELECTION_TOLERANCE`, by FreeCAD's
  ``distToShape``), e.g. the short edges of a shelf;
- the boundary (``SupportBoundary``), or the boundary loop nearest to each of
  ``SupportLoopPoints`` (:func:`kernel.reinforcement.problem.boundary_loop_vertices`);
- the vertices within ``SupportPlaneTolerance`` of planes through
  ``SupportPlanePoints`` with ``SupportPlaneNormals``
  (:func:`kernel.reinforcement.problem.vertices_near_plane`).

The loops and planes are the selectors of a mesh source: FreeCAD 0.20
reports a click on a mesh as the whole object with the point, not a facet.

The load (``LoadKind``) acts on the faces of the source listed in
``LoadElements`` (a Part source; none listed, or a mesh: the whole shell):
a total force ``TotalForce`` (N) or a load per area ``ForcePerArea`` (N/mm^2)
spread uniformly along ``LoadDirection``, or a pressure ``ForcePerArea``
along the vertex normals (:func:`kernel.reinforcement.problem.area_load`); a
``GravityDensity`` (kg/m^3) above 0 adds the weight of a layer of
``GravityThickness`` (the shell thickness by default) over the whole shell
(:func:`kernel.reinforcement.problem.gravity_load`).

``FabShellRibs`` (a ``Part::FeaturePython``) holds all of this as typed
properties; ``execute()`` meshes the source, builds the problem, runs the
kernel and assigns the reinforced solid (one B-rep solid: the shell slab
fused with the ribs) to ``Shape``, the figures to the read-only "Result"
group, and the cell network drawn as block strips coloured by thickness to
the hidden ``NetworkMesh`` / ``NetworkColours``. If the kernel raises, the
message goes to the report view and the feature keeps its last good shape.
``RibPlacement`` stands the ribs on the shell, centres them across it, or
picks by the design (:mod:`kernel.reinforcement.placement`); a document saved before a
property existed gets it, at its default, when it is opened.

``FabShellRibsNetwork`` (a ``Mesh::FeaturePython``) shows that network: every
block of the design wider than the minimum width as its strip of its cell
triangle (the trapezoid of §3.4.1, :func:`kernel.reinforcement.pictures.block_strips`),
a cap just above the top of its rib, coloured by its thickness on a log scale
up to ``h_max`` along the design picture's ramp
(:func:`kernel.reinforcement.pictures.colour_ramp`, Fig. 3.28; red: at ``h_max``). The
colours are one per facet in its ``FaceColors``, which FreeCAD 0.20's own
mesh view draws per face when its ``Coloring`` is on (the castability colours
do the same). It copies its linked ``Ribs`` feature's network on recompute.

The kernel's cross-field imports adobe-lagrange, which ships a newer libtbb
than Debian's; FreeCAD loads Debian's (through OCCT) as soon as Part is
imported, after which lagrange can't load (an undefined TBB symbol). So
lagrange's libtbb must be loaded when FreeCAD starts, before Part; if it was
not, a run fails with :data:`TBB_CLASH_HINT`.

:func:`reinforce_shell` computes a :class:`ShellRibsResult` from
:class:`ShellRibsInputs` without touching a document (the task panel runs it
with a live progress); :func:`add_shell_ribs` adds a computed result as both
objects; :func:`make_shell_ribs` adds the feature (and its network mesh) to
be recomputed.
"""

from __future__ import annotations

import math
import time
from collections.abc import Callable
from dataclasses import dataclass, field, replace

import FreeCAD
import Mesh
import numpy as np
import Part

from kernel.reinforcement.placement import PLACEMENTS
from kernel.reinforcement.streams import PRINTABLE_WALL
from kernel.reinforcement.cells import CellSettings
from kernel.reinforcement.problem import (
    Material,
    ShellProblem,
    area_load,
    boundary_loop_vertices,
    gravity_load,
    vertex_areas,
    vertices_near_plane,
)
from kernel.reinforcement.pictures import VISIBLE_WIDTH, block_strips, colour_ramp
from kernel.reinforcement.pipeline import Reinforcement, reinforce

from fabkernel_freecad.shape_bridge import to_part_shape
from fabkernel_freecad.stateless import StatelessProxy
from kernel.core.progress import Progress, stage


OBJECT_NAME = "FabShellRibs"
NETWORK_SUFFIX = "_network"
SHELL_GROUP, SUPPORT_GROUP, LOAD_GROUP = "Shell", "Supports", "Load"
MATERIAL_GROUP, RIB_GROUP, RESULT_GROUP = "Material", "Ribs", "Result"
READ_ONLY, HIDDEN = 1, 2

TOTAL_FORCE, FORCE_PER_AREA, PRESSURE, NO_LOAD = "Total force", "Force per area", "Pressure along normals", "None"
LOAD_KINDS = (TOTAL_FORCE, FORCE_PER_AREA, PRESSURE, NO_LOAD)
"""``LoadKind`` values: ``TotalForce`` N or ``ForcePerArea`` N/mm^2 along ``LoadDirection``,
``ForcePerArea`` along the vertex normals, or no surface load (gravity alone)."""

MESH_SIZE_SHARE = 0.2
"""A Part shape is meshed with triangle edges of at most this share of the cell size H
(when ``MeshSize`` is 0): 1.6 mm for the shelf's H = 8 mm, about the 2,400 triangles
of thesis Table 3.1 (the shelf comes out at ~1,900)."""
SELECTION_TOLERANCE = 1e-3
"""mm: a mesh vertex lies on a picked edge, face or vertex when it is this close to it.
The mesher puts vertices on the face's edges and surface to ~1e-7 mm; the next ones
are a triangle (> 0.1 mm) away."""
PROGRESS_TOTAL = 100
"""The combined progress of a run goes from 0 to this."""
PROGRESS_SHARES = {"mesh": 0.05, "kernel": 0.7, "solid": 0.25}
"""Shares of the progress: meshing the source and the problem, the kernel's three
stages (field, network, cells; each iteration of the cells reported) and the solid."""
TBB_CLASH_HINT = (
    "the rib cross-field can't load adobe-lagrange: FreeCAD loaded Debian's older libtbb (through OCCT) "
    "before lagrange's own; its library must be loaded first, when FreeCAD starts"
)
NETWORK_GAP_SHARE = 0.01
"""The network's strips float this share of h_max above their ribs' tops (0.04 mm for 4 mm
ribs), so that they show over the solid instead of fighting its top faces for the depth buffer."""
UNITS = {"App::PropertyPressure": "MPa", "App::PropertyForce": "N"}
"""Properties read and written in these units (FreeCAD's internal ones are kPa and mN)."""


class ShellSourceError(ValueError):
    """The source can't be reinforced: no mesh or faces, or a picked element is not usable."""


@dataclass(frozen=True)
class ShellRibsInputs:
    """Everything a reinforcement reads, as plain values (mm, N, MPa, kg/m^3).

    Attributes
    ----------
    source : Mesh::Feature or an object with a Part shape
    shell_faces : tuple of str
        ``"Face<i>"`` of a Part source; empty: all its faces.
    mesh_size : float, mm
        Largest triangle edge when a Part source is meshed; 0: ``MESH_SIZE_SHARE * cell_size``.
    support_elements : tuple of (object, tuple of str)
        Picked edges, faces or vertices of Part objects; the shell's vertices on them are fixed.
    support_boundary : bool
        Fix every boundary vertex.
    support_loop_points : tuple of (3,) float, mm
        Fix the boundary loop nearest to each point.
    support_plane_points, support_plane_normals : tuple of (3,) float
        Fix the vertices within ``support_plane_tolerance`` (mm) of each plane.
    load_faces : tuple of str
        ``"Face<i>"`` of a Part source that carry the load; empty: the whole shell.
    load_kind : str
        One of :data:`LOAD_KINDS`.
    total_force : float, N
    force_per_area : float, N/mm^2 (MPa)
    load_direction : (3,) float
    gravity_density : float, kg/m^3
        0: no weight.
    gravity_thickness : float, mm
        0: the shell thickness.
    gravity_direction : (3,) float
    youngs_modulus, allowed_stress : float, MPa
    shell_thickness, max_thickness, min_thickness, cell_size, min_feature : float, mm
    rib_placement : str
        One of :data:`kernel.reinforcement.placement.PLACEMENTS`: where the ribs sit across the shell.
    iterations : int
        Largest number of local-global iterations of the cell optimization.
    """

    source: object = None
    shell_faces: tuple = ()
    mesh_size: float = 0.0
    support_elements: tuple = ()
    support_boundary: bool = False
    support_loop_points: tuple = ()
    support_plane_points: tuple = ()
    support_plane_normals: tuple = ()
    support_plane_tolerance: float = 0.01
    load_faces: tuple = ()
    load_kind: str = TOTAL_FORCE
    total_force: float = 20.0
    force_per_area: float = 0.001
    load_direction: tuple = (0.0, 0.0, -1.0)
    gravity_density: float = 0.0
    gravity_thickness: float = 0.0
    gravity_direction: tuple = (0.0, 0.0, -1.0)
    youngs_modulus: float = field(default_factory=lambda: Material().youngs_modulus)
    allowed_stress: float = field(default_factory=lambda: Material().allowed_stress)
    shell_thickness: float = 1.0
    max_thickness: float = 4.0
    min_thickness: float = 0.0
    cell_size: float = 8.0
    min_feature: float = PRINTABLE_WALL
    rib_placement: str = "auto"
    iterations: int = field(default_factory=lambda: CellSettings().iterations)

    def with_(self, **changes) -> ShellRibsInputs:
        return replace(self, **changes)

    @property
    def source_label(self) -> str:
        return self.source.Label if self.source is not None else "no source"

    @property
    def meshing_size(self) -> float:
        """mm: the largest triangle edge a Part source is meshed with."""
        return self.mesh_size if self.mesh_size > 0 else MESH_SIZE_SHARE * self.cell_size


PROPERTIES = (
    ("App::PropertyLength", "MeshSize", SHELL_GROUP, "mesh_size",
     "Largest triangle edge when a Part shape is meshed for the kernel (mm; 0: a fifth of the cell size)"),
    ("App::PropertyBool", "SupportBoundary", SUPPORT_GROUP, "support_boundary", "Fix every boundary vertex of the shell"),
    ("App::PropertyVectorList", "SupportLoopPoints", SUPPORT_GROUP, "support_loop_points",
     "Fix the boundary loop nearest to each point (mm): the selector for a mesh"),
    ("App::PropertyVectorList", "SupportPlanePoints", SUPPORT_GROUP, "support_plane_points",
     "A point (mm) of each support plane; the vertices near the plane are fixed"),
    ("App::PropertyVectorList", "SupportPlaneNormals", SUPPORT_GROUP, "support_plane_normals",
     "The normal of each support plane, one per point"),
    ("App::PropertyLength", "SupportPlaneTolerance", SUPPORT_GROUP, "support_plane_tolerance",
     "Vertices this close to a support plane are fixed (mm)"),
    ("App::PropertyEnumeration", "LoadKind", LOAD_GROUP, "load_kind",
     "Total force along the direction, force per area along it, pressure along the normals, or none (gravity alone)"),
    ("App::PropertyForce", "TotalForce", LOAD_GROUP, "total_force", "The load, spread uniformly over the loaded faces (N)"),
    ("App::PropertyPressure", "ForcePerArea", LOAD_GROUP, "force_per_area",
     "Load per area (N/mm^2 = MPa): along the direction, or along the normals for a pressure"),
    ("App::PropertyVector", "LoadDirection", LOAD_GROUP, "load_direction", "Direction of the load (used as a unit vector)"),
    ("App::PropertyFloat", "GravityDensity", LOAD_GROUP, "gravity_density",
     "Density of a layer whose weight loads the whole shell (kg/m^3; 0: no weight)"),
    ("App::PropertyLength", "GravityThickness", LOAD_GROUP, "gravity_thickness",
     "Thickness of the weighing layer (mm; 0: the shell thickness)"),
    ("App::PropertyVector", "GravityDirection", LOAD_GROUP, "gravity_direction", "Direction of gravity"),
    ("App::PropertyPressure", "YoungsModulus", MATERIAL_GROUP, "youngs_modulus", "Young's modulus E (MPa)"),
    ("App::PropertyPressure", "AllowedStress", MATERIAL_GROUP, "allowed_stress",
     "sigma_0, the bound on every block's largest stress (MPa)"),
    ("App::PropertyLength", "ShellThickness", RIB_GROUP, "shell_thickness", "h_s, the constant thickness of the shell kept (mm)"),
    ("App::PropertyLength", "MaxThickness", RIB_GROUP, "max_thickness", "h_max, the tallest rib, out of the surface (mm)"),
    ("App::PropertyLength", "MinThickness", RIB_GROUP, "min_thickness", "The lowest rib (mm), below the largest"),
    ("App::PropertyLength", "CellSize", RIB_GROUP, "cell_size", "H, the target spacing of the ribs (mm)"),
    ("App::PropertyLength", "MinFeature", RIB_GROUP, "min_feature", "Nothing thinner than this in the solid (mm): the printer's smallest wall"),
    ("App::PropertyEnumeration", "RibPlacement", RIB_GROUP, "rib_placement",
     "Ribs standing on the shell, centered across it (half beyond each face), or auto: centered where they work "
     "mostly in tension"),
    ("App::PropertyInteger", "Iterations", RIB_GROUP, "iterations", "Largest number of local-global iterations of the cell optimization"),
)
"""(type, name, group, :class:`ShellRibsInputs` field, tooltip) of the plain input properties;
``Source``, ``SupportElements`` and ``LoadElements`` are links (see :func:`add_input_properties`)."""
ENUMERATIONS = {"LoadKind": LOAD_KINDS, "RibPlacement": PLACEMENTS}
"""The values of the enumeration properties."""

RESULT_PROPERTIES = (
    ("App::PropertyVolume", "RibVolume", "The ribs' volume, the optimizer's sum of (3.1) (mm^3)"),
    ("App::PropertyVolume", "SolidVolume", "Volume of the reinforced solid: shell slab and ribs (mm^3)"),
    ("App::PropertyVolume", "ShellVolume", "Volume of the shell slab alone, h_s times the area (mm^3)"),
    ("App::PropertyFloat", "LargestStressRatio", "The largest block stress over sigma_0 (at most 1 when the design holds)"),
    ("App::PropertyInteger", "OverloadedBlocks", "Blocks over sigma_0 that are full at h_max (0: the design holds)"),
    ("App::PropertyInteger", "Cells", "Cells of the network"),
    ("App::PropertyInteger", "NetworkTriangles", "Triangles of the cell network"),
    ("App::PropertyInteger", "ShellTriangles", "Triangles of the shell mesh the kernel was given"),
    ("App::PropertyInteger", "SupportedVertices", "Fixed vertices of the shell mesh"),
    ("App::PropertyVector", "LoadSum", "Sum of the forces on the shell's vertices (N)"),
    ("App::PropertyFloat", "Seconds", "Wall time of the run, s"),
)
NETWORK_PROPERTIES = (
    ("Mesh::PropertyMeshKernel", "NetworkMesh", "The cell network's blocks as strips (what FabShellRibsNetwork shows)"),
    ("App::PropertyColorList", "NetworkColours", "One colour per facet of NetworkMesh: the block's thickness, log scale"),
)


# --- the shell as a triangle mesh ----------------------------------------------------------


def is_mesh_source(obj) -> bool:
    """True for a Mesh::Feature with facets."""
    return obj is not None and obj.isDerivedFrom("Mesh::Feature") and obj.Mesh.CountFacets > 0


def has_faces(obj) -> bool:
    """True for an object with a Part shape that has faces."""
    shape = getattr(obj, "Shape", None)
    return isinstance(shape, Part.Shape) and not shape.isNull() and len(shape.Faces) > 0


def is_shell_ribs(obj) -> bool:
    """True for a FabShellRibs feature."""
    return isinstance(getattr(obj, "Proxy", None), ShellRibs)


def is_network_mesh(obj) -> bool:
    """True for a FabShellRibsNetwork mesh."""
    return isinstance(getattr(obj, "Proxy", None), ShellRibsNetwork)


def can_reinforce(obj) -> bool:
    """True for a mesh or a Part object with faces that is not itself a reinforcement or its network."""
    if is_shell_ribs(obj) or is_network_mesh(obj):
        return False
    return is_mesh_source(obj) or has_faces(obj)


def face_names(names) -> tuple[str, ...]:
    """The ``"Face<i>"`` among sub-element names, in order, once each."""
    faces = [name for name in names if name.startswith("Face") and name[4:].isdigit()]
    return tuple(dict.fromkeys(faces))


def _selected_faces(source, names) -> list:
    shape = source.Shape
    faces = []
    for name in names:
        if not (name.startswith("Face") and name[4:].isdigit() and 1 <= int(name[4:]) <= len(shape.Faces)):
            raise ShellSourceError(f"{source.Label}: {name} is not one of its {len(shape.Faces)} faces")
        faces.append(shape.getElement(name))
    return faces


def _arrays(points, triangles) -> tuple[np.ndarray, np.ndarray]:
    vertices = np.array([(point.x, point.y, point.z) for point in points], dtype=np.float64).reshape(-1, 3)
    return vertices, np.asarray(triangles, dtype=np.int64).reshape(-1, 3)


def shell_mesh(source, shell_faces=(), mesh_size: float = 1.0) -> tuple[np.ndarray, np.ndarray]:
    """The shell as a triangle mesh in mm, vertices at the same position merged.

    Parameters
    ----------
    source : Mesh::Feature or an object with a Part shape
        A mesh gives its facets (placement applied); a Part shape the listed
        faces (all when ``shell_faces`` is empty), meshed by MeshPart's Mefisto
        with triangle edges of at most ``mesh_size``, placement applied.
    shell_faces : sequence of str
        ``"Face<i>"`` (1-based) of a Part source.
    mesh_size : float, mm

    Returns
    -------
    vertices : (n, 3) float64, mm
    faces : (m, 3) int64, oriented like the source's faces

    Raises
    ------
    ShellSourceError
        No source, no facets or faces, a listed face that is not one of the shape's.
    """
    from kernel.mesh.io import merged

    if source is None:
        raise ShellSourceError("no Source: link a mesh, a shell or faces of a Part shape to reinforce")
    if source.isDerivedFrom("Mesh::Feature"):
        if source.Mesh.CountFacets == 0:
            raise ShellSourceError(f"{source.Label}: the mesh has no facets")
        vertices, faces = _arrays(*source.Mesh.Topology)
    else:
        if not has_faces(source):
            raise ShellSourceError(f"{source.Label}: has no faces to reinforce")
        if not (math.isfinite(mesh_size) and mesh_size > 0):
            raise ShellSourceError(f"mesh size {mesh_size!r} mm: must be a positive length")
        import MeshPart

        chosen = _selected_faces(source, shell_faces) if shell_faces else list(source.Shape.Faces)
        mesh = MeshPart.meshFromShape(Shape=Part.Compound(chosen), MaxLength=float(mesh_size))
        if mesh.CountFacets == 0:
            raise ShellSourceError(f"{source.Label}: meshing its faces gave no triangles")
        vertices, faces = _arrays(*mesh.Topology)
    mesh = merged(vertices, faces)
    faces = np.asarray(mesh.faces, dtype=np.int64)
    faces = faces[(faces[:, 0] != faces[:, 1]) & (faces[:, 1] != faces[:, 2]) & (faces[:, 2] != faces[:, 0])]
    return np.asarray(mesh.vertices, dtype=np.float64), faces


# --- supports and loads from picked elements ----------------------------------------------------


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
    for name, face in zip(inputs.load_faces, _selected_faces(inputs.source, inputs.load_faces)):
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


# --- running the kernel ----------------------------------------------------------------------



def network_strips(reinforcement: Reinforcement) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """The cell network's blocks as coloured caps on the ribs, for a mesh object (Fig. 3.28).

    Every block wider than :data:`kernel.reinforcement.pictures.VISIBLE_WIDTH` times the design's
    narrowest (all of positive width when they are equal), as in the design picture, is
    its strip of its triangle (:func:`kernel.reinforcement.pictures.block_strips`, two facets: the
    rib's footprint on that side of its stream), moved along the triangle's normal to
    the top of its rib, ``h_s`` plus its thickness, and :data:`NETWORK_GAP_SHARE` of
    ``h_max`` above it. Its colour is its thickness on a log scale from the thinnest
    shown block to ``h_max`` (:func:`kernel.reinforcement.pictures.colour_ramp`): red is a rib at
    the largest thickness (all of them when every block is, as on the shelf).

    Returns
    -------
    V : (4k, 3) float64, mm
    F : (2k, 3) int64
    colours : (2k, 3) float, 0..1
    """
    design, problem = reinforcement.design, reinforcement.problem
    beams = design.beams
    normalized = design.width / beams.side_height
    narrowest = normalized.min(initial=0.0)
    shown = normalized > 0 if normalized.max(initial=0.0) <= VISIBLE_WIDTH * narrowest else normalized > VISIBLE_WIDTH * narrowest
    corners = beams.vertices[beams.triangles]
    normals = np.cross(corners[:, 1] - corners[:, 0], corners[:, 2] - corners[:, 0])
    normals /= np.linalg.norm(normals, axis=1, keepdims=True)
    strips = block_strips(beams.vertices, beams.triangles, normalized)
    lift = problem.shell_thickness + design.thickness + NETWORK_GAP_SHARE * problem.max_thickness
    strips = strips + lift[:, :, None, None] * normals[:, None, None, :]
    picked = np.argwhere(shown)
    quads = strips[picked[:, 0], picked[:, 1]]
    thickness = design.thickness[shown]
    positive = thickness[thickness > 0]
    low, high = (float(positive.min()) if len(positive) else problem.max_thickness), problem.max_thickness
    if high > low:
        shares = (np.log(np.clip(thickness, low, high)) - math.log(low)) / (math.log(high) - math.log(low))
    else:
        shares = np.ones(len(thickness))
    base = 4 * np.arange(len(quads))
    faces = np.vstack([np.column_stack([base, base + 1, base + 2]), np.column_stack([base, base + 2, base + 3])])
    colours = colour_ramp(shares)
    return quads.reshape(-1, 3), faces.astype(np.int64), np.vstack([colours, colours])


def _mesh(vertices: np.ndarray, faces: np.ndarray) -> Mesh.Mesh:
    return Mesh.Mesh(([FreeCAD.Vector(*row) for row in vertices.tolist()], [tuple(row) for row in faces.tolist()]))


@dataclass(frozen=True)
class RibSolid:
    """The reinforced solid of a design, as a Part shape.

    Attributes
    ----------
    shape : Part.Shape
        One solid: the shell slab fused with the ribs.
    volume : float, mm^3
        The kernel's volume of it.
    shell_volume : float, mm^3
    kernel_solid : object
        The kernel's result (:class:`kernel.reinforcement.brep.RibBrep`).
    """

    shape: Part.Shape
    volume: float
    shell_volume: float
    kernel_solid: object


def rib_solid(problem: ShellProblem, reinforcement: Reinforcement, min_feature: float,
              placement: str = "auto") -> RibSolid:
    """The B-rep solid of a reinforcement (:func:`kernel.reinforcement.brep.rib_solid_brep`) as a Part shape.

    Raises
    ------
    ValueError
        A bad ``min_feature`` or ``placement`` (the kernel's message).
    GeometryError
        A rib or the union is invalid (the kernel's message).
    """
    from kernel.reinforcement.brep import rib_solid_brep  # here: it loads OCP's booleans, which opening a document need not wait for

    brep = rib_solid_brep(problem, reinforcement.network, reinforcement.design, min_feature=min_feature,
                          placement=placement)
    return RibSolid(to_part_shape(brep.solid), float(brep.volume), float(brep.shell_volume), brep)


@dataclass(frozen=True)
class ShellRibsResult:
    """A finished reinforcement, not yet in a document.

    Attributes
    ----------
    inputs : ShellRibsInputs
    problem : kernel.reinforcement.problem.ShellProblem
    reinforcement : kernel.reinforcement.pipeline.Reinforcement
    solid : RibSolid
    network : (V, F, colours)
        :func:`network_strips`.
    seconds : float
        Wall time of the whole run (meshing, kernel, solid).
    """

    inputs: ShellRibsInputs
    problem: ShellProblem
    reinforcement: Reinforcement
    solid: RibSolid
    network: tuple
    seconds: float

    @property
    def design(self):
        return self.reinforcement.design

    @property
    def cells(self) -> int:
        return int(len(self.reinforcement.network.cell_sizes))

    def network_mesh(self) -> Mesh.Mesh:
        vertices, faces, _ = self.network
        return _mesh(vertices, faces)

    def network_colours(self) -> list[tuple[float, float, float]]:
        return [tuple(float(value) for value in row) for row in self.network[2]]

    def figures(self) -> dict:
        """The result's key figures (mm^3, N, s), as the ``Result`` properties hold them."""
        design = self.design
        return {
            "rib_volume": float(design.volume),
            "solid_volume": self.solid.volume,
            "shell_volume": self.solid.shell_volume,
            "largest_stress_ratio": float(design.max_stress_ratio),
            "overloaded_blocks": int(design.overloaded),
            "cells": self.cells,
            "network_triangles": int(len(self.reinforcement.network.triangles)),
            "shell_triangles": int(len(self.problem.faces)),
            "supported_vertices": int(len(self.problem.supports)),
            "load_sum": tuple(float(value) for value in self.problem.loads.sum(axis=0)),
            "seconds": self.seconds,
        }


def reinforce_shell(inputs: ShellRibsInputs, progress: Progress | None = None) -> ShellRibsResult:
    """Reinforce the shell of ``inputs``; no document is changed.

    ``progress(done, total, message)`` goes from 0 to :data:`PROGRESS_TOTAL`: meshing,
    the kernel's field, network and each cell iteration, then the solid.

    Raises
    ------
    ShellSourceError, ValueError
        The source or a support can't be used, or an input breaks a kernel rule
        (:func:`shell_problem`; e.g. "supports are missing").
    GeometryError
        The solid could not be built (the kernel's message).
    """
    start = time.perf_counter()
    shares = PROGRESS_SHARES
    kernel_start, solid_start = shares["mesh"], shares["mesh"] + shares["kernel"]
    stage(progress, 0.0, 0.0, PROGRESS_TOTAL)(0, 1, "meshing the shell")
    problem = shell_problem(inputs)
    stage(progress, 0.0, kernel_start, PROGRESS_TOTAL)(1, 1, f"{len(problem.faces)} triangles, {len(problem.supports)} supported vertices")
    settings = replace(CellSettings(), iterations=int(inputs.iterations))
    try:
        reinforcement = reinforce(problem, settings, progress=stage(progress, kernel_start, solid_start, PROGRESS_TOTAL))
    except ImportError as err:
        if "tbb" not in str(err).lower():
            raise
        raise ImportError(TBB_CLASH_HINT + f" ({err})") from err
    stage(progress, solid_start, 1.0, PROGRESS_TOTAL)(0, 1, "solid: sweeping and fusing the ribs")
    solid = rib_solid(problem, reinforcement, inputs.min_feature, inputs.rib_placement)
    network = network_strips(reinforcement)
    stage(progress, solid_start, 1.0, PROGRESS_TOTAL)(1, 1, "done")
    return ShellRibsResult(inputs, problem, reinforcement, solid, network, time.perf_counter() - start)


# --- properties --------------------------------------------------------------------------


def _read(obj, property_type: str, name: str):
    value = getattr(obj, name)
    if property_type in UNITS:
        return float(value.getValueAs(UNITS[property_type]))
    if property_type == "App::PropertyLength":
        return float(value.Value)
    if property_type == "App::PropertyVector":
        return (value.x, value.y, value.z)
    if property_type == "App::PropertyVectorList":
        return tuple((vector.x, vector.y, vector.z) for vector in value)
    return value


def _write(obj, property_type: str, name: str, value) -> None:
    if property_type in UNITS:
        value = FreeCAD.Units.Quantity(f"{float(value)!r} {UNITS[property_type]}")
    elif property_type == "App::PropertyVector":
        value = FreeCAD.Vector(*(float(component) for component in value))
    elif property_type == "App::PropertyVectorList":
        value = [FreeCAD.Vector(*(float(component) for component in vector)) for vector in value]
    elif property_type == "App::PropertyInteger":
        value = int(value)
    setattr(obj, name, value)


def add_input_properties(obj) -> None:
    """Add the links (``Source``, ``SupportElements``, ``LoadElements``) and :data:`PROPERTIES` to ``obj``."""
    obj.addProperty("App::PropertyLinkSub", "Source", SHELL_GROUP,
                    "The mesh, shell or faces to reinforce (faces of a Part shape; none listed: all its faces)")
    obj.addProperty("App::PropertyLinkSubList", "SupportElements", SUPPORT_GROUP,
                    "Edges, faces or vertices of Part objects: the shell's vertices on them are fixed")
    obj.addProperty("App::PropertyLinkSub", "LoadElements", LOAD_GROUP,
                    "Faces of the source that carry the load (none: the whole shell)")
    for property_type, name, group, _, tooltip in PROPERTIES:
        obj.addProperty(property_type, name, group, tooltip)
    for name, values in ENUMERATIONS.items():
        setattr(obj, name, list(values))


def add_missing_input_properties(obj) -> None:
    """Add the :data:`PROPERTIES` that a document saved by an older version lacks, with their defaults."""
    defaults = ShellRibsInputs()
    for property_type, name, group, field_name, tooltip in PROPERTIES:
        if name not in obj.PropertiesList:
            obj.addProperty(property_type, name, group, tooltip)
            if name in ENUMERATIONS:
                setattr(obj, name, list(ENUMERATIONS[name]))
            _write(obj, property_type, name, getattr(defaults, field_name))


def add_result_properties(obj) -> None:
    for property_type, name, tooltip in RESULT_PROPERTIES:
        obj.addProperty(property_type, name, RESULT_GROUP, tooltip)
        obj.setEditorMode(name, READ_ONLY)
    for property_type, name, tooltip in NETWORK_PROPERTIES:
        obj.addProperty(property_type, name, RESULT_GROUP, tooltip)
        obj.setEditorMode(name, HIDDEN)


def write_inputs(obj, inputs: ShellRibsInputs) -> None:
    """Set every input property of ``obj`` from ``inputs``."""
    obj.Source = (inputs.source, list(inputs.shell_faces)) if inputs.source is not None else None
    obj.SupportElements = [(element_obj, tuple(names)) for element_obj, names in inputs.support_elements]
    obj.LoadElements = (inputs.source, list(inputs.load_faces)) if inputs.load_faces and inputs.source is not None else None
    for property_type, name, _, field_name, _ in PROPERTIES:
        _write(obj, property_type, name, getattr(inputs, field_name))


def inputs_of(obj) -> ShellRibsInputs:
    """The :class:`ShellRibsInputs` a FabShellRibs feature's properties hold.

    Raises
    ------
    ShellSourceError
        ``LoadElements`` names another object than the source.
    """
    source, shell_faces = obj.Source if obj.Source is not None else (None, ())
    load_faces = ()
    if obj.LoadElements is not None:
        load_object, load_faces = obj.LoadElements
        if load_object is not source:
            raise ShellSourceError(f"{obj.Label}: LoadElements must be faces of the source {getattr(source, 'Label', None)}")
    values = {field_name: _read(obj, property_type, name) for property_type, name, _, field_name, _ in PROPERTIES}
    elements = tuple((element_obj, tuple(names)) for element_obj, names in obj.SupportElements)
    return ShellRibsInputs(source=source, shell_faces=tuple(shell_faces), support_elements=elements,
                           load_faces=tuple(load_faces), **values)


def write_result(obj, result: ShellRibsResult) -> None:
    """Fill the "Result" group and the hidden network of ``obj`` from ``result`` and set its shape."""
    figures = result.figures()
    obj.RibVolume = figures["rib_volume"]
    obj.SolidVolume = figures["solid_volume"]
    obj.ShellVolume = figures["shell_volume"]
    obj.LargestStressRatio = figures["largest_stress_ratio"]
    obj.OverloadedBlocks = figures["overloaded_blocks"]
    obj.Cells = figures["cells"]
    obj.NetworkTriangles = figures["network_triangles"]
    obj.ShellTriangles = figures["shell_triangles"]
    obj.SupportedVertices = figures["supported_vertices"]
    obj.LoadSum = FreeCAD.Vector(*figures["load_sum"])
    obj.Seconds = figures["seconds"]
    obj.NetworkMesh = result.network_mesh()
    obj.NetworkColours = result.network_colours()
    obj.Shape = result.solid.shape


class ShellRibs(StatelessProxy):
    """Proxy of FabShellRibs: the reinforced solid of its inputs, recomputed by the kernel."""

    def __init__(self, obj):
        obj.Proxy = self
        add_input_properties(obj)
        add_result_properties(obj)
        obj.setEditorMode("Placement", HIDDEN)  # the solid lies where the shell is
        write_inputs(obj, ShellRibsInputs())

    def onDocumentRestored(self, obj):
        add_missing_input_properties(obj)

    def execute(self, obj):
        try:
            result = reinforce_shell(inputs_of(obj))
        except Exception as err:
            FreeCAD.Console.PrintError(f"{obj.Label}: {err}\n")
            raise
        write_result(obj, result)


class ShellRibsNetwork(StatelessProxy):
    """Proxy of FabShellRibsNetwork: the linked reinforcement's network, one colour per facet."""

    def __init__(self, obj):
        obj.Proxy = self
        obj.addProperty("App::PropertyLink", "Ribs", "Network", "The reinforcement whose cell network is shown")
        obj.addProperty("App::PropertyColorList", "FaceColors", "Network", "One colour per facet: the block's thickness, log scale")
        obj.setEditorMode("FaceColors", READ_ONLY)
        obj.setEditorMode("Placement", HIDDEN)

    def execute(self, obj):
        try:
            ribs = obj.Ribs
            if ribs is None or not is_shell_ribs(ribs):
                raise ValueError("no Ribs linked: link a FabShellRibs feature")
            if len(ribs.NetworkColours) != ribs.NetworkMesh.CountFacets:
                raise ValueError(f"{ribs.Label}: its network is stale; recompute it")
        except Exception as err:
            FreeCAD.Console.PrintError(f"{obj.Label}: {err}\n")
            raise
        obj.Mesh = ribs.NetworkMesh.copy()
        obj.FaceColors = list(ribs.NetworkColours)


def _attach_view_providers(ribs, network) -> None:
    if FreeCAD.GuiUp:
        from fabkernel_freecad import shell_ribs_gui

        shell_ribs_gui.attach_ribs_view_provider(ribs.ViewObject)
        if network is not None:
            shell_ribs_gui.attach_network_view_provider(network.ViewObject)


def make_network_mesh(doc, ribs, name: str | None = None):
    """Add a FabShellRibsNetwork of ``ribs`` (label ``<label>_network``) to ``doc``; not recomputed."""
    network = doc.addObject("Mesh::FeaturePython", name or f"{ribs.Name}{NETWORK_SUFFIX}")
    ShellRibsNetwork(network)
    network.Ribs = ribs
    network.Label = f"{ribs.Label}{NETWORK_SUFFIX}"
    return network


def network_meshes(ribs) -> list:
    """The FabShellRibsNetwork meshes showing ``ribs``."""
    return [obj for obj in ribs.InList if is_network_mesh(obj) and obj.Ribs == ribs]


def make_shell_ribs(doc, source=None, name: str = OBJECT_NAME, inputs: ShellRibsInputs | None = None,
                    with_network: bool = True, **values):
    """Add a FabShellRibs feature to ``doc`` (and its FabShellRibsNetwork mesh); returns the feature.

    Parameters
    ----------
    doc : FreeCAD.Document
    source : Mesh::Feature or an object with a Part shape, optional
        Overrides ``inputs.source``; the shell is all its faces unless ``inputs`` lists some.
    name : str
        Object name (the network's is ``<name>_network``).
    inputs : ShellRibsInputs, optional
        The defaults when None.
    with_network : bool
        Also add the network mesh.
    **values
        Property values by property name (``ShellThickness=0.5``, ``SupportElements=[(plane, "Edge1")]``).

    The view providers are attached only when the GUI is up. The document is not recomputed.
    """
    inputs = inputs or ShellRibsInputs()
    if source is not None:
        inputs = inputs.with_(source=source)
    ribs = doc.addObject("Part::FeaturePython", name)
    ShellRibs(ribs)
    if inputs.source is not None:
        ribs.Label = f"{inputs.source.Label} ribs"
    write_inputs(ribs, inputs)
    for property_name, value in values.items():
        setattr(ribs, property_name, value)
    network = make_network_mesh(doc, ribs) if with_network else None
    _attach_view_providers(ribs, network)
    return ribs


def add_shell_ribs(doc, result: ShellRibsResult, name: str = OBJECT_NAME):
    """Add a computed ``result`` to ``doc``: the FabShellRibs feature holding its inputs and
    solid, and its FabShellRibsNetwork mesh; both up to date (no kernel run). Returns
    ``(ribs, network)``. If adding fails, what was added is removed and the error raised.
    No transaction is opened (the GUI command runs this inside one).
    """
    created = []
    try:
        ribs = doc.addObject("Part::FeaturePython", name)
        created.append(ribs)
        ShellRibs(ribs)
        ribs.Label = f"{result.inputs.source_label} ribs"
        write_inputs(ribs, result.inputs)
        write_result(ribs, result)
        network = make_network_mesh(doc, ribs)
        created.append(network)
        network.Mesh = result.network_mesh()
        network.FaceColors = result.network_colours()
        for obj in created:
            obj.purgeTouched()
    except Exception:
        for obj in reversed(created):
            if doc.getObject(obj.Name) is not None:
                doc.removeObject(obj.Name)
        raise
    _attach_view_providers(ribs, network)
    return ribs, network

