"""Demolding by translation: clear paths read zero, blocked paths read the overlap.

The continuous proof (the volume swept on the whole path) against the
stepped one (samples 0.5 mm apart): it catches what slips between two
samples, and agrees with it on every mold built here.
"""

from __future__ import annotations

import manifold3d
import pytest

from kernel.casting.mold.demolding import FIRST_DISTANCES, demolding_trace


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

from kernel.casting.analysis.castability import CastState  # noqa: E402
from kernel.casting.mold.box import build_mold  # noqa: E402
from kernel.casting.mold.demolding import (  # noqa: E402
    PROOF_MAXIMUM_SAMPLES,
    PROOF_MINIMUM_SAMPLES,
    PROOF_STEP_FEATURE_SHARE,
    check_proof_step,
    mold_demolding,
    proof_features,
    proof_travel,
    stepped_demolding,
)
from kernel.casting.mold.settings import MoldBox  # noqa: E402
from kernel.core.parameters import ParameterError  # noqa: E402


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
    plain = proof_features(MoldBox(keys=0, slits=0, vents=0))
    full = proof_features(MoldBox(keys=4, vents=1, slits=2, columns=2))
    assert set(plain) == {"wall", "spout diameter"}
    assert {"key_height", "key_wall", "vent diameter", "slit_width", "cavity_wall"} <= set(full)


def test_the_travel_bound_covers_every_removal_path(cube_mold):
    bound = proof_travel(cube_mold.box, DIAGONAL)
    traces = stepped_demolding(cube_mold, 0.5)
    assert len(traces["half_1_off_casting"].distances) > 20 / 0.5  # the sampled travel runs the cast's height
    for trace in traces.values():  # without keys the halves' boxes part at once
        assert trace.clear and trace.distances.max(initial=0.0) <= bound


@pytest.mark.parametrize("step", [100.0, 5.0, 0.0, -0.5, math.nan, 1e-9])
def test_the_stepped_cross_check_itself_refuses_a_vacuous_or_endless_step(cube_mold, step):
    with pytest.raises(ParameterError) as caught:
        stepped_demolding(cube_mold, step)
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


# --- the continuous proof: what slips between samples, and agreement on molds

import dataclasses  # noqa: E402

from kernel.casting.mold.box import build_mold_unchecked  # noqa: E402
from kernel.casting.mold.demolding import removal_proof  # noqa: E402
from kernel.core.tolerances import TOLERANCES  # noqa: E402
from kernel.mesh.manifold import to_arrays, union  # noqa: E402

Cube = manifold3d.Manifold.cube


def _flanged_box():
    """A 10 mm box (z -10..0) with a 0.1 mm flange round its top (x -5..15, z -0.1..0), and
    a bracket beside it: a post (x -12..-10, z -10..0.8) holding a 0.2 mm rib (z 0.6..0.8)
    out to x = -1, over the flange but not the box."""
    box = union([Cube((10.0, 10.0, 10.0)).translate((0, 0, -10.0)), Cube((20.0, 10.0, 0.1)).translate((-5.0, 0, -0.1))])
    bracket = union([Cube((2.0, 10.0, 10.8)).translate((-12.0, 0, -10.0)), Cube((11.0, 10.0, 0.2)).translate((-12.0, 0, 0.6))])
    return box, bracket


def test_a_rib_between_two_samples_slips_through_the_steps_but_not_the_sweep():
    """Moving up, the flange (z t-0.1..t) crosses the rib for t in (0.6, 0.9):
    between the samples at 0.5 and 1.0 mm, where nothing is shared."""
    box, bracket = _flanged_box()
    stepped = demolding_trace(box, bracket, (0, 0, 1), step=0.5)
    assert {0.5, 1.0} <= set(stepped.distances) and stepped.distances.max() > 10.0
    assert stepped.clear and stepped.largest_interference == 0.0
    swept = removal_proof(box, bracket, (0, 0, 1))
    assert not swept.clear
    assert swept.largest_interference == pytest.approx(4.0 * 10.0 * 0.2, rel=1e-9)  # the rib over the flange, x -5..-1
    assert swept.travel == pytest.approx(0.8 + 10.0)  # until the box's bottom passes the rib's top


def test_a_fine_enough_step_sees_the_rib_too():
    box, bracket = _flanged_box()
    assert not demolding_trace(box, bracket, (0, 0, 1), step=0.1).clear


def test_the_stepped_trace_follows_parts_that_start_apart_until_they_pass():
    """A 2 mm cube 4.25 mm below another, moving up: they meet from 4.25 to 8.25 mm of travel."""
    below, above = Cube((2.0, 2.0, 2.0)), Cube((2.0, 2.0, 2.0)).translate((0, 0, 6.25))
    trace = demolding_trace(below, above, (0, 0, 1), step=0.5)
    assert trace.distances.max() == pytest.approx(8.0)
    # The samples at 6 and 6.5 mm share 1.75 mm of height; the sweep passes through all of it.
    assert trace.largest_interference == pytest.approx(2 * 2 * 1.75, rel=1e-9)
    assert removal_proof(below, above, (0, 0, 1)).largest_interference == pytest.approx(8.0, rel=1e-9)


def _cube_state(size=20.0):
    cube = trimesh.creation.box(extents=(size, size, size))
    cube.apply_translation((0.0, 0.0, size / 2))
    return CastState(cube.vertices, cube.faces, (0, 0, 1), 0.0, (0, 0, 1), (0, 0, -1))


def _sphere_state():
    vertices, faces = to_arrays(manifold3d.Manifold.sphere(12.0, 24))
    return CastState(vertices, faces, (0, 0, 1), 0.0, (0, 0, 1), (0, 0, -1))


def _dome_state():
    """A hemisphere (radius 20) on its flat base, in the plane: half 2 is a flat plate."""
    vertices, faces = to_arrays(manifold3d.Manifold.sphere(20.0, 32).trim_by_plane((0.0, 0.0, 1.0), 0.0))
    return CastState(vertices, faces, (0, 0, 1), 0.0, (0, 0, 1), (0, 0, -1))


def _mushroom_state():
    """A stem (radius 4, z 0..10) under a cap (radius 10, z 10..14), cut at the stem's foot:
    the cap's underside locks half 1 (not castable)."""
    stem = manifold3d.Manifold.cylinder(10.0, 4.0, 4.0, 24)
    cap = manifold3d.Manifold.cylinder(4.0, 10.0, 10.0, 24).translate((0, 0, 10.0))
    vertices, faces = to_arrays(union([stem, cap]))
    return CastState(vertices, faces, (0, 0, 1), 0.0, (0, 0, 1), (0, 0, -1))


MOLDS = {
    "cube, no keys": lambda: build_mold(_cube_state(), MoldBox(keys=0, slits=0)),
    "cube, keys and slits": lambda: build_mold(_cube_state(), MoldBox(keys=4, slits=2)),
    "sphere, keys and a vent": lambda: build_mold(_sphere_state(), MoldBox(keys=4, vents=1, channel_sides=16, key_sides=12)),
    "dome, base in the plane": lambda: build_mold(_dome_state(), MoldBox(keys=0)),
    "mushroom (locked)": lambda: build_mold_unchecked(_mushroom_state(), MoldBox(keys=0, slits=0)),
    "cube, keys, pulled the wrong ways": lambda: _swapped(build_mold(_cube_state(), MoldBox(keys=4, slits=0))),
}


def _swapped(mold):
    """The wrong-way control: each half pulled along the other's direction."""
    state = mold.state
    return dataclasses.replace(mold, state=state.with_(direction_1=state.direction_2, direction_2=state.direction_1))


@pytest.fixture(scope="module", params=list(MOLDS))
def built(request):
    return request.param, MOLDS[request.param]()


def test_the_continuous_proof_agrees_with_the_stepped_one(built):
    """Same verdict on every path; the swept volume bounds every sampled pose's."""
    name, mold = built
    swept, stepped = mold_demolding(mold), stepped_demolding(mold, 0.5)
    assert set(swept) == set(stepped)
    for path in swept:
        assert swept[path].clear == stepped[path].clear, (name, path, swept[path].largest_interference, stepped[path].largest_interference)
        assert swept[path].largest_interference >= stepped[path].largest_interference - TOLERANCES.interference_volume
    opens = all(proof.clear for proof in swept.values())
    assert opens == (name.startswith(("cube, no", "cube, keys and", "sphere", "dome"))), name


def test_a_cast_face_in_the_plane_leaves_no_sheet_in_the_half():
    """The dome's base lies in the plane: half 1 is open there (its faces at z = 0 all face
    down, the block's bottom around the base), not closed by a sheet of no thickness."""
    mold = MOLDS["dome, base in the plane"]()
    vertices, faces = to_arrays(mold.half_1)
    corners = vertices[faces]
    in_plane = np.all(np.abs(corners[:, :, 2]) < 1e-9, axis=1)
    facing = np.cross(corners[:, 1] - corners[:, 0], corners[:, 2] - corners[:, 0])[:, 2]
    assert in_plane.any() and np.all(facing[in_plane] < 0)
    base = 0.5 * np.abs(facing[in_plane]).sum()
    assert base <= np.prod(mold.block_size[:2]) - 0.99 * np.pi * 20.0**2  # the block's bottom has the dome's base open


def test_the_wrong_ways_lock_the_halves_in_the_casting():
    mold = MOLDS["cube, keys, pulled the wrong ways"]()
    proofs = mold_demolding(mold)
    for path in ("half_1_off_casting", "half_2_off_casting", "half_1_off_half_2", "half_2_off_half_1"):
        assert not proofs[path].clear, path
    # Half 1 pulled down (its cavity's ceiling leading) sweeps at least the whole 20 mm cube.
    assert proofs["half_1_off_casting"].largest_interference >= 20.0**3 * (1 - 1e-9)
