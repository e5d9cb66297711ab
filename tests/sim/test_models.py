"""The generated models match the robot spec: masses, frames, names, friction, collisions."""

from __future__ import annotations

import numpy as np
import pytest

from realant_edu import robot
from realant_edu.sim.mujoco_backend import MujocoBackend
from realant_edu.sim.pybullet_backend import PybulletBackend


@pytest.fixture(scope="module")
def mj():
    return MujocoBackend(friction=0.6)


@pytest.fixture(scope="module")
def pb():
    b = PybulletBackend(friction=0.6)
    yield b
    b.close()


def test_mujoco_names_and_masses(mj):
    import mujoco

    m = mj.model
    name = lambda kind, i: mujoco.mj_id2name(m, kind, i)  # noqa: E731
    body_mass = {name(mujoco.mjtObj.mjOBJ_BODY, i): m.body_mass[i] for i in range(m.nbody)}
    assert body_mass["torso"] == pytest.approx(robot.TORSO_MASS)
    for leg in robot.LEG_NAMES:
        assert body_mass[f"{leg}_hip"] == pytest.approx(robot.HIP_LINK_MASS)
        assert body_mass[f"{leg}_leg"] == pytest.approx(robot.LEG_MASS)
    assert sum(body_mass.values()) == pytest.approx(robot.TOTAL_MASS) == pytest.approx(0.71)
    assert [name(mujoco.mjtObj.mjOBJ_ACTUATOR, i) for i in range(m.nu)] == list(robot.JOINT_NAMES)
    assert name(mujoco.mjtObj.mjOBJ_JOINT, 0) == "root"
    assert m.jnt_type[0] == mujoco.mjtJoint.mjJNT_FREE
    np.testing.assert_allclose(m.jnt_range[1:], np.stack([robot.JOINT_LOWER, robot.JOINT_UPPER], 1))
    floor = mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_GEOM, "floor")
    assert m.geom_friction[floor, 0] == pytest.approx(0.6)
    np.testing.assert_allclose(m.geom_friction[:, 0], 0.6)  # max-combination gives exactly 0.6
    site = mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_SITE, "tracked_point")
    np.testing.assert_allclose(m.site_pos[site], [0, 0, robot.TRACKED_POINT_HEIGHT])


def test_mujoco_hip_axes_and_ankle_axes_radii():
    import mujoco

    b = MujocoBackend(hold_torso=True)
    d, m = b.data, b.model
    mujoco.mj_kinematics(m, d)
    centre = d.xpos[mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_BODY, "torso")]
    for leg in robot.LEG_NAMES:
        hip = d.xpos[mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_BODY, f"{leg}_hip")] - centre
        ankle = d.xpos[mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_BODY, f"{leg}_leg")] - centre
        assert np.hypot(*hip[:2]) == pytest.approx(robot.HIP_AXIS_RADIUS, abs=1e-3)
        assert np.hypot(*ankle[:2]) == pytest.approx(robot.ANKLE_AXIS_RADIUS, abs=1e-3)
        assert hip[2] == pytest.approx(0.0) and ankle[2] == pytest.approx(0.0)


def test_mujoco_collision_pairs(mj):
    """Legs collide with the torso and each other; a hip link never with its own torso."""
    import mujoco

    m = mj.model
    body = lambda n: mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_BODY, n)  # noqa: E731
    excluded = {(m.exclude_signature[i] >> 16, m.exclude_signature[i] & 0xFFFF) for i in range(m.nexclude)}
    for leg in robot.LEG_NAMES:
        assert (body("torso"), body(f"{leg}_hip")) in excluded
    assert np.all(m.geom_contype == 1) and np.all(m.geom_conaffinity == 1)


def test_pybullet_masses_and_names(pb):
    p, c = pb._p, pb.client
    assert p.getDynamicsInfo(pb.robot_id, -1, physicsClientId=c)[0] == pytest.approx(robot.TORSO_MASS)
    total = robot.TORSO_MASS
    names = []
    for j in pb.joint_ids:
        info = p.getJointInfo(pb.robot_id, j, physicsClientId=c)
        names.append(info[1].decode())
        total += p.getDynamicsInfo(pb.robot_id, j, physicsClientId=c)[0]
        assert (info[8], info[9]) == pytest.approx((robot.JOINT_LOWER[len(names) - 1], robot.JOINT_UPPER[len(names) - 1]))
    assert names == list(robot.JOINT_NAMES)
    assert total == pytest.approx(robot.TOTAL_MASS)
    assert p.getDynamicsInfo(pb.floor_id, -1, physicsClientId=c)[1] == pytest.approx(0.6)


def test_bad_friction_is_refused():
    with pytest.raises(ValueError, match="friction"):
        MujocoBackend(friction=0.0)
    with pytest.raises(ValueError, match="friction"):
        PybulletBackend(friction=-1.0)


def test_mujoco_data_is_up_to_date_after_a_step():
    """Viewers read ``data``: after a step its site positions match the measurement."""
    import mujoco

    b = MujocoBackend()
    b.reset("lying", np.zeros(8), np.random.default_rng(0))
    b.set_torso_pose([0.0, 0.0, 0.3], [1.0, 0.0, 0.0, 0.0])
    m = b.step(np.zeros(8))  # falling: a stale pose would be 2.4 mm too high
    site = mujoco.mj_name2id(b.model, mujoco.mjtObj.mjOBJ_SITE, "tracked_point")
    np.testing.assert_allclose(b.data.site_xpos[site], m.position, atol=1e-9)
    np.testing.assert_allclose(b.data.xmat[1].reshape(3, 3), m.rotation, atol=1e-9)


def test_pybullet_clients_are_separate_and_close_disconnects():
    import pybullet as p

    a, b = PybulletBackend(), PybulletBackend()
    assert a.client != b.client
    before = b.measure()
    a.step(np.full(8, 0.3))
    np.testing.assert_array_equal(b.measure().joint_pos, before.joint_pos)  # one world steps alone
    client = a.client
    a.close()
    assert not p.isConnected(physicsClientId=client)
    b.close()
    a.close()  # twice is harmless
