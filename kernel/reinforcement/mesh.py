"""The reinforced shell as one watertight triangle mesh: rib streams swept and fused with the shell.

Seed ``003_f7a2dd4ed5d9d5f1`` ch. 3, §3.7 "Inflation" (Fig. 3.14b): every rib
of :func:`kernel.reinforcement.streams.rib_streams` is swept into one closed solid that
interpolates its thickness and widths along its length, and all of them are
merged with the shell into a manifold watertight mesh (the thesis uses Zhou
et al.'s mesh booleans; we use manifold3d).

Pieces
------
- The **shell slab**: the input surface and its offset by ``h_s`` along the
  (area-weighted) vertex normals, joined by side walls along the boundary of
  an open shell. There is none when ``h_s = 0``.
- One **sweep** per rib. At each stream vertex the section is the rectangle
  ``[-width_right, width_left]`` along ``across`` and
  ``[h_s - overlap, h_s + thickness]`` along the normal (mitered where the
  stream turns, see "Sharp turns"); consecutive sections are joined by quads
  (two triangles each), the ends are capped, and a closed stream is joined
  end to start. The rib starts ``overlap``
  (:attr:`RibMeshTolerances.shell_overlap`) below the shell's top so that the
  union fuses it to the slab; that part lies inside the slab and adds no
  volume. A centred rib (:attr:`kernel.reinforcement.streams.RibStream.centered`,
  :mod:`kernel.reinforcement.placement`) spans ``[-thickness / 2, h_s + thickness / 2]``
  instead: through the slab, the same material outside it. Open ribs reach
  :attr:`RibMeshTolerances.end_overlap` past their ends, so ribs meeting end
  to end overlap.
- On a curved shell a stream edge is a chord that leaves the surface (the
  bowl's 10 mm edges stand 0.3 mm off it). Such edges are split into equal
  parts, with the split points moved onto the surface and the section values
  interpolated (:func:`kernel.reinforcement.streams.section_at`), until the rib's base
  stays within :attr:`RibMeshTolerances.surface_deviation` of the surface;
  edges whose thickness changes much are split too
  (:attr:`RibMeshTolerances.thickness_step`). At the split points the section
  is square to the centre line: its up direction is the interpolated normal
  made perpendicular to it (at a vertex of a curved shell it leans from the
  surface normal by half the angle the chord makes with the tangent plane).

All pieces are fused by **one** batched union
(:func:`kernel.mesh.manifold.union`, ``Manifold.batch_boolean``), not a loop of
pairwise unions; on an open shell the result is then intersected with the
shell's outline prism (:attr:`RibPieces.outline`), which trims ribs hanging
over the boundary.

Sharp turns
-----------
Each section lies in the plane that bisects the sweep's turn there and is
stretched along the turn by ``1 / cos(turn / 2)`` (a mitered joint), so every
part keeps its width and height square to its own direction; a part then lies
in the wedge between its two section planes, and consecutive parts cannot
cross as long as each part's corners stay ahead of the plane behind it and
behind the plane ahead (by :attr:`RibMeshTolerances.rail_share` of its length).
At a sharp turn with widths a large share of an edge the inner corners move
past the next plane; there that side of the section is narrowed until they
clear it (:attr:`RibMesh.clamped_sections` counts them; they cost volume). A
section whose corners cross the plane whatever its width (normals turning
faster than the rib is long) is a :class:`kernel.core.errors.GeometryError`.
Opposite quads of a part are split along parallel diagonals
(:func:`sweep_mesh`), so a thin rib whose normals twist does not fold through
itself either.

Volume
------
Per cell, (3.1) is the blocks' first-order volume ``sum l w h`` less
quadratic corner terms (where a trapezoid is clipped by its triangle's other
sides and where two trapezoids overlap): the optimizer's volume is
``V = sum l w h - Q``. On a flat shell the ribs hold that same first-order
volume (section areas linear along every edge, :mod:`kernel.reinforcement.streams`; a
residue below ``thickness_step^2 / 6`` where the thickness varies), and the
union takes off their own overlaps where they cross and meet: the same
corners seen from the vertices, between 0 and about Q. So on a flat shell

    ``|V_ribs - V| <= Q = sum l w h - V``  (:func:`corner_volume`),

with ``V_ribs = volume - shell_volume``: on the shelf (resolution 0.5)
``V_ribs - V = +3.3 mm^3`` (0.8 %) against ``Q = 4.95 mm^3`` (1.1 %). On a
curved shell the ribs stand along the normals: a rib ``h`` tall on the
concave side of a radius R, over a chord of angle theta, holds
``theta / (2 sin(theta / 2)) (1 - h / 2R)`` times its flat volume, more on the
convex side. With that factor c the bound reads ``|V_ribs - c V| <= c Q``: on
the bowl (resolution 0.3, c = 0.978) ``V_ribs - V = -2.6 mm^3`` (-2.1 %), and
``V_ribs - c V = +0.06 mm^3`` against ``c Q = 0.18 mm^3``. Beyond these,
``min_feature`` reshapes the sections by design (it adds material where a
section is narrower or lower than a printable wall, and drops the traces on a
shell, :mod:`kernel.reinforcement.streams`), sharp-turn clamps remove some, and open
ends reach ``end_overlap`` past their vertices (``2 end_overlap w h`` per rib
at most).

Units: mm.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from pathlib import Path

import manifold3d
import numpy as np
import trimesh
from scipy.spatial import cKDTree

from kernel.core.errors import GeometryError
from kernel.brep.export import atomic_write
from kernel.mesh.manifold import to_arrays, to_manifold, union
from kernel.reinforcement.placement import rib_placement
from kernel.reinforcement.streams import RibStream, rib_streams, section_at
from kernel.reinforcement.problem import ShellProblem, vertex_normals
from kernel.core.tolerances import TOLERANCES


@dataclass(frozen=True)
class RibMeshTolerances:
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
        clear of the next part's section plane (see "Sharp turns").
    largest_miter : float
        Largest stretch of a section at a turn, ``1 / cos(turn / 2)`` (2: a
        120 degree turn). Streams turn by at most 1.5 x 35 degrees
        (:attr:`kernel.reinforcement.network.NetworkSettings.straight_angle`), a miter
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


RIB_MESH_TOLERANCES = RibMeshTolerances()
"""The defaults."""


@dataclass(frozen=True)
class RibPieces:
    """The solids to fuse, each a closed manifold3d solid.

    Attributes
    ----------
    shell : manifold3d.Manifold or None
        The shell slab; None when ``h_s = 0``.
    ribs : list of manifold3d.Manifold
        One sweep per rib, in the order of the streams.
    outline : manifold3d.Manifold or None
        The region over an open shell that the ribs are trimmed to: the
        surface's prism along the normals from one margin below it to two
        margins above the tallest rib (margin: the largest of the tallest rib,
        ``h_s`` and 1 mm). A rib's rectangle reaches past its edge's ends by
        its width, and wide ribs meeting the boundary at an angle would hang
        over it. None for a closed shell or no ribs.
    clamped_sections : int
        Section sides whose width the sharp-turn check scaled down.
    largest_base_gap : float, mm
        Largest height of a rib's bottom corner above the shell's top
        (negative: every corner is inside the slab). Large positive values
        come from wide ribs on the convex side of a curved shell, whose flat
        base leaves the surface by ``kappa w^2 / 2`` at its edges (the pipe's
        8 mm wide blocks at resolution 0.3: 1.1 mm).
    """

    shell: manifold3d.Manifold | None
    ribs: list = field(repr=False)
    outline: manifold3d.Manifold | None = None
    clamped_sections: int = 0
    largest_base_gap: float = 0.0

    @property
    def solids(self) -> list[manifold3d.Manifold]:
        """All pieces, the shell first."""
        return ([self.shell] if self.shell is not None else []) + list(self.ribs)


@dataclass(frozen=True)
class RibMesh:
    """The reinforced shell as one watertight mesh.

    The mesh is manifold3d's: every edge in exactly two faces of the indexed
    mesh. Where rib tops are coplanar (every rib at ``h_max``), the union keeps
    a few distinct vertices closer than 1e-8 mm (zero-width features of its
    symbolic perturbation); a reader that merges vertices by position at that
    scale, as STL readers must, sees a handful of non-manifold edges there (6
    on the shelf). 3MF keeps the indexing.

    Attributes
    ----------
    vertices : (n, 3) float64, mm
    faces : (m, 3) int64
        Outward, counter-clockwise seen from outside.
    manifold : manifold3d.Manifold
        The same solid.
    volume : float, mm^3
    shell_volume : float, mm^3
        The slab's own volume (0 without a shell).
    rib_volume : float, mm^3
        ``volume - shell_volume``: the material the ribs add.
    streams : list of RibStream
        The ribs that were swept.
    bodies : int
        Connected pieces of the solid (1 when everything is fused).
    clamped_sections : int
        See :class:`RibPieces`.
    largest_base_gap : float, mm
        See :class:`RibPieces`.
    """

    vertices: np.ndarray
    faces: np.ndarray
    manifold: manifold3d.Manifold = field(repr=False)
    volume: float
    shell_volume: float
    rib_volume: float
    streams: list = field(repr=False)
    bodies: int = 1
    clamped_sections: int = 0
    largest_base_gap: float = 0.0

    def as_trimesh(self) -> trimesh.Trimesh:
        """The mesh as a :class:`trimesh.Trimesh` (not processed)."""
        return trimesh.Trimesh(self.vertices, self.faces, process=False)

    def write_stl(self, path: str | Path) -> Path:
        """Write a binary STL (mm) at ``path``; nothing is left there if it fails. Returns the path."""
        return self._write(path, ".stl")

    def write_3mf(self, path: str | Path) -> Path:
        """Write a 3MF (mm) at ``path``; nothing is left there if it fails. Returns the path."""
        return self._write(path, ".3mf")

    def _write(self, path: str | Path, suffix: str) -> Path:
        path = Path(path)
        if path.suffix.lower() != suffix:
            raise ValueError(f"path: {str(path)!r} must end in {suffix}")
        mesh = self.as_trimesh()
        return atomic_write(path, lambda temporary: mesh.export(temporary, file_type=suffix[1:]))


# ---------------------------------------------------------------------------
# The shell surface: closest points and the slab


class _Surface:
    """The input surface with its closest-point query and offset (internal)."""

    def __init__(self, vertices: np.ndarray, faces: np.ndarray, tolerances: RibMeshTolerances):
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


def shell_slab(vertices: np.ndarray, faces: np.ndarray, thickness: float, *,
               start: float = 0.0) -> tuple[np.ndarray, np.ndarray]:
    """The shell as a closed slab: the surface, its offset and side walls along the boundary.

    Parameters
    ----------
    vertices : (n, 3) float, mm
    faces : (m, 3) int
        A consistently oriented, edge-manifold surface; the slab grows along its normals.
    thickness : float, mm
        ``h_s`` > 0; each vertex is offset by it along its area-weighted normal.
    start : float, mm, default 0
        Offset of the slab's bottom from the surface along the same normals.

    Returns
    -------
    V : (2n, 3) float, mm
        The bottom's vertices (the surface when ``start`` is 0), then the top's.
    F : (2m + 2b, 3) int
        Outward faces: the top, the reversed bottom, two triangles per
        boundary edge (b of them).
    """
    if not (math.isfinite(thickness) and thickness > 0):
        raise ValueError(f"thickness: {thickness!r} mm, a slab needs a positive shell thickness")
    if not math.isfinite(start):
        raise ValueError(f"start: {start!r} mm, must be a finite offset")
    vertices = np.asarray(vertices, dtype=float)
    faces = np.asarray(faces, dtype=np.int64)
    count = len(vertices)
    normals = vertex_normals(vertices, faces)
    bottom = vertices + start * normals
    top = vertices + (start + thickness) * normals
    a, b = _boundary_edges(faces).T
    walls = np.vstack([np.column_stack([a, b, b + count]), np.column_stack([a, b + count, a + count])])
    return np.vstack([bottom, top]), np.vstack([faces + count, faces[:, ::-1], walls])


def _boundary_edges(faces: np.ndarray) -> np.ndarray:
    """(b, 2) int: the directed boundary edges of a consistently oriented surface (surface on their left)."""
    starts, ends = faces.ravel(), np.roll(faces, -1, axis=1).ravel()
    directed = set(zip(starts.tolist(), ends.tolist()))
    return np.array([(a, b) for a, b in zip(starts.tolist(), ends.tolist()) if (b, a) not in directed],
                    dtype=np.int64).reshape(-1, 2)


# ---------------------------------------------------------------------------
# Sweeps


@dataclass(frozen=True)
class RibSections:
    """A rib's sections after splitting its edges (internal); arrays of K sections.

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


def split_counts(ribs: list[RibStream], surface: _Surface | None, tolerances: RibMeshTolerances) -> list[np.ndarray]:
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


def _thickness_ratio(rib: RibStream, tolerances: RibMeshTolerances) -> np.ndarray:
    """(s,) larger over smaller thickness at the ends of each edge (>= 1)."""
    thickness = np.maximum(rib.thickness, tolerances.smallest_section)
    following = np.roll(thickness, -1)
    first, last = thickness[: rib.segment_count], following[: rib.segment_count]
    return np.maximum(first, last) / np.minimum(first, last)


def rib_sections(rib: RibStream, counts: np.ndarray, surface: _Surface | None, heights: tuple[float, float],
                 tolerances: RibMeshTolerances) -> RibSections:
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


def unflipped_scale(sections: RibSections, tolerances: RibMeshTolerances, what: str) -> np.ndarray:
    """(K, 2) lateral scales that keep every part between its two section planes (see "Sharp turns").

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


def sweep_mesh(sections: RibSections, scale: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """``(V, F)`` of a rib's sweep: (4K, 3) corners and outward triangles (quads, caps when open).

    Where the normals twist about an edge its quads are not planar. Opposite
    quads (left and right, bottom and top) are split along parallel diagonals
    (from the start's bottom to the end's top, from the start's right to the
    end's left), so that each pair stays apart by the interpolated width or
    height: with crossed diagonals a 10 um wide, 2 mm tall rib twisted by
    0.3 rad folds through itself.
    """
    count = len(sections.centers)
    vertices = section_corners(sections, scale).reshape(-1, 3)
    start = np.arange(count if sections.closed else count - 1)
    end = (start + 1) % count
    faces = []
    for corner in range(4):
        following = (corner + 1) % 4
        a, b = 4 * start + corner, 4 * start + following
        c, d = 4 * end + following, 4 * end + corner
        if corner < 2:  # bottom and left: split from the start's right / bottom corner
            faces += [np.column_stack([a, b, c]), np.column_stack([a, c, d])]
        else:  # top and right: the same diagonals as their opposite faces
            faces += [np.column_stack([a, b, d]), np.column_stack([b, c, d])]
    if not sections.closed:
        last = 4 * (count - 1)
        faces.append(np.array([[0, 2, 1], [0, 3, 2], [last, last + 1, last + 2], [last, last + 2, last + 3]]))
    return vertices, np.vstack(faces).astype(np.int64)


def _base_gap(surface: _Surface | None, sections: RibSections, corners: np.ndarray, shell_thickness: float) -> float:
    """Largest height of the sweep's bottom corners above the shell's top (see :class:`RibPieces`)."""
    if surface is None:
        return -math.inf
    bottom = corners[:, :2].reshape(-1, 3)
    normals = np.repeat(sections.normals, 2, axis=0)
    _, faces, weights = surface.closest(bottom)
    top = surface.offset_points(faces, weights, shell_thickness)
    return float(np.max(np.sum((bottom - top) * normals, axis=1)))


# ---------------------------------------------------------------------------
# Public entry points


def rib_pieces(shell_vertices: np.ndarray, shell_faces: np.ndarray, shell_thickness: float, ribs: list[RibStream],
               *, tolerances: RibMeshTolerances = RIB_MESH_TOLERANCES) -> RibPieces:
    """The shell slab and one closed sweep per rib, not yet fused.

    Parameters
    ----------
    shell_vertices : (n, 3) float, mm
    shell_faces : (m, 3) int
        The shell's surface, consistently oriented; ribs stand on the side of
        its normals (their own ``normals``).
    shell_thickness : float, mm
        ``h_s`` >= 0; no slab when 0.
    ribs : list of RibStream
    tolerances : RibMeshTolerances

    Raises
    ------
    ValueError
        On a negative shell thickness.
    GeometryError
        When a sweep or the slab is not a valid manifold, or a section turns over.
    """
    if not (math.isfinite(shell_thickness) and shell_thickness >= 0):
        raise ValueError(f"shell_thickness: {shell_thickness!r} mm, must be >= 0")
    surface = _Surface(shell_vertices, shell_faces, tolerances)
    shell = None
    if shell_thickness > 0:
        shell = to_manifold(*shell_slab(shell_vertices, shell_faces, shell_thickness), "shell slab")
    bottom = shell_thickness - min(tolerances.shell_overlap, shell_thickness / 2)
    outline = None
    if ribs and len(_boundary_edges(np.asarray(shell_faces, dtype=np.int64))):
        margin = max(max(float(np.max(rib.thickness)) for rib in ribs), shell_thickness, 1.0)
        outline = to_manifold(*shell_slab(shell_vertices, shell_faces, shell_thickness + 3 * margin, start=-margin),
                              "shell outline")
    solids, clamped, gap = [], 0, -math.inf
    for index, (rib, counts) in enumerate(zip(ribs, split_counts(ribs, surface, tolerances))):
        what = f"rib {index} ({'diagonal' if rib.diagonal else 'stream'} of {rib.segment_count} edges)"
        sections = rib_sections(rib, counts, surface, (bottom, shell_thickness), tolerances)
        scale = unflipped_scale(sections, tolerances, what)
        clamped += int(np.sum(scale < 1))
        vertices, faces = sweep_mesh(sections, scale)
        gap = max(gap, _base_gap(surface, sections, vertices.reshape(-1, 4, 3), shell_thickness))
        solid = to_manifold(vertices, faces, what)
        if solid.volume() <= 0:
            raise GeometryError(f"{what}: the sweep is inside out (volume {solid.volume():.3g} mm^3)")
        solids.append(solid)
    return RibPieces(shell, solids, outline, clamped, gap)


def fuse(pieces: RibPieces, ribs: list[RibStream]) -> RibMesh:
    """One batched union of ``pieces`` (:func:`kernel.mesh.manifold.union`), trimmed to their outline.

    Raises GeometryError when manifold3d reports an error or the result is empty.
    """
    solids = pieces.solids
    if not solids:
        raise GeometryError("rib solid: nothing to fuse (no shell and no ribs)")
    try:
        solid = union(solids)
        if pieces.outline is not None:
            solid = solid ^ pieces.outline
    except Exception as err:  # manifold3d raises plain RuntimeErrors
        raise GeometryError(f"rib solid: the union of {len(solids)} pieces failed ({err})") from err
    if solid.status() != manifold3d.Error.NoError or solid.is_empty():
        raise GeometryError(f"rib solid: the union of {len(solids)} pieces is invalid ({solid.status().name})")
    vertices, faces = to_arrays(solid)
    shell_volume = float(pieces.shell.volume()) if pieces.shell is not None else 0.0
    volume = float(solid.volume())
    bodies = sum(1 for piece in solid.decompose() if piece.volume() > TOLERANCES.interference_volume)
    return RibMesh(vertices, faces, solid, volume, shell_volume, volume - shell_volume, list(ribs), bodies,
                   pieces.clamped_sections, pieces.largest_base_gap)


def rib_solid(shell_vertices: np.ndarray, shell_faces: np.ndarray, shell_thickness: float, ribs: list[RibStream],
              *, tolerances: RibMeshTolerances = RIB_MESH_TOLERANCES) -> RibMesh:
    """The shell slab and the ribs' sweeps fused into one watertight mesh (see :func:`rib_pieces`)."""
    return fuse(rib_pieces(shell_vertices, shell_faces, shell_thickness, ribs, tolerances=tolerances), ribs)


def rib_solid_mesh(problem: ShellProblem, network, design, *, min_feature: float = 0.0,
                   drop_traces: bool | None = None, placement: str = "auto",
                   tolerances: RibMeshTolerances = RIB_MESH_TOLERANCES) -> RibMesh:
    """The reinforced shell of an optimized design as one watertight mesh (§3.7 "Inflation").

    Parameters
    ----------
    problem : ShellProblem
        Its surface and ``shell_thickness`` make the slab.
    network : kernel.reinforcement.network.CellNetwork
    design : kernel.reinforcement.cells.CellDesign
        Optimized on ``network`` (:func:`kernel.reinforcement.pipeline.reinforce`).
    min_feature : float, mm, default 0
        Smallest wall the printer makes (:func:`kernel.reinforcement.streams.rib_streams`).
    drop_traces : bool, optional
        Whether ``min_feature`` drops ribs that carry only the width floor's
        trace. Default: when there is a shell (``h_s > 0``) to join what is
        left; without one the traces hold the ribs together and are kept.
    placement : str, default "auto"
        ``"standing"`` ribs on the shell's top, ``"centered"`` ribs across it,
        or ``"auto"``: the one the design suits (:func:`kernel.reinforcement.placement.rib_placement`).
    tolerances : RibMeshTolerances

    Returns
    -------
    RibMesh

    Raises
    ------
    ValueError
        On a bad ``min_feature`` or ``placement``, or a design not made on ``network``.
    GeometryError
        When a piece or the union is invalid.
    """
    if drop_traces is None:
        drop_traces = problem.shell_thickness > 0
    centered = rib_placement(design, problem.shell_thickness, placement) == "centered"
    ribs = rib_streams(network, design, min_feature=min_feature, drop_traces=drop_traces, centered=centered)
    return rib_solid(problem.vertices, problem.faces, problem.shell_thickness, ribs, tolerances=tolerances)


def corner_volume(design) -> float:
    """``Q = sum l w h - V``, mm^3: the corner terms of (3.1), the tolerance of the solid's rib volume.

    ``sum l w h`` runs over the design's blocks (edge length, width,
    thickness) and ``V`` is the design's volume (3.1). The ribs of
    :func:`rib_solid_mesh` on a flat shell hold ``V`` within ``Q`` (see "Volume"
    in the module notes).
    """
    beams = design.beams
    first_order = np.sum(np.asarray(design.width) * np.asarray(design.thickness) * beams.edge_length[beams.block_edge])
    return float(first_order - design.volume)
