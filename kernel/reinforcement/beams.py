"""The beam network model of a perforated variable-thickness shell (thesis 003 §3.4.2).

Each triangle of the cell network holds three blocks, one along each side (an
interior edge carries two, a boundary edge one). A block of width ``w`` and
thickness ``h`` along an edge of length ``l`` is a beam with tension and
bending (3.5), ``K^B = E (w h l d^t d^t^T + 1/6 w h^3 l d^b d^b^T)``; its
largest stress is ``E (|d^t.u| + h |d^b.u|)`` (3.6) and its block forces are
(3.15). :func:`beam_network` linearizes the whole bending strain (normals,
edge direction and length), not only the normals as (3.3) prints, so that no
rigid motion of a curved shell is charged with bending (the derivation is in
``docs/notes/reinforcement.md``).

Units: mm, N, MPa. Displacements are (p, 3) arrays; the stiffness matrices
act on them flattened vertex-major, (3p,).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import scipy.sparse as sparse
from scipy.sparse.linalg import splu

from kernel.reinforcement.cross_field import field_problem_operators

RIGID_MOTIONS = 6


@dataclass(frozen=True)
class BeamNetwork:
    """The geometry and strain operators of a triangulated cell network.

    Attributes
    ----------
    vertices : (p, 3) float, mm
    triangles : (t, 3) int
    edges : (e, 2) int
        Unique undirected edges, lower index first.
    block_edge : (t, 3) int
        The edge of each block; block (t, s) runs from ``triangles[t, s]`` to ``triangles[t, (s+1) % 3]``.
    edge_length : (e,) float, mm
    side_height : (t, 3) float, mm
        ``a``: the triangle's height over each side.
    area : (t,) float, mm^2
    tension : (e, 3p) sparse
        Rows ``d^t``: tensile strain of each edge.
    bending : (e, 3p) sparse, 1/mm
        Rows ``d^b``: bending strain (change of normal curvature) of each edge.
    """

    vertices: np.ndarray
    triangles: np.ndarray
    edges: np.ndarray
    block_edge: np.ndarray
    edge_length: np.ndarray
    side_height: np.ndarray
    area: np.ndarray
    tension: sparse.csr_matrix
    bending: sparse.csr_matrix


def beam_network(vertices: np.ndarray, triangles: np.ndarray) -> BeamNetwork:
    """The :class:`BeamNetwork` of a triangle mesh (vertices (p, 3) mm, triangles (t, 3) int)."""
    vertices = np.asarray(vertices, dtype=float)
    triangles = np.asarray(triangles, dtype=np.int64)
    sides = np.stack([triangles, np.roll(triangles, -1, axis=1)], axis=2).reshape(-1, 2)
    edges, inverse = np.unique(np.sort(sides, axis=1), axis=0, return_inverse=True)
    vectors = vertices[edges[:, 1]] - vertices[edges[:, 0]]
    lengths = np.linalg.norm(vectors, axis=1)
    if np.any(lengths <= 0):
        raise ValueError(f"the network has {int(np.sum(lengths <= 0))} edges of zero length; merge coincident vertices")
    area = 0.5 * np.linalg.norm(np.cross(vertices[triangles[:, 1]] - vertices[triangles[:, 0]],
                                         vertices[triangles[:, 2]] - vertices[triangles[:, 0]]), axis=1)
    if np.any(area <= 0):
        raise ValueError(f"the network has {int(np.sum(area <= 0))} degenerate triangles")
    block_edge = inverse.reshape(-1, 3)
    difference = _edge_difference(edges, vectors / lengths[:, None], lengths, len(vertices))
    normals, normal_jacobian = _normal_jacobian(vertices, triangles)
    bending = difference @ normal_jacobian + _edge_turning(edges, vectors / lengths[:, None], lengths, normals, len(vertices))
    return BeamNetwork(vertices, triangles, edges, block_edge, lengths, 2.0 * area[:, None] / lengths[block_edge],
                       area, difference.tocsr(), bending.tocsr())


def _edge_difference(edges: np.ndarray, directions: np.ndarray, lengths: np.ndarray, count: int) -> sparse.csr_matrix:
    """(e, 3p) sparse: rows ``e . (x_j - x_i) / l``, applied to any (3p,) vertex field."""
    rows = np.repeat(np.arange(len(edges)), 6)
    columns = (3 * edges[:, [0, 0, 0, 1, 1, 1]] + np.tile([0, 1, 2], 2)).ravel()
    values = (np.hstack([-directions, directions]) / lengths[:, None]).ravel()
    return sparse.csr_matrix((values, (rows, columns)), shape=(len(edges), 3 * count))


def _cross_matrices(vectors: np.ndarray) -> np.ndarray:
    """(k, 3, 3): the matrices of ``x -> v x x`` for each row ``v`` of ``vectors`` (k, 3)."""
    matrices = np.zeros((len(vectors), 3, 3))
    matrices[:, 0, 1], matrices[:, 0, 2] = -vectors[:, 2], vectors[:, 1]
    matrices[:, 1, 0], matrices[:, 1, 2] = vectors[:, 2], -vectors[:, 0]
    matrices[:, 2, 0], matrices[:, 2, 1] = -vectors[:, 1], vectors[:, 0]
    return matrices


def _normal_jacobian(vertices: np.ndarray, triangles: np.ndarray) -> tuple[np.ndarray, sparse.csr_matrix]:
    """Unit vertex normals (p, 3) and the (3p, 3p) sparse Jacobian of each unit normal in the displacements.

    ``n_i`` sums ``(x_a - x_i) x (x_b - x_i)`` over the triangles (i, a, b) at
    vertex i; its change is ``(u_a - u_i) x e_ib + e_ia x (u_b - u_i)``, and the
    unit normal changes by the part of that perpendicular to it over ``|n_i|``.
    """
    count = len(vertices)
    corner, after, before = triangles.ravel(), np.roll(triangles, -1, axis=1).ravel(), np.roll(triangles, -2, axis=1).ravel()
    to_after, to_before = vertices[after] - vertices[corner], vertices[before] - vertices[corner]
    sums = np.zeros((count, 3))
    np.add.at(sums, corner, np.cross(to_after, to_before))
    lengths = np.linalg.norm(sums, axis=1)
    if np.any(lengths == 0):
        raise ValueError("a network vertex has no defined normal (its triangles cancel); the network is folded")
    unit = sums / lengths[:, None]
    projector = (np.eye(3)[None] - unit[:, :, None] * unit[:, None, :]) / lengths[:, None, None]
    toward_after, toward_before = -_cross_matrices(to_before), _cross_matrices(to_after)
    blocks = np.concatenate([toward_after, toward_before, -(toward_after + toward_before)])
    block_columns = np.concatenate([after, before, corner])
    block_rows = np.tile(corner, 3)
    blocks = np.einsum("kij,kjl->kil", projector[block_rows], blocks)
    rows = (3 * block_rows[:, None, None] + np.arange(3)[None, :, None]).repeat(3, axis=2)
    columns = (3 * block_columns[:, None, None] + np.arange(3)[None, None, :]).repeat(3, axis=1)
    jacobian = sparse.csr_matrix((blocks.ravel(), (rows.ravel(), columns.ravel())), shape=(3 * count, 3 * count))
    return unit, jacobian


def _edge_turning(edges: np.ndarray, directions: np.ndarray, lengths: np.ndarray, normals: np.ndarray,
                  count: int) -> sparse.csr_matrix:
    """(e, 3p) sparse: the change of ``e . (n_j - n_i) / l`` from the edge's own turn and stretch.

    With ``m = n_j - n_i``, the change is ``((I - e e^T) m - (e . m) e) . (u_j - u_i) / l^2``.
    """
    offset = normals[edges[:, 1]] - normals[edges[:, 0]]
    along = np.sum(offset * directions, axis=1)
    row_vectors = (offset - 2.0 * along[:, None] * directions) / lengths[:, None] ** 2
    rows = np.repeat(np.arange(len(edges)), 6)
    columns = (3 * edges[:, [0, 0, 0, 1, 1, 1]] + np.tile([0, 1, 2], 2)).ravel()
    values = np.hstack([-row_vectors, row_vectors]).ravel()
    return sparse.csr_matrix((values, (rows, columns)), shape=(len(edges), 3 * count))


def beam_stiffness(network: BeamNetwork, width: np.ndarray, thickness: np.ndarray, youngs_modulus: float) -> sparse.csr_matrix:
    """(3p, 3p) sparse: ``K^B`` (3.5), the sum over all blocks (width, thickness: (t, 3) mm) of their beams."""
    length = network.edge_length[network.block_edge]
    axial = _per_edge(network, width * thickness * length)
    flexural = _per_edge(network, width * thickness ** 3 * length / 6.0)
    tension, bending = network.tension, network.bending
    return youngs_modulus * (tension.T @ sparse.diags(axial) @ tension + bending.T @ sparse.diags(flexural) @ bending)


def _per_edge(network: BeamNetwork, block_values: np.ndarray) -> np.ndarray:
    """(e,) float: the sum of the (t, 3) block values over each edge's blocks."""
    return np.bincount(network.block_edge.ravel(), weights=block_values.ravel(), minlength=len(network.edges))


def check_supports(vertices: np.ndarray, fixed: np.ndarray) -> None:
    """Raise ValueError unless the fixed vertices (k,) block all six rigid motions of the shell."""
    fixed = np.asarray(fixed, dtype=np.int64)
    points = np.asarray(vertices, dtype=float)[fixed]
    points = points - points.mean(axis=0) if len(points) else points
    modes = np.zeros((3 * len(points), RIGID_MOTIONS))
    for axis in range(3):
        modes[axis::3, axis] = 1.0
        rotation = np.cross(np.eye(3)[axis][None, :], points)
        modes[:, 3 + axis] = rotation.ravel()
    rank = np.linalg.matrix_rank(modes, tol=1e-9 * max(1.0, np.abs(points).max(initial=0.0))) if len(points) else 0
    if rank < RIGID_MOTIONS:
        raise ValueError(
            f"the supports are missing or too few: {len(fixed)} fixed vertices block only {rank} of the 6 rigid "
            "motions, so the shell is a mechanism; support at least three vertices not on one line"
        )


def solve_displacements(stiffness: sparse.spmatrix, forces: np.ndarray, fixed: np.ndarray) -> np.ndarray:
    """(p, 3) float, mm: the solution of ``K u = f`` with ``u = 0`` on the fixed vertices.

    Parameters
    ----------
    stiffness : (3p, 3p) sparse, N/mm
    forces : (p, 3) float, N
    fixed : (k,) int

    Raises ValueError when ``K`` restricted to the free vertices is singular (a mechanism).
    """
    count = len(forces)
    free_vertex = np.ones(count, dtype=bool)
    free_vertex[np.asarray(fixed, dtype=np.int64)] = False
    free = np.flatnonzero(np.repeat(free_vertex, 3))
    displacements = np.zeros(3 * count)
    if len(free) == 0:
        return displacements.reshape(count, 3)
    system = sparse.csc_matrix(stiffness)[free][:, free]
    try:
        factor = splu(system, permc_spec="MMD_AT_PLUS_A", diag_pivot_thresh=0.0, options={"SymmetricMode": True})
        displacements[free] = factor.solve(np.asarray(forces, dtype=float).ravel()[free])
    except RuntimeError as error:
        raise ValueError("the stiffness matrix is singular: part of the shell is a mechanism under these supports; "
                         "add supports or a shell thickness") from error
    if not np.all(np.isfinite(displacements)):
        raise ValueError("the stiffness matrix is singular: part of the shell is a mechanism under these supports")
    return displacements.reshape(count, 3)


def block_strains(network: BeamNetwork, displacements: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Tensile and bending strain of each block's edge: two (t, 3) arrays (1 and 1/mm)."""
    flat = np.asarray(displacements, dtype=float).ravel()
    return (network.tension @ flat)[network.block_edge], (network.bending @ flat)[network.block_edge]


def block_stress(network: BeamNetwork, displacements: np.ndarray, thickness: np.ndarray, youngs_modulus: float) -> np.ndarray:
    """(t, 3) float, MPa: each block's largest stress ``E (|eps^t| + h |eps^b|)`` (3.6)."""
    tensile, bending = block_strains(network, displacements)
    return youngs_modulus * (np.abs(tensile) + thickness * np.abs(bending))


def block_forces(network: BeamNetwork, displacements: np.ndarray, width: np.ndarray, thickness: np.ndarray,
                 youngs_modulus: float) -> tuple[np.ndarray, np.ndarray]:
    """The block forces of (3.15): ``g^t = w h sigma^t`` (N) and ``g^b = w h^3 sigma^b / 6`` (N mm), (t, 3) each."""
    tensile, bending = block_strains(network, displacements)
    return (width * thickness * youngs_modulus * np.abs(tensile),
            width * thickness ** 3 * youngs_modulus * np.abs(bending) / 6.0)


def shell_stiffness(vertices: np.ndarray, triangles: np.ndarray, shell_thickness: float,
                    youngs_modulus: float) -> sparse.csr_matrix:
    """(3p, 3p) sparse: ``K^S``, the kept shell of constant thickness ``h_s`` (mm) on the network's triangles.

    Membrane and plate energies of the strains of §3.6.3 ((3.12), (3.13),
    :func:`kernel.reinforcement.cross_field.field_problem_operators`) with Poisson's ratio 0:
    ``1/2 E A (h_s |eps^t|^2 + h_s^3 / 12 |eps^b|^2)`` per triangle, where
    ``|eps|^2 = eps_11^2 + eps_22^2 + 2 eps_12^2 = 2 (a^2 + b^2 + c^2)``.
    Zero when ``h_s`` is 0.
    """
    count = 3 * len(vertices)
    if shell_thickness == 0:
        return sparse.csr_matrix((count, count))
    operators = field_problem_operators(vertices, triangles)
    weights = sparse.diags(np.repeat(operators.areas, 3))
    membrane = operators.tensile.T @ weights @ operators.tensile
    plate = operators.bending.T @ weights @ operators.bending
    return (2.0 * youngs_modulus * (shell_thickness * membrane + shell_thickness ** 3 / 12.0 * plate)).tocsr()
