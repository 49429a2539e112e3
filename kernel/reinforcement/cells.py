"""Cell optimization of a rib reinforcement: the local-global iteration of thesis 003 §3.7.1.

Every block (:mod:`kernel.reinforcement.beams`) of a triangulated cell network
gets a width and a thickness that minimize the total cell volume (3.1) under
the stress bound (3.6): the global step solves ``K u = f`` for the block
forces (3.15), the local step gives each cell its lightest critically
stressed blocks (:mod:`kernel.reinforcement.cell_local_step`), the design moves
a ``step`` of the way there (Table 3.1) and the two repeat. It runs from the
thesis's uniform start and from a plastic design (a linear program, HiGHS)
whose floor blocks stay thin *traces*, and keeps the lighter design that
holds. Post-processing matches a diagonal's two blocks and widens (thickens,
or thins a trace) every overstressed block until the bound holds.
:func:`network_supports` and :func:`network_loads` move the problem onto the
network. Why two starts, and what each gives: ``docs/notes/reinforcement.md``.

Units: mm, N, MPa.
"""

from __future__ import annotations

from dataclasses import dataclass
from collections.abc import Callable

import numpy as np
import scipy.sparse as sparse
import trimesh
from scipy.optimize import linprog
from scipy.spatial import cKDTree

from kernel.reinforcement.cell_local_step import cell_volume, critical_widths, solve_local_step
from kernel.reinforcement.beams import (
    BeamNetwork,
    beam_network,
    beam_stiffness,
    block_forces,
    block_strains,
    block_stress,
    check_supports,
    shell_stiffness,
    solve_displacements,
)
from kernel.reinforcement.problem import ShellProblem
from kernel.reinforcement.settings import CellSettings
from kernel.core.tolerances import TOLERANCES
from kernel.core.progress import Progress

STRESS_SLACK = 1e-6
"""The final design's block stresses are at most ``sigma_0 (1 + STRESS_SLACK)`` (the issue's bound)."""
REPAIR_OVERSHOOT = 1e-2
"""Stress repair widens an overstressed block by its stress ratio times 1 + this, so it lands below the bound
(1e-3 took twice the global solves on the shelf for 0.35 % less volume)."""
NEAREST_CANDIDATES = 16
"""Triangles, by centroid distance, among which a load finds its nearest network triangle."""
SUPPORT_WEIGHT = 1e-6
"""A network triangle's corner holds a support point when its barycentric weight there exceeds this."""
ON_EDGE = 1e-9
"""A network vertex whose barycentric weight for an input vertex is at most this does not touch that vertex."""
AT_FLOOR = 1e-9
"""A block is at the width floor when its width is at most the floor times 1 + this (the plastic start puts its
unused blocks on the floor exactly, and the relaxation keeps them there)."""
FULL_CELL_COST = 1e-3
"""The plastic start's second program prices a block's width at least this share of ``h_max l``, so width in a
full cell (slope 0 of (3.1)) is not free."""


@dataclass(frozen=True)
class CellDesign:
    """An optimized reinforcement on a cell network.

    Attributes
    ----------
    beams : BeamNetwork
        The network's geometry and strain operators.
    width, thickness : (t, 3) float, mm
        Every block's width (into its triangle) and thickness (out of the surface).
    volume : float, mm^3
        The reinforcement's volume, the sum of (3.1) over the cells.
    volume_history : (k,) float, mm^3
        The volume after each local-global iteration (Fig. 3.18), then after post-processing.
    displacements : (p, 3) float, mm
        The final global step's displacements.
    stress_ratio : (t, 3) float
        Each block's largest stress over ``sigma_0`` at the final global step.
    supports : (s,) int
        The network's fixed vertices.
    forces : (p, 3) float, N
        The loads moved onto the network.
    overloaded : int
        Blocks the repair could not bring under the bound (their cells are
        full at the largest thickness): 0 for a design that holds.
    start : str
        The start of the iteration this design came from: ``"plastic"``
        (the plastic design) or ``"uniform"`` (every block a third of its
        cell height at ``h_max``).
    """

    beams: BeamNetwork
    width: np.ndarray
    thickness: np.ndarray
    volume: float
    volume_history: np.ndarray
    displacements: np.ndarray
    stress_ratio: np.ndarray
    supports: np.ndarray
    forces: np.ndarray
    overloaded: int
    start: str

    @property
    def max_stress_ratio(self) -> float:
        """The largest block stress over ``sigma_0``."""
        return float(self.stress_ratio.max(initial=0.0))


def network_supports(problem: ShellProblem, network) -> np.ndarray:
    """(s,) int: the network vertices held by the problem's supports.

    A network vertex lies on an input face. It is held when every input
    vertex with a non-zero barycentric weight is supported (inside a
    supported patch, on an edge between two supported vertices, or on a
    supported vertex), and it is held when it is the network vertex nearest
    to a supported input vertex: a support smaller than a cell (a bowl's
    foot) snaps to the network vertices around it, at most about one cell
    size ``H`` away.
    """
    weights = _barycentric(problem, network.vertices, network.source_face)
    supported = np.zeros(len(problem.vertices), dtype=bool)
    supported[problem.supports] = True
    touches = weights > ON_EDGE
    corner_supported = supported[problem.faces[network.source_face]]
    inside = np.flatnonzero(np.all(corner_supported | ~touches, axis=1))
    points = problem.vertices[problem.supports]
    corners = network.triangles[_nearest_triangles(network.vertices, network.triangles, points)]
    triangles = network.vertices[corners]
    around = trimesh.triangles.points_to_barycentric(triangles, _closest_points(triangles, points))
    return np.union1d(inside, corners[around > SUPPORT_WEIGHT])


def _barycentric(problem: ShellProblem, points: np.ndarray, faces: np.ndarray) -> np.ndarray:
    """(k, 3) float: barycentric coordinates of ``points`` (k, 3) in the input ``faces`` (k,)."""
    triangles = problem.vertices[problem.faces[faces]]
    return trimesh.triangles.points_to_barycentric(triangles, points)


def network_loads(problem: ShellProblem, network) -> np.ndarray:
    """(p, 3) float, N: each input vertex's load split over the network triangle nearest to it.

    The split is barycentric, so the total force is kept exactly; loads on
    supported input vertices go to the supports and are dropped.
    """
    loads = problem.free_loads
    loaded = np.flatnonzero(np.any(loads != 0, axis=1))
    forces = np.zeros((len(network.vertices), 3))
    if len(loaded) == 0:
        return forces
    corners = network.triangles[_nearest_triangles(network.vertices, network.triangles, problem.vertices[loaded])]
    weights = trimesh.triangles.points_to_barycentric(
        network.vertices[corners], _closest_points(network.vertices[corners], problem.vertices[loaded]))
    for corner in range(3):
        np.add.at(forces, corners[:, corner], weights[:, corner, None] * loads[loaded])
    return forces


def _nearest_triangles(vertices: np.ndarray, triangles: np.ndarray, points: np.ndarray) -> np.ndarray:
    """(k,) int: the triangle nearest to each of ``points`` (k, 3), among the NEAREST_CANDIDATES closest centroids."""
    corners = vertices[triangles]
    count = min(NEAREST_CANDIDATES, len(triangles))
    _, candidates = cKDTree(corners.mean(axis=1)).query(points, k=count)
    candidates = candidates.reshape(len(points), count)
    flat_points = np.repeat(points, count, axis=0)
    closest = _closest_points(corners[candidates.ravel()], flat_points)
    distances = np.linalg.norm(closest - flat_points, axis=1).reshape(len(points), count)
    return candidates[np.arange(len(points)), np.argmin(distances, axis=1)]


def _closest_points(corners: np.ndarray, points: np.ndarray) -> np.ndarray:
    """(k, 3): the point of each triangle ``corners`` (k, 3, 3) closest to the matching point (k, 3)."""
    return trimesh.triangles.closest_point(corners, points)


def optimize_cells(problem: ShellProblem, network, settings: CellSettings | None = None,
                   progress: Progress | None = None) -> CellDesign:
    """The lightest blocks on ``network`` that keep every block stress under ``sigma_0``.

    Parameters
    ----------
    problem : ShellProblem
    network : CellNetwork
        From :func:`kernel.reinforcement.network.build.build_cell_network` on the problem's surface.
    settings : CellSettings, optional
    progress : callable, optional
        ``progress(done, total, message)`` after each iteration, the message
        holding the volume.

    The iteration and its post-processing run from two starts: the plastic
    design (``settings.plastic_start``, module docstring) and the uniform
    one; the design with the fewest overloaded blocks, then the least volume,
    is returned (``CellDesign.start`` names its start). ``progress`` hears
    both runs, their messages prefixed with the start's name, ``done``
    counting on over the two (``total`` is twice ``settings.iterations``).

    Raises ValueError when the supports leave the network a mechanism.
    """
    settings = settings or CellSettings()
    beams = beam_network(network.vertices, network.triangles)
    supports = network_supports(problem, network)
    check_supports(beams.vertices, supports)
    forces = network_loads(problem, network)
    material = problem.material
    shell = shell_stiffness(beams.vertices, beams.triangles, problem.shell_thickness, material.youngs_modulus)
    if not np.any(forces):
        empty = np.zeros(beams.block_edge.shape)
        return CellDesign(beams, empty, empty.copy(), 0.0, np.zeros(1), np.zeros_like(beams.vertices), empty.copy(),
                          supports, forces, 0, "uniform")
    starts = {"uniform": (beams.side_height / 3.0, np.full(beams.block_edge.shape, problem.max_thickness))}
    plastic = (_plastic_start(beams, forces, supports, problem, settings.min_width * beams.side_height)
               if settings.plastic_start else None)
    if plastic is not None:
        starts = {"plastic": plastic, **starts}
    total = len(starts) * settings.iterations
    designs = [_descent(problem, network, beams, shell, forces, supports, settings,
                        _reporter(progress, index * settings.iterations, total, name), name, *start)
               for index, (name, start) in enumerate(starts.items())]
    return min(designs, key=lambda design: (design.overloaded, design.volume))


def _reporter(progress: Progress | None, offset: int, total: int, start: str) -> Progress | None:
    """``progress`` for one run of the iteration: its iterations counted from ``offset`` of ``total``, its
    messages prefixed with the name of its ``start``."""
    if progress is None:
        return None
    return lambda done, _, message: progress(offset + done, total, f"{start} start: {message}")


def _descent(problem: ShellProblem, network, beams: BeamNetwork, shell: sparse.csr_matrix, forces: np.ndarray,
             supports: np.ndarray, settings: CellSettings, progress: Progress | None, start: str, width: np.ndarray,
             thickness: np.ndarray) -> CellDesign:
    """The local-global iteration from the widths and thicknesses (t, 3) mm named ``start``, then the
    post-processing; from the plastic start the blocks at the width floor become traces (module docstring)."""
    traced = start == "plastic"
    material = problem.material
    smallest = settings.min_width * beams.side_height
    lowest = max(problem.min_thickness, settings.min_width * problem.max_thickness)
    targets = _stream_targets(beams, network)
    history = []
    for iteration in range(settings.iterations):
        displacements = _global_step(beams, shell, width, thickness, forces, supports, material.youngs_modulus)
        tension, bending = block_forces(beams, displacements, width, thickness, material.youngs_modulus)
        local = solve_local_step(tension, bending, beams.side_height, beams.area, problem.max_thickness,
                                 problem.min_thickness, material.allowed_stress)
        local_width, local_thickness = _coherent_candidates(local, targets(width), settings.stream_coherence)
        trace = traced & _traces(beams, displacements, width <= smallest * (1 + AT_FLOOR), lowest,
                                 material.youngs_modulus, material.allowed_stress)
        local_width, local_thickness = np.where(trace, smallest, local_width), np.where(trace, lowest, local_thickness)
        width = width + settings.step * (_with_floor(local_width, smallest, beams.side_height) - width)
        thickness = thickness + settings.step * (local_thickness - thickness)
        history.append(_volume(beams, width, thickness))
        if progress is not None:
            progress(iteration + 1, settings.iterations, f"volume {history[-1]:.6g} mm^3")
        if len(history) > 1 and abs(history[-2] - history[-1]) <= settings.tolerance * history[-2]:
            break
    width, thickness = _diagonals_matched(beams, network, shell, width, thickness, forces, supports, problem)
    on_diagonal = _diagonal_edges(beams, network) if traced else None
    width, thickness, displacements, ratio = _stress_repaired(beams, shell, width, thickness, forces, supports,
                                                              problem, settings, on_diagonal)
    history.append(_volume(beams, width, thickness))
    overloaded = int(np.sum(ratio > 1 + STRESS_SLACK))
    return CellDesign(beams, width, thickness, history[-1], np.array(history), displacements, ratio, supports,
                      forces, overloaded, start)


def _with_floor(width: np.ndarray, smallest: np.ndarray, side_height: np.ndarray) -> np.ndarray:
    """(t, 3) mm: widths raised to ``smallest``, scaled back where the cell would overfill (3.2)."""
    floored = np.maximum(width, smallest)
    fill = (floored / side_height).sum(axis=1, keepdims=True)
    return floored / np.maximum(fill, 1.0)


def _global_step(beams: BeamNetwork, shell: sparse.csr_matrix, width: np.ndarray, thickness: np.ndarray,
                 forces: np.ndarray, supports: np.ndarray, youngs_modulus: float) -> np.ndarray:
    """(p, 3) float, mm: the displacements of ``K u = f`` for these blocks."""
    stiffness = beam_stiffness(beams, width, thickness, youngs_modulus) + shell
    return solve_displacements(stiffness, forces, supports)


def _volume(beams: BeamNetwork, width: np.ndarray, thickness: np.ndarray) -> float:
    """The reinforcement volume (3.1) summed over the cells, mm^3."""
    return float(cell_volume(width / beams.side_height, thickness, beams.area).sum())


def beam_edge_index(beams: BeamNetwork, edges: np.ndarray) -> np.ndarray:
    """(k,) int: the index in ``beams.edges`` of each of ``edges`` (k, 2) (either vertex order)."""
    keys = beams.edges[:, 0] * len(beams.vertices) + beams.edges[:, 1]
    ordered = np.sort(np.asarray(edges, dtype=np.int64), axis=1)
    wanted = ordered[:, 0] * len(beams.vertices) + ordered[:, 1]
    found = np.searchsorted(keys, wanted)
    if np.any(found >= len(keys)) or np.any(keys[np.minimum(found, len(keys) - 1)] != wanted):
        raise ValueError("an edge is not an edge of the beam network")
    return found


def _stream_targets(beams: BeamNetwork, network) -> Callable[[np.ndarray], np.ndarray]:
    """A function of the block widths (t, 3) giving each block's target width along its stream (t, 3), NaN where
    there is none: the mean over the previous and next edges of the stream of their mean block width.

    Networks without streams (a plain grid) give no targets.
    """
    streams = list(getattr(network, "streams", []))
    closed = list(getattr(network, "stream_closed", [False] * len(streams)))
    runs = [(beam_edge_index(beams, network.edges[np.asarray(stream)]), bool(loop)) for stream, loop in zip(streams, closed)]
    blocks_per_edge = np.maximum(np.bincount(beams.block_edge.ravel(), minlength=len(beams.edges)), 1)

    def targets(width: np.ndarray) -> np.ndarray:
        edge_width = np.bincount(beams.block_edge.ravel(), width.ravel(), len(beams.edges)) / blocks_per_edge
        target = np.full(len(beams.edges), np.nan)
        for along, loop in runs:
            widths = edge_width[along]
            before = np.roll(widths, 1) if loop else np.r_[np.nan, widths[:-1]]
            after = np.roll(widths, -1) if loop else np.r_[widths[1:], np.nan]
            neighbours = np.stack([before, after])
            counted = np.sum(~np.isnan(neighbours), axis=0)
            target[along] = np.where(counted > 0, np.nansum(neighbours, axis=0) / np.maximum(counted, 1), np.nan)
        return target[beams.block_edge]

    return targets


def _coherent_candidates(local, target: np.ndarray, slack: float) -> tuple[np.ndarray, np.ndarray]:
    """Widths and thicknesses (t, 3) of each cell's stored candidate, within ``slack`` of its least volume,
    whose widths are closest to the stream targets (t, 3) (§3.7, post-processing (2), made part of each local
    step so the global step re-balances the forces); the best candidate when ``slack`` is 0."""
    if slack == 0:
        return local.width, local.thickness
    mismatch = np.nansum(np.abs(local.candidate_width - target[:, None, :]), axis=2)
    eligible = local.candidate_volume <= (1 + slack) * local.candidate_volume[:, :1]
    choice = np.argmin(np.where(eligible, mismatch, np.inf), axis=1)
    cells = np.arange(len(choice))
    return local.candidate_width[cells, choice], local.candidate_thickness[cells, choice]


def _diagonals_matched(beams: BeamNetwork, network, shell, width: np.ndarray, thickness: np.ndarray,
                       forces: np.ndarray, supports: np.ndarray, problem: ShellProblem) -> tuple[np.ndarray, np.ndarray]:
    """Widths and thicknesses (t, 3) with the two blocks along each diagonal at the larger of their thicknesses.

    A block raised to a thicker section carries its block forces (3.15) with
    a narrower critical width (3.17): it takes that width, but never more
    than it had. Raising the thickness alone multiplied the volume of thin,
    wide blocks (in-plane cantilever: 496 to 698 mm^3); the stress repair
    that follows restores the bound wherever the forces then move.
    """
    on_diagonal = _diagonal_edges(beams, network)
    largest = np.zeros(len(beams.edges))
    np.maximum.at(largest, beams.block_edge.ravel(), thickness.ravel())
    raised = on_diagonal[beams.block_edge] & (largest[beams.block_edge] > thickness)
    if not np.any(raised):
        return width, thickness
    material = problem.material
    displacements = _global_step(beams, shell, width, thickness, forces, supports, material.youngs_modulus)
    tension, bending = block_forces(beams, displacements, width, thickness, material.youngs_modulus)
    matched = np.where(raised, largest[beams.block_edge], thickness)
    narrower = critical_widths(tension, bending, np.maximum(matched, TOLERANCES.distance), material.allowed_stress)
    return np.where(raised, np.minimum(width, narrower), width), matched


def _stress_repaired(beams: BeamNetwork, shell, width: np.ndarray, thickness: np.ndarray, forces: np.ndarray,
                     supports: np.ndarray, problem: ShellProblem, settings: CellSettings,
                     on_diagonal: np.ndarray | None):
    """Widen, thicken or thin overstressed blocks until the global step holds the bound.

    With traces (``on_diagonal`` given, (e,) bool: the diagonal edges), an
    overstressed block at the width floor becomes a trace, thinned to the
    lowest thickness, where that brings its stress to at most
    ``sigma_0 (1 - REPAIR_OVERSHOOT)`` (:func:`_traces`), unless it lies on
    a cell diagonal whose other block is off the floor: the two blocks of a
    diagonal keep one thickness. That removes a sliver of material; every
    other change adds some. Any other block over the bound
    by the ratio ``r`` asks for ``r (1 + REPAIR_OVERSHOOT)`` times its width.
    A cell with too little room left gives its overstressed blocks what room
    it has, in proportion, and thickens them by ``sqrt(r)`` (bending stress
    falls with the square of the thickness), up to the largest thickness. It
    stops when no block is over the bound, when every overstressed block is
    in a full cell at the largest thickness, or after ``repair_rounds``
    global steps.

    Returns widths, thicknesses (t, 3) mm, displacements (p, 3) mm and stress ratios (t, 3), all of one state.
    """
    material = problem.material
    lowest = max(problem.min_thickness, settings.min_width * problem.max_thickness)
    floor = width <= settings.min_width * beams.side_height * (1 + AT_FLOOR)
    off_floor = np.bincount(beams.block_edge.ravel(), ~floor.ravel(), len(beams.edges)) > 0
    sheddable = (np.zeros_like(floor) if on_diagonal is None else floor & ~(on_diagonal & off_floor)[beams.block_edge])
    for _ in range(settings.repair_rounds):
        displacements = _global_step(beams, shell, width, thickness, forces, supports, material.youngs_modulus)
        ratio = block_stress(beams, displacements, thickness, material.youngs_modulus) / material.allowed_stress
        thin = (ratio > 1.0) & _traces(beams, displacements, sheddable, lowest, material.youngs_modulus,
                                       material.allowed_stress * (1 - REPAIR_OVERSHOOT))
        thickness = np.where(thin, lowest, thickness)
        over = (ratio > 1.0) & ~thin
        room = 1.0 - (width / beams.side_height).sum(axis=1)
        stuck = over & (room[:, None] <= ON_EDGE) & (thickness >= problem.max_thickness)
        if not np.any(over & ~stuck) and not np.any(thin):
            return width, thickness, displacements, ratio
        wanted = np.where(over, width * (ratio * (1 + REPAIR_OVERSHOOT) - 1.0), 0.0) / beams.side_height
        asked = wanted.sum(axis=1)
        share = np.minimum(1.0, room / np.where(asked > 0, asked, 1.0))
        width = width + wanted * share[:, None] * beams.side_height
        short = over & (share < 1.0)[:, None]
        thickness = np.where(short, np.minimum(problem.max_thickness,
                                               thickness * np.sqrt(ratio) * (1 + REPAIR_OVERSHOOT)), thickness)
    displacements = _global_step(beams, shell, width, thickness, forces, supports, material.youngs_modulus)
    ratio = block_stress(beams, displacements, thickness, material.youngs_modulus) / material.allowed_stress
    return width, thickness, displacements, ratio


def _diagonal_edges(beams: BeamNetwork, network) -> np.ndarray:
    """(e,) bool: the beam network's edges that are cell diagonals."""
    on_diagonal = np.zeros(len(beams.edges), dtype=bool)
    on_diagonal[beam_edge_index(beams, network.edges[np.asarray(network.is_diagonal, dtype=bool)])] = True
    return on_diagonal


def _traces(beams: BeamNetwork, displacements: np.ndarray, at_floor: np.ndarray, lowest: float,
            youngs_modulus: float, allowed_stress: float) -> np.ndarray:
    """(t, 3) bool: the blocks ``at_floor`` (t, 3) bool whose stress (3.6) at these displacements (p, 3) mm
    would be at most ``allowed_stress`` (MPa) at the ``lowest`` thickness (mm): those that can be traces.

    With the strains fixed the stress ``E (|eps^t| + h |eps^b|)`` does not depend on the width; a block over
    the bound in tension alone cannot shed it by thinning.
    """
    tensile, bending = block_strains(beams, displacements)
    return at_floor & (youngs_modulus * (np.abs(tensile) + lowest * np.abs(bending)) <= allowed_stress)


def _plastic_start(beams: BeamNetwork, forces: np.ndarray, supports: np.ndarray, problem: ShellProblem,
                   smallest: np.ndarray) -> tuple[np.ndarray, np.ndarray] | None:
    """Widths and thicknesses (t, 3) mm of the plastic design at ``h_max`` (module docstring), its widths at
    least ``smallest`` (t, 3) mm; None when the plastic program has no solution."""
    beam_cost = problem.max_thickness * beams.edge_length[beams.block_edge]
    program = _plastic_program(beams, forces, supports, problem, smallest)
    width = _plastic_widths(program, beam_cost)
    if width is None:
        return None
    fill = (width / beams.side_height).sum(axis=1, keepdims=True)
    gathered = _plastic_widths(program, np.maximum(1.0 - fill, FULL_CELL_COST) * beam_cost)
    return (_with_floor(width if gathered is None else gathered, smallest, beams.side_height),
            np.full(beams.block_edge.shape, problem.max_thickness))


def _plastic_program(beams: BeamNetwork, forces: np.ndarray, supports: np.ndarray, problem: ShellProblem,
                     smallest: np.ndarray) -> dict:
    """The constraints of the plastic design at ``h_max``, as :func:`scipy.optimize.linprog` arguments.

    Variables: ``N+, N-`` (N) and ``M+, M-`` (N mm) of every edge (e each), then the block widths ``w`` (mm,
    t x 3). Equilibrium on the free degrees of freedom, ``sum_e l_e (N_e d^t_e + M_e d^b_e) = f`` (an edge's
    nodal forces, ``K^B u`` of (3.5)); critical widths (3.17) per edge, ``(|N| / h_max + 6 |M| / h_max^2) /
    sigma_0 <= sum w`` over its blocks (how the blocks share an edge's forces is free); ``w >= smallest`` (t, 3)
    mm and the cells (3.2). The kept shell carries nothing here.
    """
    count, edges, cells, h = beams.block_edge.size, len(beams.edges), len(beams.triangles), problem.max_thickness
    free_vertex = np.ones(len(beams.vertices), dtype=bool)
    free_vertex[supports] = False
    free = np.flatnonzero(np.repeat(free_vertex, 3))
    length = sparse.diags(beams.edge_length)
    tension = (beams.tension.tocsc()[:, free].T @ length).tocsr()
    bending = (beams.bending.tocsc()[:, free].T @ length).tocsr()
    equilibrium = sparse.hstack([tension, -tension, bending, -bending, sparse.csr_matrix((len(free), count))])
    identity = sparse.identity(edges, format="csr")
    blocks = sparse.csr_matrix((np.ones(count), (beams.block_edge.ravel(), np.arange(count))), shape=(edges, count))
    critical = sparse.hstack([identity / h, identity / h, 6.0 * identity / h ** 2, 6.0 * identity / h ** 2,
                              -problem.material.allowed_stress * blocks])
    fill = sparse.hstack([sparse.csr_matrix((cells, 4 * edges)),
                          sparse.csr_matrix((1.0 / beams.side_height.ravel(), (np.arange(count) // 3, np.arange(count))),
                                            shape=(cells, count))])
    return dict(A_ub=sparse.vstack([critical, fill]).tocsr(), b_ub=np.concatenate([np.zeros(edges), np.ones(cells)]),
                A_eq=equilibrium.tocsr(), b_eq=np.asarray(forces, dtype=float).ravel()[free],
                bounds=np.column_stack([np.concatenate([np.zeros(4 * edges), smallest.ravel()]),
                                        np.full(4 * edges + count, np.inf)]))


def _plastic_widths(program: dict, cost: np.ndarray) -> np.ndarray | None:
    """(t, 3) mm: the widths of the plastic design minimizing ``sum cost * w`` (cost (t, 3), mm^2), or None when
    the program has no solution.

    By HiGHS's interior point method (with its crossover): the dual simplex took 12 s against 0.7 s on the
    576-cell shelf at h_max 8 mm, for the same optimum.
    """
    forces = program["A_eq"].shape[1] - cost.size
    result = linprog(np.concatenate([np.zeros(forces), cost.ravel()]), method="highs-ipm", **program)
    return result.x[forces:].reshape(cost.shape) if result.status == 0 else None
