"""The solids of a mold's features: channels, wedge slits and registration keys.

Seed ``000_4a6205648933b786`` §7 (its Fig. 14) adds these by hand; here each
is a manifold3d solid placed in the mold's frame
(:class:`kernel.casting.mold.frame.MoldFrame`), with its volume in closed form
so the mold's volume bookkeeping can be checked. A *channel* (spout, runner,
vent) is a frustum whose axis lies in the cut plane, and each half's part of
it is *drafted along that half's removal direction* (swept along -d down to
the plane), so the material set in it comes out with the cast (see
:mod:`kernel.casting.mold.box`). Every body gets a pour channel
(:func:`pour_channels`), vents go to the other local maxima of its parting
line (:func:`vents`). A *wedge slit* is a notch at the plane on a side face to
pry the halves apart; a *registration key*
(:class:`kernel.casting.mold.keys.RegistrationKey`) is a bump on half 2 in a
socket of half 1 (:func:`key_bump`, :func:`key_socket`).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import manifold3d
import numpy as np

from kernel.casting.mold.frame import MoldFrame, first_crossing_above, highest_in_strip, highest_point, local_maxima, nearest_point
from kernel.casting.mold.keys import EMBED, RegistrationKey
from kernel.casting.mold.settings import MoldBox
from kernel.core.errors import GeometryError
from kernel.core.parameters import ParameterError
from kernel.core.tolerances import TOLERANCES
from kernel.mesh.manifold import placed

CHANNEL_GAP_MM = 2.0
"""mm: a vent starts at least this far (rim to rim, plus the spout's funnel) from
another channel's start, so the two don't merge into one opening."""


@dataclass(frozen=True)
class Channel:
    """A channel along ``up`` in the plane.

    Attributes
    ----------
    kind : str
        ``"spout"``, ``"runner"`` (between two cavities) or ``"vent"``.
    start, end : (2,) float, mm
        (across, up) of the axis' ends on the plane: ``start`` on the
        parting line, ``end`` outside the block or inside the next cavity.
    start_radius, end_radius : float, mm
    """

    kind: str
    start: np.ndarray
    end: np.ndarray
    start_radius: float
    end_radius: float


def channel_frustum(channel: Channel, frame: MoldFrame, segments: int) -> manifold3d.Manifold:
    """The channel's frustum (world coordinates), mirror-symmetric about the plane.

    With an even number of ``segments``, turned by half a segment from the
    normal, no edge along the channel lies in the plane: the plane crosses
    faces, never runs along an edge, so the halves' meshes have no
    coincident vertices there (which STL readers would merge into
    non-manifold edges).
    """
    start, end = frame.to_world(np.array([channel.start, channel.end]))
    length = float(np.linalg.norm(end - start))
    frustum = manifold3d.Manifold.cylinder(length, channel.start_radius, channel.end_radius, segments)
    half_segment = math.pi / segments
    first_vertex = math.cos(half_segment) * frame.normal + math.sin(half_segment) * frame.across
    return placed(frustum, start, frame.up, first_vertex)


def channel_cutters(solid: manifold3d.Manifold, frame: MoldFrame, direction_1: np.ndarray, direction_2: np.ndarray, reach: float) -> tuple[manifold3d.Manifold, manifold3d.Manifold]:
    """What a channel cuts from half 1 and from half 2 (in the coordinates ``frame`` lives in).

    Each cutter reaches past the plane into the other half's side, so that it
    crosses the plane instead of having a face in it (such a face would
    coincide with a half's face there, or with a cast's flat back, and leave
    pinched vertices after the booleans); only its part on its own half's
    side is cut. When the removal directions are the plane normal and its
    opposite (to 1e-12), both cutters are the channel itself, which then
    comes off both halves as it is; otherwise each is the channel drafted
    along its half's direction (:func:`drafted_sweep`).
    """
    normal = frame.normal
    if 1.0 - float(direction_1 @ normal) <= 1e-12 and 1.0 + float(direction_2 @ normal) <= 1e-12:
        return solid, solid
    return drafted_sweep(solid, frame, 1, direction_1, reach), drafted_sweep(solid, frame, -1, direction_2, reach)


def drafted_channel(cutters: tuple[manifold3d.Manifold, manifold3d.Manifold], frame: MoldFrame) -> list[manifold3d.Manifold]:
    """The void a channel leaves in the closed mold: each of its :func:`channel_cutters`
    on its own half's side (the channel itself when both cutters are it)."""
    cutter_1, cutter_2 = cutters
    if cutter_1 is cutter_2:
        return [cutter_1]
    offset = float(frame.normal @ frame.origin)
    return [cutter_1.trim_by_plane(tuple(frame.normal), offset), cutter_2.trim_by_plane(tuple(-frame.normal), -offset)]


def drafted_sweep(solid: manifold3d.Manifold, frame: MoldFrame, side: int, direction: np.ndarray, reach: float) -> manifold3d.Manifold:
    """A convex ``solid`` swept along ``-direction`` until it lies past the plane on the
    side opposite ``side`` (+1: the normal's side).

    Its part on ``side`` is what that half must lose for the channel's
    content to slide out along ``direction``: every point of the solid,
    with everything behind it along ``-direction`` down to the plane.

    Parameters
    ----------
    solid : manifold3d.Manifold
        Convex, within ``reach`` mm of the plane.
    side : int
        +1 for half 1 (removal direction d1), -1 for half 2.
    direction : (3,) float
        That half's removal direction; ``side * direction . normal > 0``.
    """
    lift = side * float(direction @ frame.normal)
    sweep = -np.asarray(direction) * (reach + EMBED) / lift
    return manifold3d.Manifold.batch_hull([solid, solid.translate(tuple(sweep))])


@dataclass(frozen=True)
class WedgeSlit:
    """A notch on the block's side face ``face_side`` (+1: +across, -1: -across).

    Attributes
    ----------
    face_side : int
    face_across : float, mm
        The face's across coordinate.
    centre_up : float, mm
        Up coordinate of the slit's middle.
    width, depth, length : float, mm
        Opening across the plane (half in each half), depth into the block,
        length along ``up``.
    """

    face_side: int
    face_across: float
    centre_up: float
    width: float
    depth: float
    length: float

    @property
    def volume_in_block(self) -> float:
        """mm^3 removed from the block: a triangular prism."""
        return 0.5 * self.width * self.depth * self.length

    def centre(self, frame: MoldFrame) -> np.ndarray:
        """World point (3,) mm at the middle of the opening on the face."""
        return frame.to_world(np.array([[self.face_across, self.centre_up]]))[0]

    def solid(self, frame: MoldFrame) -> manifold3d.Manifold:
        """The notch (world coordinates), reaching :data:`EMBED` outside the face."""
        apex = self.face_across - self.face_side * self.depth
        outside = self.face_across + self.face_side * EMBED
        half_width = 0.5 * self.width * (self.depth + EMBED) / self.depth
        section = [(apex, 0.0), (outside, half_width), (outside, -half_width)]
        ups = (self.centre_up - 0.5 * self.length, self.centre_up + 0.5 * self.length)
        local = np.array([(across, up, height) for across, height in section for up in ups])
        return manifold3d.Manifold.hull_points(frame.to_world(local))


def _key_frustum(key: RegistrationKey, frame: MoldFrame, base_apothem: float, height: float) -> manifold3d.Manifold:
    """A frustum of ``key``'s polygon standing on the plane at its centre (world
    coordinates), ``height`` mm above it and :data:`EMBED` below."""
    ring = math.cos(math.pi / key.sides)
    bottom = (base_apothem + EMBED * key.slope) / ring
    top = (base_apothem - height * key.slope) / ring
    frustum = manifold3d.Manifold.cylinder(height + EMBED, bottom, top, key.sides)
    origin = frame.to_world(np.array([key.centre]))[0] - EMBED * frame.normal
    return placed(frustum, origin, frame.normal, frame.across)


def key_bump(key: RegistrationKey, frame: MoldFrame) -> manifold3d.Manifold:
    """The key's bump (world coordinates), sunk :data:`EMBED` into half 2."""
    return _key_frustum(key, frame, key.base_apothem, key.height)


def key_socket(key: RegistrationKey, frame: MoldFrame) -> manifold3d.Manifold:
    """The key's socket (world coordinates), reaching :data:`EMBED` below the plane."""
    return _key_frustum(key, frame, key.socket_base_apothem, key.height + key.clearance)


# --- where the channels go: a way in for every body, vents at the trapped air


def body_name(cavity: int, body: int, cavities: int, bodies: int) -> str:
    """``"body 2"`` or ``"cavity 3, body 1"`` (counted from 1)."""
    return f"cavity {cavity + 1}, body {body + 1}" if cavities > 1 else f"body {body + 1}"


def _way_up_clear(outlines: np.ndarray, point: np.ndarray, reach: float) -> bool:
    """Whether no parting line of ``outlines`` (k, 2, 2) mm rises above ``point`` (2,) mm within ``reach`` mm across of it."""
    return highest_in_strip(outlines, point[0] - reach, point[0] + reach) <= point[1] + TOLERANCES.distance


def vent_spacing(box: MoldBox) -> float:
    """mm: the least distance between a vent's start and another channel's start (and the radius of a local maximum)."""
    return box.spout_outer_radius + box.vent_radius + CHANNEL_GAP_MM


def _pour_point(outline: np.ndarray, everything: np.ndarray, box: MoldBox) -> tuple[np.ndarray, bool]:
    """Where a body's pour channel starts, (2,) mm, and whether a spout from there
    leaves the block at least ``cavity_wall`` from the cast: the highest local
    maximum of its parting line that does, or else its highest point."""
    for point in local_maxima(outline, vent_spacing(box)):
        if _way_up_clear(everything, point, box.spout_outer_radius + box.cavity_wall):
            return point, True
    return highest_point(outline), False


def pour_channels(outlines: list[np.ndarray], offsets: np.ndarray, box: MoldBox, top: float, spout_at) -> list[Channel]:
    """One pour channel per body of every cavity (cavity by cavity, body by body): a
    spout to the top face, or a runner up into the body above when its way up is
    blocked (the cavities of a column are joined so).

    Parameters
    ----------
    outlines : list of (k, 2, 2) float, mm
        Each body's parting line (:func:`kernel.casting.mold.frame.parting_segments`).
    offsets : (c, 2) float, mm
        (across, up) offset of each cavity.
    box : MoldBox
    top : float, mm
        Up coordinate of the block's top face.
    spout_at : (2,) float, mm, or None
        Near where the nearest body's channel starts.

    Raises
    ------
    ParameterError
        The channel up from ``spout_at`` would run through the cast.
    GeometryError
        A body has no way in (no clear way up, no body above to join).
    """
    everything = np.concatenate([outline + offset for offset in offsets for outline in outlines])
    chosen = None
    if spout_at is not None:
        chosen = int(np.argmin([np.linalg.norm(nearest_point(outline, spout_at) - spout_at) for outline in outlines]))
        chosen_start = nearest_point(outlines[chosen], spout_at)
        if first_crossing_above(np.concatenate(outlines), chosen_start) is not None:
            raise ParameterError("spout point", np.round(spout_at, 4).tolist(),
                                 "the channel up from the nearest parting-line point would run through the cast; pick a point on its top")
    channels = []
    for cavity, offset in enumerate(offsets):
        for body, outline in enumerate(outlines):
            if body == chosen:
                start = chosen_start + offset
                clear = first_crossing_above(everything, start) is None
            else:
                start, clear = _pour_point(outline + offset, everything, box)
            begin = start - (0.0, box.spout_radius)
            if clear:
                channels.append(Channel("spout", begin, np.array([begin[0], top + EMBED]), box.spout_radius, box.spout_outer_radius))
                continue
            meets = first_crossing_above(everything, start)
            if meets is None:
                raise GeometryError(
                    f"{body_name(cavity, body, len(offsets), len(outlines))} has no way in: a spout up from any local maximum "
                    f"of its parting line would pass within cavity_wall = {box.cavity_wall:g} mm of the cast, and no body lies "
                    "above its highest point to join it by a runner; move the bodies apart, pick the spout point, or mold them separately")
            channels.append(Channel("runner", begin, np.array([begin[0], meets + box.spout_radius]), box.spout_radius, box.spout_radius))
    return channels


def _vent_note(name: str, placed: int, maxima: int, kind: str, box: MoldBox, reasons: list[str]) -> str:
    """Why ``name`` got ``placed`` of ``box.vents`` vents, with ``maxima`` local maxima besides its ``kind``'s start."""
    if maxima == 0:
        why = [f"its parting line has no local maximum but the {kind}'s start, where air leaves"]
    else:
        why = [f"it has {maxima} other local maxim{'um' if maxima == 1 else 'a'}", *reasons]
    return f"{name}: {placed} of {box.vents} vents: " + "; ".join(why)


def vents(outlines: list[np.ndarray], offsets: np.ndarray, box: MoldBox, top: float, taken: list[Channel],
          frame: MoldFrame) -> tuple[list[Channel], list[str]]:
    """Up to ``box.vents`` vents per body of every cavity, at the local maxima of its parting
    line other than its pour channel's start, each far enough from the other channels and
    with its way up at least ``cavity_wall`` from the cast; and a note for every body that
    got fewer (:func:`_vent_note`). ``outlines``, ``offsets`` and ``top`` as for
    :func:`pour_channels`; ``taken`` holds one pour channel per body as it lays them out;
    positions in the notes are world mm (``frame``)."""
    everything = np.concatenate([outline + offset for offset in offsets for outline in outlines])
    spacing = vent_spacing(box)
    placed_vents: list[Channel] = []
    notes: list[str] = []
    for cavity, offset in enumerate(offsets):
        for body, outline in enumerate(outlines):
            own = taken[cavity * len(outlines) + body]
            own_start = own.start + (0.0, own.start_radius)
            maxima = [point for point in local_maxima(outline + offset, spacing) if np.linalg.norm(point - own_start) > spacing]
            count, reasons = 0, []
            for point in maxima:
                if count == box.vents:
                    break
                where = "(" + ", ".join(f"{value:.1f}" for value in frame.to_world(point[None])[0]) + ") mm"
                near = [channel for channel in taken + placed_vents
                        if abs(point[0] - channel.start[0]) < spacing and point[1] <= channel.start[1] + channel.start_radius + spacing]
                if near:
                    across = abs(float(point[0] - near[0].start[0]))
                    reasons.append(f"the local maximum at {where} lies under or beside a {near[0].kind} ({across:.3g} mm "
                                   f"across from its axis, closer than {spacing:.3g} mm)")
                elif not _way_up_clear(everything, point, box.vent_radius + box.cavity_wall):
                    reasons.append(f"a vent up from the local maximum at {where} would pass within cavity_wall = {box.cavity_wall:g} mm of the cast")
                else:
                    begin = point - (0.0, box.vent_radius)
                    placed_vents.append(Channel("vent", begin, np.array([begin[0], top + EMBED]), box.vent_radius, box.vent_radius))
                    count += 1
            if count < box.vents:
                notes.append(_vent_note(body_name(cavity, body, len(offsets), len(outlines)), count, len(maxima), own.kind, box, reasons))
    return placed_vents, notes
