"""The solids of a mold's features: channels, wedge slits and registration keys.

Seed ``000_4a6205648933b786`` §7 (its Fig. 14) adds these by hand; here
each is a manifold3d solid placed in the mold's frame
(:class:`kernel.parting_line.MoldFrame`), with its volume in closed form so
the mold's volume bookkeeping can be checked.

- A *channel* (pour spout, runner or vent) is a frustum whose axis lies in
  the cut plane, so each half carries half of it. The material that sets in
  it comes out with the cast, so each half's part is *drafted along that
  half's removal direction*: the half-channel is swept along -d down to the
  plane (the hull of the frustum and its translate, cut at the plane). Every
  line parallel to d then meets the half-channel in one interval that starts
  at the plane, the property that makes the cast removable (see
  :mod:`kernel.mold_box`). For d along the plane normal the sweep changes
  nothing.
- A *wedge slit* is a notch of triangular section on an outer side face,
  centred on the plane: a screwdriver in it pries the halves apart.
- A *registration key* is a regular-polygon frustum standing on the plane
  (a bump on half 2) in a socket of half 1 whose faces are the bump's faces
  moved out by the key clearance. Its slant faces release along any
  direction within the taper angle of the plane normal.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import manifold3d
import numpy as np

from kernel.manifold_mesh import placed
from kernel.parting_line import MoldFrame

EMBED = 1.0
"""mm: features reach this far past the surfaces they cut, so booleans never
meet coplanar faces (a spout pokes out of the top face, a bump sinks into
its half)."""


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


def frustum_volume(sides: int, base_apothem: float, top_apothem: float, height: float) -> float:
    """mm^3 of a regular ``sides``-gon frustum with these apothems (mm) and height (mm)."""
    return sides * math.tan(math.pi / sides) * height * (base_apothem**2 + base_apothem * top_apothem + top_apothem**2) / 3.0


@dataclass(frozen=True)
class RegistrationKey:
    """A frustum bump on half 2 at ``centre`` (on the plane) and its socket in half 1.

    Attributes
    ----------
    centre : (2,) float, mm
        (across, up) on the plane.
    radius : float, mm
        Circumradius of the bump's base polygon.
    height : float, mm
        Bump height above the plane.
    taper : float, degrees
        Angle of the slant faces to the plane normal.
    clearance : float, mm
        Distance between every bump face and its socket face.
    sides : int
        Sides of the polygon.
    """

    centre: np.ndarray
    radius: float
    height: float
    taper: float
    clearance: float
    sides: int

    @property
    def base_apothem(self) -> float:
        return self.radius * math.cos(math.pi / self.sides)

    @property
    def slope(self) -> float:
        """Apothem lost per mm of height."""
        return math.tan(math.radians(self.taper))

    @property
    def socket_base_apothem(self) -> float:
        """The bump's slant faces moved out by the clearance: + clearance / cos(taper)."""
        return self.base_apothem + self.clearance / math.cos(math.radians(self.taper))

    @property
    def socket_radius(self) -> float:
        """Circumradius (mm) of the socket's opening on the plane."""
        return self.socket_base_apothem / math.cos(math.pi / self.sides)

    @property
    def bump_volume(self) -> float:
        """mm^3 of the bump above the plane."""
        return frustum_volume(self.sides, self.base_apothem, self.base_apothem - self.height * self.slope, self.height)

    @property
    def socket_volume(self) -> float:
        """mm^3 of the socket (above the plane)."""
        height = self.height + self.clearance
        return frustum_volume(self.sides, self.socket_base_apothem, self.socket_base_apothem - height * self.slope, height)

    def _frustum(self, frame: MoldFrame, base_apothem: float, height: float) -> manifold3d.Manifold:
        ring = math.cos(math.pi / self.sides)
        bottom = (base_apothem + EMBED * self.slope) / ring
        top = (base_apothem - height * self.slope) / ring
        frustum = manifold3d.Manifold.cylinder(height + EMBED, bottom, top, self.sides)
        origin = frame.to_world(np.array([self.centre]))[0] - EMBED * frame.normal
        return placed(frustum, origin, frame.normal, frame.across)

    def bump(self, frame: MoldFrame) -> manifold3d.Manifold:
        """The bump (world coordinates), sunk :data:`EMBED` into half 2."""
        return self._frustum(frame, self.base_apothem, self.height)

    def socket(self, frame: MoldFrame) -> manifold3d.Manifold:
        """The socket (world coordinates), reaching :data:`EMBED` below the plane."""
        return self._frustum(frame, self.socket_base_apothem, self.height + self.clearance)
