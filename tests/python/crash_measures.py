"""SIGKILL a recording server at random moments and check what it leaves:
the run file opens with h5py, its finished rows (each group's committed
count) are regular, the series lost is at most one flush interval,
and gouge-replay reproduces every kept series row bit for bit from the
journal. Used by tests/python/test_crash.py; `python
tests/python/crash_measures.py` prints the figures of docs/deploy.md."""
import random
import subprocess
import time
from pathlib import Path

import h5py
import numpy as np

from gouge import Server
from gouge.analysis.run_file import COMMITTED_ROWS, finished_columns, finished_rows
from gouge.server import find_server_binary

RECORD_EVERY = 10  # [steps]


def kill_once(rng, scene, cache, run_file, flush_seconds):
    """One server, a run with load changes at random moments, SIGKILL at a
    random moment. Returns a dict of what the file kept."""
    with Server(scene=scene, cache=cache, run_file=run_file, flush_seconds=flush_seconds) as s:
        c = s.client()
        c.set_stream(record_every=RECORD_EVERY)
        c.start_run(steps=10**9)
        samples = []  # (wall time, step): when each step was reached
        deadline = time.monotonic() + rng.uniform(0.3, 2.5)
        while time.monotonic() < deadline:
            time.sleep(rng.uniform(0.02, 0.3))
            c.set_load(tau=rng.uniform(0.1e-3, 0.25e-3))  # journaled mid-run
            samples.append((time.monotonic(), c.query().step))
        time.sleep(rng.uniform(0.0, 0.1))
        samples.append((time.monotonic(), c.query().step))
        t_kill = time.monotonic()
        s.kill()  # SIGKILL, nothing flushed on the way out
        c.close()
    with h5py.File(run_file, "r") as f:
        # The rows the server finished; columns may run past them if the
        # kill came mid-flush (the count is raised only after the rows).
        steps = finished_columns(f["series"])["step"]
        counted = int(f["series"].attrs[COMMITTED_ROWS])
        shortest = min(len(column) for column in f["series"].values())
        journal = finished_rows(f["journal"])
    regular = bool(len(steps) == 0 or np.all(np.diff(steps) == RECORD_EVERY))
    kept = int(steps[-1]) if len(steps) else 0
    replay = subprocess.run([str(find_server_binary().parent / "gouge-replay"), "--scene",
                             str(scene), "--cache", str(cache), str(run_file)],
                            capture_output=True, text=True, timeout=600)
    # When the last kept row's step was reached (interpolated between the
    # queries around it): the series lost is the wall time from there to the kill.
    times, reached = zip(*samples)
    # Nothing kept: counted from the first query, a lower bound on the loss.
    t_kept = float(np.interp(kept, reached, times)) if kept else times[0]
    last = samples[-1][1]
    return {"last_queried_step": last, "kept_step": kept, "lost_steps": last - kept,
            "lost_s": t_kill - t_kept, "steps_per_s": (reached[-1] - reached[0]) /
            max(times[-1] - times[0], 1e-3),
            "series_rows": len(steps), "journal_rows": journal, "regular": regular,
            "counted_rows": counted, "shortest_column": shortest, "replay_ok": replay.returncode == 0,
            "replay": (replay.stdout + replay.stderr).strip()}


def kill_many(scene, cache, folder, kills=20, flush_seconds=0.5, seed=0):
    rng = random.Random(seed)
    return [kill_once(rng, scene, cache, Path(folder) / f"killed-{k}.h5", flush_seconds)
            for k in range(kills)]


def main():
    import argparse
    import statistics
    import tempfile

    p = argparse.ArgumentParser(description=__doc__)
    p.add_argument("--scene", default="dry-1k")
    p.add_argument("--kills", type=int, default=20)
    p.add_argument("--flush-seconds", type=float, default=1.0)
    p.add_argument("--cache", default=str(Path(__file__).resolve().parents[2] / "build" / "cache"))
    a = p.parse_args()
    with tempfile.TemporaryDirectory() as tmp:
        results = kill_many(a.scene, a.cache, tmp, a.kills, a.flush_seconds)
    lost = [r["lost_s"] for r in results]
    print(f"{a.kills} SIGKILLs of {a.scene} (flush every {a.flush_seconds:g} s): "
          f"{sum(r['replay_ok'] for r in results)} replayed bit for bit, "
          f"{sum(r['regular'] for r in results)} with regular series; series lost before the "
          f"kill: median {statistics.median(lost):.2f} s, max {max(lost):.2f} s of wall time "
          f"(at {statistics.median(r['steps_per_s'] for r in results):.0f} steps/s)")
    for r in results:
        if not r["replay_ok"]:
            print("  ", r["replay"])


if __name__ == "__main__":
    main()
