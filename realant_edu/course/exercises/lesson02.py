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


def _packet(servo_id: int, code: int, params: bytes, size_fix: int = 0) -> bytes:
    """A packet built here, for typical wrong answers (``size_fix`` shifts LENGTH)."""
    body = bytes([servo_id, len(params) + 2 + size_fix, code]) + bytes(params)
    return b"\xff\xff" + body + bytes([p.checksum(body)])


# -- checksum ----------------------------------------------------------------------------
def _checksum_cases(rng: np.random.Generator):
    yield bytes([0x05, 0x04, 0x02, 0x24, 0x08])  # READ 8 bytes from 36 (position .. temperature) of servo 5
    yield bytes([0x01, 0x05, 0x03, 0x1E, 0x00, 0x02])  # WRITE goal position 512 to servo 1
    yield bytes([0x01, 0x04, 0x02, 0x2B, 0x01])  # READ 1 byte at 43 (temperature) of servo 1
    yield bytes([0xFE, 0x02, 0x01])  # PING broadcast
    yield bytes([0xFE, 0x0E, 0x83, 0x1E, 0x04] + [0xFF] * 10)  # a sum far above 255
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
        elif got == (~sum(body[1:])) & 0xFF:
            hint = ": the ID is part of the checksum (ID, LENGTH, INSTRUCTION and parameters)"
        elif got == (~sum(body[:-1])) & 0xFF:
            hint = ": `body` has no checksum byte yet: add up every byte of it"
        shown = f"{got:#04x}" if 0 <= got <= 255 else str(got)
        raise Wrong(f"your checksum for packet {fmt(body)} is {shown}, expected {want:#04x}{hint}")


# -- a WRITE packet ----------------------------------------------------------------------
def _test_write_packet(f, rng: np.random.Generator) -> None:
    cases = [(1, robot.ADDR_GOAL_POSITION, bytes([0x00, 0x02])), (7, robot.ADDR_TORQUE_ENABLE, bytes([1])),
             (0xFE, robot.ADDR_MOVING_SPEED, bytes([0x00, 0x02, 0x00, 0x02])), (3, 0, bytes([0]))]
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
            raise Wrong(what + ": only the checksum is off; it covers ID, LENGTH, instruction and parameters, "
                               "not the header")
        raise Wrong(what)


def _length_without_two(sid, addr, data):
    return _packet(sid, p.WRITE, bytes([addr]) + bytes(data), size_fix=-2)


def _no_header(sid, addr, data):
    return p.write(sid, addr, data)[2:]


def _checksum_with_header(sid, addr, data):
    packet = bytearray(p.write(sid, addr, data))
    packet[-1] = (~sum(packet[:-1])) & 0xFF
    return bytes(packet)


# -- goal position from an angle ---------------------------------------------------------
def goal_position_packet(servo_id: int, angle: float) -> bytes:
    """WRITE of the goal position for a servo angle (rad from the centre, counter-clockwise)."""
    return p.write(servo_id, robot.ADDR_GOAL_POSITION, p.le_bytes(ax12.angle_to_units(angle), 2))


def _goal_write(sid: int, units: int) -> bytes:
    return p.write(sid, robot.ADDR_GOAL_POSITION, (int(units) & 0xFFFF).to_bytes(2, "little"))


def _test_goal_packet(f, rng: np.random.Generator) -> None:
    cases = [(1, 0.0), (2, math.radians(60)), (8, math.radians(-40)), (5, math.radians(0.1)),
             (3, math.radians(170)), (4, -3.0), (6, math.radians(150)), (7, -math.pi)]  # the last 4: beyond the range
    cases += [(int(rng.integers(1, 9)), float(rng.uniform(-2.5, 2.5))) for _ in range(3)]
    for sid, angle in cases:
        want = goal_position_packet(sid, angle)
        units = ax12.angle_to_units(angle)
        raw = angle / robot.SERVO_RAD_PER_UNIT + robot.SERVO_CENTRE
        what = (f"your goal-position packet for servo {sid} at {math.degrees(angle):.1f} deg")
        beyond = not 0 <= round(raw) <= robot.SERVO_UNITS_MAX
        try:
            got = _bytes_of(f(sid, angle), "your packet")
        except (ValueError, OverflowError) as e:
            if beyond:
                raise Wrong(f"{what} raised {type(e).__name__}: {e}. That angle is beyond the servo's 300 deg "
                            f"({round(raw)} units): keep the units in 0..1023 (the nearest end of the range)") from None
            raise
        if got == want:
            continue
        what += f" is {fmt(got)}, expected {fmt(want)} ({units} units)"
        if got == _goal_write(sid, round(raw)):
            raise Wrong(what + f": {round(raw)} units is beyond the servo's range: keep the units in 0..1023 "
                               "(an angle past the end goes to the nearest end)")
        if got == p.write(sid, robot.ADDR_GOAL_POSITION, units.to_bytes(2, "big")):
            raise Wrong(what + ": Dynamixel sends the low byte first (little-endian)")
        per_1024 = min(max(round(angle / math.radians(robot.SERVO_RANGE_DEG / 1024) + robot.SERVO_CENTRE), 0), 1023)
        if per_1024 != units and got == _goal_write(sid, per_1024):
            raise Wrong(what + f": one unit is {robot.SERVO_RANGE_DEG:g} / {robot.SERVO_UNITS_MAX} deg "
                               f"(robot.SERVO_DEG_PER_UNIT): the 300 deg span from unit 0 to unit 1023, 1023 steps, "
                               "not 1024")
        truncated = int(min(max(int(raw), 0), robot.SERVO_UNITS_MAX))
        if truncated != units and got == _goal_write(sid, truncated):
            raise Wrong(what + ": round to the NEAREST unit (round()), int() cuts towards zero")
        no_centre = round(angle / robot.SERVO_RAD_PER_UNIT)
        if got == _goal_write(sid, no_centre) or got == _goal_write(sid, min(max(no_centre, 0), 1023)):
            raise Wrong(what + ": angle 0 is the centre of the range, 512 units")
        deg_units = round(math.degrees(angle) + robot.SERVO_CENTRE)
        if got == _goal_write(sid, deg_units) or got == _goal_write(sid, min(max(deg_units, 0), 1023)):
            raise Wrong(what + f": one unit is {robot.SERVO_DEG_PER_UNIT:.4f} deg, not 1 deg")
        raise Wrong(what)


def _big_endian(sid, angle):
    return p.write(sid, robot.ADDR_GOAL_POSITION, ax12.angle_to_units(angle).to_bytes(2, "big"))


def _no_clamp(sid, angle):
    units = round(angle / robot.SERVO_RAD_PER_UNIT + robot.SERVO_CENTRE)
    return p.write(sid, robot.ADDR_GOAL_POSITION, bytes([units & 0xFF, units >> 8]))


def _truncated(sid, angle):
    units = min(max(int(angle / robot.SERVO_RAD_PER_UNIT + robot.SERVO_CENTRE), 0), 1023)
    return p.write(sid, robot.ADDR_GOAL_POSITION, bytes([units & 0xFF, units >> 8]))


def _units_of_1024(sid, angle):
    units = min(max(round(angle / math.radians(300 / 1024) + robot.SERVO_CENTRE), 0), 1023)
    return p.write(sid, robot.ADDR_GOAL_POSITION, bytes([units & 0xFF, units >> 8]))


def _no_centre(sid, angle):
    units = min(max(round(angle / robot.SERVO_RAD_PER_UNIT), 0), 1023)
    return p.write(sid, robot.ADDR_GOAL_POSITION, bytes([units & 0xFF, units >> 8]))


# -- decode a status packet --------------------------------------------------------------
def _as_packet(value, what: str) -> tuple[int, int, bytes]:
    if value is None:
        raise Wrong(f"{what} is None: did you forget to `return` it?")
    if not all(hasattr(value, a) for a in ("servo_id", "code", "params")):
        raise Wrong(f"{what} should be a protocol.Packet(servo_id=..., code=..., params=...), got "
                    f"{type(value).__name__}: {value!r}")
    sid, code, params = value.servo_id, value.code, value.params
    try:
        return int(sid), int(code), bytes(params)
    except (TypeError, ValueError):
        raise Wrong(f"{what}'s fields should be an int, an int and bytes, got {value!r}") from None


def _decode_cases(rng: np.random.Generator):
    yield bytes.fromhex("ff ff 01 02 00 fc")  # servo 1: all is well, no parameters
    yield bytes.fromhex("ff ff 01 03 00 20 db")  # servo 1 answers a 1-byte READ: 0x20
    yield bytes.fromhex("ff ff 01 02 24 d8")  # overheating and overload
    yield bytes.fromhex("ff ff 07 04 00 2a 01 c9")  # servo 7, 2 bytes: 298 little-endian
    for _ in range(3):
        yield p.encode(int(rng.integers(0, 253)), int(rng.choice([0, 0, 4, 32, 36])),
                       bytes(rng.integers(0, 256, int(rng.integers(0, 9))).tolist()))


def _bad_packets(rng: np.random.Generator):
    good = bytes.fromhex("ff ff 01 03 00 20 db")
    yield "a corrupted parameter (the checksum no longer matches)", good[:5] + bytes([0x21]) + good[6:]
    yield "a wrong checksum byte", good[:-1] + bytes([0xDC])
    yield "a missing header", bytes.fromhex("01 03 00 20 db ff")
    yield "a header of FF FE", bytes.fromhex("ff fe 01 03 00 20 db")
    yield "a packet cut short (LENGTH says 3, one parameter, but it is missing)", bytes.fromhex("ff ff 01 03 00 dc")
    yield "a packet with an extra byte after the checksum", good + b"\x00"
    # the checksums of these two match their bytes: only LENGTH gives them away
    yield "a packet whose LENGTH says 2 parameters where there is 1", bytes.fromhex("ff ff 01 04 00 20 da")
    yield "a packet whose LENGTH says no parameters where there is 1", bytes.fromhex("ff ff 01 02 00 20 dc")
    yield "only 4 bytes", bytes.fromhex("ff ff 01 02")


def _test_decode(f, rng: np.random.Generator) -> None:
    for data in _decode_cases(rng):
        want = p.decode(data)
        got = _as_packet(f(data), f"your decoding of {fmt(data)}")
        what = (f"your decoding of {fmt(data)} is servo {got[0]}, code {got[1]:#04x}, params {fmt(got[2])}; expected "
                f"servo {want.servo_id}, code {want.code:#04x}, params {fmt(want.params)}")
        if got == (want.servo_id, want.code, want.params):
            continue
        if got[2] == want.params + data[-1:]:
            raise Wrong(what + ": the last byte is the checksum, not a parameter")
        if got[2] == data[4:-1]:
            raise Wrong(what + ": the parameters start after the ERROR byte (index 5)")
        if got[1] == data[3]:
            raise Wrong(what + ": the ERROR byte comes after LENGTH (index 4)")
        raise Wrong(what)


def _test_decode_refuses(f, rng: np.random.Generator) -> None:
    for label, data in _bad_packets(rng):
        try:
            got = f(data)
        except ValueError:
            continue
        hint = {"a corrupted": "compare the checksum of ID..parameters with the last byte",
                "a wrong checksum": "compare the checksum of ID..parameters with the last byte",
                "a missing header": "a packet starts with FF FF", "a header of": "a packet starts with FF FF",
                "a packet cut": "the packet must have LENGTH + 4 bytes",
                "a packet with": "the packet must have LENGTH + 4 bytes",
                "a packet whose": "the packet must have LENGTH + 4 bytes",
                "only 4": "a packet has at least 6 bytes"}
        advice = next(v for k, v in hint.items() if label.startswith(k))
        raise Wrong(f"your decoder accepted {label}, {fmt(data)}, and returned {got!r}: raise ValueError "
                    f"(protocol.PacketError is one) instead. {advice}")


def _no_checksum_check(data):
    data = bytes(data)
    if len(data) < 6 or data[:2] != p.HEADER or len(data) != data[3] + 4:
        raise p.PacketError("bad packet")
    return p.Packet(data[2], data[4], data[5:-1])


def _params_with_checksum(data):
    packet = p.decode(data)
    return p.Packet(packet.servo_id, packet.code, bytes(data[5:]))


def _no_length_check(data):
    data = bytes(data)
    if len(data) < 6 or data[:2] != p.HEADER or p.checksum(data[2:-1]) != data[-1]:
        raise p.PacketError("bad packet")
    return p.Packet(data[2], data[4], data[5:-1])


# -- SYNC_WRITE: one register on many servos ---------------------------------------------
def _test_sync_write(f, rng: np.random.Generator) -> None:
    stand = robot.Calibration.default().angles_to_units(robot.standing_joint_angles())
    cases = [(robot.ADDR_GOAL_POSITION, 2, {k + 1: int(u) for k, u in enumerate(stand)}),
             (robot.ADDR_TORQUE_ENABLE, 1, {1: 1, 2: 1, 3: 0, 4: 1}),
             (robot.ADDR_GOAL_POSITION, 4, {0: 0x01500010, 1: 0x03600220}),  # goal and speed: the e-manual's example
             (robot.ADDR_TORQUE_LIMIT, 2, {5: 512})]
    for _ in range(2):
        ids = rng.choice(np.arange(1, 30), size=int(rng.integers(1, 9)), replace=False)
        cases.append((robot.ADDR_GOAL_POSITION, 2, {int(i): int(rng.integers(0, 1024)) for i in ids}))
    for addr, size, values in cases:
        want = p.sync_write(addr, size, values)
        got = _bytes_of(f(addr, size, dict(values)), "your packet")
        if got == want or _same_servos_in_another_order(got, want, size):
            continue
        what = (f"your SYNC_WRITE of {size}-byte values {values} at address {addr} is {fmt(got)}, "
                f"expected {fmt(want)}")
        if got[:2] != b"\xff\xff":
            raise Wrong(what + ": a packet starts with the header FF FF")
        if len(got) > 2 and got[2] != p.BROADCAST_ID:
            raise Wrong(what + f": SYNC_WRITE goes to every servo at once: the broadcast ID {p.BROADCAST_ID:#04x}")
        if len(got) > 4 and got[4] != p.SYNC_WRITE:
            raise Wrong(what + f": the SYNC_WRITE instruction is {p.SYNC_WRITE:#04x}")
        if got == _sync_big_endian(addr, size, values):
            raise Wrong(what + ": each value goes low byte first (little-endian)")
        if got == _sync_no_size(addr, size, values):
            raise Wrong(what + ": the parameters start with the address AND the size of each value")
        if len(got) > 3 and got[3] != want[3]:
            raise Wrong(what + f": LENGTH is the number of parameters plus 2 ({want[3]} here)")
        if got[:-1] == want[:-1]:
            raise Wrong(what + ": only the checksum is off")
        raise Wrong(what)


def _same_servos_in_another_order(got: bytes, want: bytes, size: int) -> bool:
    """The packet ``want`` with its servos' blocks (ID and value) in another order, and valid
    (``protocol.decode``: header, length, checksum): as good, since each servo reads its own block."""
    try:
        mine, right = p.decode(got), p.decode(want)
    except p.PacketError:
        return False

    def blocks(params: bytes) -> list[bytes]:  # after the address and the size
        return sorted(params[k:k + 1 + size] for k in range(2, len(params), 1 + size))

    return ((mine.servo_id, mine.code, mine.params[:2]) == (right.servo_id, right.code, right.params[:2])
            and len(mine.params) == len(right.params) and blocks(mine.params) == blocks(right.params))


def _sync_big_endian(addr, size, values):
    params = bytes([addr, size]) + b"".join(bytes([i]) + v.to_bytes(size, "big") for i, v in values.items())
    return _packet(p.BROADCAST_ID, p.SYNC_WRITE, params)


def _sync_no_size(addr, size, values):
    params = bytes([addr]) + b"".join(bytes([i]) + v.to_bytes(size, "little") for i, v in values.items())
    return _packet(p.BROADCAST_ID, p.SYNC_WRITE, params)


def _sync_to_servo_one(addr, size, values):
    params = bytes([addr, size]) + b"".join(bytes([i]) + v.to_bytes(size, "little") for i, v in values.items())
    return _packet(1, p.SYNC_WRITE, params)


register(
    Exercise(
        id="l02_checksum",
        title="the Protocol 1.0 checksum",
        reference=p.checksum,
        tests=[_test_checksum],
        wrong_answers=[
            WrongAnswer(lambda body: sum(body) & 0xFF, "did you take the complement"),
            WrongAnswer(lambda body: ~sum(body), "& 0xFF"),
            WrongAnswer(lambda body: (~(sum(body) + 0xFF + 0xFF)) & 0xFF, "header bytes"),
            WrongAnswer(lambda body: (~sum(body[1:])) & 0xFF, "the ID is part"),
            WrongAnswer(lambda body: (~sum(body[:-1])) & 0xFF, "no checksum byte yet"),
        ],
    ),
    Exercise(
        id="l02_write_packet",
        title="a WRITE instruction packet",
        reference=p.write,
        forbidden=[p.encode],
        tests=[_test_write_packet],
        wrong_answers=[WrongAnswer(_length_without_two, "plus 2"), WrongAnswer(_no_header, "header FF FF"),
                       WrongAnswer(lambda s, a, d: _packet(s, p.READ, bytes([a]) + bytes(d)), "WRITE instruction"),
                       WrongAnswer(_checksum_with_header, "not the header")],
        points=2,
    ),
    Exercise(
        id="l02_goal_position",
        title="the goal-position packet for an angle",
        reference=goal_position_packet,
        forbidden=[ax12.angle_to_units],
        tests=[_test_goal_packet],
        wrong_answers=[WrongAnswer(_big_endian, "low byte first"), WrongAnswer(_no_clamp, "0..1023"),
                       WrongAnswer(_truncated, "NEAREST unit"), WrongAnswer(_no_centre, "512 units"),
                       WrongAnswer(_units_of_1024, "1023 steps, not 1024")],
    ),
    Exercise(
        id="l02_decode_status",
        title="decode and validate a status packet",
        reference=p.decode,
        forbidden=[p.PacketReader],
        tests=[_test_decode, _test_decode_refuses],
        wrong_answers=[WrongAnswer(_no_checksum_check, "compare the checksum"),
                       WrongAnswer(_params_with_checksum, "the last byte is the checksum"),
                       WrongAnswer(_no_length_check, "LENGTH + 4 bytes")],
        points=2,
    ),
    Exercise(
        id="l02_sync_write",
        title="a SYNC_WRITE packet: one register on many servos",
        reference=p.sync_write,
        forbidden=[p.encode, p.write],
        tests=[_test_sync_write],
        wrong_answers=[WrongAnswer(_sync_big_endian, "little-endian"), WrongAnswer(_sync_no_size, "AND the size"),
                       WrongAnswer(_sync_to_servo_one, "broadcast ID")],
        points=2,
    ),
)
