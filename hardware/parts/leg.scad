// RealAnt printed leg (print four; they are identical).
//
// Part coordinates: the ankle axis is the z axis through the origin; the leg runs along +x
// and its foot tip's far point is at x = leg_length. z is across the leg (leg_width): print
// it lying on its side, z = 0 face (the face the servo horn bolts to) on the bed.
//
// Export: openscad -o leg.stl leg.scad

include <realant_params.scad>

$fn = facets;

module profile() {
    difference() {
        hull() {
            circle(r = leg_root_radius);
            translate([leg_length - leg_tip_radius, 0]) circle(r = leg_tip_radius);
        }
        circle(d = horn_hub_diameter);
        for (k = [0:3]) rotate(45 + 90 * k) translate([horn_bolt_circle / 2, 0]) circle(d = m2_clearance, $fn = hole_facets);
    }
}

difference() {
    linear_extrude(height = leg_width) profile();
    // counterbores from the outer face, leaving horn_screw_grip of material for M2 x 8 bolts
    for (k = [0:3]) rotate(45 + 90 * k) translate([horn_bolt_circle / 2, 0, horn_screw_grip])
        cylinder(d = m2_head_clearance, h = leg_width, $fn = hole_facets);
}
