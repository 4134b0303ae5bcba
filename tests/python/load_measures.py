"""Measures of a server under load, shared by tests/python/test_load.py (which
asserts on them) and by `python tests/python/load_measures.py` (which prints
the figures of docs/performance.md, "Load and abuse").

CPU time per thread comes from /proc/PID/task/*/stat, so other programs on
the machine (builds, other servers) barely disturb the ratios; the
simulation thread is the thread that used the most CPU over a run.
"""
import os
import statistics
import threading
import time
from pathlib import Path

import zmq

from gouge.wire import PROTOCOL_VERSION, pb


def thread_cpu(pid):
    """CPU seconds (utime + stime) of each thread of `pid`."""
    out = {}
    for task in Path(f"/proc/{pid}/task").iterdir():
        try:
            fields = (task / "stat").read_text().rsplit(")", 1)[1].split()
        except OSError:
            continue  # a thread that just ended
        out[task.name] = (int(fields[11]) + int(fields[12])) / os.sysconf("SC_CLK_TCK")
    return out


def rss_kib(pid):
    for line in Path(f"/proc/{pid}/status").read_text().splitlines():
        if line.startswith("VmRSS:"):
            return int(line.split()[1])
    raise RuntimeError("no VmRSS")


class Flood:
    """A thread sending `rate` requests per second (made by `make_request`)
    on its own connection and reading the replies, until stopped."""

    def __init__(self, endpoint, make_request, rate=1000.0, keys=None):
        self.endpoint, self.make_request, self.rate, self.keys = endpoint, make_request, rate, keys
        self.sent = self.answered = 0
        self._stop = threading.Event()
        self._thread = threading.Thread(target=self._loop, daemon=True)

    def __enter__(self):
        self._thread.start()
        return self

    def __exit__(self, *exc):
        self._stop.set()
        self._thread.join()

    def _loop(self):
        socket = zmq.Context.instance().socket(zmq.DEALER)
        socket.setsockopt(zmq.LINGER, 0)
        socket.connect(self.endpoint)
        start = time.perf_counter()
        while not self._stop.is_set():
            due = start + self.sent / self.rate
            while socket.poll(max(0, int((due - time.perf_counter()) * 1000))):
                socket.recv_multipart()
                self.answered += 1
            if time.perf_counter() >= due:
                request = self.make_request()
                request.protocol, request.request_id = PROTOCOL_VERSION, self.sent + 1
                socket.send_multipart([b"", request.SerializeToString()])
                self.sent += 1
        socket.close()


def query_request():
    return pb.Request(query=pb.QueryRequest())


def stream_change_request():
    # The same cadence as the runs' own, so that only handling the change costs.
    return pb.Request(stream=pb.StreamRequest(every=100, record_every=100))


def simulation_cpu(server, client, steps, checkpoint, flood=None):
    """Simulation-thread CPU seconds of a run of `steps` from `checkpoint`,
    with a Flood (or a factory of requests) going on, and the flood's rate."""
    client.restore(checkpoint)
    client.set_stream(every=100, record_every=100)
    if flood is None:
        before = thread_cpu(server.pid)
        client.run(steps=steps, timeout=600)
        after = thread_cpu(server.pid)
        rate = 0.0
    else:
        with Flood(server.endpoint, flood) as f:
            time.sleep(0.1)
            before = thread_cpu(server.pid)
            t0, sent0 = time.perf_counter(), f.sent
            client.run(steps=steps, timeout=600)
            after = thread_cpu(server.pid)
            rate = (f.sent - sent0) / (time.perf_counter() - t0)
    return max(after[t] - before.get(t, 0.0) for t in after), rate


def steps_for_cpu_seconds(server, client, seconds, probe=5000):
    """How many steps of this server's scene take about `seconds` of
    simulation-thread CPU (from a probe run)."""
    before = thread_cpu(server.pid)
    client.run(steps=probe, timeout=600)
    after = thread_cpu(server.pid)
    used = max(after[t] - before.get(t, 0.0) for t in after)
    return max(probe, int(probe * seconds / max(used, 0.01)))


def flood_slowdown(server, client, steps, repeats, checkpoint):
    """Simulation-thread CPU of a run with a flood over the same run without,
    for a Query flood and a Stream-change flood at 1000/s: the median over
    `repeats` of ratios between adjacent runs (so that the machine's drifts
    hit both sides of each ratio alike), the median flood rates, and the
    extra CPU per flooding request [µs]."""
    ratios = {"query": [], "stream": []}
    rates = {"query": [], "stream": []}
    extra = {"query": [], "stream": []}
    bases = []
    for _ in range(repeats):
        for name, factory in (("query", query_request), ("stream", stream_change_request)):
            base, _ = simulation_cpu(server, client, steps, checkpoint)
            cpu, rate = simulation_cpu(server, client, steps, checkpoint, factory)
            bases.append(base)
            ratios[name].append(cpu / base)
            rates[name].append(rate)
            extra[name].append((cpu - base) / max(rate * cpu, 1.0) * 1e6)
    med = statistics.median
    return {"base_cpu_s": med(bases), "query": med(ratios["query"]),
            "stream": med(ratios["stream"]), "query_rate": med(rates["query"]),
            "stream_rate": med(rates["stream"]), "query_us": med(extra["query"]),
            "stream_us": med(extra["stream"]), "steps": steps, "repeats": repeats}


def connection_churn(server, cycles, clients=100, keys=None, windows=1):
    """`clients` connections at a time, each sending a Query and vanishing
    (half of them before the reply came), `cycles` connections in all.
    Returns the server's RSS [KiB] at `windows` + 1 evenly spaced counts, the
    first after a warm-up window as long as each of the others (the heap of
    a fresh server grows to its working size first, and how soon depends on
    how many sessions were alive at once, so on the machine's load)."""
    from gouge.keys import load_client_keys, make_curve_client
    context = zmq.Context.instance()
    request = pb.Request(protocol=PROTOCOL_VERSION, request_id=1, query=pb.QueryRequest())
    payload = request.SerializeToString()
    client_keys = None if keys is None else load_client_keys(keys)
    window = cycles // (windows + 1)
    rss = []
    done = 0
    while done < cycles:
        sockets = []
        for _ in range(clients):
            s = context.socket(zmq.DEALER)
            s.setsockopt(zmq.LINGER, 0)
            if client_keys is not None:
                make_curve_client(s, client_keys)
            s.connect(server.endpoint)
            s.send_multipart([b"", payload])
            sockets.append(s)
        for k, s in enumerate(sockets):
            if k % 2 == 0:
                s.poll(5000)
            s.close()
        done += clients
        if done >= window * (len(rss) + 1) and len(rss) < windows:
            time.sleep(0.5)
            rss.append(rss_kib(server.pid))
    time.sleep(0.5)
    rss.append(rss_kib(server.pid))
    return rss


def smallest_growth(rss):
    """The least RSS growth [KiB] over one window of `connection_churn`: a
    leak grows every window alike, the heap's one late step to its working
    size only one of them."""
    return min(b - a for a, b in zip(rss, rss[1:]))


def main():
    import argparse
    import sys
    import tempfile

    sys.path.insert(0, str(Path(__file__).resolve().parents[2] / "client_py"))
    from gouge import Server

    p = argparse.ArgumentParser(description=__doc__)
    p.add_argument("--scene", default="dry-1k")
    p.add_argument("--steps", type=int, default=0, help="per run (default: ~3 s of CPU)")
    p.add_argument("--repeats", type=int, default=5)
    p.add_argument("--cycles", type=int, default=10000)
    a = p.parse_args()
    with tempfile.TemporaryDirectory() as tmp, \
            Server(scene=a.scene, data_dir=tmp) as server, server.client(timeout=30) as c:
        c.run(steps=1000)
        c.checkpoint("start.state")
        steps = a.steps or steps_for_cpu_seconds(server, c, 3.0)
        s = flood_slowdown(server, c, steps, a.repeats, "start.state")
        print(f"scene {a.scene}, {steps} steps per run, medians of {a.repeats}: simulation "
              f"thread CPU {s['base_cpu_s']:.3f} s without a flood; with Query at "
              f"{s['query_rate']:.0f}/s x{s['query']:.4f}; with Stream changes at "
              f"{s['stream_rate']:.0f}/s x{s['stream']:.4f}")
        rss = connection_churn(server, a.cycles, windows=3)
        print(f"{a.cycles} connect/query/vanish cycles, 100 at a time: RSS [KiB] after each "
              f"quarter {rss}, least growth over a quarter {smallest_growth(rss):+d} KiB")


if __name__ == "__main__":
    main()
