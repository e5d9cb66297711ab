"""Board link figures on the virtual board over a real pty (prints; asserts nothing).

    MUJOCO_GL=egl .venv/bin/python benchmarks/bench_board.py [--seconds 5]

- baseline: raw pty echo round trip (a thread echoes bytes), the floor for any protocol;
- PING round trip through the link protocol and the board core;
- telemetry rate, and its latency (servo reads on the board -> frame decoded on the host,
  host clock via the handshake's clock sync);
- set-point -> telemetry echo: from set_targets() until a telemetry frame reports that
  set-point's sequence number (includes waiting for the next 100 Hz telemetry slot);
- VirtualBackend step period at 20 Hz;
- Python link codec speed (frames encoded + parsed a second).
"""

from __future__ import annotations

import argparse
import os
import select
import statistics
import threading
import time
import tty

import numpy as np


def pct(values, q):
    return float(np.percentile(np.asarray(values) * 1e3, q))


def raw_echo_rtt(n: int = 500) -> list[float]:
    import serial

    master, slave = os.openpty()
    tty.setraw(slave)
    stop = threading.Event()

    def echo():
        while not stop.is_set():
            r, _, _ = select.select([master], [], [], 0.05)
            if r:
                os.write(master, os.read(master, 1024))

    th = threading.Thread(target=echo, daemon=True)
    th.start()
    s = serial.Serial(os.ttyname(slave), 1_000_000, timeout=1)
    out = []
    msg = b"\xa5\x5a" + bytes(10)
    for _ in range(n):
        t = time.perf_counter()
        s.write(msg)
        s.read(len(msg))
        out.append(time.perf_counter() - t)
    stop.set()
    th.join()
    s.close()
    os.close(master)
    os.close(slave)
    return out


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--seconds", type=float, default=5.0)
    args = ap.parse_args()

    from realant_edu import robot
    from realant_edu.hardware import link as L
    from realant_edu.hardware.driver import Board
    from realant_edu.hardware.virtual_backend import VirtualBackend
    from realant_edu.hardware.virtual_board import VirtualBoard

    base = raw_echo_rtt()
    print(f"baseline raw pty echo RTT: median {pct(base, 50):.3f} ms, p99 {pct(base, 99):.3f} ms")

    with VirtualBoard(hold_torso=True) as vb:
        t0 = time.perf_counter()
        board = Board(vb.port)
        print(f"handshake + clock sync + config: {(time.perf_counter() - t0) * 1e3:.1f} ms")
        rtts = []
        for _ in range(300):
            t_send, t_recv, _ = board.ping()
            rtts.append(t_recv - t_send)
        ratio = statistics.median(rtts) / statistics.median(base)
        print(f"PING RTT via link + board core: median {pct(rtts, 50):.3f} ms, p99 {pct(rtts, 99):.3f} ms "
              f"({ratio:.1f}x the raw echo)")

        board.torque(True)
        q = robot.standing_joint_angles()
        lat, echo = [], []
        rng = np.random.default_rng(0)  # random gaps: no phase lock with the 100 Hz telemetry
        n0, t_start = board.telemetry_count, time.monotonic()
        while time.monotonic() - t_start < args.seconds:
            t_send = time.monotonic()
            seq = board.set_targets(q + 0.05 * np.sin(t_send))
            while True:
                tel = board.wait_telemetry(0.5)
                lat.append(tel.latency)
                if tel.last_setpoint_seq == seq:
                    echo.append(tel.host_time - t_send)
                    break
            time.sleep(0.02 + rng.uniform(0, 0.01))
        rate = (board.telemetry_count - n0) / (time.monotonic() - t_start)
        print(f"telemetry: {rate:.1f} Hz; latency median {pct(lat, 50):.2f} ms, p99 {pct(lat, 99):.2f} ms "
              f"(n={len(lat)})")
        print(f"set-point -> telemetry echo: median {pct(echo, 50):.2f} ms, p99 {pct(echo, 99):.2f} ms")
        c = board.link_counters
        print(f"host side: {c.frames} frames, {c.crc_errors} CRC errors, {c.lost} lost; sim overruns "
              f"{vb.robot.overruns}, output bytes dropped {vb.dropped_output}")
        board.close()

    backend = VirtualBackend()
    backend.reset("lying", np.zeros(8), np.random.default_rng(0))
    periods, last = [], time.monotonic()
    for _ in range(int(args.seconds / robot.CONTROL_DT)):
        backend.step(robot.standing_joint_angles())
        now = time.monotonic()
        periods.append(now - last)
        last = now
    backend.close()
    print(f"VirtualBackend step period: mean {np.mean(periods) * 1e3:.2f} ms, std {np.std(periods) * 1e3:.2f} ms, "
          f"max {np.max(periods) * 1e3:.2f} ms (target {robot.CONTROL_DT * 1e3:.0f} ms)")

    tel = L.TelemetryFrame(1, 0, 0, 0, 0, 0, 0, tuple(L.ServoReport(512, 0, 0, 120, 30, 0, 0) for _ in range(8)))
    w, p = L.FrameWriter(), L.FrameParser()
    t = time.perf_counter()
    n = 2000
    for _ in range(n):
        p.feed(w.frame(L.TELEMETRY, tel.pack()))
    dt = time.perf_counter() - t
    print(f"Python codec: {n / dt:.0f} telemetry frames/s encoded+parsed ({dt / n * 1e6:.0f} us each)")


if __name__ == "__main__":
    main()
