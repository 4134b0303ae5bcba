"""The client installs on its own: a copy of client_py (no build tree, no
generated bindings) pip-installed into a fresh venv over Debian's packages,
offline (docs/install.md), imports and drives a server; and each extra
installs the same way and declares every distribution its modules import."""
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


def _copy_of_client_py(tmp_path: Path) -> Path:
    """Only what git tracks: no gouge/_proto from a build, no egg-info."""
    source = tmp_path / "client_py"
    shutil.copytree(ROOT / "client_py", source,
                    ignore=shutil.ignore_patterns("_proto", "*.egg-info", "__pycache__", "build"))
    assert not (source / "gouge" / "_proto").exists()
    return source


def _install(source: Path, venv: Path, extra: str = "") -> Path:
    """The offline install of docs/install.md: a venv over Debian's packages,
    pip with no index and no build isolation, dependencies resolved (a
    declared distribution that is not there fails here)."""
    subprocess.run(["/usr/bin/python3", "-m", "venv", "--system-site-packages", str(venv)], check=True)
    target = f"{source}[{extra}]" if extra else str(source)
    pip = subprocess.run([str(venv / "bin" / "pip"), "install", "-q", "--no-build-isolation", "--no-index",
                          target], capture_output=True, text=True, timeout=300)
    assert pip.returncode == 0, pip.stdout + pip.stderr
    return venv


@pytest.mark.skipif(shutil.which("protoc") is None, reason="needs protoc (protobuf-compiler)")
def test_copy_of_client_py_installs_and_drives_a_server(tmp_path, server):
    source = _copy_of_client_py(tmp_path)
    venv = _install(source, tmp_path / "venv")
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


#: What each extra promises: the modules that import once it is installed,
#: gouge's and the third-party packages it declares for them. The client
#: alone also reads run files (h5py).
PROMISES = {"": ["gouge", "gouge.cli.main", "zmq", "google.protobuf", "numpy", "h5py", "tqdm"],
            "analysis": ["gouge.analysis", "gouge.figures.loop", "gouge.studies.loop", "gouge.studies.accuracy",
                         "scipy.optimize", "scipy.spatial", "matplotlib.pyplot"],
            "sweep": ["gouge.sweep", "gouge.sweep.execute", "distributed", "dask"],
            "dashboard": ["gouge.dashboard.web", "aiohttp"]}


@pytest.mark.skipif(shutil.which("protoc") is None, reason="needs protoc (protobuf-compiler)")
@pytest.mark.parametrize("extra", list(PROMISES))
def test_each_extra_installs_offline_and_declares_what_it_imports(tmp_path, extra):
    venv = _install(_copy_of_client_py(tmp_path), tmp_path / "venv", extra)
    env = {"PATH": "/usr/bin:/bin", "HOME": str(tmp_path), "MPLBACKEND": "Agg"}  # no PYTHONPATH
    script = Path(__file__).with_name("undeclared_imports.py")
    out = subprocess.run([str(venv / "bin" / "python"), str(script), extra, *PROMISES[extra]],
                         capture_output=True, text=True, timeout=300, cwd=tmp_path, env=env)
    assert out.returncode == 0, out.stderr
    assert json.loads(out.stdout) == {"undeclared": [], "outside_extra": []}
