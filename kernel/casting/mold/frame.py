"""The mold's frame and the parting line: where the cut plane meets the cast.

A two-piece mold is laid out in a frame of the cut plane: ``normal`` (the
plane normal, towards the side of removal direction d1), ``up`` (the pour
direction, in the plane: the mold stands on its bottom face while it is
filled) and ``across`` = up x normal. The parting line is the section of
the cast by the plane, kept as 2D segments in (across, up) coordinates;
spouts start at its highest point and vents at its other local maxima
(seed ``000_4a6205648933b786`` §7).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy.spatial import cKDTree

from kernel.core.errors import GeometryError
from kernel.core.parameters import unit_vector
from kernel.core.tolerances import TOLERANCES

HORIZONTAL_PLANE_COSINE = 0.5
"""When the world's +z lies within 30 degrees of the plane (its projection on the
plane is at least this long), it is the default pour direction ("up")."""


@dataclass(frozen=True)
class MoldFrame:
    """Orthonormal frame of the cut plane.

    Attributes
    ----------
    origin : (3,) float, mm
        A point of the plane (the cast's vertex centroid projected on it).
    across, up, normal : (3,) float
        Right-handed unit axes: ``across x up = normal``; ``up`` and
        ``across`` lie in the plane.
    """

    origin: np.ndarray
    across: np.ndarray
    up: np.ndarray
    normal: np.ndarray

    @property
    def rotation(self) -> np.ndarray:
        """(3, 3) rows across, up, normal: local = rotation @ (world - origin)."""
        return np.array([self.across, self.up, self.normal])

    def to_local(self, points: np.ndarray) -> np.ndarray:
        """World points (k, 3) mm in frame coordinates (across, up, height above the plane)."""
        return (np.asarray(points, dtype=np.float64) - self.origin) @ self.rotation.T

    def to_world(self, local: np.ndarray) -> np.ndarray:
        """Frame coordinates (k, 3) or (k, 2) (on the plane) back to world points (k, 3) mm."""
        local = np.asarray(local, dtype=np.float64)
        if local.shape[-1] == 2:
            local = np.concatenate([local, np.zeros(local.shape[:-1] + (1,))], axis=-1)
        return self.origin + local @ self.rotation


def default_up(vertices: np.ndarray, normal: np.ndarray) -> np.ndarray:
    """The default pour direction in the plane of ``normal``.

    The world's +z projected on the plane when the plane is within 60 degrees
    of vertical; for a (nearly) horizontal plane, the cast's longest principal
    direction in the plane, signed so that its largest component is positive.
    """
    normal = unit_vector(normal, "plane normal")
    vertical = np.array([0.0, 0.0, 1.0]) - normal * normal[2]
    if np.linalg.norm(vertical) >= HORIZONTAL_PLANE_COSINE:
        return vertical / np.linalg.norm(vertical)
    centred = np.asarray(vertices, dtype=np.float64) - np.mean(vertices, axis=0)
    in_plane = centred - np.outer(centred @ normal, normal)
    longest = np.linalg.svd(in_plane, full_matrices=False)[2][0]
    return longest * np.sign(longest[np.argmax(np.abs(longest))])


def mold_frame(vertices: np.ndarray, normal, offset: float, up=None) -> MoldFrame:
    """The frame of the plane ``normal . x = offset`` for a cast, with pour direction ``up``.

    Parameters
    ----------
    vertices : (n, 3) float, mm
    normal : (3,) float
        Plane normal (normalized here).
    offset : float, mm
    up : (3,) float, optional
        Pour direction; projected on the plane. Default :func:`default_up`.

    Raises
    ------
    ValueError
        ``up`` is (nearly, within 1 degree) along the plane normal.
    """
    normal = unit_vector(normal, "plane normal")
    if up is None:
        up = default_up(vertices, normal)
    given = unit_vector(up, "pour direction")
    in_plane = given - normal * (given @ normal)
    if np.linalg.norm(in_plane) < np.sin(np.radians(1.0)):
        raise ValueError(f"pour direction = {given.tolist()}: must not be along the plane normal (it is projected on the plane)")
    up = in_plane / np.linalg.norm(in_plane)
    centroid = np.mean(np.asarray(vertices, dtype=np.float64), axis=0)
    origin = centroid - normal * (centroid @ normal - offset)
    return MoldFrame(origin, np.cross(up, normal), up, normal)


def _section(vertices: np.ndarray, faces: np.ndarray, normal: np.ndarray, offset: float) -> np.ndarray:
    """Segments (k, 2, 3) mm where the plane meets the surface: across faces cut by
    it, and along face edges that lie in it (the rim of a flat face in the plane).
    Vertices within ``TOLERANCES.distance`` of the plane count as on it."""
    distances = vertices @ normal - offset
    distances[np.abs(distances) <= TOLERANCES.distance] = 0.0
    corner = distances[faces]
    above, below, on = (corner > 0).sum(axis=1), (corner < 0).sum(axis=1), (corner == 0).sum(axis=1)
    segments = []
    for face in np.flatnonzero(((above > 0) & (below > 0)) | (on == 2)):
        ids, heights = faces[face], corner[face]
        points = [vertices[ids[k]] for k in range(3) if heights[k] == 0]
        for k in range(3):
            first, second = heights[k], heights[(k + 1) % 3]
            if first * second < 0:
                along = first / (first - second)
                points.append(vertices[ids[k]] + along * (vertices[ids[(k + 1) % 3]] - vertices[ids[k]]))
        segments.append(points[:2])
    return np.array(segments).reshape(-1, 2, 3)


def parting_segments(vertices: np.ndarray, faces: np.ndarray, frame: MoldFrame) -> np.ndarray:
    """The parting line as 2D segments (k, 2, 2): (across, up) mm of both ends.

    Raises
    ------
    GeometryError
        The plane misses the cast.
    """
    segments = _section(np.asarray(vertices, dtype=np.float64), np.asarray(faces), frame.normal, float(frame.normal @ frame.origin))
    if len(segments) == 0:
        raise GeometryError("the cut plane does not meet the cast: move it through the part")
    return frame.to_local(segments.reshape(-1, 3)).reshape(-1, 2, 3)[:, :, :2]


def highest_point(segments: np.ndarray) -> np.ndarray:
    """The parting line's highest point along ``up``: (2,) mm (across, up)."""
    points = segments.reshape(-1, 2)
    return points[int(np.argmax(points[:, 1]))]


def nearest_point(segments: np.ndarray, target: np.ndarray) -> np.ndarray:
    """The parting-line end point nearest to ``target`` (2,) mm; (2,) mm."""
    points = segments.reshape(-1, 2)
    return points[int(np.argmin(np.linalg.norm(points - target, axis=1)))]


def first_crossing_above(segments: np.ndarray, point: np.ndarray, clearance: float = 1e-6) -> float | None:
    """Height (mm, along up) where the vertical line above ``point`` first meets
    a segment, at least ``clearance`` above it; ``None`` if it meets none."""
    start, end = segments[:, 0], segments[:, 1]
    low, high = np.minimum(start[:, 0], end[:, 0]), np.maximum(start[:, 0], end[:, 0])
    spans = (low <= point[0]) & (point[0] <= high) & (high > low)
    along = (point[0] - start[spans, 0]) / (end[spans, 0] - start[spans, 0])
    heights = start[spans, 1] + along * (end[spans, 1] - start[spans, 1])
    heights = heights[heights > point[1] + clearance]
    return float(heights.min()) if len(heights) else None


def highest_in_strip(segments: np.ndarray, low: float, high: float) -> float:
    """Height (mm, along up) of the highest point of ``segments`` (k, 2, 2) whose across
    coordinate lies in ``[low, high]`` mm; ``-inf`` if none does (the highest point of
    each segment's part in the strip is one of its clipped ends)."""
    start, end = segments[:, 0], segments[:, 1]
    meets = (np.maximum(start[:, 0], end[:, 0]) >= low) & (np.minimum(start[:, 0], end[:, 0]) <= high)
    start, step = start[meets], end[meets] - start[meets]
    if not len(start):
        return -np.inf
    sloped = step[:, 0] != 0
    safe = np.where(sloped, step[:, 0], 1.0)
    at_low = np.where(sloped, (low - start[:, 0]) / safe, 0.0)
    at_high = np.where(sloped, (high - start[:, 0]) / safe, 1.0)
    ends = np.clip(np.stack([np.minimum(at_low, at_high), np.maximum(at_low, at_high)]), 0.0, 1.0)
    return float((start[:, 1] + ends * step[:, 1]).max())


def _highest_within(segments: np.ndarray, point: np.ndarray, radius: float) -> float:
    """Height (mm, along up) of the parting line's highest point within ``radius`` of ``point``."""
    start, step = segments[:, 0] - point, segments[:, 1] - segments[:, 0]
    a = np.einsum("ij,ij->i", step, step)
    b = 2 * np.einsum("ij,ij->i", start, step)
    c = np.einsum("ij,ij->i", start, start) - radius**2
    root = np.sqrt(np.maximum(b * b - 4 * a * c, 0.0))
    safe = np.where(a > 0, a, 1.0)
    enter = np.where(a > 0, (-b - root) / (2 * safe), 0.0)
    leave = np.where(a > 0, (-b + root) / (2 * safe), 1.0)
    low, high = np.maximum(enter, 0.0), np.minimum(leave, 1.0)
    reach = (b * b - 4 * a * c >= 0) & (low <= high) & ((a > 0) | (c <= 0))
    heights = np.maximum(segments[reach, 0, 1] + low[reach] * step[reach, 1], segments[reach, 0, 1] + high[reach] * step[reach, 1])
    return float(heights.max()) if len(heights) else -np.inf


def _crossings_above(segments: np.ndarray, point: np.ndarray, clearance: float = 1e-6) -> int:
    """How often the vertical line above ``point`` (2,) mm crosses ``segments`` (k, 2, 2)
    more than ``clearance`` mm above it; each segment counts for the half-open span
    of its across coordinates, so a line through a vertex crosses once."""
    start, end = segments[:, 0], segments[:, 1]
    spans = ((start[:, 0] <= point[0]) & (point[0] < end[:, 0])) | ((end[:, 0] <= point[0]) & (point[0] < start[:, 0]))
    along = (point[0] - start[spans, 0]) / (end[spans, 0] - start[spans, 0])
    heights = start[spans, 1] + along * (end[spans, 1] - start[spans, 1])
    return int((heights > point[1] + clearance).sum())


def _highest_of_neighbours(points: np.ndarray, radius: float) -> np.ndarray:
    """(k,) bool: whether each parting-line vertex (k, 2) mm is at least as high as every
    vertex within ``radius`` of it, which a local maximum must be (those vertices lie on
    the line within the radius); the exact test, :func:`_highest_within`, runs on these only."""
    neighbours = cKDTree(points).query_ball_point(points, radius)
    return np.array([points[index, 1] >= points[near, 1].max() - 1e-9 for index, near in enumerate(neighbours)], dtype=bool)


def local_maxima(segments: np.ndarray, radius: float) -> np.ndarray:
    """Parting-line points (k, 2) where air is trapped while the cast fills from below:
    at least as high as the whole parting line within ``radius`` mm of them (in the
    plane) and on its upper rim (the section lies below them: the line above them
    crosses the parting line an even number of times), highest first, ``radius`` apart."""
    first, second = segments[:, 0], segments[:, 1]  # each segment once: an edge in the plane comes from both its faces
    swap = (first[:, 0] > second[:, 0]) | ((first[:, 0] == second[:, 0]) & (first[:, 1] > second[:, 1]))
    distinct = np.unique(np.where(swap[:, None, None], segments[:, ::-1], segments).reshape(-1, 4), axis=0).reshape(-1, 2, 2)
    points = np.unique(segments.reshape(-1, 2), axis=0)
    points = points[_highest_of_neighbours(points, radius)]
    order = np.argsort(-points[:, 1], kind="stable")
    kept: list[np.ndarray] = []
    for point in points[order]:
        if any(np.linalg.norm(point - other) <= radius for other in kept):
            continue
        if point[1] >= _highest_within(segments, point, radius) - 1e-9 and _crossings_above(distinct, point) % 2 == 0:
            kept.append(point)
    return np.array(kept).reshape(-1, 2)
