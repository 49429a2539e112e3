"""Tests of ``fabkernel ribs``: a shell file to reinforced solids, pictures and a report."""

from __future__ import annotations

import json

import numpy as np
import pytest
import trimesh

from kernel.cli.app import main
from kernel.cli.ribs import parse_load, parse_support
from kernel.samples import shells as shell_samples

SHELF_SUPPORTS = ["--support", "plane:0,0,0,1,0,0,0.01", "--support", "plane:80,0,0,1,0,0,0.01"]
SHELF_SIZES = ["--shell-thickness", "0.5", "--max-thickness", "4", "--cell-size", "10"]


@pytest.fixture(scope="module")
def shelf_file(tmp_path_factory):
    problem = shell_samples.shelf(resolution=0.4)
    path = tmp_path_factory.mktemp("shelf") / "shelf.stl"
    trimesh.Trimesh(problem.vertices, problem.faces, process=False).export(path)
    return path


def test_ribs_writes_solids_pictures_and_a_report(shelf_file, capsys):
    out = shelf_file.parent
    status = main(["ribs", str(shelf_file), *SHELF_SUPPORTS, "--load", "area:0.0066,0,0,-1", *SHELF_SIZES,
                   "-o", str(out / "shelf_ribs.stl"), "-o", str(out / "shelf_ribs.3mf")])
    assert status == 0
    printed = capsys.readouterr().out
    for name in ("shelf_ribs.stl", "shelf_ribs.3mf", "shelf_ribs_design.png", "shelf_ribs_volume.png",
                 "shelf_ribs_field.png", "shelf_ribs_report.json"):
        assert (out / name).is_file() and name in printed
    report = json.loads((out / "shelf_ribs_report.json").read_text())
    assert report["largest_stress_over_allowed"] <= 1 + 1e-6 and report["overloaded_blocks"] == 0
    assert report["rib_volume_mm3"] > 0 and report["shell_volume_mm3"] == pytest.approx(0.5 * 80 * 38)
    solid = trimesh.load(out / "shelf_ribs.3mf", force="mesh", process=False)
    assert solid.is_watertight
    # By default nothing is thinner than one nozzle line: the ribs raised to 0.4 mm walls weigh more than
    # the design (whose thinnest ribs are micrometres wide).
    assert report["min_feature_mm"] == 0.4
    assert solid.volume == pytest.approx(report["mesh_volume_mm3"], rel=1e-9)
    assert solid.volume > 1.05 * (report["rib_volume_mm3"] + report["shell_volume_mm3"])
    added = report["added_by_min_feature_mm3"]
    assert added == pytest.approx(solid.volume - report["rib_volume_mm3"] - report["shell_volume_mm3"], rel=1e-9)
    assert f"the 0.4 mm minimum wall adds {added:.4g} mm^3" in printed
    assert ("outweigh the optimized ribs" in printed) == (added > report["rib_volume_mm3"])
    assert report["placement"] == "standing"  # the shelf's ribs work in bending
    assert solid.bounds[0][2] == pytest.approx(0.0, abs=1e-9)


def test_centered_ribs_reach_beyond_the_back_face(shelf_file, capsys):
    out = shelf_file.parent / "centered"
    out.mkdir()
    status = main(["ribs", str(shelf_file), *SHELF_SUPPORTS, "--load", "area:0.0066,0,0,-1", *SHELF_SIZES,
                   "--placement", "centered", "--min-feature", "0", "-o", str(out / "shelf_ribs.3mf")])
    assert status == 0
    assert "minimum wall" not in capsys.readouterr().out
    report = json.loads((out / "shelf_ribs_report.json").read_text())
    solid = trimesh.load(out / "shelf_ribs.3mf", force="mesh", process=False)
    assert report["placement"] == "centered" and solid.is_watertight
    assert solid.bounds[0][2] < -0.1 and solid.bounds[1][2] > 0.5 + 0.1
    # At --min-feature 0 the solid is the design as optimized.
    assert solid.volume == pytest.approx(report["rib_volume_mm3"] + report["shell_volume_mm3"], rel=0.02)


def test_selectors_pick_what_they_say(shelf_file):
    mesh = trimesh.load(shelf_file, process=True)
    vertices, faces = np.asarray(mesh.vertices), np.asarray(mesh.faces)
    ends = parse_support("plane:0,0,0,1,0,0,0.01", vertices, faces)
    assert np.allclose(vertices[ends, 0], 0)
    assert len(parse_support("boundary", vertices, faces)) == len(parse_support("loop:40,19,0", vertices, faces))
    assert parse_load("area:0.01,0,0,-1", vertices, faces).sum(axis=0)[2] == pytest.approx(-0.01 * 80 * 38)
    assert parse_load("point:80,19,0,0,0,-5", vertices, faces).sum(axis=0)[2] == -5
    assert parse_load("gravity:1240,2", vertices, faces).sum(axis=0)[2] < 0


@pytest.mark.parametrize("arguments, message", [
    (["--support", "edge:1"], "support"),
    (["--support", "plane:0,0,0,1,0,0"], "7 finite numbers"),
    ([*SHELF_SUPPORTS, "--load", "wind:3"], "load"),
    (["--support", "plane:0,0,0,1,0,0,0.01"], "supports"),  # one line of supports: a mechanism
    ([*SHELF_SUPPORTS, "-o", "out.obj"], "unknown format"),
])
def test_bad_arguments_exit_2_with_the_rule(shelf_file, capsys, arguments, message, tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    status = main(["ribs", str(shelf_file), "--load", "area:0.0066,0,0,-1", *SHELF_SIZES, *arguments])
    assert status == 2
    assert message in capsys.readouterr().err


def test_unknown_placement_exits_2_with_the_choices(shelf_file, capsys):
    with pytest.raises(SystemExit) as exited:
        main(["ribs", str(shelf_file), *SHELF_SUPPORTS, *SHELF_SIZES, "--placement", "below"])
    assert exited.value.code == 2
    assert "standing" in capsys.readouterr().err
