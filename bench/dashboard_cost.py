"""What an attached dashboard costs the simulation (docs/performance.md).

    GOUGE_BUILD_DIR=build build/venv/bin/python bench/dashboard_cost.py \
        [--scene wet-1k] [--steps 20000] [--pairs 5]

The same run (restored from one checkpoint, so the same physics and work) is
timed alternately without a dashboard and with one attached — the dashboard
process running, a page connected over its WebSocket, so it polls the run
status every second, takes a layer snapshot every 3 s and forwards frames.
The figure is the CPU time of the server's simulation thread (the busiest
thread, from /proc/<pid>/task/<tid>/schedstat, in ns). Prints each pair and
the median ratio. On a loaded machine the pairs scatter by several per cent,
more than the cost, so the script also measures the cost directly: the only
work a page adds to the simulation thread is the dashboard's commands (a
Snapshot and, on a wet scene, the pressure grid every SNAPSHOT_SECONDS, a
Query every STATUS_SECONDS; frames are
published whether anyone listens or not), so it times those commands on that
thread and divides by their period.
"""
import argparse
import asyncio
import statistics
import sys
import tempfile
import threading
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT / "tests" / "python"))  # dashboard_fixtures
sys.path.insert(0, str(ROOT / "client_py"))

from dashboard_fixtures import dashboard_process  # noqa: E402
from gouge import Server  # noqa: E402
from gouge.dashboard.bridge import SNAPSHOT_SECONDS, STATUS_SECONDS  # noqa: E402


def thread_cpu_ns(pid):
    out = {}
    for task in Path(f"/proc/{pid}/task").iterdir():
        out[task.name] = int((task / "schedstat").read_text().split()[0])
    return out


def simulation_thread_cpu(client, pid, steps, checkpoint):
    """(CPU seconds, thread id) of the busiest server thread over a run of
    `steps` from `checkpoint`."""
    client.restore(checkpoint)
    before = thread_cpu_ns(pid)
    client.run(steps=steps, timeout=None)
    after = thread_cpu_ns(pid)
    tid = max(after, key=lambda t: after[t] - before.get(t, 0))
    return (after[tid] - before.get(tid, 0)) / 1e9, tid


def command_cpu(pid, tid, command, repeats=50):
    """Median CPU seconds of `command()` on thread `tid` (the server idle)."""
    costs = []
    for _ in range(repeats):
        before = int(Path(f"/proc/{pid}/task/{tid}/schedstat").read_text().split()[0])
        command()
        costs.append((int(Path(f"/proc/{pid}/task/{tid}/schedstat").read_text().split()[0]) - before) / 1e9)
    return statistics.median(costs)


class Page(threading.Thread):
    """A page's WebSocket, read as a browser would (everything is received)."""

    def __init__(self, url):
        super().__init__(daemon=True)
        self.url = url.replace("http://", "ws://").replace("/?token", "/ws?token")
        self.origin = url.split("/?")[0]
        self.messages = 0
        self.ready = threading.Event()
        self.done = threading.Event()

    def run(self):
        asyncio.run(self._read())

    async def _read(self):
        import aiohttp

        async with aiohttp.ClientSession() as session:
            async with session.ws_connect(self.url, headers={"Origin": self.origin}) as ws:
                self.ready.set()
                while not self.done.is_set():
                    try:
                        await ws.receive(timeout=0.5)
                        self.messages += 1
                    except asyncio.TimeoutError:
                        pass


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--scene", default="wet-1k")
    parser.add_argument("--steps", type=int, default=20000)
    parser.add_argument("--pairs", type=int, default=5)
    args = parser.parse_args()
    # Checkpoints go only into a server's data directory.
    with tempfile.TemporaryDirectory() as tmp, Server(scene=args.scene, data_dir=tmp) as server, \
            server.client(timeout=60) as c:
        checkpoint = "start.state"  # relative to the data directory
        c.run(steps=200)
        c.checkpoint(checkpoint)
        without, with_page = [], []
        for k in range(args.pairs):
            cpu, tid = simulation_thread_cpu(c, server.pid, args.steps, checkpoint)
            without.append(cpu)
            with dashboard_process(server.endpoint) as url:
                page = Page(url)
                page.start()
                page.ready.wait(20)
                time.sleep(1.0)
                with_page.append(simulation_thread_cpu(c, server.pid, args.steps, checkpoint)[0])
                page.done.set()
                page.join(5)
            print(f"pair {k + 1}: without {without[-1]:.3f} s, with a page attached "
                  f"{with_page[-1]:.3f} s ({page.messages} messages to the page), "
                  f"ratio {with_page[-1] / without[-1]:.4f}", flush=True)
        snapshot = command_cpu(server.pid, tid, c.snapshot)
        status = command_cpu(server.pid, tid, c.status)
        # A dry scene has no grid; the bridge then asks for none.
        grid = command_cpu(server.pid, tid, c.pressure_grid) if c.pressure_grid() is not None else 0.0
        direct = (snapshot + grid) / SNAPSHOT_SECONDS + status / STATUS_SECONDS
        print(f"simulation-thread CPU per dashboard command: Snapshot {1e3 * snapshot:.3f} ms and "
              f"pressure grid {1e3 * grid:.3f} ms every {SNAPSHOT_SECONDS:g} s, Query {1e3 * status:.3f} ms "
              f"every {STATUS_SECONDS:g} s: {100 * direct:.3f} % of a busy simulation thread")
        ratios = [w / o for w, o in zip(with_page, without)]
        print(f"{args.scene}, {args.steps} steps: simulation-thread CPU without "
              f"{statistics.median(without):.3f} s, with {statistics.median(with_page):.3f} s; "
              f"cost {100 * (statistics.median(ratios) - 1):+.2f} % (median of {args.pairs} pairs)")


if __name__ == "__main__":
    main()
