"""Where things are: the floor board in the world, the camera above it (rigid transforms).

A pose ``(R, t)`` maps points of a child frame into its parent: ``p_parent = R @ p_child + t``.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np


@dataclass(frozen=True)
class BoardPlacement:
    """The floor reference board's frame in the world frame (a calibration of the set-up).

    On the real robot the board's frame IS the world (all zeros) except ``thickness``: the
    board's printed surface is that high above the floor (paper: ~0; glued on 3 mm card:
    0.003), and observation z is measured from the floor. A virtual robot may put the board
    beside the robot's start (the sim's origin) with ``x``, ``y``, ``yaw``.
    """

    x: float = 0.0
    y: float = 0.0
    yaw: float = 0.0  # rad about world z
    thickness: float = 0.0  # m, board surface above the floor

    def to_world(self) -> tuple[np.ndarray, np.ndarray]:
        """(R, t) of the board frame in the world."""
        c, s = math.cos(self.yaw), math.sin(self.yaw)
        return np.array([[c, -s, 0], [s, c, 0], [0, 0, 1.0]]), np.array([self.x, self.y, self.thickness])


VIRTUAL_BOARD = BoardPlacement(x=0.20, y=0.33)
"""Where the synthetic scene puts the floor board: beside the robot's start at the sim's origin."""


@dataclass(frozen=True)
class CameraPlacement:
    """A camera looking from ``position`` at ``target`` (world, m); ``up`` is the world direction
    that appears towards the top of the image (default +y: the robot walks left to right).

    The default hangs 0.85 m above the floor, tilted about 16 deg: at 1280x720 with a Brio's
    field of view it sees the floor from y = -0.33 m (x -0.45..0.85 m, near edge) to y = 0.56 m
    (x -0.67..1.07 m, far edge): a robot walking along +x from the origin stays in view ~0.8 m.
    """

    position: tuple[float, float, float] = (0.20, -0.20, 0.85)
    target: tuple[float, float, float] = (0.20, 0.05, 0.0)
    up: tuple[float, float, float] = (0.0, 1.0, 0.0)

    def to_world(self) -> tuple[np.ndarray, np.ndarray]:
        """(R, t) of the OpenCV camera frame (x right, y down, z forward) in the world."""
        eye = np.asarray(self.position, dtype=np.float64)
        z = np.asarray(self.target, dtype=np.float64) - eye
        z /= np.linalg.norm(z)
        up = np.asarray(self.up, dtype=np.float64)
        y = -(up - up.dot(z) * z)
        norm = np.linalg.norm(y)
        if norm < 1e-6:
            raise ValueError(f"camera 'up' {self.up} is parallel to the viewing direction; pick another")
        y /= norm
        x = np.cross(y, z)
        return np.stack([x, y, z], axis=1), eye


def invert(R: np.ndarray, t: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """The inverse of the rigid transform (R, t)."""
    return R.T, -R.T @ t


def compose(a: tuple[np.ndarray, np.ndarray], b: tuple[np.ndarray, np.ndarray]) -> tuple[np.ndarray, np.ndarray]:
    """a ∘ b: first b, then a (frames chained parent <- a <- b)."""
    return a[0] @ b[0], a[0] @ b[1] + a[1]


def rotation_angle(R_a: np.ndarray, R_b: np.ndarray) -> float:
    """Angle (rad) of the rotation between two rotation matrices."""
    c = (np.trace(R_a.T @ R_b) - 1) / 2
    return float(math.acos(max(-1.0, min(1.0, c))))


def rotation_from_rpy(roll: float, pitch: float, yaw: float) -> np.ndarray:
    """R = Rz(yaw) Ry(pitch) Rx(roll), the contract's convention (for tests and scenes)."""
    cr, sr, cp, sp, cy, sy = (math.cos(roll), math.sin(roll), math.cos(pitch), math.sin(pitch),
                              math.cos(yaw), math.sin(yaw))
    rz = np.array([[cy, -sy, 0], [sy, cy, 0], [0, 0, 1.0]])
    ry = np.array([[cp, 0, sp], [0, 1.0, 0], [-sp, 0, cp]])
    rx = np.array([[1.0, 0, 0], [0, cr, -sr], [0, sr, cr]])
    return rz @ ry @ rx
