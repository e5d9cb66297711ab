"""Lesson 05 (the simulator): reading observations, and measuring the env's latency.

``l05_yaw_of_frame``'s reference is the library's :func:`realant_edu.estimation.yaw_of_frame`;
the other two are small analysis tools of the lesson (they are not library pieces).
"""

from __future__ import annotations

import math

import numpy as np

from realant_edu import robot
from realant_edu.course.check import Exercise, Wrong, WrongAnswer, as_array, close, register
from realant_edu.estimation import yaw_of_frame


def newest_frame(obs) -> np.ndarray:
    """The newest 29-value frame of a stacked observation (frames are stacked oldest first)."""
    obs = np.asarray(obs)
    return obs[-robot.OBS_FRAME_SIZE:]


def _stacked(rng: np.random.Generator, stack: int) -> np.ndarray:
    frames = [np.full(robot.OBS_FRAME_SIZE, float(k)) + rng.normal(0, 0.01, robot.OBS_FRAME_SIZE)
              for k in range(stack)]
    return np.concatenate(frames)


def _test_newest_frame(f, rng: np.random.Generator) -> None:
    for stack in (4, 1, 3):
        obs = _stacked(rng, stack)
        want = newest_frame(obs)
        got = as_array(f(obs.copy()), None, f"your newest frame of a {stack}-frame observation")
        if got.shape != want.shape:
            raise Wrong(f"your newest frame has shape {got.shape}, expected {want.shape}: a frame has "
                        f"{robot.OBS_FRAME_SIZE} values (robot.OBS_FRAME_SIZE), whatever the stack")
        close(got, want, 0, f"your newest frame of a {stack}-frame observation", diagnoses=[
            (obs[:robot.OBS_FRAME_SIZE], "frames are stacked OLDEST first: the newest is at the end"),
        ])


def _test_yaw_of_frame(f, rng: np.random.Generator) -> None:
    for yaw in (0.0, math.radians(30), math.radians(150), math.radians(-120), float(rng.uniform(-math.pi, math.pi))):
        frame = rng.normal(0, 0.1, robot.OBS_FRAME_SIZE)
        frame[robot.OBS_SIN_RPY] = np.sin([0.05, -0.02, yaw])
        frame[robot.OBS_COS_RPY] = np.cos([0.05, -0.02, yaw])
        want = yaw_of_frame(frame)
        close(f(frame.copy()), want, 1e-9, f"your yaw for a frame at {math.degrees(yaw):.1f} deg (rad)", diagnoses=[
            (math.asin(math.sin(yaw)), "asin(sin(yaw)) loses the quadrant beyond +-90 deg: use atan2(sin, cos)"),
            (math.atan2(math.sin(0.05), math.cos(0.05)), "that is the roll: yaw is the THIRD of the sin/cos values"),
        ])


def best_lag(observed, truth, max_lag: int = 10) -> int:
    """The delay (in samples, >= 0) at which ``observed`` matches ``truth`` best:
    argmin over L of mean((observed[k] - truth[k - L])^2)."""
    observed, truth = np.asarray(observed, float), np.asarray(truth, float)
    errs = [np.mean((observed[L:] - truth[:truth.size - L]) ** 2) for L in range(max_lag + 1)]
    return int(np.argmin(errs))


def _test_best_lag(f, rng: np.random.Generator) -> None:
    t = np.arange(120) * robot.CONTROL_DT
    for lag in (0, 2, 3, int(rng.integers(1, 8))):
        truth = 0.08 + 0.03 * np.sin(2 * np.pi * 0.7 * t) + 0.01 * np.sin(2 * np.pi * 1.9 * t + 1.0)
        observed = np.r_[np.full(lag, truth[0]), truth[:truth.size - lag]] + rng.normal(0, 0.002, t.size)
        got = f(observed.copy(), truth.copy())
        if got is None:
            raise Wrong("your lag is None: did you forget to `return` it?")
        if int(got) != got:
            raise Wrong(f"your lag should be a whole number of samples, got {got!r}")
        if int(got) == lag:
            continue
        hint = ""
        if int(got) in (-lag, 0):
            hint = (": the observation is LATE, so observed[k] matches truth[k - L]: try L = 0, 1, 2, ... "
                    "and return the best L (>= 0)")
        raise Wrong(f"your lag for a signal delayed by {lag} samples is {got}, expected {lag}{hint}")


def _early_lag(observed, truth, max_lag=10):
    observed, truth = np.asarray(observed, float), np.asarray(truth, float)
    errs = [np.mean((observed[:observed.size - L] - truth[L:]) ** 2) for L in range(max_lag + 1)]
    return -int(np.argmin(errs))


register(
    Exercise(
        id="l05_newest_frame",
        title="the newest frame of a stacked observation",
        reference=newest_frame,
        tests=[_test_newest_frame],
        wrong_answers=[WrongAnswer(lambda obs: np.asarray(obs)[:robot.OBS_FRAME_SIZE], "OLDEST first"),
                       WrongAnswer(lambda obs: np.asarray(obs)[-29 * 4:], "whatever the stack")],
    ),
    Exercise(
        id="l05_yaw_of_frame",
        title="the yaw of a frame from its sin and cos",
        reference=yaw_of_frame,
        tests=[_test_yaw_of_frame],
        wrong_answers=[WrongAnswer(lambda fr: math.asin(fr[robot.OBS_SIN_RPY][2]), "loses the quadrant")],
    ),
    Exercise(
        id="l05_best_lag",
        title="measure a delay between two signals",
        reference=best_lag,
        tests=[_test_best_lag],
        wrong_answers=[WrongAnswer(_early_lag, "the observation is LATE")],
    ),
)
