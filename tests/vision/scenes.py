"""Shared scene for the vision tests: a synthetic 1280x720 camera 0.85 m above the floor."""

import math

import numpy as np

from realant_edu.robot import LYING_HEIGHT
from realant_edu.vision.scene import BoardPlacement, rotation_from_rpy

# the floor board beside the robot's path; 3 mm card under it
BOARD = BoardPlacement(x=0.20, y=0.33, yaw=0.0, thickness=0.003)


def random_poses(rng: np.random.Generator, n: int, max_tilt_deg: float = 8.0):
    """Poses spread over the tracking area: x -0.25..0.55 m, y -0.2..0.15 m, any yaw."""
    out = []
    for _ in range(n):
        p = np.array([rng.uniform(-0.25, 0.55), rng.uniform(-0.20, 0.15), rng.uniform(LYING_HEIGHT, 0.13)])
        tilt = np.radians(rng.uniform(-max_tilt_deg, max_tilt_deg, 2))
        R = rotation_from_rpy(tilt[0], tilt[1], rng.uniform(-math.pi, math.pi))
        out.append((p, R))
    return out

