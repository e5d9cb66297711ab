"""The scripted sine trot walks forward, and `realant gait` reports it."""

from __future__ import annotations

import math

import numpy as np
import pytest

from realant_edu import robot
from realant_edu.gait import GaitParams, gait_action, gait_joint_targets, run_gait
from realant_edu.sim.mujoco_backend import MujocoBackend


def test_gait_actions_are_in_range_and_periodic():
    p = GaitParams()
    for t in np.linspace(0, 2, 41):
        a = gait_action(t, p)
        assert a.shape == (8,) and np.all(np.abs(a) <= 1.0)
    np.testing.assert_allclose(gait_joint_targets(0.1, p), gait_joint_targets(0.1 + 1 / p.frequency, p), atol=1e-12)
    # Diagonal pairs move together: fl with br (mirrored hips), bl with fr.
    q = gait_joint_targets(0.13, p)
    assert q[0] == pytest.approx(-q[4]) and q[2] == pytest.approx(-q[6])
    assert q[1] == pytest.approx(q[5]) and q[3] == pytest.approx(q[7])


def test_gait_walks_forward_on_mujoco():
    result = run_gait(MujocoBackend(), seconds=4.0)
    assert result.distance > 0.4  # measured about 0.2 m/s
    assert abs(result.lateral) < 0.2 * result.distance
    assert abs(math.degrees(result.yaw)) < 20.0
    assert result.positions[:, 2].min() > 0.08  # it walks on its feet, not on its belly


def test_backward_phase_walks_backward():
    result = run_gait(MujocoBackend(), seconds=3.0, params=GaitParams(ankle_lag=-90.0))
    assert result.distance < -0.2


def test_gait_command_prints_speed(capsys):
    from realant_edu.cli import main

    assert main(["gait", "--backend", "mujoco", "--seconds", "1"]) == 0
    out = capsys.readouterr().out
    assert "forward speed" in out and "m/s" in out


def test_bad_gait_params():
    with pytest.raises(ValueError, match="frequency"):
        GaitParams(frequency=0.0)
    with pytest.raises(ValueError, match="seconds"):
        run_gait(MujocoBackend(), seconds=0.0)
    assert robot.NUM_JOINTS == 8


def test_gait_command_bad_input_is_a_clear_error(capsys):
    from realant_edu.cli import main

    assert main(["gait", "--seconds", "0"]) == 2
    assert "--seconds must be positive, got 0.0" in capsys.readouterr().err
    assert main(["gait", "--friction", "-1"]) == 2
    assert "friction must be a positive number, got -1.0" in capsys.readouterr().err
