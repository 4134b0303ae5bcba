"""python -m gouge: argparse subcommands."""
import os
import subprocess
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[2]


def _run(*args):
    env = dict(os.environ, PYTHONPATH=str(ROOT / "client_py"))
    return subprocess.run([sys.executable, "-m", "gouge", *args], capture_output=True, text=True,
                          env=env, timeout=60)


def test_help_lists_commands():
    out = _run("--help")
    assert out.returncode == 0
    for name in ("info", "query", "set-load", "run", "pause", "resume", "snapshot", "checkpoint",
                 "restore", "stream", "shutdown"):
        assert name in out.stdout


def test_query_against_a_server(server):
    out = _run("query", "--endpoint", server.endpoint)
    assert out.returncode == 0, out.stderr
    assert '"porosity"' in out.stdout
    out = _run("info", "--endpoint", "tcp://127.0.0.1:9", "--timeout", "0.3")
    assert out.returncode == 1 and "no server at tcp://127.0.0.1:9" in out.stderr
