"""Export: STEP/BREP round trips, STL watertightness, refusals before any file is made."""

from __future__ import annotations

import build123d as bd
import pytest
import trimesh

from kernel.brep.export import read_step_bodies, write_bodies
from kernel.print_in_place.parameters import BallSocket, Hinge, Slider

JOINTS = {
    "hinge": Hinge(min_angle=-90, max_angle=90),
    "ball_socket": BallSocket(),
    "slider": Slider(),
}


@pytest.fixture(scope="module")
def built():
    return {name: joint.build() for name, joint in JOINTS.items()}


@pytest.mark.parametrize("name", JOINTS)
def test_step_round_trip_keeps_two_named_valid_solids_and_their_volumes(tmp_path, built, name):
    result = built[name]
    path = tmp_path / f"{name}.step"
    assert write_bodies(path, result.bodies(), name) == [path]
    bodies = read_step_bodies(path)
    assert sorted(bodies) == ["A", "B"]
    for label, original in result.bodies().items():
        assert bodies[label].is_valid
        assert bodies[label].volume == pytest.approx(original.volume, rel=1e-6)


@pytest.mark.parametrize("name", JOINTS)
def test_brep_round_trip_keeps_both_solids(tmp_path, built, name):
    result = built[name]
    path = tmp_path / f"{name}.brep"
    write_bodies(path, result.bodies(), name)
    solids = bd.import_brep(path).solids()
    assert sorted(solid.volume for solid in solids) == pytest.approx(
        sorted(body.volume for body in result.bodies().values()), rel=1e-9
    )


@pytest.mark.parametrize("name", JOINTS)
def test_stl_holds_both_bodies_watertight(tmp_path, built, name):
    result = built[name]
    combined = write_bodies(tmp_path / f"{name}.stl", result.bodies(), name)
    split = write_bodies(tmp_path / f"{name}.stl", result.bodies(), name, split_stl=True)
    assert [path.name for path in split] == [f"{name}_A.stl", f"{name}_B.stl"]
    for path, body in zip(split, (result.part_a, result.part_b)):
        mesh = trimesh.load_mesh(path)
        assert mesh.is_watertight
        assert mesh.volume == pytest.approx(body.volume, rel=5e-3)
    both = trimesh.load_mesh(combined[0])
    assert len(both.split(only_watertight=True)) == 2
    assert both.volume == pytest.approx(result.part_a.volume + result.part_b.volume, rel=5e-3)


def test_unknown_suffix_is_refused_before_writing(tmp_path, built):
    with pytest.raises(ValueError, match="unknown format '.obj'"):
        write_bodies(tmp_path / "hinge.obj", built["hinge"].bodies(), "hinge")
    assert list(tmp_path.iterdir()) == []


@pytest.mark.parametrize("name", ["empty.step", "empty.brep", "empty.stl"])
def test_no_bodies_is_refused_before_a_file_is_made(tmp_path, name):
    with pytest.raises(ValueError, match="bodies = {}: nothing to write"):
        write_bodies(tmp_path / name, {}, "hinge")
    assert list(tmp_path.iterdir()) == []
