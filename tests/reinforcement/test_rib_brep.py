"""Tests of the reinforced shell as one B-rep solid (thesis 003 §3.7 "Inflation"): closed forms on a flat
plate, then the shelf: one valid solid, the same volume as the mesh, a STEP round trip, and the batched fuse
against a loop of pairwise fuses."""

from __future__ import annotations

import math
from dataclasses import replace
from types import SimpleNamespace

import build123d as bd
import numpy as np
import pytest
from OCP.BRepAlgoAPI import BRepAlgoAPI_Cut
from OCP.BRepCheck import BRepCheck_Analyzer

from kernel.samples import shells as shell_samples
from kernel.core.errors import GeometryError
from kernel.brep.export import read_step_bodies
from kernel.reinforcement.brep import (
    RIB_BREP_TOLERANCES,
    RibBrepTolerances,
    rib_brep_pieces,
    rib_solid_brep,
    rib_solid_brep_from_streams,
    rib_stream_breps,
    shell_slab_brep,
    write_step,
)
from kernel.reinforcement.fuse import finish, fuse_batched, fuse_checked, fuse_one_by_one, mesh_union_volume
from kernel.reinforcement.mesh import rib_solid_mesh
from kernel.reinforcement.streams import RibStream, rib_streams
from kernel.reinforcement.pipeline import reinforce

SHELF_LENGTH, SHELF_WIDTH = 80.0, 38.0
"""mm, :func:`kernel.samples.shells.shelf`."""
END_OVERLAP = RIB_BREP_TOLERANCES.sections.end_overlap
"""mm: how far an open rib reaches past its end vertices."""


@pytest.fixture(scope="module")
def shelf():
    problem = shell_samples.shelf(resolution=0.5)
    result = reinforce(problem)
    return problem, result.network, result.design


@pytest.fixture(scope="module")
def shelf_brep(shelf):
    return rib_solid_brep(*shelf)


def plate_network(length: float, width: float) -> SimpleNamespace:
    """A flat ``length`` x ``width`` plate in z = 0 as a network of four triangles, with a middle edge along x.

    Vertices 5 = (0, width / 2) and 2 = (length, width / 2) end the middle edge.
    """
    vertices = np.array([(0, 0, 0), (length, 0, 0), (length, width / 2, 0), (length, width, 0), (0, width, 0),
                         (0, width / 2, 0)], dtype=float)
    triangles = np.array([(0, 1, 2), (0, 2, 5), (5, 2, 3), (5, 3, 4)], dtype=np.int64)
    sides = np.sort(np.stack([triangles, np.roll(triangles, -1, axis=1)], axis=2).reshape(-1, 2), axis=1)
    edges, counts = np.unique(sides, axis=0, return_counts=True)
    return SimpleNamespace(vertices=vertices, vertex_normals=np.tile([0.0, 0.0, 1.0], (6, 1)), triangles=triangles,
                           edges=edges, is_boundary=counts == 1)


def straight_rib(network, thickness=(2.0, 2.0), width_left=0.3, width_right=0.2) -> RibStream:
    """The rib along the plate's middle edge, from x = 0 to x = length."""
    edge = int(np.flatnonzero((network.edges[:, 0] == 2) & (network.edges[:, 1] == 5))[0])
    return RibStream(points=network.vertices[[5, 2]], normals=network.vertex_normals[[5, 2]],
                     across=np.tile([0.0, 1.0, 0.0], (2, 1)), thickness=np.asarray(thickness, dtype=float),
                     width_left=np.full(2, width_left), width_right=np.full(2, width_right), edges=np.array([edge]))


def is_valid(shape) -> bool:
    return BRepCheck_Analyzer(shape.wrapped).IsValid()


# ---------------------------------------------------------------------------
# Closed forms on a flat plate


def test_slab_of_a_plate_is_the_plate_box():
    network = plate_network(40.0, 20.0)
    slab = shell_slab_brep(network, 1.5)
    assert is_valid(slab)
    assert slab.volume == pytest.approx(40.0 * 20.0 * 1.5, rel=1e-12)
    assert len(slab.faces()) == 6  # coplanar triangles merged


@pytest.mark.parametrize("thickness", [(2.0, 2.0), (1.0, 3.0)])
def test_straight_rib_on_a_plate_adds_its_box(thickness):
    """Slab + rib = L W h_s + L (w_l + w_r) mean(h): the ends are cut back flush with the plate's sides."""
    length, width, shell_thickness = 40.0, 20.0, 0.5
    network = plate_network(length, width)
    rib = straight_rib(network, thickness)
    brep = rib_solid_brep_from_streams(network, shell_thickness, [rib])
    assert is_valid(brep.solid) and len(brep.solid.solids()) == 1
    assert brep.shell_volume == pytest.approx(length * width * shell_thickness, rel=1e-12)
    assert brep.rib_volume == pytest.approx(length * 0.5 * np.mean(thickness), rel=1e-9)
    bounds = brep.solid.bounding_box()
    assert (bounds.min.X, bounds.max.X) == pytest.approx((0.0, length), abs=1e-9)


@pytest.mark.parametrize("thickness", [(2.0, 2.0), (1.0, 3.0)])
def test_centred_rib_on_a_plate_adds_the_same_box_across_the_plate(thickness):
    """Centred (half the rib beyond each face of the plate): one valid solid of the standing rib's volume,
    from z = -h / 2 to h_s + h / 2, and the mesh's volume."""
    length, width, shell_thickness = 40.0, 20.0, 0.5
    network = plate_network(length, width)
    rib = replace(straight_rib(network, thickness), centered=True)
    brep = rib_solid_brep_from_streams(network, shell_thickness, [rib])
    assert is_valid(brep.solid) and len(brep.solid.solids()) == 1
    assert brep.rib_volume == pytest.approx(length * 0.5 * np.mean(thickness), rel=1e-9)
    bounds = brep.solid.bounding_box()
    # abs: the flush cut takes the tapered end back along its sloping rail, by well under 0.1 um of height
    assert (bounds.min.Z, bounds.max.Z) == pytest.approx((-max(thickness) / 2, shell_thickness + max(thickness) / 2),
                                                         abs=1e-4)


def test_rib_without_a_shell_is_its_box_with_the_end_overlap():
    length, width = 40.0, 20.0
    network = plate_network(length, width)
    brep = rib_solid_brep_from_streams(network, 0.0, [straight_rib(network)])
    assert brep.shell_volume == 0.0
    assert brep.volume == pytest.approx((length + 2 * END_OVERLAP) * 0.5 * 2.0, rel=1e-9)


def test_crossing_ribs_count_their_crossing_once():
    """Two ribs crossing at right angles: the sum of the two boxes less the shared column."""
    network = plate_network(40.0, 20.0)
    along = straight_rib(network, width_left=0.25, width_right=0.25)
    vertices = np.array([(20.0, 0.0, 0.0), (20.0, 20.0, 0.0)])
    across = RibStream(points=vertices, normals=np.tile([0.0, 0.0, 1.0], (2, 1)),
                       across=np.tile([-1.0, 0.0, 0.0], (2, 1)), thickness=np.full(2, 2.0),
                       width_left=np.full(2, 0.5), width_right=np.full(2, 0.5), edges=np.array([0]))
    solids, _ = rib_stream_breps([along, across], 0.0)
    long_box = (40.0 + 2 * END_OVERLAP) * 0.5 * 2.0
    cross_box = (20.0 + 2 * END_OVERLAP) * 1.0 * 2.0
    expected = long_box + cross_box - 0.5 * 1.0 * 2.0
    assert finish(fuse_batched(solids)).volume == pytest.approx(expected, rel=1e-9)
    assert finish(fuse_checked(None, solids, 1e-9)).volume == pytest.approx(expected, rel=1e-9)
    assert mesh_union_volume(solids) == pytest.approx(expected, rel=1e-9)


# ---------------------------------------------------------------------------
# The shelf


def test_shelf_is_one_valid_solid(shelf_brep):
    assert is_valid(shelf_brep.solid)
    assert len(shelf_brep.solid.solids()) == 1
    assert shelf_brep.volume == pytest.approx(shelf_brep.solid.volume, rel=1e-12)
    assert shelf_brep.shell_volume == pytest.approx(SHELF_LENGTH * SHELF_WIDTH * 0.5, rel=1e-9)
    assert shelf_brep.rib_volume > 0
    assert shelf_brep.chordal_error == pytest.approx(0.0, abs=1e-9)  # a flat shell: the network is the surface
    assert set(shelf_brep.seconds) == {"pieces", "fuse", "finish"}


def test_shelf_volume_is_the_mesh_volume(shelf, shelf_brep):
    mesh = rib_solid_mesh(*shelf)
    assert shelf_brep.volume == pytest.approx(mesh.volume, rel=1e-2)
    assert shelf_brep.rib_volume == pytest.approx(mesh.rib_volume, rel=1e-2)


def test_shelf_ribs_stay_inside_the_outline(shelf, shelf_brep):
    """Nothing hangs over the shelf's sides: the solid lies in the plate's prism."""
    problem, network, _ = shelf
    margin = 10.0
    outline = shell_slab_brep(network, problem.shell_thickness + 2 * margin, start=-margin)
    over = bd.Shape.cast(BRepAlgoAPI_Cut(shelf_brep.solid.wrapped, outline.wrapped).Shape())
    assert over.volume < 1e-9
    bounds = shelf_brep.solid.bounding_box()
    assert (bounds.min.X, bounds.min.Y, bounds.max.X, bounds.max.Y) == pytest.approx(
        (0.0, 0.0, SHELF_LENGTH, SHELF_WIDTH), abs=1e-6)


def test_shelf_step_round_trip(shelf_brep, tmp_path):
    path = write_step(shelf_brep, tmp_path / "shelf.step")
    (solid,) = read_step_bodies(path).values()
    assert is_valid(solid)
    assert solid.volume == pytest.approx(shelf_brep.volume, rel=1e-6)


def test_batched_fuse_equals_a_loop_of_fuses(shelf):
    """On the slab and a dozen of the shelf's ribs (streams and diagonals)."""
    problem, network, design = shelf
    streams = rib_streams(network, design)
    chosen = [rib for rib in streams if not rib.diagonal][:6] + [rib for rib in streams if rib.diagonal][:6]
    pieces = rib_brep_pieces(network, problem.shell_thickness, chosen)
    batched = finish(fuse_checked(pieces.shell, pieces.ribs, 1e-6))
    looped = finish(fuse_one_by_one(pieces.solids))
    ribs_only = finish(fuse_batched(pieces.ribs[:6]))
    assert is_valid(batched) and is_valid(looped) and is_valid(ribs_only)
    assert batched.volume == pytest.approx(looped.volume, rel=1e-9)
    assert pieces.shell_volume < batched.volume < sum(solid.volume for solid in pieces.solids)


def test_full_shelf_keeps_its_slab_and_matches_the_mesh():
    """The thesis-size shelf (67 ribs), where one fuse of the slab with all the ribs at once lost the slab.

    The B-rep must hold the slab and the ribs (inclusion-exclusion of the
    pieces) and agree with the manifold3d union of the same sections to 1 %.
    """
    problem = shell_samples.shelf()
    result = reinforce(problem)
    brep = rib_solid_brep(problem, result.network, result.design)
    mesh = rib_solid_mesh(problem, result.network, result.design)
    assert is_valid(brep.solid) and len(brep.solid.solids()) == 1
    assert brep.shell_volume == pytest.approx(SHELF_LENGTH * SHELF_WIDTH * 0.5, rel=1e-9)
    assert brep.volume > brep.shell_volume + 0.9 * result.design.volume
    assert brep.volume == pytest.approx(mesh.volume, rel=1e-2)


# ---------------------------------------------------------------------------
# Raise paths


def test_slab_needs_a_positive_thickness():
    with pytest.raises(ValueError, match="shell_thickness"):
        shell_slab_brep(plate_network(10.0, 10.0), 0.0)
    with pytest.raises(ValueError, match="start"):
        shell_slab_brep(plate_network(10.0, 10.0), 1.0, start=math.nan)


def test_negative_shell_thickness_is_refused():
    network = plate_network(10.0, 10.0)
    with pytest.raises(ValueError, match="shell_thickness"):
        rib_stream_breps([straight_rib(network)], -1.0)
    with pytest.raises(ValueError, match="shell_thickness"):
        rib_brep_pieces(network, -1.0, [])


def test_nothing_to_fuse():
    with pytest.raises(GeometryError, match="nothing to fuse"):
        fuse_batched([])
    with pytest.raises(GeometryError, match="nothing to fuse"):
        fuse_one_by_one([])


def test_loose_rib_is_a_geometry_error():
    """Without a shell, two ribs that do not meet leave two solids."""
    network = plate_network(40.0, 20.0)
    rib = straight_rib(network)
    apart = replace(rib, points=rib.points + [0.0, 5.0, 0.0])
    with pytest.raises(GeometryError, match="2 solids"):
        rib_solid_brep_from_streams(network, 0.0, [rib, apart])


@pytest.mark.parametrize("name, value", [("planarity", 0.0), ("sewing", -1.0), ("volume", math.inf)])
def test_tolerances_are_checked(name, value):
    with pytest.raises(ValueError, match=name):
        RibBrepTolerances(**{name: value})
    with pytest.raises(TypeError, match="sections"):
        RibBrepTolerances(sections=1e-3)


def test_step_path_needs_a_step_suffix(tmp_path):
    network = plate_network(10.0, 10.0)
    brep = rib_solid_brep_from_streams(network, 0.5, [])
    with pytest.raises(ValueError, match="step"):
        write_step(brep, tmp_path / "slab.stl")
    assert not (tmp_path / "slab.stl").exists()
