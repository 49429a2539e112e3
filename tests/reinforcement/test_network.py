"""Tests of the quad-dominant cell network (seed 003 §3.6.4, §3.4.1, §3.7)."""

from __future__ import annotations

import math

import numpy as np
import pytest
from scipy.spatial import Delaunay, cKDTree

from kernel.reinforcement.network import CellNetwork, NetworkSettings, build_cell_network, field_singularities

SPACING = 10.0
"""H of the networks tested, mm (about 120-230 cells on the surfaces below)."""
SMALLEST_ANGLE = 10.0
"""Degrees: no network triangle has a smaller angle (the optimal split of the cells)."""
LENGTH_SHARE = 0.9
"""Share of the non-diagonal edges away from the boundary with length in [0.5 H, 1.5 H]."""
AREA_SHARE = 0.03
"""Largest relative area lost by the network's flat triangles (chords of curved surfaces)."""


# ---------------------------------------------------------------------------
# Surfaces and fields


def plate(length: float = 200.0, width: float = 60.0, triangles: int = 2000, seed: int = 0) -> tuple[np.ndarray, np.ndarray]:
    """A flat rectangle [0, length] x [0, width] in z = 0, jittered Delaunay triangles, normals +z."""
    rng = np.random.default_rng(seed)
    step = math.sqrt(length * width / (triangles / 2))
    columns, rows = round(length / step), round(width / step)
    x, y = np.meshgrid(np.linspace(0, length, columns + 1), np.linspace(0, width, rows + 1), indexing="ij")
    inside = (x > 0) & (x < length) & (y > 0) & (y < width)
    x = x + inside * rng.uniform(-0.3, 0.3, x.shape) * length / columns
    y = y + inside * rng.uniform(-0.3, 0.3, y.shape) * width / rows
    points = np.column_stack([x.ravel(), y.ravel()])
    return np.column_stack([points, np.zeros(len(points))]), Delaunay(points).simplices


def spherical_cap(sphere_radius: float = 100.0, half_angle: float = 40.0, triangles: int = 2000, seed: int = 1) -> tuple[np.ndarray, np.ndarray]:
    """A bowl: the cap of a sphere within ``half_angle`` degrees of its pole (top at the origin), normals outward."""
    rng = np.random.default_rng(seed)
    rim = math.radians(half_angle)
    area = 2 * math.pi * sphere_radius**2 * (1 - math.cos(rim))
    step = math.sqrt(area / (triangles / 2) * 2 / math.sqrt(3))
    rings = round(sphere_radius * rim / step)
    points = [np.zeros((1, 2))]
    for ring in range(1, rings + 1):
        radius = sphere_radius * rim * ring / rings
        count = max(6, round(2 * math.pi * radius / step))
        angle = rng.uniform(0, 2 * math.pi) + 2 * math.pi * np.arange(count) / count
        jitter = 0.0 if ring == rings else 0.25 * step
        radius = radius + rng.uniform(-jitter, jitter, count)
        points.append(np.column_stack([radius * np.cos(angle), radius * np.sin(angle)]))
    points = np.concatenate(points)  # geodesic polar coordinates about the pole
    polar = np.linalg.norm(points, axis=1) / sphere_radius
    azimuth = np.arctan2(points[:, 1], points[:, 0])
    vertices = sphere_radius * np.column_stack([np.sin(polar) * np.cos(azimuth), np.sin(polar) * np.sin(azimuth), np.cos(polar) - 1])
    return vertices, Delaunay(points).simplices


def pipe(radius: float = 30.0, length: float = 120.0, triangles: int = 2000, seed: int = 2) -> tuple[np.ndarray, np.ndarray]:
    """An open cylinder about z from 0 to ``length`` (two boundary loops), jittered, normals outward."""
    rng = np.random.default_rng(seed)
    step = math.sqrt(2 * math.pi * radius * length / (triangles / 2))
    around, along = round(2 * math.pi * radius / step), round(length / step)
    angle, height = np.meshgrid(np.arange(around) * 2 * math.pi / around, np.linspace(0, length, along + 1), indexing="ij")
    inside = (height > 0) & (height < length)
    angle = angle + inside * rng.uniform(-0.25, 0.25, angle.shape) * 2 * math.pi / around
    height = height + inside * rng.uniform(-0.25, 0.25, height.shape) * length / along
    index = np.arange(around * (along + 1)).reshape(around, along + 1)
    faces = []
    for column in range(around):
        following = (column + 1) % around
        for row in range(along):
            a, b, c, d = index[column, row], index[following, row], index[following, row + 1], index[column, row + 1]
            faces += [(a, b, c), (a, c, d)] if rng.random() < 0.5 else [(a, b, d), (b, c, d)]
    vertices = np.column_stack([radius * np.cos(angle.ravel()), radius * np.sin(angle.ravel()), height.ravel()])
    return vertices, np.array(faces)


def face_normals(vertices: np.ndarray, faces: np.ndarray) -> np.ndarray:
    normal = np.cross(vertices[faces[:, 1]] - vertices[faces[:, 0]], vertices[faces[:, 2]] - vertices[faces[:, 0]])
    return normal / np.linalg.norm(normal, axis=1)[:, None]


def surface_area(vertices: np.ndarray, faces: np.ndarray) -> float:
    normal = np.cross(vertices[faces[:, 1]] - vertices[faces[:, 0]], vertices[faces[:, 2]] - vertices[faces[:, 0]])
    return 0.5 * float(np.linalg.norm(normal, axis=1).sum())


def tangent_part(vertices: np.ndarray, faces: np.ndarray, vectors: np.ndarray) -> np.ndarray:
    """Unit projections (m, 3) of per-face vectors onto the faces' planes."""
    normal = face_normals(vertices, faces)
    vectors = np.broadcast_to(np.asarray(vectors, dtype=np.float64), normal.shape)
    tangent = vectors - np.einsum("ij,ij->i", vectors, normal)[:, None] * normal
    return tangent / np.linalg.norm(tangent, axis=1)[:, None]


def rotated_field(vertices: np.ndarray, faces: np.ndarray, directions: np.ndarray, degrees: float) -> np.ndarray:
    """The field turned by ``degrees`` about the face normals."""
    normal = face_normals(vertices, faces)
    angle = math.radians(degrees)
    return math.cos(angle) * directions + math.sin(angle) * np.cross(normal, directions)


def around_z(vertices: np.ndarray, faces: np.ndarray) -> np.ndarray:
    """The circumferential direction about the z axis at each face centroid."""
    return tangent_part(vertices, faces, np.cross([0.0, 0.0, 1.0], vertices[faces].mean(axis=1)))


def quarter_singular_field(vertices: np.ndarray, faces: np.ndarray, plus: tuple, minus: tuple) -> np.ndarray:
    """A planar cross-field with a +1/4 singularity at ``plus`` and a -1/4 one at ``minus`` (angle (phi+ - phi-) / 4)."""
    centre = vertices[faces].mean(axis=1)
    angle = (np.arctan2(centre[:, 1] - plus[1], centre[:, 0] - plus[0]) - np.arctan2(centre[:, 1] - minus[1], centre[:, 0] - minus[0])) / 4
    return np.column_stack([np.cos(angle), np.sin(angle), np.zeros(len(angle))])


def point_triangle_distance(points: np.ndarray, a: np.ndarray, b: np.ndarray, c: np.ndarray) -> np.ndarray:
    """Exact distances (k,) from points (k, 3) to triangles (a, b, c), each (k, 3)."""
    normal = np.cross(b - a, c - a)
    normal /= np.linalg.norm(normal, axis=1)[:, None]
    height = np.einsum("ij,ij->i", points - a, normal)
    foot = points - height[:, None] * normal
    inside = np.ones(len(points), dtype=bool)
    for start, end in ((a, b), (b, c), (c, a)):
        inside &= np.einsum("ij,ij->i", np.cross(end - start, foot - start), normal) >= 0
    nearest_side = np.full(len(points), np.inf)
    for start, end in ((a, b), (b, c), (c, a)):
        share = np.clip(np.einsum("ij,ij->i", points - start, end - start) / np.einsum("ij,ij->i", end - start, end - start), 0, 1)
        nearest_side = np.minimum(nearest_side, np.linalg.norm(points - start - share[:, None] * (end - start), axis=1))
    return np.where(inside, np.abs(height), nearest_side)


# ---------------------------------------------------------------------------
# The networks under test


def _case(name: str) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    if name == "plate":
        vertices, faces = plate()
        return vertices, faces, np.tile([1.0, 0.0, 0.0], (len(faces), 1))
    if name == "plate rotated 30":
        vertices, faces = plate()
        angle = math.radians(30)
        return vertices, faces, np.tile([math.cos(angle), math.sin(angle), 0.0], (len(faces), 1))
    if name == "plate with singularities":
        vertices, faces = plate()
        return vertices, faces, quarter_singular_field(vertices, faces, (70.0, 30.0), (130.0, 30.0))
    if name == "cap":
        vertices, faces = spherical_cap()
        return vertices, faces, tangent_part(vertices, faces, [1.0, 0.0, 0.0])
    if name == "cap radial":
        vertices, faces = spherical_cap()
        return vertices, faces, around_z(vertices, faces)
    if name == "pipe":
        vertices, faces = pipe()
        return vertices, faces, around_z(vertices, faces)
    if name == "pipe helical":
        vertices, faces = pipe()
        return vertices, faces, rotated_field(vertices, faces, around_z(vertices, faces), 20.0)
    raise KeyError(name)


CASES = ["plate", "plate rotated 30", "plate with singularities", "cap", "cap radial", "pipe", "pipe helical"]
_BUILT: dict[str, tuple] = {}


def built(name: str) -> tuple[np.ndarray, np.ndarray, np.ndarray, CellNetwork]:
    """(vertices, faces, directions, network) of a case, built once per session."""
    if name not in _BUILT:
        vertices, faces, directions = _case(name)
        _BUILT[name] = (vertices, faces, directions, build_cell_network(vertices, faces, directions, SPACING))
    return _BUILT[name]


def euler_characteristic(faces: np.ndarray) -> int:
    sides = np.sort(np.concatenate([faces[:, [0, 1]], faces[:, [1, 2]], faces[:, [2, 0]]]), axis=1)
    return len(np.unique(faces)) - len(np.unique(sides, axis=0)) + len(faces)


def boundary_vertices(network: CellNetwork) -> np.ndarray:
    flags = np.zeros(len(network.vertices), dtype=bool)
    flags[network.edges[network.is_boundary].reshape(-1)] = True
    return flags


def triangle_angles(points: np.ndarray, triangles: np.ndarray) -> np.ndarray:
    """Angles (t, 3) in degrees."""
    corners = points[triangles]
    angles = []
    for k in range(3):
        u = corners[:, (k + 1) % 3] - corners[:, k]
        v = corners[:, (k + 2) % 3] - corners[:, k]
        angles.append(np.degrees(np.arctan2(np.linalg.norm(np.cross(u, v), axis=1), np.einsum("ij,ij->i", u, v))))
    return np.stack(angles, axis=1)


# ---------------------------------------------------------------------------
# Invariants on every surface


@pytest.mark.parametrize("name", CASES)
def test_triangles_form_an_oriented_edge_manifold_surface(name):
    vertices, faces, _, network = built(name)
    sides = np.stack([network.triangles, np.roll(network.triangles, -1, axis=1)], axis=2).reshape(-1, 2)
    directed, count = np.unique(sides, axis=0, return_counts=True)
    assert count.max() == 1, "a directed side twice: inconsistent orientation or a non-manifold edge"
    undirected = np.bincount(network.triangle_edges.reshape(-1), minlength=len(network.edges))
    assert undirected.min() >= 1 and undirected.max() <= 2
    assert np.array_equal(undirected == 1, network.is_boundary)
    assert np.array_equal(np.sort(network.edges[network.triangle_edges], axis=2), np.sort(sides.reshape(-1, 3, 2), axis=2))
    normal = face_normals(network.vertices, network.triangles)
    source = face_normals(vertices, faces)[network.source_face[network.triangles]].mean(axis=1)
    assert (np.einsum("ij,ij->i", normal, source) > 0.5).all(), "network triangles turned against the input"


@pytest.mark.parametrize("name", CASES)
def test_network_covers_the_surface(name):
    vertices, faces, _, network = built(name)
    area = surface_area(vertices, faces)
    assert abs(surface_area(network.vertices, network.triangles) - area) <= AREA_SHARE * area
    assert euler_characteristic(network.triangles) == euler_characteristic(faces)


@pytest.mark.parametrize("name", CASES)
def test_vertices_lie_on_their_source_faces(name):
    vertices, faces, _, network = built(name)
    size = float(np.linalg.norm(np.ptp(vertices, axis=0)))
    corners = vertices[faces[network.source_face]]
    distance = point_triangle_distance(network.vertices, corners[:, 0], corners[:, 1], corners[:, 2])
    assert distance.max() <= 1e-6 * size
    assert np.allclose(network.vertex_normals, face_normals(vertices, faces)[network.source_face])


@pytest.mark.parametrize("name", CASES)
def test_no_degenerate_triangles(name):
    _, _, _, network = built(name)
    angles = triangle_angles(network.vertices, network.triangles)
    assert angles.min() >= SMALLEST_ANGLE
    doubled = np.linalg.norm(np.cross(*(network.vertices[network.triangles[:, 1:]] - network.vertices[network.triangles[:, :1]]).transpose(1, 0, 2)), axis=1)
    assert doubled.min() >= 1e-2 * SPACING**2


@pytest.mark.parametrize("name", CASES)
def test_edge_lengths_near_the_spacing_away_from_the_boundary(name):
    _, _, _, network = built(name)
    on_boundary = boundary_vertices(network)
    inner = ~network.is_diagonal & ~on_boundary[network.edges].any(axis=1)
    length = np.linalg.norm(np.diff(network.vertices[network.edges[inner]], axis=1)[:, 0], axis=1)
    within = (length >= 0.5 * SPACING) & (length <= 1.5 * SPACING)
    assert inner.sum() > 50
    assert within.mean() >= LENGTH_SHARE


@pytest.mark.parametrize("name", CASES)
def test_cell_count_near_area_over_spacing_squared(name):
    vertices, faces, _, network = built(name)
    expected = surface_area(vertices, faces) / SPACING**2
    assert 0.8 * expected <= len(network.cell_sizes) <= 1.3 * expected
    assert (network.cell_sizes == 4).mean() >= 0.65, "quad-dominant"


@pytest.mark.parametrize("name", CASES)
def test_cells_are_split_by_diagonals_inside_them(name):
    _, _, _, network = built(name)
    cells = network.cells
    sides = {tuple(sorted((int(a), int(b)))) for cell in cells for a, b in zip(cell, np.roll(cell, -1))}
    edge_pairs = [tuple(pair) for pair in network.edges.tolist()]
    assert {pair for pair, diagonal in zip(edge_pairs, network.is_diagonal) if not diagonal} == sides
    for cell_index, cell in enumerate(cells):
        mine = network.triangle_cell == cell_index
        assert mine.sum() == len(cell) - 2
        assert set(network.triangles[mine].reshape(-1).tolist()) <= set(cell.tolist())
    diagonal_edges = np.flatnonzero(network.is_diagonal)
    assert not network.is_boundary[diagonal_edges].any()
    # Both triangles at a diagonal belong to one cell, and its ends are not neighbours on that cell.
    for edge in diagonal_edges:
        triangles = np.flatnonzero((network.triangle_edges == edge).any(axis=1))
        assert len(triangles) == 2 and network.triangle_cell[triangles[0]] == network.triangle_cell[triangles[1]]
        cell = cells[network.triangle_cell[triangles[0]]].tolist()
        a, b = cell.index(network.edges[edge, 0]), cell.index(network.edges[edge, 1])
        assert (a - b) % len(cell) not in (1, len(cell) - 1)


@pytest.mark.parametrize("name", CASES)
def test_cells_are_conforming(name):
    """No vertex lies inside another cell's side: a T-junction vertex belongs to every cell it touches."""
    _, _, _, network = built(name)
    points = network.vertices
    tree = cKDTree(points)
    for cell in network.cells:
        for a, b in zip(cell, np.roll(cell, -1)):
            start, end = points[a], points[b]
            length = np.linalg.norm(end - start)
            for vertex in tree.query_ball_point(0.5 * (start + end), 0.5 * length):
                if vertex in (a, b):
                    continue
                share = np.dot(points[vertex] - start, end - start) / length**2
                gap = np.linalg.norm(points[vertex] - start - share * (end - start))
                assert not (0 < share < 1 and gap < 1e-3 * SPACING), f"vertex {vertex} inside side ({a}, {b})"


@pytest.mark.parametrize("name", CASES)
def test_streams_partition_the_non_diagonal_edges(name):
    _, _, _, network = built(name)
    owner = np.full(len(network.edges), -1)
    for index, (stream, stream_vertices) in enumerate(zip(network.streams, network.stream_vertices)):
        assert len(stream) >= 1
        assert (owner[stream] == -1).all(), "an edge in two streams"
        owner[stream] = index
        assert len(stream_vertices) == len(stream) + 1
        for position, edge in enumerate(stream):
            assert set(network.edges[edge].tolist()) == {stream_vertices[position], stream_vertices[position + 1]}
        if network.stream_closed[index]:
            assert stream_vertices[0] == stream_vertices[-1]
    assert np.array_equal(owner >= 0, ~network.is_diagonal)


@pytest.mark.parametrize("name", CASES)
def test_streams_run_straight(name):
    """Consecutive edges of a stream continue each other within the straight angle (35 degrees, 52 on one line)."""
    _, _, _, network = built(name)
    points = network.vertices
    for stream_vertices in network.stream_vertices:
        for before, at, after in zip(stream_vertices, stream_vertices[1:], stream_vertices[2:]):
            incoming, outgoing = points[at] - points[before], points[after] - points[at]
            cosine = np.dot(incoming, outgoing) / np.linalg.norm(incoming) / np.linalg.norm(outgoing)
            assert cosine >= math.cos(math.radians(52.5))


# ---------------------------------------------------------------------------
# Closed forms on particular surfaces


def test_constant_field_on_a_plate_gives_the_square_grid():
    vertices, faces, _, network = built("plate")
    assert len(network.cell_sizes) == round(surface_area(vertices, faces) / SPACING**2)
    assert (network.cell_sizes == 4).all()
    straight = ~network.is_diagonal
    valence = np.bincount(network.edges[straight].reshape(-1), minlength=len(network.vertices))
    inner = ~boundary_vertices(network)
    assert (valence[inner] == 4).all()
    length = np.linalg.norm(np.diff(network.vertices[network.edges[straight]], axis=1)[:, 0], axis=1)
    assert np.allclose(length, SPACING, rtol=1e-6)
    # Streams: the 5 inner lines along x and 19 along y, plus the 4 sides.
    assert len(network.streams) == 5 + 19 + 4


def test_edges_follow_the_rotated_field():
    """Edges between interior vertices lie along the field (mod 90 degrees) within 0.5 degrees; all
    non-boundary edges (those merged onto the boundary bend) within 3 degrees on 90 % of them."""
    _, _, _, network = built("plate rotated 30")

    def deviation(mask):
        along = np.diff(network.vertices[network.edges[mask]], axis=1)[:, 0]
        turned = (np.degrees(np.arctan2(along[:, 1], along[:, 0])) - 30.0) % 90.0
        return np.minimum(turned, 90.0 - turned)

    inner = ~network.is_diagonal & ~boundary_vertices(network)[network.edges].any(axis=1)
    assert inner.sum() > 100 and deviation(inner).max() <= 0.5
    assert (deviation(~network.is_diagonal & ~network.is_boundary) <= 3.0).mean() >= 0.9


def test_pipe_has_closed_streams_around_it():
    vertices, faces, _, network = built("pipe")
    closed = [stream for stream, is_closed in zip(network.streams, network.stream_closed) if is_closed]
    inner_rings = [stream for stream in closed if not network.is_boundary[stream].any()]
    assert len(closed) - len(inner_rings) == 2, "the two boundary loops"
    assert len(inner_rings) >= round(120 / SPACING) - 2
    for stream in inner_rings:
        heights = network.vertices[network.edges[stream].reshape(-1), 2]
        assert np.ptp(heights) < 0.5 * SPACING, "a ring runs around the pipe at one height"


def test_cross_field_singularities_are_found():
    vertices, faces = plate()
    directions = quarter_singular_field(vertices, faces, (70.0, 30.0), (130.0, 30.0))
    singular, index = field_singularities(vertices, faces, directions)
    assert sorted(index.tolist()) == [-0.25, 0.25]
    plus, minus = vertices[singular[index > 0][0]], vertices[singular[index < 0][0]]
    step = math.sqrt(2 * surface_area(vertices, faces) / len(faces))
    assert np.linalg.norm(plus[:2] - (70, 30)) < 2 * step and np.linalg.norm(minus[:2] - (130, 30)) < 2 * step


def test_isolated_singularities_become_irregular_vertices():
    """A +1/4 singularity is a network vertex of valence 3 and a -1/4 one of valence 5 (their separatrices)."""
    vertices, faces, directions, network = built("plate with singularities")
    singular, index = field_singularities(vertices, faces, directions)
    valence = np.bincount(network.edges[~network.is_diagonal].reshape(-1), minlength=len(network.vertices))
    for vertex, quarter in zip(singular, index):
        distance = np.linalg.norm(network.vertices - vertices[vertex], axis=1)
        assert distance.min() <= 1e-9 * SPACING
        assert valence[distance.argmin()] == round(4 - 4 * quarter)


def test_clustered_singularities_get_a_hub():
    """The radial field's centre (index +1 over a vertex ring) becomes a hub where the radial lines meet."""
    vertices, faces = spherical_cap()
    network = build_cell_network(vertices, faces, around_z(vertices, faces), 8.0)
    singular, index = field_singularities(vertices, faces, around_z(vertices, faces))
    assert index.sum() == pytest.approx(1.0)
    distance = np.linalg.norm(network.vertices - vertices[0], axis=1)  # the cap's pole, where the field is radial
    hub = int(distance.argmin())
    assert distance[hub] <= 1e-9 and network.source_face[hub] in np.flatnonzero((faces == 0).any(axis=1))
    valence = np.bincount(network.edges[~network.is_diagonal].reshape(-1), minlength=len(network.vertices))
    assert valence[hub] >= 8
    assert network.cell_sizes.max() <= 8
    # Each spoke that continues a radial line is in the same stream as that line.
    through = [vertices_ for vertices_ in network.stream_vertices if hub in vertices_[1:-1]]
    assert len(through) >= 4


def test_singularity_indices_sum_to_the_euler_characteristic():
    """Poincare-Hopf on a closed sphere with the projected constant field (singular only near the poles)."""
    import trimesh

    sphere = trimesh.creation.icosphere(subdivisions=3, radius=50.0)
    directions = tangent_part(sphere.vertices, sphere.faces, [1.0, 0.0, 0.0])
    singular, index = field_singularities(sphere.vertices, sphere.faces, directions)
    assert index.sum() == pytest.approx(2.0)
    assert (np.abs(np.abs(sphere.vertices[singular, 0]) - 50.0) < 15.0).all(), "only near the poles (+-x)"


def test_progress_reports_every_stage():
    vertices, faces = plate(100.0, 40.0, 600)
    calls = []
    build_cell_network(vertices, faces, np.tile([1.0, 0.0, 0.0], (len(faces), 1)), 10.0,
                       progress=lambda done, total, message: calls.append((done, total, message)))
    assert len(calls) >= 4 and calls[-1][0] == calls[-1][1]
    assert all(0 <= done <= total for done, total, _ in calls)


# ---------------------------------------------------------------------------
# Errors


@pytest.fixture(scope="module")
def small_plate():
    vertices, faces = plate(100.0, 40.0, 600)
    return vertices, faces, np.tile([1.0, 0.0, 0.0], (len(faces), 1))


def test_spacing_larger_than_the_shell_is_refused(small_plate):
    vertices, faces, directions = small_plate
    with pytest.raises(ValueError, match=r"H = 41 mm is larger than the shell \(size") as caught:
        build_cell_network(vertices, faces, directions, 41.0)
    # The size is twice the largest distance to the boundary: the plate's width, 40 mm, to within a face.
    size = float(str(caught.value).split("size ")[1].split(" mm")[0])
    step = math.sqrt(2 * surface_area(vertices, faces) / len(faces))
    assert 40.0 - step <= size <= 40.0
    network = build_cell_network(vertices, faces, directions, 0.9 * size)
    assert len(network.cell_sizes) >= 1
    for bad in (0.0, -1.0, float("nan")):
        with pytest.raises(ValueError, match="spacing"):
            build_cell_network(vertices, faces, directions, bad)


def test_non_manifold_mesh_is_refused(small_plate):
    vertices, faces, directions = small_plate
    a, b = faces[0, 0], faces[0, 1]
    extra = np.vstack([vertices, [[10.0, 10.0, 5.0]]])
    faces = np.vstack([faces, [[b, a, len(vertices)]], [[a, b, len(vertices)]]])
    with pytest.raises(ValueError, match="non-manifold"):
        build_cell_network(extra, faces, np.vstack([directions, [[1.0, 0, 0], [1.0, 0, 0]]]), 10.0)


def test_inconsistent_orientation_is_refused(small_plate):
    vertices, faces, directions = small_plate
    faces = faces.copy()
    faces[5] = faces[5, ::-1]
    with pytest.raises(ValueError, match="inconsistently oriented"):
        build_cell_network(vertices, faces, directions, 10.0)


def test_bad_directions_are_refused(small_plate):
    vertices, faces, directions = small_plate
    with pytest.raises(ValueError, match=r"directions: shape \(3, 3\)"):
        build_cell_network(vertices, faces, directions[:3], 10.0)
    tilted = directions.copy()
    tilted[7] = [1.0, 0.0, 0.5]
    with pytest.raises(ValueError, match="row 7 is not tangent"):
        build_cell_network(vertices, faces, tilted, 10.0)
    zero = directions.copy()
    zero[2] = 0.0
    with pytest.raises(ValueError, match="row 2 is zero"):
        build_cell_network(vertices, faces, zero, 10.0)


@pytest.mark.parametrize(("name", "value", "rule"), [
    ("seed", 0.0, r"seed: 0.0 \(share of H\) must lie in \(0, 2\]"),
    ("stop", 0.9, "stop: 0.9 must be below seed"),
    ("merge", 0.6, "merge: 0.6 must be below stop"),
    ("straight_angle", 90.0, r"straight_angle: 90.0 degrees must lie in \(0, 90\)"),
    ("hub_sides", 3, "hub_sides: 3 must be at least 4"),
])
def test_bad_settings_are_refused(name, value, rule):
    with pytest.raises(ValueError, match=rule):
        NetworkSettings(**{name: value})


def test_network_is_immutable():
    _, _, _, network = built("plate")
    with pytest.raises(ValueError):
        network.vertices[0, 0] = 1.0
    with pytest.raises(ValueError):
        network.streams[0][0] = 1
