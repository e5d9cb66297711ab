"""The message module: round trips, and every kind of bad input refused with a reason."""

import msgpack
import numpy as np
import pytest

from realant_edu.runtime import messages as m


def _telemetry(**over):
    fields = dict(seq=3, stamp=1.5, board_time=0.25, joint_pos=np.linspace(-0.1, 0.7, 8),
                  joint_vel=np.zeros(8), torque_on=True, command_seq=7)
    fields.update(over)
    return fields


def test_round_trip_keeps_values_dtypes_and_shapes():
    rot = np.eye(3)[[1, 0, 2]]
    frames = m.encode("pose", seq=1, stamp=2.0, found=True, position=np.array([0.1, -0.2, 0.05]),
                      rotation=rot, latency=0.03, quality={"markers": 4})
    topic, body = m.decode(frames)
    assert topic == "pose"
    np.testing.assert_array_equal(body["rotation"], rot)
    assert body["position"].dtype == np.float64 and body["quality"] == {"markers": 4}


def test_optional_fields_come_back_as_none():
    _, body = m.decode(m.encode("telemetry", **_telemetry()))
    assert body["temperature"] is None and body["command_seq"] == 7


@pytest.mark.parametrize("frames, words", [
    ([b"telemetry"], "2 frames"),
    ([b"nonsense", b"\x80"], "unknown topic"),
    ([b"telemetry", b"\xc1\xc1garbage"], "not valid msgpack"),
    ([b"telemetry", msgpack.packb([1, 2])], "must be a map"),
    ([b"telemetry", b"x" * (m.TELEMETRY.max_bytes + 1)], "over its limit"),
])
def test_malformed_messages_are_refused_with_a_reason(frames, words):
    with pytest.raises(m.MessageError, match=words):
        m.decode(frames)


def test_wrong_version_names_both_versions():
    topic, body = m.encode("telemetry", **_telemetry())
    raw = msgpack.unpackb(body, raw=False, ext_hook=lambda c, d: msgpack.ExtType(c, d))
    raw["v"] = m.VERSION + 1
    with pytest.raises(m.MessageError, match=f"version {m.VERSION + 1}.*speaks {m.VERSION}"):
        m.decode([topic, msgpack.packb(raw)])


def test_wrong_shape_missing_and_unknown_fields():
    with pytest.raises(m.MessageError, match=r"shape \(8,\)"):
        m.encode("telemetry", **_telemetry(joint_pos=np.zeros(7)))
    with pytest.raises(m.MessageError, match="lacks its field 'torque_on'"):
        fields = _telemetry()
        del fields["torque_on"]
        m.encode("telemetry", **fields)
    with pytest.raises(m.MessageError, match="unknown fields"):
        m.encode("telemetry", **_telemetry(extra=1))
    with pytest.raises(m.MessageError, match="non-finite"):
        m.encode("telemetry", **_telemetry(joint_vel=np.full(8, np.nan)))


def test_object_arrays_and_lying_byte_counts_are_refused():
    ext = msgpack.ExtType(m.ARRAY_EXT, msgpack.packb(["|O", [1], b"12345678"]))
    body = msgpack.packb({"v": m.VERSION, "seq": 1, "stamp": 0.0, "found": True, "position": ext, "latency": 0.0})
    with pytest.raises(m.MessageError, match="not allowed"):
        m.decode([b"pose", body])
    ext = msgpack.ExtType(m.ARRAY_EXT, msgpack.packb(["<f8", [3], b"1234"]))
    body = msgpack.packb({"v": m.VERSION, "seq": 1, "stamp": 0.0, "found": True, "position": ext, "latency": 0.0})
    with pytest.raises(m.MessageError, match="does not match"):
        m.decode([b"pose", body])


def test_topic_must_belong_to_the_socket():
    with pytest.raises(m.MessageError, match="does not belong"):
        m.decode(m.encode("telemetry", **_telemetry()), expect=("command",))


def test_describe_lists_every_topic():
    text = m.describe()
    for topic in m.SPECS:
        assert f"`{topic}`" in text
