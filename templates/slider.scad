// slider.scad - print-in-place rail slider, OpenSCAD twin of kernel.joints.Slider
//
// Mirrors Slider in kernel/joints.py of fabkernel: same parameter names,
// defaults, derived formulas, validation rules and geometry (Slider.build()),
// including the final centring so that the joint frame is at the world
// origin. Implements Table 2.4 (slider) of the thesis 003_f7a2dd4ed5d9d5f1.
//
// Part A: the rail, a box W x H x L (y, z, x) with walls d, closed at both
// ends and slotted on top for the pin.
// Part B: the slider body inside the rail, the pin through the slot
// (pin_width = 0.33 W) and a plate on top of the rail, c above it.
// The slider travels along +x; initial_translation is its printed distance
// from the rail's near end wall. Built from the rail's corner at the origin,
// then moved by (-L/2, 0, -H/2).
//
// Parameters are Customizer style, one assignment line per dataclass field in
// field order, its description on the line above: undef means "derived", as
// a Python None does.
//
// Lengths in mm.
//
// Render from the command line (both bodies, or one with part="A"/"B"):
//   openscad -o slider.stl slider.scad
//   openscad -o slider_a.stl slider.scad -D 'part="A"'
//   openscad -o slider_b.stl slider.scad -D 'part="B"' -D initial_translation=12
//
// SPDX-License-Identifier: LGPL-2.1-or-later

/* [Joint] */
// rail width W (mm)
width = 12.0; // [2:0.5:100]
// rail height H (mm)
height = 8.0; // [2:0.5:100]
// rail length L (mm)
length = 40.0; // [5:0.5:500]
// slider length L_s (mm)
slider_length = 10.0; // [1:0.5:200]
// gap c between the two bodies, set by the printer (mm)
clearance = 0.3; // [0.05:0.05:1.5]
// rail wall thickness d (mm), undef: 2c
rail_thickness = undef; // [0.1:0.1:10]
// printed distance l_1 of the slider from the rail's near end wall (mm)
initial_translation = 5.0; // [0:0.5:400]
// thickness of the plate that attaches the slider (mm)
plate_thickness = 2.0; // [0.4:0.1:20]

/* [Render] */
part = "both"; // [both, A, B]

/* [Hidden] */
// Facets per full circle, for uniformity with the other joints: the slider is made of boxes only.
$fn = 128; // facets per full circle

// ---- validation of the direct parameters (Slider.__post_init__) ----
_check_fields =
    check_positive("width", width) > 0 &&
    check_positive("height", height) > 0 &&
    check_positive("length", length) > 0 &&
    check_positive("slider_length", slider_length) > 0 &&
    check_positive("clearance", clearance) > 0 &&
    check_positive("plate_thickness", plate_thickness) > 0 &&
    (is_undef(rail_thickness) || check_positive("rail_thickness", rail_thickness) > 0) &&
    is_num(check_number("initial_translation", initial_translation));

// ---- indirect parameters (Slider properties, Table 2.4) ----
wall_thickness = is_undef(rail_thickness) ? 2 * clearance : rail_thickness; // d
pin_width = 0.33 * width; // W_P = 0.33 W
slider_width = width - 2 * (clearance + wall_thickness); // W_S = W - 2(c + d)
slider_height = height - 2 * (clearance + wall_thickness); // H_S = H - 2(c + d)
// Room for the slider along the rail: L - 2d - L_s
travel_room = length - 2 * wall_thickness - slider_length;
// Translations (mm) from the printed pose to either end wall
travel_range = [-initial_translation, travel_room - initial_translation];

// Slider._check_section
_check_section =
    assert(wall_thickness >= clearance, rule("rail_thickness", wall_thickness,
        str("pin wall too thin: the rail wall d must be >= the clearance c = ", clearance, " mm")))
    assert(slider_height >= clearance, rule("height", height,
        str("too small: slider height H - 2(c + d) = ", slider_height, " mm must be >= c")))
    assert(slider_width > pin_width + 2 * clearance, rule("width", width,
        str("too small for pin plus clearance: slider width W - 2(c + d) = ", slider_width,
            " mm must exceed the slot W_P + 2c = ", pin_width + 2 * clearance, " mm to stay captured")))
    true;

// Slider._check_travel
_check_travel =
    assert(travel_room >= 2 * clearance, rule("length", length,
        str("rail too short: L - 2d - L_s = ", travel_room, " mm must leave c at both ends")))
    assert(clearance <= initial_translation && initial_translation <= travel_room - clearance,
        rule("initial_translation", initial_translation,
            str("must be within [c, L - 2d - L_s - c] = [", clearance, ", ", travel_room - clearance, "] mm")))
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
// Axis-aligned box spanning the three [min, max] ranges.
module box(x_range, y_range, z_range) {
    translate([x_range[0], y_range[0], z_range[0]])
        cube([x_range[1] - x_range[0], y_range[1] - y_range[0], z_range[1] - z_range[0]]);
}

module part_a() {
    inner = width / 2 - wall_thickness;
    slot_half = pin_width / 2 + clearance;
    translate([-length / 2, 0, -height / 2]) difference() {
        box([0, length], [-width / 2, width / 2], [0, height]); // rail
        // One cutting tool: the slot's ends are flush with the cavity's end
        // walls, so cavity and slot are united before the cut.
        union() {
            box([wall_thickness, length - wall_thickness], [-inner, inner],
                [wall_thickness, height - wall_thickness]); // cavity
            box([wall_thickness, length - wall_thickness], [-slot_half, slot_half],
                [wall_thickness, height + wall_thickness]); // slot, through the top wall
        }
    }
}

module part_b() {
    x_range = [wall_thickness + initial_translation, wall_thickness + initial_translation + slider_length];
    translate([-length / 2, 0, -height / 2]) union() {
        box(x_range, [-slider_width / 2, slider_width / 2],
            [wall_thickness + clearance, height - wall_thickness - clearance]); // body
        box(x_range, [-pin_width / 2, pin_width / 2],
            [height - wall_thickness - clearance, height + clearance]); // pin
        box(x_range, [-width / 2, width / 2],
            [height + clearance, height + clearance + plate_thickness]); // plate
    }
}

assert(part == "both" || part == "A" || part == "B", rule("part", part, "must be \"both\", \"A\" or \"B\""));
if (part == "both" || part == "A") part_a();
if (part == "both" || part == "B") part_b();
