"""The servo bus itself, driven from the PC through a U2D2 / USB2Dynamixel adapter (or the
virtual servo bus): Protocol 1.0 over pyserial. For assembly: find servos, set their IDs.

    with ServoBusPort("/dev/ttyUSB0") as bus:
        print(bus.scan())          # {id: model number}
        bus.set_id(1, 5)           # the servo with ID 1 becomes ID 5
"""

from __future__ import annotations

import time

from realant_edu import robot
from realant_edu.hardware import ax12
from realant_edu.hardware import protocol as p


class ServoBusError(RuntimeError):
    """A servo did not answer, or answered with an error."""


class ServoBusPort:
    """A Protocol 1.0 master on a serial port (half duplex: one packet, then its answer)."""

    def __init__(self, port: str, baud: int = robot.SERVO_BUS_BAUD, timeout: float = 0.02, retries: int = 2) -> None:
        import serial

        try:
            self._serial = serial.Serial(port, baud, timeout=timeout)
        except (serial.SerialException, OSError) as e:
            raise ServoBusError(f"cannot open {port}: {e} (see `realant board --list`)") from None
        self.port, self.timeout, self.retries = port, timeout, retries
        self._reader = p.PacketReader()

    def transact(self, packet: bytes, expect_reply: bool = True, retries: int | None = None) -> p.Packet | None:
        """Send one instruction packet and wait for its status packet (None if none came after
        ``retries`` tries: a lost packet on a half-duplex bus is common enough to try again)."""
        tries = 1 + ((self.retries if retries is None else retries) if expect_reply else 0)
        for _ in range(tries):
            self._serial.reset_input_buffer()
            self._reader = p.PacketReader()
            self._serial.write(packet)
            if not expect_reply:
                return None
            end = time.monotonic() + self.timeout
            while time.monotonic() < end:
                got = self._reader.feed(self._serial.read(max(1, self._serial.in_waiting)))
                if got:
                    return got[0]
        return None

    def ping(self, servo_id: int) -> bool:
        return self.transact(p.ping(servo_id)) is not None

    def read(self, servo_id: int, name: str) -> int:
        reg = ax12.register(name)
        reply = self.transact(p.read(servo_id, reg.address, reg.size))
        if reply is None or len(reply.params) != reg.size:
            raise ServoBusError(f"servo {servo_id} did not answer a read of {name} on {self.port}")
        return int.from_bytes(reply.params, "little")

    def write(self, servo_id: int, name: str, value: int) -> None:
        reg = ax12.register(name)
        if not reg.writable:
            raise ServoBusError(f"{name} is read-only")
        reply = self.transact(p.write(servo_id, reg.address, p.le_bytes(value, reg.size)))
        if reply is None:
            raise ServoBusError(f"servo {servo_id} did not acknowledge writing {name}={value} on {self.port}")
        if reply.code:
            raise ServoBusError(f"servo {servo_id} reported {p.decode_errors(reply.code)} writing {name}={value}")

    def scan(self, ids=range(0, p.MAX_ID + 1)) -> dict[int, int]:
        """IDs that answer a PING, with their model number (12 for an AX-12A)."""
        found = {}
        for i in ids:
            if self.transact(p.ping(i), retries=1) is not None:
                found[i] = self.read(i, "model_number")
        return found

    def set_id(self, old: int, new: int) -> None:
        """Give the servo with ID ``old`` the ID ``new`` (refuses if ``new`` is taken)."""
        if not 0 <= new <= p.MAX_ID:
            raise ValueError(f"new ID {new} is outside 0..{p.MAX_ID}")
        if not self.ping(old):
            raise ServoBusError(f"no servo with ID {old} answers on {self.port} (`realant board scan --direct`)")
        if old != new and self.ping(new):
            raise ServoBusError(f"ID {new} is already taken on {self.port}: connect one servo at a time")
        self.write(old, "id", new)
        if not self.ping(new):
            raise ServoBusError(f"the servo did not answer as ID {new} after the change")

    def close(self) -> None:
        self._serial.close()

    def __enter__(self) -> "ServoBusPort":
        return self

    def __exit__(self, *exc) -> None:
        self.close()


class PortServoBus:
    """The board core's :class:`~realant_edu.hardware.board_core.ServoBus` over a ServoBusPort."""

    def __init__(self, port: ServoBusPort) -> None:
        self.port = port

    def read(self, servo_id: int, address: int, length: int) -> tuple[bytes, int] | None:
        reply = self.port.transact(p.read(servo_id, address, length), retries=0)
        if reply is None or reply.servo_id != servo_id or len(reply.params) != length:
            return None
        return reply.params, reply.code

    def write(self, servo_id: int, address: int, data: bytes) -> bool:
        return self.port.transact(p.write(servo_id, address, data)) is not None

    def sync_write(self, address: int, size: int, ids, values) -> None:
        self.port.transact(p.sync_write(address, size, dict(zip(ids, values))), expect_reply=False)
