"""Export: STEP/BREP round trips, STL watertightness, and no partial files."""

from __future__ import annotations

import build123d as bd
import pytest
import trimesh

from kernel.brep.export import PREVIOUS_SUFFIX, TEMPORARY_SUFFIX, ExportError, all_or_none, atomic_write, read_step_bodies, write_bodies
from kernel.print_in_place.joint_solids import BallSocket, Hinge, Slider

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


def _failing_writer(path):
    path.write_bytes(b"partial")
    raise RuntimeError("disk full")


def test_failed_export_leaves_no_file_and_keeps_the_old_one(tmp_path):
    target = tmp_path / "part.step"
    with pytest.raises(ExportError, match="disk full"):
        atomic_write(target, _failing_writer)
    assert list(tmp_path.iterdir()) == []
    target.write_text("old")
    with pytest.raises(ExportError):
        atomic_write(target, _failing_writer)
    assert target.read_text() == "old"
    assert list(tmp_path.iterdir()) == [target]


def test_writer_that_reports_failure_leaves_nothing(tmp_path):
    with pytest.raises(ExportError, match="produced nothing"):
        atomic_write(tmp_path / "part.stl", lambda path: False)
    assert list(tmp_path.iterdir()) == []


def test_written_files_get_the_usual_permissions(tmp_path):
    import os

    mask = os.umask(0o022)
    try:
        path = atomic_write(tmp_path / "part.txt", lambda temporary: temporary.write_text("x"))
    finally:
        os.umask(mask)
    assert path.stat().st_mode & 0o777 == 0o644


def test_an_interrupted_writer_leaves_no_temporary(tmp_path):
    def interrupted(path):
        path.write_bytes(b"partial")
        raise KeyboardInterrupt

    with pytest.raises(KeyboardInterrupt):
        atomic_write(tmp_path / "part.stl", interrupted)
    assert list(tmp_path.iterdir()) == []


def test_temporaries_never_look_like_output(tmp_path):
    seen = []
    atomic_write(tmp_path / "part.stl", lambda temporary: seen.append(temporary) or temporary.write_text("x"))
    assert seen[0].name.startswith(".part.stl.") and seen[0].name.endswith(TEMPORARY_SUFFIX)
    assert seen[0].parent == tmp_path and not seen[0].exists()


@pytest.mark.parametrize("failure", [RuntimeError("disk full"), KeyboardInterrupt()])
def test_a_failed_group_leaves_none_of_its_files_nor_the_folder_it_made(tmp_path, failure):
    folder = tmp_path / "out"
    with pytest.raises(type(failure)):
        with all_or_none([folder]):
            atomic_write(folder / "half_1.stl", lambda temporary: temporary.write_text("one"))
            with all_or_none():
                atomic_write(folder / "half_2.stl", lambda temporary: temporary.write_text("two"))
            raise failure
    assert list(tmp_path.iterdir()) == []


def test_a_finished_group_keeps_its_files_in_order(tmp_path):
    with all_or_none([tmp_path / "out"]) as written:
        for name in ("b.json", "a.png"):
            atomic_write(tmp_path / "out" / name, lambda temporary: temporary.write_text(name))
    assert written == [tmp_path / "out" / "b.json", tmp_path / "out" / "a.png"]
    assert sorted(path.name for path in (tmp_path / "out").iterdir()) == ["a.png", "b.json"]


@pytest.mark.parametrize("failure", [RuntimeError("disk full"), KeyboardInterrupt()])
def test_a_failed_group_puts_back_the_files_it_replaced(tmp_path, failure):
    """--force replaces files one by one: a later failure restores the earlier ones, byte for byte."""
    (tmp_path / "report.json").write_text("the earlier report")
    with pytest.raises(type(failure)):
        with all_or_none():
            atomic_write(tmp_path / "report.json", lambda temporary: temporary.write_text("the new report"))
            atomic_write(tmp_path / "picture.png", lambda temporary: temporary.write_text("new"))
            raise failure
    assert sorted(path.name for path in tmp_path.iterdir()) == ["report.json"]
    assert (tmp_path / "report.json").read_text() == "the earlier report"


def test_a_finished_group_drops_the_copies_of_the_files_it_replaced(tmp_path):
    (tmp_path / "report.json").write_text("the earlier report")
    with all_or_none():
        atomic_write(tmp_path / "report.json", lambda temporary: temporary.write_text("the new report"))
        assert any(path.name.endswith(PREVIOUS_SUFFIX) for path in tmp_path.iterdir())  # kept while the group runs
    assert [path.name for path in tmp_path.iterdir()] == ["report.json"]
    assert (tmp_path / "report.json").read_text() == "the new report"


@pytest.mark.parametrize("name", ["empty.step", "empty.brep", "empty.stl"])
def test_no_bodies_is_refused_before_a_file_is_made(tmp_path, name):
    with pytest.raises(ValueError, match="bodies = {}: nothing to write"):
        write_bodies(tmp_path / name, {}, "hinge")
    assert list(tmp_path.iterdir()) == []
