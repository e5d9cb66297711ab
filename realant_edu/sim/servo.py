"""The AX-12A servo model shared by both simulators.

A position servo as a cascade: the position error asks for a joint speed, capped at the
servo's top speed; a velocity loop delivers it with a torque that saturates at the
torque limit. Each simulator realises the velocity loop with its own stable machinery
(MuJoCo: an implicit velocity actuator with a force range; PyBullet: its velocity motor
with a maximum force), so both obey the same two limits.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from realant_edu import robot


@dataclass(frozen=True)
class ServoModel:
    """Parameters of the simulated AX-12A (defaults from the contract)."""

    torque_limit: float = robot.SERVO_TORQUE_LIMIT
    """Torque the servo saturates at, N*m (torque limit register at half: 0.75)."""
    speed_cap: float = robot.SERVO_SPEED_CAP_DEFAULT
    """Top joint speed, rad/s (6.2 by default; replace by a speed measured on a robot)."""
    position_gain: float = 40.0
    """Speed asked per radian of position error, 1/s (sets how stiffly it holds)."""
    velocity_gain: float = 0.5
    """Torque per rad/s of speed error, N*m*s/rad (before saturation)."""

    def __post_init__(self) -> None:
        for name in ("torque_limit", "speed_cap", "position_gain", "velocity_gain"):
            value = getattr(self, name)
            if not np.isfinite(value) or value <= 0:
                raise ValueError(f"ServoModel.{name} must be a positive number, got {value!r}")

    def velocity_command(self, q_target: np.ndarray, q: np.ndarray) -> np.ndarray:
        """Joint speeds (rad/s) the servos ask for, given set-points and angles (rad)."""
        return np.clip(self.position_gain * (q_target - q), -self.speed_cap, self.speed_cap)
