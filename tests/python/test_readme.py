"""Every command block of README.md runs as written (the tour, the Python
example, the protected server, the dashboard), so the first thing a new user
types works. The only changes made to a command are where it must not
collide with other servers on this machine: a free port instead of 5555, a
packing cache in the test's folder, and this interpreter and server build
instead of build/venv and build/bin."""
import json
import os
import signal
import socket
import subprocess
import sys
import time

import pytest

from gouge.server import find_server_binary
from readme_blocks import ROOT, blocks, commands


def free_port():
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


@pytest.fixture
def env(tmp_path, cache_dir):
    return dict(os.environ, PYTHONPATH=str(ROOT / "client_py"), GOUGE_CACHE=str(cache_dir),
                PYTHONUNBUFFERED="1")


def block_starting(language, first_words):
    found = [text for _, text in blocks(language) if text.lstrip().startswith(first_words)]
    assert len(found) == 1, f"README: expected one ```{language} block starting {first_words!r}"
    return found[0]


def as_here(argv, port, bind_host="127.0.0.1"):
    """The README's argv with this interpreter and server build, and our port."""
    argv = list(argv)
    if argv[0] in ("python", "build/venv/bin/python"):
        argv[0] = sys.executable
    elif argv[0] == "build/bin/gouge-server":
        argv[0] = str(find_server_binary())
    if "--bind" in argv:
        argv[argv.index("--bind") + 1] = f"tcp://{bind_host}:{port}"
    return argv


def wait_for_port(port, process, timeout=120):
    deadline = time.monotonic() + timeout
    while time.monotonic() < deadline:
        assert process.poll() is None, f"the server exited: {process.stdout.read()}"
        try:
            socket.create_connection(("127.0.0.1", port), timeout=0.5).close()
            return
        except OSError:
            time.sleep(0.2)
    raise AssertionError(f"nothing listens on {port} after {timeout} s")


def stop(process):
    if process.poll() is None:
        process.send_signal(signal.SIGTERM)
        try:
            process.wait(timeout=20)
        except subprocess.TimeoutExpired:
            process.kill()
            process.wait()


def test_every_command_block_has_a_test():
    """A new block must be added here, with a test that runs it."""
    firsts = sorted(text.split()[0] + " " + text.split()[1] for _, text in blocks("sh"))
    assert firsts == ["build/venv/bin/python -m", "deploy/quickstart.sh demo", "python -m",
                      "python -m"], firsts
    assert len(blocks("python")) == 1


def test_the_tour_runs_as_written(tmp_path, env):
    port = free_port()
    lines = commands(block_starting("sh", "python -m gouge serve"))
    (serve, background), *verbs = lines
    assert background and serve[3] == "serve"
    server = subprocess.Popen(as_here(serve, port) + ["--bind", f"tcp://127.0.0.1:{port}"],
                              cwd=tmp_path, env=env, stdout=subprocess.PIPE,
                              stderr=subprocess.STDOUT, text=True)
    outputs = []
    try:
        wait_for_port(port, server)
        for argv, in_background in verbs:
            assert not in_background
            out = subprocess.run(as_here(argv, port) + ["--endpoint", f"tcp://127.0.0.1:{port}"],
                                 cwd=tmp_path, env=env, capture_output=True, text=True, timeout=300)
            assert out.returncode == 0, f"README tour: {' '.join(argv)}\n{out.stdout}{out.stderr}"
            outputs.append(out.stdout)
    finally:
        stop(server)
    set_load, run, query, run_on, stream, checkpoint, shut_in = outputs
    run = json.loads(run)
    assert run["reason"] in ("condition:velocity_above", "duration")
    assert run["duration"]["steps"] > 100, "the tour's --until stops at once"
    assert json.loads(query)["tau"] == {"E": 0.0002, "Pa": 2e6}
    assert json.loads(run_on)["max_steps"] > 0
    assert len(stream.splitlines()) == 20
    assert json.loads(checkpoint)["path"] == "layer.state"
    assert (tmp_path / "layer.state").is_file() and (tmp_path / "run.h5").is_file()
    assert "triggered at" in shut_in


def test_serve_stops_its_server_on_sigterm(tmp_path, env):
    """`gouge serve` is the server itself: the SIGTERM a user or a service
    manager sends it stops the server, and nothing is left listening (a
    server started as its child outlived it)."""
    port = free_port()
    serve = subprocess.Popen([sys.executable, "-m", "gouge", "serve", "--scene", "wet-1k", "--bind",
                              f"tcp://127.0.0.1:{port}"], cwd=tmp_path, env=env, stdout=subprocess.PIPE,
                             stderr=subprocess.STDOUT, text=True)
    try:
        wait_for_port(port, serve)
    finally:
        stop(serve)
    with pytest.raises(OSError):
        socket.create_connection(("127.0.0.1", port), timeout=2).close()
    assert "gouge: serving wet-1k" in serve.stdout.read()


def test_the_python_example_runs_as_written(tmp_path, env):
    code = block_starting("python", "from gouge import Server")
    out = subprocess.run([sys.executable, "-c", code], cwd=tmp_path, env=env, capture_output=True,
                         text=True, timeout=300)
    assert out.returncode == 0, out.stdout + out.stderr
    velocity, mu = (float(x) for x in out.stdout.split())
    assert mu > 0 and abs(velocity) < 1
    assert (tmp_path / "layer.state").is_file() and (tmp_path / "run.h5").is_file()


def test_the_protected_server_block_runs_as_written(tmp_path, env):
    port = free_port()
    *preparations, (serve, _) = commands(block_starting("sh", "build/venv/bin/python -m gouge keygen"))
    for argv, _ in preparations:
        out = subprocess.run(as_here(argv, port), cwd=tmp_path, env=env, capture_output=True,
                             text=True, timeout=60)
        assert out.returncode == 0, out.stderr
    server = subprocess.Popen(as_here(serve, port, bind_host="0.0.0.0") + ["--cache", env["GOUGE_CACHE"]],
                              cwd=tmp_path, env=env, stdout=subprocess.PIPE,
                              stderr=subprocess.STDOUT, text=True)
    try:
        wait_for_port(port, server)
        # What the text after the block says alice runs.
        out = subprocess.run([sys.executable, "-m", "gouge", "query", "--endpoint",
                              f"tcp://127.0.0.1:{port}", "--keys", "alice-keys"], cwd=tmp_path,
                             env=env, capture_output=True, text=True, timeout=60)
        assert out.returncode == 0, out.stderr
        assert json.loads(out.stdout)["step"] == 0
    finally:
        stop(server)


def test_the_dashboard_block_runs_as_written(tmp_path, env):
    (argv, _), = commands(block_starting("sh", "python -m gouge dashboard"))
    process = subprocess.Popen(as_here(argv, 0) + ["--port", "0"], cwd=tmp_path, env=env,
                               stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True,
                               start_new_session=True)
    try:
        seen = []
        deadline = time.monotonic() + 120
        while time.monotonic() < deadline:
            line = process.stdout.readline()
            seen.append(line)
            if "?token=" in line or (not line and process.poll() is not None):
                break
        assert any("http://127.0.0.1:" in line and "?token=" in line for line in seen), "".join(seen)
    finally:
        stop(process)
    assert process.returncode == 0


def test_the_quick_start_block_names_what_the_script_does():
    """The quick start installs packages as root and builds (minutes): it runs
    in the deployment check of a fresh clone, not here. What is checked here:
    each line of the block is a verb the script takes."""
    for argv, _ in commands(block_starting("sh", "deploy/quickstart.sh")):
        assert argv[0] == "deploy/quickstart.sh" and argv[1] in ("demo", "test")
    script = (ROOT / "deploy" / "quickstart.sh").read_text()
    assert "demo | test)" in script
    assert subprocess.run(["bash", "-n", str(ROOT / "deploy" / "quickstart.sh")]).returncode == 0
