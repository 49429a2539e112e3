"""templates/: the OpenSCAD twins render with the real openscad to the kernel's
volumes, and the parametric export script writes its family."""

from __future__ import annotations

import dataclasses
import re
import shutil
import subprocess
import sys
from pathlib import Path

import pytest
import trimesh

from kernel.brep.export import read_step_bodies
from kernel.print_in_place.openscad import instantiate_template, joint_scad, render_stl, scad_literal, template_path, write_scad
from kernel.print_in_place.parameters import JOINT_TYPES, BallSocket, Hinge, Slider

ROOT = Path(__file__).resolve().parents[2]

needs_openscad = pytest.mark.skipif(shutil.which("openscad") is None, reason="openscad missing (scripts/setup.sh installs it)")

TWINS = [
    ("hinge", Hinge(radius=5, length=40, clearance=0.3, min_angle=-90, max_angle=90)),
    ("ball_socket", BallSocket(radius=6, clearance=0.3, min_angle=-20, max_angle=35)),
    ("slider", Slider(width=12, height=8, length=40, slider_length=10, clearance=0.3, initial_translation=8)),
]


@needs_openscad
@pytest.mark.openscad
@pytest.mark.parametrize("name, joint", TWINS, ids=[name for name, _ in TWINS])
def test_openscad_twin_matches_the_kernel_body_volumes(tmp_path, name, joint):
    scad = write_scad(tmp_path / f"{name}.scad", joint, name)
    result = joint.build()
    for part, body in (("A", result.part_a), ("B", result.part_b)):
        stl = render_stl(scad, tmp_path / f"{name}_{part}.stl", {"part": part})
        mesh = trimesh.load_mesh(stl)
        assert mesh.is_watertight
        assert mesh.volume == pytest.approx(body.volume, rel=0.01)
        box = body.bounding_box()
        assert mesh.bounds[0] == pytest.approx((box.min.X, box.min.Y, box.min.Z), abs=0.05)
        assert mesh.bounds[1] == pytest.approx((box.max.X, box.max.Y, box.max.Z), abs=0.05)


@pytest.mark.parametrize("name", list(JOINT_TYPES))
def test_templates_carry_every_parameter_with_its_default(name):
    """Each dataclass field has a template line ``name = default;`` (None as undef)."""
    text = template_path(name).read_text()
    for field in dataclasses.fields(JOINT_TYPES[name]):
        found = re.search(rf"^{field.name} = ([^;]*);", text, re.MULTILINE)
        assert found, f"{name}.scad has no parameter line for {field.name}"
        value = found.group(1).strip()
        if field.default is None:
            assert value == "undef"
        else:
            assert float(value) == field.default, f"{name}.scad: {field.name} = {value}, kernel default {field.default}"


def test_instantiated_template_holds_the_values():
    source = joint_scad(Hinge(radius=7.5, length=50, notch_length=0.8, min_angle=-45, max_angle=45), "hinge")
    # the joint keeps its numbers as floats (NumPy scalars and ints come in as numbers), so -45 is written -45.0
    assert "\nradius = 7.5;" in source and "\nnotch_length = 0.8;" in source and "\nmin_angle = -45.0;" in source


def test_instantiating_an_unknown_parameter_is_refused():
    with pytest.raises(KeyError, match="no parameter line for 'bogus'"):
        instantiate_template("radius = 5; // r\n", {"bogus": 1})


def test_scad_literals():
    assert [scad_literal(value) for value in (None, True, 2, 0.5, 'a"b')] == ["undef", "true", "2", "0.5", '"a\\"b"']


def test_export_script_writes_a_family_of_hinges(tmp_path):
    script = ROOT / "templates" / "export_hinge_family.py"
    ran = subprocess.run([sys.executable, str(script), str(tmp_path)], capture_output=True, text=True, cwd=ROOT)
    assert ran.returncode == 0, ran.stderr
    steps = sorted(tmp_path.glob("*.step"))
    assert len(steps) == 3 and len(list(tmp_path.glob("*.stl"))) == 3
    for step in steps:
        bodies = read_step_bodies(step)
        assert sorted(bodies) == ["A", "B"] and all(body.is_valid for body in bodies.values())
