"""Shared fixtures for the viewer tests: a short synthetic episode and pixel helpers."""

from __future__ import annotations

import numpy as np
import pytest

from realant_edu import robot as R
from realant_edu.viz.episode import EpisodeLog


def _rot_z(yaw: float) -> np.ndarray:
    c, s = np.cos(yaw), np.sin(yaw)
    return np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])


@pytest.fixture
def scripted_log() -> EpisodeLog:
    """3 s: the robot stands up from lying flat while turning and sliding forward; hips swing."""
    t = np.arange(61) * R.CONTROL_DT
    q = np.zeros((len(t), R.NUM_JOINTS))
    ankle = np.deg2rad(R.STAND_ANKLE_DEG) * np.clip(t / 2.0, 0.0, 1.0)
    q[:, R.ANKLE_INDICES] = ankle[:, None]
    q[:, R.HIP_INDICES] = np.deg2rad(30) * np.sin(2 * np.pi * t / 1.5)[:, None]
    position = np.zeros((len(t), 3))
    position[:, 0] = 0.05 * t
    position[:, 2] = [max(R.standing_height(a), R.LYING_HEIGHT) for a in ankle]
    rotation = np.array([_rot_z(0.4 * ti) for ti in t])
    target = q.copy()
    target[1:] = q[:-1] + 0.05
    obs = np.zeros((len(t), R.OBS_FRAME_SIZE))
    obs[:, R.OBS_Z] = position[:, 2] + 0.002
    obs[:, R.OBS_SIN_RPY] = np.stack([np.zeros_like(t), np.zeros_like(t), np.sin(0.4 * t)], 1)
    obs[:, R.OBS_COS_RPY] = np.stack([np.ones_like(t), np.ones_like(t), np.cos(0.4 * t)], 1)
    obs[:, R.OBS_VELOCITY] = [0.05, 0.0, 0.0]
    visible = np.ones(len(t))
    visible[20:25] = 0
    return EpisodeLog(t, position, rotation, q, joint_target=target, observation=obs,
                      velocity_true=np.tile([0.05, 0.0, 0.0], (len(t), 1)), tag_visible=visible,
                      temperature=30 + np.outer(t, np.arange(1, 9)) * 0.5, reward=np.r_[np.nan, np.full(60, 0.05)],
                      meta={"backend": "scripted"})


