"""The joints as B-rep solids: the two bodies, their keep-outs, frame and motion.

Thesis ``003_f7a2dd4ed5d9d5f1`` ch. 2 (§2.3, §2.7): each joint's bodies,
built with build123d from the parameters of
:mod:`kernel.print_in_place.parameters`, whose ``build()`` calls the
function here. Part A and part B are single solids that include the
geometry attaching them (leaves, base, stem, plate). Every joint is built
in its printed (rest) pose, with its frame origin at the world origin, and
the two bodies are at least the clearance ``c`` apart everywhere in that
pose. Lengths in mm, angles in degrees.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import build123d as bd
from OCP.gp import gp_Dir, gp_Pnt

from kernel.brep.booleans import cut_solids, fuse_solids
from kernel.core.parameters import ParameterError, check_number
from kernel.print_in_place.motion import JointFrame, Motion, MotionKind, Vector3
from kernel.print_in_place.parameters import BallSocket, Hinge, Slider

MOTION_SLACK = 1e-9
"""deg or mm: :meth:`JointResult.pose_b` accepts values this far past the motion's
ends (rounding of a range end computed elsewhere)."""


@dataclass(frozen=True)
class JointResult:
    """The built joint: two bodies, the frame, the motion.

    Attributes
    ----------
    name : str
        ``"hinge"``, ``"ball_socket"`` or ``"slider"``.
    part_a, part_b : build123d.Solid
        The two bodies in the printed pose, each one valid connected solid.
    frame : JointFrame
    motion : Motion
    keep_out_a, keep_out_b : tuple of build123d.Solid
        Primitive solids whose union holds every point within the clearance c
        of part A (resp. B), holes filled: what another part must give up to
        stay c away from that body (static carve, thesis §2.7).
    """

    name: str
    part_a: bd.Solid
    part_b: bd.Solid
    frame: JointFrame
    motion: Motion
    keep_out_a: tuple[bd.Solid, ...]
    keep_out_b: tuple[bd.Solid, ...]

    def pose_b(self, value: float) -> bd.Solid:
        """Part B moved by ``value`` along the motion (degrees or mm).

        Raises
        ------
        ParameterError
            ``value`` is not a finite number within ``motion.lower .. motion.upper``
            (beyond them the bodies collide; ``motion.location`` moves anywhere).
        """
        number = check_number("value", value)
        lower, upper = self.motion.lower, self.motion.upper
        if not lower - MOTION_SLACK <= number <= upper + MOTION_SLACK:
            raise ParameterError("value", value, f"must be within the {self.name} motion range [{lower:.6g}, {upper:.6g}] "
                                 f"{self.motion.unit}: beyond it the bodies collide")
        return self.part_b.moved(self.motion.location(number))

    def bodies(self) -> dict[str, bd.Solid]:
        """The two bodies by name, ``{"A": part_a, "B": part_b}``."""
        return {"A": self.part_a, "B": self.part_b}

    def moved(self, location: bd.Location) -> JointResult:
        """The whole joint (bodies, keep-outs, frame, motion axis) moved by ``location``."""
        transform = location.wrapped.Transformation()
        origin = gp_Pnt(*self.frame.origin).Transformed(transform)
        turned = lambda vector: _xyz(gp_Dir(*vector).Transformed(transform))  # noqa: E731
        motion = Motion(self.motion.kind, self.motion.lower, self.motion.upper, turned(self.motion.axis))
        return JointResult(
            self.name,
            self.part_a.moved(location),
            self.part_b.moved(location),
            JointFrame(_xyz(origin), turned(self.frame.axis)),
            motion,
            tuple(solid.moved(location) for solid in self.keep_out_a),
            tuple(solid.moved(location) for solid in self.keep_out_b),
        )


def _xyz(point_or_direction) -> Vector3:
    """(x, y, z) of an OCP ``gp_Pnt`` or ``gp_Dir``."""
    return (point_or_direction.X(), point_or_direction.Y(), point_or_direction.Z())


def _box(x_range: tuple[float, float], y_range: tuple[float, float], z_range: tuple[float, float]) -> bd.Solid:
    """Axis-aligned box spanning the three (min, max) ranges, in mm."""
    (x0, x1), (y0, y1), (z0, z1) = x_range, y_range, z_range
    return bd.Solid.make_box(x1 - x0, y1 - y0, z1 - z0).moved(bd.Location((x0, y0, z0)))


def _cylinder_z(radius: float, z0: float, z1: float) -> bd.Solid:
    """Cylinder of ``radius`` on the z axis from height ``z0`` to ``z1`` (mm)."""
    return bd.Solid.make_cylinder(radius, z1 - z0, plane=bd.Plane((0, 0, z0)))


def _sector_z(radius: float, z0: float, z1: float, start_angle: float, sweep_angle: float) -> bd.Solid:
    """Pie-slice prism on the z axis: angles from ``start_angle`` (deg, from +x)
    counter-clockwise over ``sweep_angle`` (deg), heights ``z0``..``z1`` (mm)."""
    start = math.radians(start_angle)
    plane = bd.Plane((0, 0, z0), x_dir=(math.cos(start), math.sin(start), 0), z_dir=(0, 0, 1))
    return bd.Solid.make_cylinder(radius, z1 - z0, plane=plane, angle=sweep_angle)


def _grown_box(x_range: tuple[float, float], y_range: tuple[float, float], z_range: tuple[float, float], margin: float) -> bd.Solid:
    """:func:`_box` with every side pushed out by ``margin`` (mm)."""
    return _box(*((low - margin, high + margin) for low, high in (x_range, y_range, z_range)))


def _result(
    name: str,
    parts: tuple[bd.Solid, bd.Solid],
    keep_outs: tuple[list[bd.Solid], list[bd.Solid]],
    origin: Vector3,
    axis: Vector3,
    motion: Motion,
) -> JointResult:
    """The joint result with every solid moved so that ``origin`` comes to the world origin."""
    shift = bd.Location(tuple(-component for component in origin))
    part_a, part_b = (part.moved(shift) for part in parts)
    keep_out_a, keep_out_b = (tuple(solid.moved(shift) for solid in solids) for solids in keep_outs)
    return JointResult(name, part_a, part_b, JointFrame((0.0, 0.0, 0.0), axis), motion, keep_out_a, keep_out_b)


def hinge_solids(hinge: Hinge) -> JointResult:
    """Both bodies of ``hinge``; raises ``GeometryError`` if OCCT fails."""
    spans = hinge.knuckle_spans()
    spans_a, spans_b = spans[0::2], spans[1::2]
    tabs, pockets = _hinge_notches(hinge, spans) if hinge.is_limited else ([], [])
    leaf_a = cut_solids(
        _hinge_leaf(hinge, -1.0), [_hinge_clearance_cut(hinge, span) for span in spans_b], "hinge leaf A"
    )
    leaf_b = cut_solids(
        _hinge_leaf(hinge, 1.0), [_hinge_clearance_cut(hinge, span) for span in spans_a], "hinge leaf B"
    )
    pin_start = (hinge.length - hinge.pin_length) / 2  # the pin protrudes c past both barrel ends
    pin = _cylinder_z(hinge.pin_radius, pin_start, pin_start + hinge.pin_length)
    knuckles_a = [_cylinder_z(hinge.radius, z0, z1) for z0, z1 in spans_a]
    knuckles_b = [_cylinder_z(hinge.radius, z0, z1) for z0, z1 in spans_b]
    part_a = fuse_solids([leaf_a, pin, *knuckles_a, *tabs], "hinge part A")
    bore = _cylinder_z(hinge.bore_radius, -2 * hinge.clearance, hinge.length + 2 * hinge.clearance)
    part_b = cut_solids(
        fuse_solids([leaf_b, *knuckles_b], "hinge part B"), [bore, *pockets], "hinge part B"
    )
    lower, upper = hinge.angle_range
    axis = (0.0, 0.0, 1.0)
    keep_outs = (_hinge_keep_out(hinge, spans_a, -1.0, pin_start), _hinge_keep_out(hinge, spans_b, 1.0, None))
    motion = Motion(MotionKind.REVOLUTE, lower, upper, axis)
    return _result("hinge", (part_a, part_b), keep_outs, (0.0, 0.0, hinge.length / 2), axis, motion)


def _hinge_keep_out(hinge: Hinge, spans: list[tuple[float, float]], side: float, pin_start: float | None) -> list[bd.Solid]:
    """Cover of one body grown by c: its knuckles (with their notch tabs) as
    cylinders r + c over their span +- (c + l_k + c), its leaf grown by c,
    and for A the pin grown by c."""
    gap = hinge.clearance
    reach = (gap + hinge.rotation_limit_length) if hinge.is_limited else 0.0  # a notch tab's overhang
    cover = [_cylinder_z(hinge.radius + gap, z0 - gap - reach, z1 + gap + reach) for z0, z1 in spans]
    half = hinge.leaf_thickness / 2
    x_range = (-hinge.leaf_width, 0.0) if side < 0 else (0.0, hinge.leaf_width)
    cover.append(_grown_box(x_range, (-half, half), (0.0, hinge.length), gap))
    if pin_start is not None:
        cover.append(_cylinder_z(hinge.pin_radius + gap, pin_start - gap, pin_start + hinge.pin_length + gap))
    return cover


def _hinge_leaf(hinge: Hinge, side: float) -> bd.Solid:
    """Leaf plate from the axis to ``leaf_width`` on the ``side`` (-1: -x, +1: +x)."""
    x_range = (-hinge.leaf_width, 0.0) if side < 0 else (0.0, hinge.leaf_width)
    half = hinge.leaf_thickness / 2
    return _box(x_range, (-half, half), (0.0, hinge.length))


def _hinge_clearance_cut(hinge: Hinge, span: tuple[float, float]) -> bd.Solid:
    """Cylinder r + c around a knuckle of the other body, c longer at both ends."""
    z0, z1 = span
    return _cylinder_z(hinge.radius + hinge.clearance, z0 - hinge.clearance, z1 + hinge.clearance)


def _hinge_notches(hinge: Hinge, spans: list[tuple[float, float]]) -> tuple[list[bd.Solid], list[bd.Solid]]:
    """Tabs of A and matching pockets of B at every knuckle interface.

    The tab is a sector of half-width ``a`` centred at 180 + (theta_0 +
    theta_1) / 2 deg; the pocket, in B, is centred at 180 deg with
    half-width a + (theta_1 - theta_0) / 2, so B turns from theta_0 to
    theta_1 before a pocket edge meets the tab. The pocket is c deeper
    than the tab and c wider radially. ``a`` is 30 deg or less, so that
    the material B keeps between pocket edges is at least as wide.
    """
    lower, upper = hinge.angle_range
    span_angle = upper - lower
    half_tab = min(30.0, (360.0 - span_angle) / 4)
    tab_start = 180.0 + (lower + upper) / 2 - half_tab
    pocket_half = half_tab + span_angle / 2
    notch, gap = hinge.rotation_limit_length, hinge.clearance
    tabs, pockets = [], []
    for index in range(len(spans) - 1):
        face_low, face_high = spans[index][1], spans[index + 1][0]
        if index % 2 == 0:  # A below: the tab grows up from A's end face
            tab_z, pocket_z = (face_low, face_high + notch), (face_high, face_high + notch + gap)
        else:  # B below: the tab grows down from A's start face
            tab_z, pocket_z = (face_low - notch, face_high), (face_low - notch - gap, face_low)
        tabs.append(_sector_z(hinge.radius, *tab_z, tab_start, 2 * half_tab))
        pockets.append(_sector_z(hinge.radius + gap, *pocket_z, 180.0 - pocket_half, 2 * pocket_half))
    return tabs, pockets


def ball_socket_solids(ball: BallSocket) -> JointResult:
    """Both bodies of ``ball``; raises ``GeometryError`` if OCCT fails."""
    radius = ball.radius
    base = _cylinder_z(radius, -(radius + ball.base_height), 0.0)
    socket = fuse_solids([bd.Solid.make_sphere(radius), base], "socket part A")
    part_a = cut_solids(
        socket, [bd.Solid.make_sphere(ball.socket_inner_radius), _ball_socket_opening(ball)], "socket part A"
    )
    pin = _cylinder_z(ball.pin_radius, 0.0, ball.pin_length)
    part_b = fuse_solids([bd.Solid.make_sphere(ball.ball_radius), pin], "ball part B")
    gap = ball.clearance
    keep_out_a = [bd.Solid.make_sphere(radius + gap), _cylinder_z(radius + gap, -(radius + ball.base_height) - gap, 0.0)]
    keep_out_b = [bd.Solid.make_sphere(ball.ball_radius + gap), _cylinder_z(ball.pin_radius + gap, 0.0, ball.pin_length + gap)]
    motion = Motion(MotionKind.SPHERICAL, float(ball.min_angle), float(ball.max_angle), (0.0, 1.0, 0.0))
    return _result("ball_socket", (part_a, part_b), (keep_out_a, keep_out_b), (0.0, 0.0, 0.0), (0.0, 0.0, 1.0), motion)


def _ball_socket_opening(ball: BallSocket) -> bd.Solid:
    """Cone with its apex at the ball centre around the tilted opening axis."""
    tilt = math.radians(ball.opening_axis_angle)
    axis = (math.sin(tilt), 0.0, math.cos(tilt))
    height = 2 * ball.radius
    top = height * math.tan(math.radians(ball.opening_half_angle))
    return bd.Solid.make_cone(0.0, top, height, plane=bd.Plane((0, 0, 0), z_dir=axis))


def slider_solids(slider: Slider) -> JointResult:
    """Both bodies of ``slider``; raises ``GeometryError`` if OCCT fails."""
    width, height, length = slider.width, slider.height, slider.length
    wall, gap = slider.wall_thickness, slider.clearance
    rail_ranges = ((0.0, length), (-width / 2, width / 2), (0.0, height))
    rail = _box(*rail_ranges)
    inner = width / 2 - wall
    cavity = _box((wall, length - wall), (-inner, inner), (wall, height - wall))
    slot_half = slider.pin_width / 2 + gap
    slot = _box((wall, length - wall), (-slot_half, slot_half), (wall, height + wall))
    part_a = cut_solids(rail, [cavity, slot], "slider rail A")
    x_range = (wall + slider.initial_translation, wall + slider.initial_translation + slider.slider_length)
    slider_ranges = [
        (x_range, (-slider.slider_width / 2, slider.slider_width / 2), (wall + gap, height - wall - gap)),
        (x_range, (-slider.pin_width / 2, slider.pin_width / 2), (height - wall - gap, height + gap)),
        (x_range, (-width / 2, width / 2), (height + gap, height + gap + slider.plate_thickness)),
    ]
    part_b = fuse_solids([_box(*ranges) for ranges in slider_ranges], "slider part B")
    keep_outs = ([_grown_box(*rail_ranges, gap)], [_grown_box(*ranges, gap) for ranges in slider_ranges])
    axis = (1.0, 0.0, 0.0)
    motion = Motion(MotionKind.PRISMATIC, *slider.travel_range, axis)
    return _result("slider", (part_a, part_b), keep_outs, (length / 2, 0.0, height / 2), axis, motion)
