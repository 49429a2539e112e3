"""The joints' parameters: hinge, ball-and-socket and slider as validated dataclasses.

Thesis ``003_f7a2dd4ed5d9d5f1`` ch. 2, the tables of §2.10.1: Table 2.2
(hinge), Table 2.3 (ball-and-socket), Table 2.4 (slider). Each joint is a
frozen dataclass with the table's direct parameters as fields, the indirect
ones as properties computed by the table formulas, and the user-specified
ones (clearance ``c``, motion limits); ``__post_init__`` checks every rule.
Lengths in mm, angles in degrees.

This module imports only the standard library and :mod:`kernel.core`, so the
command line builds its parser from these classes at once; ``build()``
imports the B-rep construction (:mod:`kernel.print_in_place.solids`, build123d)
when it is called.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import TYPE_CHECKING

from kernel.core.limits import check_length
from kernel.core.parameters import (
    UNIT_ANGLE,
    UNIT_LENGTH,
    check_number,
    parameter,
    require,
)
from kernel.core.tolerances import TOLERANCES

if TYPE_CHECKING:
    from kernel.print_in_place.solids import JointResult

MAXIMUM_KNUCKLES = 50
"""Knuckles of one hinge, n = ceil(L / 2r). Every knuckle is a solid in the
fuses and cuts of both bodies, whose cost grows faster than n: 4 knuckles build
in 0.4 s, 50 in about 7 s (16 s with rotation limits), and ``--length 100000``
(10,000 knuckles) never ended. A longer hinge is several hinges."""


def _validated(part, lengths: tuple[str, ...], optional_lengths: tuple[str, ...] = (), numbers: tuple[str, ...] = ()) -> None:
    """Check a joint's fields and store them as floats (NumPy scalars become floats).

    ``lengths`` must be finite, > 0 and at most :data:`kernel.core.limits.MAXIMUM_PART_SIZE_MM`;
    ``optional_lengths`` too unless None; ``numbers`` finite (None allowed).
    """
    for name in lengths + optional_lengths:
        value = getattr(part, name)
        if value is not None or name in lengths:
            object.__setattr__(part, name, check_length(name, value))
    for name in numbers:
        value = getattr(part, name)
        if value is not None:
            object.__setattr__(part, name, check_number(name, value))


@dataclass(frozen=True)
class Hinge:
    """Barrel hinge of Table 2.2: knuckles alternating between A and B on a pin.

    Part A holds the even knuckles, the pin (fused to them) and the leaf on
    the -x side; part B holds the odd knuckles, bored to ``bore_radius``, and
    the leaf on the +x side. The hinge axis is z, the barrel spans
    ``z = -L/2 .. L/2``, and both leaves lie in the plane y = 0 at rest.

    Rotation limits (Fig. 2.22) are interlocking notches: at every knuckle
    interface a tab of A (a sector of the knuckle, ``rotation_limit_length``
    long) reaches into a sector pocket of B's knuckle; the pocket's edges stop
    the tab at ``min_angle`` and ``max_angle``. Without limits only the leaves
    stop the motion, at ``±leaf_limit_angle``.
    """

    radius: float = parameter(5.0, UNIT_LENGTH, "r", "barrel external radius")
    length: float = parameter(40.0, UNIT_LENGTH, "L", "hinge total length")
    clearance: float = parameter(0.3, UNIT_LENGTH, "c", "gap between the two bodies, set by the printer")
    min_angle: float | None = parameter(None, UNIT_ANGLE, "theta_0", "minimum rotation angle; unset: the leaves limit it")
    max_angle: float | None = parameter(None, UNIT_ANGLE, "theta_1", "maximum rotation angle; unset: the leaves limit it")
    notch_length: float | None = parameter(None, UNIT_LENGTH, "l_k", "length of the rotation-limit notches; unset: 0.1 L_k")
    leaf_width: float = parameter(15.0, UNIT_LENGTH, "w", "distance from the hinge axis to the outer edge of each leaf")
    leaf_thickness: float = parameter(3.0, UNIT_LENGTH, "t", "thickness of the leaf plates")

    def __post_init__(self) -> None:
        _validated(self, ("radius", "length", "clearance", "leaf_width", "leaf_thickness"), ("notch_length",),
                   ("min_angle", "max_angle"))
        self._check_barrel()
        self._check_leaves()
        if self.is_limited:
            self._check_limits()

    def _check_barrel(self) -> None:
        require(
            self.bore_radius < self.radius,
            "radius",
            self.radius,
            f"too small for pin plus clearance: bore r_B = 0.2 r + c = {self.bore_radius:.4g} mm must be < r",
        )
        wall = self.radius - self.bore_radius
        require(
            wall >= self.clearance,
            "radius",
            self.radius,
            f"pin wall too thin: knuckle wall r - r_B = {wall:.4g} mm is thinner than the clearance "
            f"c = {self.clearance:.4g} mm; increase radius or decrease clearance",
        )
        require(
            self.length > 2 * self.radius,
            "length",
            self.length,
            f"too short for one knuckle per body: L must exceed 2 r = {2 * self.radius:.4g} mm "
            "so that n = ceil(L / 2r) >= 2",
        )
        require(
            self.knuckle_count <= MAXIMUM_KNUCKLES,
            "length",
            self.length,
            f"gives n = ceil(L / 2r) = {self.knuckle_count:,} knuckles, more than the {MAXIMUM_KNUCKLES} one hinge "
            f"builds (kernel.print_in_place.parameters.MAXIMUM_KNUCKLES); use a length <= {2 * self.radius * MAXIMUM_KNUCKLES:.4g} mm "
            "for this radius, a larger radius, or several hinges",
        )

    def _check_leaves(self) -> None:
        require(
            self.leaf_thickness < 2 * self.radius,
            "leaf_thickness",
            self.leaf_thickness,
            f"must be < the barrel diameter 2 r = {2 * self.radius:.4g} mm",
        )
        require(
            self.leaf_width > self.radius + 2 * self.clearance,
            "leaf_width",
            self.leaf_width,
            f"must exceed r + 2c = {self.radius + 2 * self.clearance:.4g} mm to reach past the other body's knuckles",
        )

    def _check_limits(self) -> None:
        lower, upper = self.angle_range
        leaf = self.leaf_limit_angle
        require(upper > lower, "max_angle", upper, f"must be > min_angle = {lower:.4g} deg")
        require(lower >= -leaf, "min_angle", lower, f"must be >= -{leaf:.4g} deg, where the leaves collide")
        require(upper <= leaf, "max_angle", upper, f"must be <= {leaf:.4g} deg, where the leaves collide")
        margin = self.rest_margin_angle
        require(lower <= -margin, "min_angle", lower, f"must be <= -{margin:.4g} deg so the printed pose keeps clearance c")
        require(upper >= margin, "max_angle", upper, f"must be >= {margin:.4g} deg so the printed pose keeps clearance c")
        depth = self.rotation_limit_length + self.clearance
        require(
            2 * depth < self.knuckle_length,
            "notch_length",
            self.rotation_limit_length,
            f"notches l_k + c = {depth:.4g} mm at both ends must fit in a knuckle of L_k = {self.knuckle_length:.4g} mm",
        )

    @property
    def pin_length(self) -> float:
        """L_P = L + 2c, mm (Table 2.2). The pin protrudes c past both barrel ends."""
        return self.length + 2 * self.clearance

    @property
    def pin_radius(self) -> float:
        """r_P = 0.2 r, mm (Table 2.2)."""
        return 0.2 * self.radius

    @property
    def bore_radius(self) -> float:
        """r_B = r_P + c, mm: barrel internal radius of B's knuckles (Table 2.2)."""
        return self.pin_radius + self.clearance

    @property
    def knuckle_count(self) -> int:
        """n = ceil(L / (2 r)) (Table 2.2)."""
        return math.ceil(self.length / (2 * self.radius))

    @property
    def knuckle_length(self) -> float:
        """L_k = (L - c (n - 1)) / n, mm (Table 2.2)."""
        count = self.knuckle_count
        return (self.length - self.clearance * (count - 1)) / count

    @property
    def rotation_limit_length(self) -> float:
        """l_k, mm: ``notch_length`` if set, else 0.1 L_k (Table 2.2)."""
        return 0.1 * self.knuckle_length if self.notch_length is None else self.notch_length

    @property
    def is_limited(self) -> bool:
        """True when the user set a rotation limit, so notches are built."""
        return self.min_angle is not None or self.max_angle is not None

    @property
    def leaf_limit_angle(self) -> float:
        """Angle (deg) at which the leaves touch: 180 - 2 asin(t / (2 (r + c))).

        Near the barrel each leaf is cut back to radius r + c where the other
        body's knuckles are; two plates of thickness t through the axis meet
        beyond that radius once their angle drops below 2 asin(t / 2(r + c)).
        """
        half = math.asin(self.leaf_thickness / (2 * (self.radius + self.clearance)))
        return 180.0 - 2 * math.degrees(half)

    @property
    def rest_margin_angle(self) -> float:
        """Smallest angle (deg) between a notch stop and the printed pose.

        The stop faces are radial planes from the bore radius outward; at an
        angle delta apart they are r_B sin(delta) apart, which must be >= c.
        """
        return math.degrees(math.asin(self.clearance / self.bore_radius))

    @property
    def angle_range(self) -> tuple[float, float]:
        """(theta_0, theta_1), deg: the limits, or the leaf limits where unset."""
        leaf = self.leaf_limit_angle
        lower = -leaf if self.min_angle is None else float(self.min_angle)
        upper = leaf if self.max_angle is None else float(self.max_angle)
        return lower, upper

    def knuckle_spans(self) -> list[tuple[float, float]]:
        """(z_start, z_end) of each knuckle, mm, from z = 0; even ones are A's."""
        step = self.knuckle_length + self.clearance
        return [(index * step, index * step + self.knuckle_length) for index in range(self.knuckle_count)]

    def build(self) -> JointResult:
        """Build both bodies as a :class:`kernel.print_in_place.solids.JointResult`; raises
        ``GeometryError`` if OCCT fails. build123d is imported here (a lazy import), not with the parameters."""
        from kernel.print_in_place.solids import hinge_solids

        return hinge_solids(self)

@dataclass(frozen=True)
class BallSocket:
    """Ball-and-socket joint of Table 2.3: a socket on a base (A), a ball on a pin (B).

    The socket is a spherical shell from ``socket_inner_radius`` = r - d to
    r, on a cylindrical base below it, with a conical opening that the pin
    passes through. The ball of ``ball_radius`` = r - d - c carries the pin
    (the stem that attaches B) along +z from the ball centre to
    ``pin_length``.

    Table 2.3 writes r_1 = r - t for the ball and r_0 = r_1 + c for the
    socket inside; we read it as socket inner = r - d and ball = r - d - c,
    so that "socket inner = ball + c" holds and the socket wall is the full
    thickness d.

    The pin tilts in the xz-plane (about the y axis) from ``min_angle`` to
    ``max_angle``: the opening is a circular cone around the direction at
    (theta_0 + theta_1) / 2 whose half-angle leaves the pin exactly that
    range, so in any other plane the pin may tilt as far as it stays in the
    cone. The ball spins freely about the pin.
    """

    radius: float = parameter(5.0, UNIT_LENGTH, "r", "socket external radius")
    pin_length: float = parameter(10.0, UNIT_LENGTH, "L", "pin length, from the ball centre")
    clearance: float = parameter(0.3, UNIT_LENGTH, "c", "gap between the two bodies, set by the printer")
    socket_thickness: float | None = parameter(None, UNIT_LENGTH, "d", "socket thickness; unset: 2c")
    min_angle: float = parameter(-30.0, UNIT_ANGLE, "theta_0", "minimum tilt of the pin in the xz-plane")
    max_angle: float = parameter(30.0, UNIT_ANGLE, "theta_1", "maximum tilt of the pin in the xz-plane")
    base_height: float = parameter(3.0, UNIT_LENGTH, "", "height of the base block below the socket")

    def __post_init__(self) -> None:
        _validated(self, ("radius", "pin_length", "clearance", "base_height"), ("socket_thickness",))
        object.__setattr__(self, "min_angle", check_number("min_angle", self.min_angle))
        object.__setattr__(self, "max_angle", check_number("max_angle", self.max_angle))
        self._check_sizes()
        self._check_angles()

    def _check_sizes(self) -> None:
        require(
            self.wall_thickness >= self.clearance,
            "socket_thickness",
            self.wall_thickness,
            f"pin wall too thin: the socket wall d must be >= the clearance c = {self.clearance:.4g} mm",
        )
        require(
            self.ball_radius > self.pin_radius,
            "radius",
            self.radius,
            f"too small for pin plus clearance: ball radius r - d - c = {self.ball_radius:.4g} mm "
            f"must exceed the pin radius 0.1 r = {self.pin_radius:.4g} mm",
        )
        require(
            self.pin_length > self.radius + self.clearance,
            "pin_length",
            self.pin_length,
            f"must exceed r + c = {self.radius + self.clearance:.4g} mm so the pin leaves the socket",
        )

    def _check_angles(self) -> None:
        """The tilt range: ordered, in the upper hemisphere, narrow enough to hold the
        ball, and around the printed pose (tilt 0) by the clearance's margin."""
        lower, upper = float(self.min_angle), float(self.max_angle)
        require(upper > lower, "max_angle", upper, f"must be > min_angle = {lower:.4g} deg")
        steepest = 90.0 - self.pin_rim_angle
        farther = "max_angle" if abs(upper) >= abs(lower) else "min_angle"
        require(
            max(abs(lower), abs(upper)) < steepest,
            farther,
            getattr(self, farther),
            f"each tilt must stay within +-{steepest:.4g} deg (90 deg less the pin's {self.pin_rim_angle:.3g} deg at "
            "the rim) so the opening stays in the socket's upper hemisphere",
        )
        widest = self.widest_captive_half_angle
        require(
            self.opening_half_angle < widest,
            "max_angle",
            upper,
            f"range too wide: an opening of half-angle {self.opening_half_angle:.4g} deg releases the ball; "
            f"theta_1 - theta_0 must be < {2 * (widest - self.pin_rim_angle):.4g} deg",
        )
        margin = self.rest_margin_angle
        nearer = "max_angle" if upper < -lower else "min_angle"
        require(
            self.rest_clearance >= self.clearance - TOLERANCES.distance,
            nearer,
            getattr(self, nearer),
            f"the printed pose (tilt 0) would be only {self.rest_clearance:.4g} mm from the opening's rim, less than "
            f"c = {self.clearance:.4g} mm: min_angle must be <= -{margin:.4g} deg and max_angle >= {margin:.4g} deg",
        )

    @property
    def rest_margin_angle(self) -> float:
        """Smallest tilt (deg) between the printed pose and either end of the range.

        The pin stays c from the rim at rest when r_S sin(delta + rim) - r_P >= c,
        that is delta >= asin((c + r_P) / r_S) - rim.
        """
        share = min(1.0, (self.clearance + self.pin_radius) / self.socket_inner_radius)
        return math.degrees(math.asin(share)) - self.pin_rim_angle

    @property
    def wall_thickness(self) -> float:
        """d, mm: ``socket_thickness`` if set, else 2c (Table 2.3)."""
        return 2 * self.clearance if self.socket_thickness is None else float(self.socket_thickness)

    @property
    def socket_inner_radius(self) -> float:
        """r_S = r - d, mm."""
        return self.radius - self.wall_thickness

    @property
    def ball_radius(self) -> float:
        """r_B = r - d - c, mm."""
        return self.socket_inner_radius - self.clearance

    @property
    def pin_radius(self) -> float:
        """r_P = 0.1 r, mm (Table 2.3)."""
        return 0.1 * self.radius

    @property
    def pin_rim_angle(self) -> float:
        """asin(r_P / r_S), deg: angle between the pin axis and the rim where they touch."""
        return math.degrees(math.asin(self.pin_radius / self.socket_inner_radius))

    @property
    def opening_half_angle(self) -> float:
        """alpha, deg: half-angle of the opening cone, (theta_1 - theta_0)/2 + pin_rim_angle."""
        return (self.max_angle - self.min_angle) / 2 + self.pin_rim_angle

    @property
    def opening_axis_angle(self) -> float:
        """Tilt (deg, about y) of the opening cone's axis: (theta_0 + theta_1) / 2."""
        return (self.min_angle + self.max_angle) / 2

    @property
    def widest_captive_half_angle(self) -> float:
        """Largest opening half-angle (deg) for which pulling B out by 2c collides.

        The ball moved 2c along the opening axis meets the rim circle (radius
        r_S at angle alpha) iff r_S^2 + 4c^2 - 4 c r_S cos(alpha) < (r_S - c)^2,
        that is cos(alpha) > 1/2 + 3c / (4 r_S). Any other direction of pull
        is closer to the socket.
        """
        return math.degrees(math.acos(0.5 + 0.75 * self.clearance / self.socket_inner_radius))

    @property
    def rest_clearance(self) -> float:
        """Distance (mm) from the pin to the opening's rim in the printed pose."""
        nearest = min(self.max_angle, -self.min_angle) + self.pin_rim_angle
        return self.socket_inner_radius * math.sin(math.radians(nearest)) - self.pin_radius

    def build(self) -> JointResult:
        """Build both bodies as a :class:`kernel.print_in_place.solids.JointResult`; raises
        ``GeometryError`` if OCCT fails. build123d is imported here (a lazy import), not with the parameters."""
        from kernel.print_in_place.solids import ball_socket_solids

        return ball_socket_solids(self)

@dataclass(frozen=True)
class Slider:
    """Rail slider of Table 2.4: a T-shaped slider captured in a hollow rail.

    Part A is the rail, a box ``W x H x L`` (y, z, x) with walls ``d``,
    closed at both ends and slotted on top for the pin. Part B is the slider
    body inside the rail, the pin through the slot (``pin_width`` = 0.33 W)
    and a plate on top of the rail, c above it, that attaches B. The slider
    travels along +x; ``initial_translation`` l_1 is its printed distance
    from the rail's near end wall.
    """

    width: float = parameter(12.0, UNIT_LENGTH, "W", "rail width")
    height: float = parameter(8.0, UNIT_LENGTH, "H", "rail height")
    length: float = parameter(40.0, UNIT_LENGTH, "L", "rail length")
    slider_length: float = parameter(10.0, UNIT_LENGTH, "L_s", "slider length")
    clearance: float = parameter(0.3, UNIT_LENGTH, "c", "gap between the two bodies, set by the printer")
    rail_thickness: float | None = parameter(None, UNIT_LENGTH, "d", "rail wall thickness; unset: 2c")
    initial_translation: float = parameter(5.0, UNIT_LENGTH, "l_1", "printed distance of the slider from the rail's near end wall")
    plate_thickness: float = parameter(2.0, UNIT_LENGTH, "", "thickness of the plate that attaches the slider")

    def __post_init__(self) -> None:
        _validated(self, ("width", "height", "length", "slider_length", "clearance", "plate_thickness"), ("rail_thickness",),
                   ("initial_translation",))
        self._check_section()
        self._check_travel()

    def _check_section(self) -> None:
        require(
            self.wall_thickness >= self.clearance,
            "rail_thickness",
            self.wall_thickness,
            f"pin wall too thin: the rail wall d must be >= the clearance c = {self.clearance:.4g} mm",
        )
        require(
            self.slider_height >= self.clearance,
            "height",
            self.height,
            f"too small: slider height H - 2(c + d) = {self.slider_height:.4g} mm must be >= c",
        )
        slot = self.pin_width + 2 * self.clearance
        require(
            self.slider_width > slot,
            "width",
            self.width,
            f"too small for pin plus clearance: slider width W - 2(c + d) = {self.slider_width:.4g} mm "
            f"must exceed the slot W_P + 2c = {slot:.4g} mm to stay captured",
        )

    def _check_travel(self) -> None:
        room = self.length - 2 * self.wall_thickness - self.slider_length
        require(
            room >= 2 * self.clearance,
            "length",
            self.length,
            f"rail too short: L - 2d - L_s = {room:.4g} mm must leave c at both ends",
        )
        require(
            self.clearance <= self.initial_translation <= room - self.clearance,
            "initial_translation",
            self.initial_translation,
            f"must be within [c, L - 2d - L_s - c] = [{self.clearance:.4g}, {room - self.clearance:.4g}] mm",
        )

    @property
    def wall_thickness(self) -> float:
        """d, mm: ``rail_thickness`` if set, else 2c (Table 2.4)."""
        return 2 * self.clearance if self.rail_thickness is None else float(self.rail_thickness)

    @property
    def pin_width(self) -> float:
        """W_P = 0.33 W, mm (Table 2.4)."""
        return 0.33 * self.width

    @property
    def slider_width(self) -> float:
        """W_S = W - 2(c + d), mm (Table 2.4)."""
        return self.width - 2 * (self.clearance + self.wall_thickness)

    @property
    def slider_height(self) -> float:
        """H_S = H - 2(c + d), mm (Table 2.4)."""
        return self.height - 2 * (self.clearance + self.wall_thickness)

    @property
    def travel_range(self) -> tuple[float, float]:
        """(lower, upper), mm: translations from the printed pose to either end wall."""
        room = self.length - 2 * self.wall_thickness - self.slider_length
        return -float(self.initial_translation), room - self.initial_translation

    def build(self) -> JointResult:
        """Build both bodies as a :class:`kernel.print_in_place.solids.JointResult`; raises
        ``GeometryError`` if OCCT fails. build123d is imported here (a lazy import), not with the parameters."""
        from kernel.print_in_place.solids import slider_solids

        return slider_solids(self)


JOINT_TYPES: dict[str, type] = {"hinge": Hinge, "ball_socket": BallSocket, "slider": Slider}
"""Joint classes by the name the CLI and the templates use."""
