"""A full disk stops the recording, not the server. On a 2 MiB tmpfs holding
the run file and the checkpoints (mounting needs root; skipped otherwise):
clients get an error event saying recording stopped, the server keeps
stepping and answering, a checkpoint that does not fit is refused and leaves
no temporary behind, the server stops with status 0, and the run file opens
with every series row it holds as written (no rows of zeros, columns of equal
length)."""
import subprocess
import threading
import time

import h5py
import numpy as np
import pytest

from gouge import Server
from gouge.wire import pb
from gouge.errors import ServerError


@pytest.fixture
def small_disk(tmp_path):
    disk = tmp_path / "disk"
    disk.mkdir()
    if subprocess.run(["mount", "-t", "tmpfs", "-o", "size=2m", "tmpfs", str(disk)],
                      capture_output=True).returncode != 0:
        pytest.skip("cannot mount a tmpfs here (needs root)")
    yield disk
    subprocess.run(["umount", "-l", str(disk)])


def collect_events(server, events, stop):
    with server.client(timeout=30) as listener:
        for item in listener.stream(events=True, frames=False, timeout=None):
            events.append(item)
            if stop.is_set():
                return


def test_a_full_disk_stops_recording_not_the_server(scene_file, cache_dir, small_disk):
    run = small_disk / "run.h5"
    s = Server(scene=scene_file, cache=cache_dir, run_file=run, data_dir=small_disk,
               flush_seconds=0.2)
    s.start()
    try:
        events, stop = [], threading.Event()
        threading.Thread(target=collect_events, args=(s, events, stop), daemon=True).start()
        time.sleep(0.5)  # the subscription takes
        c = s.client(timeout=30)
        c.set_stream(record_every=5, profile_every=100, profile_bins=50)
        c.start_run(steps=10**9)
        refused = None
        for k in range(200):
            try:
                c.checkpoint(f"cp{k}.state")
            except ServerError as e:
                refused = e
                break
            time.sleep(0.05)
        assert refused is not None, "200 checkpoints fitted on a 2 MiB disk"
        assert refused.code == "io_error" and refused.field == "checkpoint.path"
        deadline = time.monotonic() + 30
        while not any(getattr(e, "kind", "") == "error" and "recording stopped" in e.detail
                      for e in events):
            assert time.monotonic() < deadline, f"no error event; events: {events}"
            time.sleep(0.1)
        # Info says so too, for a client that connects later.
        info = c.request(info=pb.InfoRequest()).info
        assert info.recording_stopped.startswith("run file: recording stopped"), info
        # Still simulating and answering.
        first = c.query().step
        time.sleep(0.5)
        assert c.query().step > first
        # No checkpoint temporary left behind, and no stray XDMF temporary.
        assert [p.name for p in small_disk.iterdir() if ".tmp" in p.name] == []
        stopped = next(e for e in events if getattr(e, "kind", "") == "error")
        c.shutdown()
        assert s.process.wait(timeout=30) == 0
        stop.set()
    finally:
        s.stop()

    with h5py.File(run, "r") as f:
        lengths = {name: len(f["series"][name]) for name in f["series"]}
        assert len(set(lengths.values())) == 1, lengths
        steps = f["series/step"][:]
        time_column = f["series/time"][:]
        sigma_n = f["series/sigma_n"][:]
    assert len(steps) > 100
    assert np.all(np.diff(steps) > 0)
    assert np.count_nonzero(time_column == 0) <= 1  # only a row at step 0 may have time 0
    assert np.all(sigma_n > 0)
    # The figures of docs/deploy.md (pytest -s shows them).
    print(f"\n{k} checkpoints fitted; the next was refused: {refused}\n"
          f"event at step {stopped.step}: {stopped.detail}\n"
          f"run file {run.stat().st_size} bytes, {len(steps)} series rows up to step {steps[-1]}, "
          f"all complete; server exit status 0")
