"""Finding the board: the serial ports that could be a RealAnt, with what they look like."""

from __future__ import annotations

import glob
from dataclasses import dataclass

# USB vendor:product IDs of the adapters a RealAnt is driven through
KNOWN_USB: dict[tuple[int, int], str] = {
    (0x0483, 0x5740): "STM32 virtual COM port: an OpenCM9.04 (RealAnt board firmware)",
    (0x0403, 0x6014): "FTDI FT232H: a ROBOTIS U2D2 (direct servo bus, Protocol 1.0)",
    (0x0403, 0x6001): "FTDI FT232R: a USB2Dynamixel or a USB-serial adapter",
    (0x2341, 0x8057): "Arduino Nano 33 IoT (RealAnt main board v1.2)",
}


@dataclass(frozen=True)
class PortInfo:
    device: str
    description: str
    guess: str  # what it probably is, for people


def list_ports() -> list[PortInfo]:
    """Serial ports on this machine, likeliest RealAnt ports first."""
    from serial.tools import list_ports as lp

    out = []
    for p in lp.comports():
        guess = KNOWN_USB.get((p.vid, p.pid), "") if p.vid is not None else ""
        if not guess and "ACM" in p.device:
            guess = "USB CDC serial device: perhaps an OpenCM9.04"
        out.append(PortInfo(p.device, p.description or "", guess))
    for dev in sorted(glob.glob("/dev/rfcomm*")):
        out.append(PortInfo(dev, "Bluetooth serial (rfcomm)", "perhaps the HC-06 of a wireless RealAnt (115200 baud)"))
    out.sort(key=lambda p: (not p.guess, p.device))
    from realant_edu.hardware.virtual_board import virtual_ports

    out += [PortInfo(port, "pseudo-terminal", kind) for port, kind in virtual_ports()]
    return out


def probe(device: str, baud: int = 1_000_000, timeout: float = 1.0) -> str:
    """Try the RealAnt handshake on a port; a one-line answer for people."""
    from realant_edu.hardware.driver import Board, BoardError

    try:
        board = Board(device, baud=baud, timeout=timeout)
    except (BoardError, ValueError) as e:
        return f"not a RealAnt board ({e})"
    info = board.info
    board.close()
    return f"RealAnt {info.kind}, firmware {info.firmware[0]}.{info.firmware[1]}, protocol {info.protocol}"


def find_board(baud: int = 1_000_000, timeout: float = 1.0) -> str:
    """The first port where a RealAnt board (or a virtual one) answers the handshake.

    Raises BoardError listing what was tried when none does.
    """
    from realant_edu.hardware.driver import BoardError

    tried = []
    for info in list_ports():
        answer = probe(info.device, baud=baud, timeout=timeout)
        if answer.startswith("RealAnt"):
            return info.device
        tried.append(f"{info.device}: {answer}")
    raise BoardError("no RealAnt board found. Tried:\n  " + "\n  ".join(tried or ["(no serial ports at all)"])
                     + "\nPlug the board in, or start one with `realant board virtual`.")
