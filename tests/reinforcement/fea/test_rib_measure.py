"""Issue 8's coarse FEA check: the optimized shelf is stiffer than a plain shell of the same weight.

The full comparison (edge 1 mm, the thesis-size shelf, beside Table 3.2's
7.25) is ``benchmarks/shell_ribs.py``; this is the same solve at half the
triangle count and twice the tet edge (about 60k DOF).
"""

from __future__ import annotations

import numpy as np
import pytest

pytest.importorskip("skfem", reason="the finite-element check needs scikit-fem (pip install 'scikit-fem>=12')")

from kernel.samples import shells as shell_samples  # noqa: E402
from kernel.reinforcement.fea.rib_measure import compliance_comparison, held_near, supported_region  # noqa: E402
from kernel.reinforcement.pipeline import reinforce  # noqa: E402

EDGE = 2.0
"""mm: tet edge length (quadratic tetrahedra need no two layers through a wall; see kernel.reinforcement.fea.solid)."""
MIN_FEATURE = 1.0
"""mm: ribs raised to a printable wall, so fTetWild meshes them cleanly at this edge."""
TET_VOLUME_SHARE = 0.03
"""fTetWild's envelope is 1/50 of the edge: each tet mesh holds its solid's volume to a few per cent."""


@pytest.fixture(scope="module")
def shelf_comparison():
    problem = shell_samples.shelf(resolution=0.5)
    result = reinforce(problem)
    return problem, result.design, compliance_comparison(problem, result.network, result.design, edge_length=EDGE,
                                                         min_feature=MIN_FEATURE)


def test_shelf_ribs_are_stiffer_than_the_plain_shell_of_equal_weight(shelf_comparison):
    _, _, comparison = shelf_comparison
    assert comparison.ratio > 1.0
    assert comparison.ribs.compliance > 0 and comparison.plain.compliance > 0


def test_both_solids_are_meshed_at_the_same_volume(shelf_comparison):
    _, _, comparison = shelf_comparison
    assert comparison.ribs.volume == pytest.approx(comparison.solid_volume, rel=TET_VOLUME_SHARE)
    assert comparison.plain.volume == pytest.approx(comparison.solid_volume, rel=TET_VOLUME_SHARE)


def test_compliance_is_the_work_of_the_designed_loads(shelf_comparison):
    """c = f . u over the loads the optimizer designed for, the shelf's whole load; both solids held at their ends
    and sagging under it."""
    problem, design, comparison = shelf_comparison
    forces = design.forces[np.any(design.forces != 0, axis=1)]
    assert forces.sum(axis=0) == pytest.approx(problem.free_loads.sum(axis=0), abs=1e-9)
    for solve in (comparison.ribs, comparison.plain):
        assert solve.fixed_node_count > 0
        assert len(solve.load_displacements) == len(forces)
        assert solve.compliance == pytest.approx(float(np.sum(forces * solve.load_displacements)), rel=1e-9)
        assert np.all(solve.load_displacements[:, 2] < 0)


def test_supports_hold_the_nodes_near_the_supported_surface_not_just_its_vertices():
    """The shelf is held along its two short ends: a point over the middle of a supported edge, within the radius
    of it but farther than that from both its vertices, is held; a point the radius and a little more inward is
    not."""
    problem = shell_samples.shelf(resolution=0.5)
    radius = 0.5
    fixed = held_near(supported_region(problem), radius)
    end = problem.vertices[problem.supports]
    end = end[end[:, 0] == end[:, 0].min()]
    end = end[np.argsort(end[:, 1])]
    middles = 0.5 * (end[1:] + end[:-1])
    lifted = middles + [0.0, 0.0, 0.9 * radius]
    assert np.all(np.linalg.norm(lifted[:, None] - end[None], axis=2).min(axis=1) > radius)  # no vertex this near
    inward = middles + [1.1 * radius, 0.0, 0.0]
    assert np.all(fixed(lifted)) and not np.any(fixed(inward))
