"""Volumetric as-rigid-as-possible deformation of a tetrahedral mesh (local-global).

Seed ``000_4a6205648933b786`` §5.2, eq. (4)-(7), after Sorkine and Alexa and
Chao et al.: every tetrahedron t should move rigidly,

    E_A(V', R) = sum_t sum_{p,q in t} w_pq^t |p' - q' - R_t (p - q)|^2      (4)

with the tetrahedral cotangent weights w_pq^t = l_kl cot(theta_kl) / 6. The
local step finds every R_t from S_t = sum w e_pq e'_pq^T (5-7) by Horn's
quaternion method; the global step solves the Laplacian system, factorized
once per set of pins and weights, also when the rest pose is replaced
(:meth:`ARAPSolver.restart`, the plastic step). Rotations the caller holds
fixed (the injected ones) stay fixed, so both steps minimize one energy. Pins
hold vertices on the cut plane: solved in the plane's frame, a pin fixes its
height to 0 and leaves the other two coordinates free.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np
from numba import njit, prange
from scipy.sparse import coo_matrix, csc_matrix
from scipy.sparse.linalg import splu

from kernel.casting.deformation.quaternions import write_matrix
from kernel.core.tbb_order import prefer_bundled_tbb
from kernel.mesh.primitives import tet_volumes

prefer_bundled_tbb()  # lagrange's TBB before this module's parallel loops first run: see kernel.core.tbb_order

TET_EDGES = np.array([(0, 1), (0, 2), (0, 3), (1, 2), (1, 3), (2, 3)])
"""The six edges (p, q) of a tetrahedron, by corner."""
OPPOSITE_EDGES = np.array([(2, 3), (1, 3), (1, 2), (0, 3), (0, 2), (0, 1)])
"""For each edge of :data:`TET_EDGES`, the edge opposite it."""
_EDGE_FIRST, _EDGE_SECOND = TET_EDGES[:, 0].copy(), TET_EDGES[:, 1].copy()
SMALLEST_WEIGHT = 1e-3
"""Cotangent weights below this share of the mean |weight| are raised to it: obtuse
tetrahedra give negative weights, which make the global system indefinite."""


def cotangent_weights(vertices: np.ndarray, tets: np.ndarray) -> np.ndarray:
    """Tetrahedral cotangent weights (t, 6), one per edge of :data:`TET_EDGES`, mm.

    w_pq = l_kl cot(theta_kl) / 6 with cot = cos / sin, cos theta from the two
    faces' normals at the opposite edge kl and sin theta = 3 V l_kl / (2 A_i A_j).
    """
    corners = vertices[tets]
    volumes = np.abs(tet_volumes(vertices, tets))
    weights = np.empty((len(tets), 6))
    for index, ((p, q), (k, l)) in enumerate(zip(TET_EDGES, OPPOSITE_EDGES)):  # noqa: E741 (the paper's l_kl)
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


@njit(cache=True)
def _largest_eigenvector(matrix: np.ndarray) -> np.ndarray:
    """Unit eigenvector (4,) of the largest eigenvalue of a symmetric (4, 4) matrix
    (cyclic Jacobi, to a relative off-diagonal size of 1e-15; ``matrix`` is overwritten)."""
    vectors = np.eye(4)
    scale = 0.0
    for row in range(4):
        for column in range(4):
            scale += matrix[row, column] ** 2
    for _ in range(50):
        off = 0.0
        for p in range(3):
            for q in range(p + 1, 4):
                off += matrix[p, q] ** 2
        if off <= 1e-30 * scale:
            break
        for p in range(3):
            for q in range(p + 1, 4):
                apq = matrix[p, q]
                if abs(apq) <= 1e-300:
                    continue
                theta = (matrix[q, q] - matrix[p, p]) / (2.0 * apq)
                if abs(theta) > 1e100:
                    tangent = 0.5 / theta
                else:
                    tangent = (1.0 if theta >= 0.0 else -1.0) / (abs(theta) + np.sqrt(theta * theta + 1.0))
                cosine = 1.0 / np.sqrt(tangent * tangent + 1.0)
                sine = tangent * cosine
                for k in range(4):
                    kp, kq = matrix[k, p], matrix[k, q]
                    matrix[k, p], matrix[k, q] = cosine * kp - sine * kq, sine * kp + cosine * kq
                for k in range(4):
                    pk, qk = matrix[p, k], matrix[q, k]
                    matrix[p, k], matrix[q, k] = cosine * pk - sine * qk, sine * pk + cosine * qk
                for k in range(4):
                    kp, kq = vectors[k, p], vectors[k, q]
                    vectors[k, p], vectors[k, q] = cosine * kp - sine * kq, sine * kp + cosine * kq
    best = 0
    for k in range(1, 4):
        if matrix[k, k] > matrix[best, best]:
            best = k
    return vectors[:, best]


@njit(cache=True)
def _write_best_rotation(s: np.ndarray, rotation: np.ndarray) -> None:
    """Write the rotation maximizing tr(R s) for one covariance ``s`` (3, 3) into ``rotation``."""
    # Horn's matrix: q^T N q = tr(R(q) s) for unit quaternions q = (w, x, y, z).
    n = np.empty((4, 4))
    n[0, 0] = s[0, 0] + s[1, 1] + s[2, 2]
    n[1, 1] = s[0, 0] - s[1, 1] - s[2, 2]
    n[2, 2] = -s[0, 0] + s[1, 1] - s[2, 2]
    n[3, 3] = -s[0, 0] - s[1, 1] + s[2, 2]
    n[0, 1] = n[1, 0] = s[1, 2] - s[2, 1]
    n[0, 2] = n[2, 0] = s[2, 0] - s[0, 2]
    n[0, 3] = n[3, 0] = s[0, 1] - s[1, 0]
    n[1, 2] = n[2, 1] = s[0, 1] + s[1, 0]
    n[1, 3] = n[3, 1] = s[2, 0] + s[0, 2]
    n[2, 3] = n[3, 2] = s[1, 2] + s[2, 1]
    w, x, y, z = _largest_eigenvector(n)
    write_matrix(w, x, y, z, rotation)


@njit(cache=True, parallel=True)
def _best_rotations(covariances: np.ndarray) -> np.ndarray:
    rotations = np.empty_like(covariances)
    for t in prange(covariances.shape[0]):
        _write_best_rotation(covariances[t], rotations[t])
    return rotations


@njit(cache=True, parallel=True)
def _fitted_rotations(positions: np.ndarray, tets: np.ndarray, rest_edges: np.ndarray, weights: np.ndarray) -> np.ndarray:
    """The local step (t, 3, 3): each tetrahedron's covariance S = sum w e e'^T of its
    rest edges e (t, 6, 3) and edges e' at ``positions``, and its best rotation."""
    rotations = np.empty((tets.shape[0], 3, 3))
    for t in prange(tets.shape[0]):
        s = np.zeros((3, 3))
        for k in range(6):
            p, q = tets[t, _EDGE_FIRST[k]], tets[t, _EDGE_SECOND[k]]
            for a in range(3):
                for b in range(3):
                    s[a, b] += weights[t, k] * rest_edges[t, k, a] * (positions[p, b] - positions[q, b])
        _write_best_rotation(s, rotations[t])
    return rotations


@njit(cache=True, parallel=True)
def _tet_energies(positions: np.ndarray, tets: np.ndarray, rest_edges: np.ndarray, weights: np.ndarray, rotations: np.ndarray) -> np.ndarray:
    """Each tetrahedron's term of (4), (t,) mm^3, each summed serially over its six edges."""
    energies = np.empty(tets.shape[0])
    for t in prange(tets.shape[0]):
        total = 0.0
        for k in range(6):
            p, q = tets[t, _EDGE_FIRST[k]], tets[t, _EDGE_SECOND[k]]
            for a in range(3):
                turned = rotations[t, a, 0] * rest_edges[t, k, 0] + rotations[t, a, 1] * rest_edges[t, k, 1] + rotations[t, a, 2] * rest_edges[t, k, 2]
                residual = positions[p, a] - positions[q, a] - turned
                total += weights[t, k] * residual * residual
        energies[t] = total
    return energies


def _energy(positions: np.ndarray, tets: np.ndarray, rest_edges: np.ndarray, weights: np.ndarray, rotations: np.ndarray) -> float:
    """E_A of (4), mm^3: the tetrahedra's terms summed in a fixed order (``np.sum`` of the array).

    A parallel reduction (``total +=`` in a ``prange`` loop) splits the sum by
    thread; it differed in the last bits from process to process, enough to
    flip a stop test and make two identical runs diverge (issue 20)."""
    return float(np.sum(_tet_energies(positions, tets, rest_edges, weights, rotations)))


@njit(cache=True)
def _turned_divergence(tets: np.ndarray, rest_edges: np.ndarray, weights: np.ndarray, rotations: np.ndarray, count: int) -> np.ndarray:
    """The global step's right-hand side (n, 3): sum over edges pq of w R e_pq, added at p
    and subtracted at q."""
    right = np.zeros((count, 3))
    for t in range(tets.shape[0]):
        for k in range(6):
            p, q = tets[t, _EDGE_FIRST[k]], tets[t, _EDGE_SECOND[k]]
            for a in range(3):
                value = weights[t, k] * (rotations[t, a, 0] * rest_edges[t, k, 0] + rotations[t, a, 1] * rest_edges[t, k, 1] + rotations[t, a, 2] * rest_edges[t, k, 2])
                right[p, a] += value
                right[q, a] -= value
    return right


def best_rotations(covariances: np.ndarray) -> np.ndarray:
    """Rotations R (t, 3, 3) maximizing tr(R S) for covariances S (t, 3, 3) (eq. 6-7).

    The paper takes S = U Sigma V^T and R = V U^T, changing the sign of U's
    column of the smallest singular value where det < 0 (a rotation, not a
    reflection). This finds the same maximum over rotations directly, with
    Horn's quaternion method: tr(R(q) S) = q^T N(S) q for a symmetric (4, 4)
    N, maximized over unit q by its largest eigenvector (compiled Jacobi,
    about 6x faster than NumPy's batched SVD on 17k tetrahedra). Where the
    maximum is not unique (S singular), any maximizer is returned.
    """
    return _best_rotations(np.ascontiguousarray(covariances, dtype=np.float64))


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
        self.weights = np.ascontiguousarray(self.weights, dtype=np.float64)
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
        self.restart(self.rest)

    def _factor(self, fixed: np.ndarray):
        free = np.setdiff1d(np.arange(len(self.rest)), fixed)
        return free, fixed, splu(self.laplacian[free][:, free].tocsc())

    def restart(self, rest: np.ndarray) -> None:
        """Make ``rest`` (n, 3) mm the rest pose; weights and factorization are kept."""
        self.rest = np.asarray(rest, dtype=np.float64)
        corners = self.rest[self.tets]
        self._rest_edges = np.ascontiguousarray(corners[:, TET_EDGES[:, 0]] - corners[:, TET_EDGES[:, 1]])  # (t, 6, 3)

    def local_step(self, positions: np.ndarray) -> np.ndarray:
        """The best rotations (t, 3, 3) from the rest pose to ``positions`` (n, 3) (eq. 5-7)."""
        return _fitted_rotations(np.ascontiguousarray(positions, dtype=np.float64), self.tets, self._rest_edges, self.weights)

    def global_step(self, rotations: np.ndarray, heights: np.ndarray | None = None, current: np.ndarray | None = None) -> np.ndarray:
        """Positions (n, 3) minimizing (4) for fixed ``rotations`` (t, 3, 3).

        Pinned vertices get height 0 (or ``heights``); the anchor keeps its
        in-plane position and, without pins, its height from ``current``
        (default: the rest pose).
        """
        right = _turned_divergence(self.tets, self._rest_edges, self.weights, np.ascontiguousarray(rotations, dtype=np.float64), len(self.rest))
        reference = self.rest if current is None else current
        local_right = right @ self.frame.T  # (n, 3): across, up, height
        local_reference = reference @ self.frame.T
        local_reference[:, 2] -= self.plane_offset
        solution = np.empty_like(local_right)
        for axes, (free, fixed, factor) in (([0, 1], self._in_plane), ([2], self._height)):
            values = local_reference[fixed][:, axes]
            if axes == [2] and len(self.pins):
                values = np.zeros((len(fixed), 1)) if heights is None else np.reshape(heights, (-1, 1))
            columns = local_right[:, axes] - self.laplacian[:, fixed] @ values
            solution[np.ix_(free, axes)] = factor.solve(np.ascontiguousarray(columns[free]))
            solution[np.ix_(fixed, axes)] = values
        solution[:, 2] += self.plane_offset
        return solution @ self.frame

    def energy(self, positions: np.ndarray, rotations: np.ndarray) -> float:
        """E_A of (4) for ``positions`` (n, 3) and ``rotations`` (t, 3, 3), mm^3."""
        return _energy(np.ascontiguousarray(positions, dtype=np.float64), self.tets, self._rest_edges, self.weights, np.ascontiguousarray(rotations, dtype=np.float64))
