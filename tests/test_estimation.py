"""The estimator: Euler conversion, differentiator, low-pass, outlier filter, frames."""

import math

import numpy as np
import pytest

from realant_edu import estimation as E
from realant_edu import robot


def test_pure_yaw_reads_as_yaw_from_matrix_and_both_quaternion_orders():
    yaw = math.radians(30)
    R = E.matrix_from_rpy(0, 0, yaw)
    np.testing.assert_allclose(E.rpy_from_matrix(R), [0, 0, 0.5236], atol=1e-4)
    wxyz = [math.cos(yaw / 2), 0, 0, math.sin(yaw / 2)]
    xyzw = [0, 0, math.sin(yaw / 2), math.cos(yaw / 2)]
    np.testing.assert_allclose(E.rpy_from_quat_wxyz(wxyz), [0, 0, yaw], atol=1e-12)
    np.testing.assert_allclose(E.rpy_from_quat_xyzw(xyzw), [0, 0, yaw], atol=1e-12)


def test_euler_order_is_intrinsic_zyx():
    rng = np.random.default_rng(0)
    for _ in range(50):
        rpy = rng.uniform([-math.pi, -1.5, -math.pi], [math.pi, 1.5, math.pi])
        R = E.matrix_from_rpy(*rpy)
        Rx = E.matrix_from_rpy(rpy[0], 0, 0)
        Ry = E.matrix_from_rpy(0, rpy[1], 0)
        Rz = E.matrix_from_rpy(0, 0, rpy[2])
        np.testing.assert_allclose(R, Rz @ Ry @ Rx, atol=1e-12)
        np.testing.assert_allclose(E.rpy_from_matrix(R), rpy, atol=1e-9)
    # a small positive pitch tips the nose (body x) down: x axis gets a negative world z
    assert E.matrix_from_rpy(0, 0.1, 0)[2, 0] < 0
    with pytest.raises(ValueError, match=r"shape \(3, 3\)"):
        E.rpy_from_matrix(np.eye(4))


def test_holoborodko_coefficients():
    np.testing.assert_allclose(E.holoborodko_coefficients(5) * 8, [-1, -2, 0, 2, 1])
    np.testing.assert_allclose(E.holoborodko_coefficients(7) * 32, [-1, -4, -5, 0, 5, 4, 1])
    for n in (3, 5, 7, 9, 11):  # every length differentiates a ramp exactly
        w = E.holoborodko_coefficients(n)
        assert w @ np.arange(n) == pytest.approx(1.0)
    with pytest.raises(ValueError, match="odd and >= 3, got 4"):
        E.holoborodko_coefficients(4)


def test_differentiator_on_ramp_and_sine_and_its_delay():
    dt = robot.CONTROL_DT
    d = E.HoloborodkoDifferentiator(5)
    assert d.delay_samples == 2
    for i in range(8):
        v = d.update(i * dt, [0.3 * i * dt])
    assert v[0] == pytest.approx(0.3)
    # on a slow sine the estimate equals the true derivative delay_samples ago, not now
    f, d = 0.5, E.HoloborodkoDifferentiator(5)
    errs_delayed, errs_now = [], []
    for i in range(200):
        t = i * dt
        v = d.update(t, [math.sin(2 * math.pi * f * t)])[0]
        if i > 10:
            errs_delayed.append(v - 2 * math.pi * f * math.cos(2 * math.pi * f * (t - 2 * dt)))
            errs_now.append(v - 2 * math.pi * f * math.cos(2 * math.pi * f * t))
    assert np.abs(errs_delayed).max() < 0.02 * 2 * math.pi * f
    assert np.abs(errs_now).max() > 5 * np.abs(errs_delayed).max()


def test_estimator_beats_plain_difference_on_noisy_walk():
    """A robot moving at 0.06 m/s seen with 1 cm noise: smoother than a 2-point difference."""
    rng = np.random.default_rng(1)
    dt, v_true = robot.CONTROL_DT, 0.06
    est = E.PoseEstimator()
    est.reset(0.0, np.array([0, 0, 0.1]), np.eye(3))
    prev, plain, smooth = None, [], []
    for i in range(1, 400):
        x = v_true * i * dt + rng.normal(0, 0.01)
        body = est.update(i * dt, np.array([x, 0, 0.1]), np.eye(3))
        if prev is not None and i > 10:
            plain.append((x - prev) / dt - v_true)
            smooth.append(body[0] - v_true)
        prev = x
    rms_plain, rms_smooth = np.sqrt(np.mean(np.square(plain))), np.sqrt(np.mean(np.square(smooth)))
    # theory: plain sigma*sqrt(2)/dt = 0.28 m/s, Holoborodko N=5 sigma*sqrt(10)/(8 dt) = 0.079 m/s
    assert rms_smooth < 0.4 * rms_plain
    assert abs(np.mean(smooth)) < 0.01


def test_low_pass_step_response():
    lp = E.LowPass(time_constant=0.1)
    lp.reset(0.0, 0.0)
    y = [lp.update(i * 0.001, 1.0) for i in range(1, 101)]  # one time constant at 1 kHz
    assert y[-1] == pytest.approx(1 - math.exp(-1), abs=0.01)
    assert E.LowPass(0.0).update(0.0, 3.0) == 3.0
    with pytest.raises(ValueError, match="time_constant"):
        E.LowPass(-1)


def test_outlier_filter_rejects_jumps_and_floor_and_relocks():
    dt = robot.CONTROL_DT
    f = E.OutlierFilter(relock_after=3)
    f.reset(0.0, np.zeros(3), np.zeros(3))
    assert f.check(dt, np.array([0.01, 0, 0]), np.zeros(3)) is None
    assert "jumped 0.300 m in 0.050 s" in f.check(2 * dt, np.array([0.31, 0, 0]), np.zeros(3))
    assert "below the floor" in f.check(2 * dt, np.array([0, 0, -0.2]), np.zeros(3))
    assert "orientation jumped 60.0 deg" in f.check(2 * dt, np.zeros(3), np.array([0, 0, math.radians(60)]))
    # limits are rates: the same 0.3 m is plausible over half a second
    f.reset(0.0, np.zeros(3), np.zeros(3))
    assert f.check(0.5, np.array([0.3, 0, 0]), np.zeros(3)) is None
    # a fast spin (7 rad/s: 20 deg a step) is the robot, not an outlier
    f.reset(0.0, np.zeros(3), np.zeros(3))
    assert f.check(dt, np.zeros(3), np.array([0, 0, 7 * dt])) is None
    # a turn through the +-pi wrap is a small turn, not a jump
    f.reset(0.0, np.zeros(3), np.array([0, 0, math.pi - 0.05]))
    assert f.check(dt, np.zeros(3), np.array([0, 0, -math.pi + 0.05])) is None
    for k in range(3):
        assert f.check((2 + k) * dt, np.array([0.5, 0, 0]), np.zeros(3)) is not None
    # after 3 rejections in a row the next sample re-locks the filter
    assert f.check(5 * dt, np.array([0.5, 0, 0]), np.zeros(3)) is None
    assert f.rejected == 3  # counted since the last reset


def test_pose_estimator_gaps_outliers_and_yaw_unwrap():
    est = E.PoseEstimator()
    dt, rate = robot.CONTROL_DT, 1.0  # rad/s, turning through the +-pi wrap
    est.reset(0.0, np.zeros(3), E.matrix_from_rpy(0, 0, 3.0))
    for i in range(1, 20):
        yaw = E.wrap_angle(3.0 + rate * i * dt)
        body = est.update(i * dt, np.zeros(3), E.matrix_from_rpy(0, 0, yaw))
    assert body[robot.OBS_RPY_RATE][2] == pytest.approx(rate, abs=1e-6)
    assert math.atan2(body[6], body[9]) == pytest.approx(E.wrap_angle(3.0 + rate * 19 * dt))
    before = body.copy()
    np.testing.assert_array_equal(est.update(1.0, None, None), before)
    np.testing.assert_array_equal(est.update(1.05, np.array([1.0, 0, 0]), np.eye(3)), before)
    assert est.gaps == 1 and est.outliers == 1 and "jumped" in est.last_rejection


def test_build_frame_layout():
    body = np.arange(13.0)
    frame = E.build_frame(body, np.full(8, 20.0), np.full(8, 30.0))
    assert frame.shape == (29,)
    np.testing.assert_array_equal(frame[:13], body)
    assert frame[robot.OBS_JOINT_POS][0] == 20 and frame[robot.OBS_JOINT_VEL][-1] == 30
