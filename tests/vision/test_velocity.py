"""Pixels -> pose -> velocity: the tracker's samples through the lead's estimator."""

import math

import numpy as np
import pytest

from realant_edu.estimation import HoloborodkoDifferentiator, PoseEstimator
from realant_edu.robot import CONTROL_DT, OBS_VELOCITY
from realant_edu.vision.pipeline import TrackingPipeline
from realant_edu.vision.scene import rotation_from_rpy
from realant_edu.vision.synthetic import SyntheticCamera
from realant_edu.vision.tracker import PoseTracker, TrackerConfig

from .scenes import BOARD


def _trajectory(t):
    """A robot walking forward with a sway: position (m) and velocity (m/s)."""
    x = -0.2 + 0.15 * t + 0.04 * math.sin(2.0 * t)
    y = -0.05 + 0.05 * math.sin(1.3 * t)
    z = 0.11 + 0.01 * math.sin(3.0 * t)
    v = (0.15 + 0.08 * math.cos(2.0 * t), 0.065 * math.cos(1.3 * t), 0.03 * math.cos(3.0 * t))
    return np.array([x, y, z]), np.array(v)


def test_velocity_from_pixels_beats_the_plain_difference(joint_angles):
    rng = np.random.default_rng(11)
    camera = SyntheticCamera(board=BOARD, rng=rng)
    pipeline = TrackingPipeline(PoseTracker(camera.calibration, TrackerConfig(board=BOARD)), PoseEstimator())
    n, dt = 80, CONTROL_DT
    pose_noise = 0.002  # m, on top of the tracker's own pixel noise (vibration, a wobbly tag)
    est, plain, true_v, true_v_mid = [], [], [], []
    last = None
    delay = pipeline.estimator.differentiator.delay_samples
    for k in range(n):
        t = k * dt
        p, _ = _trajectory(t)
        R = rotation_from_rpy(0.02 * math.sin(t), 0.0, 0.3 * t)
        image = camera.render(p + rng.normal(0, pose_noise, 3), R, joint_angles)
        result, body = pipeline.step(image, t)
        assert result.sample.ok, result.reason
        if last is not None and k >= 10:
            est.append(body[OBS_VELOCITY])
            plain.append((result.sample.position - last) / dt)
            true_v.append(_trajectory(t - delay * dt)[1])  # each estimate against its own delay
            true_v_mid.append(_trajectory(t - dt / 2)[1])
        last = result.sample.position
    rms_est = np.sqrt(np.mean((np.array(est) - true_v) ** 2))
    rms_plain = np.sqrt(np.mean((np.array(plain) - true_v_mid) ** 2))
    print(f"velocity RMS error: differentiator {rms_est:.4f} m/s, plain difference {rms_plain:.4f} m/s")
    assert rms_est < 0.6 * rms_plain, (rms_est, rms_plain)
    assert rms_est < 0.05  # m/s


def test_differentiator_delay_is_as_documented():
    """On a smooth signal its estimate is the true derivative (n - 1) / 2 samples back."""
    diff = HoloborodkoDifferentiator(5, size=1)
    dt = CONTROL_DT
    times = np.arange(60) * dt
    est = np.array([diff.update(t, [math.sin(1.5 * t)])[0] for t in times])[10:]
    lags = np.linspace(0, 4, 81)
    errors = [np.sqrt(np.mean((est - 1.5 * np.cos(1.5 * (times[10:] - lag * dt))) ** 2)) for lag in lags]
    assert lags[int(np.argmin(errors))] == pytest.approx(diff.delay_samples, abs=0.05)
    assert diff.delay_samples == 2.0
