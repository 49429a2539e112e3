"""Tetrahedral meshes of casts by fTetWild: orientation, a closed boundary, volumes, the envelope, the embedding."""

from __future__ import annotations

import os
import re
import sys
import time
from itertools import permutations
from pathlib import Path

import numpy as np
import pytest
import trimesh
from conftest import shared_mesh_path

import kernel.mesh.tetrahedra as tet_mesh
from kernel.core.errors import GeometryError
from kernel.core.parameters import ParameterError
from kernel.mesh.distance import bounding_box_diagonal, directed_hausdorff, surface_distance
from kernel.mesh.io import check_mesh, read_mesh
from kernel.mesh.primitives import tet_volumes
from kernel.mesh.tet_cache import CACHE_ENVIRONMENT, cache_folder, cache_key, read_entry
from kernel.mesh.tetrahedra import EDGE_LENGTH_RATIO, ENVELOPE_RATIO, boundary_of, locate_points, tetrahedralize

SPHERE_RADIUS = 10.0
CUBE_SIDE = 20.0


@pytest.fixture(autouse=True)
def own_cache(monkeypatch, tmp_path) -> Path:
    """An empty cache folder for each test (the module-wide meshes use the session's): a failure a
    test provokes must not be hidden by tetrahedra an earlier test left."""
    folder = tmp_path / "tetrahedra"
    monkeypatch.setenv(CACHE_ENVIRONMENT, str(folder))
    return folder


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
    done = [done for done, _, _ in calls]
    assert [step for index, step in enumerate(done) if index == 0 or step != done[index - 1]] == [0, 1, 2, 3, 4]
    assert {total for _, total, _ in calls} == {4}
    assert all(isinstance(message, str) and message for _, _, message in calls)


# -- progress while fTetWild runs (in a worker process: its extension holds the GIL) --------------

TICK = re.compile(r"fTetWild: meshing (\d+) faces, (\d+) s")


def _worker_children() -> list[int]:
    """Live child processes of this one running kernel.mesh.ftetwild_worker (from /proc)."""
    children = []
    for task in Path(f"/proc/{os.getpid()}/task").iterdir():
        children += [int(pid) for pid in (task / "children").read_text().split()]
    running = []
    for pid in children:
        try:
            command = Path(f"/proc/{pid}/cmdline").read_bytes()
        except FileNotFoundError:
            continue
        if b"kernel.mesh.ftetwild_worker" in command:
            running.append(pid)
    return running


def test_the_meshing_stage_ticks_with_its_elapsed_time_and_stops_ticking_on_return():
    sphere = trimesh.creation.icosphere(subdivisions=2, radius=SPHERE_RADIUS)
    calls = []
    started = time.perf_counter()
    result = tetrahedralize(sphere.vertices, sphere.faces, threads=1, tick_seconds=0.05,
                            progress=lambda done, total, message: calls.append((done, message)))
    took = time.perf_counter() - started
    ticks = [TICK.fullmatch(message) for done, message in calls if TICK.fullmatch(message)]
    assert took > 0.05 and ticks  # the worker alone starts in more than a tick (it imports pytetwild)
    assert all(int(tick.group(1)) == len(sphere.faces) for tick in ticks)
    seconds = [int(tick.group(2)) for tick in ticks]
    assert seconds == sorted(seconds) and seconds[-1] <= took + 0.5  # the ticks give whole seconds, rounded
    first_tick = next(index for index, (_, message) in enumerate(calls) if TICK.fullmatch(message))
    last_tick = max(index for index, (_, message) in enumerate(calls) if TICK.fullmatch(message))
    assert calls[first_tick - 1][1].startswith("fTetWild: tetrahedralizing") and calls[last_tick + 1][1].startswith("meshed in")
    count = len(calls)
    time.sleep(0.2)
    assert len(calls) == count and not _worker_children()  # nothing ticks after the return
    assert check_mesh(result.vertices, result.boundary_faces).problems() == []


def test_an_exception_in_the_progress_callback_ends_the_worker():
    sphere = trimesh.creation.icosphere(subdivisions=2, radius=SPHERE_RADIUS)

    def interrupt(done, total, message):
        if TICK.fullmatch(message):
            raise KeyboardInterrupt

    with pytest.raises(KeyboardInterrupt):
        tetrahedralize(sphere.vertices, sphere.faces, tick_seconds=0.05, progress=interrupt)
    assert not _worker_children()


def _fake_python(tmp_path: Path, script: str) -> str:
    """An executable named like a Python interpreter that runs a shell script instead."""
    path = tmp_path / "python-fake"
    path.write_text("#!/bin/sh\n" + script + "\n")
    path.chmod(0o755)
    return str(path)


@pytest.mark.parametrize("script, reason", [
    ('echo "RuntimeError: the extension failed" >&2; exit 1', r"\(RuntimeError: the extension failed\)"),
    ("kill -9 $$", r": its worker process was ended by signal 9"),
])
def test_a_worker_failure_becomes_a_geometry_error(monkeypatch, tmp_path, script, reason):
    monkeypatch.setattr(sys, "executable", _fake_python(tmp_path, script))
    box = trimesh.creation.box((CUBE_SIDE,) * 3)
    with pytest.raises(GeometryError, match="fTetWild could not tetrahedralize the surface ?" + reason):
        tetrahedralize(box.vertices, box.faces, progress=lambda *call: None)


def test_where_the_executable_is_not_python_ftetwild_runs_in_process_unticked(monkeypatch):
    monkeypatch.setattr(sys, "executable", "/usr/bin/FreeCAD")  # as inside FreeCAD
    box = trimesh.creation.box((CUBE_SIDE,) * 3)
    calls = []
    result = tetrahedralize(box.vertices, box.faces, tick_seconds=0.01, progress=lambda *call: calls.append(call))
    assert not [call for call in calls if TICK.fullmatch(call[2])]
    assert result.volume == pytest.approx(CUBE_SIDE**3, abs=result.envelope * 6 * CUBE_SIDE**2)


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
        ({"tick_seconds": 0.0}, "tick_seconds"),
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


# -- the cache of fTetWild results (fTetWild is not repeatable: issue wildmeshing/fTetWild#72) ------------------


def _recorded(surface, **settings):
    calls = []
    result = tetrahedralize(surface.vertices, surface.faces, progress=lambda done, total, message: calls.append(message),
                            **settings)
    return result, calls


def _from_cache(calls) -> list[str]:
    return [message for message in calls if message.startswith("fTetWild: tetrahedra from the cache (")]


def test_a_second_call_reads_the_same_tetrahedra_from_the_cache_without_running_ftetwild(own_cache):
    sphere = trimesh.creation.icosphere(subdivisions=1, radius=SPHERE_RADIUS)
    first, calls = _recorded(sphere)
    (entry,) = own_cache.glob("*.npz")
    written = entry.stat().st_mtime_ns
    assert not _from_cache(calls) and any(message.startswith("fTetWild: tetrahedralizing") for message in calls)
    second, calls = _recorded(sphere)
    assert _from_cache(calls) == [f"fTetWild: tetrahedra from the cache ({entry})"]
    assert any(message.startswith("read in ") for message in calls)
    assert not [message for message in calls if message.startswith("fTetWild: tetrahedralizing") or TICK.fullmatch(message)]
    assert entry.stat().st_mtime_ns == written and list(own_cache.iterdir()) == [entry]
    for name in ("vertices", "tets", "boundary_faces", "input_tets", "input_barycentric"):
        np.testing.assert_array_equal(getattr(second, name), getattr(first, name))
    assert second.hausdorff == first.hausdorff


def _garbage(entry: Path) -> None:
    entry.write_bytes(b"not a zip file")


def _truncated(entry: Path) -> None:
    entry.write_bytes(entry.read_bytes()[:200])


def _index_out_of_range(entry: Path) -> None:
    with np.load(entry) as stored:
        vertices, tets = stored["vertices"], stored["tets"].copy()
    tets[0, 0] = len(vertices)
    np.savez(entry, vertices=vertices, tets=tets)


def _not_finite(entry: Path) -> None:
    with np.load(entry) as stored:
        vertices, tets = stored["vertices"].copy(), stored["tets"]
    vertices[0, 0] = np.nan
    np.savez(entry, vertices=vertices, tets=tets)


@pytest.mark.parametrize("spoil", [_garbage, _truncated, _index_out_of_range, _not_finite])
def test_a_corrupt_cache_entry_is_ignored_and_rewritten(own_cache, spoil):
    box = trimesh.creation.box((CUBE_SIDE,) * 3)
    _recorded(box)
    (entry,) = own_cache.glob("*.npz")
    spoil(entry)
    assert read_entry(entry) is None
    result, calls = _recorded(box)
    assert not _from_cache(calls) and any(message.startswith("fTetWild: tetrahedralizing") for message in calls)
    assert result.volume == pytest.approx(CUBE_SIDE**3, abs=result.envelope * 6 * CUBE_SIDE**2)
    stored = read_entry(entry)
    assert stored is not None and list(own_cache.iterdir()) == [entry]  # rewritten, no temporary left
    assert len(stored[1]) == len(result.tets)


def test_a_different_surface_or_setting_gets_another_key():
    sphere = trimesh.creation.icosphere(subdivisions=1, radius=SPHERE_RADIUS)
    vertices, faces = np.asarray(sphere.vertices, dtype=np.float64), np.asarray(sphere.faces, dtype=np.int64)
    moved = vertices.copy()
    moved[0, 0] = np.nextafter(moved[0, 0], np.inf)  # one vertex, one unit in the last place
    keys = {
        cache_key(vertices, faces, 1.0, 1e-3, False),
        cache_key(moved, faces, 1.0, 1e-3, False),
        cache_key(vertices, faces[:, [0, 2, 1]], 1.0, 1e-3, False),
        cache_key(vertices, faces, 1.5, 1e-3, False),
        cache_key(vertices, faces, 1.0, 2e-3, False),
        cache_key(vertices, faces, 1.0, 1e-3, True),
    }
    assert len(keys) == 6 and all(len(key) == 64 for key in keys)
    assert cache_key(vertices.copy(), faces.astype(np.int32), 1.0, 1e-3, False) == cache_key(vertices, faces, 1.0, 1e-3, False)


def test_two_surfaces_are_two_entries(own_cache):
    sphere = trimesh.creation.icosphere(subdivisions=1, radius=SPHERE_RADIUS)
    _recorded(sphere)
    _, calls = _recorded(sphere.copy().apply_translation((1.0, 0.0, 0.0)))
    assert not _from_cache(calls) and len(list(own_cache.glob("*.npz"))) == 2


def test_the_cache_can_be_turned_off(own_cache, monkeypatch, tmp_path):
    box = trimesh.creation.box((CUBE_SIDE,) * 3)
    _recorded(box, cache=False)
    assert not own_cache.exists()
    monkeypatch.setenv(CACHE_ENVIRONMENT, "OFF")
    monkeypatch.setenv("XDG_CACHE_HOME", str(tmp_path / "xdg"))
    monkeypatch.setenv("HOME", str(tmp_path / "home"))
    assert cache_folder() is None
    _, calls = _recorded(box)
    assert not _from_cache(calls) and not (tmp_path / "xdg").exists() and not (tmp_path / "home").exists()


def test_the_cache_folder_is_the_variable_else_xdg_else_the_home_cache(monkeypatch, tmp_path):
    monkeypatch.setenv(CACHE_ENVIRONMENT, str(tmp_path / "mine"))
    assert cache_folder() == tmp_path / "mine"
    monkeypatch.delenv(CACHE_ENVIRONMENT)
    monkeypatch.setenv("XDG_CACHE_HOME", str(tmp_path / "xdg"))
    assert cache_folder() == tmp_path / "xdg" / "fabkernel" / "tetrahedra"
    monkeypatch.setenv("XDG_CACHE_HOME", "relative/ignored")
    monkeypatch.setenv("HOME", str(tmp_path / "home"))
    assert cache_folder() == tmp_path / "home" / ".cache" / "fabkernel" / "tetrahedra"
