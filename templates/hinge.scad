// hinge.scad - print-in-place barrel hinge, OpenSCAD twin of kernel.joints.Hinge
//
// Mirrors Hinge in kernel/joints.py of fabkernel: same parameter names,
// defaults, derived formulas, validation rules and geometry (Hinge.build()),
// including the final centring so that the joint frame is at the world
// origin. Implements Table 2.2 (hinge) of the thesis 003_f7a2dd4ed5d9d5f1.
//
// Part A: the even knuckles, the pin fused to them and the leaf on -x.
// Part B: the odd knuckles, bored to bore_radius, and the leaf on +x.
// Hinge axis = z, the barrel spans z = -L/2 .. L/2, leaves in the plane y = 0.
// With min_angle or max_angle set, interlocking notches (tabs of A in
// pockets of B) limit the rotation to [min_angle, max_angle].
//
// Parameters are Customizer style, one assignment line per dataclass field in
// field order, its description on the line above: undef means "derived", as
// a Python None does.
//
// Lengths in mm, angles in degrees.
//
// Render from the command line (both bodies, or one with part="A"/"B"):
//   openscad -o hinge.stl hinge.scad
//   openscad -o hinge_a.stl hinge.scad -D 'part="A"'
//   openscad -o hinge_b.stl hinge.scad -D 'part="B"' -D min_angle=-90 -D max_angle=90
//
// SPDX-License-Identifier: LGPL-2.1-or-later

/* [Joint] */
// barrel external radius r (mm)
radius = 5.0; // [1:0.1:30]
// hinge total length L (mm)
length = 40.0; // [5:0.5:300]
// gap c between the two bodies, set by the printer (mm)
clearance = 0.3; // [0.05:0.05:1.5]
// minimum rotation angle theta_0 (deg), undef: the leaves limit it
min_angle = undef; // [-180:1:0]
// maximum rotation angle theta_1 (deg), undef: the leaves limit it
max_angle = undef; // [0:1:180]
// length l_k of the rotation-limit notches (mm), undef: 0.1 L_k
notch_length = undef; // [0.1:0.1:10]
// distance w from the hinge axis to the outer edge of each leaf (mm)
leaf_width = 15.0; // [2:0.5:100]
// thickness t of the leaf plates (mm)
leaf_thickness = 3.0; // [0.4:0.1:20]

/* [Render] */
part = "both"; // [both, A, B]

/* [Hidden] */
// Facets per full circle. Circles are inscribed polygons: 128 keeps the
// volumes within 0.05 % of the B-rep and renders each part in a few seconds.
$fn = 128; // facets per full circle

// ---- validation of the direct parameters (Hinge.__post_init__) ----
_check_fields =
    check_positive("radius", radius) > 0 &&
    check_positive("length", length) > 0 &&
    check_positive("clearance", clearance) > 0 &&
    check_positive("leaf_width", leaf_width) > 0 &&
    check_positive("leaf_thickness", leaf_thickness) > 0 &&
    (is_undef(min_angle) || is_num(check_number("min_angle", min_angle))) &&
    (is_undef(max_angle) || is_num(check_number("max_angle", max_angle))) &&
    (is_undef(notch_length) || check_positive("notch_length", notch_length) > 0);

// ---- indirect parameters (Hinge properties, Table 2.2) ----
pin_length = length + 2 * clearance; // L_P = L + 2c: the pin protrudes c past both barrel ends
pin_radius = 0.2 * radius; // r_P = 0.2 r
bore_radius = pin_radius + clearance; // r_B = r_P + c, bore of B's knuckles

// Hinge._check_barrel, before knuckle_count so that n >= 2 is known
_check_barrel =
    assert(bore_radius < radius, rule("radius", radius,
        str("too small for pin plus clearance: bore r_B = 0.2 r + c = ", bore_radius, " mm must be < r")))
    assert(radius - bore_radius >= clearance, rule("radius", radius,
        str("pin wall too thin: knuckle wall r - r_B = ", radius - bore_radius,
            " mm is thinner than the clearance c = ", clearance, " mm; increase radius or decrease clearance")))
    assert(length > 2 * radius, rule("length", length,
        str("too short for one knuckle per body: L must exceed 2 r = ", 2 * radius,
            " mm so that n = ceil(L / 2r) >= 2")))
    true;

knuckle_count = ceil(length / (2 * radius)); // n = ceil(L / (2 r))
knuckle_length = (length - clearance * (knuckle_count - 1)) / knuckle_count; // L_k = (L - c (n - 1)) / n
rotation_limit_length = is_undef(notch_length) ? 0.1 * knuckle_length : notch_length; // l_k
is_limited = !is_undef(min_angle) || !is_undef(max_angle); // notches are built only with a limit

// Hinge._check_leaves, before the asin of leaf_limit_angle
_check_leaves =
    assert(leaf_thickness < 2 * radius, rule("leaf_thickness", leaf_thickness,
        str("must be < the barrel diameter 2 r = ", 2 * radius, " mm")))
    assert(leaf_width > radius + 2 * clearance, rule("leaf_width", leaf_width,
        str("must exceed r + 2c = ", radius + 2 * clearance, " mm to reach past the other body's knuckles")))
    true;

// The leaves touch at 180 - 2 asin(t / (2 (r + c))): near the barrel each leaf
// is cut back to r + c where the other body's knuckles are.
leaf_limit_angle = 180 - 2 * asin(leaf_thickness / (2 * (radius + clearance)));
// Smallest angle between a notch stop and the printed pose: r_B sin(delta) >= c.
rest_margin_angle = asin(clearance / bore_radius);
// (theta_0, theta_1): the limits, or the leaf limits where unset
angle_range = [
    is_undef(min_angle) ? -leaf_limit_angle : min_angle,
    is_undef(max_angle) ? leaf_limit_angle : max_angle];

// Hinge._check_limits
_check_limits = !is_limited || (
    assert(angle_range[1] > angle_range[0], rule("max_angle", angle_range[1],
        str("must be > min_angle = ", angle_range[0], " deg")))
    assert(angle_range[0] >= -leaf_limit_angle, rule("min_angle", angle_range[0],
        str("must be >= -", leaf_limit_angle, " deg, where the leaves collide")))
    assert(angle_range[1] <= leaf_limit_angle, rule("max_angle", angle_range[1],
        str("must be <= ", leaf_limit_angle, " deg, where the leaves collide")))
    assert(angle_range[0] <= -rest_margin_angle, rule("min_angle", angle_range[0],
        str("must be <= -", rest_margin_angle, " deg so the printed pose keeps clearance c")))
    assert(angle_range[1] >= rest_margin_angle, rule("max_angle", angle_range[1],
        str("must be >= ", rest_margin_angle, " deg so the printed pose keeps clearance c")))
    assert(2 * (rotation_limit_length + clearance) < knuckle_length, rule("notch_length", rotation_limit_length,
        str("notches l_k + c = ", rotation_limit_length + clearance,
            " mm at both ends must fit in a knuckle of L_k = ", knuckle_length, " mm")))
    true);

// [z_start, z_end] of each knuckle from z = 0 (before centring): even ones are A's
knuckle_step = knuckle_length + clearance;
knuckle_spans = [for (i = [0 : knuckle_count - 1]) [i * knuckle_step, i * knuckle_step + knuckle_length]];
spans_a = [for (i = [0 : 2 : knuckle_count - 1]) knuckle_spans[i]];
spans_b = [for (i = [1 : 2 : knuckle_count - 1]) knuckle_spans[i]];

// Notches (Hinge._notches): at every knuckle interface a tab of A, a sector
// of half-width half_tab centred at 180 + (theta_0 + theta_1) / 2, reaches
// l_k into B's knuckle, in a pocket of B centred at 180 with half-width
// half_tab + (theta_1 - theta_0) / 2, c deeper and of radius r + c.
notch_span_angle = angle_range[1] - angle_range[0];
half_tab = min(30, (360 - notch_span_angle) / 4);
tab_start = 180 + (angle_range[0] + angle_range[1]) / 2 - half_tab;
pocket_half = half_tab + notch_span_angle / 2;
// [z0, z1] of tab and pocket at interface i, between knuckles i and i + 1
tab_spans = [for (i = [0 : knuckle_count - 2])
    let (face_low = knuckle_spans[i][1], face_high = knuckle_spans[i + 1][0])
    i % 2 == 0
        ? [face_low, face_high + rotation_limit_length] // A below: tab grows up from A's end face
        : [face_low - rotation_limit_length, face_high]]; // B below: tab grows down from A's start face
pocket_spans = [for (i = [0 : knuckle_count - 2])
    let (face_low = knuckle_spans[i][1], face_high = knuckle_spans[i + 1][0])
    i % 2 == 0
        ? [face_high, face_high + rotation_limit_length + clearance]
        : [face_low - rotation_limit_length - clearance, face_low]];

// A pocket's open end is flush with the end face of B's knuckle; the cutting
// tool is extended by eps into the inter-knuckle gap, where B has no material
// within r + c, so the result is the same solid without coplanar faces.
eps = min(0.01, clearance / 4);

// ---- validation helpers (kernel/core/parameters.py) ----
function rule(name, value, text) = str(name, " = ", value, ": ", text);
function check_number(name, value) =
    assert(is_num(value), rule(name, value, "must be a number"))
    assert(abs(value) < 1 / 0, rule(name, value, "must be a finite number"))
    value;
function check_positive(name, value) =
    assert(check_number(name, value) > 0, rule(name, value, "must be > 0"))
    value;

// ---- geometry helpers (kernel/joints.py) ----
// Cylinder of radius R on the z axis from height z0 to z1.
module cylinder_z(R, z0, z1) {
    translate([0, 0, z0]) cylinder(r = R, h = z1 - z0);
}

// Pie-slice prism on the z axis: from start_angle (deg, from +x) counter-
// clockwise over sweep_angle, heights z0..z1. The circle is cut by a wedge
// of radius 2R (steps of <= 60 deg keep its chords outside the circle), so
// the arc keeps exactly the facets of cylinder_z(R).
module sector_z(R, z0, z1, start_angle, sweep_angle) {
    steps = ceil(sweep_angle / 60);
    wedge = concat([[0, 0]], [for (j = [0 : steps])
        let (a = start_angle + sweep_angle * j / steps) 2 * R * [cos(a), sin(a)]]);
    translate([0, 0, z0]) linear_extrude(height = z1 - z0)
        intersection() {
            circle(r = R);
            polygon(wedge);
        }
}

// Leaf plate from the axis to leaf_width on the side (-1: -x, +1: +x).
module leaf(side) {
    translate([side < 0 ? -leaf_width : 0, -leaf_thickness / 2, 0])
        cube([leaf_width, leaf_thickness, length]);
}

// Cylinder r + c around a knuckle of the other body, c longer at both ends.
module clearance_cut(span) {
    cylinder_z(radius + clearance, span[0] - clearance, span[1] + clearance);
}

// ---- the two bodies, built from z = 0 and centred by -L/2 ----
module part_a() {
    translate([0, 0, -length / 2]) union() {
        difference() {
            leaf(-1);
            for (span = spans_b) clearance_cut(span);
        }
        cylinder_z(pin_radius, -clearance, pin_length - clearance); // pin, from -c to L + c
        for (span = spans_a) cylinder_z(radius, span[0], span[1]);
        if (is_limited)
            for (span = tab_spans) sector_z(radius, span[0], span[1], tab_start, 2 * half_tab);
    }
}

module part_b() {
    translate([0, 0, -length / 2]) difference() {
        union() {
            difference() {
                leaf(1);
                for (span = spans_a) clearance_cut(span);
            }
            for (span = spans_b) cylinder_z(radius, span[0], span[1]);
        }
        cylinder_z(bore_radius, -2 * clearance, length + 2 * clearance); // bore
        if (is_limited)
            for (i = [0 : len(pocket_spans) - 1])
                let (span = pocket_spans[i])
                    sector_z(radius + clearance,
                        i % 2 == 0 ? span[0] - eps : span[0],
                        i % 2 == 0 ? span[1] : span[1] + eps,
                        180 - pocket_half, 2 * pocket_half);
    }
}

assert(part == "both" || part == "A" || part == "B", rule("part", part, "must be \"both\", \"A\" or \"B\""));
if (part == "both" || part == "A") part_a();
if (part == "both" || part == "B") part_b();
