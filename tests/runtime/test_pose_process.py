"""The pose process on its own: scene states in (bad ones mixed in), tracked poses out."""

import subprocess
import sys
import time

import numpy as np
import pytest
import zmq

from realant_edu import robot
from realant_edu.runtime import messages
from realant_edu.runtime.transport import Addresses, Receiver, open_socket, send

pytestmark = pytest.mark.timeout(300)


def test_the_pose_process_tracks_the_scene_and_survives_bad_messages():
    a = Addresses.free_loopback()
    ctx = zmq.Context()
    scene = open_socket(ctx, zmq.PUB, a.scene_pub, bind=True)
    poses = Receiver(open_socket(ctx, zmq.SUB, a.pose_pub, bind=False), ("pose", "status"), "test")
    proc = subprocess.Popen([sys.executable, "-m", "realant_edu.runtime.pose", "--virtual", "--fps", "20", *a.as_args()])
    got, status = [], {}
    try:
        end = time.monotonic() + 240
        k = 0
        true = np.array([0.05, -0.02, robot.LYING_HEIGHT])
        while time.monotonic() < end and (len(got) < 10 or status.get("rejected", 0) < 3):
            scene.send_multipart([b"scene", b"\xc1"])
            scene.send_multipart([b"scene", b"\x00" * (messages.SCENE.max_bytes + 1)])
            body = messages.encode("scene", seq=k, stamp=messages.now(), sim_time=0.0, position=true,
                                   rotation=np.eye(3), joint_pos=np.zeros(8))[1]
            scene.send_multipart([b"scene", body.replace(b"\xa1v\x01", b"\xa1v\x05")])
            send(scene, "scene", seq=k, stamp=messages.now(), sim_time=0.0, position=true, rotation=np.eye(3),
                 joint_pos=np.zeros(8))
            k += 1
            for topic, msg in poses.drain():
                if topic == "pose" and msg["found"]:
                    got.append(msg)
                elif topic == "status":
                    status = msg["counters"]
            time.sleep(0.02)
            assert proc.poll() is None, "the pose process must not die of bad input"
    finally:
        proc.terminate()
        proc.wait(30)
        ctx.destroy(linger=0)
    assert len(got) >= 10 and status.get("rejected", 0) >= 3
    err = np.array([m["position"] for m in got[-5:]]) - true
    assert np.abs(err).max() < 0.02, f"the tracker finds the tag where the scene put it: errors {err}"
    assert all(m["latency"] >= 0 for m in got)
