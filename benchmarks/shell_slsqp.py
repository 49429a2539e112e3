"""Benchmark: the local-global cell optimization against a general solver, SciPy's SLSQP (thesis 003 Fig. 3.19).

On a small cantilever of about 400 beams (:func:`kernel.samples.shells.cantilever_plate`
on its own 11 x 6 grid, 132 triangles, 396 blocks: one per triangle side, two
per interior edge, §3.4.2), loaded in its plane and, separately, across it,
it measures in one run:

  - **ours**: :func:`kernel.reinforcement.cells.optimize_cells` (the local-global
    iteration of §3.7.1 and its post-processing), its final volume (3.1)
    and wall time (after one warm-up call, so numba's compilation of the
    local step is not counted); it runs from two starts and keeps the
    better design, one of them its own plastic design, a kernel-side
    version of the LP below priced in a second solve by the slope of (3.1)
    (``CellSettings.plastic_start``);
  - **the convex simplified-volume solution** (the start of the general
    solvers in §3.8): a linear program solved by HiGHS, below;
  - **SLSQP** (:func:`scipy.optimize.minimize`) on problem (3.7) with the
    partition fixed: over all widths and thicknesses (726 variables),
    minimizing the exact volume (3.1) summed over the cells, subject to every
    block's elastic stress (3.6) from the global solve ``K u = f`` being at
    most ``sigma_0`` (one inequality per block), the cell constraints (3.2)
    as linear inequalities, ``0 <= h <= h_max`` and ``w >= 1e-3 a`` (the
    same floor as ``CellSettings.min_width``, so no edge loses its beam),
    and one thickness for the two blocks of each cell diagonal (one shared
    variable, 66 diagonals): (3.7) asks for it ("we enforce the same thickness on two
    sides of all cell diagonals") and ours' post-processing enforces it, so
    both solve one problem (``--free-diagonals`` drops it). It starts at the
    LP solution with SciPy's default ``ftol`` (1e-6) and ``maxiter`` 300;
    its status, iterations, wall time, final volume, and its largest stress
    ratio from the kernel's own global solve are printed;

  - **SLSQP as in §3.8**, the thesis's own setting for Fig. 3.19: "an
    approximation of the beams volume that is smoother (it uses average
    instead of max)". (3.1) is the largest of the six ``V_ijk`` over the
    orders of a cell's blocks; their mean is ``A (2 - S) sum_k y_k h_k``
    with ``S = y_1 + y_2 + y_3`` (each ordered pair of blocks comes first
    in half of the orders), smooth where (3.1) has a kink at every tie of
    thicknesses. Same start, bounds and constraints (the cell constraint
    (3.2) kept, so the result is a valid cell design), then its final point
    measured by the exact (3.1);

and the ratio ours / SLSQP for both peers against the target: at most 0.5 ("On a small
cantilever of about 400 beams, the final volume is at most 0.5x that of
SciPy's SLSQP"). The thesis reports Ipopt "almost an order of magnitude
larger" and SLSQP not moving far from its start "after a few hundred
iterations"; a SLSQP whose final point breaks the stress bound is reported
as infeasible, with its volume. Ours' line also gives the volume of its
last local-global iterate, before the post-processing (diagonal matching and
stress repair) that makes it a valid design.

The convex simplified-volume problem. With the volume simplified to the sum of
the beams' own volumes ``sum_b w_b h_b l_b`` (overlaps at the cell corners
counted twice) and each block critically stressed, the block of a given
axial force ``N`` and moment ``M`` needs the width (3.17)
``w = (|N| / h + 6 |M| / h^2) / sigma_0``, so its volume
``w h l = (|N| + 6 |M| / h) l / sigma_0`` falls with ``h``: every block takes
``h = h_max``. What is left is the lower-bound (plastic) design problem: find
block forces ``N_b``, ``M_b`` in equilibrium with the loads on the free
degrees of freedom,

    sum_b l_b (N_b d^t_b + M_b d^b_b) = f,

(a block's nodal force vector is ``l (N d^t + M d^b)`` with
``N = E w h d^t.u`` and ``M = E w h^3 / 6 d^b.u``, i.e. ``K^B u`` of (3.5),
which the script checks against :func:`kernel.reinforcement.beams.beam_stiffness`),
and widths ``w_b >= (|N_b| / h_max + 6 |M_b| / h_max^2) / sigma_0``,
``w_b >= 1e-3 a_b``, ``sum_i w_i / a_i <= 1`` per cell, minimizing
``h_max sum_b l_b w_b``. With ``N = N+ - N-``, ``M = M+ - M-`` (all >= 0)
every constraint and the objective are linear: a convex problem (an LP),
whose optimum is global. It ignores two things. Compatibility: the forces
only balance the loads; nothing asks them to come from one displacement
field through the stiffness (3.5), so the LP design, analysed elastically,
can break the stress bound (the script prints its elastic stress ratio).
And the kept shell ``h_s``: the LP's blocks carry the whole load, the shell
nothing (its forces would need a displacement field too), whereas the
elastic analysis of every design here includes ``K^S``; under the load in
the plane the 0.5 mm shell is a large free resource, so there the LP is a
poor start and no lower bound. This LP is our reading of the thesis's
"solution of the convex problem with volume ignoring the overlaps" (§3.8):
for the simplified volume the elastic problem "reduces to convex by a change
of variables" (§3.4.2, Hemp), and for a network of bars alone under one load
case its optimum is the plastic one (it can be taken statically determinate,
so compatibility costs nothing); here bending and the shell make it a start,
not a bound.

SLSQP's Jacobians are analytic, by the adjoint method: one Cholesky
factorization of ``K`` per point (dense: about 210 free degrees of freedom),
back-solves for the adjoint vectors ``K^-1 d`` of the
2 x (edge count) strain functionals ``d^t``, ``d^b`` (every block's stress is
a function of its edge's two strains and its own thickness), and the
derivative of ``K`` in a block's ``w`` or ``h``, the rank-2 block term
``E l (d(wh) d^t d^t^T + d(wh^3/6) d^b d^b^T)`` of (3.5). The gradient of
(3.1) is that of the polynomial of the thickness order at the point. The
variables are scaled to ``y = w / a`` and ``h / h_max``. A central finite
difference check of a few Jacobian entries is printed once per case.
The stress (3.6) is ``E (|d^t.u| + h |d^b.u|)``, non-smooth only where a
strain is 0; a flat plate under a load in its plane has no bending strain,
and under a load across it no tensile strain (linear theory decouples
them), so the kinks sit at zero stress, away from the active constraints.

About 8 minutes (two SLSQP runs per case), nearly all of it SLSQP's own QP subproblems (dense, 726
variables; about 0.7-1 s per iteration). This machine has 2 shared cores:
times vary by ~20 % between runs. Printed figures, not a test.

    .venv/bin/python benchmarks/shell_slsqp.py [--maxiter 300] [--case both|in-plane|bending] [--free-diagonals]
        [--peer both|exact|average]
"""

from __future__ import annotations

import argparse
import time
from dataclasses import dataclass

import numpy as np
import scipy.sparse as sparse
from scipy.optimize import Bounds, LinearConstraint, linprog, minimize
from scipy.linalg import cho_factor, cho_solve

from kernel.reinforcement.cell_local_step import cell_volume
from kernel.reinforcement.beams import beam_network, beam_stiffness, block_stress, shell_stiffness, solve_displacements
from kernel.reinforcement.cells import network_loads, network_supports, optimize_cells
from kernel.reinforcement.settings import CellSettings
from kernel.samples.shells import cantilever_plate, grid_cell_network

RESOLUTION = 0.0784
"""cantilever_plate's resolution giving its 11 x 6 grid: 132 triangles, 396 blocks (Fig. 3.19: 408 beams)."""
CASES = (("in plane", True, 400.0), ("across (bending)", False, 10.0))
"""(name, in_plane, load N) of each case: loads the 0.5 mm shell alone cannot carry, that the ribs can."""
TARGET_RATIO = 0.5
"""Ours over SLSQP's final volume: at most this."""
OUR_ITERATIONS = 60
"""Local-global iterations allowed to ours (it stops earlier on its volume tolerance)."""
FINITE_DIFFERENCE_STEP = 1e-4
"""Relative step of the central differences that check the adjoint Jacobian (truncation ~1e-8; smaller
steps drown the entries of a neighbour's thickness, ~1e-6, in round-off)."""
FEASIBLE_SLACK = 1e-3
"""A final SLSQP point whose largest stress ratio exceeds 1 + this is reported infeasible (SLSQP's own
constraint tolerance is about its ``ftol``, 1e-6; ours holds 1 + 1e-6)."""
CHECKED_ENTRIES = 8
"""Jacobian entries checked by finite differences per case: the most stressed blocks' ratios in their own
width and in a neighbouring block's thickness."""


@dataclass(frozen=True)
class Model:
    """The beam model of one problem on its grid network, with what the solvers share.

    Attributes
    ----------
    beams : BeamNetwork
    shell : (3p, 3p) sparse, the kept shell's ``K^S``
    forces : (p, 3) float, N
    supports : (s,) int
    free : (f,) int, the free degrees of freedom of the flattened displacements
    block_length, side_height, floor : (B,) float, mm, per block (flattened (t, 3))
    strains : (2e, f) sparse, rows ``d^t`` then ``d^b`` of every edge on the free dofs
    diagonal_pairs : (d, 2) int, the two blocks on each cell diagonal (flattened block indices)
    youngs_modulus, allowed_stress : float, MPa
    max_thickness : float, mm
    shell_thickness : float, mm
    """

    beams: object
    shell: sparse.csr_matrix
    forces: np.ndarray
    supports: np.ndarray
    free: np.ndarray
    block_length: np.ndarray
    side_height: np.ndarray
    floor: np.ndarray
    strains: sparse.csr_matrix
    diagonal_pairs: np.ndarray
    youngs_modulus: float
    allowed_stress: float
    max_thickness: float
    shell_thickness: float

    @property
    def blocks(self) -> int:
        return self.block_length.size

    @property
    def edges(self) -> int:
        return len(self.beams.edges)


def build_model(problem, network, min_width: float) -> Model:
    """The :class:`Model` of ``problem`` on ``network``, set up as :func:`optimize_cells` sets it up."""
    beams = beam_network(network.vertices, network.triangles)
    supports = network_supports(problem, network)
    forces = network_loads(problem, network)
    material = problem.material
    shell = shell_stiffness(beams.vertices, beams.triangles, problem.shell_thickness, material.youngs_modulus)
    free_vertex = np.ones(len(beams.vertices), dtype=bool)
    free_vertex[supports] = False
    free = np.flatnonzero(np.repeat(free_vertex, 3))
    strains = sparse.vstack([beams.tension, beams.bending]).tocsc()[:, free].tocsr()
    side_height = beams.side_height.ravel()
    return Model(beams, shell, forces, supports, free, beams.edge_length[beams.block_edge].ravel(), side_height,
                 min_width * side_height, strains, _diagonal_pairs(beams, network), material.youngs_modulus,
                 material.allowed_stress, problem.max_thickness, problem.shell_thickness)


def _diagonal_pairs(beams, network) -> np.ndarray:
    """(d, 2) int: the flattened indices of the two blocks along each interior cell diagonal."""
    diagonal = {tuple(edge) for edge in np.sort(network.edges[network.is_diagonal], axis=1).tolist()}
    on_diagonal = np.array([tuple(edge) in diagonal for edge in beams.edges.tolist()], dtype=bool)
    edge = beams.block_edge.ravel()
    pairs = [np.flatnonzero(edge == index) for index in np.flatnonzero(on_diagonal)]
    return np.array([pair for pair in pairs if len(pair) == 2], dtype=np.int64).reshape(-1, 2)


def check_block_forces(model: Model, seed: int = 0) -> float:
    """Largest relative gap between ``K^B u`` and ``sum_b l_b (N_b d^t_b + M_b d^b_b)`` at random w, h, u."""
    random = np.random.default_rng(seed)
    beams, edge = model.beams, model.beams.block_edge.ravel()
    width = random.uniform(0.1, 1.0, beams.block_edge.shape)
    thickness = random.uniform(0.5, 4.0, beams.block_edge.shape)
    displacements = random.normal(size=3 * len(beams.vertices))
    stiffness = beam_stiffness(beams, width, thickness, model.youngs_modulus)
    w, h = width.ravel(), thickness.ravel()
    axial = model.youngs_modulus * w * h * (beams.tension @ displacements)[edge]
    moment = model.youngs_modulus * w * h ** 3 / 6.0 * (beams.bending @ displacements)[edge]
    summed = (beams.tension[edge].T @ (model.block_length * axial) + beams.bending[edge].T @ (model.block_length * moment))
    reference = stiffness @ displacements
    return float(np.abs(summed - reference).max() / np.abs(reference).max())


def cell_rows(model: Model) -> sparse.csr_matrix:
    """(t, B) sparse: row c sums ``w_i / a_i`` over the blocks of cell c (3.2), acting on the widths in mm."""
    cells = len(model.beams.triangles)
    blocks = np.arange(model.blocks)
    return sparse.csr_matrix((1.0 / model.side_height, (blocks // 3, blocks)), shape=(cells, model.blocks))


def simplified_volume_lp(model: Model):
    """The convex simplified-volume design (module docstring): widths (B,) mm at ``h_max``, LP volume, HiGHS result."""
    count, h = model.blocks, model.max_thickness
    edge = model.beams.block_edge.ravel()
    free_strains = model.strains
    tension_columns = (free_strains[edge].T @ sparse.diags(model.block_length)).tocsc()
    bending_columns = (free_strains[model.edges + edge].T @ sparse.diags(model.block_length)).tocsc()
    equilibrium = sparse.hstack([tension_columns, -tension_columns, bending_columns, -bending_columns,
                                 sparse.csc_matrix((len(model.free), count))]).tocsr()
    identity = sparse.identity(count, format="csr")
    critical = sparse.hstack([identity / h, identity / h, 6.0 * identity / h ** 2, 6.0 * identity / h ** 2,
                              -model.allowed_stress * identity])
    fill = sparse.hstack([sparse.csr_matrix((len(model.beams.triangles), 4 * count)), cell_rows(model)])
    cost = np.concatenate([np.zeros(4 * count), h * model.block_length])
    lower = np.concatenate([np.zeros(4 * count), model.floor])
    result = linprog(cost, A_ub=sparse.vstack([critical, fill]).tocsr(),
                     b_ub=np.concatenate([np.zeros(count), np.ones(len(model.beams.triangles))]),
                     A_eq=equilibrium, b_eq=model.forces.ravel()[model.free],
                     bounds=np.column_stack([lower, np.full(5 * count, np.inf)]), method="highs")
    if result.status != 0:
        raise RuntimeError(f"the simplified-volume LP failed: {result.message}")
    widths = result.x[4 * count:]
    fill_total = (widths / model.side_height).reshape(-1, 3).sum(axis=1)
    widths = (widths.reshape(-1, 3) / np.maximum(fill_total, 1.0)[:, None]).ravel()
    return widths, float(result.fun), result


def volume_and_gradient(model: Model, width: np.ndarray, thickness: np.ndarray) -> tuple[float, np.ndarray, np.ndarray]:
    """The summed (3.1), mm^3, and its gradient in the widths and thicknesses (B,) each.

    (3.1) sorts each cell's thicknesses in decreasing order and sums
    ``A (2 - 2 before_k - y_k) y_k h_k`` (``before_k``: the sorted y's before
    k); the gradient is that polynomial's, so ``dV/dy_k = A ((2 - 2 before_k
    - 2 y_k) h_k - 2 sum_{m > k} y_m h_m)`` and ``dV/dh_k = A (2 - 2 before_k
    - y_k) y_k``.
    """
    area = model.beams.area
    y_cell = (width / model.side_height).reshape(-1, 3)
    h_cell = thickness.reshape(-1, 3)
    order = np.argsort(-h_cell, axis=1, kind="stable")
    y = np.take_along_axis(y_cell, order, axis=1)
    h = np.take_along_axis(h_cell, order, axis=1)
    before = np.concatenate([np.zeros((len(y), 1)), np.cumsum(y, axis=1)[:, :-1]], axis=1)
    volume = float(np.sum(area * np.sum((2.0 - 2.0 * before - y) * y * h, axis=1)))
    product = y * h
    after = np.concatenate([np.cumsum(product[:, ::-1], axis=1)[:, ::-1][:, 1:], np.zeros((len(y), 1))], axis=1)
    by_y = area[:, None] * ((2.0 - 2.0 * before - 2.0 * y) * h - 2.0 * after)
    by_h = area[:, None] * (2.0 - 2.0 * before - y) * y
    gradient_y, gradient_h = np.empty_like(by_y), np.empty_like(by_h)
    np.put_along_axis(gradient_y, order, by_y, axis=1)
    np.put_along_axis(gradient_h, order, by_h, axis=1)
    return volume, gradient_y.ravel() / model.side_height, gradient_h.ravel()


def average_volume_and_gradient(model: Model, width: np.ndarray,
                                thickness: np.ndarray) -> tuple[float, np.ndarray, np.ndarray]:
    """§3.8's smoothed volume, mm^3: the mean of (3.1) over the six orders of each cell's blocks, and its gradient.

    Per cell ``A (2 - S) sum_k y_k h_k`` with ``S = sum_k y_k``:
    ``dV/dy_k = A ((2 - S) h_k - sum_m y_m h_m)``, ``dV/dh_k = A (2 - S) y_k``.
    """
    area = model.beams.area[:, None]
    y = (width / model.side_height).reshape(-1, 3)
    h = thickness.reshape(-1, 3)
    free = 2.0 - y.sum(axis=1, keepdims=True)
    moment = np.sum(y * h, axis=1, keepdims=True)
    volume = float(np.sum(area * free * moment))
    by_y = area * (free * h - moment)
    by_h = area * free * y
    return volume, by_y.ravel() / model.side_height, by_h.ravel()


PEERS = {"exact": volume_and_gradient, "average": average_volume_and_gradient}
"""SLSQP's objective: the exact (3.1), or §3.8's smoother mean over the orders of the blocks."""


def exact_volume(model: Model, width: np.ndarray, thickness: np.ndarray) -> float:
    """The summed (3.1) through :func:`kernel.reinforcement.cell_local_step.cell_volume`, mm^3."""
    return float(cell_volume((width / model.side_height).reshape(-1, 3), thickness.reshape(-1, 3),
                             model.beams.area).sum())


def elastic_state(model: Model, width: np.ndarray, thickness: np.ndarray, adjoint: bool):
    """Strains (e,), (e,) of the global solve and, with ``adjoint``, the stress Jacobians.

    Returns ``(tensile, bending, stress_ratio (B,), jacobian)`` where ``jacobian``
    is None or the (B, 2B) derivative of the stress ratios in (widths, thicknesses) in mm.
    """
    stiffness = (beam_stiffness(model.beams, width.reshape(-1, 3), thickness.reshape(-1, 3), model.youngs_modulus)
                 + model.shell)
    system = sparse.csc_matrix(stiffness)[model.free][:, model.free].toarray()
    factor = cho_factor(system)
    displacements = cho_solve(factor, model.forces.ravel()[model.free])
    strain = model.strains @ displacements
    edges, edge = model.edges, model.beams.block_edge.ravel()
    tensile, bending = strain[:edges], strain[edges:]
    t_block, b_block = tensile[edge], bending[edge]
    scale = model.youngs_modulus / model.allowed_stress
    ratio = scale * (np.abs(t_block) + thickness * np.abs(b_block))
    if not adjoint:
        return tensile, bending, ratio, None
    adjoint_vectors = cho_solve(factor, model.strains.T.toarray())
    green = np.asarray(model.strains @ adjoint_vectors)
    rows_t, rows_b = edge, edges + edge
    tension_term = model.block_length * t_block
    bending_term = model.block_length * b_block
    # d(strain_k)/dp_b = -E (G[k, t_b] l_b d(wh)/dp t_b + G[k, b_b] l_b d(wh^3/6)/dp c_b), for every strain k.
    by_width = -model.youngs_modulus * (green[:, rows_t] * (thickness * tension_term)
                                        + green[:, rows_b] * (thickness ** 3 / 6.0 * bending_term))
    by_thickness = -model.youngs_modulus * (green[:, rows_t] * (width * tension_term)
                                            + green[:, rows_b] * (width * thickness ** 2 / 2.0 * bending_term))
    sign_t, sign_b = np.sign(t_block), np.sign(b_block)
    jacobian_width = scale * (sign_t[:, None] * by_width[rows_t] + (thickness * sign_b)[:, None] * by_width[rows_b])
    jacobian_thickness = scale * (sign_t[:, None] * by_thickness[rows_t]
                                  + (thickness * sign_b)[:, None] * by_thickness[rows_b])
    jacobian_thickness[np.arange(model.blocks), np.arange(model.blocks)] += scale * np.abs(b_block)
    return tensile, bending, ratio, np.hstack([jacobian_width, jacobian_thickness])


def shell_alone_ratio(model: Model) -> float:
    """Largest ``E (|d^t.u| + h_s |d^b.u|) / sigma_0`` over the edges when the shell ``K^S`` alone carries the loads."""
    nothing = np.zeros(model.blocks)
    tensile, bending, _, _ = elastic_state(model, nothing, nothing, adjoint=False)
    return float(model.youngs_modulus * (np.abs(tensile) + model.shell_thickness * np.abs(bending)).max()
                 / model.allowed_stress)


def describe(model: Model, width: np.ndarray, thickness: np.ndarray) -> str:
    """How much of the design is ribs: blocks carrying material, filled cells, thicknesses of the carrying blocks.

    A block carries material when it is wider than 1.05 x the width floor and
    thicker than 1 % of ``h_max``; a cell is filled when its carrying blocks
    have ``sum y > 0.999``.
    """
    carrying = (width > 1.05 * model.floor) & (thickness > 0.01 * model.max_thickness)
    fill = np.where(carrying, width / model.side_height, 0.0).reshape(-1, 3).sum(axis=1)
    thick = thickness[carrying]
    spread = f"thickness of those {np.median(thick):.2g} median, {thick.min():.2g}-{thick.max():.2g} mm" if len(thick) else ""
    return (f"blocks carrying material {100 * np.mean(carrying):.0f} %, filled cells {100 * np.mean(fill > 0.999):.0f} %, "
            + spread)


def check_jacobian(model: Model, width: np.ndarray, thickness: np.ndarray) -> float:
    """Largest relative error of the adjoint stress Jacobian against central differences on CHECKED_ENTRIES entries."""
    _, _, ratio, jacobian = elastic_state(model, width, thickness, adjoint=True)
    stressed = np.argsort(-ratio)[:CHECKED_ENTRIES // 2]
    entries = []
    for block in stressed:
        neighbour = block + 1 if block % 3 < 2 else block - 2
        entries += [(block, block), (block, model.blocks + neighbour)]
    worst = 0.0
    for row, column in entries:
        point = np.concatenate([width, thickness])
        step = FINITE_DIFFERENCE_STEP * max(abs(point[column]), 1e-3)
        values = []
        for sign in (1.0, -1.0):
            moved = point.copy()
            moved[column] += sign * step
            values.append(elastic_state(model, moved[:model.blocks], moved[model.blocks:], adjoint=False)[2][row])
        difference = (values[0] - values[1]) / (2 * step)
        worst = max(worst, abs(difference - jacobian[row, column]) / max(abs(difference), 1e-12))
    return worst


class SlsqpProblem:
    """(3.7) with the partition fixed, in scaled variables, caching the global solve per point.

    The point is ``x = (y, eta)``: ``y = w / a`` of every block (B,), then the
    thickness variables ``h / h_max``, one per block or, with matched
    diagonals, one shared by the two blocks of each cell diagonal;
    ``thickness_variable`` (B,) names each block's.
    """

    def __init__(self, model: Model, match_diagonals: bool, volume=volume_and_gradient):
        self.model = model
        self.volume = volume
        index = np.arange(model.blocks)
        if match_diagonals and len(model.diagonal_pairs):
            index[model.diagonal_pairs[:, 1]] = model.diagonal_pairs[:, 0]
        kept, self.thickness_variable = np.unique(index, return_inverse=True)
        self.thickness_count = len(kept)
        self.sharing = np.zeros((model.blocks, self.thickness_count))
        self.sharing[np.arange(model.blocks), self.thickness_variable] = 1.0
        self.volume_scale = 1.0
        self.cached_point = None
        self.cached_state = None
        self.evaluations = 0
        self.history = []

    def point(self, width: np.ndarray, thickness: np.ndarray) -> np.ndarray:
        """The scaled point of widths and thicknesses (B,) mm (a diagonal pair takes its first block's thickness)."""
        eta = np.zeros(self.thickness_count)
        eta[self.thickness_variable[::-1]] = thickness[::-1] / self.model.max_thickness
        return np.concatenate([width / self.model.side_height, eta])

    def split(self, point: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Widths and thicknesses (B,) mm of a scaled point."""
        count = self.model.blocks
        return point[:count] * self.model.side_height, point[count:][self.thickness_variable] * self.model.max_thickness

    def gathered(self, by_width: np.ndarray, by_thickness: np.ndarray) -> np.ndarray:
        """Derivatives in the widths and thicknesses in mm, (..., B) each, as derivatives in the scaled point."""
        model = self.model
        shared = (by_thickness * model.max_thickness) @ self.sharing
        return np.concatenate([by_width * model.side_height, shared], axis=-1)

    def state(self, point: np.ndarray):
        if self.cached_point is None or not np.array_equal(point, self.cached_point):
            width, thickness = self.split(point)
            self.cached_state = elastic_state(self.model, width, thickness, adjoint=True)
            self.cached_point = point.copy()
            self.evaluations += 1
        return self.cached_state

    def objective(self, point: np.ndarray) -> float:
        return self.volume(self.model, *self.split(point))[0] / self.volume_scale

    def objective_gradient(self, point: np.ndarray) -> np.ndarray:
        _, by_width, by_thickness = self.volume(self.model, *self.split(point))
        return self.gathered(by_width, by_thickness) / self.volume_scale

    def stress_margin(self, point: np.ndarray) -> np.ndarray:
        return 1.0 - self.state(point)[2]

    def stress_margin_jacobian(self, point: np.ndarray) -> np.ndarray:
        jacobian = self.state(point)[3]
        count = self.model.blocks
        return -self.gathered(jacobian[:, :count], jacobian[:, count:])

    def record(self, point: np.ndarray) -> None:
        """Keep the exact volume (3.1) of the iterate, whatever the objective."""
        self.history.append(volume_and_gradient(self.model, *self.split(point))[0])


def run_slsqp(model: Model, start_width: np.ndarray, maxiter: int, match_diagonals: bool,
              volume=volume_and_gradient):
    """SLSQP minimizing ``volume`` (a :data:`PEERS` function) from ``start_width`` at ``h_max``.

    Returns (result, problem, seconds). With ``match_diagonals`` the two
    blocks of every cell diagonal share one thickness variable, as (3.7)
    asks and :func:`optimize_cells` enforces.
    """
    count = model.blocks
    problem = SlsqpProblem(model, match_diagonals, volume)
    start = problem.point(np.maximum(start_width, model.floor), np.full(count, model.max_thickness))
    problem.volume_scale = volume(model, *problem.split(start))[0]
    lower = np.concatenate([model.floor / model.side_height, np.zeros(problem.thickness_count)])
    upper = np.concatenate([np.full(count, np.inf), np.ones(problem.thickness_count)])  # y <= 1 follows from (3.2)
    fill = LinearConstraint(np.hstack([(cell_rows(model) @ sparse.diags(model.side_height)).toarray(),
                                       np.zeros((len(model.beams.triangles), problem.thickness_count))]), -np.inf, 1.0)
    stress = {"type": "ineq", "fun": problem.stress_margin, "jac": problem.stress_margin_jacobian}
    began = time.perf_counter()
    result = minimize(problem.objective, start, jac=problem.objective_gradient, method="SLSQP",
                      bounds=Bounds(lower, upper), constraints=[fill, stress], callback=problem.record,
                      options={"maxiter": maxiter})
    return result, problem, time.perf_counter() - began


def run_case(name: str, in_plane: bool, load: float, maxiter: int, match_diagonals: bool, peers: list[str]) -> None:
    problem = cantilever_plate(resolution=RESOLUTION, in_plane=in_plane, load=load)
    network = grid_cell_network(problem)
    settings = CellSettings(iterations=OUR_ITERATIONS)
    model = build_model(problem, network, settings.min_width)
    variables = 2 * model.blocks - (len(model.diagonal_pairs) if match_diagonals else 0)
    print(f"\n== cantilever plate, {load:g} N {name}: {len(network.triangles)} triangles, {model.blocks} beams, "
          f"{variables} SLSQP variables, h_max {model.max_thickness:g} mm, h_s {problem.shell_thickness:g} mm, "
          f"sigma_0 {model.allowed_stress:g} MPa")
    print(f"   K^B u = sum_b l_b (N_b d^t_b + M_b d^b_b): largest relative gap {check_block_forces(model):.1e}; "
          f"shell alone (no ribs): largest stress ratio {shell_alone_ratio(model):.2f} (> 1: ribs are needed)")

    optimize_cells(problem, network, settings)  # warm-up: numba compiles the local step once
    began = time.perf_counter()
    design = optimize_cells(problem, network, settings)
    ours_seconds = time.perf_counter() - began
    print(f"   ours   : volume {design.volume:8.1f} mm^3 in {ours_seconds:6.2f} s, "
          f"{len(design.volume_history) - 1} local-global iterations (last {design.volume_history[-2]:.1f} mm^3) "
          f"+ post-processing; largest stress ratio {design.max_stress_ratio:.4f}, overloaded {design.overloaded}; "
          f"{describe(model, design.width.ravel(), design.thickness.ravel())}")

    began = time.perf_counter()
    lp_width, lp_volume, lp_result = simplified_volume_lp(model)
    lp_seconds = time.perf_counter() - began
    lp_thickness = np.full(model.blocks, model.max_thickness)
    lp_ratio = elastic_state(model, lp_width, lp_thickness, adjoint=False)[2].max()
    print(f"   LP     : simplified volume {lp_volume:8.1f} mm^3 in {lp_seconds:6.2f} s (HiGHS, {lp_result.nit} "
          f"iterations); its exact volume (3.1) {exact_volume(model, lp_width, lp_thickness):.1f} mm^3, elastic "
          f"largest stress ratio {lp_ratio:.3f}; {describe(model, lp_width, lp_thickness)}")
    check_width = np.maximum(lp_width, model.floor)
    mirrored = volume_and_gradient(model, check_width, lp_thickness)[0]
    print(f"   checks : SLSQP objective vs cell_volume at the start, relative gap "
          f"{abs(mirrored - exact_volume(model, check_width, lp_thickness)) / mirrored:.1e}; adjoint stress Jacobian "
          f"vs central differences ({CHECKED_ENTRIES} entries), largest relative error "
          f"{check_jacobian(model, check_width, lp_thickness):.1e}")

    for peer in peers:
        report_slsqp(peer, problem, model, lp_width, design.volume, ours_seconds, maxiter, match_diagonals)


def report_slsqp(peer: str, problem, model: Model, lp_width: np.ndarray, our_volume: float, ours_seconds: float,
                 maxiter: int, match_diagonals: bool) -> None:
    """Run SLSQP with the ``peer``'s objective (:data:`PEERS`) from the LP design and print it against ours."""
    result, slsqp, slsqp_seconds = run_slsqp(model, lp_width, maxiter, match_diagonals, PEERS[peer])
    width, thickness = slsqp.split(result.x)
    ratio = independent_stress_ratio(problem, model, width, thickness)
    try:
        slsqp_volume = exact_volume(model, width, thickness)
    except ValueError:  # cells overfilled beyond cell_volume's slack: the formula still gives a number
        slsqp_volume = volume_and_gradient(model, width, thickness)[0]
    feasible = ratio <= 1.0 + FEASIBLE_SLACK
    trace = slsqp.history
    picks = sorted({0, len(trace) // 4, len(trace) // 2, 3 * len(trace) // 4, len(trace) - 1}) if trace else []
    diagonals = "diagonal thicknesses matched" if match_diagonals else "diagonal thicknesses free"
    held = (np.all(width >= model.floor * (1 - 1e-9)) and np.all((thickness >= 0) & (thickness <= model.max_thickness))
            and np.all((width / model.side_height).reshape(-1, 3).sum(axis=1) <= 1 + 1e-9))
    diagonals += ", bounds and (3.2) " + ("held" if held else "BROKEN")
    print(f"   SLSQP ({peer} volume): {slsqp_volume:8.1f} mm^3 in {slsqp_seconds:6.2f} s ({diagonals}), status "
          f"{result.status} ({result.message}), {result.nit} iterations, {slsqp.evaluations} global solves; largest "
          f"stress ratio {ratio:.4f} ({'feasible' if feasible else 'INFEASIBLE'}); "
          f"{describe(model, width, thickness)}")
    print("            exact volume (3.1) along the iterations: "
          + ", ".join(f"{trace[i]:.1f} (it. {i + 1})" for i in picks))
    quotient = our_volume / slsqp_volume
    verdict = "met" if quotient <= TARGET_RATIO and feasible else "NOT met"
    caveat = "" if feasible else " (SLSQP's final point breaks the stress bound: it is no valid design)"
    print(f"   ours / SLSQP ({peer}) volume = {quotient:.3f} (target <= {TARGET_RATIO}): {verdict}{caveat}; "
          f"time ours {ours_seconds:.2f} s, SLSQP {slsqp_seconds:.1f} s ({slsqp_seconds / ours_seconds:.0f}x)")


def independent_stress_ratio(problem, model: Model, width: np.ndarray, thickness: np.ndarray) -> float:
    """Largest block stress over sigma_0 by the kernel's own global solve (solve_displacements, block_stress)."""
    width, thickness = width.reshape(-1, 3), thickness.reshape(-1, 3)
    stiffness = beam_stiffness(model.beams, width, thickness, model.youngs_modulus) + model.shell
    displacements = solve_displacements(stiffness, model.forces, model.supports)
    return float(block_stress(model.beams, displacements, thickness, model.youngs_modulus).max()
                 / model.allowed_stress)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--maxiter", type=int, default=300, help="SLSQP's iteration limit (default 300)")
    parser.add_argument("--case", choices=("both", "in-plane", "bending"), default="both")
    parser.add_argument("--free-diagonals", action="store_true",
                        help="let SLSQP give the two blocks of a cell diagonal different thicknesses")
    parser.add_argument("--peer", choices=("both", *PEERS), default="both",
                        help="SLSQP's objective: the exact (3.1), the thesis's smoother average, or both (default)")
    arguments = parser.parse_args()
    peers = list(PEERS) if arguments.peer == "both" else [arguments.peer]
    for name, in_plane, load in CASES:
        if arguments.case == "both" or (arguments.case == "in-plane") == in_plane:
            run_case(name, in_plane, load, arguments.maxiter, not arguments.free_diagonals, peers)


if __name__ == "__main__":
    main()
