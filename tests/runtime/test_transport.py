"""Sockets: a receiver never crashes on garbage; CURVE lets in only clients with the keys."""

import pytest
import zmq

from realant_edu.runtime import messages
from realant_edu.runtime.transport import Addresses, Receiver, Security, bind_address, make_keys, open_socket, send


@pytest.fixture
def ctx():
    c = zmq.Context()
    yield c
    c.destroy(linger=0)


def _pair(ctx, address, security=None, client_security=None):
    rep = open_socket(ctx, zmq.REP, address, bind=True, security=security)
    req = open_socket(ctx, zmq.REQ, address, bind=False, security=client_security)
    return rep, req


def test_receiver_counts_and_skips_bad_messages(ctx):
    a = Addresses.free_loopback()
    pub = open_socket(ctx, zmq.PUB, a.control_pub, bind=True)
    sub = open_socket(ctx, zmq.SUB, a.control_pub, bind=False)
    r = Receiver(sub, ("fault",), "test")
    good = dict(seq=0, stamp=1.0, code="watchdog", detail="d", safe=True)
    for _ in range(50):  # slow joiner: wait until the subscription is through
        send(pub, "fault", **good)
        if r.recv(20):
            break
    pub.send_multipart([b"fault", b"\x93garbage"])
    pub.send_multipart([b"fault"])
    pub.send_multipart([b"fault", b"x" * (messages.FAULT.max_bytes + 10)])
    send(pub, "fault", **good)
    got = []
    for _ in range(20):
        m = r.recv(50)
        if m:
            got.append(m)
            break
    assert got and got[0][1]["code"] == "watchdog"
    assert r.counters["rejected"] == 3 and "over its limit" in r.counters["last_error"]


def test_curve_admits_the_key_holder_only(ctx, tmp_path):
    keys = make_keys(tmp_path / "keys")
    other = make_keys(tmp_path / "other")
    server = Security(keys, ctx)
    try:
        address = Addresses.free_loopback().rollout_rep
        rep, req = _pair(ctx, address, server, Security(keys, ctx))
        send(req, "status_request", request_id="a")
        assert rep.poll(3000), "a client with the keys must get through"
        assert messages.decode(rep.recv_multipart())[1]["request_id"] == "a"
        stranger = open_socket(ctx, zmq.REQ, address, bind=False, security=Security(other, ctx))
        send(stranger, "status_request", request_id="b")
        plain = open_socket(ctx, zmq.REQ, address, bind=False)
        send(plain, "status_request", request_id="c")
        assert not rep.poll(1000), "clients without the keys must not get through"
    finally:
        server.close()


def test_missing_key_folder_says_how_to_make_one(ctx, tmp_path):
    with pytest.raises(FileNotFoundError, match="realant robot keys"):
        Security(tmp_path, ctx)


def test_addresses_round_trip_and_binding():
    a = Addresses.free_loopback()
    assert Addresses.from_dict(a.to_dict()) == a and len(set(a.to_dict().values())) == len(a.to_dict())
    assert bind_address("tcp://robot-laptop:5555") == "tcp://*:5555"
    assert bind_address("tcp://127.0.0.1:5555") == "tcp://127.0.0.1:5555"
    with pytest.raises(ValueError, match="unknown address names"):
        Addresses.from_dict({"rollout": "tcp://x:1"})
