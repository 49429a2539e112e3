"""Demolding by translation: clear paths read zero, blocked paths read the overlap."""

from __future__ import annotations

import manifold3d
import pytest

from kernel.demolding import FIRST_DISTANCES, demolding_trace


def _cup():
    """A 20 mm cube with a 10 mm blind hole from the top, and the peg that fills it."""
    cup = manifold3d.Manifold.cube((20.0, 20.0, 20.0), True) - manifold3d.Manifold.cube((10.0, 10.0, 10.0), True).translate((0, 0, 5.0))
    peg = manifold3d.Manifold.cube((10.0, 10.0, 10.0), True).translate((0, 0, 5.0))
    return cup, peg


def test_a_peg_leaves_its_hole_upwards():
    cup, peg = _cup()
    trace = demolding_trace(peg, cup, (0, 0, 1), step=0.5)
    assert trace.clear and trace.largest_interference == 0.0
    assert list(trace.distances[:2]) == list(FIRST_DISTANCES)
    assert trace.distances.max() == pytest.approx(10.0)  # stops once the boxes part: the cup's top is 10 mm above the peg's bottom


@pytest.mark.parametrize("direction, overlap_at_1mm", [((1, 0, 0), 10.0 * 10.0 * 1.0), ((0, 0, -1), 10.0 * 10.0 * 1.0)])
def test_blocked_paths_measure_the_overlap(direction, overlap_at_1mm):
    cup, peg = _cup()
    trace = demolding_trace(peg, cup, direction, step=0.5)
    assert not trace.clear
    at_1mm = trace.interference[list(trace.distances).index(1.0)]
    assert at_1mm == pytest.approx(overlap_at_1mm, rel=1e-9)


# --- the step can't make the proof vacuous or endless

import math  # noqa: E402

import numpy as np  # noqa: E402
import trimesh  # noqa: E402

from kernel.castability import CastState  # noqa: E402
from kernel.demolding import (  # noqa: E402
    PROOF_MAXIMUM_SAMPLES,
    PROOF_MINIMUM_SAMPLES,
    PROOF_STEP_FEATURE_SHARE,
    check_proof_step,
    mold_demolding,
    proof_features,
    proof_travel,
)
from kernel.mold_box import MoldBox, build_mold  # noqa: E402
from kernel.parameters import ParameterError  # noqa: E402


@pytest.fixture(scope="module")
def cube_mold():
    """A 20 mm cube standing on its cut plane z = 0 (half 2 is a flat plate), without keys or slits."""
    cube = trimesh.creation.box(extents=(20.0, 20.0, 20.0))
    cube.apply_translation((0.0, 0.0, 10.0))
    state = CastState(cube.vertices, cube.faces, (0, 0, 1), 0.0, (0, 0, 1), (0, 0, -1))
    return build_mold(state, MoldBox(keys=0, slits=0))


DIAGONAL = 20.0 * math.sqrt(3)


@pytest.mark.parametrize("step, words", [
    (math.nan, "finite"), (math.inf, "finite"), (-1.0, "> 0"), (0.0, "> 0"), ("0.5", "must be a number"),
    (100.0, "a larger step can pass a locked half"), (3.0, "half the thinnest feature"),
    (1e-9, "samples"),
])
def test_bad_proof_steps_are_refused_naming_proof_step(step, words):
    with pytest.raises(ParameterError, match=words) as caught:
        check_proof_step(step, MoldBox(), DIAGONAL)
    assert caught.value.name == "proof_step"


def test_the_step_limits_follow_the_thinnest_feature_and_the_cast():
    box = MoldBox()
    thinnest = min(proof_features(box).values())
    largest = PROOF_STEP_FEATURE_SHARE * thinnest
    assert check_proof_step(largest, box, DIAGONAL) == largest
    with pytest.raises(ParameterError):
        check_proof_step(largest * 1.01, box, DIAGONAL)
    small_cast = 2.0  # mm: the cast's own size bounds the step, whatever the box
    assert check_proof_step(small_cast / PROOF_MINIMUM_SAMPLES, box, small_cast)
    with pytest.raises(ParameterError, match="cast's diagonal"):
        check_proof_step(1.01 * small_cast / PROOF_MINIMUM_SAMPLES, box, small_cast)
    smallest = proof_travel(box, DIAGONAL) / PROOF_MAXIMUM_SAMPLES
    assert check_proof_step(smallest * 1.01, box, DIAGONAL)
    with pytest.raises(ParameterError, match="samples"):
        check_proof_step(smallest * 0.99, box, DIAGONAL)


def test_keys_vents_and_cavities_add_their_features():
    plain = proof_features(MoldBox(keys=0, slits=0))
    full = proof_features(MoldBox(keys=4, vents=1, slits=2, columns=2))
    assert set(plain) == {"wall", "spout diameter"}
    assert {"key_height", "key_wall", "vent diameter", "slit_width", "cavity_wall"} <= set(full)


def test_the_travel_bound_covers_every_removal_path(cube_mold):
    bound = proof_travel(cube_mold.box, DIAGONAL)
    traces = mold_demolding(cube_mold, 0.5)
    assert len(traces["half_1_off_casting"].distances) > 20 / 0.5  # the sampled travel runs the cast's height
    for trace in traces.values():  # without keys the halves' boxes part at once
        assert trace.clear and trace.distances.max(initial=0.0) <= bound


@pytest.mark.parametrize("step", [100.0, 5.0, 0.0, -0.5, math.nan, 1e-9])
def test_mold_demolding_itself_refuses_a_vacuous_or_endless_step(cube_mold, step):
    with pytest.raises(ParameterError) as caught:
        mold_demolding(cube_mold, step)
    assert caught.value.name == "proof_step"


@pytest.mark.parametrize("step", [0.0, -1.0, math.nan, 100.0, 1e-9])
def test_a_single_trace_refuses_steps_outside_its_sample_counts(step):
    cup, peg = _cup()
    with pytest.raises(ParameterError, match="step"):
        demolding_trace(peg, cup, (0, 0, 1), step=step)


@pytest.mark.parametrize("direction", [(0, 0, 0), (math.nan, 0, 1)])
def test_a_trace_refuses_a_zero_or_nan_direction(direction):
    cup, peg = _cup()
    with pytest.raises(ValueError, match="direction"):
        demolding_trace(peg, cup, np.array(direction, dtype=float))
