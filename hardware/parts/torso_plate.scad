// RealAnt torso plate (print two: one with which="bottom", one with which="top").
//
// Plate coordinates: the legs leave from the middle of the four sides, along +x, +y, -x
// and -y. In the robot's body frame the plate is turned 45 degrees, so the plate's +x side
// faces the front-left leg (body +45 deg) and a corner points forward.
// Each hip servo stands with its horn axis vertical, on the plate edge at hip_axis_radius;
// its body lies inside the torso, between the two plates (they are screwed to it).
//
// Export: openscad -D 'which="top"' -o torso_plate_top.stl torso_plate.scad

include <realant_params.scad>

which = "bottom";  // "bottom" carries the board, "top" carries the tag plate
$fn = facets;

s = torso_plate_side;
t = torso_plate_thickness;

// Hip servo footprint (horn axis vertical): length servo_size[1] radially, depth
// servo_size[2] across; the horn axis is servo_horn_offset from the servo's outer end.
servo_inner = hip_axis_radius + servo_horn_offset - servo_size[1];  // servo's inner end, from centre
servo_holes = [
    for (r = [servo_inner + servo_hole_inset, hip_axis_radius + servo_horn_offset - servo_size[1] / 2])
        for (side = [-1, 1]) [r, side * (servo_size[2] / 2 - servo_hole_inset)]
];

module outline() {
    offset(r = plate_corner_radius) offset(delta = -plate_corner_radius)
        square([s, s], center = true);
}

module per_leg_cuts() {
    for (k = [0:3]) rotate(k * 90) {
        translate([hip_axis_radius, 0]) circle(r = horn_notch_radius);  // horn and frame swing here
        for (p = servo_holes) translate(p) circle(d = m2_clearance, $fn = hole_facets);
        translate([cable_slot_radius, 0])                                // the leg's 3-pin cable
            hull() for (side = [-1, 1]) translate([0, side * (cable_slot[0] - cable_slot[1]) / 2])
                circle(d = cable_slot[1]);
    }
}

module top_cuts() {
    circle(d = centre_hole_diameter);
    h = tag_plate_side / 2 - tag_hole_inset;
    for (x = [-h, h], y = [-h, h]) translate([x, y]) circle(d = m3_clearance, $fn = hole_facets);
}

// The board lies along the plate's diagonal, i.e. along the body's x axis, with its USB end
// towards the back corner (plate -x, +y), between the two rear legs.
module bottom_cuts() {
    rotate(-45) for (x = [-1, 1], y = [-1, 1])
        translate([x * board_hole_pitch[0] / 2, y * board_hole_pitch[1] / 2]) circle(d = m2_clearance, $fn = hole_facets);
}

linear_extrude(height = t)
    difference() {
        outline();
        per_leg_cuts();
        if (which == "top") top_cuts(); else bottom_cuts();
    }
