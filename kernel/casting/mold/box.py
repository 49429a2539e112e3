"""Two-piece rigid mold boxes: a block minus the cast, split at the cut plane.

Seed ``000_4a6205648933b786`` §7 made its molds by hand (its Figs. 3 and 14).
:func:`build_mold` does it from a castable state with manifold3d booleans run
in the plane's frame (:mod:`kernel.casting.mold.frame`), where the block is
axis-aligned: the cavities (the cast scaled for shrinkage and offset along
its normals, in a grid), a way in for every body (spout or runner, vents;
:mod:`kernel.casting.mold.cavity_access` checks it), wedge slits and keys
(:mod:`kernel.casting.mold.features`). The halves come off because, when no
face breaks N.d >= 0 on its side and d1 . n > 0, every line parallel to d1
meets the cast above the plane in one interval starting at the plane; the
drafted channels keep that property and the keys' taper releases along d1
and -d2 (the argument in full: docs/notes/casting-mold.md).
:mod:`kernel.casting.mold.demolding` proves it by translation.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field, replace
from functools import cached_property

import manifold3d
import numpy as np
from scipy.spatial import cKDTree

from kernel.casting.analysis.castability import (
    PLANE_SNAP_RATIO,
    CastState,
    castability_energy,
    face_geometry,
    is_castable,
    violating_area,
    violating_faces,
)
from kernel.casting.mold.cavity_access import CavityAccess, cast_bodies, cavity_access, check_reachable
from kernel.casting.mold.features import (
    WedgeSlit,
    body_name,
    channel_cutters,
    channel_frustum,
    drafted_channel,
    key_bump,
    key_socket,
    pour_channels,
)
from kernel.casting.mold.features import vents as placed_vents
from kernel.casting.mold.frame import MoldFrame, mold_frame, parting_segments
from kernel.casting.mold.keys import EMBED, RegistrationKey
from kernel.casting.mold.settings import MoldBox
from kernel.core.errors import GeometryError
from kernel.core.limits import check_mold_faces, check_part_size
from kernel.core.parameters import ParameterError, require
from kernel.core.progress import Progress
from kernel.core.tolerances import TOLERANCES
from kernel.mesh.manifold import checked, solid_pieces, to_arrays, to_manifold, translated, union
from kernel.mesh.primitives import signed_volume
from kernel.mesh.self_intersection import self_intersections

AXES = MoldFrame(np.zeros(3), *np.eye(3))
"""The frame coordinates themselves, as a frame: the booleans run in them."""

IN_PLANE = 1e-9
"""mm: a cast vertex this close to the cut plane lies in it."""

MINIMUM_LIFT_DEGREES = 80.0
"""A removal direction may lean at most this far from the plane normal (without
keys): beyond it, drafted channels and the lift off the plane get too flat."""

CAVITY_OFFSET_PART_SHARE = 0.02
"""``|cavity_offset|`` is at most this share of the part's smallest extent: the
volume's second-order change then stays within a few % of its first order
(area x offset), and thin parts are not offset through themselves."""

OFFSET_MITRE_LIMIT = 3.0
"""A vertex of an offset surface moves at most this many times the offset. A box
corner moves sqrt(3) times it (its three faces' planes meet there); a tip sharper
than about 40 degrees would move further (1 / sin of its half angle) and is
blunted instead, as a mitre limit does."""

OFFSET_RANK_SHARE = 1e-6
"""Eigenvalues of a vertex's face-normal matrix below this share of its largest
count as zero: faces whose normals agree to about 0.1 degree offset as one plane
(a flat face's vertices move along its normal, an edge's across both faces)."""

OFFSET_VOLUME_SHARE = 0.25
"""The offset surface's volume change must be within this share of its first order
(area x offset). Curvature changes it by about offset / radius (4 % at the
largest offset of :data:`CAVITY_OFFSET_PART_SHARE`); a fold changes it far more."""


class NotCastableError(ValueError):
    """The state can't be demolded: no mold is built.

    Attributes
    ----------
    energy : float, mm^2
        Castability energy (2) of the state.
    violating_area_fraction : float
        Share (0..1) of the surface that violates the removability condition.
    """

    def __init__(self, energy: float, violating_area_fraction: float, faces: int):
        self.energy = energy
        self.violating_area_fraction = violating_area_fraction
        super().__init__(
            f"not castable in a two-piece mold: energy {energy:.6g} mm^2, {faces} faces "
            f"({100 * violating_area_fraction:.2f} % of the area) violate N.d >= 0 on their side; "
            "no mold written. Try another cut plane (`fabkernel analyze` finds the optimal one) "
            "or deform the shape until its energy is 0 (seed 000 §5)."
        )


@dataclass(frozen=True)
class Mold:
    """A built mold: both halves, what is poured, and where every feature is.

    Attributes
    ----------
    state : CastState
        The (shrinkage-scaled) state the mold was built for.
    frame : MoldFrame
    box : MoldBox
    block_low, block_high : (3,) float, mm
        Corners of the block in frame coordinates (across, up, height).
    half_1, half_2 : manifold3d.Manifold
        Half 1 (the normal's side, removal direction d1, key sockets) and
        half 2 (removal direction d2, key bumps).
    cavities : tuple of manifold3d.Manifold
        The cast copies.
    channel_solids : tuple of manifold3d.Manifold
        What the channels cut, drafted (:func:`kernel.casting.mold.features.drafted_channel`).
    channels, slits, keys : tuples of Channel, WedgeSlit, RegistrationKey
    cavity_offsets : (k, 2) float, mm
        (across, up) offset of each cavity.
    minimum_wall : dict of str to float, mm
        Thinnest wall by kind.
    vent_notes : tuple of str
        Why vents are missing: one line per body that got fewer than
        ``box.vents`` (no other local maximum, too close to a channel, its way
        up would pass too close to the cast).
    """

    state: CastState
    frame: MoldFrame
    box: MoldBox
    block_low: np.ndarray
    block_high: np.ndarray
    half_1: manifold3d.Manifold
    half_2: manifold3d.Manifold
    cavities: tuple
    channel_solids: tuple
    channels: tuple
    slits: tuple
    keys: tuple
    cavity_offsets: np.ndarray
    minimum_wall: dict = field(default_factory=dict)
    vent_notes: tuple = ()

    @property
    def block_size(self) -> np.ndarray:
        """(3,) mm: across, up, along the normal."""
        return self.block_high - self.block_low

    @property
    def block(self) -> manifold3d.Manifold:
        """The uncut block (world coordinates)."""
        return _block_solid(self.frame, self.block_low, self.block_high)

    @cached_property
    def access(self) -> CavityAccess:
        """How every body of the cast is reached from outside in the closed mold
        (:func:`kernel.casting.mold.cavity_access.cavity_access`, in frame coordinates, where the
        block is axis-aligned): part of the proof, which :func:`build_mold` requires
        clear; computed on first use."""
        to_frame = np.column_stack([self.frame.rotation, -self.frame.rotation @ self.frame.origin])
        halves = [half.transform(to_frame) for half in (self.half_1, self.half_2)]
        return cavity_access(_block_solid(AXES, self.block_low, self.block_high), halves,
                             _body_solids([cavity.transform(to_frame) for cavity in self.cavities]))

    @cached_property
    def casting(self) -> manifold3d.Manifold:
        """What sets in the mold: cavities and channels, inside the block."""
        void = union([*self.cavities, *self.channel_solids]) ^ self.block
        # The pieces are disjoint, so their union is their composition (manifold3d 4 has no compose).
        return union(solid_pieces(checked(void, "casting"), TOLERANCES.interference_volume))


def check_castable(state: CastState) -> None:
    """Raise :class:`NotCastableError` unless the state is castable: its energy (2)
    within :func:`kernel.casting.analysis.castability.castable_energy_limit` (rounding noise, a
    shortfall of 1e-9 on one face, is not a violation)."""
    geometry = face_geometry(state)
    if not is_castable(state, geometry):
        slack = TOLERANCES.removability
        fraction = violating_area(state, geometry, slack) / float(geometry.areas.sum())
        raise NotCastableError(castability_energy(state), fraction, int(violating_faces(state, geometry, slack).sum()))


def _check_directions(state: CastState, box: MoldBox) -> None:
    limit = box.key_taper if box.keys else MINIMUM_LIFT_DEGREES
    for name, direction, side in (("direction_1", state.direction_1, 1.0), ("direction_2", state.direction_2, -1.0)):
        lean = math.degrees(math.acos(float(np.clip(side * direction @ state.plane_normal, -1.0, 1.0))))
        if lean >= limit:
            reason = f"the keys' taper ({box.key_taper} deg) would lock; raise key_taper or use no keys" if box.keys else "it must point away from the plane"
            raise ParameterError(name, np.round(direction, 6).tolist(), f"leans {lean:.1f} deg from the plane normal: {reason}")


def _scaled_state(state: CastState, frame: MoldFrame, shrinkage: float) -> CastState:
    factor = 1.0 + shrinkage / 100.0
    return state.with_(vertices=frame.origin + (state.vertices - frame.origin) * factor)


def offset_surface(vertices: np.ndarray, faces: np.ndarray, distance: float, pinned: np.ndarray | None = None) -> np.ndarray:
    """The vertices of a closed surface whose face planes are moved ``distance`` mm along their outward normals.

    Each vertex moves to the least-squares meeting point of its faces' moved
    planes (weighted by face area; :data:`OFFSET_RANK_SHARE`): along the normal
    on a flat face, across both faces on an edge, onto the three planes'
    corner on a box corner, so an a x b x c box becomes exactly
    (a + 2 distance) x (b + 2 distance) x (c + 2 distance). A move longer than
    :data:`OFFSET_MITRE_LIMIT` times ``|distance|`` is shortened to it.

    Parameters
    ----------
    vertices : (n, 3) float, mm
    faces : (m, 3) int, outward
    distance : float, mm
        > 0 grows the solid, < 0 shrinks it.
    pinned : (n,) bool, optional
        Vertices that move only across z (they stay in the plane z = 0).

    Returns
    -------
    (n, 3) float, mm
    """
    corners = vertices[faces]
    crossed = np.cross(corners[:, 1] - corners[:, 0], corners[:, 2] - corners[:, 0])
    weights = np.linalg.norm(crossed, axis=1)
    normals = crossed / np.maximum(weights, np.finfo(float).tiny)[:, None]
    matrix, planes = np.zeros((len(vertices), 3, 3)), np.zeros((len(vertices), 3))
    for corner in range(3):
        np.add.at(matrix, faces[:, corner], weights[:, None, None] * normals[:, :, None] * normals[:, None, :])
        np.add.at(planes, faces[:, corner], weights[:, None] * normals)
    if pinned is not None:
        matrix[pinned, 2, :], matrix[pinned, :, 2], planes[pinned, 2] = 0.0, 0.0, 0.0
    values, vectors = np.linalg.eigh(matrix)
    kept = values > OFFSET_RANK_SHARE * values[:, -1:]
    along = np.einsum("nji,nj->ni", vectors, planes)
    moves = distance * np.einsum("nji,ni->nj", vectors, np.where(kept, along / np.where(kept, values, 1.0), 0.0))
    lengths = np.linalg.norm(moves, axis=1)
    limit = OFFSET_MITRE_LIMIT * abs(distance)
    return vertices + moves * np.minimum(1.0, limit / np.maximum(lengths, np.finfo(float).tiny))[:, None]


def _offset_problem(before: np.ndarray, after: np.ndarray, faces: np.ndarray, distance: float, pinned: np.ndarray) -> str | None:
    """What is wrong with an offset surface (faces turned over, faces crossing, a volume change
    far from ``distance`` times the area of the faces that move: all but those whose corners
    are all ``pinned``), or None when it is sound."""
    def crossed(vertices):
        corners = vertices[faces]
        return np.cross(corners[:, 1] - corners[:, 0], corners[:, 2] - corners[:, 0])
    turned = int((np.einsum("ij,ij->i", crossed(before), crossed(after)) <= 0.0).sum())
    if turned:
        return f"turns {turned} faces over"
    crossings = len(self_intersections(after, faces))
    if crossings:
        return f"passes through itself ({crossings} pairs of faces cross)"
    moving = ~pinned[faces].all(axis=1)
    first_order = 0.5 * float(np.linalg.norm(crossed(before)[moving], axis=1).sum()) * distance
    change = signed_volume(after, faces) - signed_volume(before, faces)
    if abs(change - first_order) > OFFSET_VOLUME_SHARE * abs(first_order):
        return f"changes the volume by {change:.4g} mm^3 where area x offset is {first_order:.4g} mm^3"
    return None


def _offset_state(state: CastState, frame: MoldFrame, distance: float) -> CastState:
    """``state`` with its surface offset by ``distance`` mm (:func:`offset_surface`); the
    vertices in the cut plane stay in it, so the parting line stays on the plane.

    Raises
    ------
    ParameterError
        ``|distance|`` exceeds :data:`CAVITY_OFFSET_PART_SHARE` of the part's
        smallest extent, or the offset surface is unsound (:func:`_offset_problem`).
    """
    if distance == 0.0:
        return state
    size = np.ptp(state.vertices, axis=0)
    shown = " x ".join(f"{value:.4g}" for value in size)
    limit = CAVITY_OFFSET_PART_SHARE * float(size.min())
    require(abs(distance) <= limit, "cavity_offset", distance,
            f"must be within +-{limit:.3g} mm for this part ({100 * CAVITY_OFFSET_PART_SHARE:g} % of its smallest extent, "
            f"kernel.casting.mold.box.CAVITY_OFFSET_PART_SHARE; the part is {shown} mm); use a smaller offset or scale the part")
    local = _snapped_to_plane(frame.to_local(state.vertices))
    pinned = local[:, 2] == 0.0
    moved = offset_surface(local, state.faces, distance, pinned)
    problem = _offset_problem(local, moved, state.faces, distance, pinned)
    require(problem is None, "cavity_offset", distance,
            f"the offset cavity {problem}: the part has features thinner, or gaps narrower, than twice the offset "
            f"(the part is {shown} mm); use a smaller offset")
    return state.with_(vertices=frame.to_world(moved))


def _cavity_offsets(local: np.ndarray, box: MoldBox) -> np.ndarray:
    """(columns * rows, 2) mm offsets in the plane, row by row from the bottom."""
    extent = np.ptp(local[:, :2], axis=0) + box.cavity_wall
    columns = (np.arange(box.columns) - (box.columns - 1) / 2) * extent[0]
    rows = (np.arange(box.rows) - (box.rows - 1) / 2) * extent[1]
    return np.array([(across, up) for up in rows for across in columns])


def _frame_matrix(frame: MoldFrame) -> np.ndarray:
    """(3, 4) affine map from frame coordinates to the world (manifold3d's transform)."""
    return np.column_stack([frame.across, frame.up, frame.normal, frame.origin])


def _block_solid(frame: MoldFrame, low: np.ndarray, high: np.ndarray) -> manifold3d.Manifold:
    return manifold3d.Manifold.cube(tuple(high - low)).translate(tuple(low)).transform(_frame_matrix(frame))


def _cast_bodies(state: CastState) -> list[np.ndarray]:
    """Face indices of each body of the cast (:func:`kernel.casting.mold.cavity_access.cast_bodies`).

    Raises
    ------
    GeometryError
        The cast is hollow, or a body lies wholly on one side of the cut plane
        (no channel in the plane can reach it).
    """
    bodies = cast_bodies(state.vertices, state.faces)
    for index, body in enumerate(bodies):
        heights = state.vertices[state.faces[body].reshape(-1)] @ state.plane_normal - state.plane_offset
        if heights.min() > TOLERANCES.distance or heights.max() < -TOLERANCES.distance:
            size = " x ".join(f"{value:.4g}" for value in np.ptp(state.vertices[state.faces[body].reshape(-1)], axis=0))
            raise GeometryError(f"body {index + 1} of the cast's {len(bodies)} ({size} mm) lies wholly on one side of the cut "
                                "plane: no channel in the plane reaches it; move the plane through every body or mold them separately")
    return bodies


def _slits(box: MoldBox, low: np.ndarray, high: np.ndarray) -> list[WedgeSlit]:
    """``box.slits`` wedge slits, alternately on the +across and -across faces, spread along up."""
    slits = []
    for face_side, count in ((1, (box.slits + 1) // 2), (-1, box.slits // 2)):
        if count == 0:
            continue
        pitch = (high[1] - low[1]) / count
        require(box.slit_length < pitch, "slit_length", box.slit_length, f"{count} slits on a face need at most {pitch:.3g} mm each")
        face = high[0] if face_side > 0 else low[0]
        for index in range(count):
            centre = low[1] + (index + 0.5) * pitch
            slits.append(WedgeSlit(face_side, float(face), float(centre), box.slit_width, box.slit_depth, box.slit_length))
    return slits


def _key_candidates(low: np.ndarray, high: np.ndarray, inset: float, spacing: float = 1.0) -> np.ndarray:
    """Points (k, 2) on rectangles inset from the block outline by ``inset`` and more, 1 mm apart."""
    points = []
    for ring in np.arange(inset, inset + 4.0, spacing):
        a0, a1, u0, u1 = low[0] + ring, high[0] - ring, low[1] + ring, high[1] - ring
        if a1 <= a0 or u1 <= u0:
            break
        for x in np.arange(a0, a1 + 1e-9, spacing):
            points += [(x, u0), (x, u1)]
        for y in np.arange(u0, u1 + 1e-9, spacing):
            points += [(a0, y), (a1, y)]
    return np.unique(np.array(points).reshape(-1, 2), axis=0)


def _gap(solid: manifold3d.Manifold, obstacles: list[manifold3d.Manifold], search: float) -> float:
    """Exact distance (mm, capped at ``search``) from ``solid`` to the union of
    ``obstacles``: the smallest distance to any of them."""
    return min((solid.min_gap(obstacle, search) for obstacle in obstacles), default=search)


def _keys(box: MoldBox, frame: MoldFrame, low, high, obstacles: list[manifold3d.Manifold], obstacle_points: np.ndarray) -> list[RegistrationKey]:
    """``box.keys`` keys as far apart as possible, each at least ``key_wall`` from
    the ``obstacles`` (cavities, channels, slits) and the edges.

    Candidates closer than that to an obstacle vertex (``obstacle_points``,
    (k, 3) mm in frame coordinates) are dropped first; each chosen key is
    then checked by exact distance queries.
    """
    if box.keys == 0:
        return []
    template = RegistrationKey(np.zeros(2), box.key_radius, box.key_height, box.key_taper, box.key_clearance, box.key_sides)
    reach = template.socket_radius + box.key_wall
    candidates = _key_candidates(low, high, reach)
    slab = (obstacle_points[:, 2] > -EMBED - box.key_wall) & (obstacle_points[:, 2] < box.key_height + box.key_clearance + box.key_wall)
    if slab.any():
        gaps, _ = cKDTree(obstacle_points[slab, :2]).query(candidates)
        candidates = candidates[gaps >= reach]
    chosen: list[RegistrationKey] = []
    centre = 0.5 * (low[:2] + high[:2])
    spread = np.linalg.norm(candidates - centre, axis=1)
    while len(chosen) < box.keys and len(candidates) and np.isfinite(spread.max()):
        best = int(np.argmax(spread))
        key = replace(template, centre=candidates[best])
        if _gap(union([key_socket(key, frame), key_bump(key, frame)]), obstacles, box.key_wall) >= box.key_wall:
            chosen.append(key)
            spread = np.minimum(spread, np.linalg.norm(candidates - key.centre, axis=1))
            spread[spread < 2 * template.socket_radius + box.key_wall] = -np.inf
        else:
            spread[best] = -np.inf
    if len(chosen) < box.keys:
        raise ParameterError("keys", box.keys, f"only {len(chosen)} keys of radius {box.key_radius} mm fit in the "
                             f"{box.wall} mm wall; use a thicker wall, smaller keys or fewer keys")
    return chosen


def _minimum_wall(cast_local: np.ndarray, offsets: np.ndarray, cavities: list, low, high, cutters: list, search: float) -> dict:
    """Thinnest wall (mm) from the cavities to the block faces, the key sockets and
    slits, and each other (exact distance queries, capped at ``search``: a
    distance query costs in proportion to the surface within reach, and walls
    beyond the block's wall don't set the minimum).

    ``cast_local`` (n, 3) mm holds the cast's vertices in frame coordinates;
    the block faces are planes, so the vertices are where the cavity comes
    closest to them.
    """
    shifted = cast_local[None, :, :2] + offsets[:, None, :]
    across_up = min((shifted - low[:2]).min(), (high[:2] - shifted).min())
    walls = {"to_block_faces": float(min(across_up, (cast_local[:, 2] - low[2]).min(), (high[2] - cast_local[:, 2]).min()))}
    if cutters:
        walls["to_keys_and_slits"] = min(_gap(cavity, cutters, search) for cavity in cavities)
    if len(cavities) > 1:
        walls["between_cavities"] = min(_gap(cavity, list(cavities[index + 1:]), search) for index, cavity in enumerate(cavities[:-1]))
    return walls


def _snapped_to_plane(local: np.ndarray) -> np.ndarray:
    """Frame coordinates (n, 3) mm with heights within rounding of the plane set to 0:
    :data:`IN_PLANE`, or :data:`kernel.casting.analysis.castability.PLANE_SNAP_RATIO` of the largest
    coordinate if more.

    Rounding in the change of frame leaves a face lying in the plane a few
    ulps off it, and a cast read from a file (or deformed onto the plane) a
    parting line up to single precision off it; the booleans then see a
    sliver instead of a face or an edge in the plane, and the sliver's
    corners merge when the half is written in single precision.
    """
    snapped = local.copy()
    near = max(IN_PLANE, PLANE_SNAP_RATIO * float(np.abs(local).max(initial=0.0)))
    snapped[np.abs(snapped[:, 2]) <= near, 2] = 0.0
    return snapped


def _faces_in_plane(local: np.ndarray, faces: np.ndarray) -> tuple[bool, bool]:
    """Whether some face of the cast lies in the plane facing -n (where it
    coincides with half 1's face, with the same orientation), and whether some
    lies in it facing +n (half 2's face there); see :func:`_mold_half`.

    Parameters
    ----------
    local : (n, 3) float, mm, frame coordinates (the plane is z = 0)
    faces : (m, 3) int, outward
    """
    corners = local[faces]
    lying = np.all(corners[:, :, 2] == 0.0, axis=1)
    if not lying.any():
        return False, False
    facing = np.cross(corners[lying, 1] - corners[lying, 0], corners[lying, 2] - corners[lying, 0])[:, 2]
    return bool((facing < 0).any()), bool((facing > 0).any())


def _through_the_plane(cavity: manifold3d.Manifold, side: int) -> manifold3d.Manifold:
    """``cavity`` (frame coordinates) with each of its faces that lies in the plane
    facing away from the half on ``side`` extruded :data:`EMBED` further that way (a
    prism per triangle): cut from the half's side of the block, it then crosses the
    block's face in the plane instead of lying in it."""
    vertices, faces = to_arrays(cavity)
    corners = vertices[faces]
    lying = np.all(corners[:, :, 2] == 0.0, axis=1)
    away = side * np.cross(corners[:, 1] - corners[:, 0], corners[:, 2] - corners[:, 0])[:, 2] < 0
    shift = np.array([0.0, 0.0, -side * EMBED])
    prisms = [manifold3d.Manifold.hull_points(np.vstack([triangle, triangle + shift])) for triangle in corners[lying & away]]
    return union([cavity, *prisms])


def _mold_half(low, high, side: int, joined: list, cuts: list, cavities: list, flat: bool, what: str) -> manifold3d.Manifold:
    """One half of the mold in frame coordinates (the plane is z = 0).

    Its side of the block (``side`` +1: above the plane) with the ``joined``
    solids (key bumps) added and the ``cuts`` (sockets, channel cutters,
    slits) cut, both small, and then the cavities cut: one boolean per half
    meets the cavities' many triangles. The cuts cross the plane
    (:func:`kernel.casting.mold.features.channel_cutters`; sockets and bumps reach
    :data:`EMBED` below it), so only the cast's own faces can lie in it.

    ``flat``: some cast face lies in the plane facing away from this half
    (its outward normal is ``-side`` n), so it coincides with the half's face
    there with the same orientation: manifold3d would leave pinched vertices
    along its rim, or (trimmed at the plane afterwards) a sheet of no
    thickness across it. Those faces are extruded past the plane first
    (:func:`_through_the_plane`), so the cavity's cut goes through the face.
    """
    part = _block_solid(AXES, np.append(low[:2], 0.0), high) if side > 0 else _block_solid(AXES, low, np.append(high[:2], 0.0))
    if flat:
        cavities = [_through_the_plane(cavity, side) for cavity in cavities]
    featured = manifold3d.Manifold.batch_boolean([union([part, *joined]), *cuts], manifold3d.OpType.Subtract)
    half = manifold3d.Manifold.batch_boolean([featured, *cavities], manifold3d.OpType.Subtract)
    return _one_piece(half, what)


def _one_piece(half: manifold3d.Manifold, what: str) -> manifold3d.Manifold:
    """The one solid piece of a half, without the zero-volume slivers booleans can
    leave where the cast touches the cut plane."""
    pieces = solid_pieces(checked(half, what), TOLERANCES.interference_volume)
    if len(pieces) != 1:
        raise GeometryError(f"{what} came out in {len(pieces)} pieces: the cavity cuts through the block; use a thicker wall")
    return pieces[0]


def _body_solids(cavities: list[manifold3d.Manifold]) -> dict[str, manifold3d.Manifold]:
    """Each body of each cavity (its connected pieces, largest first, as
    :func:`kernel.casting.mold.cavity_access.cast_bodies` counts them), by name
    (:func:`kernel.casting.mold.features.body_name`)."""
    pieces = [sorted(cavity.decompose(), key=lambda solid: -solid.volume()) for cavity in cavities]
    return {body_name(cavity, body, len(cavities), len(bodies)): solid
            for cavity, bodies in enumerate(pieces) for body, solid in enumerate(bodies)}


def build_mold(state: CastState, box: MoldBox | None = None, up=None, spout_at=None, progress: Progress | None = None) -> Mold:
    """Build the two-piece mold of a castable state.

    Parameters
    ----------
    state : CastState
        Closed outward cast (mm), cut plane and removal directions; its
        tolerance is ignored (demolding needs N.d >= 0).
    box : MoldBox, optional
        Parameters; default :class:`MoldBox`.
    up : (3,) float, optional
        Pour direction (projected on the plane); default
        :func:`kernel.casting.mold.frame.default_up`.
    spout_at : (3,) float, optional
        Point (mm) near which the spout leaves the parting line; default its
        highest point along ``up``.
    progress : callable, optional
        ``progress(done, total, message)``.

    Raises
    ------
    NotCastableError
        Some face violates the removability condition on its side.
    ParameterError
        A removal direction leans too far from the normal, or the features
        don't fit (the message says which and how to fix it).
    GeometryError
        The cast is hollow or a body of it misses the plane (checked first),
        a boolean failed, a half came out in several pieces, or a cavity is
        sealed (:func:`kernel.casting.mold.cavity_access.check_reachable`).
    """
    box = box or MoldBox()
    state = state.with_(tolerance=0.0)
    _cast_bodies(state)
    check_castable(state)
    _check_directions(state, box)
    mold = build_mold_unchecked(state, box, up, spout_at, progress)
    check_reachable(mold.access)
    return mold


def build_mold_unchecked(state: CastState, box: MoldBox, up=None, spout_at=None, progress: Progress | None = None) -> Mold:
    """:func:`build_mold` without the castability and direction checks.

    The same geometry for any state, castable or not: for benchmarks on
    meshes that are not castable as they are (Spot) and for callers that
    checked the state themselves. A mold built from a state that is not
    castable does not open. The part's size and the cavities' face count are
    checked against :mod:`kernel.core.limits` first (``ParameterError``). The
    mold's state is the cast as it is molded: scaled for shrinkage, then
    offset by ``box.cavity_offset``.
    """
    check_part_size(state.vertices)
    check_mold_faces(len(state.faces), box.columns * box.rows)
    steps = 6
    report = progress or (lambda done, total, message: None)
    report(0, steps, "layout")
    frame = mold_frame(state.vertices, state.plane_normal, state.plane_offset, up)
    state = _offset_state(_scaled_state(state, frame, box.shrinkage), frame, box.cavity_offset)
    bodies = _cast_bodies(state)
    local = _snapped_to_plane(frame.to_local(state.vertices))
    offsets = _cavity_offsets(local, box)
    extents = np.array([local.min(axis=0), local.max(axis=0)])
    low = np.append(extents[0, :2] + offsets.min(axis=0), extents[0, 2]) - box.wall
    high = np.append(extents[1, :2] + offsets.max(axis=0), extents[1, 2]) + box.wall

    report(1, steps, "cavities and channels")
    # The booleans run in frame coordinates, where the block's faces and the cut
    # plane are axis-aligned: manifold3d's bounding-box tests then reject most
    # triangle pairs (a tilted block's faces have boxes spanning the cast, which
    # doubles the cost of every boolean). The results are moved to the world last.
    direction_1, direction_2 = frame.rotation @ state.direction_1, frame.rotation @ state.direction_2
    cast = to_manifold(local, state.faces, "cast")
    cavities = [translated(cast, np.append(offset, 0.0)) for offset in offsets]
    outlines = [parting_segments(state.vertices, state.faces[body], frame) for body in bodies]
    spout_local = None if spout_at is None else frame.to_local(np.asarray(spout_at, dtype=np.float64)[None])[0, :2]
    channels = pour_channels(outlines, offsets, box, high[1], spout_local)
    vents, vent_notes = placed_vents(outlines, offsets, box, high[1], list(channels), frame) if box.vents else ([], [])
    channels += vents
    cutters = []
    for channel in channels:
        frustum = channel_frustum(channel, AXES, 2 * math.ceil(box.channel_sides / 2))
        cutters.append(channel_cutters(frustum, AXES, direction_1, direction_2, max(channel.start_radius, channel.end_radius)))
    drafted = [solid for pair in cutters for solid in drafted_channel(pair, AXES)]

    report(2, steps, "slits and keys")
    slits = _slits(box, low, high)
    slit_solids = [slit.solid(AXES) for slit in slits]
    points = [local[None] + np.append(offset, 0.0) for offset in offsets]
    points += [to_arrays(solid)[0][None] for solid in drafted + slit_solids]
    keys = _keys(box, AXES, low, high, cavities + drafted + slit_solids, np.concatenate(points, axis=1)[0])
    sockets = [key_socket(key, AXES) for key in keys]
    bumps = [key_bump(key, AXES) for key in keys]

    report(3, steps, "halves")
    flat_1, flat_2 = _faces_in_plane(local, state.faces)
    half_1 = _mold_half(low, high, 1, [], [*sockets, *(pair[0] for pair in cutters), *slit_solids], cavities, flat_1, "mold half 1")
    half_2 = _mold_half(low, high, -1, bumps, [*(pair[1] for pair in cutters), *slit_solids], cavities, flat_2, "mold half 2")

    report(4, steps, "measuring walls")
    walls = _minimum_wall(local, offsets, cavities, low, high, sockets + slit_solids, box.wall)
    report(steps, steps, "done")
    world = _frame_matrix(frame)
    half_1, half_2 = (checked(half.transform(world), what) for half, what in ((half_1, "mold half 1"), (half_2, "mold half 2")))
    cavities, drafted = ([solid.transform(world) for solid in solids] for solids in (cavities, drafted))
    return Mold(state, frame, box, low, high, half_1, half_2, tuple(cavities), tuple(drafted), tuple(channels), tuple(slits),
                tuple(keys), offsets, walls, tuple(vent_notes))
