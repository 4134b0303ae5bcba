"""The HDF5 run file: contents after a clean stop, and readable after SIGKILL."""
import json
import time

import h5py
import numpy as np

from gouge import Server


def test_contents_after_shutdown(scene_file, cache_dir, tmp_path):
    path = tmp_path / "run.h5"
    with Server(scene=scene_file, cache=cache_dir, run_file=path) as s, s.client() as c:
        c.set_stream(record_every=20, profile_every=100, profile_bins=6)
        c.set_load(tau=0.3e-3)
        c.run(steps=1000)
        c.snapshot(record=True)
        c.query()
    with h5py.File(path, "r") as f:
        assert f.attrs["format"] == "gouge-run"
        assert json.loads(f.attrs["scene_json"])["grains"]["interior"] == 300
        assert f.attrs["unit_stress_pa"] == 1e10 and f.attrs["dt"] > 0
        assert f.attrs["gouge_version"] and f.attrs["protocol_version"] == 1
        steps = f["series/step"][:]
        assert np.array_equal(steps, np.arange(20, 1001, 20))
        assert f["series/tau"][-1] == 0.3e-3
        assert len(f["series/porosity"]) == len(steps)
        assert f["profiles/bins_6/z"].shape == (10, 6)
        commands = [c.decode() for c in f["journal/command"][:]]
        assert commands[:3] == ["stream", "set_load", "run"]
        assert commands[-1] == "shutdown"
        assert f["journal/step"][commands.index("snapshot")] == 1000
        assert json.loads(f["journal/request"][1])["set_load"]["tau"] == 0.3e-3
        kinds = [k.decode() for k in f["events/kind"][:]]
        assert "run_finished" in kinds
        snap = f["snapshots/step_1000"]
        assert snap.attrs["step"] == 1000 and len(snap["x"]) == len(snap["id"])


def test_a_chunked_controlled_run_is_one_run_in_the_file(scene_file, cache_dir, tmp_path):
    # run_controlled steps in 20 chunks; the file shows one run, then a
    # continued chunk closed by Stop, then an ordinary run.
    from gouge.protocols.controllers import run_controlled
    path = tmp_path / "run.h5"
    with Server(scene=scene_file, cache=cache_dir, run_file=path) as s, s.client() as c:
        c.set_load(tau=0.3e-3)
        res = run_controlled(c, lambda frame: None, duration=20 * 2.0, every=2.0)
        assert len(res.series["time"]) == 21
        c.run(duration=2.0, continued=True)
        c.stop()
        c.run(steps=10)
    with h5py.File(path, "r") as f:
        kinds = [k.decode() for k in f["events/kind"][:]]
        details = [d.decode() for d in f["events/detail"][:]]
    runs = [(k, d) for k, d in zip(kinds, details) if k.startswith("run_")]
    assert [k for k, _ in runs] == ["run_started", "run_finished"] * 3
    assert [d for k, d in runs if k == "run_finished"] == ["duration", "stopped", "steps"]


def test_sigkill_leaves_a_readable_file(scene_file, cache_dir, tmp_path):
    path = tmp_path / "killed.h5"
    s = Server(scene=scene_file, cache=cache_dir, run_file=path, flush_seconds=0.3)
    s.start()
    try:
        c = s.client()
        c.set_stream(record_every=10)
        c.set_load(tau=0.3e-3)
        c.run(steps=3000)
        c.start_run(steps=10**8)  # still writing when killed
        time.sleep(1.0)
        s.kill()
    finally:
        s.stop()
    with h5py.File(path, "r") as f:
        steps = f["series/step"][:]
        assert len(steps) >= 300 and np.all(np.diff(steps) == 10)
        commands = [c.decode() for c in f["journal/command"][:]]
        assert "set_load" in commands and "run" in commands
        assert len(f["series/velocity"]) == len(steps)


def test_sigterm_closes_the_file(scene_file, cache_dir, tmp_path):
    import signal

    path = tmp_path / "term.h5"
    s = Server(scene=scene_file, cache=cache_dir, run_file=path, flush_seconds=30)
    s.start()
    c = s.client()
    c.run(steps=500)
    s.kill(signal.SIGTERM)
    assert s.process.returncode == 0
    s.stop()
    with h5py.File(path, "r") as f:  # written at exit despite the long flush period
        assert f["series/step"][-1] == 500
