"""CURVE keys and roles against real servers on 127.0.0.1.

Keys: alice (admin), bob (steer), carol (observe) are listed in the server's
key directory; mallory has a valid key pair the server does not list.
"""
import os
import stat
import subprocess
import sys
import time
from pathlib import Path

import h5py
import pytest
import zmq

from gouge import Client, HandshakeRefused, Server, ServerError
from gouge import keys as gouge_keys
from gouge.wire import pb
from gouge.server import find_server_binary

ROOT = Path(__file__).resolve().parents[2]


def _client_folder(tmp: Path, name: str, server_keys: Path, role=None) -> Path:
    folder = tmp / f"client-{name}"
    public, _ = gouge_keys.keygen(name, folder)
    (folder / "server.key").write_bytes((server_keys / "server.key").read_bytes())
    if role:
        gouge_keys.authorize(public, server_keys, role)
    return folder


@pytest.fixture
def key_tree(tmp_path):
    server_keys = tmp_path / "keys"
    gouge_keys.keygen("server", server_keys)
    folders = {name: _client_folder(tmp_path, name, server_keys, role)
               for name, role in (("alice", "admin"), ("bob", "steer"), ("carol", "observe"),
                                  ("mallory", None))}
    return server_keys, folders


@pytest.fixture
def curve_server(key_tree, scene_file, cache_dir, tmp_path):
    server_keys, folders = key_tree
    (tmp_path / "data").mkdir()
    with Server(scene=scene_file, cache=cache_dir, run_file=tmp_path / "data" / "run.h5",
                keys=server_keys, client_keys=folders["alice"], flush_seconds=0.2) as s:
        yield s, folders


def test_listed_keys_are_served_and_others_are_told_why_not(curve_server):
    server, keys = curve_server
    with server.client(keys=keys["carol"]) as carol:
        assert carol.query().step == 0
    # Refused at the handshake, and said so at once: not a timeout that
    # looks like a dead server.
    with server.client(keys=keys["mallory"], timeout=5.0) as mallory:
        started = time.monotonic()
        with pytest.raises(HandshakeRefused) as refused:
            mallory.query()
        assert refused.value.reason == "key_not_listed" and "not listed" in str(refused.value)
        assert time.monotonic() - started < 2.0
    with Client(server.endpoint, timeout=5.0) as plain:  # no CURVE at all
        with pytest.raises(HandshakeRefused) as refused:
            plain.query()
        assert refused.value.reason == "keys_needed" and "--keys" in str(refused.value)
    # The refused ones did not disturb the server.
    with server.client(keys=keys["bob"]) as bob:
        assert bob.info().scene_name == "pytest-small"


def test_each_role_may_do_what_it_is_given_and_no_more(curve_server):
    server, keys = curve_server
    with server.client(keys=keys["carol"]) as carol, server.client(keys=keys["bob"]) as bob, \
            server.client(keys=keys["alice"]) as alice:
        before = carol.query().state_hash
        for call, needed in ((lambda: carol.set_load(tau=0.4e-3), "steer"),
                             (lambda: carol.start_run(steps=10), "steer"),
                             (lambda: carol.stop(), "steer"),
                             (lambda: carol.checkpoint("c.state"), "admin"),
                             (lambda: carol.shutdown(), "admin")):
            with pytest.raises(ServerError) as e:
                call()
            assert e.value.code == "forbidden"
            assert f"role {needed}" in e.value.allowed and "carol has role observe" in e.value.value
        assert carol.query().state_hash == before
        assert carol.set_stream(every=50)["every"] == 50
        bob.set_load(tau=0.4e-3)
        bob.run(steps=50)
        for call in (lambda: bob.checkpoint("b.state"), lambda: bob.restore("b.state"),
                     lambda: bob.shutdown()):
            with pytest.raises(ServerError) as e:
                call()
            assert e.value.code == "forbidden" and "role admin" in e.value.allowed
        assert not (server.run_file.parent / "b.state").exists()
        assert alice.checkpoint("a.state") == bob.query().state_hash
        assert alice.restore("a.state") == bob.query().state_hash


def test_the_journal_names_the_key_of_each_command(curve_server):
    server, keys = curve_server
    with server.client(keys=keys["bob"]) as bob:
        bob.set_load(tau=0.3e-3)
        bob.run(steps=20)
    with server.client(keys=keys["alice"]) as alice:
        alice.checkpoint("j.state")
        alice.shutdown()
    server.process.wait(timeout=30)
    with h5py.File(server.run_file, "r") as f:
        rows = list(zip(f["journal/command"].asstr()[:], f["journal/client"].asstr()[:]))
    assert ("set_load", "bob") in rows and ("run", "bob") in rows
    assert ("checkpoint", "alice") in rows and ("shutdown", "alice") in rows


def _sub(endpoint, folder):
    socket = zmq.Context.instance().socket(zmq.SUB)
    socket.setsockopt(zmq.LINGER, 0)
    gouge_keys.make_curve_client(socket, gouge_keys.load_client_keys(folder))
    socket.setsockopt(zmq.SUBSCRIBE, b"frame")
    socket.connect(endpoint)
    return socket


def test_the_diagnostics_stream_needs_a_listed_key(curve_server):
    server, keys = curve_server
    listed, unlisted = _sub(server.pub_endpoint, keys["carol"]), _sub(server.pub_endpoint, keys["mallory"])
    try:
        with server.client(keys=keys["bob"]) as bob:
            bob.set_stream(every=10)
            time.sleep(0.3)
            bob.start_run(steps=3000)
            assert listed.poll(10000), "a listed key got no frame"
            frame = pb.Frame()
            frame.ParseFromString(listed.recv_multipart()[1])
            assert frame.observables.step > 0
            assert not unlisted.poll(1000), "an unlisted key got a frame"
            bob.stop()
    finally:
        listed.close()
        unlisted.close()


def test_a_removed_key_is_refused_at_its_next_connection(curve_server, key_tree):
    server, keys = curve_server
    server_keys, _ = key_tree
    with server.client(keys=keys["carol"]) as carol:
        carol.query()
    (server_keys / "observe" / "carol.key").unlink()
    with server.client(keys=keys["carol"], timeout=1.0) as carol:
        with pytest.raises(HandshakeRefused):
            carol.query()


def _server_run(*args, timeout=60):
    return subprocess.run([str(find_server_binary()), *args], capture_output=True, text=True,
                          timeout=timeout)


def test_keys_given_to_a_server_without_keys_are_named_as_the_problem(server, key_tree):
    _, folders = key_tree
    with Client(server.endpoint, timeout=5.0, keys=folders["carol"]) as c:
        with pytest.raises(HandshakeRefused) as refused:
            c.query()
    assert refused.value.reason == "no_keys_on_server" and "drop --keys" in str(refused.value)


def test_a_wrong_server_key_is_named_as_the_problem(curve_server, tmp_path):
    # Carol's own pair, beside another server's public key: the server cannot
    # read her hello and closes before any handshake, which says nothing by
    # itself; the client must still name the cause, and soon.
    server, keys = curve_server
    elsewhere = tmp_path / "elsewhere"
    gouge_keys.keygen("server", elsewhere)
    confused = tmp_path / "carol-confused"
    confused.mkdir()
    for name in ("carol.key", "carol.key_secret"):
        (confused / name).write_bytes((keys["carol"] / name).read_bytes())
    (confused / "carol.key_secret").chmod(0o600)
    (confused / "server.key").write_bytes((elsewhere / "server.key").read_bytes())
    started = time.monotonic()
    with server.client(keys=confused, timeout=10.0) as c:
        with pytest.raises(HandshakeRefused) as refused:
            c.query()
    assert refused.value.reason == "key_mismatch" and "server.key" in str(refused.value)
    assert time.monotonic() - started < 5.0, "named only near the timeout"


def test_the_command_line_says_keys_are_needed_not_that_no_server_runs(curve_server):
    server, keys = curve_server
    out = subprocess.run([sys.executable, "-m", "gouge", "query", "--endpoint", server.endpoint],
                         capture_output=True, text=True, timeout=60,
                         env=dict(os.environ, PYTHONPATH=str(ROOT / "client_py")))
    assert out.returncode == 1
    assert "refused the handshake: it needs keys" in out.stderr
    assert "is a server running there" not in out.stderr and "Traceback" not in out.stderr


def test_remote_binding_needs_keys_and_says_how_to_make_them(scene_file):
    out = _server_run("--scene", str(scene_file), "--allow-remote", "--bind", "tcp://0.0.0.0:0")
    assert out.returncode == 2 and "without --keys" in out.stderr
    assert "python -m gouge keygen server" in out.stderr
    out = _server_run("--scene", str(scene_file), "--bind", "tcp://0.0.0.0:0")
    assert out.returncode == 2 and "not a loopback address" in out.stderr and "keygen" in out.stderr


def test_a_secret_key_others_can_read_is_refused(key_tree, scene_file, cache_dir):
    server_keys, _ = key_tree
    os.chmod(server_keys / "server.key_secret", 0o644)
    out = _server_run("--scene", str(scene_file), "--cache", str(cache_dir), "--keys",
                      str(server_keys), "--bind", "tcp://127.0.0.1:0")
    assert out.returncode == 1 and "chmod 600" in out.stderr


def test_keys_inside_the_data_directory_are_refused(tmp_path, scene_file, cache_dir):
    gouge_keys.keygen("server", tmp_path / "keys")
    out = _server_run("--scene", str(scene_file), "--cache", str(cache_dir), "--keys",
                      str(tmp_path / "keys"), "--data-dir", str(tmp_path), "--bind",
                      "tcp://127.0.0.1:0")
    assert out.returncode == 1 and "must not contain one another" in out.stderr


def test_keygen_command_line(tmp_path, scene_file, cache_dir):
    env = dict(os.environ, PYTHONPATH=str(ROOT / "client_py"))

    def gouge(*args):
        return subprocess.run([sys.executable, "-m", "gouge", *args], capture_output=True,
                              text=True, env=env, timeout=60)

    assert gouge("keygen", "server", "--out", str(tmp_path / "keys")).returncode == 0
    out = gouge("keygen", "dan", "--out", str(tmp_path / "dan"), "--server-keys",
                str(tmp_path / "keys"), "--role", "steer")
    assert out.returncode == 0, out.stderr
    assert stat.S_IMODE((tmp_path / "dan" / "dan.key_secret").stat().st_mode) == 0o600
    assert stat.S_IMODE((tmp_path / "keys" / "server.key_secret").stat().st_mode) == 0o600
    assert (tmp_path / "keys" / "steer" / "dan.key").is_file()
    again = gouge("keygen", "dan", "--out", str(tmp_path / "dan"))
    assert again.returncode == 1 and "exists" in again.stderr
    with Server(scene=scene_file, cache=cache_dir, keys=tmp_path / "keys",
                client_keys=None) as server:
        out = gouge("set-load", "--tau", "3e-4", "--endpoint", server.endpoint, "--keys",
                    str(tmp_path / "dan"))
        assert out.returncode == 0, out.stderr
        out = gouge("shutdown", "--endpoint", server.endpoint, "--keys", str(tmp_path / "dan"))
        assert out.returncode == 1 and "forbidden" in out.stderr
