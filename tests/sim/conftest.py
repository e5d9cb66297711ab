"""Fixtures for the simulator tests: every contract test runs on both backends."""

from __future__ import annotations

import pytest

BACKEND_NAMES = ("mujoco", "pybullet")


def make_backend(name: str, **kwargs):
    """A fresh MuJoCo or PyBullet backend."""
    if name == "mujoco":
        from realant_edu.sim.mujoco_backend import MujocoBackend

        return MujocoBackend(**kwargs)
    from realant_edu.sim.pybullet_backend import PybulletBackend

    return PybulletBackend(**kwargs)


def set_gravity(backend, gz: float) -> None:
    """Change the vertical gravity of a running backend (m/s^2), e.g. to load a servo beyond its limit."""
    if backend.name == "mujoco":
        backend.model.opt.gravity[:] = (0.0, 0.0, gz)
    else:
        backend._p.setGravity(0.0, 0.0, gz, physicsClientId=backend.client)


@pytest.fixture(scope="module", params=BACKEND_NAMES)
def backend_name(request) -> str:
    return request.param


@pytest.fixture(scope="module")
def floor_backend(backend_name):
    b = make_backend(backend_name)
    yield b
    b.close()


@pytest.fixture(scope="module")
def held_backend(backend_name):
    b = make_backend(backend_name, hold_torso=True)
    yield b
    b.close()
