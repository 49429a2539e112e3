"""The exact mode on parts (seed 002 §4.2): kernel.casting.analysis.exact.candidates."""

from __future__ import annotations

import numpy as np
import pytest
import trimesh
from conftest import shared_mesh_path

from kernel.casting.analysis.exact.candidates import exact_arrangement, exact_candidate_directions, exact_castable_directions
from kernel.casting.analysis.exact.sphere import canonical
from kernel.casting.analysis.visibility import DirectionTester
from kernel.mesh.io import read_mesh


def _same_directions(first: np.ndarray, second: np.ndarray, tolerance: float = 1e-12) -> bool:
    """Equal as sets of unit vectors (each of one within ``tolerance`` of one of the other)."""
    gaps = np.linalg.norm(first[:, None, :] - second[None, :, :], axis=2)
    return len(first) == len(second) and (gaps.min(axis=1) <= tolerance).all() and (gaps.min(axis=0) <= tolerance).all()


@pytest.fixture(scope="module")
def linked_rings() -> trimesh.Trimesh:
    """Two interlocked rings (major radius 2, tube radius 0.5, 1 mm apart): each is castable
    only near its own axis and the axes are square, so no direction casts both."""
    first = trimesh.creation.torus(2.0, 0.5, 12, 6)
    second = trimesh.creation.torus(2.0, 0.5, 12, 6)
    second.apply_transform(trimesh.transformations.rotation_matrix(np.pi / 2, (1, 0, 0)))
    second.apply_translation((2.0, 0.0, 0.0))
    assert np.linalg.norm(first.vertices[:, None] - second.vertices[None], axis=2).min() > 0.9
    return trimesh.util.concatenate([first, second])

def test_side_undercut_exact_mode_finds_the_slot_directions_and_not_the_vertical(notched_cube):
    vertices, faces = notched_cube.vertices, notched_cube.faces
    candidates, castable = exact_castable_directions(vertices, faces)
    assert castable.any()
    assert not DirectionTester(vertices, faces).is_castable((0, 0, 1))
    found = candidates[castable]
    assert np.abs(found[:, 2]).max() < 0.5  # nothing near the vertical
    # Castable pulls are horizontal, or run along the slot (x = 0) rising at most its
    # height over the cube's depth, 1 in 3; the exact mode finds that limit exactly.
    horizontal, along_slot = np.abs(found[:, 2]) < 1e-9, np.abs(found[:, 0]) < 1e-9
    assert (horizontal | along_slot).all()
    assert np.max(np.abs(found[along_slot, 2] / found[along_slot, 1])) == pytest.approx(1 / 3, abs=1e-9)

def test_linked_rings_have_no_castable_candidate(linked_rings):
    vertices, faces = linked_rings.vertices, linked_rings.faces
    candidates, castable = exact_castable_directions(vertices, faces)
    assert not castable.any()
    # Without pruning, no vertex of any region is castable either.
    unpruned = exact_arrangement(vertices, faces, prune=False)
    assert len(unpruned.vertices) > 100
    assert not DirectionTester(vertices, faces).castable_directions(unpruned.vertices).any()


def _parts_to_sample() -> list:
    torus = trimesh.creation.torus(1.0, 0.5, 12, 8)  # castable near its axis
    parts = [pytest.param(torus, 1, id="low-poly torus")]
    # 1654 faces, not castable in any sampled direction (test_parting); exact mode proves it.
    parts.append(pytest.param(read_mesh(shared_mesh_path("spot", "spot_low_resolution.obj")), 0, id="spot_low_resolution.obj"))
    return parts


@pytest.mark.parametrize("part, sampled_at_least", _parts_to_sample())
def test_exact_mode_finds_a_castable_direction_whenever_random_sampling_does(part, sampled_at_least):
    vertices, faces = part.vertices, part.faces
    sampled = DirectionTester(vertices, faces).castable_directions(np.random.default_rng(2026).normal(size=(1000, 3)))
    assert sampled.sum() >= sampled_at_least
    candidates, castable = exact_castable_directions(vertices, faces)
    assert castable.any() == sampled.any()
    assert np.linalg.norm(candidates, axis=1) == pytest.approx(1.0, abs=1e-12)
    assert (canonical(candidates) == candidates).all()


def test_candidates_are_distinct_canonical_directions_hull_vertices_first(notched_cube):
    vertices, faces = notched_cube.vertices, notched_cube.faces
    candidates = exact_candidate_directions(vertices, faces)
    arrangement = exact_arrangement(vertices, faces)
    assert candidates[: len(arrangement.vertices)] == pytest.approx(arrangement.vertices)
    gaps = np.linalg.norm(candidates[:, None] - candidates[None], axis=2) + np.eye(len(candidates))
    assert gaps.min() > 1e-9
    assert (canonical(candidates) == candidates).all()


def test_stop_at_first_stops_after_the_first_castable_batch(notched_cube):
    vertices, faces = notched_cube.vertices, notched_cube.faces
    candidates, castable = exact_castable_directions(vertices, faces, stop_at_first=True, batch=1)
    assert castable[-1] and not castable[:-1].any()


def test_progress_reports_done_total_and_message(notched_cube):
    calls = []
    exact_castable_directions(notched_cube.vertices, notched_cube.faces, progress=lambda *call: calls.append(call))
    assert calls
    for done, total, message in calls:
        assert isinstance(done, int) and isinstance(total, int) and 0 <= done <= total and isinstance(message, str)


# --- refusals ----------------------------------------------------------------------------


def test_more_faces_than_max_faces_is_refused(notched_cube):
    with pytest.raises(ValueError, match=f"{len(notched_cube.faces)} faces"):
        exact_candidate_directions(notched_cube.vertices, notched_cube.faces, max_faces=10)
    dense = trimesh.creation.icosphere(subdivisions=5)  # 20480 faces, over the default 5000
    with pytest.raises(ValueError, match="20480 faces.*up to a few thousand faces"):
        exact_castable_directions(dense.vertices, dense.faces)


@pytest.mark.parametrize(
    "arguments, match",
    [
        ({"faces": np.zeros((2, 4), dtype=int)}, "faces"),
        ({"faces": np.array([[0, 1, 99]])}, "faces = .*must index the"),
        ({"max_faces": 0}, "max_faces"),
        ({"batch": 0}, "batch"),
    ],
)
def test_malformed_arguments_are_refused(notched_cube, arguments, match):
    call = {"vertices": notched_cube.vertices, "faces": notched_cube.faces, **arguments}
    with pytest.raises(ValueError, match=match):
        exact_castable_directions(**call)
