"""The castability deformation: injected rotations, smoothing, the bar of seed 000
Fig. 8, pins and weights, post-processing, and the limitations of §7.1."""

from __future__ import annotations

import manifold3d
import numpy as np
import pytest
from scipy.spatial.transform import Rotation

from kernel.casting.analysis.castability import CastState, castability_energy, violating_faces
from kernel.casting.deformation.deform import ImpossibleCastError, TetrahedralCast, injected_rotations, make_castable, postprocess, surface_of
from kernel.casting.deformation.rotation_smoothing import face_neighbours, smooth_rotations
from kernel.casting.deformation.settings import DeformSettings
from kernel.core.limits import MAXIMUM_DEFORM_RUNS
from kernel.mesh.manifold import to_arrays, union
from kernel.mesh.plane_split import split_at_plane
from kernel.mesh.primitives import tet_volumes
from kernel.mesh.self_intersection import self_intersections

UP, DOWN = np.array([0.0, 0.0, 1.0]), np.array([0.0, 0.0, -1.0])
FIXED = DeformSettings(optimize_directions=False)


@pytest.fixture(scope="module")
def tilted_bar(box_cast):
    """``tilted_bar(degrees=30.0)``: a 40 x 6 x 6 mm bar of tetrahedra turned about y by ``degrees``."""

    def build(degrees=30.0):
        bar = box_cast((40, 6, 6), (20, 3, 3))
        turn = Rotation.from_euler("y", degrees, degrees=True).as_matrix()
        return TetrahedralCast(bar.vertices @ turn.T, bar.tets, bar.boundary_faces, bar.boundary_tets)

    return build


def _state(cast):
    vertices, faces, _ = surface_of(cast, cast.vertices)
    return CastState(vertices, faces, UP, 0.0, UP, DOWN)


def _rigid_residual(before, after):
    """RMS distance (mm) of ``after`` from the best rigid motion of ``before``."""
    a, b = before - before.mean(axis=0), after - after.mean(axis=0)
    left, _, right = np.linalg.svd(a.T @ b)
    flip = np.diag([1.0, 1.0, np.sign(np.linalg.det(left @ right))])
    return float(np.sqrt(((a @ left @ flip @ right - b) ** 2).sum(axis=1).mean()))


def test_injected_rotation_turns_a_violating_face_exactly_to_the_target(tilted_bar):
    cast = tilted_bar()
    state = _state(cast)
    rotations, needed = injected_rotations(cast, cast.vertices, state, overshoot=0.05)
    corners = cast.vertices[cast.boundary_faces]
    normals = np.cross(corners[:, 1] - corners[:, 0], corners[:, 2] - corners[:, 0])
    normals /= np.linalg.norm(normals, axis=1, keepdims=True)
    below = (corners[:, :, 2] < 0).all(axis=1)
    faulty = below & (normals @ DOWN < 0)
    assert faulty.any() and (needed[faulty] > 0).all() and (needed[~faulty & below] == 0).all()
    lone = [face for face in np.flatnonzero(faulty) if np.count_nonzero(cast.boundary_tets == cast.boundary_tets[face]) == 1]
    for face in lone[:20]:
        turned = rotations[cast.boundary_tets[face]] @ normals[face]
        assert turned @ DOWN == pytest.approx(0.05, abs=1e-9)  # N.d2 reaches the overshoot exactly
        axis = np.cross(normals[face], DOWN)
        assert turned @ axis / np.linalg.norm(axis) == pytest.approx(0.0, abs=1e-9)  # turned about N x d


def test_smoothing_keeps_a_uniform_field_and_blends_a_lone_rotation(box_cast):
    cast = box_cast((6, 6, 6), (2, 2, 2))
    neighbours = face_neighbours(cast.tets)
    uniform = np.tile(Rotation.from_euler("z", 40, degrees=True).as_matrix(), (len(cast.tets), 1, 1))
    assert smooth_rotations(uniform, neighbours, 0.2, 5) == pytest.approx(uniform, abs=1e-12)
    lone = np.tile(np.eye(3), (len(cast.tets), 1, 1))
    lone[0] = Rotation.from_euler("z", 60, degrees=True).as_matrix()
    smoothed = smooth_rotations(lone, neighbours, 0.2, 1)
    angles = np.degrees(np.linalg.norm(Rotation.from_matrix(smoothed).as_rotvec(), axis=1))
    # Eq. (8) on unit quaternions about z, (cos, sin) of the half angle: the lone
    # tetrahedron keeps 0.8 of its own and gets 0.2 of its neighbours' identity.
    half = np.radians(30.0)
    assert angles[0] == pytest.approx(2 * np.degrees(np.arctan2(0.8 * np.sin(half), 0.8 * np.cos(half) + 0.2)), abs=1e-9)
    degree = np.bincount(neighbours.ravel(), minlength=len(cast.tets))
    touching = neighbours[(neighbours == 0).any(axis=1)]
    for other in touching[touching != 0]:
        share = 0.2 / degree[other]
        identity_share = 0.8 + share * (degree[other] - 1)  # its own and its other neighbours' identity
        assert angles[other] == pytest.approx(2 * np.degrees(np.arctan2(share * np.sin(half), identity_share + share * np.cos(half))), abs=1e-9)
    untouched = np.setdiff1d(np.arange(len(cast.tets)), touching.ravel())
    assert angles[untouched] == pytest.approx(0.0, abs=1e-9)
    with pytest.raises(ValueError, match="smoothing strength"):
        smooth_rotations(lone, neighbours, 1.5, 1)


def test_the_bar_is_rotated_by_the_volume_and_skewed_by_the_surface(tilted_bar):
    """Seed 000 Fig. 8: removal directions normal to the plane, the bar tilted 30
    degrees. The volumetric deformation makes it castable nearly rigidly (same
    volume, small residual from a rigid motion); deforming the surface alone
    (gradient descent on the energy) skews it and shrinks it."""
    cast = tilted_bar()
    state = _state(cast)
    assert castability_energy(state) > 10
    result = make_castable(cast, state, settings=FIXED)
    assert result.castable and result.energy == 0.0
    assert not violating_faces(result.state).any()
    volumes = tet_volumes(result.positions, cast.tets)
    assert volumes.min() > 0 and volumes.sum() == pytest.approx(tet_volumes(cast.vertices, cast.tets).sum(), rel=0.03)
    before = state.vertices
    after = surface_of(cast, result.positions)[0]
    volumetric = _rigid_residual(before, after)
    surface_only = postprocess(state, 0.02, 300)
    skewed = _rigid_residual(before, surface_only.vertices[: len(before)])  # the cut along the plane appends vertices
    axis_before = np.linalg.svd(before - before.mean(axis=0))[2][0]
    axis_after = np.linalg.svd(after - after.mean(axis=0))[2][0]
    assert np.degrees(np.arccos(abs(axis_before @ axis_after))) > 20  # it turned
    assert volumetric < 0.4 * skewed
    assert len(self_intersections(result.state.vertices, result.state.faces)) == 0  # still a solid


def test_post_processing_slides_the_parting_line_in_the_plane_or_holds_it(tilted_bar):
    """A bar tilted 8 degrees, post-processed alone: castable either way; sliding, the
    parting line's vertices move but stay in the plane; held, they stay where they are."""
    state = _state(tilted_bar(8.0))
    vertices, faces, on_plane = split_at_plane(state.vertices, state.faces, state.plane_normal, state.plane_offset)
    assert castability_energy(state) > 0
    slid = postprocess(state, 0.02, 300)
    held = postprocess(state, 0.02, 300, hold_parting_line=True)
    for result in (slid, held):
        assert np.array_equal(result.faces, faces) and not violating_faces(result).any()
        assert len(self_intersections(result.vertices, result.faces)) == 0
    assert slid.vertices[on_plane, 2] == pytest.approx(0.0, abs=1e-12)
    assert np.abs(slid.vertices[on_plane] - vertices[on_plane]).max() > 1e-3
    assert np.array_equal(held.vertices[on_plane], vertices[on_plane])


def test_energy_of_each_run_and_the_loop_go_down(tilted_bar):
    result = make_castable(tilted_bar(), _state(tilted_bar()), settings=FIXED)
    assert result.castability_energies[-1] < 0.05 * result.castability_energies[0]
    assert result.runs >= 1 and len(result.arap_energies) == result.runs


def test_pins_stay_on_the_plane(tilted_bar):
    cast = tilted_bar()
    pins = np.flatnonzero(np.abs(cast.vertices[:, 0]) < 1.0)
    result = make_castable(cast, _state(cast), pins=pins, settings=FIXED)
    assert result.positions[pins, 2] == pytest.approx(0.0, abs=1e-9)


def test_importance_weights_keep_marked_faces_more_rigid(tilted_bar):
    """Marking the end caps once doubles their tetrahedra's weights: each cap
    comes out closer to a rigid motion of itself than without the mark."""
    cast = tilted_bar()
    state = _state(cast)
    corners = cast.vertices[cast.boundary_faces]
    normals = np.cross(corners[:, 1] - corners[:, 0], corners[:, 2] - corners[:, 0])
    axis = Rotation.from_euler("y", 30.0, degrees=True).as_matrix()[:, 0]
    caps = np.abs(normals @ axis) > 0.99 * np.linalg.norm(normals, axis=1)
    plain = make_castable(cast, state, settings=FIXED)
    weighted = make_castable(cast, state, marks=caps.astype(int), settings=FIXED)
    for end in (caps & (corners.mean(axis=1) @ axis > 0), caps & (corners.mean(axis=1) @ axis < 0)):
        region = np.unique(cast.tets[np.unique(cast.boundary_tets[end])])
        assert _rigid_residual(cast.vertices[region], weighted.positions[region]) < _rigid_residual(cast.vertices[region], plain.positions[region])


def test_linked_tori_are_reported_impossible():
    def torus():
        return manifold3d.Manifold.revolve(manifold3d.CrossSection.circle(3.0, 16).translate((10.0, 0.0)), 32)

    vertices, faces = to_arrays(union([torus(), torus().rotate((90, 0, 0)).translate((10.0, 0.0, 0.0))]))
    used = np.unique(faces)
    cast = TetrahedralCast(vertices, np.zeros((0, 4), dtype=np.int64), faces, np.zeros(len(faces), dtype=np.int64))
    with pytest.raises(ImpossibleCastError, match="linked parts"):
        make_castable(cast, CastState(vertices, faces, UP, 0.0, UP, DOWN))
    assert len(used) == len(vertices)


def test_bad_settings_name_the_rule():
    with pytest.raises(ValueError, match="smoothing_strength"):
        DeformSettings(smoothing_strength=2.0)
    with pytest.raises(ValueError, match="max_runs"):
        DeformSettings(max_runs=0)
    assert DeformSettings(max_runs=MAXIMUM_DEFORM_RUNS).max_runs == MAXIMUM_DEFORM_RUNS
    with pytest.raises(ValueError, match="max_runs = 2001: must be <= 2,000 .*MAXIMUM_DEFORM_RUNS"):
        DeformSettings(max_runs=MAXIMUM_DEFORM_RUNS + 1)


def test_the_same_tetrahedra_give_the_same_deformation(tilted_bar):
    """Repeatable given its tetrahedra: two runs on the same grid agree to the bit.
    (fTetWild's tetrahedra themselves vary between processes: kernel/casting/deformation/job.py.)"""
    first, second = (make_castable(tilted_bar(), _state(tilted_bar()), settings=DeformSettings(max_runs=8)) for _ in range(2))
    assert first.runs == second.runs and first.castability_energies == second.castability_energies
    assert np.array_equal(first.state.vertices, second.state.vertices) and np.array_equal(first.positions, second.positions)
