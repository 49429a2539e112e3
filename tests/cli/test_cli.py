"""The fabkernel command line: joints to files, help, errors, the demo."""

from __future__ import annotations

import contextlib
import os
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
import trimesh

from kernel.brep.export import read_step_bodies
from kernel.cli.app import main
from kernel.print_in_place.parameters import Hinge

ROOT = Path(__file__).resolve().parents[2]


def test_hinge_command_writes_every_requested_format(tmp_path):
    outputs = [tmp_path / name for name in ("hinge.step", "hinge.stl", "hinge.brep", "hinge.scad")]
    arguments = ["joint", "hinge", "--radius", "5", "--length", "40", "--clearance", "0.3", "--min-angle", "-90", "--max-angle", "90"]
    for path in outputs:
        arguments += ["-o", str(path)]
    assert main(arguments) == 0
    assert all(path.stat().st_size > 0 for path in outputs)
    bodies = read_step_bodies(outputs[0])
    expected = Hinge(radius=5, length=40, clearance=0.3, min_angle=-90, max_angle=90).build()
    assert bodies["A"].volume == pytest.approx(expected.part_a.volume, rel=1e-6)
    scad = outputs[3].read_text()
    assert "min_angle = -90.0;" in scad and "radius = 5.0;" in scad


def test_split_writes_one_stl_per_body(tmp_path):
    assert main(["joint", "slider", "-o", str(tmp_path / "slider.stl"), "--split"]) == 0
    assert sorted(path.name for path in tmp_path.iterdir()) == ["slider_A.stl", "slider_B.stl"]


@pytest.mark.parametrize(
    "command, shown",
    [
        (["analyze"], "--exact"),
        (["castable"], "--suggest-pins"),
        (["mold"], "--shrinkage VALUE scale of the cavity for the material's shrinkage [%] (default: 0.0)"),
        (["demo"], "--output"),
    ],
)
def test_every_command_has_help(command, shown, capsys, monkeypatch):
    monkeypatch.setenv("COLUMNS", "200")
    with pytest.raises(SystemExit) as exited:
        main([*command, "--help"])
    assert exited.value.code == 0
    assert shown in " ".join(capsys.readouterr().out.split())


@pytest.mark.parametrize("command", ["hinge", "ball-socket", "slider"])
def test_help_lists_parameters_with_units_and_defaults(command, capsys, monkeypatch):
    monkeypatch.setenv("COLUMNS", "200")
    with pytest.raises(SystemExit) as exited:
        main(["joint", command, "--help"])
    assert exited.value.code == 0
    text = capsys.readouterr().out
    assert "--clearance" in text and "[c, mm] (default: 0.3)" in text
    assert ("deg]" in text) == (command != "slider")  # angles where the joint has them


@pytest.mark.parametrize(
    "arguments, message",
    [
        (["joint", "hinge", "--clearance", "0"], "clearance = 0.0: must be > 0"),
        (["joint", "hinge", "--min-angle", "40", "--max-angle", "20"], "max_angle = 20.0: must be > min_angle"),
        (["joint", "hinge", "--radius", "nan"], "radius = nan: must be a finite number"),
        (["joint", "ball-socket", "--radius", "1.5", "--clearance", "0.5", "--pin-length", "3"], "radius = 1.5: too small for pin plus clearance"),
        (["joint", "slider", "--width", "3"], "width = 3.0: too small for pin plus clearance"),
    ],
)
def test_bad_parameters_exit_2_with_the_rule_and_write_nothing(tmp_path, capsys, arguments, message):
    status = main([*arguments, "-o", str(tmp_path / "out.step"), "-o", str(tmp_path / "out.stl")])
    assert status == 2
    assert message in capsys.readouterr().err
    assert list(tmp_path.iterdir()) == []


def test_a_string_where_a_number_belongs_exits_2(tmp_path, capsys):
    with pytest.raises(SystemExit) as exited:
        main(["joint", "hinge", "--radius", "five", "-o", str(tmp_path / "out.step")])
    assert exited.value.code == 2
    assert "radius = 'five': must be a number" in capsys.readouterr().err
    assert list(tmp_path.iterdir()) == []


def test_unknown_output_format_exits_2_before_building(tmp_path, capsys):
    status = main(["joint", "hinge", "-o", str(tmp_path / "good.step"), "-o", str(tmp_path / "bad.obj")])
    assert status == 2
    assert "unknown format '.obj'" in capsys.readouterr().err
    assert list(tmp_path.iterdir()) == []


DEMO_FILES = {
    *(f"{joint}{suffix}" for joint in ("hinge", "ball_socket", "slider") for suffix in (".step", ".brep", ".stl", "_A.stl", "_B.stl", ".scad")),
    "figurine.stl", "figurine_half_1.stl", "figurine_half_1.3mf", "figurine_half_2.stl", "figurine_half_2.3mf",
    "figurine_mold.json", "figurine_mold.png",
    "shelf_ribs.step", "shelf_ribs.stl", "shelf_ribs.3mf", "shelf_ribs_design.png", "shelf_ribs_volume.png",
    "shelf_ribs_field.png", "shelf_ribs_report.json",
}
"""The 32 files ``fabkernel demo`` writes (the same before and after issue 21's move into packages)."""


def test_demo_writes_every_joint_in_every_format_and_prints_the_table(tmp_path, capsys):
    assert main(["demo", "-o", str(tmp_path)]) == 0
    names = sorted(path.name for path in tmp_path.iterdir())
    assert set(names) == DEMO_FILES
    for joint in ("hinge", "ball_socket", "slider"):
        for suffix in (".step", ".brep", ".stl", "_A.stl", "_B.stl", ".scad"):
            assert f"{joint}{suffix}" in names
    output = capsys.readouterr().out
    table, mold, ribs = output.split("\n\n")
    table = table.splitlines()
    assert table[1].split()[:2] == ["joint", "volume"]
    rows = {line.split()[0]: line.split() for line in table[2:]}
    assert set(rows) == {"hinge", "ball_socket", "slider"}
    for row in rows.values():
        assert float(row[1]) > 0 and float(row[2]) > 0
        assert float(row[3]) >= 0.3 - 1e-6  # measured clearance of the demo joints, c = 0.3
    assert "figurine mold: energy 0," in mold and "demolding proof clear" in mold
    for name in ("figurine.stl", "figurine_half_1.stl", "figurine_half_2.3mf", "figurine_mold.json", "figurine_mold.png"):
        assert name in names
    assert ribs.startswith("shelf ribs: ")
    assert float(ribs.split("largest stress ")[1].split()[0]) <= 1 + 1e-6
    assert "nothing thinner than 0.4 mm" in ribs  # printable by default
    for name in ("shelf_ribs.step", "shelf_ribs.stl", "shelf_ribs.3mf", "shelf_ribs_design.png", "shelf_ribs_report.json"):
        assert name in names


def test_module_and_console_script_run(tmp_path):
    environment = dict(os.environ, PYTHONPATH=str(ROOT))
    module = subprocess.run([sys.executable, "-m", "kernel", "--version"], capture_output=True, text=True, env=environment)
    assert module.returncode == 0 and module.stdout.startswith("fabkernel ")
    script = Path(sys.executable).with_name("fabkernel")
    if not script.exists():
        pytest.skip("console script not installed in this environment")
    ran = subprocess.run([str(script), "joint", "hinge", "-o", str(tmp_path / "h.step")], capture_output=True, text=True)
    assert ran.returncode == 0 and (tmp_path / "h.step").is_file()


@pytest.fixture(scope="module")
def figurine_file(tmp_path_factory):
    from kernel.samples.figurine import figurine

    path = tmp_path_factory.mktemp("cast") / "bear.stl"
    trimesh.Trimesh(*figurine(scale=0.7, segments=32)).export(path)
    return path


def test_mold_command_writes_halves_report_and_picture(figurine_file, tmp_path, capsys):
    import json

    from kernel.mesh.io import read_mesh

    out = tmp_path / "bear_mold"
    assert main(["mold", str(figurine_file), "-o", str(out), "--plane", "0,0,1,0", "--vents", "1", "--keys", "3", "--wall", "9"]) == 0
    assert "demolding proof clear" in capsys.readouterr().out
    names = sorted(path.name for path in out.iterdir())
    assert names == ["bear_half_1.3mf", "bear_half_1.stl", "bear_half_2.3mf", "bear_half_2.stl", "bear_mold.json", "bear_mold.png"]
    report = json.loads((out / "bear_mold.json").read_text())
    assert report["plane"] == {"normal": [0.0, 0.0, 1.0], "offset": 0.0}
    assert report["energy"] == 0.0 and report["violating_area_fraction"] == 0.0
    assert report["direction_1"] == pytest.approx([0, 0, 1]) and report["direction_2"] == pytest.approx([0, 0, -1])
    assert len(report["keys"]) == 3 and len(report["slits"]) == 2 and len(report["spouts"]) == 1 and len(report["vents"]) == 1
    assert report["parameters"]["wall"] == 9.0 and report["minimum_wall_mm"] > 0
    assert all(trace["clear"] for trace in report["demolding"].values())
    for half in (1, 2):
        for suffix in (".stl", ".3mf"):
            mesh = read_mesh(out / f"bear_half_{half}{suffix}")  # closed, manifold, outward or it raises
            assert mesh.volume == pytest.approx(report["volumes_mm3"][f"half_{half}"], rel=1e-5)
            assert mesh.bounds[0][2] == pytest.approx(0.0, abs=1e-4)  # print pose: on the bed


def test_scale_makes_the_mesh_mm_first(figurine_file, tmp_path, capsys):
    """The same figurine at twice the size, given as half-size coordinates with --scale 2."""
    import json

    from kernel.mesh.io import read_mesh

    small = tmp_path / "small.obj"
    mesh = read_mesh(figurine_file)
    trimesh.Trimesh(mesh.vertices / 2.0, mesh.faces).export(small)
    reports = []
    for path, scale in ((figurine_file, []), (small, ["--scale", "2"])):
        out = tmp_path / f"{path.stem}_mold"
        assert main(["mold", str(path), "-o", str(out), "--plane", "0,0,1,0", *scale]) == 0
        reports.append(json.loads((out / f"{path.stem}_mold.json").read_text()))
    assert reports[1]["block_size_mm"] == pytest.approx(reports[0]["block_size_mm"], rel=1e-9)
    assert reports[1]["volumes_mm3"]["cavities"] == pytest.approx(reports[0]["volumes_mm3"]["cavities"], rel=1e-9)


@pytest.mark.parametrize(
    "arguments, message",
    [
        (["--plane", "1,0,0,0"], "not castable in a two-piece mold: energy"),
        (["--wall", "-1"], "wall = -1.0: must be > 0"),
        (["--key-clearance", "1000"], "must fit in the wall"),
        (["--cavities", "0x1"], "cavities = (0, 1): needs at least 1 x 1"),
        (["--keys", "2.5"], "keys = '2.5': must be a whole number"),
        (["--scale", "0"], "scale = 0.0: must be a positive number"),
    ],
)
def test_mold_command_refuses_with_exit_2_and_writes_nothing(figurine_file, tmp_path, capsys, arguments, message):
    out = tmp_path / "never"
    with pytest.raises(SystemExit) if "whole number" in message else contextlib.nullcontext() as exited:
        status = main(["mold", str(figurine_file), "-o", str(out), *arguments])
    status = exited.value.code if exited is not None and hasattr(exited, "value") else status
    assert status == 2
    assert message in capsys.readouterr().err
    assert not out.exists()


@pytest.mark.parametrize("mesh, message", [("hand/hand_lowres.obj", "not closed"), ("spot/spot_low_resolution.obj", "not castable")])
def test_mold_command_refuses_open_and_uncastable_shared_meshes(tmp_path, capsys, shared_mesh, mesh, message):
    out = tmp_path / "never"
    # spot_low_resolution is 2.7 mm across: --scale 30 makes it an 81 mm part (castability is scale-free)
    plane = ["--plane", "0,0,1,0", "--scale", "30"] if "spot" in mesh else []
    assert main(["mold", str(shared_mesh(*mesh.split("/"))), "-o", str(out), *plane]) == 2
    assert message in capsys.readouterr().err and not out.exists()


def test_analyze_exact_finds_the_castable_direction_of_a_notched_cube(tmp_path, capsys):
    """Seed 002 Fig. 1a: a cube with a side notch is castable sideways (along the
    notch), not vertically; the exact candidates of §4.2 contain such a direction."""
    import json

    import manifold3d

    from kernel.mesh.manifold import to_arrays

    notched = manifold3d.Manifold.cube((20.0, 20.0, 20.0), True) - manifold3d.Manifold.cube((10.0, 30.0, 6.0), True).translate((10.0, 0.0, 0.0))
    source = tmp_path / "notched.stl"
    trimesh.Trimesh(*to_arrays(notched)).export(source)
    report_path = tmp_path / "notched.json"
    assert main(["analyze", str(source), "--exact", "-o", str(report_path)]) == 0
    report = json.loads(report_path.read_text())
    assert report["candidates"] == "exact (seed 002 §4.2)"
    castable = np.array(report["castable_directions"])
    assert len(castable) > 0
    assert (np.abs(castable[:, 2]) < 0.999).all()  # never the vertical


def test_an_existing_output_needs_force(tmp_path, capsys):
    target = tmp_path / "slider.step"
    target.write_text("an earlier run")
    assert main(["joint", "slider", "-o", str(target)]) == 2
    assert "exists; pass --force" in capsys.readouterr().err and target.read_text() == "an earlier run"
    assert main(["joint", "slider", "-o", str(target), "--force"]) == 0
    assert sorted(read_step_bodies(target)) == ["A", "B"]


@pytest.mark.parametrize(
    "argv, joined",
    [
        (["joint", "hinge", "--radius", "-inf"], ["joint", "hinge", "--radius=-inf"]),
        (["joint", "hinge", "--min-angle", "-1e2", "--max-angle", "90"], ["joint", "hinge", "--min-angle=-1e2", "--max-angle", "90"]),
        (["castable", "m.stl", "--pin", "-5,0,0"], ["castable", "m.stl", "--pin=-5,0,0"]),
        (["joint", "hinge", "--min-ang", "-.5"], ["joint", "hinge", "--min-ang=-.5"]),  # an abbreviation argparse accepts
        (["analyze", "m.stl", "--exact", "-o", "-r.json"], ["analyze", "m.stl", "--exact", "-o", "-r.json"]),  # not a number
        (["joint", "hinge", "--split", "-1"], ["joint", "hinge", "--split", "-1"]),  # --split takes no value
    ],
)
def test_negative_numbers_reach_the_option_they_follow(argv, joined):
    from kernel.cli.app import build_parser, joined_values

    assert joined_values(build_parser(), argv) == joined


def test_a_negative_exponent_is_judged_by_the_rule_not_read_as_missing(tmp_path, capsys):
    assert main(["joint", "hinge", "--min-angle", "-1e3", "-o", str(tmp_path / "h.step")]) == 2
    assert "min_angle = -1000.0: must be >= -" in capsys.readouterr().err
    assert list(tmp_path.iterdir()) == []


@pytest.fixture
def tiny_box(tmp_path):
    """A 1.5 x 1.2 x 0.9 box: a 15 mm part written in centimetres, read as mm."""
    path = tmp_path / "tiny.stl"
    trimesh.creation.box((1.5, 1.2, 0.9)).export(path)
    return path


def test_a_tiny_part_gets_a_warning_naming_scale(tiny_box, tmp_path, capsys):
    report = tmp_path / "tiny.json"
    assert main(["analyze", str(tiny_box), "--plane", "0,0,1,0", "--direction", "0,0,1", "-o", str(report)]) == 0
    out = capsys.readouterr().out
    assert "warning: the part is 1.5 mm across, under 5 mm" in out
    assert "--scale 10 (a file in centimetres) or --scale 25.4 (a file in inches)" in out


@pytest.mark.parametrize("units, scale", [("cm", "10"), ("in", "25.4")])
def test_units_set_the_scale(tiny_box, tmp_path, capsys, units, scale):
    import json

    reports = []
    for option in (["--units", units], ["--scale", scale]):
        path = tmp_path / f"tiny_{option[0][2:]}.json"
        assert main(["analyze", str(tiny_box), "--plane", "0,0,1,0", "--direction", "0,0,1", "-o", str(path), *option]) == 0
        reports.append(json.loads(path.read_text()))
    assert "warning" not in capsys.readouterr().out  # 15 mm, 38 mm: neither under 5 mm nor over 2 m
    assert reports[0]["tested_directions"] == reports[1]["tested_directions"]
    assert reports[0]["minimum_draft_degrees"] == reports[1]["minimum_draft_degrees"]


def test_units_and_scale_together_are_refused(tiny_box, tmp_path, capsys):
    assert main(["analyze", str(tiny_box), "--units", "cm", "--scale", "2", "-o", str(tmp_path / "never.json")]) == 2
    assert "scale = 2: give either --scale or --units (--units cm is --scale 10), not both" in capsys.readouterr().err
    assert not (tmp_path / "never.json").exists()


def test_refusals_about_sizes_say_the_part_size(tiny_box, tmp_path, capsys):
    out = tmp_path / "never"
    assert main(["mold", str(tiny_box), "--plane", "0,0,1,0", "-o", str(out)]) == 2
    error = capsys.readouterr().err
    assert "keys = 4: only 0 keys of radius 2.5 mm fit" in error and "(the part is 1.5 x 1.2 x 0.9 mm)" in error
    assert not out.exists()


def test_a_part_scaled_too_large_is_refused_with_the_factor_for_the_file(tiny_box, tmp_path, capsys):
    """1.5 file units at --units m are 1.5 m: refused, and the advice is for the file (cm or inches), not for the result."""
    assert main(["analyze", str(tiny_box), "--units", "m", "-o", str(tmp_path / "never.json")]) == 2
    error = capsys.readouterr().err
    assert "the part is 1500 mm across, beyond the largest part" in error and "--scale 10 (a file in centimetres)" in error
