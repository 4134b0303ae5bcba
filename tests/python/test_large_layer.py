"""A layer too large for the memory available is refused before anything is
allocated, with the estimate in the message; a long preparation says what it
will cost, prints its progress, tells clients how far it is and stops
promptly on SIGTERM or a client's Shutdown or Stop."""
import json
import signal
import subprocess
import time

import pytest

from gouge import Client
from gouge.errors import ServerPreparing
from gouge.server import find_server_binary
from gouge.wire import PROTOCOL_VERSION, pb


def start(scene, tmp_path, *args):
    path = tmp_path / "scene.json"
    path.write_text(json.dumps(scene))
    return subprocess.Popen([str(find_server_binary()), "--scene", str(path), "--bind", "tcp://127.0.0.1:0",
                             "--port-file", str(tmp_path / "ports.json"), "--cache", str(tmp_path / "cache"),
                             *args], stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)


def test_a_layer_over_the_memory_bound_is_refused_with_the_estimate(tmp_path):
    began = time.monotonic()
    server = start({"grains": {"interior": 20_000_000}}, tmp_path, "--max-memory", "2G")
    out, err = server.communicate(timeout=60)
    assert time.monotonic() - began < 10, "refused only after allocating"
    assert server.returncode == 1, err
    assert "scene key 'grains.interior' = 20000000: preparing this layer needs about 15." in err, err
    assert "GB (about 753 bytes per grain, measured), more than the --max-memory limit of 2.0 GB;" in err, err
    assert "interior grains would fit" in err
    assert not (tmp_path / "ports.json").exists()


def test_sigterm_during_a_long_preparation_exits_promptly(tmp_path):
    # 200k grains: minutes to prepare. The server announces the estimate,
    # prints progress within seconds and stops within a few of SIGTERM.
    server = start({"grains": {"interior": 200_000}}, tmp_path)
    lines = []
    deadline = time.monotonic() + 60
    while not any(line.startswith("gouge-server: preparing: ") for line in lines):
        assert time.monotonic() < deadline, lines
        line = server.stderr.readline()
        assert line or server.poll() is None, lines
        lines.append(line)
    assert any("grains: about" in line and "SIGINT or SIGTERM stops it" in line for line in lines), lines
    sent = time.monotonic()
    server.send_signal(signal.SIGTERM)
    out, err = server.communicate(timeout=30)
    assert time.monotonic() - sent < 5, "took too long to stop"
    assert server.returncode == 0, err
    assert "stopped by a signal while preparing the layer: preparation stopped at step" in err
    assert "nothing was saved" in err
    assert not list(tmp_path.glob("cache/*.state"))


def command_endpoint(server, lines):
    """The endpoint the server says answers while it prepares (its stderr)."""
    deadline = time.monotonic() + 60
    while True:
        assert time.monotonic() < deadline, lines
        line = server.stderr.readline()
        assert line or server.poll() is None, lines
        lines.append(line)
        if line.startswith("gouge-server: command endpoint "):
            return line.split()[3]


@pytest.mark.parametrize("command", ["shutdown", "stop"])
def test_a_client_is_told_of_a_long_preparation_and_may_stop_it(tmp_path, command):
    # 200k grains: minutes to prepare. The command socket answers at once:
    # other commands are refused as "preparing" with how far it is, and
    # Shutdown (or Stop) ends the preparation within a step, as SIGTERM does.
    server = start({"grains": {"interior": 200_000}}, tmp_path)
    lines = []
    with Client(command_endpoint(server, lines), timeout=1) as client:
        # A client waits for the layer as for a server not bound yet, and
        # says how far it was when its timeout ran out.
        deadline = time.monotonic() + 60
        while True:
            with pytest.raises(ServerPreparing) as waited:
                client.info()
            if waited.value.state.startswith("preparing the layer: "):
                break
            assert waited.value.state == "loading the layer", waited.value
            assert time.monotonic() < deadline
        assert "s estimated (" in waited.value.state and "%)" in waited.value.state
        assert "still making its layer ready after 1 s" in str(waited.value)
        # What the server itself says (one request, no waiting).
        raw = client.send_raw(pb.Request(protocol=PROTOCOL_VERSION, request_id=7,
                                         run=pb.RunRequest(steps=10)).SerializeToString())
        assert not raw.ok and raw.error.code == "preparing" and raw.error.field == "run"
        assert raw.error.value.startswith("preparing the layer: ")
        assert "shutdown or stop" in raw.error.allowed
        sent = time.monotonic()
        client.request(**{command: getattr(pb, command.capitalize() + "Request")()})
        out, err = server.communicate(timeout=30)
    assert time.monotonic() - sent < 5, "took too long to stop"
    assert server.returncode == 0, err
    assert ("stopped by a Shutdown or Stop command while preparing the layer: preparation "
            "stopped at step") in err, err
    assert not list(tmp_path.glob("cache/*.state"))
    assert not (tmp_path / "ports.json").exists()
