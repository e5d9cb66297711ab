"""The wiring diagram is drawn from the contract: its servo IDs and chains are the robot's."""

import xml.etree.ElementTree as ET

from realant_edu import robot
from realant_edu.parts import wiring
from realant_edu.parts.paths import WIRING_SVG

SVG = "{http://www.w3.org/2000/svg}"


def test_chains_follow_the_contract():
    chains = wiring.servo_chains()
    assert [c.leg for c in chains] == list(robot.LEG_NAMES)
    joints = [s.joint for c in chains for s in c.servos]
    assert joints == list(robot.JOINT_NAMES)  # hip before ankle, legs in order
    for c in chains:
        assert c.servos[0].joint.endswith("_hip") and c.servos[1].joint.endswith("_ankle")
    assert sorted(c.port for c in chains) == [1, 2, 3, 4]


def test_diagram_ids_equal_the_contract():
    root = ET.fromstring(wiring.wiring_svg())
    drawn = {g.get("data-joint"): int(g.get("data-servo-id")) for g in root.iter(f"{SVG}g")
             if g.get("class") == "servo"}
    assert drawn == {n: robot.default_servo_id(i) for i, n in enumerate(robot.JOINT_NAMES)}
    # and each servo box says its ID in words a person reads
    for g in root.iter(f"{SVG}g"):
        if g.get("class") == "servo":
            texts = [t.text for t in g.iter(f"{SVG}text")]
            assert texts == [f"ID {g.get('data-servo-id')}", g.get("data-joint")]
    assert robot.default_servo_id(0) == 1 and robot.default_servo_id(7) == 8


def test_committed_svg_is_current():
    assert WIRING_SVG.read_text() == wiring.wiring_svg(), "run `realant parts wiring` and commit it"


def test_power_builds_reach_the_board():
    for links in (wiring.WIRED_LINKS, wiring.WIRELESS_LINKS):
        assert any(link.dst == "board" for link in links)
        assert all(link.src in wiring.NODE_NAMES and link.dst in wiring.NODE_NAMES for link in links)
    # the LiPo never feeds the board directly: 16.8 V full is above the AX-12A's 12 V
    assert not any(link.src == "lipo" and link.dst == "board" for link in wiring.WIRELESS_LINKS)
