"""The Gymnasium env on every sim backend and task: API, determinism, latency, bad input."""

import gymnasium as gym
import numpy as np
import pytest
from gymnasium.utils.env_checker import check_env

import realant_edu  # noqa: F401  (registers the ids)
from realant_edu import robot
from realant_edu.envs import RealAntEnv

SIM_BACKENDS = ["mujoco", "pybullet"]
TASKS = ["stand", "sleep", "turn", "walk"]


@pytest.fixture(scope="module", params=SIM_BACKENDS)
def backend(request):
    return request.param


@pytest.mark.parametrize("task", TASKS)
def test_check_env(backend, task):
    env = RealAntEnv(task=task, backend=backend)
    check_env(env, skip_render_check=True)
    env.close()


def test_registered_ids_and_spaces(backend):
    for task in TASKS:
        env = gym.make(f"RealAnt-{task.capitalize()}-v0", backend=backend)
        assert env.observation_space.shape == (robot.OBS_SIZE,)
        assert env.action_space.shape == (8,)
        assert env.unwrapped.task.name == task
        env.close()


def rollout(env, seed, steps=30):
    obs, _ = env.reset(seed=seed)
    rng = np.random.default_rng(seed)
    out = [obs]
    for _ in range(steps):
        obs, r, term, trunc, info = env.step(rng.uniform(-1, 1, 8).astype(np.float32))
        out.append(obs)
        assert not term
    return np.array(out)


def test_seeded_rollouts_are_identical_and_not_aliased(backend):
    a, b = RealAntEnv(backend=backend), RealAntEnv(backend=backend)
    ra, rb = rollout(a, 7), rollout(b, 7)
    np.testing.assert_array_equal(ra, rb)
    assert not np.array_equal(rollout(a, 8), ra)  # another seed, other noise and perturbation
    obs, _ = a.reset(seed=1)
    keep = obs.copy()
    a.step(np.zeros(8))
    np.testing.assert_array_equal(obs, keep)
    a.close(), b.close()


def test_episode_truncates_at_200_steps(backend):
    env = RealAntEnv(task="stand", backend=backend)
    env.reset(seed=0)
    for i in range(robot.EPISODE_STEPS):
        _, _, terminated, truncated, info = env.step(np.zeros(8))
        assert not terminated and truncated == (i == robot.EPISODE_STEPS - 1)
    assert {"reward_terms", "true_position", "true_distance", "true_yaw_turned"} <= set(info)
    env.close()


def test_latency_delays_the_pose_by_whole_steps(backend):
    """Without noise or filtering, observed z at step k is the true z of step k - latency."""
    env = RealAntEnv(task="stand", backend=backend, latency_steps=2, xyz_noise=0, rpy_noise=0, z_time_constant=0)
    env.reset(seed=0)
    stand = robot.joint_targets_to_action(robot.standing_joint_angles())
    true_z, seen_z = [], []
    for _ in range(20):
        obs, *_, info = env.step(stand)
        true_z.append(info["true_position"][2])
        seen_z.append(obs[-robot.OBS_FRAME_SIZE + robot.OBS_Z])
    np.testing.assert_allclose(seen_z[2:], true_z[:-2], atol=1e-6)
    assert max(true_z) - min(true_z) > 0.02  # it really rose while we watched
    env.close()


def test_clipping_is_counted_and_bad_actions_rejected(backend):
    env = RealAntEnv(backend=backend)
    env.reset(seed=0)
    *_, info = env.step(np.array([2, 0, 0, 0, 0, 0, 0, -5.0]))
    assert info["clipped_actions"] == 2 and info["clipped_actions_total"] == 2
    with pytest.raises(ValueError, match=r"shape \(8,\).*got shape \(3,\)"):
        env.step(np.zeros(3))
    with pytest.raises(ValueError, match="non-finite"):
        env.step(np.full(8, np.nan))
    env.close()


def test_bad_names_and_arguments():
    with pytest.raises(ValueError, match="unknown task 'dance'"):
        RealAntEnv(task="dance")
    with pytest.raises(ValueError, match=r"unknown backend 'gazebo'; backends are \['mujoco', 'pybullet', 'real', 'virtual'\]"):
        RealAntEnv(backend="gazebo")
    with pytest.raises(ValueError, match="latency_steps must be a whole number >= 0, got -1"):
        RealAntEnv(latency_steps=-1)
    with pytest.raises(ValueError, match="odd and >= 3"):
        RealAntEnv(differentiator_length=4)
