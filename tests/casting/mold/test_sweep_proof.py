"""Swept volumes along a segment against closed forms, and what they meet.

A convex solid swept by L along d gains L times its shadow along d (half the
sum of |n . d| * area over its faces); a non-convex one gains what its front
faces' prisms add. Interference is the fixed volume the prisms reach.
"""

from __future__ import annotations

import math

import manifold3d
import numpy as np
import pytest

from kernel.casting.mold.sweep_proof import PRISM_VOLUME_FLOOR, front_faces, layers, removal_travel, swept_interference, swept_solid
from kernel.mesh.manifold import to_arrays, union

Cube = manifold3d.Manifold.cube


def _shadow(solid: manifold3d.Manifold, direction: np.ndarray) -> float:
    """mm^2: a convex solid's area seen along ``direction``."""
    vertices, faces = to_arrays(solid)
    corners = vertices[faces]
    return 0.25 * float(np.abs(np.cross(corners[:, 1] - corners[:, 0], corners[:, 2] - corners[:, 0]) @ direction).sum())


OBLIQUE = np.array([1.0, 2.0, 3.0]) / math.sqrt(14.0)


def test_a_box_sweeps_its_volume_plus_its_shadow_times_the_travel():
    box = Cube((1.0, 2.0, 3.0))
    shadow = (2 * 3 * OBLIQUE[0] + 1 * 3 * OBLIQUE[1] + 1 * 2 * OBLIQUE[2])  # one face of each pair faces d
    assert swept_solid(box, OBLIQUE, 5.0).volume() == pytest.approx(6.0 + 5.0 * shadow, rel=1e-12)


def test_a_tetrahedron_sweeps_its_volume_plus_its_shadow_times_the_travel():
    tetrahedron = manifold3d.Manifold.tetrahedron().scale((2.0, 3.0, 5.0))
    expected = tetrahedron.volume() + 7.0 * _shadow(tetrahedron, OBLIQUE)
    assert swept_solid(tetrahedron, OBLIQUE, 7.0).volume() == pytest.approx(expected, rel=1e-12)


@pytest.mark.parametrize("travel", [4.0, 10.0, 15.0])
def test_a_cup_swept_up_keeps_only_its_last_hole(travel):
    """A 20 mm cube with a 10 mm blind hole from the top: the floor sweeps up behind the hole,
    which stays open in the last pose only (10 x 10 x 10 at the top, whatever the travel)."""
    cup = Cube((20.0, 20.0, 20.0), True) - Cube((10.0, 10.0, 10.0), True).translate((0, 0, 5.0))
    expected = 20 * 20 * (20 + travel) - 10 * 10 * 10
    assert swept_solid(cup, (0, 0, 1), travel).volume() == pytest.approx(expected, rel=1e-12)


def _bracket() -> manifold3d.Manifold:
    """A C lying on its back: plates at z 0..1 and 4..5 (10 x 10 mm) joined by a 1 mm wall at x 0..1."""
    return union([Cube((10.0, 10.0, 1.0)), Cube((10.0, 10.0, 1.0)).translate((0, 0, 4.0)), Cube((1.0, 10.0, 5.0))])


def test_overlapping_front_faces_go_to_separate_layers_and_the_sweep_stays_exact():
    """Seen from above, the lower plate's top lies under the upper one's: two layers."""
    bracket = _bracket()
    vertices, faces = to_arrays(bracket)
    chosen, _ = front_faces(vertices, faces, np.array([0.0, 0.0, 1.0]), 2.0)
    corners = vertices[faces[chosen]]  # the plates' tops (the wall's top is the upper plate's)
    assert len(layers(faces[chosen], corners[:, :, :2], corners.mean(axis=1)[:, 2])) == 2
    # 230 of bracket, 10 x 10 x 2 over the top, 9 x 10 x 2 in the gap from the lower plate.
    assert swept_solid(bracket, (0, 0, 1), 2.0).volume() == pytest.approx(230 + 200 + 180, rel=1e-12)


def test_faces_along_the_path_have_prisms_of_their_lean():
    box = Cube((1.0, 2.0, 3.0))
    vertices, faces = to_arrays(box)
    front, prisms = front_faces(vertices, faces, np.array([0.0, 0.0, 1.0]), 5.0)
    assert len(front) == 2 and prisms.sum() == pytest.approx(1.0 * 2.0 * 5.0)  # the top's two triangles; walls have n . d = 0
    lean = 1e-14
    tilted = np.array([lean, 0.0, 1.0]) / math.hypot(lean, 1.0)
    front, prisms = front_faces(vertices, faces, tilted, 5.0)
    thin = prisms[prisms <= PRISM_VOLUME_FLOOR]  # the +x wall's two triangles
    assert len(front) == 4 and len(thin) == 2 and thin.sum() == pytest.approx(2.0 * 3.0 * lean * 5.0, rel=1e-6)


def test_a_thin_prism_that_may_reach_the_fixed_solid_is_counted_not_swept():
    """A box sliding along its +x wall, leaning 1e-14 towards a block beside it: no volume is
    swept, the wall's prism (6 mm^2 * 1e-14 * travel) is counted."""
    lean = 1e-14
    tilted = np.array([lean, 0.0, 1.0]) / math.hypot(lean, 1.0)
    block = Cube((1.0, 2.0, 10.0)).translate((1.0, 0.0, 0.0))
    result = swept_interference(Cube((1.0, 2.0, 3.0)), block, tilted)
    assert result.swept == pytest.approx(0.0, abs=1e-12)
    assert result.unswept == pytest.approx(2.0 * 3.0 * lean * result.travel, rel=1e-6)


def test_the_travel_ends_where_the_bounding_boxes_part():
    moving, fixed = Cube((1.0, 1.0, 1.0)), Cube((1.0, 1.0, 1.0)).translate((0, 0, 3.0))
    assert removal_travel(moving, fixed, np.array([0.0, 0.0, 1.0])) == pytest.approx(4.0)  # its bottom passes the top at 4
    assert removal_travel(moving, fixed, np.array([0.0, 0.0, -1.0])) == 0.0
    assert removal_travel(moving, fixed, np.array([0.6, 0.0, 0.8])) == pytest.approx(1.0 / 0.6)  # across x first


def _cup_and_peg():
    cup = Cube((20.0, 20.0, 20.0), True) - Cube((10.0, 10.0, 10.0), True).translate((0, 0, 5.0))
    return cup, Cube((10.0, 10.0, 10.0), True).translate((0, 0, 5.0))


@pytest.mark.parametrize("direction, volume", [
    ((0, 0, 1), 0.0),  # out of the hole
    ((1, 0, 0), 5 * 10 * 10),  # through the wall at x 5..10
    ((0, 0, -1), 10 * 10 * 10),  # through the floor, z -10..0
])
def test_the_peg_meets_the_cup_only_the_wrong_ways(direction, volume):
    cup, peg = _cup_and_peg()
    result = swept_interference(peg, cup, direction)
    assert result.total == pytest.approx(volume, rel=1e-9, abs=1e-9)


def test_a_zero_or_nan_direction_is_refused():
    cup, peg = _cup_and_peg()
    for direction in [(0, 0, 0), (math.nan, 0, 1)]:
        with pytest.raises(ValueError, match="direction"):
            swept_interference(peg, cup, direction)
