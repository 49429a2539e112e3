"""Two-piece mold boxes: every mold opens, its volumes add up, its features work.

Each mold built here goes through :func:`assert_sound_mold`:

- demolding by translation (kernel.demolding) in 0.5 mm steps after samples
  at 0.01 and 0.1 mm: the thinnest features of these molds are the 2 mm
  vent, the 5 mm spout and the 2.5 mm keys, so nothing can pass between
  two samples;
- volume bookkeeping against closed forms (block, frustum keys, prism slits);
- disjoint, watertight, one-piece halves;
- keys: bump-to-socket distance query, free play within the clearance,
  locked beyond it;
- every cavity reaches the outside through its spout (connected pieces of
  what is poured, each reaching the top face; a ray down the spout);
- slits and walls keep their distances (distance queries).
"""

from __future__ import annotations

import math

import manifold3d
import numpy as np
import pytest
import trimesh

from conftest import shared_mesh_path
from kernel.castability import CastState
from kernel.castability_search import best_state
from kernel.demolding import demolding_trace, mold_demolding
from kernel.figurine import FIGURINE_PLANE, figurine
from kernel.manifold_mesh import to_arrays, union
from kernel.mesh_io import check_mesh, merged, read_mesh
from kernel.mold_box import MoldBox, NotCastableError, build_mold
from kernel.parameters import ParameterError
from kernel.tolerances import TOLERANCES


def _state(vertices, faces, plane) -> CastState:
    return best_state(vertices, faces, plane).state


def _frustum_volume(sides, base_apothem, height, slope):
    top = base_apothem - height * slope
    return sides * math.tan(math.pi / sides) * height * (base_apothem**2 + base_apothem * top + top**2) / 3


def _key_gap_volume(mold) -> float:
    """Socket minus bump above the plane, from the parameters alone."""
    box = mold.box
    slope = math.tan(math.radians(box.key_taper))
    apothem = box.key_radius * math.cos(math.pi / box.key_sides)
    socket = apothem + box.key_clearance / math.cos(math.radians(box.key_taper))
    per_key = _frustum_volume(box.key_sides, socket, box.key_height + box.key_clearance, slope) - _frustum_volume(box.key_sides, apothem, box.key_height, slope)
    return len(mold.keys) * per_key


def _bumps(mold) -> manifold3d.Manifold:
    """Half 2 above the plane (lifted 1e-4 mm past its zero-thickness parting face): the key bumps."""
    offset = float(mold.frame.normal @ mold.frame.origin) + 1e-4
    return mold.half_2.trim_by_plane(tuple(mold.frame.normal), offset)


def assert_sound_mold(mold) -> None:
    box, frame = mold.box, mold.frame
    # Demolding proof: every half leaves the casting and the other half.
    for name, trace in mold_demolding(mold, step=0.5).items():
        assert len(trace.distances) > 2 or (not mold.keys and name.endswith("half_2") + name.endswith("half_1")), name
        assert trace.clear, (name, trace.largest_interference)
    # Volume bookkeeping.
    block = float(np.prod(mold.block_size))
    slits = len(mold.slits) * 0.5 * box.slit_width * box.slit_depth * box.slit_length
    total = mold.half_1.volume() + mold.half_2.volume() + mold.casting.volume() + _key_gap_volume(mold) + slits
    assert total == pytest.approx(block, rel=1e-6)
    assert mold.block.volume() == pytest.approx(block, rel=1e-9)
    assert (mold.half_1 ^ mold.half_2).volume() <= TOLERANCES.interference_volume
    for half in (mold.half_1, mold.half_2):
        assert half.status() == manifold3d.Error.NoError
        assert len(half.decompose()) == 1
        mesh = trimesh.Trimesh(*to_arrays(half), process=False)
        assert mesh.is_watertight and mesh.is_winding_consistent and mesh.volume > 0
        # Still closed and manifold in single precision, vertices merged by position (as STL readers do).
        rounded = merged(mesh.vertices.astype(np.float32).astype(np.float64), mesh.faces)
        assert check_mesh(rounded.vertices, rounded.faces).problems() == []
    assert mold.casting.volume() >= sum(cavity.volume() for cavity in mold.cavities)
    # Keys: the bump-socket gap is at least the clearance; free play within it, locked beyond.
    if mold.keys:
        bumps = _bumps(mold)
        assert len(bumps.decompose()) == len(mold.keys)
        assert mold.half_1.min_gap(bumps, 1.0) >= box.key_clearance - 1e-9
        play = box.key_clearance / math.cos(math.radians(box.key_taper))
        for angle in np.radians(np.arange(0, 360, 45)):
            sideways = math.cos(angle) * frame.across + math.sin(angle) * frame.up
            free = mold.half_1.translate(tuple(0.9 * box.key_clearance * sideways))
            locked = mold.half_1.translate(tuple((2 * play + 0.05) * sideways))
            assert (free ^ mold.half_2).volume() <= TOLERANCES.interference_volume
            assert (locked ^ mold.half_2).volume() > 1e-3
    # The cavities reach the outside: what is poured is one connected piece per
    # column of cavities (runners join a column), each reaching the top face
    # through its spout; the closed mold's complement is the outside plus
    # exactly the cast, channels, slits and key gaps.
    pieces = mold.casting.decompose()
    assert len(pieces) == box.columns and all(piece.volume() > 0 for piece in pieces)
    for piece in pieces:
        assert frame.to_local(to_arrays(piece)[0])[:, 1].max() == pytest.approx(mold.block_high[1], abs=1e-9)
    low = np.minimum(mold.half_1.bounding_box()[:3], mold.half_2.bounding_box()[:3]) - 5
    high = np.maximum(mold.half_1.bounding_box()[3:], mold.half_2.bounding_box()[3:]) + 5
    world = manifold3d.Manifold.cube(tuple(high - low)).translate(tuple(low))
    complement = world - union([mold.half_1, mold.half_2])
    assert complement.volume() == pytest.approx(world.volume() - block + mold.casting.volume() + slits + _key_gap_volume(mold), rel=1e-6)
    # Slits and walls keep their distances.
    for slit in mold.slits:
        for cavity in mold.cavities:
            assert slit.solid(frame).min_gap(cavity, 2 * box.wall) >= box.slit_clearance - 1e-9
    assert mold.minimum_wall["to_block_faces"] >= box.wall - 1e-9
    assert all(value > 0 for value in mold.minimum_wall.values())


@pytest.fixture(scope="module")
def figurine_mold():
    vertices, faces = figurine()
    return build_mold(_state(vertices, faces, None), MoldBox(vents=2))


def test_figurine_mold_is_sound(figurine_mold):
    assert_sound_mold(figurine_mold)
    # The parting line's local maxima are the two ear tips: the spout takes one,
    # a vent the other (the arms slope up towards the body: no maxima there).
    spout, *vents = figurine_mold.channels
    assert spout.kind == "spout" and [vent.kind for vent in vents] == ["vent"]
    assert vents[0].start[0] == pytest.approx(-spout.start[0], abs=1e-6)
    assert vents[0].start[1] + vents[0].start_radius == pytest.approx(spout.start[1] + spout.start_radius, abs=1e-6)
    assert len(figurine_mold.keys) == 4 and len(figurine_mold.slits) == 2


def test_demolding_check_can_fail(figurine_mold):
    """Sideways, or along the wrong direction, the half runs into the casting."""
    sideways = demolding_trace(figurine_mold.half_1, figurine_mold.casting, figurine_mold.frame.across)
    backwards = demolding_trace(figurine_mold.half_1, figurine_mold.casting, figurine_mold.state.direction_2)
    assert not sideways.clear and not backwards.clear


def test_spout_leaves_the_highest_parting_point_through_the_top(figurine_mold):
    mold = figurine_mold
    spout = next(channel for channel in mold.channels if channel.kind == "spout")
    section = trimesh.intersections.mesh_plane(trimesh.Trimesh(mold.state.vertices, mold.state.faces), mold.frame.normal, mold.frame.origin)
    highest = mold.frame.to_local(section.reshape(-1, 3))[:, 1].max()
    assert spout.start[1] + spout.start_radius == pytest.approx(highest, abs=1e-9)
    assert spout.end[1] > mold.block_high[1]
    # A ray down the spout's axis, from outside the block to the cavity, meets no mold material.
    start, end = mold.frame.to_world(np.array([spout.end, spout.start + (0, spout.start_radius)]))
    for half in (mold.half_1, mold.half_2):
        assert not half.ray_cast(tuple(start), tuple(end))


def test_sphere_mold_is_sound():
    sphere = manifold3d.Manifold.sphere(20.0, 64)
    vertices, faces = to_arrays(sphere)
    mold = build_mold(_state(vertices, faces, (0.0, 0.0, 1.0, 0.0)))
    assert_sound_mold(mold)
    assert mold.block_size == pytest.approx([40.0 + 2 * mold.box.wall] * 3)


def test_torus_cut_through_its_equatorial_plane_is_sound():
    # ../shared/meshes' torus.obj (CC BY, not shipped), built here at its size and face count
    mesh = trimesh.creation.torus(major_radius=1.0, minor_radius=0.25, major_sections=48, minor_sections=48)
    vertices = mesh.vertices * 20.0  # in units of 20 mm, as the file
    axis = np.argmin(np.ptp(vertices, axis=0))  # the torus lies flat across its shortest extent
    plane = (*np.eye(3)[axis], float(vertices[:, axis].mean()))
    mold = build_mold(_state(vertices, mesh.faces, plane))
    assert_sound_mold(mold)


def test_two_by_two_cavities_keep_their_wall_and_all_open():
    vertices, faces = figurine(scale=0.6, segments=32)
    box = MoldBox(columns=2, rows=2, cavity_wall=5.0)
    mold = build_mold(_state(vertices, faces, FIGURINE_PLANE), box)
    assert len(mold.cavities) == 4
    assert_sound_mold(mold)
    gaps = [first.min_gap(second, 20.0) for index, first in enumerate(mold.cavities) for second in mold.cavities[index + 1:]]
    assert min(gaps) >= box.cavity_wall - 1e-9
    assert mold.minimum_wall["between_cavities"] == pytest.approx(min(gaps))
    assert [channel.kind for channel in mold.channels].count("runner") == 2


def test_shrinkage_scales_the_cavity_about_the_plane():
    vertices, faces = figurine(scale=0.5, segments=24)
    state = _state(vertices, faces, FIGURINE_PLANE)
    plain = build_mold(state, MoldBox(keys=0, slits=0))
    grown = build_mold(state, MoldBox(keys=0, slits=0, shrinkage=2.0))
    assert grown.cavities[0].volume() == pytest.approx(plain.cavities[0].volume() * 1.02**3, rel=1e-9)
    assert grown.state.plane_offset == plain.state.plane_offset
    assert_sound_mold(grown)


def test_tilted_directions_get_drafted_channels():
    """A cast whose best directions lean from the normal: the halves still come off
    the casting, spout included (drafted along each half's direction)."""
    wedge = manifold3d.Manifold.cube((30.0, 30.0, 30.0), True).rotate((0.0, 20.0, 0.0))
    vertices, faces = to_arrays(wedge)
    lean = np.radians(20.0)
    state = CastState(vertices, faces, (0, 0, 1), 0.0, (math.sin(lean), 0, math.cos(lean)), (-math.sin(lean), 0, -math.cos(lean)))
    mold = build_mold(state, MoldBox(wall=10.0), up=(1.0, 0.0, 0.0))
    assert_sound_mold(mold)


def test_a_state_with_positive_energy_builds_nothing():
    vertices, faces = figurine(scale=0.5, segments=24)
    across = CastState(vertices, faces, (1, 0, 0), 0.0, (1, 0, 0), (-1, 0, 0))
    with pytest.raises(NotCastableError, match="not castable.*energy") as raised:
        build_mold(across)
    assert raised.value.energy > 0 and 0 < raised.value.violating_area_fraction < 1


@pytest.mark.parametrize(
    "changes, name",
    [
        ({"wall": -1.0}, "wall"),
        ({"wall": 0.0}, "wall"),
        ({"key_clearance": 1000.0}, "key_radius"),
        ({"slit_depth": 8.0}, "slit_depth"),
        ({"key_height": 10.0}, "key_height"),
        ({"keys": -1}, "keys"),
        ({"keys": 2.5}, "keys"),
        ({"shrinkage": 80.0}, "shrinkage"),
        ({"spout_outer_radius": 1.0}, "spout_outer_radius"),
    ],
)
def test_impossible_parameters_name_the_rule(changes, name):
    with pytest.raises(ParameterError) as raised:
        MoldBox(**changes)
    assert raised.value.name == name


def test_keys_that_do_not_fit_are_refused():
    vertices, faces = figurine(scale=0.5, segments=24)
    with pytest.raises(ParameterError, match="only .* keys of radius .* fit"):
        build_mold(_state(vertices, faces, FIGURINE_PLANE), MoldBox(keys=40))


def test_directions_leaning_past_the_key_taper_are_refused():
    """An oblique prism leaning 50 degrees is castable along its edges; 4 keys of 45
    degree taper would lock, so they are refused; without keys the mold opens."""
    lean = np.radians(50.0)
    axis = np.array([math.sin(lean), 0, math.cos(lean)])
    square = np.array([(x, y, -10.0) for x in (-15.0, 15.0) for y in (-15.0, 15.0)])
    prism = manifold3d.Manifold.hull_points(np.vstack([square, square + 20.0 * axis / axis[2]]))
    vertices, faces = to_arrays(prism)
    state = CastState(vertices, faces, (0, 0, 1), 0.0, axis, -axis)
    with pytest.raises(ParameterError, match="direction_1 .* leans 50.0 deg .* key_taper"):
        build_mold(state)
    assert_sound_mold(build_mold(state, MoldBox(keys=0, wall=12.0), up=(1.0, 0.0, 0.0)))


@pytest.mark.parametrize("path", ["spot/spot_low_resolution.obj", "fish/fish_low_resolution.obj"])
def test_shared_meshes_get_a_mold_when_castable_and_a_refusal_otherwise(path):
    mesh = read_mesh(shared_mesh_path(*path.split("/")))
    result = best_state(mesh.vertices * 50.0, mesh.faces)  # the files are in units of about 50 mm
    if result.violating.any():
        with pytest.raises(NotCastableError) as raised:
            build_mold(result.state)
        assert raised.value.energy == pytest.approx(result.energy)
        assert raised.value.violating_area_fraction == pytest.approx(result.violating_area_fraction)
    else:
        assert_sound_mold(build_mold(result.state))


@pytest.mark.parametrize(
    "shape, plane_offset",
    [
        ("dome", 0.0),  # a hemisphere whose flat back lies in the plane: half 2 is a flat plate
        ("bar", 0.0),  # a box resting on the plane (its bottom face in it)
        ("bar", 8.0),  # the same box with the plane on its top face: half 1 is a lid
    ],
)
def test_casts_with_faces_in_the_plane_get_sound_molds(shape, plane_offset):
    """Relief and bar molds: faces lying in the cut plane belong to the half they face."""
    if shape == "dome":
        solid = manifold3d.Manifold.sphere(20.0, 64).trim_by_plane((0.0, 0.0, 1.0), 0.0)
    else:
        solid = manifold3d.Manifold.cube((40.0, 20.0, 8.0)).translate((-20.0, -10.0, 0.0))
    vertices, faces = to_arrays(solid)
    mold = build_mold(CastState(vertices, faces, (0, 0, 1), plane_offset, (0, 0, 1), (0, 0, -1)))
    assert_sound_mold(mold)
    assert mold.cavities[0].volume() == pytest.approx(solid.volume(), rel=1e-12)


# --- limits on the work (kernel.limits), checked before any boolean


@pytest.mark.parametrize(
    "changes, name, words",
    [
        ({"wall": 1e9}, "wall", "MAXIMUM_WALL_MM"),
        ({"spout_radius": 1e9, "spout_outer_radius": 1e9}, "spout_radius", "MAXIMUM_PART_SIZE_MM"),
        ({"columns": 100, "rows": 100}, "cavities", "10,000 cavities"),
        ({"columns": 65}, "cavities", "MAXIMUM_CAVITIES"),
        ({"channel_sides": 1_000_000}, "channel_sides", "8..256"),
        ({"channel_sides": 6}, "channel_sides", "8..256"),
        ({"key_sides": 4}, "key_sides", "6..256"),
        ({"keys": 1000}, "keys", "0..64"),
        ({"vents": 65}, "vents", "0..64"),
        ({"wall": 10**400}, "wall", "finite"),
        ({"keys": True}, "keys", "whole number"),
        ({"shrinkage": float("nan")}, "shrinkage", "finite"),
    ],
)
def test_parameters_beyond_the_limits_are_refused(changes, name, words):
    with pytest.raises(ParameterError, match=words) as raised:
        MoldBox(**changes)
    assert raised.value.name == name


def test_numpy_scalars_are_accepted_and_stored_as_plain_numbers():
    box = MoldBox(keys=np.int64(3), wall=np.float32(8.0), columns=np.int32(2))
    assert box == MoldBox(keys=3, wall=8.0, columns=2)
    assert type(box.keys) is int and type(box.wall) is float


def _cube_state(size: float, subdivisions: int = 0) -> CastState:
    cube = trimesh.creation.box(extents=(size, size, size))
    for _ in range(subdivisions):
        cube = cube.subdivide()
    return CastState(cube.vertices, cube.faces, (0, 0, 1), 0.0, (0, 0, 1), (0, 0, -1))


def test_a_part_beyond_the_size_limit_builds_nothing():
    steps = []
    with pytest.raises(ParameterError, match="MAXIMUM_PART_SIZE_MM"):
        build_mold(_cube_state(1e6), progress=lambda done, total, message: steps.append(message))
    assert steps == []  # refused before the first stage


def test_cavities_beyond_the_face_limit_build_nothing():
    state = _cube_state(20.0, subdivisions=5)  # 12 * 4^5 = 12,288 faces
    steps = []
    with pytest.raises(ParameterError, match="decimate") as raised:
        build_mold(state, MoldBox(columns=8, rows=8), progress=lambda done, total, message: steps.append(message))
    assert raised.value.name == "faces" and steps == []
