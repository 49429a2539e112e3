"""Volumetric ARAP: the rest pose is a fixed point, rigid motions are recovered,
the energy never increases, pins stay on the plane."""

from __future__ import annotations

import os
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
from scipy.spatial.transform import Rotation

from kernel.casting.deformation.arap import ARAPSolver, best_rotations, cotangent_weights
from kernel.casting.deformation.deform import arap_run
from kernel.mesh.primitives import tet_volumes

PLANE_FRAME = np.eye(3)


def _solver(cast, pins=()):
    return ARAPSolver(cast.vertices, cast.tets, cotangent_weights(cast.vertices, cast.tets), PLANE_FRAME, 0.0, np.array(pins, dtype=np.int64))


def test_cotangent_weights_of_a_regular_tetrahedron():
    """Every dihedral angle is acos(1/3): w = l cot(theta) / 6 = l / (6 sqrt(8))."""
    vertices = np.array([[1, 1, 1], [1, -1, -1], [-1, 1, -1], [-1, -1, 1]], dtype=float)
    tets = np.array([[0, 1, 2, 3]])
    if tet_volumes(vertices, tets)[0] < 0:
        tets = tets[:, [1, 0, 2, 3]]
    length = np.sqrt(8.0)
    assert cotangent_weights(vertices, tets) == pytest.approx(np.full((1, 6), length / (6 * np.sqrt(8.0))))


def test_best_rotations_recover_rotations_and_never_reflect():
    rotations = Rotation.random(50, random_state=3).as_matrix()
    assert best_rotations(np.transpose(rotations, (0, 2, 1))) == pytest.approx(rotations, abs=1e-12)
    reflections = np.tile(np.diag([1.0, 1.0, -1.0]), (4, 1, 1))
    found = best_rotations(reflections)
    assert np.linalg.det(found) == pytest.approx(np.ones(4))


def _svd_rotations(covariances):
    """The paper's local step (eq. 6-7): R = V U^T, U's last column flipped where det < 0."""
    left, _, right_t = np.linalg.svd(covariances)
    flip = np.where(np.linalg.det(np.transpose(right_t, (0, 2, 1)) @ np.transpose(left, (0, 2, 1))) < 0, -1.0, 1.0)
    left = left * np.stack([np.ones_like(flip), np.ones_like(flip), flip], axis=1)[:, None, :]
    return np.transpose(right_t, (0, 2, 1)) @ np.transpose(left, (0, 2, 1))


def test_best_rotations_reach_the_svd_optimum_with_the_reflection_fix():
    """Horn's quaternion method finds the rotation of the SVD with the reflection fix:
    the same tr(R S) on random, reflecting and nearly singular covariances."""
    generator = np.random.default_rng(7)
    covariances = generator.normal(size=(400, 3, 3))
    covariances[100:200] *= np.array([1.0, 1.0, -1.0])  # many with det < 0
    covariances[200:300, :, 2] = 1e-9 * generator.normal(size=(100, 3))  # nearly rank 2
    found = best_rotations(covariances)
    assert np.linalg.det(found) == pytest.approx(np.ones(len(found)), abs=1e-12)
    assert np.abs(np.transpose(found, (0, 2, 1)) @ found - np.eye(3)).max() < 1e-12
    reached = np.einsum("tij,tji->t", found, covariances)
    optimum = np.einsum("tij,tji->t", _svd_rotations(covariances), covariances)
    assert reached == pytest.approx(optimum, rel=1e-12, abs=1e-12)


def test_one_iteration_from_rest_changes_nothing(box_cast):
    cast = box_cast((12, 6, 4), (3, 2, 2))
    solver = _solver(cast)
    identity = np.tile(np.eye(3), (len(cast.tets), 1, 1))
    moved = solver.global_step(identity)
    rotations = solver.local_step(moved)
    assert moved == pytest.approx(cast.vertices, abs=1e-10)
    assert solver.energy(moved, rotations) == pytest.approx(0.0, abs=1e-18)


def test_a_rigidly_rotated_rest_pose_is_recovered_as_that_rotation(box_cast):
    cast = box_cast((12, 6, 4), (3, 2, 2))
    solver = _solver(cast)
    turn = Rotation.from_euler("xyz", [20, -35, 50], degrees=True).as_matrix()
    posed = cast.vertices @ turn.T + (3.0, -1.0, 2.0)
    rotations = solver.local_step(posed)
    assert rotations == pytest.approx(np.tile(turn, (len(cast.tets), 1, 1)), abs=1e-10)
    assert solver.energy(posed, rotations) == pytest.approx(0.0, abs=1e-18)


def test_energy_never_increases_within_a_run_with_pins(box_cast):
    """Pinning a corner region to a plane it is off: the run's energy only falls,
    the pins end on the plane, and every tetrahedron stays positive."""
    cast = box_cast((20, 6, 6), (6, 2, 2), centre=(0.0, 0.0, 3.0))
    pins = np.flatnonzero(cast.vertices[:, 0] > 9.9)
    solver = _solver(cast, pins)
    positions, energies = arap_run(solver, cast.vertices, iterations=40, progress=0.0)
    assert all(later <= earlier * (1 + 1e-12) for earlier, later in zip(energies, energies[1:]))
    assert positions[pins, 2] == pytest.approx(0.0, abs=1e-9)
    assert tet_volumes(positions, cast.tets).min() > 0


_ENERGY_OF_A_BENT_BOX = """
import numpy as np
from scipy.spatial.transform import Rotation
from kernel.casting.deformation.arap import ARAPSolver, cotangent_weights
from tet_grids import box_cast
cast = box_cast((20, 6, 6), (12, 4, 4))
solver = ARAPSolver(cast.vertices, cast.tets, cotangent_weights(cast.vertices, cast.tets), np.eye(3), 0.0, np.array([], dtype=np.int64))
generator = np.random.default_rng(11)
positions = cast.vertices + 0.3 * generator.normal(size=cast.vertices.shape)
rotations = Rotation.random(len(cast.tets), random_state=5).as_matrix()
print(solver.energy(positions, rotations).hex())
"""


def test_the_energy_is_the_same_bit_for_bit_in_fresh_processes_on_any_number_of_threads():
    """Issue 20: a parallel reduction's last bits varied between processes and flipped stop tests.
    The same positions and rotations give the same float in processes on 1 and 2 numba threads."""
    tests = Path(__file__).resolve().parents[2]
    path = os.pathsep.join([str(tests.parent), str(tests)])
    found = [
        subprocess.run([sys.executable, "-c", _ENERGY_OF_A_BENT_BOX], capture_output=True, text=True, check=True, cwd=tests,
                       env=dict(os.environ, PYTHONPATH=path, NUMBA_NUM_THREADS=str(threads))).stdout.strip()
        for threads in (1, 2)
    ]
    assert found[0] == found[1] and float.fromhex(found[0]) > 0
