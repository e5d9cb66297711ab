// RealAnt tag plate (print one): the tracking tag, printed on paper, is glued on top.
//
// It sits square on the top torso plate, held by four countersunk M3 bolts whose heads end
// flush with the top face, so the paper lies flat. Print it top face down for a flat face.
//
// Export: openscad -o tag_plate.stl tag_plate.scad

include <realant_params.scad>

$fn = facets;

s = tag_plate_side;
t = tag_plate_thickness;
h = s / 2 - tag_hole_inset;

difference() {
    translate([-s / 2, -s / 2, 0]) cube([s, s, t]);
    for (x = [-h, h], y = [-h, h]) translate([x, y, 0]) {
        translate([0, 0, -1]) cylinder(d = m3_clearance, h = t + 2, $fn = hole_facets);
        // 90-degree countersink reaching the top face
        cs = (m3_countersink_diameter - m3_clearance) / 2;
        translate([0, 0, t - cs]) cylinder(d1 = m3_clearance, d2 = m3_countersink_diameter, h = cs + 0.01, $fn = hole_facets);
    }
}
