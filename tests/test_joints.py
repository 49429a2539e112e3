"""The joints end to end through their façade, :mod:`kernel.joints`, only.

A small hinge and a small ball-and-socket: two valid solids each, at least
the clearance apart (OCCT distance query), free of each other at sampled
poses of their motion, and written to STEP and STL that read back (build123d,
trimesh) with the bodies' volumes.
"""

from __future__ import annotations

import build123d as bd
import numpy as np
import pytest
import trimesh

import kernel.joints as joints
from kernel.joints import BallSocket, Hinge, interferes, minimum_distance, write_joint

DISTANCE_TOLERANCE = 1e-6
"""mm: what the OCCT distance query may fall short of the clearance by."""

STL_VOLUME_SHARE = 0.02
"""The STL's volume may differ from the exact one by this share: the tessellation's chords cut the curved faces."""

JOINTS = {
    "hinge": Hinge(radius=3.0, length=14.0, clearance=0.3, min_angle=-60.0, max_angle=60.0, leaf_width=8.0, leaf_thickness=1.5),
    "ball_socket": BallSocket(radius=4.0, pin_length=8.0, clearance=0.3),
}


@pytest.fixture(scope="module", params=list(JOINTS))
def built(request):
    joint = JOINTS[request.param]
    return request.param, joint, joint.build()


def test_the_facade_lists_what_it_exports():
    assert set(joints.__all__) <= set(vars(joints))
    assert {"Hinge", "BallSocket", "Slider", "JOINT_TYPES", "place_joint", "join_parts", "minimum_distance", "write_joint"} <= set(joints.__all__)


def test_both_bodies_are_valid_solids_at_least_the_clearance_apart(built):
    _, joint, result = built
    for body in (result.part_a, result.part_b):
        assert body.is_valid and len(body.solids()) == 1 and body.volume > 0
    assert minimum_distance(result.part_a, result.part_b) >= joint.clearance - DISTANCE_TOLERANCE


def test_the_bodies_never_interfere_over_the_motion_range(built):
    _, _, result = built
    for value in np.linspace(result.motion.lower, result.motion.upper, 7):
        assert not interferes(result.part_a, result.pose_b(value)), f"interference at {value:.2f} {result.motion.unit}"


def test_step_and_stl_read_back_with_the_volumes(built, tmp_path):
    name, joint, result = built
    volumes = {body: solid.volume for body, solid in result.bodies().items()}
    step, = write_joint(tmp_path / f"{name}.step", name, joint, result)
    stl, = write_joint(tmp_path / f"{name}.stl", name, joint, result)
    solids = bd.import_step(step).solids()
    assert len(solids) == 2 and all(solid.is_valid for solid in solids)
    assert sorted(solid.volume for solid in solids) == pytest.approx(sorted(volumes.values()), rel=1e-6)
    mesh = trimesh.load_mesh(stl)
    assert mesh.is_watertight
    assert mesh.volume == pytest.approx(sum(volumes.values()), rel=STL_VOLUME_SHARE)
