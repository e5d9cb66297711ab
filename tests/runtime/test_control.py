"""The control process's loop on the virtual board (in this process, on a real pty): every fault
makes the servos safe first, then is published."""

import threading
import time

import numpy as np
import pytest
import zmq

from realant_edu import robot
from realant_edu.runtime import messages
from realant_edu.runtime.control import Controller
from realant_edu.runtime.transport import Addresses, Receiver, open_socket, send

pytestmark = pytest.mark.timeout(120)


@pytest.fixture
def controlled():
    from realant_edu.hardware.virtual_board import VirtualBoard

    board = VirtualBoard()
    port = board.start()
    a = Addresses.free_loopback()
    stop = threading.Event()
    ctl = Controller(port, a, stop=stop)
    t = threading.Thread(target=ctl.run, daemon=True)
    t.start()
    ctx = zmq.Context()
    sub = Receiver(open_socket(ctx, zmq.SUB, a.control_pub, bind=False), ("telemetry", "fault", "status"), "test")
    pub = open_socket(ctx, zmq.PUB, a.control_sub, bind=False)
    seen = {"telemetry": [], "fault": []}

    def pump(seconds, until=None, command=None):
        end = time.monotonic() + seconds
        while time.monotonic() < end:
            if command is not None:
                send(pub, "command", seq=len(seen["telemetry"]), stamp=messages.now(), **command)
            for topic, body in sub.drain():
                if topic in seen:
                    seen[topic].append(body)
            if until is not None and until():
                return True
            time.sleep(0.02)
        return False

    assert pump(30, lambda: len(seen["telemetry"]) > 5), "telemetry flows"
    yield board, pump, seen, (lambda: sum(s.torque_active() for s in board.robot.servos))
    stop.set()
    t.join(10)
    board.stop()
    ctx.destroy(linger=0)


STAND = dict(kind="setpoint", joint_target=robot.standing_joint_angles())


def test_setpoints_drive_the_servos_and_relax_turns_them_off(controlled):
    board, pump, seen, torqued = controlled
    assert pump(5, lambda: torqued() == 8, command=STAND)
    assert pump(5, lambda: seen["telemetry"][-1]["torque_on"], command=STAND)
    ankles = seen["telemetry"][-1]["joint_pos"][robot.ANKLE_INDICES]
    pump(1.0, command=STAND)
    np.testing.assert_allclose(seen["telemetry"][-1]["joint_pos"][robot.ANKLE_INDICES],
                               robot.standing_joint_angles()[robot.ANKLE_INDICES], atol=np.radians(8))
    assert pump(5, lambda: torqued() == 0, command=dict(kind="relax"))
    assert not seen["fault"] and ankles is not None


def test_silence_with_torque_on_trips_the_watchdog(controlled):
    board, pump, seen, torqued = controlled
    assert pump(5, lambda: torqued() == 8, command=STAND)
    t0 = time.monotonic()
    assert pump(5, lambda: seen["fault"])
    assert seen["fault"][0]["code"] == "watchdog" and seen["fault"][0]["safe"]
    assert time.monotonic() - t0 < 2.0 and torqued() == 0
    pump(0.5, command=STAND)
    assert torqued() == 0, "set-points wait for a relax to acknowledge the fault"
    pump(0.2, command=dict(kind="relax"))
    assert pump(5, lambda: torqued() == 8, command=STAND)


def test_an_overheated_servo_relaxes_everything(controlled):
    board, pump, seen, torqued = controlled
    assert pump(5, lambda: torqued() == 8, command=STAND)
    board.inject_temperature("fl_ankle", 80.0)
    assert pump(5, lambda: any(f["code"] == "overheat" for f in seen["fault"]), command=STAND)
    assert torqued() == 0 and "fl_ankle" in seen["fault"][-1]["detail"]


def test_a_lost_board_is_reported(controlled):
    board, pump, seen, torqued = controlled
    pump(0.3)
    board.stop()
    assert pump(10, lambda: any(f["code"] == "board_lost" for f in seen["fault"]))
