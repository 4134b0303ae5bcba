"""Starting and stopping a local gouge-server (tests, notebooks, scripts)."""
from __future__ import annotations

import functools
import json
import os
import shutil
import signal
import subprocess
import tempfile
import time
from pathlib import Path
from typing import Optional, Sequence, Union

from gouge.client import Client
from gouge.errors import GougeError, ServerExited


def find_server_binary() -> Path:
    """$GOUGE_SERVER, else $GOUGE_BUILD_DIR/bin/gouge-server, else build/bin
    next to the source tree, else gouge-server on PATH."""
    candidates = []
    if os.environ.get("GOUGE_SERVER"):
        candidates.append(Path(os.environ["GOUGE_SERVER"]))
    if os.environ.get("GOUGE_BUILD_DIR"):
        candidates.append(Path(os.environ["GOUGE_BUILD_DIR"]) / "bin" / "gouge-server")
    candidates.append(Path(__file__).resolve().parents[2] / "build" / "bin" / "gouge-server")
    on_path = shutil.which("gouge-server")
    if on_path:
        candidates.append(Path(on_path))
    for c in candidates:
        if c.is_file() and os.access(c, os.X_OK):
            return c
    raise GougeError("gouge-server not found: build it (cmake --build build) or set GOUGE_SERVER")


def _die_with_parent(parent: int):
    """In the child before exec: SIGKILL when the parent thread dies (Linux
    prctl PR_SET_PDEATHSIG), and exit at once if the parent process ``parent``
    already has."""
    import ctypes

    ctypes.CDLL(None, use_errno=True).prctl(1, signal.SIGKILL)  # 1 = PR_SET_PDEATHSIG
    if os.getppid() != parent:
        os._exit(1)


def default_cache_dir(binary: Path) -> Path:
    """Where prepared packings are kept unless told: $GOUGE_CACHE, else
    ``cache/`` beside the server's ``bin/`` folder (``build/cache`` for a
    build tree). One rule for ``Server()`` and ``python -m gouge serve``, so
    both reuse the same packings whatever the current folder."""
    return Path(os.environ.get("GOUGE_CACHE") or Path(binary).resolve().parent.parent / "cache")


class Server:
    """A gouge-server on a free loopback port, as a context manager.

    scene: a built-in name, a path to a scene JSON file, or a dict (written to
    a temporary file). restore: start from a checkpoint instead. run_file: HDF5
    run file to record. cache: directory of prepared packings (default
    default_cache_dir). data_dir: where clients' Checkpoint and Restore names
    live (default: the run file's folder; none without a run file). keys: the
    server's key directory (--keys: CURVE, clients need a listed key);
    client_keys: the keys ``client()`` uses by default and ``stop()`` shuts
    down with (without them, stop() sends SIGTERM). ``endpoint`` and
    ``pub_endpoint`` are set once the server is ready; ``client()`` connects
    to it.

    For a server owned by a batch task (gouge.sweep): ``log_path`` appends its
    output to that file instead of a temporary one; ``own_group`` starts it in
    a process group of its own (so ``stop()``/``kill()`` reach anything it
    started) that is killed when the thread that started it dies, so a lost
    worker leaves no server behind; ``cwd`` is its working directory.
    """

    def __init__(self, scene: Union[str, dict, os.PathLike, None] = None, run_file=None,
                 restore=None, cache=None, binary=None, args: Sequence[str] = (),
                 startup_timeout: float = 120.0, flush_seconds: Optional[float] = None,
                 data_dir=None, keys=None, client_keys=None,
                 log_path=None, own_group: bool = False, cwd=None):
        if (scene is None) == (restore is None):
            raise ValueError("give exactly one of scene and restore")
        self._scene = scene
        self._restore = restore
        self.run_file = None if run_file is None else Path(run_file)
        self._binary = Path(binary) if binary else find_server_binary()
        self._cache = Path(cache) if cache else default_cache_dir(self._binary)
        self._args = list(args)
        self._startup_timeout = startup_timeout
        self._flush_seconds = flush_seconds
        self.data_dir = None if data_dir is None else Path(data_dir)
        self.keys = None if keys is None else Path(keys)
        self.client_keys = client_keys
        self._tmp = None
        self._log_path = None if log_path is None else Path(log_path)
        self._own_group = own_group
        self._cwd = cwd
        self.process: Optional[subprocess.Popen] = None
        self.endpoint = ""
        self.pub_endpoint = ""

    def __enter__(self) -> "Server":
        self.start()
        return self

    def __exit__(self, *exc):
        self.stop()

    def start(self):
        self._tmp = tempfile.TemporaryDirectory(prefix="gouge-server-")
        tmp = Path(self._tmp.name)
        port_file = tmp / "ports.json"
        command = [str(self._binary), "--bind", "tcp://127.0.0.1:0", "--port-file", str(port_file),
                   "--cache", str(self._cache)]
        if self._restore is not None:
            command += ["--restore", os.fspath(self._restore)]
        else:
            scene = self._scene
            if isinstance(scene, dict):
                path = tmp / "scene.json"
                path.write_text(json.dumps(scene))
                scene = path
            command += ["--scene", os.fspath(scene)]
        if self.run_file is not None:
            command += ["--run-file", str(self.run_file)]
        if self._flush_seconds is not None:
            command += ["--flush-seconds", str(self._flush_seconds)]
        if self.data_dir is not None:
            command += ["--data-dir", str(self.data_dir)]
        if self.keys is not None:
            command += ["--keys", str(self.keys)]
        command += self._args
        if self._log_path is None:
            self._log_path = tmp / "server.log"
        self._log = open(self._log_path, "ab")
        self._log.write(f"$ {' '.join(command)}\n".encode())
        self._log.flush()
        self._log_start = self._log.tell()
        self.process = subprocess.Popen(command, stdout=self._log, stderr=subprocess.STDOUT,
                                        stdin=subprocess.DEVNULL, cwd=self._cwd,
                                        start_new_session=self._own_group,
                                        preexec_fn=(functools.partial(_die_with_parent, os.getpid())
                                                    if self._own_group else None))
        deadline = time.monotonic() + self._startup_timeout
        while not port_file.exists():
            if self.process.poll() is not None:
                raise ServerExited(f"gouge-server exited with status {self.process.returncode}",
                                   self.log())
            if time.monotonic() > deadline:
                self.kill()
                raise ServerExited(f"gouge-server not ready after {self._startup_timeout:g} s",
                                   self.log())
            time.sleep(0.02)
        ports = json.loads(port_file.read_text())
        self.endpoint, self.pub_endpoint = ports["command"], ports["pub"]
        return self

    def client(self, timeout: float = 10.0, keys=None) -> Client:
        """A client of this server, with `keys` or else the server's client_keys."""
        return Client(self.endpoint, timeout=timeout,
                      keys=keys if keys is not None else self.client_keys,
                      server_alive=lambda: self.process is not None and self.process.poll() is None)

    def log(self) -> str:
        """This server's output so far (last 4 kB)."""
        try:
            with open(self._log_path, "rb") as f:
                f.seek(max(self._log_start, f.seek(0, os.SEEK_END) - 4096))
                return f.read().decode(errors="replace")
        except (OSError, AttributeError):
            return ""

    @property
    def pid(self) -> int:
        return self.process.pid

    def kill(self, sig: int = signal.SIGKILL):
        """Sends `sig` (default SIGKILL) and waits for the process."""
        if self.process and self.process.poll() is None:
            if self._own_group:
                os.killpg(self.process.pid, sig)
            else:
                self.process.send_signal(sig)
            self.process.wait(timeout=30)

    def stop(self, timeout: float = 20.0):
        """Shutdown command, then SIGTERM, then SIGKILL; returns the exit status."""
        if self.process is None:
            return None
        if self.process.poll() is None:
            if self.keys is not None and self.client_keys is None:
                self.process.terminate()  # no key to send Shutdown with; SIGTERM stops cleanly
            else:
                try:
                    with self.client(timeout=min(timeout, 5.0)) as c:
                        c.shutdown()
                except GougeError:
                    self.process.terminate()
            try:
                self.process.wait(timeout=timeout)
            except subprocess.TimeoutExpired:
                self.kill(signal.SIGTERM)
                try:
                    self.process.wait(timeout=5)
                except subprocess.TimeoutExpired:
                    self.kill()
        self._log.close()
        if self._tmp is not None:
            self._tmp.cleanup()
            self._tmp = None
        return self.process.returncode
