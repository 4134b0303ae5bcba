"""gouge-replay on a run that restored an earlier checkpoint: the journal is
replayed in the order it was recorded (not by step), every series row and
every recorded state hash comes out the same, and a checkpoint overwritten
since the run is refused by name."""
import subprocess

import h5py

from gouge import Server
from gouge.server import find_server_binary


def replay(scene_file, cache_dir, run):
    return subprocess.run([str(find_server_binary().parent / "gouge-replay"), "--scene",
                           str(scene_file), "--cache", str(cache_dir), str(run)],
                          capture_output=True, text=True, timeout=300)


def test_a_run_with_a_restore_replays_and_a_changed_checkpoint_is_refused(scene_file, cache_dir,
                                                                           tmp_path):
    run = tmp_path / "run.h5"
    with Server(scene=scene_file, cache=cache_dir, run_file=run, flush_seconds=0.2) as s, \
            s.client() as c:
        c.set_stream(record_every=10)
        c.set_load(tau=3e-4)
        c.run(steps=600)
        c.checkpoint("branch.state")
        c.run(steps=400)
        c.restore("branch.state")  # back to step 600
        c.set_load(tau=1e-4)
        c.run(steps=500)
    with h5py.File(run, "r") as f:
        steps = f["series/step"][:]
        assert (steps[1:] < steps[:-1]).any()  # the record goes back in time
        assert len(f["hashes/step"]) >= 1
        assert f["journal/state_hash"][:].any()

    done = replay(scene_file, cache_dir, run)
    assert done.returncode == 0, done.stderr
    assert "(1 restores)" in done.stdout and "identical bit for bit" in done.stdout

    # The checkpoint overwritten by another state after the run.
    with Server(scene=scene_file, cache=cache_dir, run_file=tmp_path / "other.h5",
                data_dir=tmp_path) as s, s.client() as c:
        c.run(steps=650)
        c.checkpoint("branch.state")
    refused = replay(scene_file, cache_dir, run)
    assert refused.returncode == 1
    assert "checkpoint branch.state has changed since the run" in refused.stderr, refused.stderr
