"""Castability energy (2): zero iff castable, closed forms, exact gradients."""

from __future__ import annotations

import math

import manifold3d
import numpy as np
import pytest
import trimesh
from hypothesis import given
from hypothesis import strategies as st

from kernel.casting.analysis.castability import (
    CastState,
    castability_energy,
    energy_and_gradient,
    face_sides,
    violating_area,
    violating_faces,
)

UP, DOWN = (0.0, 0.0, 1.0), (0.0, 0.0, -1.0)


def _state(mesh: trimesh.Trimesh, **changes) -> CastState:
    values = dict(plane_normal=UP, plane_offset=0.0, direction_1=UP, direction_2=DOWN, tolerance=0.0)
    values.update(changes)
    return CastState(mesh.vertices, mesh.faces, **values)


def _rotated_cube(angle_degrees: float) -> trimesh.Trimesh:
    cube = trimesh.creation.box(extents=(1.0, 1.0, 1.0))
    cube.apply_transform(trimesh.transformations.rotation_matrix(math.radians(angle_degrees), (1, 0, 0)))
    return cube


def test_sphere_cut_through_its_centre_is_castable_up_and_down():
    sphere = trimesh.creation.uv_sphere(radius=2.0, count=[33, 32])
    state = _state(sphere)
    assert castability_energy(state) == 0.0
    assert not violating_faces(state).any()
    assert castability_energy(state.with_(direction_2=UP)) > 0  # both halves pulled up: the lower one sticks


@pytest.mark.parametrize("angle", [5.0, 17.0, 30.0, 44.0])
@pytest.mark.parametrize("tolerance", [0.0, 0.02])
def test_rotated_cube_energy_has_its_closed_form(angle, tolerance):
    """Cube rotated about x by theta < 45 deg, cut at its centre, d = +-z: the two
    side faces facing away from their direction have a fraction (1 - tan theta)/2
    on the wrong side, with N.d = -sin theta; the +-x faces add tau^2."""
    theta = math.radians(angle)
    state = _state(_rotated_cube(angle), tolerance=tolerance)
    expected = tolerance**2 + 0.5 * (1 - math.tan(theta)) * (math.sin(theta) + tolerance) ** 2
    assert castability_energy(state) == pytest.approx(expected, rel=1e-12)


def test_rotated_cube_violating_area_counts_the_split_parts():
    theta = math.radians(30.0)
    state = _state(_rotated_cube(30.0))
    assert violating_area(state) == pytest.approx(1 - math.tan(theta), rel=1e-12)
    assert set(np.unique(face_sides(state))) == {0, 1, 2}


directions = st.tuples(*[st.floats(-1, 1)] * 3).filter(lambda vector: np.linalg.norm(vector) > 0.1)


@given(directions, directions, directions, st.floats(-0.8, 0.8), st.floats(0.0, 0.3))
def test_energy_is_zero_exactly_when_every_face_is_removable(normal, first, second, offset, tolerance):
    sphere = trimesh.creation.icosphere(subdivisions=1)
    state = _state(sphere, plane_normal=normal, plane_offset=offset, direction_1=first, direction_2=second, tolerance=tolerance)
    assert (castability_energy(state) == 0.0) == (not violating_faces(state).any())


def _perturbed_sphere(seed: int) -> trimesh.Trimesh:
    rng = np.random.default_rng(seed)
    sphere = trimesh.creation.icosphere(subdivisions=2)
    return trimesh.Trimesh(sphere.vertices + 0.05 * rng.standard_normal(sphere.vertices.shape), sphere.faces, process=False)


def _relative_error(numeric: np.ndarray, analytic: np.ndarray) -> float:
    return float(np.abs(numeric - analytic).max() / np.abs(numeric).max())


STEP = 1e-6


@pytest.mark.parametrize("seed", [0, 1, 2])
def test_vertex_gradient_matches_central_differences_with_split_faces(seed):
    rng = np.random.default_rng(seed)
    state = _state(_perturbed_sphere(seed), plane_normal=rng.normal(size=3), plane_offset=0.1,
                   direction_1=rng.normal(size=3), direction_2=rng.normal(size=3), tolerance=0.05)
    assert (face_sides(state) == 0).sum() > 5  # faces straddle the plane
    gradient = energy_and_gradient(state)
    assert gradient.energy == pytest.approx(castability_energy(state), rel=1e-14)
    numeric = np.zeros_like(state.vertices)
    for index in range(len(state.vertices)):
        for axis in range(3):
            step = np.zeros_like(state.vertices)
            step[index, axis] = STEP
            plus = castability_energy(state.with_(vertices=state.vertices + step))
            minus = castability_energy(state.with_(vertices=state.vertices - step))
            numeric[index, axis] = (plus - minus) / (2 * STEP)
    assert _relative_error(numeric, gradient.vertices) < 1e-6


def _tangent_differences(state: CastState, name: str) -> tuple[np.ndarray, np.ndarray]:
    """Central differences of E along two tangents of the unit vector ``name``, and the tangents."""
    unit = getattr(state, name)
    tangents = np.linalg.svd(unit[None, :])[2][1:]
    numeric = []
    for tangent in tangents:
        plus = castability_energy(state.with_(**{name: unit + STEP * tangent}))
        minus = castability_energy(state.with_(**{name: unit - STEP * tangent}))
        numeric.append((plus - minus) / (2 * STEP))
    return np.array(numeric), tangents


@pytest.mark.parametrize("seed", [3, 4])
@pytest.mark.parametrize("name", ["plane_normal", "direction_1", "direction_2"])
def test_plane_and_direction_gradients_match_central_differences(seed, name):
    rng = np.random.default_rng(seed)
    state = _state(_perturbed_sphere(seed), plane_normal=rng.normal(size=3), plane_offset=-0.2,
                   direction_1=rng.normal(size=3), direction_2=rng.normal(size=3), tolerance=0.1)
    numeric, tangents = _tangent_differences(state, name)
    analytic = tangents @ getattr(energy_and_gradient(state), name)
    assert _relative_error(numeric, analytic) < 1e-6


def test_offset_gradient_matches_central_differences():
    state = _state(_perturbed_sphere(5), plane_normal=(0.3, -0.2, 1.0), plane_offset=0.15, direction_1=(0.5, 0.0, 1.0), tolerance=0.05)
    plus = castability_energy(state.with_(plane_offset=state.plane_offset + STEP))
    minus = castability_energy(state.with_(plane_offset=state.plane_offset - STEP))
    numeric = (plus - minus) / (2 * STEP)
    assert energy_and_gradient(state).plane_offset == pytest.approx(numeric, rel=1e-6)


@pytest.mark.parametrize(
    "changes, message",
    [
        (dict(plane_normal=(0, 0, 0)), "plane_normal"),
        (dict(direction_1=(np.nan, 0, 1)), "direction_1"),
        (dict(tolerance=-0.1), "tolerance"),
        (dict(plane_offset=np.inf), "plane_offset"),
    ],
)
def test_bad_states_are_refused(changes, message):
    with pytest.raises(ValueError, match=message):
        _state(trimesh.creation.box(), **changes)


def test_face_indices_out_of_range_are_refused():
    box = trimesh.creation.box()
    with pytest.raises(ValueError, match="faces = .*must index the"):
        CastState(box.vertices, np.array([[0, 1, 99]]), UP, 0.0, UP, DOWN)


def test_vertices_on_the_plane_split_nothing():
    """A box cut at its top face, whose corners lie 2e-16 above and below the plane: the top
    face is on the d1 side, not split into a part that violates on the d2 side."""
    box = trimesh.creation.box()
    lifted = box.vertices.copy()
    top = np.flatnonzero(lifted[:, 2] > 0)
    lifted[top, 2] += np.where(np.arange(len(top)) % 2, 2e-16, -2e-16)
    assert (lifted[top, 2] != 0.5).all()
    state = CastState(lifted, box.faces, UP, 0.5, UP, DOWN)
    assert castability_energy(state) == 0.0
    assert not violating_faces(state).any()
    assert energy_and_gradient(state).energy == 0.0


def test_slack_ignores_numerical_noise_only():
    box = trimesh.creation.box()
    noisy = _state(box, direction_1=(4e-14, 1e-11, 1.0), direction_2=(1e-11, 0.0, -1.0))
    assert violating_faces(noisy).any()  # walls at N.d = -1e-11
    assert not violating_faces(noisy, slack=1e-9).any()
    assert violating_faces(_state(box, direction_1=(0.0, 1e-6, 1.0)), slack=1e-9).any()


def test_a_face_in_the_plane_belongs_to_the_side_it_faces():
    """The flat back of a dome lying in the plane faces -n: it is molded by the
    half of side 2, so d = +-n cast it with E = 0; flipped directions don't."""
    dome = manifold3d.Manifold.sphere(10.0, 32).trim_by_plane((0.0, 0.0, 1.0), 0.0)
    mesh = dome.to_mesh64()
    vertices, faces = np.asarray(mesh.vert_properties)[:, :3], np.asarray(mesh.tri_verts)
    state = CastState(vertices, faces, (0, 0, 1), 0.0, (0, 0, 1), (0, 0, -1))
    flat = np.abs(vertices[faces][:, :, 2]).max(axis=1) < 1e-12  # manifold3d 4 leaves the rim at z = 10 cos(pi/2) = 6e-16
    assert flat.any() and (face_sides(state)[flat] == 2).all()
    assert castability_energy(state) == 0.0
    assert castability_energy(state.with_(plane_normal=(0, 0, -1), plane_offset=0.0, direction_1=(0, 0, -1), direction_2=(0, 0, 1))) == 0.0
    assert castability_energy(state.with_(direction_2=(0, 0, 1))) > 0


def test_rounding_noise_is_castable_and_a_real_undercut_is_not():
    """The stated tolerance: energy up to CASTABLE_ENERGY_RATIO of the area (a cube whose removal
    directions lean 1e-6 rad too far: a shortfall of 1e-6 on a side face) is castable; a 1 degree lean is not."""
    from kernel.casting.analysis.castability import CASTABLE_ENERGY_RATIO, castable_energy_limit, is_castable

    cube = trimesh.creation.box((10.0, 10.0, 10.0))
    for lean, castable in ((1e-6, True), (np.radians(1.0), False)):
        tilted = (np.sin(lean), 0.0, np.cos(lean))
        state = CastState(cube.vertices, cube.faces, (0, 0, 1), 0.0, tilted, (0, 0, -1))
        assert castability_energy(state) > 0
        assert is_castable(state) == castable
        assert castable_energy_limit(state) == pytest.approx(CASTABLE_ENERGY_RATIO * cube.area, rel=1e-12)


def test_vertices_within_rounding_of_the_plane_are_snapped_onto_it():
    from kernel.casting.analysis.castability import PLANE_SNAP_RATIO, snap_to_plane

    normal = np.array([0.3, -0.4, 0.5]) / np.linalg.norm([0.3, -0.4, 0.5])
    points = np.array([[10.0, 20.0, 30.0], [-10.0, 5.0, 2.0], [40.0, 0.0, 0.0]])
    offsets = np.array([1e-7, -3e-6, 1e-3])  # float32 rounding, rounding, a real gap
    offset = 7.0
    points = points - np.outer(points @ normal - offset, normal) + np.outer(offsets, normal)
    snapped, moved = snap_to_plane(points, normal, offset)
    heights = snapped @ normal - offset
    limit = PLANE_SNAP_RATIO * np.abs(points).max()
    assert moved == 2 and np.abs(heights[:2]).max() < 1e-12 and heights[2] == pytest.approx(1e-3, rel=1e-9)
    assert np.abs(snapped - points).max() <= limit  # a snapped vertex moves by less than the snap distance
