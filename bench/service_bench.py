"""Service benchmarks (docs/performance.md, "Service").

    /usr/bin/python3 bench/service_bench.py [--scene dry-1k] [--steps 20000] [--repeats 3]

1. Cost of streaming: a run with PUB frames every 100 steps (a subscriber
   attached) against frames effectively off; run-file recording is off in
   both so that only streaming is measured. Every run restarts from the same
   checkpoint, so the physics (and its work) is identical. Measured as CPU
   time of the server process and of its simulation thread (from /proc), which
   other load on the machine does not distort, and as wall time between the
   run_started/run_finished events.
2. Query round trip on loopback while a run is in progress.
Prints medians of `repeats` repetitions.
"""
import argparse
import os
import tempfile
import statistics
import sys
import threading
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT / "client_py"))

from gouge import Server  # noqa: E402

NEVER = 1 << 40


def thread_cpu(pid):
    """CPU seconds of each thread of `pid` (utime + stime)."""
    out = {}
    for task in Path(f"/proc/{pid}/task").iterdir():
        fields = (task / "stat").read_text().rsplit(")", 1)[1].split()
        out[task.name] = (int(fields[11]) + int(fields[12])) / os.sysconf("SC_CLK_TCK")
    return out


def measured_run(client, pid, steps, checkpoint):
    """(wall s, process CPU s, simulation-thread CPU s) of a run from `checkpoint`."""
    client.restore(checkpoint)
    before = thread_cpu(pid)
    wall = timed_run(client, steps)
    after = thread_cpu(pid)
    deltas = [after[t] - before.get(t, 0.0) for t in after]
    return wall, sum(deltas), max(deltas)


def timed_run(client, steps):
    """Wall seconds between the run_started and run_finished events."""
    marks = {}
    ready = threading.Event()

    def listen():
        stream = client_events.stream(events=True, frames=False, timeout=120)
        ready.set()
        for e in stream:
            if e.kind in ("run_started", "run_finished"):
                marks[e.kind] = time.perf_counter()
                if e.kind == "run_finished":
                    return

    client_events = type(client)(client.endpoint, timeout=30)
    t = threading.Thread(target=listen)
    t.start()
    ready.wait()
    time.sleep(0.3)
    client.start_run(steps=steps)
    t.join()
    client_events.close()
    return marks["run_finished"] - marks["run_started"]


def main():
    p = argparse.ArgumentParser()
    p.add_argument("--scene", default="dry-1k")
    p.add_argument("--steps", type=int, default=20000)
    p.add_argument("--repeats", type=int, default=3)
    p.add_argument("--cache", default=str(ROOT / "build" / "cache"))
    a = p.parse_args()
    tmp = tempfile.TemporaryDirectory()
    checkpoint = "start.state"  # a name in the server's data directory
    with Server(scene=a.scene, cache=a.cache, data_dir=tmp.name) as server, server.client(timeout=30) as c:
        info = c.info()
        c.set_stream(record_every=NEVER)
        c.run(steps=2000)  # warm up
        c.checkpoint(checkpoint)
        results = {"off": [], "on": []}
        frames = []
        for _ in range(a.repeats):
            c.set_stream(every=NEVER)
            results["off"].append(measured_run(c, server.pid, a.steps, checkpoint))
            c.set_stream(every=100)
            subscriber = server.client()
            stop = threading.Event()

            def consume():
                try:
                    for f in subscriber.stream(timeout=5):
                        frames.append(f.seq)
                        if stop.is_set():
                            return
                except Exception:
                    pass

            t = threading.Thread(target=consume)
            t.start()
            time.sleep(0.3)
            results["on"].append(measured_run(c, server.pid, a.steps, checkpoint))
            stop.set()
            t.join()
            subscriber.close()
        grains = info.grains
        print(f"scene {a.scene}: {grains} grains, {a.steps} steps per run, medians of {a.repeats}")
        med = {k: [statistics.median(r[i] for r in v) for i in range(3)] for k, v in results.items()}
        for key, label in (("off", "frames off      "), ("on", "frames every 100")):
            wall, cpu, sim = med[key]
            print(f"  {label}: wall {wall:.3f} s, process CPU {cpu:.3f} s, simulation thread CPU "
                  f"{sim:.3f} s ({grains * a.steps / sim:.3e} grain-steps/s)")
        for i, name in ((2, "simulation thread CPU"), (1, "process CPU"), (0, "wall")):
            print(f"  streaming cost, {name}: {100 * (med['on'][i] / med['off'][i] - 1):+.2f} %")
        print(f"  frames received: {len(frames)}")

        medians = []
        for _ in range(a.repeats):
            c.start_run(steps=NEVER)
            rtt = []
            for _ in range(1000):
                t0 = time.perf_counter()
                c.query()
                rtt.append(time.perf_counter() - t0)
            c.stop()
            medians.append(statistics.median(rtt))
        print(f"  query round trip during a run: median {1e3 * statistics.median(medians):.3f} ms "
              f"(per-repeat medians {', '.join(f'{1e3 * m:.3f}' for m in medians)} ms)")


if __name__ == "__main__":
    main()
