"""What a sweep costs beyond its simulations, and what a second worker gains.

    build/venv/bin/python bench/sweep_bench.py [--repeats 3] [--steps 400000] [--out build/sweep-bench]

1. Per-case overhead: cases that each run ``--steps`` steps of a 600-grain
   layer (packing already cached); overhead = the case's wall time, server
   shutdown included, minus the time its one Run took (server start, loading
   the cached packing, connect, journal, checkpoint, status files, teardown).
2. Speed-up: the same 8 equal cases (seeds 1..8) with 1 worker and with 2,
   whole sweeps timed from the command (cluster start included), alternating
   which goes first; medians of ``--repeats``.

Prints a table and writes bench.json beside the sweep folders.
"""
from __future__ import annotations

import argparse
import json
import os
import shutil
import statistics
import subprocess
import sys
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]


def fixed_steps(client, steps: int) -> dict:
    """A protocol of one Run of ``steps`` steps; reports how long it took
    (wall time is only reported, never used to decide)."""
    client.set_load(tau=0.2 * client.query().sigma_n)
    t = time.monotonic()
    client.run(steps=steps)
    return {"scalars": {"run_wall_s": time.monotonic() - t, "steps": steps}}


def spec(steps: int, seeds) -> dict:
    return {"name": "bench", "scene": str(ROOT / "scenes" / "dry-600-lh1.json"), "seeds": seeds,
            "protocol": {"name": "function", "function": "sweep_bench:fixed_steps",
                         "settings": {"steps": steps}},
            "checkpoint_every_s": 5.0}


def run(spec_path: Path, out: Path, workers: int) -> float:
    if out.exists():
        shutil.rmtree(out)
    env = dict(os.environ, PYTHONPATH=os.pathsep.join([str(ROOT / "bench"), str(ROOT / "client_py")]))
    t = time.monotonic()
    subprocess.run([sys.executable, "-m", "gouge", "sweep", str(spec_path), "--out", str(out),
                    "--workers", str(workers), "--no-progress", "--no-figures"],
                   env=env, check=True, stdout=subprocess.DEVNULL)
    return time.monotonic() - t


def main() -> None:
    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("--repeats", type=int, default=3)
    p.add_argument("--steps", type=int, default=400000)
    p.add_argument("--out", default=str(ROOT / "build" / "sweep-bench"))
    a = p.parse_args()
    out = Path(a.out)
    out.mkdir(parents=True, exist_ok=True)
    spec_path = out / "spec.json"
    spec_path.write_text(json.dumps(spec(a.steps, 8)))
    run(spec_path, out / "warm", 2)  # prepares and caches the 8 packings

    overheads = []
    times = {1: [], 2: []}
    for k in range(a.repeats):
        for workers in ((1, 2) if k % 2 == 0 else (2, 1)):
            times[workers].append(run(spec_path, out / f"w{workers}-{k}", workers))
            for folder in sorted((out / f"w{workers}-{k}" / "cases").iterdir()):
                status = json.loads((folder / "status.json").read_text())
                results = json.loads((folder / "results.json").read_text())
                overheads.append(status["wall_time_s"] + status["teardown_s"] - results["scalars"]["run_wall_s"])
    med = {w: statistics.median(t) for w, t in times.items()}
    report = {"steps_per_case": a.steps, "cases": 8, "repeats": a.repeats,
              "sweep_wall_s": times, "median_sweep_wall_s": med, "speedup_2_over_1": med[1] / med[2],
              "per_case_overhead_s": {"median": statistics.median(overheads), "max": max(overheads),
                                      "n": len(overheads)}}
    (out / "bench.json").write_text(json.dumps(report, indent=2))
    print(f"8 cases of {a.steps} steps of a 600-grain layer, {a.repeats} repeats")
    print(f"  sweep wall time, 1 worker : {' '.join(f'{t:.1f}' for t in times[1])} s (median {med[1]:.1f} s)")
    print(f"  sweep wall time, 2 workers: {' '.join(f'{t:.1f}' for t in times[2])} s (median {med[2]:.1f} s)")
    print(f"  speed-up 2 workers / 1    : {med[1] / med[2]:.2f}")
    print(f"  per-case overhead         : median {statistics.median(overheads):.2f} s, "
          f"max {max(overheads):.2f} s over {len(overheads)} cases")


if __name__ == "__main__":
    main()
