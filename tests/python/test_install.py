"""The client installs on its own: a copy of client_py (no build tree, no
generated bindings) pip-installed into a fresh venv imports and drives a
server."""
import filecmp
import json
import shutil
import subprocess
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[2]


def test_packaged_protocol_is_the_repository_protocol():
    assert filecmp.cmp(ROOT / "proto" / "gouge.proto", ROOT / "client_py" / "proto" / "gouge.proto",
                       shallow=False), "client_py/proto/gouge.proto differs from proto/gouge.proto: copy it"


@pytest.mark.skipif(shutil.which("protoc") is None, reason="needs protoc (protobuf-compiler)")
def test_copy_of_client_py_installs_and_drives_a_server(tmp_path, server):
    source = tmp_path / "client_py"
    # Only what git tracks: no gouge/_proto from a build, no egg-info.
    shutil.copytree(ROOT / "client_py", source,
                    ignore=shutil.ignore_patterns("_proto", "*.egg-info", "__pycache__", "build"))
    assert not (source / "gouge" / "_proto").exists()
    venv = tmp_path / "venv"
    subprocess.run(["/usr/bin/python3", "-m", "venv", "--system-site-packages", str(venv)], check=True)
    pip = subprocess.run([str(venv / "bin" / "pip"), "install", "-q", "--no-build-isolation",
                          "--no-deps", str(source)], capture_output=True, text=True, timeout=300)
    assert pip.returncode == 0, pip.stdout + pip.stderr
    shutil.rmtree(source)  # the installed package must not need its source
    script = ("import sys, gouge, gouge.wire as p\n"
              "assert 'site-packages' in p.pb.__file__, p.pb.__file__\n"
              "with gouge.Client(sys.argv[1], timeout=10) as c:\n"
              "    c.set_load(tau=0.3e-3)\n"
              "    r = c.run(steps=100)\n"
              "    print(r.end_step - r.start_step, c.query().tau)\n")
    env = {"PATH": "/usr/bin:/bin", "HOME": str(tmp_path)}  # no GOUGE_BUILD_DIR, no PYTHONPATH
    out = subprocess.run([str(venv / "bin" / "python"), "-c", script, server.endpoint],
                         capture_output=True, text=True, timeout=120, cwd=tmp_path, env=env)
    assert out.returncode == 0, out.stderr
    assert out.stdout.split() == ["100", "0.0003"]
    cli = subprocess.run([str(venv / "bin" / "gouge"), "query", "--si", "--endpoint", server.endpoint],
                         capture_output=True, text=True, timeout=60, cwd=tmp_path, env=env)
    assert cli.returncode == 0, cli.stderr
    assert json.loads(cli.stdout)["tau"]["Pa"] == pytest.approx(3e6)
