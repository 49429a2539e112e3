"""The stress-optimal cross-field of a shell (thesis 003 §3.6, Notes 3.10.1-2): the rib layout's first stage.

The lightest beam continuum carrying the loads with stresses bounded by
sigma_0 comes from its dual, a convex problem in the displacements (3.11):
maximize ``f.u`` subject to ``|lambda_i(eps^t +- (h / 2) eps^b)| <= eps_0``,
with the membrane strain (3.12) and the discrete shape operator of Grinspun
et al. (3.13); that is four second-order cones per triangle (3.14, with
(3.11)'s h / 2 where (3.14) prints h), solved by Clarabel
(:func:`optimize_strain_field`). The principal strain directions count only
where the field is *salient* (:func:`salient_faces`); :func:`complete_cross_field`
extends them with adobe-lagrange's smoothest 4-direction field (Knöppel et
al. 2013) in place of the thesis's greedy mixed-integer solve, and
:func:`stress_cross_field` runs the stage. The face frames, the (a, b, c)
storage of strains and the sign of dihedral angles are set out in
``docs/notes/reinforcement.md``.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from scipy.sparse import coo_matrix, csc_matrix, csr_matrix, hstack, identity, vstack

from kernel.core.optional import import_optional
from kernel.core.tbb_order import prefer_bundled_tbb

DEGENERATE_AREA = 1e-12
"""A face whose area is below this share of the squared mean edge length is
degenerate: its gradient (1 / area) would swamp the cone program. Three
collinear corners give ~1e-16 in floating point; 1e-12 leaves slivers with
a 1e-6 aspect ratio in."""
CRITICAL_STRAIN = 0.9999
"""A principal strain is critical (stress may be carried) when its magnitude is
at least this share of eps_0. Clarabel leaves the strains of faces that carry
stress (nonzero dual, :attr:`StrainField.load_share`) within 3e-7 of eps_0 on
the test meshes, and those of faces that carry none at a central value that
can come as close as 9e-4 of eps_0 (a tension plate and a bent cylinder): 0.9
would call a third of the unstressed faces critical, 1 - 1e-4 none of them."""
STRAIN_ANISOTROPY = 0.25
"""The principal directions are defined when the principal strains differ by
at least this share of eps_0 (regime 2, equal critical strains, differs by 0).
A quarter keeps single-family zones (regime 3, the other strain anywhere in
(-eps_0, eps_0)) whose second strain the solver leaves at up to 0.75 eps_0."""


@dataclass(frozen=True)
class FieldOperators:
    """The discrete strain operators of a triangle mesh (§3.6.3).

    Attributes
    ----------
    normals : (m, 3) float
        Unit face normals (right-hand rule on the corner order).
    frames : (m, 2, 3) float
        Orthonormal tangent frame (t1, t2) of every face, t1 along the first
        edge, t2 = n x t1.
    areas : (m,) float, mm^2
        Face areas.
    tensile : (3 m, 3 n) scipy.sparse.csr_matrix, 1/mm
        (a, b, c) of the tensile strain (3.12) from the displacements
        ``u.reshape(-1)`` (mm): dimensionless strains.
    bending : (3 m, 3 n) scipy.sparse.csr_matrix, 1/mm^2
        (a, b, c) of the bending strain (3.13), 1/mm, from the displacements.
    hinges : (e, 4) int
        Interior edges as (edge start, edge end, opposite corner in the face
        that runs the edge start to end, opposite corner in the other face).
    dihedral : (e, 3 n) scipy.sparse.csr_matrix, 1/mm
        Linearized change of every hinge's dihedral angle (radians) from the
        displacements (mm).
    """

    normals: np.ndarray
    frames: np.ndarray
    areas: np.ndarray
    tensile: csr_matrix
    bending: csr_matrix
    hinges: np.ndarray
    dihedral: csr_matrix


@dataclass(frozen=True)
class StrainField:
    """The solution of the cone program (3.14).

    Attributes
    ----------
    displacements : (n, 3) float, mm
        Optimal displacements u (zero on fixed vertices and on vertices in
        no face). Only their strains are determined by the problem; where the
        bound is slack the interior-point solver returns a central value.
    frames : (m, 2, 3) float
        Face tangent frames of :class:`FieldOperators`.
    normals : (m, 3) float
        Unit face normals.
    tensile_strain : (m, 2, 2) float
        Tensile strain eps^t in the face frames, dimensionless.
    bending_strain : (m, 2, 2) float, 1/mm
        Bending strain eps^b in the face frames.
    top_strain, bottom_strain : (m, 2, 2) float
        eps^t + thickness / 2 eps^b and eps^t - thickness / 2 eps^b, the
        strains of the surfaces at +- thickness / 2 along the normal.
    strain_bound : float
        eps_0, the bound on every principal strain.
    thickness : float, mm
        h of (3.11).
    objective : float, N mm
        f . u at the solution (the weight of the optimal continuum is
        proportional to it, E / sigma_0 f.u with eps_0 = sigma_0 / E).
    load_share : (m, 2) float, N mm
        The part of f . u carried by each face's top and bottom surface,
        sum_cones of the first component of the cone's dual (its stress)
        in the solver's units, scaled back: strong duality makes the shares
        sum to ``objective``. By (3.19) a share is eps_0 (|lambda_1| +
        |lambda_2|) / 2 of the stress dual to the face's strain, so it is
        proportional to the optimal continuum's beam volume on the face and
        zero where no beams are needed (regime 4).
    status : str
        Clarabel's status ("Solved", "AlmostSolved", ...), or "ZeroLoad" when
        every force is zero and no solve ran.
    iterations : int
        Interior-point iterations.
    solve_time : float, s
        Clarabel's own solve time (assembly excluded).
    """

    displacements: np.ndarray
    frames: np.ndarray
    normals: np.ndarray
    tensile_strain: np.ndarray
    bending_strain: np.ndarray
    top_strain: np.ndarray
    bottom_strain: np.ndarray
    strain_bound: float
    thickness: float
    objective: float
    load_share: np.ndarray
    status: str
    iterations: int
    solve_time: float


@dataclass(frozen=True)
class CrossField:
    """A per-face cross-field and where it came from.

    Attributes
    ----------
    directions : (m, 3) float
        One unit tangent vector of every face's cross; the other is
        ``normal x direction`` (and both negated).
    salient : (m,) bool
        Faces whose direction comes from the optimal strain (kept exactly);
        the others are completed by the smoothest cross-field.
    strain_field : StrainField
        The optimal strain the salient directions follow.
    """

    directions: np.ndarray
    salient: np.ndarray
    strain_field: StrainField


def components_to_tensors(components: np.ndarray) -> np.ndarray:
    """Symmetric tensors (m, 2, 2) from their (a, b, c) components (m, 3).

    [[a + b, c], [c, a - b]]: a the mean of the diagonal, b half its
    difference, c the off-diagonal entry.
    """
    components = np.asarray(components, dtype=float).reshape(-1, 3)
    mean, difference, shear = components.T
    tensors = np.empty((len(components), 2, 2))
    tensors[:, 0, 0] = mean + difference
    tensors[:, 1, 1] = mean - difference
    tensors[:, 0, 1] = tensors[:, 1, 0] = shear
    return tensors


def _validate_mesh(vertices, faces) -> tuple[np.ndarray, np.ndarray]:
    """(n, 3) float and (m, 3) int64 arrays, or ValueError naming what is wrong."""
    vertices = np.asarray(vertices, dtype=float)
    if vertices.ndim != 2 or vertices.shape[1] != 3 or len(vertices) < 3:
        raise ValueError(f"vertices must be an (n, 3) array with n >= 3, got shape {vertices.shape}")
    if not np.all(np.isfinite(vertices)):
        raise ValueError("vertices must be finite; found NaN or infinity")
    faces_in = np.asarray(faces)
    if faces_in.ndim != 2 or faces_in.shape[1] != 3 or len(faces_in) == 0:
        raise ValueError(f"faces must be an (m, 3) integer array with m >= 1, got shape {faces_in.shape}")
    if not np.issubdtype(faces_in.dtype, np.integer):
        raise ValueError(f"faces must hold integer vertex indices, got dtype {faces_in.dtype}")
    faces = faces_in.astype(np.int64)
    if faces.min() < 0 or faces.max() >= len(vertices):
        raise ValueError(f"faces index vertices 0..{len(vertices) - 1}, found indices {faces.min()}..{faces.max()}")
    repeated = (faces[:, 0] == faces[:, 1]) | (faces[:, 1] == faces[:, 2]) | (faces[:, 0] == faces[:, 2])
    if repeated.any():
        raise ValueError(f"face {int(np.flatnonzero(repeated)[0])} repeats a vertex: {faces[repeated][0].tolist()}")
    return vertices, faces


def face_frames(vertices: np.ndarray, faces: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Unit normals (m, 3), tangent frames (m, 2, 3) and areas (m,) mm^2 of the faces.

    t1 runs along the first edge (corner 0 to corner 1), t2 = n x t1.
    Raises ValueError on a degenerate face (area below :data:`DEGENERATE_AREA`
    of the squared mean edge length).
    """
    corners = vertices[faces]
    first_edge = corners[:, 1] - corners[:, 0]
    doubled = np.cross(first_edge, corners[:, 2] - corners[:, 0])
    doubled_area = np.linalg.norm(doubled, axis=1)
    edge_lengths = np.linalg.norm(corners - np.roll(corners, -1, axis=1), axis=2)
    floor = DEGENERATE_AREA * float(np.mean(edge_lengths)) ** 2
    degenerate = 0.5 * doubled_area <= floor
    if degenerate.any():
        index = int(np.flatnonzero(degenerate)[0])
        raise ValueError(f"face {index} is degenerate (area {0.5 * doubled_area[index]:.3g} mm^2); remove slivers first")
    normals = doubled / doubled_area[:, None]
    tangent = first_edge / np.linalg.norm(first_edge, axis=1)[:, None]
    frames = np.stack([tangent, np.cross(normals, tangent)], axis=1)
    return normals, frames, 0.5 * doubled_area


def mesh_hinges(faces: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Interior edges of a consistently oriented manifold mesh.

    Returns
    -------
    hinges : (e, 4) int
        (start, end, opposite corner of the face running start -> end,
        opposite corner of the face running end -> start).
    hinge_faces : (e, 2) int
        The two faces, in the same order.

    Raises ValueError if an edge has more than two faces or two faces run it
    the same way (inconsistent orientation).
    """
    starts = faces.reshape(-1)
    ends = np.roll(faces, -1, axis=1).reshape(-1)
    opposite = np.roll(faces, -2, axis=1).reshape(-1)
    face_of = np.repeat(np.arange(len(faces)), 3)
    directed = starts * (int(faces.max()) + 1) + ends
    order = np.argsort(directed, kind="stable")
    if np.any(np.diff(directed[order]) == 0):
        index = order[np.flatnonzero(np.diff(directed[order]) == 0)[0]]
        raise ValueError(
            f"edge ({starts[index]}, {ends[index]}) is run the same way by two faces: "
            "the mesh is non-manifold or inconsistently oriented"
        )
    low, high = np.minimum(starts, ends), np.maximum(starts, ends)
    undirected = low * (int(faces.max()) + 1) + high
    order = np.argsort(undirected, kind="stable")
    keys = undirected[order]
    boundaries = np.flatnonzero(np.diff(np.r_[-1, keys, -1]))
    counts = np.diff(boundaries)
    if np.any(counts > 2):
        index = order[boundaries[np.flatnonzero(counts > 2)[0]]]
        raise ValueError(f"edge ({low[index]}, {high[index]}) has more than two faces: the mesh is non-manifold")
    pair_starts = boundaries[:-1][counts == 2]
    first, second = order[pair_starts], order[pair_starts + 1]
    # A hinge runs as its first corner's face runs the edge; the other face runs it backwards (checked above).
    hinges = np.stack([starts[first], ends[first], opposite[first], opposite[second]], axis=1)
    hinge_faces = np.stack([face_of[first], face_of[second]], axis=1)
    return hinges, hinge_faces


def dihedral_angles(vertices: np.ndarray, hinges: np.ndarray) -> np.ndarray:
    """Signed dihedral angles (e,) radians of hinges, positive where convex.

    The angle between the normals of the two faces of each hinge, signed by
    (n1 x n2) . edge, with n1 the normal of the face that runs the edge from
    its start to its end.
    """
    start, end, left, right = (vertices[hinges[:, k]] for k in range(4))
    edge = end - start
    normal_left = np.cross(edge, left - start)
    normal_right = np.cross(right - start, edge)
    normal_left /= np.linalg.norm(normal_left, axis=1)[:, None]
    normal_right /= np.linalg.norm(normal_right, axis=1)[:, None]
    sine = np.einsum("ij,ij->i", np.cross(normal_left, normal_right), edge / np.linalg.norm(edge, axis=1)[:, None])
    return np.arctan2(sine, np.einsum("ij,ij->i", normal_left, normal_right))


def dihedral_gradient(vertices: np.ndarray, hinges: np.ndarray) -> csr_matrix:
    """Linearized dihedral angle change (e, 3 n) 1/mm of every hinge.

    The discrete-shells gradient (Grinspun et al. 2003, Wardetzky et al.
    2007): an opposite corner moving along its face's normal by d turns that
    face by -d / height about the edge; the edge corners take the rest by
    their position along the edge, so rigid motions change nothing.
    """
    start, end, left, right = (vertices[hinges[:, k]] for k in range(4))
    edge = end - start
    length = np.linalg.norm(edge, axis=1)
    unit_edge = edge / length[:, None]
    normal_left = np.cross(edge, left - start)
    normal_right = np.cross(right - start, edge)
    doubled_left = np.linalg.norm(normal_left, axis=1)
    doubled_right = np.linalg.norm(normal_right, axis=1)
    # n / height = n * length / (2 A).
    left_term = normal_left * (length / doubled_left**2)[:, None]
    right_term = normal_right * (length / doubled_right**2)[:, None]
    along_left = np.einsum("ij,ij->i", left - start, unit_edge) / length
    along_right = np.einsum("ij,ij->i", right - start, unit_edge) / length
    gradient = np.stack(
        [
            (1 - along_left)[:, None] * left_term + (1 - along_right)[:, None] * right_term,
            along_left[:, None] * left_term + along_right[:, None] * right_term,
            -left_term,
            -right_term,
        ],
        axis=1,
    )  # (e, 4, 3)
    rows = np.repeat(np.arange(len(hinges)), 12)
    columns = (3 * hinges[:, :, None] + np.arange(3)).reshape(-1)
    return csr_matrix((gradient.reshape(-1), (rows, columns)), shape=(len(hinges), 3 * len(vertices)))


def tensile_strain_operator(vertices: np.ndarray, faces: np.ndarray, frames: np.ndarray, areas: np.ndarray, normals: np.ndarray) -> csr_matrix:
    """(a, b, c) of the tensile strain (3.12), a (3 m, 3 n) matrix, 1/mm.

    With the hat-function gradients g_i = n x e_jk / (2 A) (in-plane, mm^-1)
    written in the frame as (g_i1, g_i2), the strain
    1/2 (t_alpha . grad u t_beta + t_beta . grad u t_alpha) has
    a = 1/2 sum g_i . u_i, b = 1/2 sum (g_i1 t1 - g_i2 t2) . u_i and
    c = 1/2 sum (g_i2 t1 + g_i1 t2) . u_i.
    """
    corners = vertices[faces]
    opposite_edges = np.roll(corners, -2, axis=1) - np.roll(corners, -1, axis=1)  # e_jk for corner i
    gradients = np.cross(normals[:, None, :], opposite_edges) / (2 * areas)[:, None, None]  # (m, 3, 3)
    in_frame = np.einsum("mij,mkj->mik", gradients, frames)  # (m, corner, 2)
    first, second = frames[:, 0], frames[:, 1]
    g1, g2 = in_frame[..., 0:1], in_frame[..., 1:2]
    coefficients = np.stack(
        [
            0.5 * gradients,
            0.5 * (g1 * first[:, None] - g2 * second[:, None]),
            0.5 * (g2 * first[:, None] + g1 * second[:, None]),
        ],
        axis=1,
    )  # (m, component, corner, axis)
    rows = np.broadcast_to((3 * np.arange(len(faces)))[:, None, None, None] + np.arange(3)[None, :, None, None], coefficients.shape)
    columns = np.broadcast_to((3 * faces)[:, None, :, None] + np.arange(3)[None, None, None, :], coefficients.shape)
    return csr_matrix((coefficients.reshape(-1), (rows.reshape(-1), columns.reshape(-1))), shape=(3 * len(faces), 3 * len(vertices)))


def bending_strain_operator(
    vertices: np.ndarray, faces: np.ndarray, frames: np.ndarray, areas: np.ndarray, hinges: np.ndarray, hinge_faces: np.ndarray, dihedral: csr_matrix
) -> csr_matrix:
    """(a, b, c) of the bending strain (3.13), a (3 m, 3 n) matrix, 1/mm^2.

    Each hinge adds theta l / (2 A) t t^T to both its faces, t the unit
    in-plane perpendicular of the edge in that face: in components
    theta l / (4 A) (1, cos 2 phi, sin 2 phi) with phi the angle of t in the
    frame. Boundary edges add nothing.
    """
    edge = vertices[hinges[:, 1]] - vertices[hinges[:, 0]]
    length = np.linalg.norm(edge, axis=1)
    rows, columns, weights = [], [], []
    for side in range(2):
        face = hinge_faces[:, side]
        # The in-plane perpendicular is the edge turned by 90 degrees: t = (-e2, e1) / l in the frame.
        along = np.einsum("ej,ekj->ek", edge, frames[face]) / length[:, None]
        phi = np.arctan2(along[:, 0], -along[:, 1])
        scale = length / (4 * areas[face])
        for component, values in enumerate((scale, scale * np.cos(2 * phi), scale * np.sin(2 * phi))):
            rows.append(3 * face + component)
            columns.append(np.arange(len(hinges)))
            weights.append(values)
    spread = coo_matrix(
        (np.concatenate(weights), (np.concatenate(rows), np.concatenate(columns))), shape=(3 * len(faces), len(hinges))
    ).tocsr()
    return (spread @ dihedral).tocsr()


def field_problem_operators(vertices, faces) -> FieldOperators:
    """The strain operators of the field problem (3.12)-(3.13) on a mesh.

    Parameters
    ----------
    vertices : (n, 3) float, mm
    faces : (m, 3) int
        Consistently oriented manifold triangles (open or closed).

    Returns
    -------
    FieldOperators
    """
    vertices, faces = _validate_mesh(vertices, faces)
    normals, frames, areas = face_frames(vertices, faces)
    hinges, hinge_faces = mesh_hinges(faces)
    dihedral = dihedral_gradient(vertices, hinges)
    return FieldOperators(
        normals=normals,
        frames=frames,
        areas=areas,
        tensile=tensile_strain_operator(vertices, faces, frames, areas, normals),
        bending=bending_strain_operator(vertices, faces, frames, areas, hinges, hinge_faces, dihedral),
        hinges=hinges,
        dihedral=dihedral,
    )


def solver_settings():
    """Clarabel settings with its printing off (the kernel never prints).

    The KKT systems are factored by QDLDL, not by the faer that Clarabel's
    "auto" picks above a few thousand triangles. Measured on 2 shared cores,
    neither wins everywhere: on a 10k-triangle plate QDLDL takes 6-8 s
    against faer's 9.5-13.6 s (one or two threads); on a 10k-triangle open
    tube, whose KKT factor fills more, 36-41 s against 17-26 s. Pass
    ``settings`` with ``direct_solve_method = "faer"`` for tube-like shells.
    """
    clarabel = import_optional("clarabel")  # the ribs extra

    settings = clarabel.DefaultSettings()
    settings.verbose = False
    settings.direct_solve_method = "qdldl"
    return settings


def _validate_loads(vertex_count: int, fixed, forces, thickness, strain_bound) -> tuple[np.ndarray, np.ndarray, float, float]:
    """Checked supports (k,) int, forces (n, 3), thickness and bound, or ValueError."""
    forces = np.asarray(forces, dtype=float)
    if forces.shape != (vertex_count, 3):
        raise ValueError(f"forces must have shape ({vertex_count}, 3), one force per vertex, got {forces.shape}")
    if not np.all(np.isfinite(forces)):
        raise ValueError("forces must be finite; found NaN or infinity")
    fixed_in = np.asarray(fixed).reshape(-1)
    if fixed_in.size and not np.issubdtype(fixed_in.dtype, np.integer):
        raise ValueError(f"fixed must hold integer vertex indices, got dtype {fixed_in.dtype}")
    fixed = np.unique(fixed_in.astype(np.int64))
    if fixed.size and (fixed[0] < 0 or fixed[-1] >= vertex_count):
        raise ValueError(f"fixed indexes vertices 0..{vertex_count - 1}, found {fixed[0]}..{fixed[-1]}")
    thickness = float(thickness)
    if not math.isfinite(thickness) or thickness < 0:
        raise ValueError(f"thickness must be a finite length >= 0 mm, got {thickness}")
    strain_bound = float(strain_bound)
    if not math.isfinite(strain_bound) or strain_bound <= 0:
        raise ValueError(f"strain_bound must be finite and > 0, got {strain_bound}")
    return fixed, forces, thickness, strain_bound


def _cone_program(surface_operator: csr_matrix, load: np.ndarray):
    """Clarabel data (P, q, A, b, cones) of (3.14) with eps_0 = 1.

    Variables x = (u, s): free displacements u and per-face strain components
    s = (a, b, c) of the top then the bottom surfaces, tied by
    ``surface_operator @ u - s = 0``; each (a, b, c) lies in the two cones
    (1 - a, b, c) and (1 + a, b, c).
    """
    clarabel = import_optional("clarabel")  # the ribs extra

    strain_rows, displacement_count = surface_operator.shape
    groups = strain_rows // 3
    variable_count = displacement_count + strain_rows
    equality = hstack([surface_operator, -identity(strain_rows, format="csr")], format="csr")
    # Cone rows: s_cone = b - A x. Per group g, rows 6 g .. 6 g + 5:
    # (1 - a, b, c) then (1 + a, b, c).
    group = np.arange(groups)
    cone_rows = 6 * group[:, None] + np.arange(6)
    strain_column = displacement_count + 3 * group[:, None] + np.array([0, 1, 2, 0, 1, 2])
    signs = np.broadcast_to(np.array([1.0, -1, -1, -1, -1, -1]), cone_rows.shape)
    cones_matrix = csr_matrix((signs.reshape(-1), (cone_rows.reshape(-1), strain_column.reshape(-1))), shape=(6 * groups, variable_count))
    constraint = vstack([equality, cones_matrix], format="csc")
    offsets = np.zeros(strain_rows + 6 * groups)
    offsets[strain_rows::3] = 1.0
    objective = np.concatenate([-load, np.zeros(strain_rows)])
    quadratic = csc_matrix((variable_count, variable_count))
    cones = [clarabel.ZeroConeT(strain_rows)] + [clarabel.SecondOrderConeT(3)] * (2 * groups)
    return quadratic, objective, constraint, offsets, cones


def optimize_strain_field(vertices, faces, fixed, forces, thickness, strain_bound=1.0, *, settings=None) -> StrainField:
    """Solve the stress-optimal field problem (3.14) for displacements.

    maximize f . u subject to |lambda_i(eps^t(u) +- thickness / 2 eps^b(u))|
    <= strain_bound on every face, u = 0 on the supports.

    Parameters
    ----------
    vertices : (n, 3) float, mm
    faces : (m, 3) int
        Consistently oriented manifold triangles, open or closed.
    fixed : (k,) int
        Supported vertices; their displacement is zero.
    forces : (n, 3) float, N
        Load on every vertex.
    thickness : float, mm
        The shell thickness h of (3.11); the two surfaces sit at
        +- thickness / 2 along the normal. The thesis uses half the largest
        rib thickness. 0 gives a membrane (no bending constraint).
    strain_bound : float, default 1.0
        eps_0 = sigma_0 / E, dimensionless. The optimal u scales with it.
    settings : clarabel.DefaultSettings, optional
        Solver settings; by default Clarabel's with printing off.

    Returns
    -------
    StrainField

    Raises
    ------
    ValueError
        On bad shapes or values, on a load on a vertex in no face, and when
        the supports are missing (the shell is a mechanism for the load, so
        f . u grows without bound) or the solver fails.

    Notes
    -----
    The program is solved in scaled units: displacements in units of
    strain_bound * L (L the bounding-box diagonal) and forces over the sum
    of their magnitudes, so strains and displacements are O(1) for any
    size, load and bound; the solution is scaled back.
    """
    vertices, faces = _validate_mesh(vertices, faces)
    fixed, forces, thickness, strain_bound = _validate_loads(len(vertices), fixed, forces, thickness, strain_bound)
    operators = field_problem_operators(vertices, faces)
    used = np.zeros(len(vertices), dtype=bool)
    used[faces.reshape(-1)] = True
    stray = ~used & np.any(forces != 0, axis=1)
    if stray.any():
        raise ValueError(f"vertex {int(np.flatnonzero(stray)[0])} carries a force but belongs to no face")
    free = used.copy()
    free[fixed] = False
    free_columns = (3 * np.flatnonzero(free)[:, None] + np.arange(3)).reshape(-1)
    displacements = np.zeros((len(vertices), 3))
    status, iterations, solve_time = "ZeroLoad", 0, 0.0
    load_share = np.zeros((len(faces), 2))
    load = forces.reshape(-1)[free_columns]
    load_scale = float(np.linalg.norm(forces[free], axis=1).sum())
    if load_scale > 0:  # otherwise every load is zero or sits on a support: nothing moves
        clarabel = import_optional("clarabel")  # the ribs extra

        length = float(np.linalg.norm(vertices[used].max(axis=0) - vertices[used].min(axis=0)))
        half = 0.5 * thickness
        top = operators.tensile + half * operators.bending
        bottom = operators.tensile - half * operators.bending
        surface_operator = (length * vstack([top, bottom], format="csr"))[:, free_columns]
        program = _cone_program(surface_operator, load / load_scale)
        solver = clarabel.DefaultSolver(*program, settings if settings is not None else solver_settings())
        solution = solver.solve()
        status = str(solution.status).split(".")[-1]
        iterations, solve_time = int(solution.iterations), float(solution.solve_time)
        if status in ("DualInfeasible", "AlmostDualInfeasible"):
            membrane = " (thickness 0 leaves flat regions free to move out of plane)" if thickness == 0 else ""
            raise ValueError(
                "the field problem is unbounded: the supports are missing or too few, so the shell "
                f"moves as a mechanism under the load{membrane}; fix more vertices (fixed)"
            )
        if status not in ("Solved", "AlmostSolved"):
            raise ValueError(f"the field cone program did not solve (Clarabel status {status}); check supports and loads")
        scaled = np.asarray(solution.x)[: len(free_columns)]
        displacements.reshape(-1)[free_columns] = strain_bound * length * scaled
        # Cone duals after the 6 m equality rows: (surface, face, cone, component).
        cone_duals = np.asarray(solution.z)[6 * len(faces) :].reshape(2, len(faces), 2, 3)
        load_share = (strain_bound * length * load_scale) * cone_duals[..., 0].sum(axis=2).T
    flat = displacements.reshape(-1)
    tensile = components_to_tensors(operators.tensile @ flat)
    bending = components_to_tensors(operators.bending @ flat)
    return StrainField(
        displacements=displacements,
        frames=operators.frames,
        normals=operators.normals,
        tensile_strain=tensile,
        bending_strain=bending,
        top_strain=tensile + 0.5 * thickness * bending,
        bottom_strain=tensile - 0.5 * thickness * bending,
        strain_bound=strain_bound,
        thickness=thickness,
        objective=float(forces.reshape(-1) @ flat),
        load_share=load_share,
        status=status,
        iterations=iterations,
        solve_time=solve_time,
    )


def _surface_saliency(strain: np.ndarray, bound: float, critical: float, anisotropy: float) -> tuple[np.ndarray, np.ndarray]:
    """Per face of one surface: salient (m,) bool and principal strain gap (m,)."""
    eigenvalues = np.linalg.eigvalsh(strain)
    gap = eigenvalues[:, 1] - eigenvalues[:, 0]
    largest = np.abs(eigenvalues).max(axis=1)
    return (largest >= critical * bound) & (gap >= anisotropy * bound), gap


def _check_thresholds(critical: float, anisotropy: float) -> None:
    if not 0 < critical <= 1:
        raise ValueError(f"critical must be a share of the strain bound in (0, 1], got {critical}")
    if not 0 < anisotropy <= 2:
        raise ValueError(f"anisotropy must be a share of the strain bound in (0, 2], got {anisotropy}")


def salient_faces(field: StrainField, *, critical: float = CRITICAL_STRAIN, anisotropy: float = STRAIN_ANISOTROPY) -> np.ndarray:
    """Faces where the optimal strain defines beam directions (§3.6.3).

    A face is salient when, on its top or bottom surface, a principal strain
    reaches ``critical * strain_bound`` in magnitude and the two principal
    strains differ by at least ``anisotropy * strain_bound``: regimes 1 (two
    opposite critical strains) and 3 (one critical strain), not 2 (equal
    critical strains) or 4 (no critical strain).

    Parameters
    ----------
    field : StrainField
    critical : float, default :data:`CRITICAL_STRAIN`
        Share of eps_0 a principal strain must reach.
    anisotropy : float, default :data:`STRAIN_ANISOTROPY`
        Share of eps_0 the principal strains must differ by.

    Returns
    -------
    (m,) bool
    """
    _check_thresholds(critical, anisotropy)
    top, _ = _surface_saliency(field.top_strain, field.strain_bound, critical, anisotropy)
    bottom, _ = _surface_saliency(field.bottom_strain, field.strain_bound, critical, anisotropy)
    return top | bottom


def strain_directions(field: StrainField, *, critical: float = CRITICAL_STRAIN, anisotropy: float = STRAIN_ANISOTROPY) -> np.ndarray:
    """Principal strain direction of every face, averaged as a cross (m, 3).

    The principal angles phi of the top and bottom strains are averaged as
    4-fold directions, arg(sum w exp(4 i phi)) / 4, weighted by each
    surface's principal strain gap and counting only the salient surfaces of
    a salient face (both surfaces elsewhere). Unit tangent vectors in 3-D.
    """
    _check_thresholds(critical, anisotropy)
    total = np.zeros(len(field.frames), dtype=complex)
    weights_all = []
    for strain in (field.top_strain, field.bottom_strain):
        salient, gap = _surface_saliency(strain, field.strain_bound, critical, anisotropy)
        # Angle of the first principal axis: tan(2 phi) = 2 A12 / (A11 - A22).
        phi = 0.5 * np.arctan2(2 * strain[:, 0, 1], strain[:, 0, 0] - strain[:, 1, 1])
        weights_all.append((salient, gap * np.exp(4j * phi)))
    any_salient = weights_all[0][0] | weights_all[1][0]
    for salient, weighted in weights_all:
        total += np.where(any_salient, salient * weighted, weighted)
    angle = 0.25 * np.angle(total)
    return np.cos(angle)[:, None] * field.frames[:, 0] + np.sin(angle)[:, None] * field.frames[:, 1]


def complete_cross_field(vertices, faces, directions, salient) -> np.ndarray:
    """Extend the salient faces' crosses to the whole mesh (m, 3).

    The smoothest face-based 4-direction field of adobe-lagrange
    (``lagrange.polyddg.compute_smooth_direction_field``, Knöppel et al.
    2013) aligned with the salient faces' directions; those are then put back
    exactly. With no salient face, the globally smoothest cross-field.

    Parameters
    ----------
    vertices : (n, 3) float, mm
    faces : (m, 3) int
    directions : (m, 3) float
        Tangent directions; only the salient faces' are read (projected on
        the face plane and normalized).
    salient : (m,) bool

    Returns
    -------
    (m, 3) float
        A unit tangent vector per face, one representative of its cross.
    """
    prefer_bundled_tbb()  # before lagrange loads its TBB: see kernel.core.tbb_order
    lagrange = import_optional("lagrange")  # the ribs extra

    vertices, faces = _validate_mesh(vertices, faces)
    normals, frames, _ = face_frames(vertices, faces)
    directions = np.asarray(directions, dtype=float)
    salient = np.asarray(salient)
    if directions.shape != (len(faces), 3):
        raise ValueError(f"directions must have shape ({len(faces)}, 3), got {directions.shape}")
    if salient.shape != (len(faces),) or salient.dtype != bool:
        raise ValueError(f"salient must be a ({len(faces)},) bool array, got shape {salient.shape}, dtype {salient.dtype}")
    tangent = directions - np.einsum("ij,ij->i", directions, normals)[:, None] * normals
    norms = np.linalg.norm(tangent, axis=1)
    bad = salient & ~(norms > 1e-12)
    if bad.any():
        raise ValueError(f"salient face {int(np.flatnonzero(bad)[0])} has no tangent direction (zero or normal vector)")
    prescribed = np.zeros_like(tangent)
    prescribed[salient] = tangent[salient] / norms[salient, None]
    mesh = lagrange.SurfaceMesh()
    mesh.add_vertices(vertices)
    mesh.add_triangles(faces.astype(np.uint32))
    options = {"nrosy": 4, "output_element_type": lagrange.AttributeElement.Facet}
    if salient.any():
        mesh.create_attribute(
            "salient_directions",
            element=lagrange.AttributeElement.Facet,
            usage=lagrange.AttributeUsage.Vector,
            initial_values=prescribed,
        )
        options["alignment_attribute"] = "salient_directions"
    attribute = lagrange.polyddg.compute_smooth_direction_field(mesh, **options)
    field = np.array(mesh.attribute(attribute).data, dtype=float).reshape(len(faces), 3)
    field -= np.einsum("ij,ij->i", field, normals)[:, None] * normals
    lengths = np.linalg.norm(field, axis=1)
    # A vanishing vector (at a singularity) has no direction: use the frame's t1.
    vanishing = ~(lengths > 1e-12)
    field[vanishing] = frames[vanishing, 0]
    lengths[vanishing] = 1.0
    field /= lengths[:, None]
    field[salient] = prescribed[salient]
    return field


def stress_cross_field(
    vertices,
    faces,
    fixed,
    forces,
    thickness,
    strain_bound=1.0,
    *,
    critical: float = CRITICAL_STRAIN,
    anisotropy: float = STRAIN_ANISOTROPY,
    settings=None,
) -> CrossField:
    """The stress-optimal cross-field of a loaded shell (§3.6, whole stage).

    Solves (3.14) (:func:`optimize_strain_field`), keeps the principal
    directions of the salient faces (:func:`salient_faces`,
    :func:`strain_directions`) and completes them smoothly
    (:func:`complete_cross_field`). Parameters as those functions'.

    Returns
    -------
    CrossField
    """
    field = optimize_strain_field(vertices, faces, fixed, forces, thickness, strain_bound, settings=settings)
    salient = salient_faces(field, critical=critical, anisotropy=anisotropy)
    directions = strain_directions(field, critical=critical, anisotropy=anisotropy)
    return CrossField(
        directions=complete_cross_field(vertices, faces, directions, salient),
        salient=salient,
        strain_field=field,
    )
