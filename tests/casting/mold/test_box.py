"""Two-piece mold boxes: every mold opens, its volumes add up, its features work.

Each mold built here goes through :func:`assert_sound_mold`:

- demolding by translation (kernel.casting.mold.demolding) in 0.5 mm steps after samples
  at 0.01 and 0.1 mm: the thinnest features of these molds are the 2 mm
  vent, the 5 mm spout and the 2.5 mm keys, so nothing can pass between
  two samples;
- volume bookkeeping against closed forms (block, frustum keys, prism slits);
- disjoint, watertight, one-piece halves;
- keys: bump-to-socket distance query, free play within the clearance,
  locked beyond it;
- every cavity reaches the outside through its spout (connected pieces of
  what is poured, each reaching the top face; a ray down the spout; the
  flood of the closed mold, kernel.casting.mold.cavity_access, with the key gaps its
  only sealed pieces);
- slits and walls keep their distances (distance queries).
"""

from __future__ import annotations

import math

import manifold3d
import numpy as np
import pytest
import trimesh

from kernel.casting.analysis.castability import CastState
from kernel.casting.analysis.search import best_state
from kernel.casting.mold.box import OFFSET_MITRE_LIMIT, NotCastableError, build_mold, offset_surface
from kernel.casting.mold.demolding import demolding_trace, mold_demolding, stepped_demolding
from kernel.casting.mold.settings import MoldBox
from kernel.core.errors import GeometryError
from kernel.core.parameters import ParameterError
from kernel.core.tolerances import TOLERANCES
from kernel.mesh.io import check_mesh, merged, read_mesh
from kernel.mesh.manifold import to_arrays, union
from kernel.mesh.primitives import signed_volume
from kernel.samples.figurine import FIGURINE_PLANE, figurine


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
    # Demolding proof: every half leaves the casting and the other half, by the
    # continuous proof and by the stepped one (the cross-check).
    for name, proof in mold_demolding(mold).items():
        assert proof.clear, (name, proof.largest_interference)
    for name, trace in stepped_demolding(mold, step=0.5).items():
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
    # Every cavity reaches the outside: what is poured is one connected piece per
    # spout (runners join the bodies below to it), each reaching the top face;
    # the flood of the closed mold (kernel.casting.mold.cavity_access) finds every body of every
    # cavity in a piece with a mouth on the block, and seals only the key gaps;
    # the closed mold's complement is the outside plus exactly the cast,
    # channels, slits and key gaps.
    spouts = [channel for channel in mold.channels if channel.kind == "spout"]
    pieces = mold.casting.decompose()
    assert len(pieces) == len(spouts) and all(piece.volume() > 0 for piece in pieces)
    assert mold.access.reachable and len(mold.access.bodies) % len(mold.cavities) == 0
    assert sum(body.volume for body in mold.access.bodies) == pytest.approx(sum(cavity.volume() for cavity in mold.cavities), rel=1e-9)
    assert mold.access.sealed_volume == pytest.approx(_key_gap_volume(mold), rel=1e-6, abs=1e-9)
    assert mold.access.pieces == len(pieces) + len(mold.slits) + len(mold.keys)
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
    # Two vents were asked for, one placed: the mold says why.
    assert figurine_mold.vent_notes == ("body 1: 1 of 2 vents: it has 1 other local maximum",)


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
def test_shared_meshes_get_a_mold_when_castable_and_a_refusal_otherwise(path, shared_mesh):
    mesh = read_mesh(shared_mesh(*path.split("/")))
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


# --- limits on the work (kernel.core.limits), checked before any boolean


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


# --- every cavity poured (issue 20): bodies, spouts, runners, the flood from outside


def _two_body_state(first, second) -> CastState:
    """Two bodies cut by the vertical plane y = 0, removed along +-y; up is +z."""
    vertices, faces = to_arrays(first + second)
    return CastState(vertices, faces, (0, 1, 0), 0.0, (0, 1, 0), (0, -1, 0))


def _mouth_area(mold, channel) -> float:
    """mm^2 of a spout's polygon where it crosses the block's top face (a frustum, closed form)."""
    sides = 2 * math.ceil(mold.box.channel_sides / 2)
    share = (mold.block_high[1] - channel.start[1]) / (channel.end[1] - channel.start[1])
    radius = channel.start_radius + share * (channel.end_radius - channel.start_radius)
    return 0.5 * sides * radius**2 * math.sin(2 * math.pi / sides)


def test_two_bodies_side_by_side_get_a_spout_each():
    sphere = manifold3d.Manifold.sphere(10.0, 48)
    mold = build_mold(_two_body_state(sphere.translate((-15.0, 0.0, 0.0)), sphere.translate((15.0, 0.0, 0.0))))
    assert_sound_mold(mold)
    spouts = [channel for channel in mold.channels if channel.kind == "spout"]
    assert len(spouts) == 2 and sorted(mold.frame.to_world(np.array([spout.start for spout in spouts]))[:, 0]) == pytest.approx([-15.0, 15.0])
    assert [body.name for body in mold.access.bodies] == ["body 1", "body 2"]
    for body in mold.access.bodies:  # each poured through its own spout's mouth
        assert body.reachable and body.volume == pytest.approx(sphere.volume(), rel=1e-9)
        assert body.opening_area == pytest.approx(_mouth_area(mold, spouts[0]), rel=1e-6)
    # A sphere's parting line has one local maximum, taken by its spout: no vent, and the mold says so.
    assert [channel.kind for channel in mold.channels].count("vent") == 0
    assert all("no local maximum but the spout's" in note for note in mold.vent_notes) and len(mold.vent_notes) == 2


def test_a_body_under_another_is_joined_to_it_by_a_runner():
    """A peanut (two overlapping 8 mm spheres) 8 mm under a 10 mm sphere: a runner up
    from one of its humps into the sphere, whose spout pours both; a vent from the
    other hump would pass by the sphere, and the note says so."""
    hump = manifold3d.Manifold.sphere(8.0, 32)
    peanut = hump.translate((-7.5, 0.0, -12.0)) + hump.translate((7.5, 0.0, -12.0))
    mold = build_mold(_two_body_state(peanut, manifold3d.Manifold.sphere(10.0, 48).translate((0.0, 0.0, 14.0))), MoldBox(keys=0))
    assert_sound_mold(mold)
    kinds = [channel.kind for channel in mold.channels]
    assert kinds.count("spout") == 1 and kinds.count("runner") == 1 and kinds.count("vent") == 0
    runner = mold.channels[kinds.index("runner")]
    top = mold.frame.to_world(runner.end[None])[0]
    assert abs(top[0]) == pytest.approx(7.5, abs=1e-6)
    assert top[2] == pytest.approx(14.0 - math.sqrt(100.0 - 7.5**2) + mold.box.spout_radius, abs=0.1)  # just into the sphere
    assert mold.access.reachable and mold.access.bodies[0].opening_area == mold.access.bodies[1].opening_area > 0
    peanut_note = next(note for note in mold.vent_notes if "other local maximum" in note)
    assert "0 of 4 vents: it has 1 other local maximum; a vent up from the local maximum at (" in peanut_note
    assert peanut_note.endswith("would pass within cavity_wall = 6 mm of the cast")


def test_a_body_beside_the_plane_is_refused_naming_it():
    sphere = manifold3d.Manifold.sphere(10.0, 32)
    with pytest.raises(GeometryError, match="body 2 of the cast's 2 .* lies wholly on one side of the cut plane"):
        build_mold(_two_body_state(sphere, sphere.translate((0.0, 30.0, 0.0)).scale((0.5, 0.5, 0.5))))


def test_a_hollow_cast_is_refused_before_the_castability_test():
    outer, inner = (to_arrays(manifold3d.Manifold.sphere(radius, 32)) for radius in (15.0, 8.0))
    vertices = np.vstack([outer[0], inner[0]])
    faces = np.vstack([outer[1], inner[1][:, ::-1] + len(outer[0])])
    with pytest.raises(GeometryError, match="the cast is hollow"):
        build_mold(CastState(vertices, faces, (0, 0, 1), 0.0, (0, 0, 1), (0, 0, -1)))


def _pawn(segments: int = 32) -> manifold3d.Manifold:
    """A chess pawn 31 mm tall: base, tapered stem, collar and a 6 mm head, revolved about z."""
    head = [(6.0 * math.sin(angle), 25.0 - 6.0 * math.cos(angle)) for angle in np.linspace(math.asin(3.5 / 6.0), math.pi, 12)[:-1]]
    profile = [(0.0, 0.0), (10.0, 0.0), (10.0, 3.0), (7.0, 5.0), (4.0, 14.0), (6.5, 16.0), (6.5, 17.5), (3.5, 19.0), *head, (0.0, 31.0)]
    return manifold3d.Manifold.revolve(manifold3d.CrossSection([np.array(profile)]), segments)


def test_a_pawn_asked_for_two_vents_gets_none_and_says_why():
    """The pawn's outline (cut through its axis, poured from the head) has one local
    maximum, the head's top, where the spout starts: air leaves there. The flat
    bottom is as high as everything near it, but the pawn lies above it."""
    vertices, faces = to_arrays(_pawn())
    mold = build_mold(_state(vertices, faces, (1.0, 0.0, 0.0, 0.0)), MoldBox(vents=2))
    assert [channel.kind for channel in mold.channels] == ["spout"]
    assert mold.frame.to_world(mold.channels[0].start[None])[0][2] + mold.box.spout_radius == pytest.approx(31.0, abs=1e-9)
    assert mold.vent_notes == ("body 1: 0 of 2 vents: its parting line has no local maximum but the spout's start, where air leaves",)
    assert_sound_mold(mold)


def test_vents_by_default_at_the_other_local_maxima():
    """The default box vents each body at its other local maxima: the figurine's second ear."""
    vertices, faces = figurine(scale=0.5, segments=24)
    mold = build_mold(_state(vertices, faces, FIGURINE_PLANE), MoldBox(keys=0, slits=0))
    assert MoldBox().vents == 4
    assert [channel.kind for channel in mold.channels] == ["spout", "vent"]
    assert mold.vent_notes == ("body 1: 1 of 4 vents: it has 1 other local maximum",)
    assert_sound_mold(mold)


# --- cavity offset (issue 20): the printer's sizing, apart from shrinkage


@pytest.mark.parametrize("subdivisions", [0, 2])
@pytest.mark.parametrize("distance", [0.3, -0.3])
def test_an_offset_box_grows_by_twice_the_offset_on_every_side(subdivisions, distance):
    box = trimesh.creation.box(extents=(20.0, 30.0, 40.0))
    for _ in range(subdivisions):  # vertices inside faces and along edges move as the faces' planes do
        box = box.subdivide()
    moved = offset_surface(box.vertices, box.faces, distance)
    assert signed_volume(moved, box.faces) == pytest.approx((20 + 2 * distance) * (30 + 2 * distance) * (40 + 2 * distance), rel=1e-12)
    assert np.abs(moved).max(axis=0) == pytest.approx([10 + distance, 15 + distance, 20 + distance], rel=1e-12)


@pytest.mark.parametrize("distance", [0.2, -0.2])
def test_an_offset_sphere_follows_steiner_to_second_order(distance):
    """V(t) = V + A t + (A / R) t^2 + O(t^3) for a sphere of radius R and area A."""
    vertices, faces = to_arrays(manifold3d.Manifold.sphere(10.0, 64))
    corners = vertices[faces]
    area = 0.5 * np.linalg.norm(np.cross(corners[:, 1] - corners[:, 0], corners[:, 2] - corners[:, 0]), axis=1).sum()
    moved = offset_surface(vertices, faces, distance)
    change = signed_volume(moved, faces) - signed_volume(vertices, faces)
    assert change == pytest.approx(area * distance + area / 10.0 * distance**2, rel=1e-3)
    assert np.linalg.norm(moved, axis=1) - np.linalg.norm(vertices, axis=1) == pytest.approx(distance, rel=5e-3)


def test_a_sharp_tip_moves_at_most_the_mitre_limit():
    cone = manifold3d.Manifold.cylinder(40.0, 5.0, 0.0, 16)  # half angle 7 degrees: its tip would move 8 x the offset
    vertices, faces = to_arrays(cone)
    moves = np.linalg.norm(offset_surface(vertices, faces, 0.1) - vertices, axis=1)
    assert moves.max() == pytest.approx(OFFSET_MITRE_LIMIT * 0.1, rel=1e-9)


def test_the_cavity_offset_grows_the_cavity_and_the_mold_still_opens():
    """A 30 x 20 x 16 mm box cut at mid-height: no vertex in the plane, so every face
    moves out by t and the cavity is (30 + 2t)(20 + 2t)(16 + 2t); shrinkage scales first."""
    solid = manifold3d.Manifold.cube((30.0, 20.0, 16.0), True)
    vertices, faces = to_arrays(solid)
    state = CastState(vertices, faces, (0, 0, 1), 0.0, (0, 0, 1), (0, 0, -1))
    for distance in (0.3, -0.3):
        mold = build_mold(state, MoldBox(keys=0, slits=0, cavity_offset=distance))
        assert mold.cavities[0].volume() == pytest.approx((30 + 2 * distance) * (20 + 2 * distance) * (16 + 2 * distance), rel=1e-9)
    assert_sound_mold(mold)
    scaled = build_mold(state, MoldBox(keys=0, slits=0, shrinkage=2.0, cavity_offset=0.3))
    assert scaled.cavities[0].volume() == pytest.approx((30.6 + 0.6) * (20.4 + 0.6) * (16.32 + 0.6), rel=1e-9)


def test_the_cavity_offset_keeps_faces_in_the_plane_on_it():
    """A dome's flat back lies in the plane: it stays there (the parting line with it)."""
    solid = manifold3d.Manifold.sphere(20.0, 64).trim_by_plane((0.0, 0.0, 1.0), 0.0)
    vertices, faces = to_arrays(solid)
    mold = build_mold(CastState(vertices, faces, (0, 0, 1), 0.0, (0, 0, 1), (0, 0, -1)), MoldBox(cavity_offset=0.3))
    heights = mold.state.vertices[:, 2]
    assert heights.min() == pytest.approx(0.0, abs=1e-9) and heights.max() == pytest.approx(20.3, rel=1e-3)
    assert_sound_mold(mold)


def test_offsets_beyond_the_limits_are_refused():
    with pytest.raises(ParameterError, match="MAXIMUM_CAVITY_OFFSET_MM") as raised:
        MoldBox(cavity_offset=-0.6)
    assert raised.value.name == "cavity_offset"
    thin = manifold3d.Manifold.cube((40.0, 30.0, 10.0), True)  # 2 % of 10 mm: 0.2 mm at most
    vertices, faces = to_arrays(thin)
    state = CastState(vertices, faces, (0, 0, 1), 0.0, (0, 0, 1), (0, 0, -1))
    with pytest.raises(ParameterError, match=r"within \+-0.2 mm for this part .* the part is 40 x 30 x 10 mm"):
        build_mold(state, MoldBox(cavity_offset=0.25))


def test_an_offset_through_a_thin_fin_is_refused():
    """A 0.6 mm fin shrunk by 0.4 mm from each side turns inside out."""
    body = manifold3d.Manifold.cube((20.0, 20.0, 20.0), True) + manifold3d.Manifold.cube((10.0, 20.0, 0.6), True).translate((14.5, 0.0, 0.0))
    vertices, faces = to_arrays(body)
    state = CastState(vertices, faces, (0, 1, 0), 0.0, (0, 1, 0), (0, -1, 0))
    with pytest.raises(ParameterError, match="the offset cavity turns .* faces over: the part has features thinner") as raised:
        build_mold(state, MoldBox(cavity_offset=-0.4))
    assert raised.value.name == "cavity_offset"
