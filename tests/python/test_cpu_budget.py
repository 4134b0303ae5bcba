"""The default thread count is the CPUs the process may use (its affinity
mask, capped by a cgroup quota), not the machine's: under `taskset -c 0` a
4000-grain layer steps on one thread, and gouge-bench and Info say so and
why."""
import json
import os
import shutil
import subprocess
import time

import pytest

from gouge import Client
from gouge.server import find_server_binary

pytestmark = pytest.mark.skipif(shutil.which("taskset") is None, reason="needs taskset (util-linux)")

# 4000 interior grains (the size from which every CPU is used by default),
# prepared only to a loose rest so that the test takes seconds.
LAYER = {"name": "pytest-4k-loose", "grains": {"interior": 4000, "aspect": 2.0, "seed": 2},
         "preparation": {"ke_per_grain": 1e-6}}


@pytest.fixture(scope="module")
def layer_file(tmp_path_factory):
    path = tmp_path_factory.mktemp("scenes") / "layer-4k.json"
    path.write_text(json.dumps(LAYER))
    return path


def bench(cpus, layer_file, cache_dir):
    binary = find_server_binary().with_name("gouge-bench")
    r = subprocess.run(["taskset", "-c", cpus, str(binary), "--scene", str(layer_file), "--steps", "10",
                        "--warmup", "0", "--json", "--cache", str(cache_dir)],
                       capture_output=True, text=True, timeout=300)
    assert r.returncode == 0, r.stderr
    return json.loads(r.stdout.strip().splitlines()[-1])


def test_bench_under_one_cpu_uses_one_thread(layer_file, cache_dir):
    one = bench("0", layer_file, cache_dir)
    assert one["threads"] == 1, one
    assert "1 CPU of the process's affinity mask" in one["threads_source"]


@pytest.mark.skipif(len(os.sched_getaffinity(0)) < 2, reason="needs two CPUs in this process's mask")
def test_bench_under_two_cpus_uses_two_threads(layer_file, cache_dir):
    # What must not change: where two CPUs may be used, a 4k layer uses both.
    first_two = ",".join(str(c) for c in sorted(os.sched_getaffinity(0))[:2])
    two = bench(first_two, layer_file, cache_dir)
    assert two["threads"] == 2, two
    assert "2 CPUs of the process's affinity mask" in two["threads_source"]


def test_info_reports_the_thread_count_and_its_source(layer_file, cache_dir, tmp_path):
    port_file = tmp_path / "ports.json"
    server = subprocess.Popen(["taskset", "-c", "0", str(find_server_binary()), "--scene", str(layer_file),
                               "--bind", "tcp://127.0.0.1:0", "--port-file", str(port_file),
                               "--cache", str(cache_dir)],
                              stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True)
    try:
        deadline = time.monotonic() + 120
        while not port_file.exists():
            assert server.poll() is None, server.stdout.read()
            assert time.monotonic() < deadline, "server not ready"
            time.sleep(0.05)
        with Client(json.loads(port_file.read_text())["command"], timeout=10) as c:
            info = c.info()
        assert info.threads == 1
        assert "affinity mask" in info.threads_source
    finally:
        server.terminate()
        server.wait(timeout=30)
