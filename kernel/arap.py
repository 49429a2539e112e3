"""Volumetric as-rigid-as-possible deformation of a tetrahedral mesh (local-global).

Seed ``000_4a6205648933b786`` §5.2, eq. (4)-(7), after Sorkine and Alexa and
Chao et al.: every tetrahedron t should move rigidly,

    E_A(V', R) = sum_t sum_{p,q in t} w_pq^t |p' - q' - R_t (p - q)|^2      (4)

with the tetrahedral cotangent weights w_pq^t = l_kl cot(theta_kl) / 6 (l_kl
the length of the edge opposite pq, theta_kl its dihedral angle). The local
step finds every R_t at once from the SVD of S_t = sum w e_pq e'_pq^T (5-7),
with the reflection fix; the global step solves the Laplacian system, whose
factorization is computed once per set of pins and weights.

The rest pose can be replaced (:meth:`ARAPSolver.restart`, the plastic step
of :mod:`kernel.deform`) without refactoring: the weights, and with them the
system matrix, stay those of the first rest pose. Callers may hold some
rotations fixed (the injected ones); the local step then optimizes the
others, so both steps minimize the same energy and it never increases
within a run.

Pins hold vertices on the cut plane: the global step is solved in the
plane's frame, where a pin fixes one coordinate (the height) to 0 and leaves
the other two free.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np
from scipy.sparse import coo_matrix, csc_matrix, csr_matrix
from scipy.sparse.linalg import splu

TET_EDGES = np.array([(0, 1), (0, 2), (0, 3), (1, 2), (1, 3), (2, 3)])
"""The six edges (p, q) of a tetrahedron, by corner."""
OPPOSITE_EDGES = np.array([(2, 3), (1, 3), (1, 2), (0, 3), (0, 2), (0, 1)])
"""For each edge of :data:`TET_EDGES`, the edge opposite it."""
SMALLEST_WEIGHT = 1e-3
"""Cotangent weights below this share of the mean |weight| are raised to it: obtuse
tetrahedra give negative weights, which make the global system indefinite."""


def tet_volumes(vertices: np.ndarray, tets: np.ndarray) -> np.ndarray:
    """Signed volumes (t,) mm^3, positive for positively oriented tetrahedra."""
    corners = vertices[tets]
    return np.einsum("ij,ij->i", corners[:, 1] - corners[:, 0], np.cross(corners[:, 2] - corners[:, 0], corners[:, 3] - corners[:, 0])) / 6.0


def cotangent_weights(vertices: np.ndarray, tets: np.ndarray) -> np.ndarray:
    """Tetrahedral cotangent weights (t, 6), one per edge of :data:`TET_EDGES`, mm.

    w_pq = l_kl cot(theta_kl) / 6 with cot = cos / sin, cos theta from the two
    faces' normals at the opposite edge kl and sin theta = 3 V l_kl / (2 A_i A_j).
    """
    corners = vertices[tets]
    volumes = np.abs(tet_volumes(vertices, tets))
    weights = np.empty((len(tets), 6))
    for index, ((p, q), (k, l)) in enumerate(zip(TET_EDGES, OPPOSITE_EDGES)):
        edge = corners[:, l] - corners[:, k]
        length = np.linalg.norm(edge, axis=1)
        # The faces at edge kl hold p or q: (k, l, p) and (k, l, q).
        normal_p = np.cross(edge, corners[:, p] - corners[:, k])
        normal_q = np.cross(edge, corners[:, q] - corners[:, k])
        area_p, area_q = 0.5 * np.linalg.norm(normal_p, axis=1), 0.5 * np.linalg.norm(normal_q, axis=1)
        cosine = np.einsum("ij,ij->i", normal_p, normal_q) / np.maximum(4 * area_p * area_q, 1e-300)
        sine = 3 * volumes * length / np.maximum(2 * area_p * area_q, 1e-300)
        weights[:, index] = length * cosine / np.maximum(sine, 1e-300) / 6.0
    floor = SMALLEST_WEIGHT * float(np.abs(weights).mean())
    return np.maximum(weights, floor)


def best_rotations(covariances: np.ndarray) -> np.ndarray:
    """Rotations R (t, 3, 3) maximizing tr(R S) for covariances S (t, 3, 3) (eq. 6-7).

    S = U Sigma V^T gives R = V U^T; where det < 0 the column of U of the
    smallest singular value changes sign (a rotation, not a reflection).
    """
    left, _, right_t = np.linalg.svd(covariances)
    rotations = np.transpose(right_t, (0, 2, 1)) @ np.transpose(left, (0, 2, 1))  # V U^T
    flipped = np.linalg.det(rotations) < 0
    if flipped.any():
        left = left.copy()
        left[flipped, :, 2] *= -1
        rotations[flipped] = np.transpose(right_t[flipped], (0, 2, 1)) @ np.transpose(left[flipped], (0, 2, 1))
    return rotations


@dataclass
class ARAPSolver:
    """Local-global ARAP on a fixed tetrahedral rest pose, with pins and weights.

    Attributes
    ----------
    rest : (n, 3) float, mm
        Rest positions.
    tets : (t, 4) int
        Positively oriented tetrahedra.
    weights : (t, 6) float
        Edge weights (cotangent weights times importance).
    frame : (3, 3) float
        Rows: two unit vectors in the cut plane and its unit normal.
    plane_offset : float, mm
        The plane is ``frame[2] . x = plane_offset``.
    pins : (k,) int
        Vertices held on the plane (heights 0); others are free.
    """

    rest: np.ndarray
    tets: np.ndarray
    weights: np.ndarray
    frame: np.ndarray
    plane_offset: float
    pins: np.ndarray = field(default_factory=lambda: np.zeros(0, dtype=np.int64))

    def __post_init__(self) -> None:
        self.rest = np.asarray(self.rest, dtype=np.float64)
        self.tets = np.asarray(self.tets, dtype=np.int64)
        self.pins = np.unique(np.asarray(self.pins, dtype=np.int64))
        count = len(self.rest)
        rows = self.tets[:, TET_EDGES[:, 0]].ravel()
        cols = self.tets[:, TET_EDGES[:, 1]].ravel()
        values = self.weights.ravel()
        upper = coo_matrix((values, (rows, cols)), shape=(count, count))
        adjacency = (upper + upper.T).tocsr()
        self.laplacian = csc_matrix(-adjacency + coo_matrix((np.asarray(adjacency.sum(axis=1)).ravel(), (np.arange(count), np.arange(count))), shape=(count, count)))
        # In-plane coordinates are free up to a translation: hold one vertex (the
        # first pin, else the one nearest the centroid) where it is.
        centre = self.rest.mean(axis=0)
        self.anchor = int(self.pins[0]) if len(self.pins) else int(np.argmin(np.linalg.norm(self.rest - centre, axis=1)))
        self._in_plane = self._factor(np.array([self.anchor]))
        self._height = self._factor(self.pins if len(self.pins) else np.array([self.anchor]))
        # Edge k of tetrahedron t is row 6 t + k: +1 at its first vertex, -1 at its second.
        edge_rows = np.repeat(np.arange(6 * len(self.tets)), 2)
        edge_cols = np.column_stack([rows, cols]).ravel()
        self._incidence = csr_matrix((np.tile([1.0, -1.0], 6 * len(self.tets)), (edge_rows, edge_cols)), shape=(6 * len(self.tets), count))
        self._gather = self._incidence.T.tocsr()
        self.restart(self.rest)

    def _factor(self, fixed: np.ndarray):
        free = np.setdiff1d(np.arange(len(self.rest)), fixed)
        return free, fixed, splu(self.laplacian[free][:, free].tocsc())

    def restart(self, rest: np.ndarray) -> None:
        """Make ``rest`` (n, 3) mm the rest pose; weights and factorization are kept."""
        self.rest = np.asarray(rest, dtype=np.float64)
        self._rest_edges = self._edges(self.rest)
        self._weighted_rest_t = np.ascontiguousarray((self._rest_edges * self.weights[:, :, None]).transpose(0, 2, 1))

    def _edges(self, positions: np.ndarray) -> np.ndarray:
        """Edge vectors (t, 6, 3) of :data:`TET_EDGES` at ``positions``."""
        return (self._incidence @ positions).reshape(len(self.tets), 6, 3)

    def local_step(self, positions: np.ndarray) -> np.ndarray:
        """The best rotations (t, 3, 3) from the rest pose to ``positions`` (n, 3) (eq. 5-7)."""
        return best_rotations(self._weighted_rest_t @ self._edges(positions))

    def global_step(self, rotations: np.ndarray, heights: np.ndarray | None = None, current: np.ndarray | None = None) -> np.ndarray:
        """Positions (n, 3) minimizing (4) for fixed ``rotations`` (t, 3, 3).

        Pinned vertices get height 0 (or ``heights``); the anchor keeps its
        in-plane position and, without pins, its height from ``current``
        (default: the rest pose).
        """
        turned = (self._rest_edges @ np.transpose(rotations, (0, 2, 1))) * self.weights[:, :, None]
        right = self._gather @ turned.reshape(-1, 3)
        reference = self.rest if current is None else current
        local_right = right @ self.frame.T  # (n, 3): across, up, height
        local_reference = reference @ self.frame.T
        local_reference[:, 2] -= self.plane_offset
        solution = np.empty_like(local_right)
        for axis, (free, fixed, factor) in ((0, self._in_plane), (1, self._in_plane), (2, self._height)):
            values = local_reference[fixed, axis].copy()
            if axis == 2 and len(self.pins):
                values = np.zeros(len(fixed)) if heights is None else heights
            column = local_right[:, axis] - self.laplacian[:, fixed] @ values
            solution[free, axis] = factor.solve(column[free])
            solution[fixed, axis] = values
        solution[:, 2] += self.plane_offset
        return solution @ self.frame

    def energy(self, positions: np.ndarray, rotations: np.ndarray) -> float:
        """E_A of (4) for ``positions`` (n, 3) and ``rotations`` (t, 3, 3), mm^3."""
        residual = self._edges(positions) - self._rest_edges @ np.transpose(rotations, (0, 2, 1))
        return float(np.einsum("te,tei,tei->", self.weights, residual, residual))
