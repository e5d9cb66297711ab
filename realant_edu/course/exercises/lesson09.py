"""Lesson 09 (the real robot): one joint's calibration from two readings.

The rule is the one `realant board calibrate` applies (:mod:`realant_edu.hardware.calibrate`):
the reading at the joint's zero is the offset, the sign of the change when the joint is
turned the positive way is the direction, and a turn of fewer than
:data:`~realant_edu.hardware.calibrate.MIN_TURN_UNITS` units is refused.
"""

from __future__ import annotations

import numpy as np

from realant_edu import robot
from realant_edu.course.check import Exercise, Wrong, WrongAnswer, register
from realant_edu.hardware.calibrate import MIN_TURN_UNITS


def joint_calibration(servo_id: int, units_at_zero: float, units_turned: float) -> robot.JointCalibration:
    """A joint's calibration from its servo's reading at the zero pose and after a positive turn."""
    delta = units_turned - units_at_zero
    if abs(delta) < MIN_TURN_UNITS:
        raise ValueError(f"the servo turned only {delta:+.0f} units (less than {MIN_TURN_UNITS}, about 9 deg): "
                         "turn the joint further and measure again")
    return robot.JointCalibration(servo_id, float(units_at_zero), 1 if delta > 0 else -1)


def _test_calibration(f, rng: np.random.Generator) -> None:
    cases = [(1, 512.0, 614.0), (4, 530.0, 420.0), (7, 300.0, 341.0)]
    cases += [(int(rng.integers(1, 9)), float(rng.uniform(300, 700)), 0.0) for _ in range(3)]
    for k, (sid, zero, turned) in enumerate(cases):
        if k >= 3:
            turned = zero + float(rng.choice([-1, 1]) * rng.uniform(60, 150))
        want = joint_calibration(sid, zero, turned)
        got = f(sid, zero, turned)
        if not isinstance(got, robot.JointCalibration):
            raise Wrong(f"return a robot.JointCalibration(servo_id, offset, direction), got {type(got).__name__}")
        what = f"your calibration for servo {sid} reading {zero:.0f} at zero and {turned:.0f} turned"
        if got.servo_id != sid:
            raise Wrong(f"{what} has servo_id {got.servo_id}, expected {sid}")
        if abs(got.offset - want.offset) > 1e-9:
            hint = ": the offset is the reading AT the zero pose" if abs(got.offset - turned) < 1e-9 else ""
            hint = ": the offset is in register units, the reading itself, not an angle" if not hint and abs(
                got.offset) < 10 else hint
            raise Wrong(f"{what} has offset {got.offset:g}, expected {want.offset:g}{hint}")
        if got.direction != want.direction:
            raise Wrong(f"{what} has direction {got.direction}, expected {want.direction}: the direction is +1 when "
                        "the register grows as the joint turns the positive way, -1 when it shrinks")
    angle = joint_calibration(1, 512.0, 614.0)
    back = robot.Calibration({n: (angle if i == 0 else robot.JointCalibration(i + 1))
                              for i, n in enumerate(robot.JOINT_NAMES)}).units_to_angles(np.r_[614.0, np.full(7, 512.0)])
    assert back[0] > 0  # the library's own conversion agrees: a positive turn reads positive


def _test_too_small(f, rng: np.random.Generator) -> None:
    try:
        got = f(2, 500.0, 510.0)
    except ValueError:
        return
    raise Wrong(f"a turn of only 10 units (about 3 deg) gave {got!r}: raise ValueError instead, asking for a "
                f"bigger turn (at least {MIN_TURN_UNITS} units), since noise could flip the direction")


register(
    Exercise(
        id="l09_joint_calibration",
        title="a joint's zero and direction from two readings",
        reference=joint_calibration,
        tests=[_test_calibration, _test_too_small],
        wrong_answers=[
            WrongAnswer(lambda s, z, t: robot.JointCalibration(s, float(z), 1), "the register grows"),
            WrongAnswer(lambda s, z, t: robot.JointCalibration(s, float(z), 1 if t > z else -1), "raise ValueError"),
        ],
    ),
)
