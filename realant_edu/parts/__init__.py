"""The physical robot's files: bill of materials, printable parts, wiring diagram.

Every dimension the sim also uses comes from :mod:`realant_edu.robot`; the purely
mechanical ones (screw holes, clearances, wall thicknesses) live in
:mod:`realant_edu.parts.mechanical`. Both reach the OpenSCAD sources through one
generated parameter file, so the printed robot and the simulated one cannot drift.
"""
