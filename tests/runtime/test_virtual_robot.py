"""End to end on the virtual robot: the virtual board (MuJoCo on a pty), the board driver, the
synthetic camera with the real tracker, the rollout server and the training client, each its
own process on loopback ports picked at random. The heaviest tests of the suite."""

from __future__ import annotations

import csv
import json
import signal
import subprocess
import sys
import threading
import time
from pathlib import Path

import gymnasium as gym
import numpy as np
import pytest
import zmq

from realant_edu import robot
from realant_edu.runtime import messages
from realant_edu.runtime.client import RemoteCollector
from realant_edu.runtime.episode_log import EpisodeRecord
from realant_edu.runtime.supervisor import Supervisor
from realant_edu.runtime.transport import Addresses, Receiver, open_socket

pytestmark = pytest.mark.timeout(600)

STEPS = 40  # 2 s episodes keep the suite short; the clock and the pipeline are those of 10 s ones


def wait_for(what: str, condition, timeout: float, every: float = 0.1):
    end = time.monotonic() + timeout
    while time.monotonic() < end:
        value = condition()
        if value:
            return value
        time.sleep(every)
    raise AssertionError(f"timed out after {timeout:.0f} s waiting for {what}")


class Monitor(threading.Thread):
    """Listens to every PUB socket of the robot, as the supervisor does."""

    def __init__(self, a: Addresses):
        super().__init__(daemon=True)
        self.ctx = zmq.Context()
        self.subs = [Receiver(open_socket(self.ctx, zmq.SUB, addr, bind=False, subscribe=("status", "telemetry", "fault")),
                              ("status", "telemetry", "fault"), "monitor")
                     for addr in (a.control_pub, a.pose_pub, a.rollout_pub, a.scene_pub)]
        self.status: dict[str, dict] = {}
        self.telemetry: list[tuple[float, dict]] = []
        self.faults: list[dict] = []
        self.stop = threading.Event()

    def run(self):
        while not self.stop.is_set():
            for r in self.subs:
                for topic, body in r.drain():
                    if topic == "status":
                        body["received"] = time.monotonic()
                        self.status[body["process"]] = body
                    elif topic == "telemetry":
                        self.telemetry.append((time.monotonic(), body))
                        del self.telemetry[:-2000]
                    else:
                        self.faults.append(body)
            time.sleep(0.01)

    def torque_on(self) -> bool | None:
        return self.telemetry[-1][1]["torque_on"] if self.telemetry else None

    def telemetry_since(self, t: float) -> list[dict]:
        return [b for r, b in self.telemetry if r >= t]

    def close(self):
        self.stop.set()
        self.join(2)
        self.ctx.destroy(linger=0)


class Robot:
    def __init__(self, sup: Supervisor, a: Addresses, logs: Path, monitor: Monitor):
        self.sup, self.a, self.logs, self.monitor = sup, a, logs, monitor

    def ready(self, timeout: float = 240.0) -> None:
        m = self.monitor

        def up():
            s, now = m.status, time.monotonic()
            return (all(p in s and now - s[p]["received"] < 2.0 for p in ("virtual", "control", "pose", "rollout"))
                    and s["pose"]["counters"]["found"] > 0
                    and m.telemetry and time.monotonic() - m.telemetry[-1][0] < 1.0 and self.sup.poll() is None)

        wait_for("the virtual robot's four processes", up, timeout)

    def servos_with_torque(self, since: float = 0.0) -> int | None:
        """Emulated servos holding torque, from a virtual-world status newer than ``since``."""
        s = self.monitor.status.get("virtual")
        return s["counters"]["servos_with_torque"] if s and s["received"] > since else None

    def kill(self, name: str) -> None:
        child = self.sup.child(name)
        child.proc.send_signal(signal.SIGKILL)
        child.proc.wait(10)

    def logs_of(self, run: str) -> list[EpisodeRecord]:
        return [EpisodeRecord.load(p) for p in sorted((self.logs / run).glob("*.json"))]


@pytest.fixture(scope="module")
def virtual_robot(tmp_path_factory):
    logs = tmp_path_factory.mktemp("episodes")
    a = Addresses.free_loopback()
    sup = Supervisor(a, virtual=True, log_dir=str(logs), extra_rollout=["--hold-time", "0.5"])
    monitor = Monitor(a)
    monitor.start()
    try:
        sup.start()
        r = Robot(sup, a, logs, monitor)
        r.ready()
        yield r
    finally:
        sup.stop()
        monitor.close()


def _rows(path: Path) -> list[dict]:
    if not path.exists():
        return []
    with open(path, newline="") as f:
        return list(csv.DictReader(f))


def test_a_notebook_env_drives_the_virtual_robot(virtual_robot, tmp_path):
    from realant_edu.runtime.recording import RecordEpisodes

    env = gym.make("RealAnt-Stand-v0", backend="real", max_episode_steps=10,
                   backend_kwargs=dict(addresses=virtual_robot.a, hold_time=0.5))
    env = RecordEpisodes(env, tmp_path, run="notebook")
    try:
        obs, _ = env.reset(seed=0)
        assert obs.shape == (robot.OBS_SIZE,)
        lying = obs[-robot.OBS_FRAME_SIZE:]
        assert abs(lying[robot.OBS_Z] - robot.LYING_HEIGHT) < 0.02, "the tracker sees the tag at lying height"
        assert lying[robot.OBS_COS_RPY][:2].min() > 0.99, "and the body level"
        truncated = False
        while not truncated:
            obs, rew, terminated, truncated, info = env.step(env.action_space.sample())
            assert np.isfinite(obs).all() and not terminated
        assert virtual_robot.monitor.torque_on() is True
    finally:
        env.close()
    closed = time.monotonic()
    wait_for("torque off after close", lambda: virtual_robot.servos_with_torque(since=closed) == 0, 5)
    rec = EpisodeRecord.load(env.last_log)
    assert rec.steps == 10 and rec.meta["backend"] == "virtual" and len(rec["telemetry_time"]) >= 10
    np.testing.assert_array_equal(rec.transitions()["next_obs"][-1], obs)


def test_td3_run_survives_a_killed_client_and_keeps_its_step_period(virtual_robot, tmp_path):
    """The training client in another process, configured only by the server's address: 12
    episodes of TD3 (10 random, then learned), killed after 4 and resumed from its run folder."""
    run = tmp_path / "td3-stand"
    base = [sys.executable, "-m", "realant_edu.cli", "robot", "train", "--run", str(run), "--server",
            virtual_robot.a.rollout_rep, "--episodes", "12", "--threads", "1", "--no-progress", "--retry-wait", "1"]
    first = subprocess.Popen(base + ["--task", "stand", "--algo", "td3", "--random-episodes", "10", "--steps",
                                     str(STEPS), "--updates", "4", "--batch-size", "32", "--hidden", "32", "32"])
    try:
        wait_for("4 episodes", lambda: len(_rows(run / "metrics.csv")) >= 4 or first.poll() is not None, 300)
        time.sleep(1.0)  # most likely mid-episode now
    finally:
        first.kill()
        first.wait(10)
    from realant_edu.rl.buffer import ReplayBuffer

    done = json.loads((run / "checkpoint.json").read_text())["loop"]["episodes_done"]
    assert ReplayBuffer.load(run / "replay.npz").size == done * STEPS, "the buffer on disk holds every saved episode"
    resumed = subprocess.run(base + ["--resume"], timeout=500)
    assert resumed.returncode == 0

    rows = _rows(run / "metrics.csv")
    assert [int(r["episode"]) for r in rows] == list(range(1, 13))
    assert [int(r["random"]) for r in rows] == [1] * 10 + [0] * 2
    buf = ReplayBuffer.load(run / "replay.npz")
    assert buf.size == 12 * STEPS
    obs, act, nxt = buf.obs[:buf.size], buf.act[:buf.size], buf.next_obs[:buf.size]
    assert obs.shape == (12 * STEPS, robot.OBS_SIZE) and np.isfinite(obs).all() and np.isfinite(buf.rew[:buf.size]).all()
    assert np.abs(act).max() <= 1.0 and not buf.terminated[:buf.size].any()
    for e in range(12):  # transitions chain within each episode, and frames stack oldest first
        o, n = obs[e * STEPS:(e + 1) * STEPS], nxt[e * STEPS:(e + 1) * STEPS]
        np.testing.assert_array_equal(n[:-1], o[1:])
        np.testing.assert_array_equal(n[:, :-robot.OBS_FRAME_SIZE], o[:, robot.OBS_FRAME_SIZE:])
    z = obs[:, robot.OBS_FRAME_SIZE * (robot.OBS_STACK - 1) + robot.OBS_Z]
    assert 0.0 < z.min() and z.max() < 0.25, "tag heights of a robot on the floor"

    logs = [r for r in virtual_robot.logs_of(run.name) if not r.health["aborted"]]
    assert len(logs) >= 12, "every episode is logged on the server, the one the killed client missed too"
    assert [r.meta["policy"] for r in logs[-2:]] == ["actor", "actor"]
    periods = np.concatenate([np.diff(r["step_time"]) for r in logs])
    median, jitter = float(np.median(periods)), float(np.std(periods))
    print(f"step period median {median * 1e3:.2f} ms, jitter (std) {jitter * 1e3:.2f} ms over {len(periods)} steps")
    assert abs(median - robot.CONTROL_DT) <= 0.005, f"median step period {median * 1e3:.1f} ms (want 50 +- 5)"
    last = logs[-1]
    np.testing.assert_array_equal(last.transitions()["obs"], obs[-STEPS:])
    done = time.monotonic()
    wait_for("servos relaxed after the run", lambda: virtual_robot.servos_with_torque(since=done) == 0, 5)


def _train_in_background(virtual_robot, run_dir: Path):
    """A small TD3 run (3 episodes) in a thread of this process, collecting through the server."""
    from realant_edu.runtime.client import train

    out: dict = {}

    def go():
        try:
            out["run"] = train(str(run_dir), virtual_robot.a.rollout_rep, task="stand", algo="td3", episodes=3,
                               random_episodes=2, steps=STEPS, updates_per_episode=2, threads=1, progress=False,
                               agent_overrides={"hidden": (16,), "batch_size": 16}, retries=40, retry_wait=1.0)
        except Exception as e:  # noqa: BLE001 - the test inspects it
            out["error"] = e

    t = threading.Thread(target=go, daemon=True)
    t.start()
    return t, out


def _mid_second_episode(virtual_robot, run_dir: Path) -> None:
    m = virtual_robot.monitor
    wait_for("the first episode", lambda: len(_rows(run_dir / "metrics.csv")) >= 1, 180)
    wait_for("the servos relaxed between episodes", lambda: m.torque_on() is False, 60, every=0.02)
    wait_for("the second episode's hold (torque on)", lambda: m.torque_on() is True, 60, every=0.02)
    time.sleep(1.2)  # the hold is 0.5 s, the episode 2 s


def _check_run_intact(virtual_robot, run_dir: Path, t, out, reason: str) -> None:
    from realant_edu.rl.buffer import ReplayBuffer

    aborted = wait_for("the aborted episode's log", lambda: [r for r in virtual_robot.logs_of(run_dir.name)
                                                             if r.health["aborted"]], 30)
    log = aborted[-1]
    assert reason in log.health["aborted"] and 0 < log.steps < STEPS, log.health
    assert len(log["step_time"]) == log.steps + 1, "what was measured before the fault is kept"
    done = json.loads((run_dir / "checkpoint.json").read_text())["loop"]["episodes_done"]
    size = ReplayBuffer.load(run_dir / "replay.npz").size
    assert done >= 1 and size == done * STEPS, f"the buffer on disk is intact: {size} rows for {done} episodes"
    return log


def _finish(virtual_robot, run_dir: Path, t, out) -> None:
    from realant_edu.rl.buffer import ReplayBuffer

    t.join(300)
    assert "error" not in out and "run" in out, out
    assert len(_rows(run_dir / "metrics.csv")) == 3
    assert ReplayBuffer.load(run_dir / "replay.npz").size == 3 * STEPS
    logs = virtual_robot.logs_of(run_dir.name)
    assert len([r for r in logs if not r.health["aborted"]]) == 3 and len(logs) >= 4
    done = time.monotonic()
    wait_for("servos relaxed", lambda: virtual_robot.servos_with_torque(since=done) == 0, 5)


def test_pose_process_killed_mid_episode(virtual_robot, tmp_path):
    virtual_robot.ready()
    run_dir = tmp_path / "pose-killed"
    t, out = _train_in_background(virtual_robot, run_dir)
    _mid_second_episode(virtual_robot, run_dir)
    killed = time.monotonic()
    virtual_robot.kill("pose")
    wait_for("torque off after the fault", lambda: virtual_robot.servos_with_torque(since=killed + 1.0) == 0, 10)
    _check_run_intact(virtual_robot, run_dir, t, out, "no pose")
    virtual_robot.sup.restart("pose")
    _finish(virtual_robot, run_dir, t, out)


def test_control_process_killed_mid_episode(virtual_robot, tmp_path):
    virtual_robot.ready()
    run_dir = tmp_path / "control-killed"
    t, out = _train_in_background(virtual_robot, run_dir)
    _mid_second_episode(virtual_robot, run_dir)
    killed = time.monotonic()
    virtual_robot.kill("control")
    wait_for("the board's own watchdog to relax the servos", lambda: virtual_robot.servos_with_torque(since=killed) == 0, 10)
    log = _check_run_intact(virtual_robot, run_dir, t, out, "no telemetry")
    assert log["telemetry_torque_on"][-1], "torque was on when the control process died"
    restarted = time.monotonic()
    virtual_robot.sup.restart("control")  # the run waits for it (the client retries), then finishes
    wait_for("telemetry from the new control process", lambda: virtual_robot.monitor.telemetry_since(restarted), 120)
    _finish(virtual_robot, run_dir, t, out)


def test_bad_messages_on_every_socket_are_refused_and_nothing_crashes(virtual_robot):
    virtual_robot.ready()
    a, ctx = virtual_robot.a, zmq.Context()
    try:
        # rollout server (REP): every bad request gets an error reply naming the problem
        for frames, words in ([[b"episode_request", b"\xc1\xc1"], "not valid msgpack"],
                              [[b"status_request", b"\x00" * 100_000], "over its limit"],
                              [[b"status_request", b"\x81\xa1v\x09"], "version 9"],
                              [[b"nonsense"], "2 frames"]):
            req = open_socket(ctx, zmq.REQ, a.rollout_rep, bind=False)
            req.send_multipart(frames)
            assert req.poll(10_000)
            topic, body = messages.decode(req.recv_multipart())
            assert topic == "error" and body["code"] == "bad_message" and words in body["detail"]
            req.close()
        # control process (SUB) and virtual world (REP): refused, counted, still working
        pub = open_socket(ctx, zmq.PUB, a.control_sub, bind=False)
        time.sleep(0.5)
        pub.send_multipart([b"command", b"\xc1"])
        pub.send_multipart([b"command", b"\x00" * 100_000])
        pub.send_multipart([b"command", b"\x85\xa1v\x02\xa3seq\x01\xa5stamp\x00\xa4kind\xa5relax\xa3xxx\x00"])
        pub.send_multipart([b"command"])
        rep = open_socket(ctx, zmq.REQ, a.virtual_rep, bind=False)
        rep.send_multipart([b"reposition", b"\x92\x01\x02"])
        assert rep.poll(10_000)
        _, reply = messages.decode(rep.recv_multipart())
        assert reply["ok"] is False and "must be a map" in reply["detail"]
        wait_for("the control process to count 4 rejected commands",
                 lambda: virtual_robot.monitor.status["control"]["counters"].get("rejected", 0) >= 4, 10)
        wait_for("the virtual world to count the rejected request",
                 lambda: virtual_robot.monitor.status["virtual"]["counters"]["rejected"] >= 1, 10)
        pub.close()
        rep.close()
    finally:
        ctx.destroy(linger=0)
    assert virtual_robot.sup.poll() is None, "no process died"
    done = time.monotonic()
    wait_for("servos relaxed", lambda: virtual_robot.servos_with_torque(since=done) == 0, 5)
    c = RemoteCollector(a.rollout_rep, "stand", run="after-garbage", steps=10, retries=3, retry_wait=1)
    try:
        assert len(c.collect_episode(None, seed=10)) == 10
        assert c.status()["counters"]["rejected"] >= 4
    finally:
        c.close()
