"""The AX-12A servo model shared by both simulators.

A position servo as a cascade: the position error asks for a joint speed, capped at the
servo's top speed; a velocity loop delivers it with a torque that saturates at the
torque limit. Each simulator realises it with its own stable machinery, so both obey the
same two limits:

- MuJoCo: the DC motor's own form of the same law, kept in C. A PD actuator
  (stiffness ``position_gain * velocity_gain``, damping ``velocity_gain - back_emf_damping``,
  force clamped at ``torque_limit``) plus the motor's torque-speed line as joint damping
  ``back_emf_damping = torque_limit / speed_cap``: saturated, the servo runs at exactly the
  cap; below saturation it is the cascade's linear law. All damping is implicit, so a 15 g
  leg is stable at 5 ms. (An implicit *velocity* actuator is not: MuJoCo drops the implicit
  term of a clamped actuator, and a saturated light leg then chatters at 70 rad/s.) The
  gearbox's reflected rotor inertia (``armature``) is on every joint: without it a 15 g leg
  slams the floor hard enough to bounce the whole robot in MuJoCo's soft contacts.
- PyBullet: its velocity motor, fed the capped speed command of :meth:`velocity_command`
  at every substep, with the torque limit as its maximum force.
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
    armature: float = 0.001
    """Rotor inertia seen through the 254:1 gearbox, kg*m^2 (an estimate of the order identified
    for larger Dynamixels; to be measured). MuJoCo only: PyBullet has no joint armature."""

    def __post_init__(self) -> None:
        for name in ("torque_limit", "speed_cap", "position_gain", "velocity_gain", "armature"):
            value = getattr(self, name)
            if not np.isfinite(value) or value <= 0:
                raise ValueError(f"ServoModel.{name} must be a positive number, got {value!r}")
        if self.velocity_gain <= self.back_emf_damping:
            raise ValueError(
                f"ServoModel.velocity_gain ({self.velocity_gain}) must exceed torque_limit/speed_cap "
                f"({self.back_emf_damping:.4g} N*m*s/rad), the motor's own torque-speed slope"
            )

    @property
    def stiffness(self) -> float:
        """Holding stiffness below saturation, N*m/rad."""
        return self.position_gain * self.velocity_gain

    @property
    def back_emf_damping(self) -> float:
        """Slope of the torque-speed line, N*m*s/rad: the torque limit is used up at the speed cap."""
        return self.torque_limit / self.speed_cap

    def velocity_command(self, q_target: np.ndarray, q: np.ndarray) -> np.ndarray:
        """Joint speeds (rad/s) the servos ask for, given set-points and angles (rad)."""
        return np.clip(self.position_gain * (q_target - q), -self.speed_cap, self.speed_cap)
