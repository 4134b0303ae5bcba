#!/usr/bin/env python3
"""The unit starts the server: deploy/gouge-server.service's ExecStartPre= and
ExecStart=, run in the unit's sandbox (unit_sandbox.py: its seccomp filter,
mounts, user and capabilities), serve a session that touches every kind of
work the server does — info, a run with streaming, a query, a recorded
snapshot, a checkpoint and a restore — and stop with status 0, leaving a run
file in the state directory.

  check_unit_sandbox.py BUILD/bin/gouge-server [UNIT]

Exit 77 (skipped) where the sandbox cannot be built (not root, no
python3-seccomp, no unshare).
"""
import json
import atexit
import os
import shutil
import signal
import socket
import subprocess
import sys
import tempfile
import time
from pathlib import Path

HERE = Path(__file__).resolve().parent
ROOT = HERE.parents[1]
sys.path.insert(0, str(ROOT / "client_py"))
sys.path.insert(0, str(HERE))

import unit_sandbox  # noqa: E402

SKIP = 77
SCENE = {"name": "unit-small", "grains": {"interior": 300, "aspect": 2.0, "seed": 3},
         "integration": {"c_dt": 0.2}}


def free_port():
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


def fail(message, log=""):
    print(f"check_unit_sandbox: {message}")
    if log:
        print(log)
    sys.exit(1)


def main():
    binary = Path(sys.argv[1]).resolve()
    unit = Path(sys.argv[2]) if len(sys.argv) > 2 else ROOT / "deploy" / "gouge-server.service"
    if os.geteuid() != 0:
        print("check_unit_sandbox: skipped: needs root (namespaces, mounts)")
        return SKIP
    try:
        import seccomp  # noqa: F401
        from gouge import Client, keys
    except ImportError as e:
        print(f"check_unit_sandbox: skipped: {e}")
        return SKIP

    # Not under /tmp: the sandbox mounts an empty /tmp (PrivateTmp=).
    work = Path(tempfile.mkdtemp(prefix="unit-sandbox-", dir=str(ROOT / "build")
                                 if (ROOT / "build").is_dir() else None))
    os.chmod(work, 0o755)
    atexit.register(shutil.rmtree, work, True)
    state = work / "state"
    (state / "keys" / "admin").mkdir(parents=True)
    (state / "scene.json").write_text(json.dumps(SCENE))
    client_keys = work / "client"
    public, _ = keys.keygen("tester", client_keys)
    keys.authorize(public, state / "keys", "admin")
    port = free_port()
    assignments = [f"GOUGE_SCENE={unit_sandbox.STATE_MOUNT}/scene.json",
                   f"GOUGE_BIND=tcp://127.0.0.1:{port}",
                   f"GOUGE_PUB_BIND=tcp://127.0.0.1:{free_port()}"]
    extra = sys.argv[3:]  # e.g. --strace FILE, for the probe in docs/deploy.md
    log_path = work / "server.log"
    with open(log_path, "w") as log:
        server = subprocess.Popen(
            [sys.executable, str(HERE / "unit_sandbox.py"), "run", str(unit), str(state)]
            + assignments + extra,
            env=dict(os.environ, GOUGE_SERVER_BINARY=str(binary)), stdout=log,
            stderr=subprocess.STDOUT, start_new_session=True)

    def kill():
        # unshare ignores SIGTERM; SIGKILL to it takes its namespace's
        # processes along (--kill-child).
        try:
            os.killpg(server.pid, signal.SIGKILL)
        except ProcessLookupError:
            pass
        server.wait()

    def log_text():
        return log_path.read_text()

    deadline = time.time() + 120
    while "command endpoint" not in log_text():
        if server.poll() is not None:
            fail(f"the server exited with status {server.returncode} before serving", log_text())
        if time.time() > deadline:
            kill()
            fail("the server did not start within 120 s", log_text())
        time.sleep(0.2)

    try:
        server_key = (state / "keys" / "server.key").read_bytes()
        (client_keys / "server.key").write_bytes(server_key)
        with Client(f"tcp://127.0.0.1:{port}", keys=client_keys, timeout=30,
                    server_alive=lambda: server.poll() is None) as c:
            info = c.info()
            stream = c.stream(events=True, frames=True)
            # A run that lasts until stopped, so that frames still come when
            # the subscription takes.
            c.start_run(steps=10**9)
            next(stream)  # the diagnostics socket works through the sandbox too
            stream.close()
            c.stop()
            state_now = c.query(profile_bins=8)
            c.snapshot(record=True)
            c.checkpoint("a.state")
            c.restore("a.state")
            c.run(steps=50)
            c.shutdown()
    except Exception as e:  # noqa: BLE001 — any failure of the session fails the check
        kill()
        fail(f"the session failed: {type(e).__name__}: {e}", log_text())
    try:
        status = server.wait(timeout=60)
    except subprocess.TimeoutExpired:
        kill()
        fail("the server did not stop within 60 s of Shutdown", log_text())
    if status != 0:
        fail(f"the server stopped with status {status}", log_text())
    run_file = state / "data" / "run.h5"
    if not run_file.is_file() or run_file.stat().st_size == 0:
        fail(f"no run file at {run_file}", log_text())
    if not (state / "data" / "a.state").is_file():
        fail("the checkpoint a.state was not written", log_text())
    print(f"the unit's sandbox ran scene {info.scene_name!r} to step {state_now.step} and stopped "
          f"cleanly; run file {run_file.stat().st_size} bytes")
    return 0


if __name__ == "__main__":
    sys.exit(main())
