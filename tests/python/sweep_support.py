"""Helpers of the sweep tests: tiny specs and changed copies, running the CLI as a process,
waiting for a case folder to reach a state, and whether a pid is alive."""
import copy
import json
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[2]

#: 300 grains, prepared in about a second; a steady_shear case of a few
#: thousand t0 runs a few seconds.
TINY_SCENE = {"name": "sweep-tiny", "grains": {"interior": 300, "aspect": 2.0, "seed": 3},
              "integration": {"c_dt": 0.2}}


def steady_spec(hold=300.0, taus=(0.4,), **extra):
    spec = {"name": "test", "scene": TINY_SCENE,
            "protocol": {"name": "steady_shear",
                         "settings": {"tau_over_sigma_n": list(taus), "hold": hold,
                                      "window": hold / 2, "sample_every": 25.0}},
            "checkpoint_every_s": 0.3}
    spec.update(extra)
    return spec


def changed(spec: dict, path, value) -> dict:
    """A copy of ``spec`` with the key at ``path`` (a tuple of keys) set to
    ``value``, or removed for ``value`` KeyError (missing sections are made)."""
    spec = copy.deepcopy(spec)
    node = spec
    for key in path[:-1]:
        node = node.setdefault(key, {})
    if value is KeyError:
        del node[path[-1]]
    else:
        node[path[-1]] = value
    return spec


def write_spec(folder: Path, spec: dict) -> Path:
    path = folder / "spec.json"
    path.write_text(json.dumps(spec))
    return path


def environment(cache: Path) -> dict:
    env = dict(os.environ)
    env["PYTHONPATH"] = os.pathsep.join([str(ROOT / "client_py"), str(ROOT / "tests" / "python"),
                                         env.get("PYTHONPATH", "")])
    env["GOUGE_CACHE"] = str(cache)
    return env


def _as_from_a_terminal() -> None:
    # A shell ignores SIGINT in what it starts in the background, and the
    # child inherits that (Python then installs no KeyboardInterrupt): a
    # suite started with `&` would see a Ctrl-C do nothing. The sweep gets
    # SIGINT as a terminal's foreground job has it.
    signal.signal(signal.SIGINT, signal.SIG_DFL)


def start_sweep(spec_path: Path, out: Path, cache: Path, *args: str) -> subprocess.Popen:
    """``python -m gouge sweep`` as a process of its own (so it can be killed)."""
    return subprocess.Popen([sys.executable, "-m", "gouge", "sweep", str(spec_path), "--out", str(out),
                             "--no-progress", "--no-figures", *args],
                            env=environment(cache), stdout=subprocess.PIPE, stderr=subprocess.STDOUT,
                            text=True, start_new_session=True, preexec_fn=_as_from_a_terminal)


def run_sweep(spec_path: Path, out: Path, cache: Path, *args: str, timeout: float = 300.0):
    p = start_sweep(spec_path, out, cache, *args)
    output, _ = p.communicate(timeout=timeout)
    return p.returncode, output


def statuses(out: Path) -> dict:
    result = {}
    for folder in sorted((out / "cases").glob("*")):
        try:
            result[folder.name] = json.loads((folder / "status.json").read_text())
        except (OSError, ValueError):
            result[folder.name] = {"state": "pending"}
    return result


def wait_for(predicate, timeout: float = 120.0, what: str = "condition"):
    deadline = time.monotonic() + timeout
    while time.monotonic() < deadline:
        value = predicate()
        if value:
            return value
        time.sleep(0.1)
    raise AssertionError(f"timed out after {timeout:g} s waiting for {what}")


def running_with_checkpoint(out: Path):
    """(case id, status) of a running case that has written a resume point."""
    for case_id, s in statuses(out).items():
        if s.get("state") == "running" and s.get("checkpoint") and (out / "cases" / case_id / "resume.json").exists():
            return case_id, s
    return None


def alive(pid: int) -> bool:
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    try:  # a zombie is dead for our purposes
        with open(f"/proc/{pid}/stat") as f:
            return f.read().split(")")[-1].split()[0] != "Z"
    except OSError:
        return False


def results(out: Path, case_id: str) -> dict:
    return json.loads((out / "cases" / case_id / "results.json").read_text())
