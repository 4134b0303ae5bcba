"""Fixtures: a real gouge-server on 127.0.0.1 (port 0) with a small scene."""
import json
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[2]
try:
    import gouge  # noqa: F401  (installed, e.g. editable in build/venv)
except ImportError:
    sys.path.insert(0, str(ROOT / "client_py"))

from gouge import Server  # noqa: E402

# ~300 interior grains: preparation takes a fraction of a second.
SMALL_SCENE = {"name": "pytest-small", "grains": {"interior": 300, "aspect": 2.0, "seed": 3},
               "integration": {"c_dt": 0.2}}
WET_SCENE = dict(SMALL_SCENE, name="pytest-wet", fluid={})


@pytest.fixture(scope="session")
def cache_dir(tmp_path_factory):
    return tmp_path_factory.mktemp("cache")


@pytest.fixture(scope="session")
def scene_file(tmp_path_factory):
    path = tmp_path_factory.mktemp("scenes") / "small.json"
    path.write_text(json.dumps(SMALL_SCENE))
    return path


@pytest.fixture(scope="session")
def wet_scene_file(tmp_path_factory):
    path = tmp_path_factory.mktemp("scenes") / "wet.json"
    path.write_text(json.dumps(WET_SCENE))
    return path


@pytest.fixture
def server(scene_file, cache_dir, tmp_path):
    with Server(scene=scene_file, cache=cache_dir, run_file=tmp_path / "run.h5",
                flush_seconds=0.5) as s:
        yield s


@pytest.fixture
def client(server):
    with server.client(timeout=10) as c:
        yield c
