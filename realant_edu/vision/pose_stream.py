"""The pose process: track every frame and publish each pose on a ZeroMQ PUB socket.

Message: two frames, ``[b"pose", msgpack(dict)]`` (msgpack, never pickle). The dict,
format ``realant-pose/1``:

| key            | type                 | meaning |
|----------------|----------------------|---------|
| format         | str                  | "realant-pose/1" |
| seq            | int                  | frame counter of this process, from 0 |
| t              | float                | capture time, s (the frame source's clock: time.monotonic() for a camera) |
| wall_time      | float                | time.time() when the message was sent (s since the epoch) |
| ok             | bool                 | a pose was measured; False: the tag was lost (position etc. are None) |
| position       | [x, y, z] or None    | tracked point (tag plate's top face centre), world frame, m; z above the floor |
| rotation       | 9 floats or None     | body-to-world rotation matrix, row-major |
| rpy            | [r, p, y] or None    | the same as intrinsic Z-Y-X Euler angles, rad |
| reason         | str                  | "ok", or why there is no pose |
| robot_markers  | int                  | markers of the robot's tag board seen (of 4) |
| reprojection_px| float or None        | RMS reprojection error of the tag board's pose |
| edge_width_px  | float or None        | blur of the tag's blurriest marker side (px; ~0.9 sharp) |
| processing_s   | float                | capture to publish (the tracker's share of the latency) |
| body           | 13 floats (optional) | the estimator's body part (obs 0-12), when the process runs one |

Subscribers get only the newest messages they can keep up with (``CONFLATE`` is not used
because it breaks multipart messages; the subscriber drains its queue instead).
"""

from __future__ import annotations

import time
from typing import Callable, Iterable

import numpy as np

DEFAULT_POSE_ADDRESS = "tcp://127.0.0.1:5562"
"""Loopback by default: the pose process and its consumers share one PC."""
POSE_TOPIC = b"pose"
MESSAGE_FORMAT = "realant-pose/1"


def encode_pose(seq: int, result, sent_at: float | None = None, body: np.ndarray | None = None) -> bytes:
    """The msgpack payload for one :class:`~realant_edu.vision.tracker.TrackResult`."""
    import msgpack

    from realant_edu.estimation import rpy_from_matrix

    s = result.sample
    wall = time.time() if sent_at is None else sent_at
    msg = {
        "format": MESSAGE_FORMAT,
        "seq": int(seq),
        "t": float(s.t),
        "wall_time": float(wall),
        "ok": bool(s.ok),
        "position": None if s.position is None else [float(v) for v in s.position],
        "rotation": None if s.rotation is None else [float(v) for v in np.asarray(s.rotation).ravel()],
        "rpy": None if s.rotation is None else [float(v) for v in rpy_from_matrix(s.rotation)],
        "reason": result.reason,
        "robot_markers": int(result.robot_markers),
        "reprojection_px": None if result.reprojection_px is None else float(result.reprojection_px),
        "edge_width_px": None if result.robot_edge_width_px is None else float(result.robot_edge_width_px),
        "processing_s": float(result.processing_s),
    }
    if body is not None:
        msg["body"] = [float(v) for v in body]
    return msgpack.packb(msg, use_bin_type=True)


def decode_pose(payload: bytes) -> dict:
    """A pose message as a dict, with ``position`` (3,) and ``rotation`` (3, 3) as arrays (or None).

    Raises ValueError on anything that is not a realant-pose/1 message.
    """
    import msgpack

    try:
        msg = msgpack.unpackb(payload, raw=False)
    except Exception as e:  # msgpack raises several types for garbage
        raise ValueError(f"not a msgpack pose message ({e})") from None
    if not isinstance(msg, dict) or msg.get("format") != MESSAGE_FORMAT:
        raise ValueError(f"not a {MESSAGE_FORMAT} message: {str(msg)[:80]}")
    if msg["position"] is not None:
        msg["position"] = np.array(msg["position"], dtype=np.float64)
        msg["rotation"] = np.array(msg["rotation"], dtype=np.float64).reshape(3, 3)
    return msg


class PosePublisher:
    """A bound ZeroMQ PUB socket that sends pose messages. ``address`` may end in ``:*``
    (a free port); :attr:`address` then holds the port that was picked."""

    def __init__(self, address: str = DEFAULT_POSE_ADDRESS, context=None):
        import zmq

        self._context = context or zmq.Context.instance()
        self.socket = self._context.socket(zmq.PUB)
        self.socket.setsockopt(zmq.LINGER, 0)
        self.socket.setsockopt(zmq.SNDHWM, 10)
        try:
            self.socket.bind(address)
        except zmq.ZMQError as e:
            self.socket.close()
            raise OSError(f"cannot publish poses on {address}: {e} (is another pose process running?)") from None
        self.address = self.socket.getsockopt_string(zmq.LAST_ENDPOINT)
        self.seq = 0

    def publish(self, result, body: np.ndarray | None = None) -> None:
        self.socket.send_multipart([POSE_TOPIC, encode_pose(self.seq, result, body=body)])
        self.seq += 1

    def close(self) -> None:
        self.socket.close()


class PoseSubscriber:
    """Connects to a pose process; :meth:`latest` returns the newest message (or None)."""

    def __init__(self, address: str = DEFAULT_POSE_ADDRESS, context=None):
        import zmq

        self._zmq = zmq
        self._context = context or zmq.Context.instance()
        self.socket = self._context.socket(zmq.SUB)
        self.socket.setsockopt(zmq.LINGER, 0)
        self.socket.setsockopt(zmq.SUBSCRIBE, POSE_TOPIC)
        self.socket.connect(address)

    def receive(self, timeout_s: float = 1.0) -> dict | None:
        """The next message, waiting up to ``timeout_s``; None on timeout."""
        if not self.socket.poll(int(timeout_s * 1000)):
            return None
        _, payload = self.socket.recv_multipart()
        return decode_pose(payload)

    def latest(self, timeout_s: float = 0.0) -> dict | None:
        """The newest queued message (older ones are dropped); None if there is none."""
        msg = self.receive(timeout_s)
        while msg is not None and self.socket.poll(0):
            _, payload = self.socket.recv_multipart()
            msg = decode_pose(payload)
        return msg

    def close(self) -> None:
        self.socket.close()


def run_pose_process(
    frames: Iterable[tuple[float, np.ndarray]],
    tracker,
    address: str = DEFAULT_POSE_ADDRESS,
    estimator=None,
    on_result: Callable | None = None,
    should_stop: Callable[[], bool] | None = None,
    clock: Callable[[], float] = time.monotonic,
) -> dict:
    """Track each ``(t, image)`` of ``frames`` and publish it; returns counts when the frames end.

    ``estimator`` (optional, a PoseEstimator) adds the body part to each message;
    ``on_result(result, body)`` is called per frame (drawing, saving); ``should_stop()`` ends the loop.
    ``processing_s`` is measured from when a frame arrived here to when it was published.
    """
    from realant_edu.vision.pipeline import TrackingPipeline

    publisher = PosePublisher(address)
    pipeline = TrackingPipeline(tracker, estimator) if estimator is not None else None
    counts = {"frames": 0, "poses": 0, "address": publisher.address}
    try:
        for t, image in frames:
            arrived = clock()
            if pipeline is not None:
                result, body = pipeline.step(image, t)
            else:
                result, body = tracker.track(image, t), None
            result.processing_s = clock() - arrived
            publisher.publish(result, body)
            counts["frames"] += 1
            counts["poses"] += int(result.sample.ok)
            if on_result is not None:
                on_result(result, body)
            if should_stop is not None and should_stop():
                break
    finally:
        publisher.close()
    return counts
