"""Lesson 01 (the robot): the action mapping, forward kinematics of a leg, standing height.

The reference answers are the contract's own functions in :mod:`realant_edu.robot`.
"""

from __future__ import annotations

import math

import numpy as np

from realant_edu import robot
from realant_edu.course.check import Exercise, Wrong, WrongAnswer, close, register


# -- action -> joint set-points ----------------------------------------------------------
def _test_action_endpoints(f, rng: np.random.Generator) -> None:
    for a, label in ((np.zeros(8), "the zero action"), (np.ones(8), "the all-ones action"),
                     (-np.ones(8), "the all-minus-ones action")):
        want = robot.action_to_joint_targets(a)
        close(f(a.copy()), want, 1e-6, f"your set-points (rad) for {label}", diagnoses=[
            (a * robot.ACTION_HALF, "add the middle of each joint's range (robot.ACTION_MID): "
                                    "the ankle's middle is 35 deg, not 0"),
            (np.rad2deg(want), "that is degrees: the contract's set-points are in radians"),
            (robot.ACTION_MID + a * (robot.JOINT_UPPER - robot.JOINT_LOWER),
             "scale by HALF the range (robot.ACTION_HALF): a = 1 is the top of the range"),
        ])


def _test_action_random(f, rng: np.random.Generator) -> None:
    a = rng.uniform(-1, 1, 8)
    close(f(a.copy()), robot.action_to_joint_targets(a), 1e-6, f"your set-points for action {np.round(a, 3)}")


# -- forward kinematics: one foot tip ----------------------------------------------------
def foot_tip(leg: int, hip: float, ankle: float) -> np.ndarray:
    """Foot tip of leg ``leg`` (0..3 = fl, bl, br, fr) in the body frame, m (reference:
    :func:`realant_edu.robot.leg_points`)."""
    q = np.zeros(robot.NUM_JOINTS)
    q[2 * leg], q[2 * leg + 1] = hip, ankle
    return robot.leg_points(q)[leg, 2]


def _fk_cases(rng: np.random.Generator):
    yield 0, 0.0, 0.0
    yield 1, 0.0, math.radians(90)
    yield 3, math.radians(30), 0.0
    for _ in range(5):
        leg = int(rng.integers(0, 4))
        hip = float(rng.uniform(robot.JOINT_LOWER[0], robot.JOINT_UPPER[0]))
        ankle = float(rng.uniform(robot.JOINT_LOWER[1], robot.JOINT_UPPER[1]))
        yield leg, hip, ankle


def _flip_ankle(leg, hip, ankle):
    p = foot_tip(leg, hip, ankle)
    return np.array([p[0], p[1], -p[2]])


def _test_foot_tip(f, rng: np.random.Generator) -> None:
    for leg, hip, ankle in _fk_cases(rng):
        want = foot_tip(leg, hip, ankle)
        close(f(leg, hip, ankle), want, 1e-3,
              f"your foot tip of leg {robot.LEG_NAMES[leg]} at hip {math.degrees(hip):.1f} deg, "
              f"ankle {math.degrees(ankle):.1f} deg (m)",
              diagnoses=[
                  (_flip_ankle(leg, hip, ankle), "a positive ankle angle moves the foot DOWN (negative z)"),
                  (foot_tip(leg, 0.0, ankle), "the hip turns the whole leg about the body's z axis"),
                  (foot_tip(leg, -hip, ankle), "a positive hip angle is counter-clockwise seen from above"),
                  (foot_tip(leg, hip, ankle) - robot.leg_points(np.zeros(8))[leg, 0],
                   "measure from the torso centre: the hip axis is 0.079 m out along the leg's diagonal"),
              ])


# -- standing height ---------------------------------------------------------------------
def _test_standing_height(f, rng: np.random.Generator) -> None:
    for deg in (68.0, 90.0, float(rng.uniform(20, 90))):
        a = math.radians(deg)
        want = robot.standing_height(a)
        close(f(a), want, 1e-4, f"your tag height standing on ankles at {deg:.1f} deg (m)", diagnoses=[
            (robot.LEG_LENGTH * math.sin(a), "the tag sits above the joint axes: add robot.TRACKED_POINT_HEIGHT"),
            (robot.LEG_LENGTH * math.cos(a) + robot.TRACKED_POINT_HEIGHT,
             "the foot drops by LEG_LENGTH * sin(ankle), not cos"),
            (robot.LEG_LENGTH * math.sin(math.radians(a)) + robot.TRACKED_POINT_HEIGHT,
             "the angle is already in radians"),
        ])


register(
    Exercise(
        id="l01_action_to_targets",
        title="action in [-1, 1] to joint set-points in rad",
        reference=robot.action_to_joint_targets,
        tests=[_test_action_endpoints, _test_action_random],
        wrong_answers=[
            WrongAnswer(lambda a: np.asarray(a) * robot.ACTION_HALF, "ACTION_MID"),
            WrongAnswer(lambda a: np.rad2deg(robot.action_to_joint_targets(a)), "degrees"),
        ],
    ),
    Exercise(
        id="l01_foot_tip",
        title="forward kinematics: a foot tip in the body frame",
        reference=foot_tip,
        tests=[_test_foot_tip],
        wrong_answers=[
            WrongAnswer(_flip_ankle, "moves the foot DOWN"),
            WrongAnswer(lambda leg, hip, ankle: foot_tip(leg, 0.0, ankle), "hip turns the whole leg"),
        ],
        points=2,
    ),
    Exercise(
        id="l01_standing_height",
        title="tag height of the robot standing level",
        reference=robot.standing_height,
        tests=[_test_standing_height],
        wrong_answers=[WrongAnswer(lambda a: robot.LEG_LENGTH * math.sin(a), "TRACKED_POINT_HEIGHT")],
    ),
)
