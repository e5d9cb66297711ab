"""The real backend on the wire: a test thread plays the two sockets the control and pose
processes would bind (a mock of the wire only: the env, estimator and task are the real ones)."""

import threading
import time

import numpy as np
import pytest
import zmq

from realant_edu import robot
from realant_edu.envs import RealAntEnv
from realant_edu.runtime import messages
from realant_edu.runtime.real_backend import RobotFault
from realant_edu.runtime.transport import Addresses, Receiver, open_socket, send


class Wire(threading.Thread):
    """Telemetry at 50 Hz echoing the last command (set-point, torque), lying poses at 25 Hz, bad
    messages mixed in."""

    def __init__(self, addresses: Addresses):
        super().__init__(daemon=True)
        self.ctx = zmq.Context()
        self.tel = open_socket(self.ctx, zmq.PUB, addresses.control_pub, bind=True)
        self.pose = open_socket(self.ctx, zmq.PUB, addresses.pose_pub, bind=True)
        self.cmd = Receiver(open_socket(self.ctx, zmq.SUB, addresses.control_sub, bind=True), ("command",), "wire")
        self.stop, self.telemetry_on, self.fault = threading.Event(), threading.Event(), threading.Event()
        self.telemetry_on.set()
        self.commands: list[dict] = []

    def run(self):
        q, seq, k, torque = np.zeros(8), -1, 0, False
        while not self.stop.is_set():
            for _, c in self.cmd.drain():
                self.commands.append(c)
                seq, torque = c["seq"], c["kind"] == "setpoint"
                if c["joint_target"] is not None:
                    q = c["joint_target"]
            now = messages.now()
            if self.telemetry_on.is_set():
                send(self.tel, "telemetry", seq=k, stamp=now, board_time=now, joint_pos=q, joint_vel=np.zeros(8),
                     torque_on=torque, command_seq=seq, board={"kind": "test wire"})
            if k % 5 == 0:  # the bad ones: garbage, wrong version, oversized
                self.tel.send_multipart([b"telemetry", b"\xc1nonsense"])
                self.pose.send_multipart([b"pose", messages.encode("pose", seq=k, stamp=now, found=False, latency=0.0)[1]
                                          .replace(b"\xa1v\x01", b"\xa1v\x07")])
                self.pose.send_multipart([b"pose", b"\x00" * (messages.POSE.max_bytes + 1)])
            if k % 2 == 0:
                send(self.pose, "pose", seq=k, stamp=now - 0.03, found=True, latency=0.03,
                     position=np.array([0.01 * k * robot.CONTROL_DT, 0.0, robot.LYING_HEIGHT]), rotation=np.eye(3))
            if self.fault.is_set():
                send(self.tel, "fault", seq=0, stamp=now, code="overheat", detail="fl_hip at 70 C", safe=True)
            k += 1
            time.sleep(0.02)

    def close(self):
        self.stop.set()
        self.join(2)
        self.ctx.destroy(linger=0)


@pytest.fixture
def wire():
    a = Addresses.free_loopback()
    w = Wire(a)
    w.start()
    env = RealAntEnv(task="stand", backend="real", max_episode_steps=20,
                     backend_kwargs=dict(addresses=a, reset_mode="hold", hold_time=0.3, connect_timeout=5.0))
    yield w, env
    env.close()
    w.close()


def test_steps_build_observations_from_the_wire_and_skip_bad_messages(wire):
    w, env = wire
    obs, _ = env.reset(seed=1)
    assert obs.shape == (robot.OBS_SIZE,)
    for _ in range(10):
        obs, rew, terminated, truncated, info = env.step(np.full(8, 0.5))
    backend = env.unwrapped.backend
    assert backend.rejected >= 3, "garbage, wrong-version and oversized messages are counted"
    assert w.commands[-1]["kind"] == "setpoint"
    np.testing.assert_allclose(w.commands[-1]["joint_target"], robot.action_to_joint_targets(np.full(8, 0.5)))
    np.testing.assert_allclose(obs[-robot.OBS_FRAME_SIZE:][robot.OBS_JOINT_POS],
                               robot.action_to_joint_targets(np.full(8, 0.5)), atol=1e-9)
    assert rew == pytest.approx(-(obs[-robot.OBS_FRAME_SIZE:][robot.OBS_Z] - 0.12) ** 2, rel=1e-5)
    # the wire's pose moves at 0.01 m/s along x: the estimator sees it through the tracker's path
    assert 0.0 < obs[-robot.OBS_FRAME_SIZE:][0] < 0.03
    rec = backend.recording()
    assert len(rec["step_time"]) == 11 and np.all(np.diff(rec["step_time"]) > 0)
    assert rec["pose_found"].all() and rec["telemetry_torque_on"].all()


def test_a_fault_aborts_the_step_and_relaxes_the_servos(wire):
    w, env = wire
    env.reset(seed=2)
    env.step(np.zeros(8))
    w.fault.set()
    with pytest.raises(RobotFault, match="overheat"):
        for _ in range(10):
            env.step(np.zeros(8))
    time.sleep(0.1)
    assert w.commands[-1]["kind"] == "relax"


def test_silence_from_the_control_process_aborts_within_the_timeout(wire):
    w, env = wire
    env.reset(seed=3)
    w.telemetry_on.clear()
    t0 = time.monotonic()
    with pytest.raises(RobotFault, match="no telemetry from the control process"):
        for _ in range(100):
            env.step(np.zeros(8))
    assert time.monotonic() - t0 < 5.0
    time.sleep(0.1)
    assert w.commands[-1]["kind"] == "relax"


def test_a_real_board_prompts_a_person_with_the_servos_relaxed():
    a = Addresses.free_loopback()
    w = Wire(a)
    w.start()
    asked = []

    def prompt(text):
        asked.append((text, w.commands[-1]["kind"] if w.commands else None))

    env = RealAntEnv(task="sleep", backend="real", max_episode_steps=5,
                     backend_kwargs=dict(addresses=a, reset_mode="auto", prompt=prompt, hold_time=0.2,
                                         connect_timeout=5.0))
    try:
        env.reset(seed=0)
        [(text, last_command)] = asked
        assert "standing on its feet" in text and last_command == "relax", "the person moves a limp robot"
        assert w.commands[-1]["kind"] == "setpoint", "then the start pose is held"
        np.testing.assert_allclose(w.commands[-1]["joint_target"], robot.standing_joint_angles(), atol=0.05)
    finally:
        env.close()
        w.close()
