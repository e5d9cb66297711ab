"""Lesson 06 (tasks and rewards): the stand and turn rewards, and the scripted sine trot.

References are the library's: :mod:`realant_edu.tasks` and :func:`realant_edu.gait.gait_joint_targets`.
"""

from __future__ import annotations

import math

import numpy as np

from realant_edu import robot
from realant_edu.course.check import Exercise, Wrong, WrongAnswer, close, register
from realant_edu.estimation import wrap_angle
from realant_edu.gait import HIP_BACKWARD_SIGN, GaitParams, gait_joint_targets
from realant_edu.tasks import STAND_GOAL_Z, Stand, Turn


def _frame(z: float = 0.05, yaw: float = 0.0, rng: np.random.Generator | None = None) -> np.ndarray:
    frame = np.zeros(robot.OBS_FRAME_SIZE) if rng is None else rng.normal(0, 0.05, robot.OBS_FRAME_SIZE)
    frame[robot.OBS_Z] = z
    frame[robot.OBS_SIN_RPY] = np.sin([0.0, 0.0, yaw])
    frame[robot.OBS_COS_RPY] = np.cos([0.0, 0.0, yaw])
    return frame


# -- stand -------------------------------------------------------------------------------
def stand_reward(frame: np.ndarray) -> float:
    """The stand task's reward for one frame (library: :class:`realant_edu.tasks.Stand`)."""
    return Stand().reward(frame)[0]


def _test_stand(f, rng: np.random.Generator) -> None:
    for z in (robot.LYING_HEIGHT, STAND_GOAL_Z, 0.15, float(rng.uniform(0.0, 0.2))):
        frame = _frame(z, rng=rng)
        want = stand_reward(frame)
        close(f(frame.copy()), want, 1e-12, f"your stand reward at z = {z:.4f} m", diagnoses=[
            (-want, "a reward is larger when better: -(z - 0.12)^2 is at most 0, at the goal"),
            (-abs(z - STAND_GOAL_Z), "square the height error"),
            ((z - STAND_GOAL_Z) ** 2, "a reward is larger when better: take MINUS the squared error"),
            (-(frame[2] - STAND_GOAL_Z) ** 2, "z is at index robot.OBS_Z (3); index 2 is the vertical velocity"),
        ])


# -- turn --------------------------------------------------------------------------------
def turn_reward(yaw: float, start_yaw: float) -> float:
    """The turn task's reward at ``yaw`` for an episode that started at ``start_yaw`` (rad)."""
    task = Turn()
    task.reset(_frame(yaw=start_yaw))
    return task.reward(_frame(yaw=yaw))[0]


def _no_wrap(yaw, start_yaw):
    return -((yaw - start_yaw) - math.pi) ** 2


def _test_turn(f, rng: np.random.Generator) -> None:
    cases = [(0.0, 0.0), (math.pi, 0.0), (math.radians(-170), 0.0), (math.radians(100), math.radians(-100)),
             (float(rng.uniform(-math.pi, math.pi)), float(rng.uniform(-math.pi, math.pi)))]
    for yaw, start in cases:
        want = turn_reward(yaw, start)
        close(f(yaw, start), want, 1e-9,
              f"your turn reward at yaw {math.degrees(yaw):.0f} deg after starting at {math.degrees(start):.0f} deg",
              diagnoses=[
                  (_no_wrap(yaw, start), "wrap angles to [-pi, pi) (estimation.wrap_angle): -170 deg is only 10 deg "
                                         "from a half turn"),
                  (-wrap_angle(yaw - start) ** 2, "the goal is a HALF turn: measure the distance from pi"),
                  (abs(wrap_angle(wrap_angle(yaw - start) - math.pi)), "the reward is MINUS the distance squared"),
              ])


# -- the sine trot -----------------------------------------------------------------------
def _test_gait(f, rng: np.random.Generator) -> None:
    p = GaitParams()
    for t in (0.0, 0.1, 1 / 6, float(rng.uniform(0, 5)), float(rng.uniform(0, 5))):
        want = gait_joint_targets(t, p)
        got = f(t)
        same_sign = want.copy()
        same_sign[robot.HIP_INDICES] = np.abs(HIP_BACKWARD_SIGN) * math.radians(p.hip_amplitude) * np.sin(
            2 * math.pi * p.frequency * t + np.radians([0.0, p.pair_offset, 0.0, p.pair_offset]))
        no_pairs = gait_joint_targets(t, GaitParams(pair_offset=0.0))
        close(got, want, 1e-6, f"your gait set-points at t = {t:.3f} s (rad)", diagnoses=[
            (same_sign, "a positive hip moves the LEFT feet backward and the RIGHT feet forward: "
                        "multiply by HIP_BACKWARD_SIGN (+1 fl, bl; -1 br, fr)"),
            (no_pairs, "the BL and FR legs run half a cycle (pair_offset, 180 deg) after FL and BR"),
            (np.degrees(want), "return radians"),
        ])


register(
    Exercise(
        id="l06_stand_reward",
        title="the stand task's reward",
        reference=stand_reward,
        tests=[_test_stand],
        wrong_answers=[WrongAnswer(lambda fr: -abs(fr[robot.OBS_Z] - 0.12), "square the height error"),
                       WrongAnswer(lambda fr: -(fr[2] - 0.12) ** 2, "robot.OBS_Z")],
    ),
    Exercise(
        id="l06_turn_reward",
        title="the turn task's reward",
        reference=turn_reward,
        tests=[_test_turn],
        wrong_answers=[WrongAnswer(_no_wrap, "wrap angles")],
        points=2,
    ),
    Exercise(
        id="l06_gait",
        title="the scripted sine trot",
        reference=lambda t: gait_joint_targets(t),
        tests=[_test_gait],
        wrong_answers=[WrongAnswer(lambda t: gait_joint_targets(t, GaitParams(pair_offset=0.0)), "half a cycle")],
        points=2,
    ),
)
