"""The castability report and ``fabkernel analyze``: figures, and bad input refused."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest
import trimesh

from kernel.casting.analysis.report import analyze, candidate_directions
from kernel.cli.app import main


def test_a_box_cut_at_half_height_is_castable_with_its_side_walls_at_zero_draft():
    box = trimesh.creation.box(extents=(2, 3, 4))
    result, report = analyze(box.vertices, box.faces, plane=(0, 0, 1, 0.0), directions=np.eye(3))
    assert report["energy"] == 0.0 and report["castable"] and report["violating_faces"] == 0
    assert report["minimum_draft_degrees"] == pytest.approx(0.0, abs=1e-6)
    assert len(report["castable_directions"]) == 3
    assert result.state.direction_1 == pytest.approx([0, 0, 1], abs=1e-4)


def test_candidate_directions_hold_the_principal_axes_and_face_normals():
    box = trimesh.creation.box(extents=(5.0, 1.0, 0.2))
    directions = candidate_directions(box.vertices, box.faces)
    assert abs(directions[0] @ (1, 0, 0)) > 0.99
    assert np.linalg.norm(directions, axis=1) == pytest.approx(1.0)
    for axis in np.eye(3):  # the box's face normals, each once (+-pairs merged)
        assert (np.abs(directions @ axis) > 1 - 1e-9).sum() == 1
    assert len(np.unique(np.round(directions, 6), axis=0)) == len(directions)


def test_analyze_command_writes_the_report(tmp_path, capsys):
    mesh = tmp_path / "box.stl"
    trimesh.creation.box(extents=(1, 1, 1)).export(mesh)
    report_path = tmp_path / "box.json"
    assert main(["analyze", str(mesh), "--plane", "0,0,1,0", "--direction", "0,0,1", "-o", str(report_path)]) == 0
    report = json.loads(report_path.read_text())
    assert report["faces"] == 12 and report["energy"] == 0.0 and report["directions_tested"] == 1
    assert "energy 0" in capsys.readouterr().out
    for picture in ("box_removability.png", "box_gauss_sphere.png"):
        assert (tmp_path / picture).read_bytes()[:4] == b"\x89PNG"


def _open_box(path: Path) -> Path:
    box = trimesh.creation.box()
    trimesh.Trimesh(box.vertices, box.faces[2:], process=False).export(path)
    return path


def _non_manifold(path: Path) -> Path:
    first, second = trimesh.creation.box(), trimesh.creation.box()
    second.apply_translation((1.0, 1.0, 0.0))
    trimesh.util.concatenate([first, second]).export(path)
    return path


def _inverted(path: Path) -> Path:
    box = trimesh.creation.box()
    trimesh.Trimesh(box.vertices, box.faces[:, ::-1], process=False).export(path)
    return path


def _with_nan(path: Path) -> Path:
    path.write_text("v 0 0 0\nv 1 0 0\nv nan 1 0\nv 0 0 1\nf 1 2 3\nf 1 2 4\nf 2 3 4\nf 1 3 4\n")
    return path


def _empty(path: Path) -> Path:
    path.write_text("")
    return path


BAD_MESHES = [
    ("open.stl", _open_box, "not closed"),
    ("edge.off", _non_manifold, "not manifold"),
    ("inverted.stl", _inverted, "inverted"),
    ("nan.obj", _with_nan, "NaN"),
    ("empty.obj", _empty, "empty"),
    ("points.xyz", _empty, "unknown format"),
]


@pytest.mark.parametrize("name, make, message", BAD_MESHES, ids=[name for name, _, _ in BAD_MESHES])
def test_bad_meshes_exit_2_with_a_clear_message_and_no_report(tmp_path, capsys, name, make, message):
    source = tmp_path / "in"
    source.mkdir()
    mesh = make(source / name)
    report = tmp_path / "report.json"
    assert main(["analyze", str(mesh), "--plane", "0,0,1,0", "-o", str(report)]) == 2
    assert message in capsys.readouterr().err
    assert not report.exists() and [path.name for path in tmp_path.iterdir()] == ["in"]


def test_bad_plane_is_refused(tmp_path, capsys):
    with pytest.raises(SystemExit) as exited:
        main(["analyze", str(tmp_path / "x.obj"), "--plane", "0,0,1"])
    assert exited.value.code == 2
    assert "plane = '0,0,1': must be 4 comma-separated finite numbers" in capsys.readouterr().err


def test_spot_analysis_runs_on_the_real_mesh(tmp_path, shared_mesh):
    from kernel.mesh.io import read_mesh

    spot = read_mesh(shared_mesh("spot", "spot_low_resolution.obj"))
    _, report = analyze(spot.vertices, spot.faces, directions=np.eye(3))
    assert 0.0 <= report["violating_area_fraction"] < 0.5
    assert report["energy"] >= 0.0 and report["directions_tested"] == 3
