"""Export every part with OpenSCAD and check its bounding box and mass against the spec
(skipped where openscad is not installed; requirements/apt.txt installs it in CI)."""

import numpy as np
import pytest

from realant_edu import robot
from realant_edu.parts import catalog
from realant_edu.parts.mechanical import PRINT_SETTINGS
from realant_edu.parts.printing import print_mass_g
from realant_edu.parts.stl import bounding_box, read_ascii_stl, volume

pytestmark = pytest.mark.skipif(catalog.find_openscad() is None, reason="openscad is not installed")


@pytest.fixture(scope="module")
def meshes(tmp_path_factory):
    out = tmp_path_factory.mktemp("stl")
    return {p.name: (p, read_ascii_stl(catalog.export_stl(p, out))) for p in catalog.parts()}


def test_bounding_boxes_equal_the_spec(meshes):
    for name, (p, tri) in meshes.items():
        lo, hi = bounding_box(tri)
        np.testing.assert_allclose(lo, p.lower, atol=0.01, err_msg=name)
        np.testing.assert_allclose(hi, p.upper, atol=0.01, err_msg=name)


def test_meshes_are_closed_solids_with_holes(meshes):
    for name, (p, tri) in meshes.items():
        v = volume(tri)
        box = float(np.prod(p.size))
        assert 0.3 * box < v < box, f"{name}: volume {v:.0f} mm^3 against its box {box:.0f}"
    # the top plate has a centre hole the bottom plate lacks, so it is lighter
    assert volume(meshes["torso_plate_top"][1]) < volume(meshes["torso_plate_bottom"][1])


def test_printed_mass_is_near_the_papers_and_the_sims(meshes):
    """Walls plus 20% gyroid, no top or bottom layers: the paper's 106 g, the sim's leg mass."""
    paper_set = sum(p.count * print_mass_g(tri) for p, tri in meshes.values() if p.in_paper_set)
    assert paper_set == pytest.approx(PRINT_SETTINGS["filament_g_full_set"], rel=0.25)
    leg = print_mass_g(meshes["leg"][1])
    assert leg == pytest.approx(robot.LEG_MASS * 1000, rel=0.35)


def test_ascii_stl_reader_rejects_binary(tmp_path):
    f = tmp_path / "b.stl"
    f.write_bytes(b"\x00" * 84)
    with pytest.raises(ValueError, match="not an ASCII STL"):
        read_ascii_stl(f)
