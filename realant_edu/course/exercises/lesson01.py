"""Lesson 01 (the robot): the action mapping, forward kinematics of a leg and of all four,
standing height.

The reference answers are the contract's own functions in :mod:`realant_edu.robot`.
"""

from __future__ import annotations

import math

import numpy as np

from realant_edu import robot
from realant_edu.course.check import Exercise, Wrong, WrongAnswer, as_array, assert_close, fmt, register


# -- action -> joint set-points ----------------------------------------------------------
def _test_action_endpoints(f, rng: np.random.Generator) -> None:
    for a, label in ((np.zeros(8), "the zero action"), (np.ones(8), "the all-ones action"),
                     (-np.ones(8), "the all-minus-ones action"), (np.tile([1.0, -1.0], 4), "hips +1, ankles -1")):
        want = robot.action_to_joint_targets(a)
        assert_close(f(a.copy()), want, 1e-6, f"your set-points (rad) for {label}", diagnoses=[
            (a * robot.ACTION_HALF, "add the middle of each joint's range (robot.ACTION_MID): "
                                    "the ankle's middle is 35 deg, not 0"),
            (np.rad2deg(want), "that is degrees: the contract's set-points are in radians"),
            (robot.ACTION_MID + a * (robot.JOINT_UPPER - robot.JOINT_LOWER),
             "scale by HALF the range (robot.ACTION_HALF): a = 1 is the top of the range"),
            (robot.ACTION_MID + a, "scale the action by half of each joint's range (robot.ACTION_HALF) first"),
        ])


def _test_action_random(f, rng: np.random.Generator) -> None:
    for _ in range(3):
        a = rng.uniform(-1, 1, 8)
        assert_close(f(a.copy()), robot.action_to_joint_targets(a), 1e-6,
                     f"your set-points for action {np.round(a, 3)}")


def _test_action_unchanged(f, rng: np.random.Generator) -> None:
    """The caller keeps its action (the agent stores it in its replay buffer): no change in place."""
    a = rng.uniform(-1, 1, 8)
    given = a.copy()
    f(given)
    if not np.array_equal(given, a):
        raise Wrong(f"your mapping changed the action it was given, in place (now {fmt(given)}, was {fmt(a)}): "
                    "the caller still needs it (an agent stores its action in the replay buffer); compute a new "
                    "array (q = mid + a * half), no a *= ... or a += ...")


def _in_place(a):
    a *= robot.ACTION_HALF
    a += robot.ACTION_MID
    return a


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
    yield 2, math.radians(-25), math.radians(40)
    yield 0, math.radians(120), math.radians(-60)  # beyond the joint ranges: the geometry still holds
    yield 1, math.radians(-75), math.radians(150)
    for _ in range(4):
        leg = int(rng.integers(0, 4))
        hip = float(rng.uniform(robot.JOINT_LOWER[0], robot.JOINT_UPPER[0]))
        ankle = float(rng.uniform(robot.JOINT_LOWER[1], robot.JOINT_UPPER[1]))
        yield leg, hip, ankle


def _flip_ankle(leg, hip, ankle):
    p = foot_tip(leg, hip, ankle)
    return np.array([p[0], p[1], -p[2]])


def _from_centre(leg, hip, ankle):
    return foot_tip(leg, hip, ankle) - robot.leg_points(np.zeros(8))[leg, 0]


def _whole_leg_tilts(leg, hip, ankle):
    """Tilts the hip link with the ankle, as if the ankle sat at the hip axis."""
    phi = math.radians(robot.LEG_ANGLES_DEG[leg])
    along = np.array([math.cos(phi + hip), math.sin(phi + hip), 0.0])
    reach = robot.HIP_SEGMENT_LENGTH + robot.LEG_LENGTH
    return (robot.HIP_AXIS_RADIUS * np.array([math.cos(phi), math.sin(phi), 0.0])
            + reach * (math.cos(ankle) * along - math.sin(ankle) * np.array([0.0, 0.0, 1.0])))


def _clipped(leg, hip, ankle):
    return foot_tip(leg, float(np.clip(hip, robot.JOINT_LOWER[0], robot.JOINT_UPPER[0])),
                    float(np.clip(ankle, robot.JOINT_LOWER[1], robot.JOINT_UPPER[1])))


def _test_foot_tip(f, rng: np.random.Generator) -> None:
    for leg, hip, ankle in _fk_cases(rng):
        want = foot_tip(leg, hip, ankle)
        assert_close(f(leg, hip, ankle), want, 1e-6,
                     f"your foot tip of leg {robot.LEG_NAMES[leg]} at hip {math.degrees(hip):.1f} deg, "
                     f"ankle {math.degrees(ankle):.1f} deg (m)",
                     diagnoses=[
                  (_flip_ankle(leg, hip, ankle), "a positive ankle angle moves the foot DOWN (negative z)"),
                  (foot_tip(leg, 0.0, ankle), "the hip turns the whole leg about the body's z axis"),
                  (foot_tip(leg, -hip, ankle), "a positive hip angle is counter-clockwise seen from above"),
                  (_from_centre(leg, hip, ankle),
                   "measure from the torso centre: the hip axis is 0.079 m out along the leg's diagonal"),
                  (_whole_leg_tilts(leg, hip, ankle),
                   "the hip link stays level: only the 0.102 m leg beyond the ankle axis tilts"),
                  (_clipped(leg, hip, ankle), "forward kinematics holds for any angle: do not clip to the "
                                              "joint ranges (that is the action mapping's job)"),
                     ])


# -- forward kinematics: all four legs ---------------------------------------------------
def _legs_cases(rng: np.random.Generator):
    yield "legs flat", np.zeros(8)
    yield "the stand pose", robot.standing_joint_angles()
    yield "each leg its own angles", np.radians([10, 20, -15, 45, 30, 60, -35, 80])
    yield "angles beyond the joint ranges", np.radians([60, -40, -90, 120, 0, 180, 45, -30])
    for _ in range(2):
        yield "random angles", rng.uniform(robot.JOINT_LOWER, robot.JOINT_UPPER)


def _hips_first(q):
    """Reads the 8 angles as four hips, then four ankles."""
    q = np.asarray(q, dtype=np.float64)
    return robot.leg_points(np.column_stack([q[:4], q[4:]]).ravel())


def _tip_first(q):
    return robot.leg_points(q)[:, ::-1]


def _same_angles(q):
    return robot.leg_points(np.tile(np.asarray(q, dtype=np.float64)[:2], 4))


def _test_leg_points(f, rng: np.random.Generator) -> None:
    for label, q in _legs_cases(rng):
        want = robot.leg_points(q)
        got = as_array(f(q.copy()), None, f"your leg points for {label}")
        if got.shape != want.shape:
            raise Wrong(f"your leg points have shape {got.shape}, expected {want.shape}: 4 legs (fl, bl, br, fr), "
                        "3 points each (hip axis, ankle axis, foot tip), x y z")
        assert_close(got, want, 1e-6, f"your leg points for {label} (q = {np.round(np.degrees(q), 1)} deg)", diagnoses=[
            (_hips_first(q), "the 8 angles are in action order, leg by leg, hip before ankle: "
                             "leg k has hip q[2k] and ankle q[2k + 1]"),
            (_tip_first(q), "the points go from the body out: hip axis, ankle axis, foot tip"),
            (_same_angles(q), "each leg has its own two angles: leg k's are q[2k] and q[2k + 1]"),
            (want[:, [0, 0, 2]], "the ankle axis is HIP_SEGMENT_LENGTH (0.052 m) beyond the hip axis, along the "
                                 "hip link"),
        ])


# -- standing height ---------------------------------------------------------------------
def _test_standing_height(f, rng: np.random.Generator) -> None:
    for deg in (68.0, 90.0, 10.0, 120.0, float(rng.uniform(20, 90))):
        a = math.radians(deg)
        want = robot.standing_height(a)
        assert_close(f(a), want, 1e-6, f"your tag height standing on ankles at {deg:.1f} deg (m)", diagnoses=[
            (robot.LEG_LENGTH * math.sin(a), "the tag sits above the joint axes: add robot.TRACKED_POINT_HEIGHT"),
            (robot.LEG_LENGTH * math.cos(a) + robot.TRACKED_POINT_HEIGHT,
             "the foot drops by LEG_LENGTH * sin(ankle), not cos"),
            (robot.LEG_LENGTH * math.sin(math.radians(a)) + robot.TRACKED_POINT_HEIGHT,
             "the angle is already in radians"),
            ((robot.LEG_LENGTH + robot.HIP_SEGMENT_LENGTH) * math.sin(a) + robot.TRACKED_POINT_HEIGHT,
             "only the leg beyond the ankle axis tilts: the hip link is level"),
        ])


register(
    Exercise(
        id="l01_action_to_targets",
        title="action in [-1, 1] to joint set-points in rad",
        reference=robot.action_to_joint_targets,
        tests=[_test_action_endpoints, _test_action_random, _test_action_unchanged],
        wrong_answers=[
            WrongAnswer(lambda a: np.asarray(a) * robot.ACTION_HALF, "ACTION_MID"),
            WrongAnswer(_in_place, "changed the action it was given, in place"),
            WrongAnswer(lambda a: np.rad2deg(robot.action_to_joint_targets(a)), "degrees"),
            WrongAnswer(lambda a: robot.ACTION_MID + np.asarray(a) * (robot.JOINT_UPPER - robot.JOINT_LOWER),
                        "HALF the range"),
        ],
    ),
    Exercise(
        id="l01_foot_tip",
        title="forward kinematics: a foot tip in the body frame",
        reference=foot_tip,
        forbidden=[robot.leg_points],
        tests=[_test_foot_tip],
        wrong_answers=[
            WrongAnswer(_flip_ankle, "moves the foot DOWN"),
            WrongAnswer(lambda leg, hip, ankle: foot_tip(leg, 0.0, ankle), "hip turns the whole leg"),
            WrongAnswer(_from_centre, "measure from the torso centre"),
            WrongAnswer(_whole_leg_tilts, "hip link stays level"),
            WrongAnswer(_clipped, "do not clip"),
        ],
        points=2,
    ),
    Exercise(
        id="l01_leg_points",
        title="forward kinematics of all four legs",
        reference=robot.leg_points,
        tests=[_test_leg_points],
        wrong_answers=[
            WrongAnswer(_hips_first, "hip before ankle"),
            WrongAnswer(_tip_first, "from the body out"),
            WrongAnswer(_same_angles, "its own two angles"),
        ],
        points=2,
    ),
    Exercise(
        id="l01_standing_height",
        title="tag height of the robot standing level",
        reference=robot.standing_height,
        tests=[_test_standing_height],
        wrong_answers=[
            WrongAnswer(lambda a: robot.LEG_LENGTH * math.sin(a), "TRACKED_POINT_HEIGHT"),
            WrongAnswer(lambda a: robot.LEG_LENGTH * math.cos(a) + robot.TRACKED_POINT_HEIGHT, "not cos"),
        ],
    ),
)
