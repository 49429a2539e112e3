"""Rib sections: the cross-section of every rib along its stream, shared by the mesh and the B-rep solid.

Both solids of §3.7 "Inflation" are built from the same sections, so that they
are the same solid: at each stream vertex (and at the split points of edges
that leave a curved surface or change thickness much) a rectangle of the rib's
widths either side of its centre line and its height along the normal,
standing on the shell's top from ``shell_overlap`` below it, or centred across
it (:mod:`kernel.reinforcement.placement`). Sections are mitered where the
stream turns, floored at ``smallest_section``, and narrowed at sharp turns
until consecutive parts cannot cross (:func:`unflipped_scale`). The mesh
sweeps them (:mod:`kernel.reinforcement.mesh`), the B-rep sews planar faces
between them (:mod:`kernel.reinforcement.brep`). The rationale of the miter and
the clamp is in ``docs/notes/reinforcement.md``.

Units: mm.
"""

from __future__ import annotations

import math
from collections.abc import Iterator
from dataclasses import dataclass

import numpy as np
import trimesh
from scipy.spatial import cKDTree

from kernel.core.errors import GeometryError
from kernel.core.tolerances import TOLERANCES
from kernel.reinforcement.problem import vertex_normals
from kernel.reinforcement.streams import RibStream, section_at


@dataclass(frozen=True)
class RibSectionTolerances:
    """The lengths and shares the sweeps use, with their rationale.

    Attributes
    ----------
    shell_overlap : float, mm
        Ribs start this far below the shell's top (at most half the shell
        thickness; 0 without a shell) so that the union fuses them to it. It
        must exceed how far a rib's base can stand off the slab's top: the
        ``surface_deviation`` of its chords plus ``h_s delta^2 / 2`` where its
        normal (the face normal at a network vertex) differs by ``delta`` from
        the slab's interpolated vertex normal (0.01 mm for h_s = 0.5 mm and
        0.2 rad). 0.05 mm is a quarter of a print layer.
    surface_deviation : float, mm
        Stream edges are split until their parts stand at most this far off
        the surface: the kernel's STL deflection
        (:attr:`kernel.core.tolerances.Tolerances.stl_linear_deflection`, a tenth of a layer).
    thickness_step : float
        Edges are also split until the thickness changes by at most this
        share per part. Between two sections the sweep's ruled quads hold
        ``l (w_0 h_0 + w_1 h_1) / 2 - l (w_1 - w_0)(h_1 - h_0) / 6`` of volume,
        not the ``l (w_0 h_0 + w_1 h_1) / 2`` of a section area that is linear
        (:func:`kernel.reinforcement.streams.section_at`); where the width falls as the
        thickness grows that is short by about ``step^2 / 6``: 0.2 % at 0.1.
    end_overlap : float, mm
        An open rib reaches this far past its end vertices, so that ribs
        ending at one vertex from opposite sides (two collinear diagonals on
        the shelf's grid) overlap instead of touching cap to cap: touching
        faces leave a zero-width crack in the union, manifold for manifold3d but
        pinched once the mesh is merged by position (as an STL reader does). It
        adds ``2 end_overlap w h`` per rib where nothing else covers the end
        (4e-5 mm^3 for a 10 um trace 2 mm tall); 1e-3 mm is far above
        manifold3d's own tolerance (1e-10 mm here) and far below a print's resolution.
    largest_split : int
        At most this many parts per stream edge.
    smallest_section : float, mm
        Sections are at least this wide and tall: blocks of zero thickness
        (the cantilever plate has some) would make flat, degenerate sweeps.
        0.1 um of height over a 10 mm edge is 1e-6 mm^3 per 1 mm of width.
    rail_share : float
        Each part of a sweep must keep its corners this share of its length
        clear of the next part's section plane (see "Sharp turns" in ``docs/notes/reinforcement.md``).
    largest_miter : float
        Largest stretch of a section at a turn, ``1 / cos(turn / 2)`` (2: a
        120 degree turn). Streams turn by at most 1.5 x 35 degrees
        (:attr:`kernel.reinforcement.network.cell_network.NetworkSettings.straight_angle`), a miter
        of 1.12, so the network builder's streams never reach it.
    candidates : int
        Faces, nearest by centroid, among which a point finds its closest surface point.
    """

    shell_overlap: float = 0.05
    surface_deviation: float = TOLERANCES.stl_linear_deflection
    thickness_step: float = 0.1
    end_overlap: float = 1e-3
    largest_split: int = 32
    smallest_section: float = 1e-4
    rail_share: float = 0.1
    largest_miter: float = 2.0
    candidates: int = 16

    def __post_init__(self):
        for name in ("shell_overlap", "surface_deviation", "smallest_section", "thickness_step"):
            value = getattr(self, name)
            if not (math.isfinite(value) and value > 0):
                raise ValueError(f"{name}: {value!r} mm, must be a positive length")
        if not (math.isfinite(self.end_overlap) and self.end_overlap >= 0):
            raise ValueError(f"end_overlap: {self.end_overlap!r} mm, must be a length >= 0")
        if not (math.isfinite(self.largest_miter) and self.largest_miter >= 1):
            raise ValueError(f"largest_miter: {self.largest_miter!r}, must be at least 1")
        if not 0 < self.rail_share < 1:
            raise ValueError(f"rail_share: {self.rail_share!r}, must lie in (0, 1)")
        for name in ("largest_split", "candidates"):
            if getattr(self, name) < 1:
                raise ValueError(f"{name}: {getattr(self, name)!r}, must be at least 1")


RIB_SECTION_TOLERANCES = RibSectionTolerances()
"""The defaults."""


class ShellSurface:
    """The input surface with its closest-point query and offset, for the sections and the mesh's base check."""

    def __init__(self, vertices: np.ndarray, faces: np.ndarray, tolerances: RibSectionTolerances):
        self.vertices = np.asarray(vertices, dtype=float)
        self.faces = np.asarray(faces, dtype=np.int64)
        self.normals = vertex_normals(self.vertices, self.faces)
        self.corners = self.vertices[self.faces]
        self.tree = cKDTree(self.corners.mean(axis=1))
        self.count = min(tolerances.candidates, len(self.faces))

    def closest(self, points: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Closest surface points (k, 3), their faces (k,) and barycentric coordinates (k, 3)."""
        points = np.asarray(points, dtype=float).reshape(-1, 3)
        if not len(points):
            return np.empty((0, 3)), np.empty(0, dtype=np.int64), np.empty((0, 3))
        _, candidates = self.tree.query(points, k=self.count)
        candidates = np.asarray(candidates).reshape(len(points), self.count)
        repeated = np.repeat(points, self.count, axis=0)
        nearest = trimesh.triangles.closest_point(self.corners[candidates.ravel()], repeated)
        distance = np.linalg.norm(nearest - repeated, axis=1).reshape(len(points), self.count)
        best = np.argmin(distance, axis=1)
        rows = np.arange(len(points))
        faces = candidates[rows, best]
        on_surface = nearest.reshape(len(points), self.count, 3)[rows, best]
        weights = trimesh.triangles.points_to_barycentric(self.corners[faces], on_surface)
        return on_surface, faces, weights

    def offset_points(self, faces: np.ndarray, weights: np.ndarray, distance: float) -> np.ndarray:
        """(k, 3): the points of the surface offset by ``distance`` along the vertex normals."""
        offset = self.vertices + distance * self.normals
        return np.einsum("kj,kjd->kd", weights, offset[self.faces[faces]])


@dataclass(frozen=True)
class RibSections:
    """A rib's sections after splitting its edges; arrays of K sections.

    A corner of section k is ``centers[k] + scale * lateral[k] + height * vertical[k]``.
    """

    centers: np.ndarray  # (K, 3) on the surface
    tangents: np.ndarray  # (K, 3) unit: the normal of the section's plane (bisecting the turn there)
    normals: np.ndarray  # (K, 3) unit: the section's up direction in its plane
    lateral_left: np.ndarray  # (K, 3) from the centre line to the left side (mitered)
    lateral_right: np.ndarray  # (K, 3) to the right side (mitered)
    vertical: np.ndarray  # (K, 3) one unit of height (mitered)
    bottom: np.ndarray  # (K,) height of the bottom
    top: np.ndarray  # (K,) height of the top
    closed: bool


def split_counts(ribs: list[RibStream], surface: ShellSurface | None, tolerances: RibSectionTolerances) -> list[np.ndarray]:
    """Parts per edge of each rib, from how far its chord's midpoint stands off the surface."""
    if not ribs:
        return []
    segments = [_segment_ends(rib) for rib in ribs]
    thickness_ratio = np.concatenate([_thickness_ratio(rib, tolerances) for rib in ribs])
    counts = np.ceil(np.log(thickness_ratio) / np.log1p(tolerances.thickness_step))
    if surface is not None:
        middles = np.vstack([0.5 * (start + end) for start, end in segments])
        on_surface, _, _ = surface.closest(middles)
        deviation = np.linalg.norm(on_surface - middles, axis=1)
        counts = np.maximum(counts, np.ceil(np.sqrt(deviation / tolerances.surface_deviation)))
    counts = np.clip(counts, 1, tolerances.largest_split).astype(np.int64)
    bounds = np.cumsum([0] + [len(start) for start, _ in segments])
    return [counts[first:last] for first, last in zip(bounds[:-1], bounds[1:])]


def _segment_ends(rib: RibStream) -> tuple[np.ndarray, np.ndarray]:
    """Start and end points (s, 3) of the rib's edges."""
    following = np.roll(rib.points, -1, axis=0)
    return rib.points[: rib.segment_count], following[: rib.segment_count]


def _thickness_ratio(rib: RibStream, tolerances: RibSectionTolerances) -> np.ndarray:
    """(s,) larger over smaller thickness at the ends of each edge (>= 1)."""
    thickness = np.maximum(rib.thickness, tolerances.smallest_section)
    following = np.roll(thickness, -1)
    first, last = thickness[: rib.segment_count], following[: rib.segment_count]
    return np.maximum(first, last) / np.minimum(first, last)


def rib_sections(rib: RibStream, counts: np.ndarray, surface: ShellSurface | None, heights: tuple[float, float],
                 tolerances: RibSectionTolerances) -> RibSections:
    """The rib's sections at its vertices and at its edges' split points (moved onto the surface).

    ``heights`` are the bottom of a standing rib and the shell's top (mm
    along the normal); a centred rib (``rib.centered``) spans ``[-h / 2,
    shell top + h / 2]`` instead.

    Each section lies in the plane that bisects the centre line's turn there
    (its normal is the mean of the directions in and out), with the rib's
    normal made perpendicular to that tangent as its up direction and
    ``across = up x tangent``, and is stretched by ``1 / cos(turn / 2)`` along
    the turn: the mitered joint of a polyline sweep, so that every part keeps
    its width and height perpendicular to its own direction. The end sections
    of an open rib have no second part to share a plane with: they stand on
    the rib's normal, square to their part's direction in the tangent plane.
    """
    bottom, shell_top = heights
    count = len(rib.points)
    index = np.arange(count)
    following = np.roll(index, -1)[: rib.segment_count]
    # Per section: the vertex it starts from, the next one and the parameter between them.
    first = np.repeat(index[: rib.segment_count], counts)
    second = np.repeat(following, counts)
    parameter = np.concatenate([np.arange(part) / part for part in counts])
    if not rib.closed:
        first, second, parameter = np.append(first, count - 1), np.append(second, count - 1), np.append(parameter, 0.0)
    t = parameter[:, None]
    centers = rib.points[first] + t * (rib.points[second] - rib.points[first])
    inside = parameter > 0
    if surface is not None and np.any(inside):
        centers[inside] = surface.closest(centers[inside])[0]
    normals = (1 - t) * rib.normals[first] + t * rib.normals[second]
    normals /= np.linalg.norm(normals, axis=1, keepdims=True)
    parts = np.roll(centers, -1, axis=0) - centers if rib.closed else np.diff(centers, axis=0)
    parts /= np.linalg.norm(parts, axis=1, keepdims=True)
    if not rib.closed and tolerances.end_overlap > 0:
        centers[0] -= tolerances.end_overlap * parts[0]
        centers[-1] += tolerances.end_overlap * parts[-1]
    incoming = np.roll(parts, 1, axis=0) if rib.closed else np.vstack([parts[:1], parts])
    outgoing = parts if rib.closed else np.vstack([parts, parts[-1:]])
    tangents = incoming + outgoing
    if not rib.closed:  # an end section stands on the normal: square to its part in the tangent plane
        tangents[[0, -1]] -= np.sum(tangents[[0, -1]] * normals[[0, -1]], axis=1, keepdims=True) * normals[[0, -1]]
    tangents /= np.linalg.norm(tangents, axis=1, keepdims=True)
    up = normals - np.sum(normals * tangents, axis=1, keepdims=True) * tangents
    up /= np.linalg.norm(up, axis=1, keepdims=True)
    across = np.cross(up, tangents)
    turn = outgoing - incoming
    if not rib.closed:
        turn[[0, -1]] = 0.0
    turn_length = np.linalg.norm(turn, axis=1, keepdims=True)
    turn = np.where(turn_length > 1e-12, turn / np.maximum(turn_length, 1e-300), 0.0)
    stretch = 1.0 / np.maximum(np.sum(tangents * outgoing, axis=1), 1.0 / tolerances.largest_miter) - 1.0

    def mitered(offsets: np.ndarray) -> np.ndarray:
        return offsets + (stretch * np.sum(offsets * turn, axis=1))[:, None] * turn

    ends = (rib.thickness[first], rib.thickness[second])
    thickness, left = section_at(ends, (rib.width_left[first], rib.width_left[second]), parameter)
    _, right = section_at(ends, (rib.width_right[first], rib.width_right[second]), parameter)
    total = left + right
    widen = np.where(total < tolerances.smallest_section,
                     tolerances.smallest_section / np.maximum(total, 1e-300), 1.0)
    left = np.where(total > 0, left * widen, tolerances.smallest_section / 2)
    right = np.where(total > 0, right * widen, tolerances.smallest_section / 2)
    rise = thickness / 2 if rib.centered else thickness
    low = -rise if rib.centered else np.full_like(thickness, bottom)
    top = np.maximum(shell_top + rise, low + tolerances.smallest_section)
    return RibSections(centers, tangents, up, mitered(left[:, None] * across), mitered(-right[:, None] * across),
                     mitered(up), low, top, rib.closed)


# Section corners: 0 bottom right, 1 bottom left, 2 top left, 3 top right (counter-clockwise about the
# stream's direction, with across to the left and the normal up).
_RIGHT, _LEFT = 0, 1
_CORNER_SIDE = np.array([_RIGHT, _LEFT, _LEFT, _RIGHT])


def section_corners(sections: RibSections, scale: np.ndarray) -> np.ndarray:
    """(K, 4, 3) corners of the sections, each side's lateral extent scaled by ``scale`` (K, 2)."""
    right = sections.lateral_right * scale[:, _RIGHT, None]
    left = sections.lateral_left * scale[:, _LEFT, None]
    low = sections.centers + sections.bottom[:, None] * sections.vertical
    high = sections.centers + sections.top[:, None] * sections.vertical
    return np.stack([low + right, low + left, high + left, high + right], axis=1)


def unflipped_scale(sections: RibSections, tolerances: RibSectionTolerances, what: str) -> np.ndarray:
    """(K, 2) lateral scales that keep every part between its two section planes (see "Sharp turns" in ``docs/notes/reinforcement.md``).

    Part k joins sections k and k + 1. Its far section's corners must lie
    ahead of section k's plane and its near section's corners behind section
    k + 1's plane, by ``rail_share`` of the part's length: then each part lies
    in the wedge between its two planes and consecutive parts cannot cross.
    Each condition involves one section's scale only, so one pass settles them.
    """
    count = len(sections.centers)
    start = np.arange(count if sections.closed else count - 1)
    end = (start + 1) % count
    lengths = np.linalg.norm(sections.centers[end] - sections.centers[start], axis=1)
    needed = tolerances.rail_share * lengths
    fixed = section_corners(sections, np.zeros((count, 2)))
    lateral = np.stack([sections.lateral_right, sections.lateral_left], axis=1)[:, _CORNER_SIDE]  # (K, 4, 3)
    scale = np.ones((count, 2))
    for section, plane, sign in ((end, start, 1.0), (start, end, -1.0)):
        # sign * (corner - plane centre) . plane tangent >= needed, for the corners of `section`.
        base = sign * np.einsum("skd,sd->sk", fixed[section] - sections.centers[plane, None], sections.tangents[plane])
        if np.any(base < needed[:, None]):
            part = int(np.argwhere(base < needed[:, None])[0, 0])
            raise GeometryError(
                f"{what}: its section turns over along part {part} (the normals turn faster than the rib is "
                "long); use thinner ribs or a larger cell size")
        reach = sign * np.einsum("skd,sd->sk", lateral[section], sections.tangents[plane])
        bound = np.where(reach < 0, (base - needed[:, None]) / np.where(reach < 0, -reach, 1.0), np.inf)
        for side in (_RIGHT, _LEFT):
            np.minimum.at(scale[:, side], section, np.minimum(1.0, bound[:, _CORNER_SIDE == side].min(axis=1)))
    return scale


SIDE_SPLITS = (((0, 1, 2), (0, 2, 3)), ((0, 1, 2), (0, 2, 3)), ((0, 1, 3), (1, 2, 3)), ((0, 1, 3), (1, 2, 3)))
"""The two triangles (positions in the quad) that each side of a part is split into where it is not planar.

Side k of the part between sections i and j is the quad of corners (i k, i k + 1, j k + 1, j k). Bottom and
left split from the start's right / bottom corner, top and right along the same diagonals as their opposite
sides, so that opposite sides stay apart by the interpolated width or height where the normals twist (with
crossed diagonals a 10 um wide, 2 mm tall rib twisted by 0.3 rad folds through itself)."""


def rib_bottom(shell_thickness: float, tolerances: RibSectionTolerances) -> float:
    """mm along the normal: where a standing rib starts, ``min(shell_overlap, h_s / 2)`` below the shell's top."""
    return shell_thickness - min(tolerances.shell_overlap, shell_thickness / 2)


def rib_name(index: int, rib: RibStream) -> str:
    """The rib's name in error messages: its index, kind and edge count."""
    return f"rib {index} ({'diagonal' if rib.diagonal else 'stream'} of {rib.segment_count} edges)"


def swept_sections(ribs: list[RibStream], surface: ShellSurface | None, shell_thickness: float,
                   tolerances: RibSectionTolerances) -> Iterator[tuple[str, RibSections, np.ndarray]]:
    """Each rib's name, sections and sharp-turn scales (K, 2) in turn, on a shell ``shell_thickness`` mm thick.

    ``surface`` moves the split points onto the shell surface and splits the chords that leave it
    (:func:`split_counts`); None keeps the ribs on their own chords (the B-rep on the network's triangles).
    Raises GeometryError when a section turns over whatever its width.
    """
    heights = (rib_bottom(shell_thickness, tolerances), shell_thickness)
    for index, (rib, counts) in enumerate(zip(ribs, split_counts(ribs, surface, tolerances))):
        what = rib_name(index, rib)
        sections = rib_sections(rib, counts, surface, heights, tolerances)
        yield what, sections, unflipped_scale(sections, tolerances, what)
