"""Tests of the silicone pour box: volumes in closed form, the thickness by distance queries,
the master held on its sprue, and halves that part along up with keys that register."""

from __future__ import annotations

import argparse
import json
import math

import manifold3d
import numpy as np
import pytest
import trimesh

from kernel.casting.mold.features import key_socket
from kernel.casting.mold.pour_box import PARTING_LEVELS, pour_box, separation_traces
from kernel.casting.mold.settings import PourBoxSettings
from kernel.cli import app as cli
from kernel.cli.options import common_options
from kernel.cli.pour_box import add_pour_box_parser, pour_box_files
from kernel.cli.progress import Reporter
from kernel.core.errors import GeometryError
from kernel.core.parameters import ParameterError
from kernel.core.tolerances import TOLERANCES

BOX_SIZE = (30.0, 20.0, 16.0)
SPHERE_RADIUS = 12.0


def _box_master():
    return trimesh.creation.box(extents=BOX_SIZE)


def _sphere_master():
    return trimesh.creation.icosphere(3, radius=SPHERE_RADIUS)  # 1,280 faces


@pytest.fixture(scope="module")
def box_pour():
    mesh = _box_master()
    return pour_box(mesh.vertices, mesh.faces, PourBoxSettings())


@pytest.fixture(scope="module")
def sphere_pour():
    mesh = _sphere_master()
    return pour_box(mesh.vertices, mesh.faces, PourBoxSettings())


def _cube(low, high):
    return manifold3d.Manifold.cube(tuple(np.subtract(high, low))).translate(tuple(low))


@pytest.mark.parametrize("thickness", [6.0, 10.0])
def test_silicone_of_a_box_master_is_the_closed_form(thickness):
    a, b, c = BOX_SIZE
    t, wall = thickness, 2.0
    settings = PourBoxSettings(silicone_thickness=t, wall_thickness=wall, key_height=2.0, key_wall=1.0, key_radius=1.5)
    mesh = _box_master()
    pour = pour_box(mesh.vertices, mesh.faces, settings)
    np.testing.assert_allclose(pour.inner_size, [a + 2 * t, b + 2 * t, c + 2 * t], rtol=1e-12)
    # The sprue stands on the top face's centre: inside the box, t of it crosses the silicone over the master.
    silicone = (a + 2 * t) * (b + 2 * t) * (c + 2 * t) - a * b * c - settings.sprue_area * t
    assert pour.silicone.volume() == pytest.approx(silicone, rel=1e-9)
    assert settings.sprue_area == pytest.approx(0.5 * 32 * 3.0**2 * math.sin(2 * math.pi / 32), rel=1e-15)
    below = pour.parting_height - pour.inner_low[2]  # the first pour's depth
    master_below = pour.parting_height - (pour.inner_low[2] + t)
    sockets = sum(key.socket_volume for key in pour.keys)
    bumps = sum(key.bump_volume for key in pour.keys)
    assert len(pour.keys) == 4 and sockets > 0
    half_1 = (a + 2 * t) * (b + 2 * t) * below - a * b * master_below - sockets
    assert pour.half_1.volume() == pytest.approx(half_1, rel=1e-9)
    assert pour.half_2.volume() == pytest.approx(silicone - half_1 - sockets + bumps, rel=1e-9)
    outside = (a + 2 * t + 2 * wall) * (b + 2 * t + 2 * wall) * (c + 2 * t + wall)
    assert pour.box.volume() == pytest.approx(outside - (a + 2 * t) * (b + 2 * t) * (c + 2 * t), rel=1e-12)
    assert pour.box.bounding_box()[2] == pytest.approx(0.0, abs=1e-12)  # the floor on the bed


@pytest.mark.parametrize("master", ["box_pour", "sphere_pour"])
def test_the_inside_stands_the_thickness_from_the_master_on_every_side(master, request):
    pour = request.getfixturevalue(master)
    t = pour.settings.silicone_thickness
    low, high = pour.inner_low, pour.inner_high
    for axis in range(3):
        for side in (0, 1):
            plate_low, plate_high = low - 1.0, high + 1.0
            if side:
                plate_low[axis], plate_high[axis] = high[axis], high[axis] + 1.0
            else:
                plate_low[axis], plate_high[axis] = low[axis] - 1.0, low[axis]
            gap = pour.master.min_gap(_cube(plate_low, plate_high), 3 * t)
            assert gap == pytest.approx(t, rel=1e-9), (axis, side)
    # The printed box's inner faces are those plates' faces: walls and floor stand t from the master.
    assert pour.master.min_gap(pour.box, 3 * t) == pytest.approx(t, rel=1e-9)


@pytest.mark.parametrize("master", ["box_pour", "sphere_pour"])
def test_the_master_is_held_on_its_sprue_through_the_top(master, request):
    pour = request.getfixturevalue(master)
    held = pour.master_on_sprue
    assert len(held.decompose()) == 1
    assert (pour.master ^ pour.sprue).volume() > 1.0  # sunk into the master, not touching it
    rim = pour.inner_high[2]
    assert pour.box.bounding_box()[5] == pytest.approx(rim)
    assert pour.sprue.bounding_box()[5] == pytest.approx(rim + pour.settings.sprue_length)
    # The sprue's hole runs through half 2 from the master's top to the rim: the resin's way in.
    top = pour.master.bounding_box()[5]
    axis = np.array([[*pour.sprue_top[:2], height] for height in np.linspace(top + 0.1, rim - 0.1, 25)])
    assert not np.any(pour.half_2.winding_number(axis))
    assert np.all(pour.silicone.winding_number(axis + (pour.settings.sprue_diameter, 0.0, 0.0)))


def test_the_halves_part_along_up_and_the_master_comes_out(sphere_pour):
    traces = separation_traces(sphere_pour)
    assert all(trace.clear for trace in traces.values()), {name: trace.largest_interference for name, trace in traces.items()}
    assert all(len(trace.distances) >= 4 for trace in traces.values())
    # The same by manifold intersections at sampled poses, half 2 lifted past its keys' depth.
    depth = sphere_pour.settings.key_height + 1.0
    for lift in np.linspace(0.01, depth, 21):
        assert (sphere_pour.half_2.translate((0.0, 0.0, lift)) ^ sphere_pour.half_1).volume() <= TOLERANCES.interference_volume
        assert (sphere_pour.half_1.translate((0.0, 0.0, -lift)) ^ sphere_pour.half_2).volume() <= TOLERANCES.interference_volume
    # Wrong-way control: half 2 pushed down into half 1 meets it at once.
    from kernel.casting.mold.demolding import demolding_trace
    assert not demolding_trace(sphere_pour.half_2, sphere_pour.half_1, (0.0, 0.0, -1.0), 1.0).clear


def test_the_keys_register_the_halves(sphere_pour):
    half_1, half_2 = sphere_pour.half_1, sphere_pour.half_2
    bumps = sum(key.bump_volume for key in sphere_pour.keys)
    below = half_2.trim_by_plane((0.0, 0.0, -1.0), -sphere_pour.parting_height)
    assert below.volume() == pytest.approx(bumps, rel=1e-9)  # the bumps, filling the sockets of half 1
    assert (half_1 ^ half_2).volume() <= TOLERANCES.interference_volume
    for shift in ((0.5, 0.0, 0.0), (0.0, 0.5, 0.0), (-0.5, 0.5, 0.0)):
        assert (half_2.translate(shift) ^ half_1).volume() > 1e-2, shift  # a sideways slip is blocked
    mesh = _sphere_master()
    keyless = pour_box(mesh.vertices, mesh.faces, PourBoxSettings(keys=0))
    assert (keyless.half_2.translate((0.5, 0.0, 0.0)) ^ keyless.half_1).volume() <= TOLERANCES.interference_volume


def test_the_keys_keep_their_wall_from_the_master_and_the_box(sphere_pour):
    settings = sphere_pour.settings
    sockets = manifold3d.Manifold.batch_boolean([key_socket(key, sphere_pour.key_frame) for key in sphere_pour.keys], manifold3d.OpType.Add)
    assert sphere_pour.master_on_sprue.min_gap(sockets, 10.0) >= 0.95 * settings.key_wall  # round offset's chords
    box = sphere_pour.box
    assert box.min_gap(sockets, 10.0) >= settings.key_wall - 1e-9


def test_the_default_plane_is_the_widest_section():
    sphere, cube = _sphere_master(), _box_master()
    pour = pour_box(sphere.vertices, sphere.faces, PourBoxSettings(keys=0))
    height = pour.parting_height - pour.pose[2, 3]
    assert abs(height) <= 2 * SPHERE_RADIUS / PARTING_LEVELS and pour.parting_chosen == "widest section"
    pour = pour_box(cube.vertices, cube.faces, PourBoxSettings(keys=0))
    assert pour.parting_height - pour.pose[2, 3] == pytest.approx(0.0, abs=1e-9)  # equal sections: the middle
    given = pour_box(cube.vertices, cube.faces, PourBoxSettings(keys=0, parting_offset=-3.0))
    assert given.parting_height - given.pose[2, 3] == pytest.approx(-3.0) and given.parting_chosen == "given"
    a, b, c = BOX_SIZE
    t = given.settings.silicone_thickness
    assert given.half_1.volume() == pytest.approx((a + 2 * t) * (b + 2 * t) * (c / 2 - 3 + t) - a * b * (c / 2 - 3), rel=1e-9)


def test_another_up_turns_the_box_and_keeps_the_volume():
    a, b, c = BOX_SIZE
    mesh = _box_master()
    pour = pour_box(mesh.vertices, mesh.faces, PourBoxSettings(keys=0), up=(1.0, 0.0, 0.0))
    t = pour.settings.silicone_thickness
    np.testing.assert_allclose(pour.inner_size, [b + 2 * t, c + 2 * t, a + 2 * t], rtol=1e-12)
    silicone = (a + 2 * t) * (b + 2 * t) * (c + 2 * t) - a * b * c - pour.settings.sprue_area * t
    assert pour.silicone.volume() == pytest.approx(silicone, rel=1e-9)
    np.testing.assert_allclose(pour.pose[:3, :3] @ (1.0, 0.0, 0.0), (0.0, 0.0, 1.0), atol=1e-15)


def test_the_rings_split_the_box_at_the_plane(box_pour):
    lower, upper = box_pour.rings()
    assert lower.volume() + upper.volume() == pytest.approx(box_pour.box.volume(), rel=1e-12)
    assert lower.bounding_box()[5] == pytest.approx(box_pour.parting_height)
    assert upper.bounding_box()[2] == pytest.approx(box_pour.parting_height)
    size, wall = box_pour.inner_size, box_pour.settings.wall_thickness
    ring = ((size[0] + 2 * wall) * (size[1] + 2 * wall) - size[0] * size[1]) * (box_pour.inner_high[2] - box_pour.parting_height)
    assert upper.volume() == pytest.approx(ring, rel=1e-12)


def test_a_given_sprue_point_moves_the_sprue():
    mesh = _box_master()
    pour = pour_box(mesh.vertices, mesh.faces, PourBoxSettings(keys=0), sprue_at=(8.0, -4.0, 0.0))
    np.testing.assert_allclose(pour.sprue_top[:2], (8.0, -4.0), atol=1e-12)
    with pytest.raises(ParameterError, match="sprue_at .*misses the master"):
        pour_box(mesh.vertices, mesh.faces, PourBoxSettings(keys=0), sprue_at=(40.0, 0.0, 0.0))


@pytest.mark.parametrize("changes, name", [
    ({"silicone_thickness": 0.0}, "silicone_thickness"),
    ({"silicone_thickness": float("nan")}, "silicone_thickness"),
    ({"silicone_thickness": 500.0}, "silicone_thickness"),
    ({"wall_thickness": -1.0}, "wall_thickness"),
    ({"sprue_diameter": "6"}, "sprue_diameter"),
    ({"sprue_sides": 3}, "sprue_sides"),
    ({"keys": -1}, "keys"),
    ({"keys": 2.0}, "keys"),
    ({"key_taper": 90.0}, "key_taper"),
    ({"key_clearance": -0.1}, "key_clearance"),
    ({"key_height": 9.0}, "key_height"),
    ({"key_height": 10.0, "key_radius": 2.0}, "key_height"),
    ({"parting_offset": float("inf")}, "parting_offset"),
])
def test_impossible_settings_name_the_rule(changes, name):
    with pytest.raises(ParameterError, match=rf"^{name} = "):
        PourBoxSettings(**changes)


def test_what_does_not_fit_the_master_names_it_and_the_part_size():
    mesh = _sphere_master()
    with pytest.raises(ParameterError, match=r"parting_offset = 20.0: .*-12 and 12 mm.*the part is 24 x 24 x 24 mm"):
        pour_box(mesh.vertices, mesh.faces, PourBoxSettings(parting_offset=20.0))
    with pytest.raises(ParameterError, match=r"keys = 40: only \d+ keys .*the part is 24 x 24 x 24 mm"):
        pour_box(mesh.vertices, mesh.faces, PourBoxSettings(keys=40))
    with pytest.raises(ValueError, match=r"^up = \[0.0, 0.0, 0.0\]: must be a finite non-zero vector"):
        pour_box(mesh.vertices, mesh.faces, up=(0.0, 0.0, 0.0))
    with pytest.raises(ParameterError, match=r"^size = 24000.0: the part is 2.4e\+04 mm across"):
        pour_box(mesh.vertices * 1000, mesh.faces)
    opened = trimesh.Trimesh(mesh.vertices, mesh.faces[1:], process=False)
    with pytest.raises(GeometryError, match="the master"):
        pour_box(opened.vertices, opened.faces)


def _command(argv: list[str]):
    """Run ``pour-box`` through its own parser (the handler kernel.cli.app.main calls)."""
    parser = argparse.ArgumentParser()
    add_pour_box_parser(parser.add_subparsers(dest="command"), common_options())
    arguments = parser.parse_args(["pour-box", *argv])
    arguments.reporter = Reporter()
    return arguments.handler(arguments)


def test_the_command_line_runs_pour_box_and_refuses_a_bad_value_with_status_2(tmp_path, capsys):
    source = tmp_path / "cube.stl"
    _box_master().export(source)
    out = tmp_path / "cube_pour_box"
    assert cli.main(["pour-box", str(source), "-o", str(out)]) == 0
    assert all(path.is_file() for path in pour_box_files(out, "cube", rings=False))
    assert cli.main(["pour-box", str(source), "-o", str(tmp_path / "never"), "--silicone-thickness", "-2"]) == 2
    assert "silicone_thickness = -2.0" in capsys.readouterr().err and not (tmp_path / "never").exists()


def test_the_command_writes_the_solids_and_the_report(tmp_path, capsys):
    source = tmp_path / "cube.stl"
    _box_master().export(source)
    out = tmp_path / "cube_pour_box"
    assert _command([str(source), "-o", str(out), "--silicone-thickness", "8", "--rings"]) == 0
    printed = capsys.readouterr().out
    files = pour_box_files(out, "cube", rings=True)
    assert all(path.is_file() and str(path) in printed for path in files)
    report = json.loads(files[-1].read_text())
    a, b, c = BOX_SIZE
    t = 8.0
    silicone = (a + 2 * t) * (b + 2 * t) * (c + 2 * t) - a * b * c - PourBoxSettings().sprue_area * t
    assert report["silicone_ml"]["total"] == pytest.approx(silicone / 1000, rel=1e-9)
    assert f"silicone to mix: {silicone / 1000:.1f} mL" in printed
    assert report["inside_size_mm"] == pytest.approx([a + 2 * t, b + 2 * t, c + 2 * t])
    assert report["silicone_thickness_mm"] == t and report["master_comes_out"] == "without flexing"
    assert report["sprue"]["pour_hole"] == pytest.approx([0.0, 0.0, c / 2 + t + 10.0])
    for name, volume in (("silicone_half_1", report["volumes_mm3"]["silicone_half_1"]),
                         ("silicone_half_2", report["volumes_mm3"]["silicone_half_2"])):
        solid = trimesh.load(out / f"cube_{name}.3mf", force="mesh")
        assert solid.is_watertight and solid.volume == pytest.approx(volume, rel=1e-5)
    # Nothing is replaced without --force, and the refusal comes before any work.
    with pytest.raises(ValueError, match="exists; pass --force"):
        _command([str(source), "-o", str(out), "--rings"])
    assert _command([str(source), "-o", str(out), "--rings", "--force", "--keys", "0"]) == 0


def test_the_command_refuses_bad_settings_before_writing(tmp_path):
    source = tmp_path / "cube.stl"
    _box_master().export(source)
    with pytest.raises(ParameterError, match="silicone_thickness = -2.0"):
        _command([str(source), "-o", str(tmp_path / "out"), "--silicone-thickness", "-2"])
    assert not (tmp_path / "out").exists()
