"""RealAnt in MuJoCo behind the :class:`~realant_edu.sim.base.Backend` interface.

Each 20 Hz control step sets the eight position actuators' ctrl to the set-points and runs
10 physics substeps of 5 ms in one ``mj_step`` call (all in C). The servo model lives in the
model itself (see :mod:`realant_edu.sim.servo`): torque clamped at the limit, the motor's
torque-speed line as implicit joint damping, so a saturated joint runs at the speed cap
and a 15 g leg stays stable.
"""

from __future__ import annotations

import math

import numpy as np

from realant_edu import robot
from realant_edu.sim.base import DEFAULT_FLOOR_FRICTION, PHYSICS_TIMESTEP, Backend, Measurement, StartPose
from realant_edu.sim.mujoco_model import FOOT_RADIUS, build_mjcf
from realant_edu.sim.servo import ServoModel

SUBSTEPS = round(robot.CONTROL_DT / PHYSICS_TIMESTEP)  # 10
SETTLE_SECONDS = {"lying": 0.2, "standing": 0.6}
"""How long a start pose is held (set-points = start angles) before time is reset to 0."""
START_CLEARANCE = 0.001  # m, gap between the lowest point and the floor when placed


def rpy_rate_from_body_omega(rotation: np.ndarray, omega_body: np.ndarray) -> np.ndarray:
    """d/dt (roll, pitch, yaw) for R = Rz(yaw) Ry(pitch) Rx(roll), from the body-frame angular velocity.

    Singular at pitch = +-90 deg (the cosine is kept away from 0 there).
    """
    wx, wy, wz = np.asarray(omega_body, dtype=np.float64).tolist()
    return _rpy_rate(np.asarray(rotation, dtype=np.float64).tolist(), wx, wy, wz)


def _rpy_rate(R: list, wx: float, wy: float, wz: float) -> np.ndarray:
    roll = math.atan2(R[2][1], R[2][2])
    pitch = -math.asin(max(-1.0, min(1.0, R[2][0])))
    sr, cr = math.sin(roll), math.cos(roll)
    cp = math.cos(pitch)
    cp = math.copysign(max(abs(cp), 1e-9), cp)
    s = sr * wy + cr * wz
    return np.array([wx + s * math.tan(pitch), cr * wy - sr * wz, s / cp])


def cross(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """a x b for 3-vectors (np.cross costs ten times more on such small arrays)."""
    a0, a1, a2 = a
    b0, b1, b2 = b
    return np.array([a1 * b2 - a2 * b1, a2 * b0 - a0 * b2, a0 * b1 - a1 * b0])


def start_height(start: StartPose, joint_angles: np.ndarray) -> float:
    """Height of the torso origin (axis plane) for a start pose: lowest point just on the floor."""
    feet = robot.leg_points(joint_angles)
    lowest_leg = float(np.min(feet[:, 1:, 2])) - FOOT_RADIUS  # ankle axis or foot tip, minus the capsule
    lowest = min(-robot.JOINT_AXIS_HEIGHT, lowest_leg) if start == "lying" else lowest_leg
    return -lowest + START_CLEARANCE


def check_joint_vector(values: np.ndarray, what: str) -> np.ndarray:
    """An (8,) finite float array, or a ValueError naming the value."""
    q = np.asarray(values, dtype=np.float64)
    if q.shape != (robot.NUM_JOINTS,) or not math.isfinite(q.sum()):  # a NaN or inf makes the sum non-finite
        raise ValueError(
            f"{what} must be 8 finite angles in rad in the order {', '.join(robot.JOINT_NAMES)}; got {values!r}"
        )
    return q


class MujocoBackend(Backend):
    """RealAnt simulated in MuJoCo (model from :func:`~realant_edu.sim.mujoco_model.build_mjcf`).

    Public: ``model`` and ``data`` (``mujoco.MjModel`` / ``MjData``), ``joint_qpos_adr`` and
    ``joint_dof_adr`` (joint order), ``servo``. Measurements carry ground truth and, in
    ``extra["joint_torque"]``, the servos' drive torques (N*m) at the end of the step.
    After each step ``data``'s kinematics (xpos, xmat, site_xpos) match ``qpos``, ready to render.
    """

    name = "mujoco"
    simulated = True

    def __init__(self, friction: float = DEFAULT_FLOOR_FRICTION, servo: ServoModel = ServoModel(),
                 hold_torso: bool = False) -> None:
        import mujoco

        self._mj = mujoco
        self.servo = servo
        self.hold_torso = hold_torso
        self.friction = friction
        self.model = mujoco.MjModel.from_xml_string(build_mjcf(friction, servo, hold_torso))
        self.data = mujoco.MjData(self.model)
        m = self.model
        jid = [mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_JOINT, n) for n in robot.JOINT_NAMES]
        self.joint_qpos_adr = np.array([m.jnt_qposadr[j] for j in jid])
        self.joint_dof_adr = np.array([m.jnt_dofadr[j] for j in jid])
        # The joints sit in joint order in qpos/qvel: plain slices read them fastest.
        self._qpos_slice = self._as_slice(self.joint_qpos_adr)
        self._qvel_slice = self._as_slice(self.joint_dof_adr)
        aid = [mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_ACTUATOR, n) for n in robot.JOINT_NAMES]
        if aid != list(range(robot.NUM_JOINTS)):
            raise RuntimeError(f"actuators are not in joint order: {aid}")
        self._torso = mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_BODY, "torso")
        self._site = mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_SITE, "tracked_point")
        self._feet = [mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_SITE, f"{leg}_foot") for leg in robot.LEG_NAMES]
        self._root_qpos = None if hold_torso else m.jnt_qposadr[mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_JOINT, "root")]
        self._root_dof = None if hold_torso else m.jnt_dofadr[mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_JOINT, "root")]
        self._target = np.zeros(robot.NUM_JOINTS)
        mujoco.mj_kinematics(m, self.data)
        self._hold_R = self.data.xmat[self._torso].reshape(3, 3).copy()
        self._hold_position = self.data.site_xpos[self._site].copy()
        self._t0 = 0.0
        self.reset("lying", np.zeros(robot.NUM_JOINTS), np.random.default_rng(0))

    @staticmethod
    def _as_slice(adr: np.ndarray):
        if np.all(np.diff(adr) == 1):
            return slice(int(adr[0]), int(adr[-1]) + 1)
        return adr

    # -- the servo model: one substep ------------------------------------------------------
    def _substeps(self, n: int) -> None:
        self.data.ctrl[:] = self._target
        self._mj.mj_step(self.model, self.data, n)
        # mj_step leaves xpos/xmat/site_xpos one substep behind qpos: bring them up to date
        # (2 us) so that viewers and cameras reading ``data`` see the state just measured.
        self._mj.mj_kinematics(self.model, self.data)

    # -- Backend ---------------------------------------------------------------------------
    def reset(self, start: StartPose, joint_angles: np.ndarray, rng: np.random.Generator) -> Measurement:
        """Place the robot at the origin facing +x in a start pose, let it settle, reset time to 0.

        Deterministic: the result depends only on ``start`` and ``joint_angles`` (``rng`` is unused).
        """
        if start not in SETTLE_SECONDS:
            raise ValueError(f"unknown start pose {start!r}; use 'lying' or 'standing'")
        q = np.clip(check_joint_vector(joint_angles, "start joint angles"), robot.JOINT_LOWER, robot.JOINT_UPPER)
        m, d, mj = self.model, self.data, self._mj
        mj.mj_resetData(m, d)
        d.qpos[self.joint_qpos_adr] = q
        self._target[:] = q
        if not self.hold_torso:
            d.qpos[self._root_qpos:self._root_qpos + 3] = (0.0, 0.0, start_height(start, q))
            d.qpos[self._root_qpos + 3:self._root_qpos + 7] = (1.0, 0.0, 0.0, 0.0)
        mj.mj_forward(m, d)
        if not self.hold_torso:
            self._substeps(round(SETTLE_SECONDS[start] / PHYSICS_TIMESTEP))
            self._recentre()
        self._t0 = d.time
        return self.measure()

    def _recentre(self) -> None:
        """Move the settled robot so its tracked point is above the origin and it faces +x."""
        m, d, mj = self.model, self.data, self._mj
        a = self._root_qpos
        quat = d.qpos[a + 3:a + 7].copy()
        mj.mj_kinematics(m, d)  # after mj_step, xmat lags qpos by one substep
        R = d.xmat[self._torso].reshape(3, 3)
        yaw = math.atan2(R[1, 0], R[0, 0])
        unyaw = np.array([math.cos(-yaw / 2), 0.0, 0.0, math.sin(-yaw / 2)])
        new_quat = np.zeros(4)
        mj.mju_mulQuat(new_quat, unyaw, quat)
        d.qpos[a + 3:a + 7] = new_quat
        d.qvel[self._root_dof:self._root_dof + 3] = 0.0  # settled: drop what residual drift is left
        d.qvel[self._root_dof + 3:self._root_dof + 6] = 0.0
        mj.mj_forward(m, d)
        offset = d.site_xpos[self._site] - d.qpos[a:a + 3]
        d.qpos[a:a + 2] = -offset[:2]
        d.qacc_warmstart[:] = 0.0
        mj.mj_forward(m, d)

    def step(self, joint_targets: np.ndarray) -> Measurement:
        """Hold the set-points (8,) rad (clipped to the joint ranges) for one control period."""
        q = check_joint_vector(joint_targets, "joint targets")
        np.clip(q, robot.JOINT_LOWER, robot.JOINT_UPPER, out=self._target)
        self._substeps(SUBSTEPS)
        return self.measure()

    def measure(self) -> Measurement:
        """The current state as a Measurement (fresh arrays), without stepping.

        Read from qpos/qvel (MuJoCo's cvel lags them by one substep after ``mj_step``).
        """
        d = self.data
        if self.hold_torso:
            R = self._hold_R.copy()
            position = self._hold_position.copy()
            velocity, rpy_rate = np.zeros(3), np.zeros(3)
        else:
            # Plain float arithmetic: on 3-vectors it is several times cheaper than numpy calls.
            a, v = self._root_qpos, self._root_dof
            px, py, pz, qw, qx, qy, qz = d.qpos[a:a + 7].tolist()
            vx, vy, vz, wx, wy, wz = d.qvel[v:v + 6].tolist()  # world linear, body angular
            n = 1.0 / math.sqrt(qw * qw + qx * qx + qy * qy + qz * qz)
            qw, qx, qy, qz = qw * n, qx * n, qy * n, qz * n
            rows = [
                [1 - 2 * (qy * qy + qz * qz), 2 * (qx * qy - qw * qz), 2 * (qx * qz + qw * qy)],
                [2 * (qx * qy + qw * qz), 1 - 2 * (qx * qx + qz * qz), 2 * (qy * qz - qw * qx)],
                [2 * (qx * qz - qw * qy), 2 * (qy * qz + qw * qx), 1 - 2 * (qx * qx + qy * qy)],
            ]
            R = np.array(rows)
            h = robot.TRACKED_POINT_HEIGHT
            (r00, r01, r02), (r10, r11, r12), (r20, r21, r22) = rows
            ox = r00 * wx + r01 * wy + r02 * wz  # angular velocity in the world frame
            oy = r10 * wx + r11 * wy + r12 * wz
            oz = r20 * wx + r21 * wy + r22 * wz
            ax, ay, az = r02 * h, r12 * h, r22 * h  # origin -> tracked point, world
            position = np.array([px + ax, py + ay, pz + az])
            velocity = np.array([vx + oy * az - oz * ay, vy + oz * ax - ox * az, vz + ox * ay - oy * ax])
            rpy_rate = _rpy_rate(rows, wx, wy, wz)
        return Measurement(
            time=d.time - self._t0,
            joint_pos=d.qpos[self._qpos_slice].copy(),
            joint_vel=d.qvel[self._qvel_slice].copy(),
            position=position,
            rotation=R,
            true_velocity=velocity,
            true_rpy_rate=rpy_rate,
            extra={"joint_torque": self.joint_torque()},
        )

    def joint_torque(self) -> np.ndarray:
        """Drive torque of each servo now (N*m, joint order), clamped at the torque limit.

        This is what the AX-12A's present-load register reports (its PWM drive). The motor's
        back-EMF braking, ``-servo.back_emf_damping * joint_vel``, acts on top of it (see
        :mod:`realant_edu.sim.servo`): it uses up the drive at the speed cap, and it brakes a
        joint that a load drives backwards.
        """
        return self.data.actuator_force.copy()

    def foot_positions(self) -> np.ndarray:
        """Foot tips in the world frame, (4, 3) m, leg order."""
        self._mj.mj_kinematics(self.model, self.data)
        return self.data.site_xpos[self._feet].copy()

    def set_torso_pose(self, position: np.ndarray, rotation_wxyz: np.ndarray) -> None:
        """Teleport the torso origin (m) and orientation (MuJoCo quaternion w, x, y, z), at rest."""
        if self.hold_torso:
            raise RuntimeError("set_torso_pose needs a free torso (hold_torso=False)")
        a, v = self._root_qpos, self._root_dof
        self.data.qpos[a:a + 3] = position
        self.data.qpos[a + 3:a + 7] = np.asarray(rotation_wxyz) / np.linalg.norm(rotation_wxyz)
        self.data.qvel[v:v + 6] = 0.0
        self._mj.mj_forward(self.model, self.data)
