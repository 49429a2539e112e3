"""Thesis 003 Table 3.2's measure of a rib reinforcement: ``c_eq / c`` by an independent FEA.

``c`` is the compliance ``f . u`` of the reinforced solid (the mesh of
:func:`kernel.reinforcement.mesh.rib_solid_mesh`, tet-meshed by fTetWild) and
``c_eq`` that of a plain shell of the same volume on the same surface (meshed
as prisms, which keep its thickness exactly), both solved by scikit-fem under
the same supports and loads (:mod:`kernel.reinforcement.fea.solid`). Supports
hold every node near the supported part of the surface (:func:`supported_region`),
so that slab and ribs are held alike; loads are the optimizer's, each spread
over an equal patch. ``min_feature`` raises the ribs to a printable wall
first (fTetWild pinches the thinnest ones). A ratio above 1 means the ribs
are stiffer than the same material spread evenly. Measurements:
``docs/notes/reinforcement.md``.

Units: mm, N, MPa; compliance in N mm.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy.spatial import cKDTree

from kernel.reinforcement.mesh import rib_solid_mesh
from kernel.mesh.distance import point_triangle_distance
from kernel.reinforcement.problem import ShellProblem
from kernel.reinforcement.fea.solid import FeaResult, linear_elastic_compliance, plain_shell_compliance

POISSON_RATIO = 0.35
"""PLA's, about (the thesis gives none)."""


@dataclass(frozen=True)
class ComplianceComparison:
    """The reinforced solid against the plain shell of equal volume.

    Attributes
    ----------
    ribs : FeaResult
        The reinforced solid's solve.
    plain : FeaResult
        The equal-volume plain shell's solve.
    solid_volume : float, mm^3
        The reinforced solid's volume (the mesh's; the plain shell's is the same).
    """

    ribs: FeaResult
    plain: FeaResult
    solid_volume: float

    @property
    def ratio(self) -> float:
        """``c_eq / c``: the plain shell's compliance over the reinforced one's."""
        return self.plain.compliance / self.ribs.compliance


def compliance_comparison(problem: ShellProblem, network, design, *, edge_length: float,
                          min_feature: float = 0.0, placement: str = "auto",
                          poisson_ratio: float = POISSON_RATIO, solver: str = "superlu") -> ComplianceComparison:
    """Solve the reinforced shell and its equal-volume plain shell under the problem's supports and loads.

    Parameters
    ----------
    problem : ShellProblem
    network, design
        From :func:`kernel.reinforcement.pipeline.reinforce` on ``problem``.
    edge_length : float, mm
        fTetWild's target edge length for both solids; also the load patches' radius.
    min_feature : float, mm, default 0
        Smallest rib wall (see the module notes).
    placement : str, default "auto"
        Where the ribs sit across the shell (:mod:`kernel.reinforcement.placement`).
    poisson_ratio : float
    solver : {"superlu", "cholmod"}, default "superlu"
        The direct solver (:data:`kernel.reinforcement.fea.solid.SOLVERS`); "cholmod" (the
        ``fea-large`` extra) for the millions of DOF of a large sample.

    Returns
    -------
    ComplianceComparison

    Raises
    ------
    ValueError
        On a bad argument, or supports that hold no node of a solid.
    GeometryError
        When a solid can't be built, meshed or solved.
    """
    solid = rib_solid_mesh(problem, network, design, min_feature=min_feature, placement=placement)
    loaded = np.flatnonzero(np.any(design.forces != 0, axis=1))
    common = dict(fixed=held_near(supported_region(problem), 0.5 * edge_length + problem.shell_thickness),
                  loads=(design.beams.vertices[loaded], design.forces[loaded]),
                  youngs_modulus=problem.material.youngs_modulus, poisson_ratio=poisson_ratio,
                  load_radius=edge_length, solver=solver)
    ribs = linear_elastic_compliance(solid.vertices, solid.faces, edge_length=edge_length, **common)
    plain = plain_shell_compliance(problem.vertices, problem.faces, volume=solid.volume, edge_length=edge_length,
                                   side="front", **common)
    return ComplianceComparison(ribs, plain, solid.volume)


def supported_region(problem: ShellProblem) -> np.ndarray:
    """(k, 3, 3) corners, mm: the part of the surface the problem's supports hold, as triangles.

    The faces whose three corners are supported, the edges whose two ends are
    (as degenerate triangles ``a, b, b``) and the supported vertices (``a, a, a``).
    """
    held = np.zeros(len(problem.vertices), dtype=bool)
    held[problem.supports] = True
    faces = np.asarray(problem.faces, dtype=np.int64)
    edges = np.unique(np.sort(faces[:, [0, 1, 1, 2, 2, 0]].reshape(-1, 2), axis=1), axis=0)
    triangles = np.vstack([faces[held[faces].all(axis=1)], edges[held[edges].all(axis=1)][:, [0, 1, 1]],
                           np.repeat(np.flatnonzero(held)[:, None], 3, axis=1)])
    return np.asarray(problem.vertices, dtype=float)[triangles]


def held_near(region: np.ndarray, radius: float):
    """``fixed(points) -> (n,) bool``: the points within ``radius`` (mm) of any triangle of ``region`` (k, 3, 3)."""
    centres = region.mean(axis=1)
    reach = np.linalg.norm(region - centres[:, None], axis=2).max(axis=1) + radius

    def fixed(points: np.ndarray) -> np.ndarray:
        near = cKDTree(points).query_ball_point(centres, reach)
        element = np.repeat(np.arange(len(region)), [len(found) for found in near])
        point = np.concatenate([np.asarray(found, dtype=np.int64) for found in near])
        corners = region[element]
        distance = point_triangle_distance(points[point], corners[:, 0], corners[:, 1], corners[:, 2])
        mask = np.zeros(len(points), dtype=bool)
        mask[point[distance <= radius]] = True
        return mask

    return fixed
