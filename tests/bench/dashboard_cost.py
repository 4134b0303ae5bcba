"""What an attached dashboard costs the simulation (docs/performance.md).

    GOUGE_BUILD_DIR=build build/venv/bin/python tests/bench/dashboard_cost.py \
        [--scene wet-1k] [--steps 20000] [--pairs 5]

The same run (restored from one checkpoint, so the same physics and work) is
timed alternately without a dashboard and with one attached — the dashboard
process running, a page connected over its WebSocket, so it polls the run
status every second, takes a layer snapshot every 3 s and forwards frames.
The figure is the CPU time of the server's simulation thread (the busiest
thread, from /proc/<pid>/task/<tid>/schedstat, in ns), which other load on
the machine barely changes. Prints each pair and the median ratio.
"""
import argparse
import asyncio
import statistics
import sys
import tempfile
import threading
import time
from pathlib import Path

HERE = Path(__file__).resolve().parent
sys.path.insert(0, str(HERE.parent / "python"))
sys.path.insert(0, str(HERE.parents[1] / "client_py"))

from dashboard_fixtures import dashboard_process  # noqa: E402
from gouge import Server  # noqa: E402


def thread_cpu_ns(pid):
    out = {}
    for task in Path(f"/proc/{pid}/task").iterdir():
        out[task.name] = int((task / "schedstat").read_text().split()[0])
    return out


def simulation_thread_cpu(client, pid, steps, checkpoint):
    """CPU seconds of the busiest server thread over a run of `steps` from `checkpoint`."""
    client.restore(checkpoint)
    before = thread_cpu_ns(pid)
    client.run(steps=steps, timeout=None)
    after = thread_cpu_ns(pid)
    return max(after[t] - before.get(t, 0) for t in after) / 1e9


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
    with tempfile.TemporaryDirectory() as tmp, Server(scene=args.scene) as server, \
            server.client(timeout=60) as c:
        checkpoint = str(Path(tmp) / "start.state")
        c.run(steps=200)
        c.checkpoint(checkpoint)
        without, with_page = [], []
        for k in range(args.pairs):
            without.append(simulation_thread_cpu(c, server.pid, args.steps, checkpoint))
            with dashboard_process(server.endpoint) as url:
                page = Page(url)
                page.start()
                page.ready.wait(20)
                time.sleep(1.0)
                with_page.append(simulation_thread_cpu(c, server.pid, args.steps, checkpoint))
                page.done.set()
                page.join(5)
            print(f"pair {k + 1}: without {without[-1]:.3f} s, with a page attached "
                  f"{with_page[-1]:.3f} s ({page.messages} messages to the page), "
                  f"ratio {with_page[-1] / without[-1]:.4f}", flush=True)
        ratios = [w / o for w, o in zip(with_page, without)]
        print(f"{args.scene}, {args.steps} steps: simulation-thread CPU without "
              f"{statistics.median(without):.3f} s, with {statistics.median(with_page):.3f} s; "
              f"cost {100 * (statistics.median(ratios) - 1):+.2f} % (median of {args.pairs} pairs)")


if __name__ == "__main__":
    main()
