"""Bad input: an error reply naming the field, the value and what is allowed;
the server keeps running and its state is untouched."""
import math
import os
import random

import pytest

from gouge import Client, ServerError, ServerTimeout
from gouge.wire import pb


def _request(**command):
    return pb.Request(protocol=1, request_id=7, **command)


def _hash(client):
    return client.query().state_hash


def _refused(client, reply):
    assert not reply.ok
    return reply.error


def test_random_bytes(client):
    before = _hash(client)
    error = _refused(client, client.send_raw(b"\xff\x00garbage\x13\x37" * 3))
    assert error.code == "bad_message"
    assert _hash(client) == before


def test_truncated_message(client):
    data = _request(checkpoint=pb.CheckpointRequest(path="a/rather/long/path.state")).SerializeToString()
    error = _refused(client, client.send_raw(data[:-4]))
    assert error.code == "bad_message"


def test_oversized_message(client):
    error = _refused(client, client.send_raw(b"\x00" * (2 << 20)))
    assert error.code == "bad_message"
    assert error.value == f"{2 << 20} bytes"
    assert "at most" in error.allowed
    client.info()


def test_wrong_protocol_version(client):
    data = pb.Request(protocol=2, request_id=5, info=pb.InfoRequest()).SerializeToString()
    reply = client.send_raw(data)
    error = _refused(client, reply)
    assert (error.code, error.field, error.value, error.allowed) == ("wrong_protocol", "protocol", "2", "1")
    assert reply.request_id == 5


def test_unknown_command(client):
    data = pb.Request(protocol=1, request_id=9).SerializeToString() + b"\xfa\x06\x00"
    error = _refused(client, client.send_raw(data))
    assert error.code == "unknown_command"


@pytest.mark.parametrize("field", ["tau", "sigma_n"])
@pytest.mark.parametrize("value", [math.nan, math.inf, -math.inf])
def test_non_finite_loads(client, field, value):
    before = client.query()
    with pytest.raises(ServerError) as e:
        client.set_load(**{field: value})
    assert e.value.field == f"set_load.{field}"
    assert e.value.value in ("nan", "inf", "-inf")
    assert e.value.allowed == "a finite number"
    after = client.query()
    assert (after.tau, after.sigma_n, after.state_hash) == (before.tau, before.sigma_n, before.state_hash)


def test_non_finite_run_and_ramp(client):
    with pytest.raises(ServerError) as e:
        client.run(duration=math.nan)
    assert e.value.field == "run.duration"
    with pytest.raises(ServerError) as e:
        client.set_load(tau=1e-4, ramp=math.inf)
    assert e.value.field == "set_load.ramp"


def test_negative_sigma_n(client):
    with pytest.raises(ServerError) as e:
        client.set_load(sigma_n=-1e-3)
    assert e.value.code == "invalid_value"
    assert (e.value.field, e.value.value) == ("set_load.sigma_n", "-0.001")
    assert "0 < sigma_n" in e.value.allowed
    assert client.query().sigma_n == pytest.approx(1e-3)


def test_p_inj_in_a_dry_scene(client):
    with pytest.raises(ServerError) as e:
        client.set_load(p_inj=1e-4)
    assert e.value.field == "set_load.p_inj" and "dry" in e.value.allowed


def test_p_inj_at_or_above_sigma_n(wet_scene_file, cache_dir):
    from gouge import Server

    with Server(scene=wet_scene_file, cache=cache_dir) as s, s.client() as c:
        assert c.info().wet
        with pytest.raises(ServerError) as e:
            c.set_load(p_inj=1e-3)
        assert e.value.field == "set_load.p_inj" and "p_inj < sigma_n" in e.value.allowed
        with pytest.raises(ServerError) as e:
            c.set_load(p_inj=2e-3, sigma_n=1.5e-3)
        assert e.value.field == "set_load.p_inj"
        c.set_load(p_inj=0.5e-3)
        assert c.query().p_inj == 0.5e-3
        # The scene does not set fluid.allow_opening, so the request flag alone is refused.
        with pytest.raises(ServerError) as e:
            c.set_load(p_inj=1e-3, allow_p_inj_at_or_above_sigma_n=True)
        assert "fluid.allow_opening" in e.value.allowed


def test_unreadable_checkpoint(client, tmp_path):
    """The server's data directory is tmp_path (the run file's folder)."""
    before = _hash(client)
    (tmp_path / "folder").mkdir()
    for name, rule in [("missing.state", "an existing file"), ("folder", "a regular file")]:
        with pytest.raises(ServerError) as e:
            client.restore(name)
        assert (e.value.code, e.value.field, e.value.value) == ("invalid_path", "restore.path", name)
        assert rule in e.value.allowed
    (tmp_path / "junk.state").write_bytes(os.urandom(4000))
    with pytest.raises(ServerError) as e:
        client.restore("junk.state")
    assert (e.value.code, e.value.field) == ("io_error", "restore.path")
    with pytest.raises(ServerError) as e:
        client.checkpoint("nonexistent/dir/x.state")
    assert (e.value.code, e.value.field) == ("invalid_path", "checkpoint.path")
    assert "existing folder" in e.value.allowed
    assert _hash(client) == before


def test_ten_thousand_random_messages_then_a_session(client):
    rng = random.Random(1234)
    valid = [_request(info=pb.InfoRequest()).SerializeToString(),
             _request(set_load=pb.SetLoadRequest(tau=2e-4)).SerializeToString(),
             _request(query=pb.QueryRequest(profile_bins=3)).SerializeToString()]
    sock = client._socket
    before = _hash(client)
    received = 0

    def drain(until, timeout_ms=2000):
        nonlocal received
        while received < until and sock.poll(timeout_ms):
            sock.recv_multipart()
            received += 1

    for k in range(10_000):
        # Replies are read 64 behind at most: a peer that reads none gets
        # only 256 queued (docs/deploy.md, "Greedy peers").
        if k % 64 == 0:
            drain(k)
        kind = k % 4
        if kind == 0:
            data = bytes(rng.getrandbits(8) for _ in range(rng.randint(0, 64)))
        elif kind == 1:  # mutate a valid message
            data = bytearray(rng.choice(valid))
            for _ in range(rng.randint(1, 4)):
                data[rng.randrange(len(data))] = rng.getrandbits(8)
            data = bytes(data)
        elif kind == 2:  # truncate a valid message
            v = rng.choice(valid)
            data = v[:rng.randrange(len(v))]
        else:  # odd framing
            sock.send_multipart([b"", b"x", b"y"])
            continue
        sock.send_multipart([b"", data])
    # Drain the replies (they are all answered, errors or not).
    drain(10_000)
    assert not sock.poll(500)  # and no more than one reply each
    assert received == 10_000
    # A normal run of commands afterwards, and the state moved only if a mutated
    # message happened to be a valid set_load.
    client.set_load(tau=2e-4)
    result = client.run(steps=200)
    assert result.reason == "steps"
    assert client.query().step == result.end_step
    assert before != 0


def test_timeout_on_silent_endpoint():
    import time

    with Client("tcp://127.0.0.1:9", timeout=0.5) as c:  # nothing listens there
        start = time.monotonic()
        with pytest.raises(ServerTimeout):
            c.info()
        assert time.monotonic() - start < 2


def test_timeout_on_killed_server(server):
    # A client that only knows the endpoint waits out its timeout; the
    # server's own client sees the process gone and says so.
    from gouge.errors import ServerExited
    plain, own = Client(server.endpoint, timeout=1.0), server.client(timeout=30.0)
    plain.info()
    own.info()
    server.kill()
    with pytest.raises(ServerTimeout):
        plain.query()
    with pytest.raises(ServerExited):
        own.query()
    plain.close()
    own.close()
