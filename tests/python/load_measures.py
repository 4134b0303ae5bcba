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


class _RequestThread:
    """A thread with its own connection, sending requests made by
    `make_request` and reading the replies (`_loop`), until the `with` ends."""

    def __init__(self, endpoint, make_request):
        self.endpoint, self.make_request = endpoint, make_request
        self.sent = self.answered = 0
        self._stop = threading.Event()
        self._thread = threading.Thread(target=self._run, daemon=True)

    def __enter__(self):
        self._thread.start()
        return self

    def __exit__(self, *exc):
        self._stop.set()
        self._thread.join()

    def _run(self):
        socket = zmq.Context.instance().socket(zmq.DEALER)
        socket.setsockopt(zmq.LINGER, 0)
        socket.connect(self.endpoint)
        self._loop(socket)
        socket.close()

    def _send(self, socket):
        request = self.make_request()
        request.protocol, request.request_id = PROTOCOL_VERSION, self.sent + 1
        socket.send_multipart([b"", request.SerializeToString()])
        self.sent += 1


class Flood(_RequestThread):
    """Requests at `rate` per second, whenever their replies come."""

    def __init__(self, endpoint, make_request, rate=1000.0):
        super().__init__(endpoint, make_request)
        self.rate = rate

    def _loop(self, socket):
        start = time.perf_counter()
        while not self._stop.is_set():
            due = start + self.sent / self.rate
            while socket.poll(max(0, int((due - time.perf_counter()) * 1000))):
                socket.recv_multipart()
                self.answered += 1
            if time.perf_counter() >= due:
                self._send(socket)


class InFlightFlood(_RequestThread):
    """`in_flight` Queries outstanding, a new one sent for each reply: as
    many as the server will answer. Every `keep_every`-th reply is kept,
    parsed, in `replies` for checks."""

    def __init__(self, endpoint, in_flight=64, make_request=None, keep_every=1000):
        super().__init__(endpoint, make_request or query_request)
        self.in_flight, self.keep_every = in_flight, keep_every
        self.replies = []

    def _loop(self, socket):
        for _ in range(self.in_flight):
            self._send(socket)
        while not self._stop.is_set():
            if not socket.poll(100):
                continue
            payload = socket.recv_multipart()[-1]
            self.answered += 1
            if self.answered % self.keep_every == 1:
                reply = pb.Reply()
                reply.ParseFromString(payload)
                self.replies.append(reply)
            self._send(socket)


class BusyProcess:
    """A process spinning on `cpu`: not the server's work, but as much CPU as
    a flooding client's or more, to tell the machine's share of a slowdown."""

    def __init__(self, cpu):
        self.cpu = cpu

    def __enter__(self):
        import subprocess
        import sys
        self.process = subprocess.Popen(
            [sys.executable, "-c", f"import os; os.sched_setaffinity(0, {{{self.cpu}}})\nwhile True: pass"])
        return self

    def __exit__(self, *exc):
        self.process.kill()
        self.process.wait()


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


def pin_threads(pid, cpu):
    """Every thread of `pid` (ZeroMQ's and the server's own) onto CPU `cpu`."""
    for task in Path(f"/proc/{pid}/task").iterdir():
        os.sched_setaffinity(int(task.name), {cpu})


def step_rate(client, seconds):
    """Steps per second of wall time of the run going on, over `seconds`;
    each end is the middle of a Query's round trip."""
    def sample():
        t0 = time.perf_counter()
        step = client.query().step
        return step, (t0 + time.perf_counter()) / 2
    s0, t0 = sample()
    time.sleep(seconds)
    s1, t1 = sample()
    return (s1 - s0) / (t1 - t0)


def query_flood_step_rate(server, client, windows, seconds, in_flight=64, load=None):
    """The step rate of one long run in alternating windows: quiet, then one
    client keeping `in_flight` Queries outstanding, `windows` times, then
    quiet again. Each flooded window's rate is set against the mean of the
    quiet windows on either side (the machine's drifts hit both alike).
    Returns the median ratio, the median rates and the flood's median
    replies per second. `load`: a factory of another load for the flooded
    windows (e.g. a BusyProcess), in place of the flood."""
    client.start_run(steps=10**12)
    time.sleep(0.5)
    quiet, flooded, answered, others, clients = [step_rate(client, seconds)], [], [], [], []
    for _ in range(windows):
        with (load() if load else InFlightFlood(server.endpoint, in_flight)) as f:
            time.sleep(0.3)  # the flood at full speed
            n0, t0, cpu0 = getattr(f, "answered", 0), time.perf_counter(), thread_cpu(server.pid)
            own0 = sum(os.times()[:2])
            flooded.append(step_rate(client, seconds))
            cpu1, elapsed = thread_cpu(server.pid), time.perf_counter() - t0
            clients.append((sum(os.times()[:2]) - own0) / elapsed)
            answered.append((getattr(f, "answered", 0) - n0) / elapsed)
            used = {t: cpu1[t] - cpu0.get(t, 0.0) for t in cpu1}
            # The server's threads but the simulation's: what answering costs.
            others.append((sum(used.values()) - max(used.values())) / elapsed)
        time.sleep(0.3)
        quiet.append(step_rate(client, seconds))
    client.stop()
    ratios = [f / ((a + b) / 2) for f, a, b in zip(flooded, quiet, quiet[1:])]
    med = statistics.median
    return {"ratio": med(ratios), "ratios": ratios, "quiet": med(quiet), "flooded": med(flooded),
            "replies_per_s": med(answered), "answering_cpu": med(others), "client_cpu": med(clients), "windows": windows,
            "in_flight": in_flight}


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
    p.add_argument("--query-flood", action="store_true",
                   help="only the step rate under one client keeping --in-flight Queries "
                        "outstanding, against the quiet rate")
    p.add_argument("--in-flight", type=int, default=64)
    p.add_argument("--windows", type=int, default=7, help="flooded windows (--query-flood)")
    p.add_argument("--seconds", type=float, default=3.0, help="per window (--query-flood)")
    p.add_argument("--server-cpu", type=int, default=None,
                   help="pin the server's threads to this CPU (--query-flood)")
    p.add_argument("--simulation-cpu", type=int, default=None,
                   help="pin only the simulation thread to this CPU, the server's other "
                        "threads to --client-cpu (--query-flood)")
    p.add_argument("--client-cpu", type=int, default=None,
                   help="pin this program (the flooding client) to this CPU (--query-flood)")
    p.add_argument("--binary", default=None, help="the gouge-server to measure")
    p.add_argument("--busy-control", action="store_true",
                   help="with --query-flood: a process spinning on --client-cpu in place of "
                        "the flood")
    a = p.parse_args()
    if a.query_flood:
        if a.client_cpu is not None:
            os.sched_setaffinity(0, {a.client_cpu})
        with tempfile.TemporaryDirectory() as tmp, \
                Server(scene=a.scene, data_dir=tmp, binary=a.binary,
                       args=["--threads", "1"]) as server, server.client(timeout=30) as c:
            if a.server_cpu is not None:
                pin_threads(server.pid, a.server_cpu)
            if a.simulation_cpu is not None:
                pin_threads(server.pid, a.client_cpu)
                c.run(steps=2000)  # the thread that steps is the one with the most CPU
                cpu = thread_cpu(server.pid)
                os.sched_setaffinity(int(max(cpu, key=cpu.get)), {a.simulation_cpu})
            load = (lambda: BusyProcess(a.client_cpu)) if a.busy_control else None
            s = query_flood_step_rate(server, c, a.windows, a.seconds, a.in_flight, load)
        print(f"scene {a.scene}, --threads 1, server on CPU {a.server_cpu}, simulation thread "
              f"on CPU {a.simulation_cpu}, client on CPU "
              f"{a.client_cpu}: {s['quiet']:.0f} steps/s quiet, {s['flooded']:.0f} with "
              f"{a.in_flight} Queries in flight ({s['replies_per_s']:.0f} replies/s, the server's "
              f"other threads {s['answering_cpu'] * 100:.1f} % of a CPU, the client "
              f"{s['client_cpu'] * 100:.0f} %){' (a busy process in its place)' if a.busy_control else ''}; "
              f"flooded/quiet median of {a.windows} x{s['ratio']:.3f} "
              f"(each: {' '.join(f'{r:.3f}' for r in s['ratios'])})")
        return
    with tempfile.TemporaryDirectory() as tmp, \
            Server(scene=a.scene, data_dir=tmp, binary=a.binary) as server, \
            server.client(timeout=30) as c:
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
