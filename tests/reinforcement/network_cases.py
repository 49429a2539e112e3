"""Surfaces, fields and measures the cell network's tests share (seed 003 §3.6.4), and the networks they test.

Each network of :data:`CASES` is built once per session by :func:`built`; the
``network_case`` fixture of ``tests/reinforcement/conftest.py`` hands it to the tests.
"""

from __future__ import annotations

import math

import numpy as np
from scipy.spatial import Delaunay

from kernel.reinforcement.network.build import build_cell_network
from kernel.reinforcement.network.cell_network import CellNetwork

SPACING = 10.0
"""H of the networks tested, mm (about 120-230 cells on the surfaces below)."""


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
