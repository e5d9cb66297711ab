"""The four rewards on hand-built frames."""

import math

import numpy as np
import pytest

from realant_edu import robot
from realant_edu.tasks import STAND_GOAL_Z, make_task


def frame(vx=0.0, z=0.05, yaw=0.0):
    f = np.zeros(robot.OBS_FRAME_SIZE)
    f[0], f[robot.OBS_Z] = vx, z
    f[robot.OBS_SIN_RPY] = [0, 0, math.sin(yaw)]
    f[robot.OBS_COS_RPY] = [1, 1, math.cos(yaw)]
    return f


def test_walk_stand_sleep():
    r, terms = make_task("walk").reward(frame(vx=0.06))
    assert r == pytest.approx(0.06) and terms == {"forward_velocity": pytest.approx(0.06)}
    assert make_task("stand").reward(frame(z=STAND_GOAL_Z))[0] == 0.0
    assert make_task("stand").reward(frame(z=0.048))[0] == pytest.approx(-(0.072**2))
    assert make_task("sleep").reward(frame(z=0.1))[0] == pytest.approx(-0.01)
    assert make_task("sleep").start == "standing" and make_task("walk").start == "lying"


@pytest.mark.parametrize(
    "start, now, distance",
    [
        (0.0, 0.0, math.pi),
        (0.0, math.pi - 0.1, 0.1),
        (0.0, -math.pi + 0.1, 0.1),  # across the +-pi wrap: 180 deg + 0.1 rad the other way
        (3.0, -0.2, abs(math.remainder(-0.2 - 3.0 - math.pi, 2 * math.pi))),
        (1.0, 1.0 + math.pi, 0.0),
    ],
)
def test_turn_reward_across_the_wrap(start, now, distance):
    task = make_task("turn")
    task.reset(frame(yaw=start))
    r, terms = task.reward(frame(yaw=now))
    assert terms["angular_distance"] == pytest.approx(distance, abs=1e-9)
    assert r == pytest.approx(-(distance**2), abs=1e-9)


def test_unknown_task():
    with pytest.raises(ValueError, match=r"unknown task 'fly'; tasks are \['sleep', 'stand', 'turn', 'walk'\]"):
        make_task("fly")
