"""Tests of the reinforced shell's solid (thesis 003 §3.7 "Inflation"): closed forms on flat plates, then the
shelf and a coarse bowl: watertight, one body, and the optimizer's volume within the corner terms of (3.1)."""

from __future__ import annotations

import math
from dataclasses import replace

import manifold3d
import numpy as np
import pytest
import trimesh

from kernel.samples import shells as shell_samples
from kernel.core.errors import GeometryError
from kernel.mesh.manifold import to_arrays
from kernel.reinforcement.mesh import corner_volume, fuse, rib_pieces, rib_solid, rib_solid_mesh, shell_slab
from kernel.reinforcement.sections import RibSectionTolerances
from kernel.reinforcement.streams import RibStream, rib_streams
from kernel.mesh.self_intersection import self_intersections
from kernel.reinforcement.cells import optimize_cells
from kernel.reinforcement.settings import CellSettings
from kernel.reinforcement.pipeline import reinforce

BOWL_RADIUS = 40.0
"""mm, :func:`kernel.samples.shells.bowl`."""


@pytest.fixture(scope="module")
def shelf():
    problem = shell_samples.shelf(resolution=0.5)
    result = reinforce(problem)
    return problem, result.network, result.design


@pytest.fixture(scope="module")
def shelf_uniform(shelf):
    """The shelf's design from the uniform start alone: narrow ribs spread over the cells."""
    problem, network, _ = shelf
    return problem, network, optimize_cells(problem, network, CellSettings(plastic_start=False))


@pytest.fixture(scope="module")
def bowl():
    problem = shell_samples.bowl(resolution=0.3)
    result = reinforce(problem)
    return problem, result.network, result.design


@pytest.fixture(scope="module")
def shelf_pieces(shelf):
    problem, network, design = shelf
    ribs = rib_streams(network, design)
    return ribs, rib_pieces(problem.vertices, problem.faces, problem.shell_thickness, ribs)


@pytest.fixture(scope="module")
def shelf_mesh(shelf_pieces):
    ribs, pieces = shelf_pieces
    return fuse(pieces, ribs)


@pytest.fixture(scope="module")
def bowl_mesh(bowl):
    return rib_solid_mesh(*bowl)


def _plate(length=20.0, width=10.0):
    return shell_samples.grid_plate(length, width, 4, 2)


def _rib(points, width_left, width_right, thickness, closed=False, normal=(0.0, 0.0, 1.0)):
    """A rib on a flat plate with the frames :func:`kernel.reinforcement.streams.rib_streams` would give it."""
    points = np.asarray(points, dtype=float)
    count = len(points)
    normals = np.tile(normal, (count, 1))
    chords = np.roll(points, -1, axis=0) - points if closed else np.diff(points, axis=0)
    chords /= np.linalg.norm(chords, axis=1, keepdims=True)
    incoming = np.roll(chords, 1, axis=0) if closed else np.vstack([chords[:1], chords])
    outgoing = chords if closed else np.vstack([chords, chords[-1:]])
    across = np.cross(normals, incoming + outgoing)
    across /= np.linalg.norm(across, axis=1, keepdims=True)
    return RibStream(points, normals, across, np.broadcast_to(thickness, count).astype(float),
                     np.broadcast_to(width_left, count).astype(float),
                     np.broadcast_to(width_right, count).astype(float), np.arange(count if closed else count - 1),
                     closed)


EXACT_ENDS = RibSectionTolerances(end_overlap=0.0)
"""Open ribs end exactly at their end points (no overlap past them), for the closed forms."""


def _valid(mesh):
    """manifold3d's status, and the indexed mesh closed and outward (not merged by position: the union keeps
    distinct vertices closer than 1e-8 mm where rib tops are coplanar, see the module notes)."""
    assert mesh.manifold.status() == manifold3d.Error.NoError
    solid = trimesh.Trimesh(mesh.vertices, mesh.faces, process=False)
    assert solid.is_watertight and solid.is_winding_consistent and solid.is_volume
    assert solid.volume == pytest.approx(mesh.volume, rel=1e-9)


def _crossings(vertices, faces):
    """Pairs of faces with no common corner that pass through each other (faces meeting at a corner are
    skipped: the sweeps' thin slivers make that test report touching as crossing)."""
    pairs = self_intersections(vertices, faces)
    shared = [len(set(faces[first]) & set(faces[second])) for first, second in pairs]
    return int(np.sum(np.array(shared, dtype=int) == 0))


# ---------------------------------------------------------------------------
# Closed forms on a flat plate


@pytest.mark.parametrize("shell_thickness", [0.0, 0.5])
def test_straight_rib_on_a_plate_is_a_box(shell_thickness):
    """Plate 20 x 10 x h_s and a rib 16 long, 1 + 0.5 wide, 3 tall on it: ``A h_s + l (w_l + w_r) h`` exactly."""
    vertices, faces = _plate()
    rib = _rib([[2.0, 5, 0], [7, 5, 0], [18, 5, 0]], 1.0, 0.5, 3.0)
    mesh = rib_solid(vertices, faces, shell_thickness, [rib], tolerances=EXACT_ENDS)
    _valid(mesh)
    assert mesh.shell_volume == pytest.approx(200 * shell_thickness, rel=1e-12)
    assert mesh.rib_volume == pytest.approx(16 * 1.5 * 3.0, rel=1e-12)
    assert mesh.bodies == 1
    overlapping = rib_solid(vertices, faces, shell_thickness, [rib])  # reaching 1 um past either end
    assert overlapping.rib_volume == pytest.approx((16 + 2e-3) * 1.5 * 3.0, rel=1e-12)
    low, high = mesh.manifold.bounding_box()[:3], mesh.manifold.bounding_box()[3:]
    assert high[2] == pytest.approx(shell_thickness + 3.0) and low[1] == pytest.approx(0.0 if shell_thickness else 4.5)


@pytest.mark.parametrize("thickness", [(3.0, 3.0), (1.0, 4.0)])
def test_centred_rib_holds_the_standing_ribs_volume_half_on_each_face(thickness):
    """A centred rib passes through the 0.5 mm plate and reaches h / 2 beyond each face: the same
    ``l (w_l + w_r) mean(h)`` outside the slab as standing, from z = -h / 2 to h_s + h / 2."""
    vertices, faces = _plate()
    standing = _rib([[2.0, 5, 0], [18, 5, 0]], 1.0, 0.5, 0.0)
    standing = replace(standing, thickness=np.asarray(thickness, dtype=float))
    centred = replace(standing, centered=True)
    meshes = [rib_solid(vertices, faces, 0.5, [rib], tolerances=EXACT_ENDS) for rib in (standing, centred)]
    for mesh in meshes:
        _valid(mesh)
        assert mesh.bodies == 1
        assert mesh.rib_volume == pytest.approx(16 * 1.5 * np.mean(thickness), rel=1e-9)
    low, high = meshes[1].manifold.bounding_box()[:3], meshes[1].manifold.bounding_box()[3:]
    assert (low[2], high[2]) == pytest.approx((-max(thickness) / 2, 0.5 + max(thickness) / 2))


@pytest.mark.parametrize("ends", [((1.0, 0.5, 3.0), (0.2, 0.1, 3.0)), ((0.5, 0.5, 1.0), (0.5, 0.5, 4.0)),
                                  ((2.0, 0.1, 0.5), (0.1, 1.0, 2.5))])
def test_tapered_rib_holds_its_linear_section_area(ends):
    """Along an edge ``h`` and ``w h`` are linear (:func:`kernel.reinforcement.streams.section_at`): on a flat plate the
    rib holds ``l (S_0 + S_1) / 2`` with ``S = (w_l + w_r) h``, to the sweep's splitting tolerance (0.2 %), and
    exactly when only one of width and thickness varies (planar quads)."""
    (left_0, right_0, thickness_0), (left_1, right_1, thickness_1) = ends
    vertices, faces = _plate()
    rib = RibStream(np.array([[3.0, 5, 0], [17, 5, 0]]), np.tile([0.0, 0, 1], (2, 1)), np.tile([0.0, 1, 0], (2, 1)),
                    np.array([thickness_0, thickness_1]), np.array([left_0, left_1]), np.array([right_0, right_1]),
                    np.array([0]))
    mesh = rib_solid(vertices, faces, 0.0, [rib], tolerances=EXACT_ENDS)
    _valid(mesh)
    expected = 14 * ((left_0 + right_0) * thickness_0 + (left_1 + right_1) * thickness_1) / 2
    exact = thickness_0 == thickness_1 or (left_0, right_0) == (left_1, right_1)
    assert mesh.volume == pytest.approx(expected, rel=1e-12 if exact else 2e-3)


def test_closed_square_loop_is_a_mitered_frame():
    """A closed stream around a 6 mm square, 0.5 wide outside and 1 inside, 2 tall: ``h ((s + 2 w_r)^2 -
    (s - 2 w_l)^2)``: its corners are 90 degree miters (and a closed rib has no ends to overlap)."""
    vertices, faces = _plate()
    square = np.array([[7.0, 2, 0], [13, 2, 0], [13, 8, 0], [7, 8, 0]])
    rib = _rib(square, 1.0, 0.5, 2.0, closed=True)
    mesh = rib_solid(vertices, faces, 0.0, [rib])
    _valid(mesh)
    assert mesh.volume == pytest.approx(2.0 * ((6 + 1.0) ** 2 - (6 - 2.0) ** 2), rel=1e-12)
    assert mesh.manifold.genus() == 1


def test_plate_slab_is_area_times_thickness():
    vertices, faces = _plate()
    slab_vertices, slab_faces = shell_slab(vertices, faces, 0.75)
    solid = trimesh.Trimesh(slab_vertices, slab_faces)
    assert solid.is_watertight and solid.volume == pytest.approx(150.0, rel=1e-12)
    assert len(slab_faces) == 2 * len(faces) + 2 * 12  # 12 boundary edges on a 4 x 2 grid


def test_closed_shell_slab_has_no_walls():
    sphere = trimesh.creation.icosphere(subdivisions=2, radius=10.0)
    slab_vertices, slab_faces = shell_slab(sphere.vertices, sphere.faces, 1.0)
    assert len(slab_faces) == 2 * len(sphere.faces)
    solid = trimesh.Trimesh(slab_vertices, slab_faces)
    assert solid.is_watertight
    assert solid.volume == pytest.approx(sphere.volume * (1.1 ** 3 - 1), rel=1e-3)  # the offset is nearly a scaling


def test_rib_over_the_boundary_is_trimmed():
    """A rib running past the plate's end is cut flush with it (the outline prism)."""
    vertices, faces = _plate()
    mesh = rib_solid(vertices, faces, 0.5, [_rib([[10.0, 5, 0], [25, 5, 0]], 0.5, 0.5, 2.0)], tolerances=EXACT_ENDS)
    _valid(mesh)
    assert mesh.rib_volume == pytest.approx(10 * 1.0 * 2.0, rel=1e-9)
    assert mesh.manifold.bounding_box()[3] == pytest.approx(20.0)


def test_sharp_turn_is_clamped_and_stays_a_clean_sweep():
    """A 120 degree turn of a rib 6 + 6 wide on 8 mm edges: the inner corners would move back 6 tan 60 = 10.4 mm
    along each edge; the clamp narrows that side so that the sweep does not pass through itself."""
    vertices, faces = shell_samples.grid_plate(40.0, 40.0, 4, 4)
    corner = np.array([20.0, 15, 0])
    turn = np.radians(120)
    points = [corner - [8, 0, 0], corner, corner + 8 * np.array([math.cos(turn), math.sin(turn), 0])]
    rib = _rib(points, 6.0, 6.0, 2.0)
    pieces = rib_pieces(vertices, faces, 0.0, [rib])
    assert pieces.clamped_sections > 0
    assert _crossings(*to_arrays(pieces.ribs[0])) == 0
    outer = 6 * 16 + 6 ** 2 * math.tan(turn / 2)  # the mitered outer half, kept whole
    assert 2 * outer < pieces.ribs[0].volume() < 2 * (outer + 6 * 16)
    _valid(fuse(pieces, [rib]))


def test_section_turning_over_is_an_error():
    """A 10 mm tall rib whose centre line bends up by 45 degrees after 1 mm: its top corners move back
    10 tan(22.5) = 4.1 mm, past the part before, whatever its width."""
    vertices, faces = _plate()
    rib = _rib([[5.0, 5, 0], [6, 5, 0], [7, 5, 1]], 0.5, 0.5, 10.0)
    with pytest.raises(GeometryError, match="turns over"):
        rib_pieces(vertices, faces, 0.0, [rib])


def test_negative_shell_thickness_is_an_error():
    vertices, faces = _plate()
    with pytest.raises(ValueError, match="shell_thickness"):
        rib_pieces(vertices, faces, -1.0, [])
    with pytest.raises(ValueError, match="thickness"):
        shell_slab(vertices, faces, 0.0)


def test_nothing_to_fuse_is_an_error():
    vertices, faces = _plate()
    with pytest.raises(GeometryError, match="nothing to fuse"):
        rib_solid(vertices, faces, 0.0, [])


# ---------------------------------------------------------------------------
# The shelf and the bowl


def _corner_terms(design):
    """``sum_e l_e (w h)_e - V``: the quadratic (corner) part of (3.1) that the solid counts its own way."""
    beams = design.beams
    return float(np.sum(design.width * design.thickness * beams.edge_length[beams.block_edge])) - design.volume


@pytest.mark.parametrize("which", ["shelf", "shelf_uniform", "bowl"])
def test_corner_volume_is_the_quadratic_part_of_the_cell_volume(which, shelf, shelf_uniform, bowl):
    """Q is small against the volume where the ribs are narrow (the uniform start's shelf, the bowl: under 2 %);
    the default shelf's ribs gather into few cells that they fill more, which (3.1) counts (Q 4.3 % of 387.6 mm^3)."""
    design = {"shelf": shelf, "shelf_uniform": shelf_uniform, "bowl": bowl}[which][2]
    assert corner_volume(design) == pytest.approx(_corner_terms(design), rel=1e-12)
    assert 0 < corner_volume(design) < (0.05 if which == "shelf" else 0.02) * design.volume


def test_shelf_is_one_watertight_body(shelf_mesh):
    _valid(shelf_mesh)
    assert shelf_mesh.bodies == 1
    assert len(shelf_mesh.manifold.decompose()) == 1
    assert len(trimesh.Trimesh(shelf_mesh.vertices, shelf_mesh.faces, process=False).split(only_watertight=False)) == 1


def test_shelf_volume_is_the_slab_plus_the_optimizers_ribs(shelf, shelf_mesh):
    """Flat: the slab is 80 x 38 x 0.5 exactly; the ribs hold the blocks' first-order volume less their crossings'
    overlaps, and (3.1) that volume less its corner terms Q, so they agree within Q (4.3 % of the ribs here;
    1.1 % for the uniform start's narrower ribs)."""
    problem, _, design = shelf
    assert shelf_mesh.shell_volume == pytest.approx(80 * 38 * problem.shell_thickness, rel=1e-12)
    assert shelf_mesh.volume == pytest.approx(shelf_mesh.shell_volume + shelf_mesh.rib_volume, rel=1e-12)
    assert abs(shelf_mesh.rib_volume - design.volume) <= _corner_terms(design)
    assert _corner_terms(design) < 0.05 * design.volume


def test_bowl_is_one_watertight_body_of_ribs(bowl_mesh):
    _valid(bowl_mesh)
    assert bowl_mesh.shell_volume == 0.0 and bowl_mesh.bodies == 1
    assert len(bowl_mesh.manifold.decompose()) == 1
    assert any(rib.closed for rib in bowl_mesh.streams)


def test_bowl_volume_is_the_optimizers_on_a_sphere(bowl, bowl_mesh):
    """The ribs stand inside a sphere of radius R along its normals and follow its surface: a rib of section
    ``S`` over a chord ``l`` (angle theta) holds ``S l theta / (2 sin(theta / 2)) (1 - h / 2R)`` (2.2 % less than
    flat here). With that factor c the solid matches the optimizer's volume within c Q."""
    _, _, design = bowl
    flat = curved = 0.0
    for rib in bowl_mesh.streams:
        following = np.roll(np.arange(len(rib.points)), -1)[: rib.segment_count]
        chords = np.linalg.norm(rib.points[following] - rib.points[: rib.segment_count], axis=1)
        area = (rib.width_left + rib.width_right) * rib.thickness
        pieces = chords * (area[: rib.segment_count] + area[following]) / 2
        angle = 2 * np.arcsin(chords / (2 * BOWL_RADIUS))
        height = (rib.thickness[: rib.segment_count] + rib.thickness[following]) / 2
        flat += pieces.sum()
        curved += np.sum(pieces * angle / (2 * np.sin(angle / 2)) * (1 - height / (2 * BOWL_RADIUS)))
    factor = curved / flat
    assert 0.97 < factor < 0.99
    assert abs(bowl_mesh.rib_volume - factor * design.volume) <= factor * _corner_terms(design)


def test_bowl_ribs_sit_on_the_surface(bowl_mesh):
    """Stream edges are split until the ribs' base is within the surface deviation (0.01 mm) of the surface;
    the flat base of a rib w wide leaves the sphere by w^2 / 2R more."""
    widest = max(float(np.max(rib.width_left + rib.width_right)) for rib in bowl_mesh.streams)
    assert bowl_mesh.largest_base_gap <= 0.01 + widest ** 2 / (2 * BOWL_RADIUS) + 1e-3


@pytest.mark.parametrize("which", ["shelf", "bowl"])
def test_sweeps_do_not_pass_through_themselves(which, shelf, bowl):
    problem, network, design = shelf if which == "shelf" else bowl
    ribs = rib_streams(network, design)
    pieces = rib_pieces(problem.vertices, problem.faces, problem.shell_thickness, ribs)
    assert pieces.clamped_sections == 0
    for solid in pieces.ribs:
        assert _crossings(*to_arrays(solid)) == 0


def test_batched_union_equals_a_loop_of_unions(shelf_pieces, shelf_mesh):
    _, pieces = shelf_pieces
    solids = pieces.solids
    looped = solids[0]
    for solid in solids[1:]:
        looped = looped + solid
        looped.num_tri()  # evaluate each union in turn (manifold3d would otherwise batch the lazy tree)
    looped = looped ^ pieces.outline
    assert looped.status() == manifold3d.Error.NoError
    assert looped.volume() == pytest.approx(shelf_mesh.volume, rel=1e-9)


def test_min_feature_solid_has_printable_ribs(shelf):
    problem, network, design = shelf
    mesh = rib_solid_mesh(problem, network, design, min_feature=0.4)
    _valid(mesh)
    assert mesh.bodies == 1
    kept = np.concatenate([rib.edges for rib in mesh.streams])
    assert 0 < len(kept) == len(np.unique(kept)) < len(network.edges)  # the traces went
    for rib in mesh.streams:
        assert np.all(rib.thickness >= 0.4) and np.all(rib.width_left + rib.width_right >= 0.4 - 1e-12)


def test_min_feature_keeps_traces_without_a_shell(bowl):
    problem, network, design = bowl
    mesh = rib_solid_mesh(problem, network, design, min_feature=0.3)
    kept = np.concatenate([rib.edges for rib in mesh.streams])
    assert np.array_equal(np.sort(kept), np.arange(len(network.edges)))
    assert mesh.bodies == 1


@pytest.mark.parametrize("suffix", [".stl", ".3mf"])
def test_export_round_trips(shelf_mesh, tmp_path, suffix):
    path = tmp_path / f"shelf{suffix}"
    written = (shelf_mesh.write_stl if suffix == ".stl" else shelf_mesh.write_3mf)(path)
    assert written == path and path.stat().st_size > 0
    loaded = trimesh.load(path, force="mesh", process=False)
    assert len(loaded.faces) == len(shelf_mesh.faces)
    assert loaded.volume == pytest.approx(shelf_mesh.volume, rel=1e-5)  # STL stores float32
    if suffix == ".3mf":  # indexed, like the mesh itself
        assert loaded.is_watertight and len(loaded.vertices) == len(shelf_mesh.vertices)


def test_export_needs_its_suffix(shelf_mesh, tmp_path):
    with pytest.raises(ValueError, match=r"\.3mf"):
        shelf_mesh.write_3mf(tmp_path / "shelf.stl")
    assert not list(tmp_path.iterdir())
