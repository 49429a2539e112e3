"""The rib-reinforcement problem of thesis 003 ch. 3 (§3.4.1): a shell, its supports and loads.

A :class:`ShellProblem` holds everything the three stages (field, cell
network, cell optimization) read: the shell surface as a triangle mesh with
its constant thickness ``h_s``, the rib thickness limits, the material, the
supported vertices, the per-vertex forces and the target cell size ``H``.

Supports are vertex index sets, chosen by :func:`boundary_loop_vertices`,
:func:`vertices_near_plane` or given directly; loads are per-vertex forces,
built by :func:`area_load` (uniform load or pressure), :func:`gravity_load` and
:func:`point_load`. The samples of the thesis figures are generated in
:mod:`kernel.samples.shells`.

Units: mm, N, MPa (N/mm^2).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import networkx
import numpy as np
import trimesh

from kernel.core.limits import check_part_size, part_size
from kernel.core.parameters import ParameterError, check_positive
from kernel.reinforcement.settings import Material

STANDARD_GRAVITY = 9.80665
"""m/s^2, which is N/kg."""

MAXIMUM_RIB_CELLS = 20_000
"""Cells of the network, estimated as the shell's area over H^2. The samples of
:mod:`kernel.samples.shells` have about a hundred; the streamline tracer
reserves samples and the cell optimization variables in proportion to the
count, and ``--cell-size 1e-3`` on a plate asked for 4 TiB."""

MAXIMUM_CREASE_DEGREES = 30.0
"""degrees: the largest turn of the surface normal across one edge. The cell
network and both solids grow the shell along averaged vertex normals, which
thins it to cos(turn / 2) of h_s at a crease (3.4 % at 30 degrees, 29 % at a
tray's 90-degree fold, where the network's triangles also cut the corner);
the thesis's shells are smooth (the samples turn by at most 5 degrees)."""


@dataclass(frozen=True)
class ShellProblem:
    """A shell to reinforce with ribs: surface, supports, loads and limits.

    Attributes
    ----------
    vertices : (n, 3) float, mm
    faces : (m, 3) int
        An edge-manifold, consistently oriented triangle mesh, open or closed.
    shell_thickness : float, mm
        ``h_s`` >= 0, the constant thickness of the shell that is kept.
    max_thickness : float, mm
        ``h_max`` > 0, the largest rib thickness (out of the surface).
    supports : (k,) int
        Indices of the fixed vertices (zero displacement).
    loads : (n, 3) float, N
        External force on each vertex.
    cell_size : float, mm
        ``H``, the target edge spacing of the cell network.
    material : Material
    min_thickness : float, mm
        Optional smallest rib thickness, 0 <= min_thickness < max_thickness.
    """

    vertices: np.ndarray
    faces: np.ndarray
    shell_thickness: float
    max_thickness: float
    supports: np.ndarray
    loads: np.ndarray
    cell_size: float
    material: Material = field(default_factory=Material)
    min_thickness: float = 0.0

    def __post_init__(self):
        vertices = np.asarray(self.vertices, dtype=float)
        faces = np.asarray(self.faces)
        if vertices.ndim != 2 or vertices.shape[1] != 3 or not np.all(np.isfinite(vertices)):
            raise ValueError(f"vertices must be a finite (n, 3) array, got shape {vertices.shape}")
        if faces.ndim != 2 or faces.shape[1] != 3 or len(faces) == 0:
            raise ValueError(f"faces must be a non-empty (m, 3) int array, got shape {faces.shape}")
        if faces.min() < 0 or faces.max() >= len(vertices):
            raise ValueError(f"faces index vertices 0..{len(vertices) - 1}, got {faces.min()}..{faces.max()}")
        object.__setattr__(self, "vertices", vertices)
        object.__setattr__(self, "faces", faces.astype(np.int64))
        _check_edge_manifold(self.faces)
        _check_open(self.faces)
        _check_smooth(self.vertices, self.faces)
        check_part_size(self.vertices, "shell size", None, "scale the mesh to mm first")
        self._check_thicknesses()
        self._check_supports_and_loads()
        self._check_cell_size()

    def _check_cell_size(self):
        size = part_size(self.vertices)
        cell_size = check_positive("cell_size", self.cell_size)
        object.__setattr__(self, "cell_size", cell_size)
        if cell_size >= size:
            raise ParameterError("cell_size", self.cell_size, f"is not smaller than the shell ({size:.4g} mm, its largest "
                                 "extent): no cell would fit; choose a cell size of a few per cent of the shell")
        area = float(trimesh.Trimesh(self.vertices, self.faces, process=False).area)
        cells = area / cell_size**2
        if cells > MAXIMUM_RIB_CELLS:
            smallest = math.sqrt(area / MAXIMUM_RIB_CELLS)
            raise ParameterError("cell_size", self.cell_size, f"gives about {cells:.3g} cells on {area:.4g} mm^2 of shell, "
                                 f"more than {MAXIMUM_RIB_CELLS:,} (kernel.reinforcement.problem.MAXIMUM_RIB_CELLS); use a cell "
                                 f"size of at least {smallest:.3g} mm")

    def _check_thicknesses(self):
        if not np.isfinite(self.shell_thickness) or self.shell_thickness < 0:
            raise ValueError(f"shell_thickness must be >= 0 mm, got {self.shell_thickness!r}")
        if not np.isfinite(self.max_thickness) or self.max_thickness <= 0:
            raise ValueError(f"max_thickness must be > 0 mm, got {self.max_thickness!r}")
        if not 0 <= self.min_thickness < self.max_thickness:
            raise ValueError(
                f"min_thickness must satisfy 0 <= min_thickness < max_thickness ({self.max_thickness:g} mm), "
                f"got {self.min_thickness!r}"
            )

    def _check_supports_and_loads(self):
        supports = np.unique(np.asarray(self.supports, dtype=np.int64).ravel())
        if len(supports) == 0:
            raise ValueError("supports are missing: the shell would be a mechanism; fix at least three vertices")
        if supports.min() < 0 or supports.max() >= len(self.vertices):
            raise ValueError(f"supports index vertices 0..{len(self.vertices) - 1}, got {supports.min()}..{supports.max()}")
        loads = np.asarray(self.loads, dtype=float)
        if loads.shape != self.vertices.shape or not np.all(np.isfinite(loads)):
            raise ValueError(f"loads must be a finite (n, 3) array of N like vertices {self.vertices.shape}, got {loads.shape}")
        object.__setattr__(self, "supports", supports)
        object.__setattr__(self, "loads", loads)

    @property
    def free_loads(self) -> np.ndarray:
        """(n, 3) float, N: the loads with those on supported vertices removed (the supports carry them)."""
        loads = self.loads.copy()
        loads[self.supports] = 0.0
        return loads


def _check_open(faces: np.ndarray) -> None:
    """Raise ValueError for a closed surface: the cell network needs a boundary."""
    edges = np.sort(faces[:, [0, 1, 1, 2, 2, 0]].reshape(-1, 2), axis=1)
    _, counts = np.unique(edges, axis=0, return_counts=True)
    if not (counts == 1).any():
        raise ValueError(
            "the shell is closed (no boundary edge): the rib layout of thesis 003 ch. 3 needs an open surface with a "
            "boundary, such as a plate, a shelf or a bowl, fixed by supports and loaded; its cell network "
            "can't decompose a closed surface. Cut the part open (remove the faces of its open side or of a "
            "mounting face) and support the cut's rim"
        )


def _check_smooth(vertices: np.ndarray, faces: np.ndarray) -> None:
    """Raise ValueError where the normal turns by more than :data:`MAXIMUM_CREASE_DEGREES` across an edge."""
    surface = trimesh.Trimesh(vertices, faces, process=False)
    turns = np.degrees(surface.face_adjacency_angles)
    creased = int(np.count_nonzero(turns > MAXIMUM_CREASE_DEGREES))
    if creased:
        raise ValueError(
            f"the shell turns by up to {turns.max():.0f} degrees across {creased} edges (creases), more than "
            f"{MAXIMUM_CREASE_DEGREES:g} (kernel.reinforcement.problem.MAXIMUM_CREASE_DEGREES): the rib layout needs a smooth "
            "shell, and at a crease the shell would be built thinner than its thickness. Round the creases (a fillet "
            "radius of a cell size or more, finely meshed), or reinforce each smooth face of the part on its own"
        )


def _check_edge_manifold(faces: np.ndarray) -> None:
    """Raise ValueError when an edge is shared by more than two faces."""
    edges = np.sort(faces[:, [0, 1, 1, 2, 2, 0]].reshape(-1, 2), axis=1)
    unique, counts = np.unique(edges, axis=0, return_counts=True)
    crowded = unique[counts > 2]
    if len(crowded):
        raise ValueError(
            f"the shell is non-manifold: {len(crowded)} edges are shared by more than two faces "
            f"(first: vertices {crowded[0].tolist()}); split or repair it first"
        )


def vertex_areas(vertices: np.ndarray, faces: np.ndarray) -> np.ndarray:
    """(n,) float, mm^2: a third of the area of each incident face (the lumped area)."""
    mesh = trimesh.Trimesh(vertices, faces, process=False)
    areas = np.zeros(len(vertices))
    np.add.at(areas, faces.ravel(), np.repeat(mesh.area_faces / 3.0, 3))
    return areas


def vertex_normals(vertices: np.ndarray, faces: np.ndarray) -> np.ndarray:
    """(n, 3) float: unit area-weighted vertex normals."""
    mesh = trimesh.Trimesh(vertices, faces, process=False)
    normals = np.zeros((len(vertices), 3))
    np.add.at(normals, faces.ravel(), np.repeat(mesh.face_normals * mesh.area_faces[:, None], 3, axis=0))
    lengths = np.linalg.norm(normals, axis=1, keepdims=True)
    return normals / np.where(lengths > 0, lengths, 1.0)


def area_load(vertices: np.ndarray, faces: np.ndarray, pressure: float, direction=None) -> np.ndarray:
    """Per-vertex forces of a load spread uniformly over the surface.

    Parameters
    ----------
    vertices : (n, 3) float, mm
    faces : (m, 3) int
    pressure : float, MPa (N/mm^2)
        Load per unit area.
    direction : (3,) float or None
        A fixed direction (a uniform load, e.g. (0, 0, -1) on a shelf), or
        None for a pressure along the vertex normals (an internal pressure
        when the normals point out of the fluid).

    Returns
    -------
    (n, 3) float, N
    """
    areas = vertex_areas(vertices, faces)
    if direction is None:
        return pressure * areas[:, None] * vertex_normals(vertices, faces)
    unit = _unit(direction, "direction")
    return pressure * areas[:, None] * unit[None, :]


def gravity_load(vertices: np.ndarray, faces: np.ndarray, density: float, thickness: float, down=(0.0, 0.0, -1.0)) -> np.ndarray:
    """Per-vertex weight of a layer of material over the surface.

    Parameters
    ----------
    density : float, kg/m^3
    thickness : float, mm
        Thickness of the layer that weighs (the shell, or a payload spread on it).
    down : (3,) float
        Direction of gravity.

    Returns
    -------
    (n, 3) float, N
    """
    density, thickness = float(density), float(thickness)
    if not (math.isfinite(density) and density >= 0):
        raise ParameterError("density", density, "must be a finite mass per volume >= 0 kg/m^3 (PLA: 1240); "
                             "a load that pulls up is a point or area load along +z")
    if not (math.isfinite(thickness) and thickness >= 0):
        raise ParameterError("thickness", thickness, "must be a finite layer thickness >= 0 mm")
    weight_per_area = density * 1e-9 * thickness * STANDARD_GRAVITY  # N/mm^2
    return area_load(vertices, faces, weight_per_area, down)


def point_load(vertices: np.ndarray, point, force) -> np.ndarray:
    """(n, 3) float, N: ``force`` (3,) N applied at the vertex nearest to ``point`` (3,) mm."""
    vertices = np.asarray(vertices, dtype=float)
    loads = np.zeros_like(vertices)
    nearest = int(np.argmin(np.linalg.norm(vertices - np.asarray(point, dtype=float), axis=1)))
    loads[nearest] = np.asarray(force, dtype=float)
    return loads


def boundary_loops(faces: np.ndarray) -> list[np.ndarray]:
    """The shell's boundary loops, each an (k,) int array of vertex indices in order."""
    mesh = trimesh.Trimesh(np.zeros((int(faces.max()) + 1, 3)), faces, process=False)
    edges = mesh.edges_sorted
    unique, counts = np.unique(edges, axis=0, return_counts=True)
    boundary = unique[counts == 1]
    if len(boundary) == 0:
        return []
    graph = networkx.Graph()
    graph.add_edges_from(boundary.tolist())
    return [np.array([edge[0] for edge in networkx.find_cycle(graph.subgraph(component))])
            for component in networkx.connected_components(graph)]


def boundary_loop_vertices(vertices: np.ndarray, faces: np.ndarray, near=None) -> np.ndarray:
    """Vertices of the boundary: all loops, or the loop nearest to ``near`` (3,) mm.

    Raises ValueError for a closed shell (it has no boundary).
    """
    loops = boundary_loops(np.asarray(faces))
    if not loops:
        raise ValueError("the shell is closed: it has no boundary loop to support; select supports by plane or index")
    if near is None:
        return np.unique(np.concatenate(loops))
    point = np.asarray(near, dtype=float)
    distances = [np.linalg.norm(np.asarray(vertices)[loop] - point, axis=1).min() for loop in loops]
    return np.sort(loops[int(np.argmin(distances))])


def vertices_near_plane(vertices: np.ndarray, point, normal, tolerance: float) -> np.ndarray:
    """(k,) int: vertices within ``tolerance`` mm of the plane through ``point`` with ``normal``.

    Raises ValueError when no vertex is that close, naming the nearest distance.
    """
    vertices = np.asarray(vertices, dtype=float)
    distances = np.abs((vertices - np.asarray(point, dtype=float)) @ _unit(normal, "normal"))
    selected = np.flatnonzero(distances <= tolerance)
    if len(selected) == 0:
        raise ValueError(f"no vertex lies within {tolerance:g} mm of the plane; the nearest is {distances.min():.4g} mm away")
    return selected


def _unit(vector, name: str) -> np.ndarray:
    """``vector`` as a unit (3,) array; ValueError when it is not a non-zero 3-vector."""
    vector = np.asarray(vector, dtype=float)
    if vector.shape != (3,) or not np.all(np.isfinite(vector)) or np.linalg.norm(vector) == 0:
        raise ValueError(f"{name} must be a non-zero 3-vector, got {vector!r}")
    return vector / np.linalg.norm(vector)
