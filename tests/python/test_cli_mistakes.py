"""What a new user tripped on: every mistake ends in one clear line, nothing
hangs, nothing is silently taken in the wrong unit."""
import json
import os
import subprocess
import sys
import time
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[2]


def gouge_cli(*args, timeout=60, cwd=None, env_extra=None):
    env = dict(os.environ, PYTHONPATH=str(ROOT / "client_py"), **(env_extra or {}))
    return subprocess.run([sys.executable, "-m", "gouge", *args], capture_output=True, text=True,
                          env=env, timeout=timeout, cwd=cwd)


def one_line_error(out):
    assert out.returncode != 0
    assert "Traceback" not in out.stderr, out.stderr
    return out.stderr.strip().splitlines()[-1]


def test_stream_returns_on_an_idle_server(server):
    start = time.monotonic()
    out = gouge_cli("stream", "--count", "2", "--timeout", "3", "--endpoint", server.endpoint)
    assert time.monotonic() - start < 15
    line = one_line_error(out)
    assert "nothing published within 3 s" in line and "no run is going on" in line


def test_stream_every_leaves_the_server_cadence_alone(client, server):
    before = client.set_stream()["every"]
    started = client.start_run(steps=10 ** 7)
    try:
        out = gouge_cli("stream", "--every", str(before * 7), "--count", "3", "--timeout", "10",
                        "--endpoint", server.endpoint)
    finally:
        client.stop()
    assert out.returncode == 0, out.stderr
    steps = [json.loads(line)["state"]["step"] for line in out.stdout.splitlines()]
    assert len(steps) == 3 and all(b - a >= before * 7 for a, b in zip(steps, steps[1:]))
    assert client.set_stream()["every"] == before, "a viewer changed the server's frame cadence"
    assert started["run_id"] > 0


def test_misspelt_condition_and_missing_threshold(server):
    line = one_line_error(gouge_cli("run", "--until", "failur", "--endpoint", server.endpoint))
    assert "'failur'" in line and "failure" in line
    line = one_line_error(gouge_cli("run", "--until", "velocity_above", "--endpoint", server.endpoint))
    assert "needs a threshold" in line


def test_snapshot_into_a_missing_folder(server, tmp_path):
    line = one_line_error(gouge_cli("snapshot", str(tmp_path / "nope" / "s.npz"),
                                    "--endpoint", server.endpoint))
    assert "does not exist" in line and "nope" in line


def test_duration_shorter_than_a_step_is_refused(client, server):
    step_before = client.query().step
    line = one_line_error(gouge_cli("run", "--duration", "0.01", "--endpoint", server.endpoint))
    assert "shorter than one time step" in line and "0.01s" in line
    assert client.query().step == step_before
    out = gouge_cli("run", "--duration", "5", "--endpoint", server.endpoint)
    assert out.returncode == 0 and "read as 5 t0" in out.stderr


def test_si_number_where_e_is_expected(server):
    line = one_line_error(gouge_cli("set-load", "--tau", "2e6", "--endpoint", server.endpoint))
    assert "set_load.tau" in line and "units of E" in line and "2MPa" in line


def test_scene_in_pa_without_units_says_how_it_was_read(cache_dir, tmp_path):
    from gouge import Server, ServerExited

    with pytest.raises(ServerExited) as e:
        with Server(scene={"name": "pa", "grains": {"interior": 50}, "load": {"sigma_n": 1e7}},
                    cache=cache_dir):
            pass
    assert "units of E" in str(e.value) and "SI" in str(e.value)


def test_p_inj_range_is_stated_once(wet_scene_file, cache_dir):
    from gouge import Server, ServerError

    with Server(scene=wet_scene_file, cache=cache_dir) as s, s.client() as c:
        messages = []
        for p in (1.5e-3, 20e-3, -1e-4):  # above sigma_n, above 10·sigma_n, negative
            with pytest.raises(ServerError) as e:
                c.set_load(p_inj=p)
            messages.append(e.value.allowed.split(" (")[0])
        assert messages == ["0 ≤ p_inj < sigma_n = 0.001 E"] * 3


def test_no_server_answers_at_once_with_a_hint(tmp_path):
    start = time.monotonic()
    line = one_line_error(gouge_cli("info", "--endpoint", "tcp://127.0.0.1:9"))
    assert time.monotonic() - start < 5
    assert "connection refused" in line and "gouge serve" in line
    help_text = gouge_cli("query", "--help").stdout
    assert "tcp://127.0.0.1:5555" in help_text


def test_serve_and_server_share_the_cache_rule(tmp_path, monkeypatch):
    from gouge.server import default_cache_dir, find_server_binary

    monkeypatch.delenv("GOUGE_CACHE", raising=False)
    binary = find_server_binary()
    expected = default_cache_dir(binary)
    assert expected == binary.resolve().parent.parent / "cache"
    # Outside the checkout, serve still names (and would use) the same folder.
    out = gouge_cli("serve", "--scene", "no-such-scene", "--bind", "tcp://127.0.0.1:0", cwd=tmp_path)
    assert f"packings cached in {expected}" in out.stdout
    assert not (tmp_path / "build").exists()


def test_checkpoint_prints_what_it_wrote(server, tmp_path):
    # A name in the server's data directory (its run file's folder, tmp_path).
    out = gouge_cli("checkpoint", "a.state", "--endpoint", server.endpoint)
    assert out.returncode == 0, out.stderr
    written = json.loads(out.stdout)
    assert written["path"] == "a.state" and len(written["state_hash"]) == 16
    assert (tmp_path / "a.state").is_file()
    assert written["step"] >= 0 and set(written["time"]) == {"t0", "s"}


def test_condition_is_exported():
    import gouge

    assert gouge.condition("arrest", 1e-5).threshold == 1e-5


def test_sweep_and_battery_refuse_a_worker_count_below_one(tmp_path):
    line = one_line_error(gouge_cli("accuracy", "--out", str(tmp_path / "battery"), "--workers", "0"))
    assert "workers 0" in line and "allowed 1 or more" in line
    assert not (tmp_path / "battery").exists(), "a refused battery must not start its sweeps"
    line = one_line_error(gouge_cli("sweep", str(ROOT / "experiments" / "dry-600-seeds.json"),
                                    "--out", str(tmp_path / "sweep"), "--workers", "0"))
    assert line.startswith("gouge sweep:") and "workers 0" in line and "allowed 1 or more" in line
