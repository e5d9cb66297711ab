"""Lesson 02 (servo control): Dynamixel Protocol 1.0 by hand.

The reference answers are the library's own: :mod:`realant_edu.hardware.protocol` and
:mod:`realant_edu.hardware.ax12`.
"""

from __future__ import annotations

import math

import numpy as np

from realant_edu import robot
from realant_edu.course.check import Exercise, Wrong, WrongAnswer, fmt, register
from realant_edu.hardware import ax12
from realant_edu.hardware import protocol as p


def _bytes_of(value, what: str) -> bytes:
    if value is None:
        raise Wrong(f"{what} is None: did you forget to `return` it?")
    try:
        return bytes(value)
    except (TypeError, ValueError):
        raise Wrong(f"{what} should be bytes (or a list of ints 0..255), got {type(value).__name__}: {value!r}") from None


# -- checksum ----------------------------------------------------------------------------
def _checksum_cases(rng: np.random.Generator):
    yield bytes([0x01, 0x04, 0x02, 0x2B, 0x01])  # READ 1 byte at 43 (temperature) of servo 1
    yield bytes([0x01, 0x05, 0x03, 0x1E, 0x00, 0x02])  # WRITE goal position 512 to servo 1
    yield bytes([0xFE, 0x02, 0x01])  # PING broadcast
    for _ in range(4):
        n = int(rng.integers(0, 8))
        sid = int(rng.integers(0, 253))
        yield bytes([sid, n + 2, int(rng.integers(1, 7))] + list(rng.integers(0, 256, n)))


def _test_checksum(f, rng: np.random.Generator) -> None:
    for body in _checksum_cases(rng):
        want = p.checksum(body)
        got = f(body)
        if isinstance(got, (bytes, bytearray)) and len(got) == 1:
            got = got[0]
        if not isinstance(got, (int, np.integer)):
            raise Wrong(f"your checksum should be an int 0..255, got {type(got).__name__}: {got!r}")
        got = int(got)
        if got == want:
            continue
        total = sum(body)
        hint = ""
        if got == total & 0xFF:
            hint = ": did you take the complement (~, or 255 minus the sum)?"
        elif got == ~total:
            hint = ": keep only the lowest byte of the complement (& 0xFF)"
        elif got == total:
            hint = ": take the complement of the sum and keep its lowest byte"
        elif got == (~(total + 0xFF + 0xFF)) & 0xFF:
            hint = ": the header bytes FF FF are not part of the checksum"
        shown = f"{got:#04x}" if 0 <= got <= 255 else str(got)
        raise Wrong(f"your checksum for packet {fmt(body)} is {shown}, expected {want:#04x}{hint}")


# -- a WRITE packet ----------------------------------------------------------------------
def _test_write_packet(f, rng: np.random.Generator) -> None:
    cases = [(1, robot.ADDR_GOAL_POSITION, bytes([0x00, 0x02])), (7, robot.ADDR_TORQUE_ENABLE, bytes([1]))]
    for _ in range(3):
        n = int(rng.integers(1, 5))
        cases.append((int(rng.integers(0, 253)), int(rng.integers(0, 50)), bytes(rng.integers(0, 256, n).tolist())))
    for sid, addr, data in cases:
        want = p.write(sid, addr, data)
        got = _bytes_of(f(sid, addr, data), "your packet")
        if got == want:
            continue
        what = f"your WRITE packet for servo {sid}, address {addr}, data {fmt(data)} is {fmt(got)}, expected {fmt(want)}"
        if got[:2] != b"\xff\xff":
            raise Wrong(what + ": a packet starts with the header FF FF")
        if len(got) > 3 and got[3] == len(data) + 1:
            raise Wrong(what + ": LENGTH counts the parameters (address and data) plus 2 (instruction and checksum)")
        if len(got) > 3 and got[3] == len(data):
            raise Wrong(what + ": LENGTH counts the parameters (the address too) plus 2")
        if len(got) > 4 and got[4] != p.WRITE:
            raise Wrong(what + f": the WRITE instruction is {p.WRITE:#04x}")
        if got[:-1] == want[:-1]:
            raise Wrong(what + ": only the checksum is off; it covers ID, LENGTH, instruction and parameters")
        raise Wrong(what)


# -- goal position from an angle ---------------------------------------------------------
def goal_position_packet(servo_id: int, angle: float) -> bytes:
    """WRITE of the goal position for a servo angle (rad from the centre, counter-clockwise)."""
    return p.write(servo_id, robot.ADDR_GOAL_POSITION, p.le_bytes(ax12.rad_to_units(angle), 2))


def _test_goal_packet(f, rng: np.random.Generator) -> None:
    cases = [(1, 0.0), (2, math.radians(60)), (8, math.radians(-40))]
    cases += [(int(rng.integers(1, 9)), float(rng.uniform(-2.5, 2.5))) for _ in range(3)]
    for sid, angle in cases:
        want = goal_position_packet(sid, angle)
        got = _bytes_of(f(sid, angle), "your packet")
        if got == want:
            continue
        units = ax12.rad_to_units(angle)
        what = (f"your goal-position packet for servo {sid} at {math.degrees(angle):.1f} deg is {fmt(got)}, "
                f"expected {fmt(want)} ({units} units)")
        big = p.write(sid, robot.ADDR_GOAL_POSITION, units.to_bytes(2, "big"))
        if got == big:
            raise Wrong(what + ": Dynamixel sends the low byte first (little-endian)")
        no_centre = round(angle / robot.SERVO_RAD_PER_UNIT)
        if 0 <= no_centre <= 1023 and got == p.write(sid, robot.ADDR_GOAL_POSITION, p.le_bytes(no_centre, 2)):
            raise Wrong(what + ": angle 0 is the centre of the range, 512 units")
        deg_units = round(angle / math.radians(1) + robot.SERVO_CENTRE)
        if 0 <= deg_units <= 1023 and got == p.write(sid, robot.ADDR_GOAL_POSITION, p.le_bytes(deg_units, 2)):
            raise Wrong(what + f": one unit is {robot.SERVO_DEG_PER_UNIT:.4f} deg, not 1 deg")
        raise Wrong(what)


def _no_complement(body):
    return sum(body) & 0xFF


def _length_without_two(sid, addr, data):
    params = bytes([addr]) + bytes(data)
    body = bytes([sid, len(params), p.WRITE]) + params
    return b"\xff\xff" + body + bytes([p.checksum(body)])


def _big_endian(sid, angle):
    return p.write(sid, robot.ADDR_GOAL_POSITION, ax12.rad_to_units(angle).to_bytes(2, "big"))


register(
    Exercise(
        id="l02_checksum",
        title="the Protocol 1.0 checksum",
        reference=p.checksum,
        tests=[_test_checksum],
        wrong_answers=[
            WrongAnswer(_no_complement, "did you take the complement"),
            WrongAnswer(lambda body: ~sum(body), "& 0xFF"),
        ],
    ),
    Exercise(
        id="l02_write_packet",
        title="a WRITE instruction packet",
        reference=p.write,
        tests=[_test_write_packet],
        wrong_answers=[WrongAnswer(_length_without_two, "plus 2")],
        points=2,
    ),
    Exercise(
        id="l02_goal_position",
        title="the goal-position packet for an angle",
        reference=goal_position_packet,
        tests=[_test_goal_packet],
        wrong_answers=[WrongAnswer(_big_endian, "low byte first")],
    ),
)
