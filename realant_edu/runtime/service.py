"""What every runtime process shares: logging, stopping on SIGINT/SIGTERM, a heartbeat."""

from __future__ import annotations

import logging
import os
import signal
import sys
import threading
from typing import Any

from realant_edu.runtime import messages
from realant_edu.runtime.transport import send


def setup_logging(name: str, level: str = "INFO") -> logging.Logger:
    """Log lines to stderr, prefixed with the process's name (the supervisor shows them)."""
    logging.basicConfig(level=getattr(logging, level.upper(), logging.INFO), stream=sys.stderr,
                        format=f"%(asctime)s {name}[{os.getpid()}] %(levelname)s %(message)s", datefmt="%H:%M:%S")
    return logging.getLogger(f"realant.runtime.{name}")


def stop_on_signals() -> threading.Event:
    """An event set by SIGINT or SIGTERM, so a loop can finish and make the robot safe."""
    stop = threading.Event()

    def handler(signum, frame):  # noqa: ARG001
        stop.set()

    for sig in (signal.SIGINT, signal.SIGTERM):
        signal.signal(sig, handler)
    return stop


class Heartbeat:
    """Sends a ``status`` message on a PUB socket at most every ``period`` s."""

    def __init__(self, sock, process: str, period: float = 0.5) -> None:
        self.sock, self.process, self.period = sock, process, period
        self._next = 0.0

    def __call__(self, state: str, counters: dict[str, Any], force: bool = False) -> None:
        now = messages.now()
        if force or now >= self._next:
            send(self.sock, "status", process=self.process, stamp=now, pid=os.getpid(), state=state,
                 counters={k: v for k, v in counters.items() if isinstance(v, (int, float, str, bool))})
            self._next = now + self.period


def raise_priority(nice: int = -10) -> bool:
    """Ask for a higher scheduling priority (a smaller nice value) for a process on the 20 Hz path.

    The control process, the rollout server and the virtual world sleep most of the time but
    must wake on time; on a busy machine this keeps their clock steady. Without the right
    (an ordinary user), it quietly keeps the normal priority.
    """
    try:
        current = os.getpriority(os.PRIO_PROCESS, 0)
        if current > nice:
            os.setpriority(os.PRIO_PROCESS, 0, nice)
        return True
    except (PermissionError, OSError, AttributeError):
        return False
