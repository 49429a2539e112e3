"""Tetrahedral meshes of casts by fTetWild: orientation, a closed boundary, volumes, the envelope, the embedding."""

from __future__ import annotations

import sys
from itertools import permutations

import numpy as np
import pytest
import trimesh

import kernel.tet_mesh as tet_mesh
from conftest import shared_mesh_path
from kernel.booleans import GeometryError
from kernel.mesh_io import check_mesh, read_mesh
from kernel.parameters import ParameterError
from kernel.shape_distance import bounding_box_diagonal, directed_hausdorff, surface_distance
from kernel.arap import tet_volumes
from kernel.tet_mesh import EDGE_LENGTH_RATIO, ENVELOPE_RATIO, boundary_of, locate_points, tetrahedralize

SPHERE_RADIUS = 10.0
CUBE_SIDE = 20.0


def _sphere() -> trimesh.Trimesh:
    return trimesh.creation.icosphere(subdivisions=3, radius=SPHERE_RADIUS)


def _input(name: str) -> trimesh.Trimesh:
    if name == "cube":
        return trimesh.creation.box((CUBE_SIDE,) * 3)
    if name == "sphere":
        return _sphere()
    if name == "torus":
        return trimesh.creation.torus(major_radius=10.0, minor_radius=4.0, major_sections=32, minor_sections=16)
    return read_mesh(shared_mesh_path("spot", "spot_low_resolution.obj"))


NAMES = ["cube", "sphere", "torus", "spot"]
GENUS = {"cube": 0, "sphere": 0, "torus": 1, "spot": 0}
_MESHED: dict = {}


def _meshed(name: str):
    """(input mesh, TetMesh, progress calls) with default settings, each tetrahedralized once."""
    if name not in _MESHED:
        mesh = _input(name)
        calls = []
        result = tetrahedralize(mesh.vertices, mesh.faces, progress=lambda *call: calls.append(call))
        _MESHED[name] = (mesh, result, calls)
    return _MESHED[name]


@pytest.fixture(scope="module", params=NAMES)
def meshed(request):
    """(name, input mesh, TetMesh, progress calls)."""
    return (request.param, *_meshed(request.param))


def _cube_tets() -> tuple[np.ndarray, np.ndarray]:
    """The unit cube as six positively oriented tetrahedra around its diagonal (Kuhn)."""
    vertices = np.array([[x, y, z] for x in (0, 1) for y in (0, 1) for z in (0, 1)], dtype=float)
    index = {tuple(vertex): number for number, vertex in enumerate(vertices.astype(int))}
    tets = []
    for order in permutations(range(3)):
        path = [np.zeros(3, dtype=int)]
        for axis in order:
            path.append(path[-1] + np.eye(3, dtype=int)[axis])
        tets.append([index[tuple(corner)] for corner in path])
    tets = np.array(tets)
    flipped = tet_volumes(vertices, tets) < 0
    tets[flipped] = tets[flipped][:, [0, 2, 1, 3]]
    return vertices, tets


# -- invariants of every result ------------------------------------------------------------------


def test_arrays_have_the_declared_shapes_and_types_and_are_read_only(meshed):
    _, mesh, result, _ = meshed
    assert result.vertices.dtype == np.float64 and result.vertices.shape[1] == 3
    for array, width in [(result.tets, 4), (result.boundary_faces, 3), (result.input_barycentric, 4)]:
        assert array.ndim == 2 and array.shape[1] == width
    for array in (result.tets, result.boundary_faces, result.boundary_tets, result.surface_vertices, result.input_tets):
        assert array.dtype == np.int64
    assert len(result.boundary_tets) == len(result.boundary_faces)
    assert result.input_tets.shape == (len(mesh.vertices),) and result.input_barycentric.shape == (len(mesh.vertices), 4)
    assert not result.tets.flags.writeable and not result.vertices.flags.writeable
    assert np.array_equal(np.unique(result.tets), np.arange(len(result.vertices)))  # no unused vertices


def test_every_tetrahedron_has_positive_volume(meshed):
    _, _, result, _ = meshed
    assert np.all(result.volumes > 0)


def test_the_boundary_is_closed_manifold_and_outward(meshed):
    _, _, result, _ = meshed
    check = check_mesh(result.vertices, result.boundary_faces)
    assert check.problems() == [] and check.volume > 0
    np.testing.assert_array_equal(result.surface_vertices, np.unique(result.boundary_faces))


def test_each_boundary_face_is_an_outward_face_of_its_tetrahedron(meshed):
    _, _, result, _ = meshed
    owners = result.tets[result.boundary_tets]
    assert (owners[:, :, None] == result.boundary_faces[:, None, :]).any(axis=1).all()
    opposite = np.array([np.setdiff1d(tet, face)[0] for tet, face in zip(owners, result.boundary_faces)])
    inward = tet_volumes(result.vertices, np.column_stack([result.boundary_faces, opposite]))
    assert np.all(inward < 0)  # the tetrahedron's fourth corner lies behind its outward boundary face


def test_the_tetrahedra_fill_exactly_what_the_boundary_encloses(meshed):
    _, _, result, _ = meshed
    enclosed = check_mesh(result.vertices, result.boundary_faces).volume
    assert result.volume == pytest.approx(enclosed, rel=1e-9)


def test_the_volume_is_the_input_volume_within_the_envelope(meshed):
    _, mesh, result, _ = meshed
    assert result.input_volume == pytest.approx(mesh.volume, rel=1e-12)
    assert abs(result.volume - mesh.volume) <= result.envelope * mesh.area


def test_the_topology_is_kept(meshed):
    name, _, result, _ = meshed
    faces = np.unique(np.sort(result.tets[:, tet_mesh._OUTWARD_FACES].reshape(-1, 3), axis=1), axis=0)
    edges = np.unique(np.sort(np.concatenate([faces[:, [0, 1]], faces[:, [1, 2]], faces[:, [0, 2]]]), axis=1), axis=0)
    solid_euler = len(result.vertices) - len(edges) + len(faces) - len(result.tets)
    surface = trimesh.Trimesh(result.vertices, result.boundary_faces, process=False)
    assert surface.euler_number == 2 - 2 * GENUS[name]
    assert solid_euler == 1 - GENUS[name]  # a ball, or a solid torus


def test_the_boundary_stays_within_the_envelope_and_the_measured_hausdorff_is_stated(meshed):
    _, mesh, result, _ = meshed
    diagonal = bounding_box_diagonal(mesh.vertices)
    assert result.envelope == pytest.approx(ENVELOPE_RATIO * diagonal)
    assert result.edge_length == pytest.approx(EDGE_LENGTH_RATIO * diagonal)
    outward = directed_hausdorff(result.vertices, result.boundary_faces, mesh.vertices, mesh.faces)
    assert outward <= result.envelope  # fTetWild's guarantee
    assert 0 <= result.hausdorff <= result.envelope
    assert surface_distance(result.vertices[result.surface_vertices], mesh.vertices, mesh.faces).max() <= result.envelope


def test_the_input_vertices_ride_along_with_any_affine_motion(meshed):
    _, mesh, result, _ = meshed
    scale = bounding_box_diagonal(mesh.vertices)
    np.testing.assert_allclose(result.input_positions(), mesh.vertices, atol=1e-12 * scale)
    rotation = np.linalg.qr(np.random.default_rng(4).normal(size=(3, 3)))[0]
    shear = np.array([[1.0, 0.3, 0.0], [0.0, 1.2, 0.0], [0.1, 0.0, 0.9]])
    motion = rotation @ shear
    moved = result.input_positions(result.vertices @ motion.T + [5.0, -2.0, 1.0])
    np.testing.assert_allclose(moved, mesh.vertices @ motion.T + [5.0, -2.0, 1.0], atol=1e-11 * scale)
    np.testing.assert_allclose(result.input_barycentric.sum(axis=1), 1.0, atol=1e-12)


def test_progress_counts_up_to_its_total(meshed):
    _, _, _, calls = meshed
    assert [done for done, _, _ in calls] == [0, 1, 2, 3, 4] and {total for _, total, _ in calls} == {4}
    assert all(isinstance(message, str) and message for _, _, message in calls)


# -- closed forms --------------------------------------------------------------------------------


def test_the_cube_holds_its_side_cubed():
    _, result, _ = _meshed("cube")
    assert result.volume == pytest.approx(CUBE_SIDE**3, abs=result.envelope * 6 * CUBE_SIDE**2)


def test_the_sphere_lies_between_its_inscribed_and_circumscribed_balls():
    mesh, result, _ = _meshed("sphere")
    inradius = float(surface_distance(np.zeros((1, 3)), mesh.vertices, mesh.faces)[0])
    ball = 4.0 / 3.0 * np.pi
    assert ball * (inradius - result.envelope) ** 3 <= result.volume <= ball * (SPHERE_RADIUS + result.envelope) ** 3
    assert result.volume == pytest.approx(ball * SPHERE_RADIUS**3, rel=0.01)


def test_a_larger_envelope_and_edge_length_are_honoured_and_give_fewer_tetrahedra():
    mesh, default, _ = _meshed("sphere")
    envelope, edge_length = 0.2, 5.0
    coarse = tetrahedralize(mesh.vertices, mesh.faces, edge_length=edge_length, envelope=envelope, threads=1)
    assert (coarse.envelope, coarse.edge_length) == (envelope, edge_length)
    assert len(coarse.tets) < len(default.tets)
    assert np.all(coarse.volumes > 0) and coarse.hausdorff <= envelope


def test_an_inside_out_surface_is_still_meshed_by_winding_number():
    # fTetWild keeps |winding number| > 1/2; the inverted input has no valid volume to compare with.
    box = trimesh.creation.box((CUBE_SIDE,) * 3)
    result = tetrahedralize(box.vertices, box.faces[:, ::-1])
    assert np.isnan(result.input_volume)
    assert np.all(result.volumes > 0) and check_mesh(result.vertices, result.boundary_faces).problems() == []
    assert result.volume == pytest.approx(CUBE_SIDE**3, abs=result.envelope * 6 * CUBE_SIDE**2)


# -- locating points -----------------------------------------------------------------------------


def test_points_inside_are_located_in_a_containing_tetrahedron():
    vertices, tets = _cube_tets()
    faces, owners = boundary_of(tets)
    points = np.random.default_rng(2).random((500, 3))
    found, barycentric = locate_points(points, vertices, tets, faces, owners)
    assert barycentric.min() >= -tet_mesh.INSIDE
    np.testing.assert_allclose(np.einsum("kc,kcd->kd", barycentric, vertices[tets[found]]), points, atol=1e-12)


def test_points_outside_extrapolate_from_the_nearest_boundary_face():
    vertices, tets = _cube_tets()
    faces, owners = boundary_of(tets)
    points = np.array([[0.5, 0.5, 1.01], [-0.02, 0.3, 0.6]])
    found, barycentric = locate_points(points, vertices, tets, faces, owners)
    assert np.all(barycentric.min(axis=1) < 0)
    np.testing.assert_allclose(np.einsum("kc,kcd->kd", barycentric, vertices[tets[found]]), points, atol=1e-12)
    for point, tet in zip(points, tets[found]):
        owned = faces[owners == np.flatnonzero((tets == tet).all(axis=1))[0]]
        assert surface_distance(point[None], vertices, owned)[0] == pytest.approx(surface_distance(point[None], vertices, faces)[0])


def test_the_boundary_of_kuhns_cube_is_its_twelve_triangles():
    vertices, tets = _cube_tets()
    faces, owners = boundary_of(tets)
    assert len(faces) == 12 and check_mesh(vertices, faces).problems() == []
    assert check_mesh(vertices, faces).volume == pytest.approx(1.0) == tet_volumes(vertices, tets).sum()


# -- raise paths -----------------------------------------------------------------------------------


@pytest.mark.parametrize(
    "vertices, faces, rule",
    [
        (np.zeros((8, 2)), np.zeros((4, 3), dtype=int), "shape"),
        (np.zeros((8, 3)), np.zeros((3, 3), dtype=int), "shape"),
        (np.zeros((8, 3)), np.zeros((4, 3)), "integers"),
        (np.zeros((8, 3)), np.full((4, 3), 8), "index"),
        (np.full((8, 3), np.inf), np.zeros((4, 3), dtype=int), "finite"),
        (np.zeros((8, 3)), np.zeros((4, 3), dtype=int), "diagonal"),
    ],
)
def test_malformed_input_is_refused(vertices, faces, rule):
    with pytest.raises(ParameterError, match=rule):
        tetrahedralize(vertices, faces)


@pytest.mark.parametrize(
    "settings, name",
    [
        ({"edge_length": 0.0}, "edge_length"),
        ({"edge_length": -1.0}, "edge_length"),
        ({"envelope": 0.0}, "envelope"),
        ({"envelope": 1e3}, "envelope"),
        ({"threads": -1}, "threads"),
        ({"threads": 1.5}, "threads"),
    ],
)
def test_bad_settings_are_refused(settings, name):
    box = trimesh.creation.box((CUBE_SIDE,) * 3)
    with pytest.raises(ParameterError, match=name):
        tetrahedralize(box.vertices, box.faces, **settings)


def test_a_surface_that_encloses_nothing_is_a_geometry_error():
    square = np.array([[0, 0, 0], [1, 0, 0], [1, 1, 0], [0, 1, 0.0]])
    twice = np.vstack([square, square + [0, 0, 1e-9]])
    with pytest.raises(GeometryError, match="no tetrahedra"):
        tetrahedralize(twice, np.array([[0, 1, 2], [0, 2, 3], [4, 6, 5], [4, 7, 6]]))


def _with_mesher_result(monkeypatch, vertices, tets):
    monkeypatch.setattr(tet_mesh, "_run_ftetwild", lambda *arguments: (np.asarray(vertices, float), np.asarray(tets)))


def test_an_ftetwild_failure_becomes_a_geometry_error(monkeypatch):
    import pytetwild

    def fail(*arguments, **settings):
        raise RuntimeError("boom")

    monkeypatch.setattr(pytetwild, "tetrahedralize", fail)
    box = trimesh.creation.box((CUBE_SIDE,) * 3)
    with pytest.raises(GeometryError, match="fTetWild could not tetrahedralize.*boom"):
        tetrahedralize(box.vertices, box.faces)


def test_a_missing_pytetwild_says_how_to_install_it(monkeypatch):
    monkeypatch.setitem(sys.modules, "pytetwild", None)
    box = trimesh.creation.box((CUBE_SIDE,) * 3)
    with pytest.raises(ImportError, match="pip install pytetwild pyvista"):
        tetrahedralize(box.vertices, box.faces)


def test_the_mirrored_convention_of_the_mesher_is_turned_around(monkeypatch):
    vertices, tets = _cube_tets()
    _with_mesher_result(monkeypatch, vertices, tets[:, [1, 0, 2, 3]])
    box = trimesh.creation.box((1.0, 1.0, 1.0))
    result = tetrahedralize(box.vertices + 0.5, box.faces)
    assert np.all(result.volumes > 0) and result.volume == pytest.approx(1.0)


def test_mixed_orientations_are_a_geometry_error(monkeypatch):
    vertices, tets = _cube_tets()
    tets[0] = tets[0][[1, 0, 2, 3]]
    _with_mesher_result(monkeypatch, vertices, tets)
    box = trimesh.creation.box((1.0, 1.0, 1.0))
    with pytest.raises(GeometryError, match="1 inverted or flat tetrahedra of 6"):
        tetrahedralize(box.vertices + 0.5, box.faces)


def test_a_non_manifold_boundary_is_a_geometry_error(monkeypatch):
    # Two tetrahedra that share only an edge: four boundary faces meet there.
    vertices = np.array([[0, 0, 0], [1, 0, 0], [0, 1, 0], [0, 0, 1], [1, -1, 0], [0, -1, -1.0]])
    tets = np.array([[0, 1, 2, 3], [0, 1, 4, 5]])
    tets[tet_volumes(vertices, tets) < 0] = tets[tet_volumes(vertices, tets) < 0][:, [0, 2, 1, 3]]
    _with_mesher_result(monkeypatch, vertices, tets)
    box = trimesh.creation.box((1.0, 1.0, 1.0))
    with pytest.raises(GeometryError, match="not manifold"):
        tetrahedralize(box.vertices, box.faces)


def test_overlapping_tetrahedra_are_a_geometry_error(monkeypatch):
    # A doubled tetrahedron inside the cube hides its own faces but adds its volume twice.
    vertices, tets = _cube_tets()
    inner = 0.4 + 0.2 * np.array([[0, 0, 0], [1, 0, 0], [0, 1, 0], [0, 0, 1.0]])
    doubled = np.array([[8, 9, 10, 11]] * 2)
    _with_mesher_result(monkeypatch, np.vstack([vertices, inner]), np.vstack([tets, doubled]))
    box = trimesh.creation.box((1.0, 1.0, 1.0))
    with pytest.raises(GeometryError, match="overlap"):
        tetrahedralize(box.vertices + 0.5, box.faces)


def test_a_lost_part_of_a_closed_input_is_a_geometry_error(monkeypatch):
    vertices, tets = _cube_tets()
    _with_mesher_result(monkeypatch, vertices * [1.0, 1.0, 0.5], tets)  # half the cube
    box = trimesh.creation.box((1.0, 1.0, 1.0))
    with pytest.raises(GeometryError, match="lost part of the shape"):
        tetrahedralize(box.vertices + 0.5, box.faces)


def test_tetrahedra_touching_along_an_edge_can_be_allowed(monkeypatch):
    """With ``allow_touching`` (the finite-element check's setting) the same two tetrahedra are a mesh, and their
    boundary keeps its four faces at the shared edge."""
    vertices = np.array([[0, 0, 0], [1, 0, 0], [0, 1, 0], [0, 0, 1], [1, -1, 0], [0, -1, -1.0]])
    tets = np.array([[0, 1, 2, 3], [0, 1, 4, 5]])
    tets[tet_volumes(vertices, tets) < 0] = tets[tet_volumes(vertices, tets) < 0][:, [0, 2, 1, 3]]
    _with_mesher_result(monkeypatch, vertices, tets)
    surface, _ = boundary_of(tets)
    with pytest.raises(GeometryError, match="not manifold"):
        tetrahedralize(vertices, surface)
    meshed = tetrahedralize(vertices, surface, allow_touching=True)
    assert len(meshed.tets) == 2
    assert check_mesh(meshed.vertices, meshed.boundary_faces).nonmanifold_edges == 1
    assert float(tet_volumes(meshed.vertices, meshed.tets).sum()) == pytest.approx(2 / 6)
