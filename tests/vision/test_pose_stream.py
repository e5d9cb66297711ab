"""The pose process publishes msgpack pose messages on a loopback ZeroMQ PUB socket."""

import threading
import time

import numpy as np
import pytest

from realant_edu.estimation import PoseEstimator
from realant_edu.vision.pose_stream import (MESSAGE_FORMAT, PosePublisher, PoseSubscriber, decode_pose,
                                            run_pose_process)
from realant_edu.vision.synthetic import SyntheticCamera
from realant_edu.vision.tracker import PoseTracker, TrackerConfig

from .scenes import BOARD


def _free_address() -> str:
    import socket

    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return f"tcp://127.0.0.1:{s.getsockname()[1]}"


def test_pose_process_publishes_every_frame(joint_angles):
    camera = SyntheticCamera(board=BOARD)
    tracker = PoseTracker(camera.calibration, TrackerConfig(board=BOARD))
    truth = [np.array([0.1 + 0.01 * k, -0.05, 0.11]) for k in range(6)]
    address = _free_address()
    subscriber = PoseSubscriber(address)

    def frames():
        time.sleep(0.3)  # let the subscriber connect (ZeroMQ drops messages sent before that)
        for k, p in enumerate(truth):
            yield 0.05 * k, camera.render(p, np.eye(3), joint_angles)
        yield 0.3, camera.render(None)  # the robot out of view: a message saying so

    counts = {}
    worker = threading.Thread(target=lambda: counts.update(run_pose_process(frames(), tracker, address, PoseEstimator())))
    worker.start()
    messages = []
    while len(messages) < len(truth) + 1:
        msg = subscriber.receive(timeout_s=10)
        assert msg is not None, f"only {len(messages)} messages arrived"
        messages.append(msg)
    worker.join(10)
    subscriber.close()
    assert counts == {"frames": 7, "poses": 6, "address": address}
    assert [m["seq"] for m in messages] == list(range(7))
    for m, p in zip(messages, truth):
        assert m["format"] == MESSAGE_FORMAT and m["ok"] and m["reason"] == "ok"
        assert np.linalg.norm(m["position"] - p) < 0.005
        assert m["rotation"].shape == (3, 3) and abs(m["rpy"][2]) < 0.02
        assert len(m["body"]) == 13 and m["processing_s"] > 0
    assert messages[5]["body"][0] == pytest.approx(0.2, abs=0.05)  # vx: 0.01 m per 0.05 s, window full
    lost = messages[-1]
    assert not lost["ok"] and lost["position"] is None and lost["rotation"] is None and "robot" in lost["reason"]


def test_publisher_picks_a_free_port_and_garbage_is_rejected():
    publisher = PosePublisher("tcp://127.0.0.1:*")
    assert publisher.address.startswith("tcp://127.0.0.1:") and not publisher.address.endswith("*")
    with pytest.raises(OSError, match="cannot publish poses"):
        PosePublisher(publisher.address)
    publisher.close()
    with pytest.raises(ValueError, match="msgpack"):
        decode_pose(b"\xc1 not msgpack")
    import msgpack

    with pytest.raises(ValueError, match="realant-pose/1"):
        decode_pose(msgpack.packb({"x": 1}))
