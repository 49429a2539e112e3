// ball_socket.scad - print-in-place ball-and-socket joint, OpenSCAD twin of kernel.joints.BallSocket
//
// Mirrors BallSocket in kernel/joints.py of fabkernel: same parameter names,
// defaults, derived formulas, validation rules and geometry
// (BallSocket.build()). Implements Table 2.3 (ball-and-socket) of the thesis
// 003_f7a2dd4ed5d9d5f1.
//
// Part A: a spherical shell from socket_inner_radius = r - d to r on a
// cylindrical base below it, with a conical opening for the pin.
// Part B: a ball of ball_radius = r - d - c with a pin along +z from the ball
// centre to pin_length. The ball centre is the world origin; the pin tilts in
// the xz-plane (about y) from min_angle to max_angle.
//
// Parameters are Customizer style, one assignment line per dataclass field in
// field order, its description on the line above: undef means "derived", as
// a Python None does.
//
// Lengths in mm, angles in degrees.
//
// Render from the command line (both bodies, or one with part="A"/"B"):
//   openscad -o ball_socket.stl ball_socket.scad
//   openscad -o ball_socket_a.stl ball_socket.scad -D 'part="A"'
//   openscad -o ball_socket_b.stl ball_socket.scad -D 'part="B"' -D min_angle=-20 -D max_angle=40
//
// SPDX-License-Identifier: LGPL-2.1-or-later

/* [Joint] */
// socket external radius r (mm)
radius = 5.0; // [1:0.1:50]
// pin length L, from the ball centre (mm)
pin_length = 10.0; // [2:0.5:200]
// gap c between the two bodies, set by the printer (mm)
clearance = 0.3; // [0.05:0.05:1.5]
// socket thickness d (mm), undef: 2c
socket_thickness = undef; // [0.1:0.1:10]
// minimum tilt theta_0 of the pin in the xz-plane (deg)
min_angle = -30.0; // [-85:1:0]
// maximum tilt theta_1 of the pin in the xz-plane (deg)
max_angle = 30.0; // [0:1:85]
// height of the base block below the socket (mm)
base_height = 3.0; // [0.5:0.5:50]

/* [Render] */
part = "both"; // [both, A, B]

/* [Hidden] */
// Facets per full circle. Circles and spheres are inscribed polygons: 96
// keeps the volumes within 0.2 % of the B-rep, 128 would double the CGAL
// render time of part A (about 20 s at 96) for 0.1 %.
$fn = 96; // facets per full circle

// Two lengths closer than this are equal (TOLERANCES.distance in kernel/core/tolerances.py)
tolerance_distance = 1e-6; // mm

// ---- validation of the direct parameters (BallSocket.__post_init__) ----
_check_fields =
    check_positive("radius", radius) > 0 &&
    check_positive("pin_length", pin_length) > 0 &&
    check_positive("clearance", clearance) > 0 &&
    check_positive("base_height", base_height) > 0 &&
    (is_undef(socket_thickness) || check_positive("socket_thickness", socket_thickness) > 0) &&
    is_num(check_number("min_angle", min_angle)) &&
    is_num(check_number("max_angle", max_angle));

// ---- indirect parameters (BallSocket properties, Table 2.3) ----
// Table 2.3 writes r_1 = r - t for the ball and r_0 = r_1 + c for the socket
// inside; the kernel reads it as socket inner = r - d and ball = r - d - c.
wall_thickness = is_undef(socket_thickness) ? 2 * clearance : socket_thickness; // d
socket_inner_radius = radius - wall_thickness; // r_S = r - d
ball_radius = socket_inner_radius - clearance; // r_B = r - d - c
pin_radius = 0.1 * radius; // r_P = 0.1 r

// BallSocket._check_sizes, before the asin of pin_rim_angle
_check_sizes =
    assert(wall_thickness >= clearance, rule("socket_thickness", wall_thickness,
        str("pin wall too thin: the socket wall d must be >= the clearance c = ", clearance, " mm")))
    assert(ball_radius > pin_radius, rule("radius", radius,
        str("too small for pin plus clearance: ball radius r - d - c = ", ball_radius,
            " mm must exceed the pin radius 0.1 r = ", pin_radius, " mm")))
    assert(pin_length > radius + clearance, rule("pin_length", pin_length,
        str("must exceed r + c = ", radius + clearance, " mm so the pin leaves the socket")))
    true;

// Angle between the pin axis and the rim where they touch
pin_rim_angle = asin(pin_radius / socket_inner_radius);
// alpha: half-angle of the opening cone, leaves the pin exactly [theta_0, theta_1]
opening_half_angle = (max_angle - min_angle) / 2 + pin_rim_angle;
// Tilt (about y, +z towards +x) of the opening cone's axis
opening_axis_angle = (min_angle + max_angle) / 2;
// Largest opening half-angle for which pulling B out by 2c collides:
// cos(alpha) > 1/2 + 3c / (4 r_S)
widest_captive_half_angle = acos(0.5 + 0.75 * clearance / socket_inner_radius);
// Distance from the pin to the opening's rim in the printed pose (tilt 0)
rest_clearance = socket_inner_radius * sin(min(max_angle, -min_angle) + pin_rim_angle) - pin_radius;

// BallSocket._check_angles
_check_angles =
    assert(max_angle > min_angle, rule("max_angle", max_angle,
        str("must be > min_angle = ", min_angle, " deg")))
    let (smaller = max_angle < -min_angle ? "max_angle" : "min_angle")
    assert(rest_clearance >= clearance - tolerance_distance,
        rule(smaller, smaller == "max_angle" ? max_angle : min_angle,
            str("the printed pose (tilt 0) is only ", rest_clearance, " mm from the opening's rim; ",
                "keep 0 inside the range so that it is >= c = ", clearance, " mm")))
    assert(max(abs(min_angle), abs(max_angle)) + pin_rim_angle < 90, rule("max_angle", max_angle,
        str("the opening must stay in the upper hemisphere: tilt + ", pin_rim_angle, " deg < 90")))
    assert(opening_half_angle < widest_captive_half_angle, rule("max_angle", max_angle,
        str("range too wide: an opening of half-angle ", opening_half_angle, " deg releases the ball; ",
            "theta_1 - theta_0 must be < ", 2 * (widest_captive_half_angle - pin_rim_angle), " deg")))
    true;

// ---- validation helpers (kernel/core/parameters.py) ----
function rule(name, value, text) = str(name, " = ", value, ": ", text);
function check_number(name, value) =
    assert(is_num(value), rule(name, value, "must be a number"))
    assert(abs(value) < 1 / 0, rule(name, value, "must be a finite number"))
    value;
function check_positive(name, value) =
    assert(check_number(name, value) > 0, rule(name, value, "must be > 0"))
    value;

// ---- geometry ----
// Opening: cone with its apex at the ball centre around the tilted axis
// (sin(tilt), 0, cos(tilt)), half-angle alpha, 2r high, so that it clears
// the whole socket sphere inside that half-angle.
module opening() {
    height = 2 * radius;
    rotate([0, opening_axis_angle, 0])
        cylinder(h = height, r1 = 0, r2 = height * tan(opening_half_angle));
}

module part_a() {
    difference() {
        union() {
            sphere(r = radius);
            translate([0, 0, -(radius + base_height)]) cylinder(r = radius, h = radius + base_height); // base
        }
        sphere(r = socket_inner_radius);
        opening();
    }
}

module part_b() {
    union() {
        sphere(r = ball_radius);
        cylinder(r = pin_radius, h = pin_length); // pin, from the ball centre along +z
    }
}

assert(part == "both" || part == "A" || part == "B", rule("part", part, "must be \"both\", \"A\" or \"B\""));
if (part == "both" || part == "A") part_a();
if (part == "both" || part == "B") part_b();
