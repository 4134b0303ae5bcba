"""Diagnostics stream, commands during a run, several clients at once."""
import subprocess
import sys
import textwrap
import threading
import time


from gouge import Event, Frame


def test_frames_at_cadence(client):
    client.set_stream(every=50)
    frames = []
    got = threading.Event()

    def listen():
        for item in client_for_stream.stream(timeout=10):
            frames.append(item)
            if len(frames) >= 10:
                got.set()
                return

    client_for_stream = type(client)(client.endpoint, timeout=10)
    t = threading.Thread(target=listen)
    t.start()
    time.sleep(0.3)  # let the subscription reach the server
    client.run(steps=2000)
    t.join(timeout=20)
    client_for_stream.close()
    assert got.is_set()
    assert all(isinstance(f, Frame) and f.state.step % 50 == 0 for f in frames)
    steps = [f.state.step for f in frames]
    assert steps == sorted(steps)
    assert all(b.seq > a.seq for a, b in zip(frames, frames[1:]))


def test_events(client):
    events = []

    def listen(c):
        for item in c.stream(events=True, frames=False, timeout=10):
            events.append(item)
            if item.kind == "run_finished":
                return

    other = type(client)(client.endpoint, timeout=10)
    t = threading.Thread(target=listen, args=(other,))
    t.start()
    time.sleep(0.3)
    client.set_load(tau=0.5e-3)
    client.run(until="failure", max_duration=5e4, timeout=60)
    t.join(timeout=20)
    other.close()
    kinds = [e.kind for e in events]
    assert all(isinstance(e, Event) for e in events)
    assert "load_changed" in kinds and "run_started" in kinds and "run_finished" in kinds
    assert "failure" in kinds
    change = [e for e in events if e.kind == "load_changed"][0]
    assert change.detail.startswith("tau 0.0002 → 0.0005 E") and "step change" in change.detail
    assert change.value == 0.0  # ramp duration [t0]
    finished = [e for e in events if e.kind == "run_finished"][0]
    assert finished.detail == "condition:failure"


def test_commands_during_a_run(client):
    started = client.start_run(steps=10**8)
    time.sleep(0.2)
    change = client.set_load(tau=0.3e-3)
    assert change["step"] > started["start_step"]  # took effect mid-run
    q1 = client.query()
    assert q1.status.state == "running" and q1.tau == 0.3e-3
    time.sleep(0.1)
    assert client.query().step > q1.step
    client.pause()
    paused_at = client.query().step
    time.sleep(0.1)
    assert client.query().step == paused_at
    client.resume()
    client.stop()


def test_second_client_queries_and_subscribes(server):
    driver = server.client()
    observer = server.client()
    frames = []

    def watch():
        for f in observer.stream(timeout=10):
            frames.append(f)
            if len(frames) >= 5:
                return

    t = threading.Thread(target=watch)
    t.start()
    time.sleep(0.3)
    started = driver.start_run(steps=10**8)
    steps = []
    for _ in range(20):
        steps.append(server.client(timeout=5).query().step)
    t.join(timeout=20)
    driver.stop()
    assert len(frames) >= 5
    assert steps == sorted(steps) and steps[-1] > started["start_step"]
    driver.close()
    observer.close()


def test_killing_a_client_mid_request_harms_nothing(server, tmp_path):
    # A separate process sends requests (a large snapshot among them) and is
    # killed before it reads the replies.
    script = textwrap.dedent(f"""
        import zmq, sys
        sys.path.insert(0, {str(server._binary.parents[2] / 'client_py')!r})
        from gouge.wire import pb
        s = zmq.Context().socket(zmq.DEALER)
        s.connect({server.endpoint!r})
        for k in range(50):
            r = pb.Request(protocol=1, request_id=k, snapshot=pb.SnapshotRequest())
            s.send_multipart([b"", r.SerializeToString()])
        print("sent", flush=True)
        import time; time.sleep(30)
    """)
    p = subprocess.Popen([sys.executable, "-c", script], stdout=subprocess.PIPE)
    assert p.stdout.readline().strip() == b"sent"
    p.kill()
    p.wait()
    with server.client() as c:
        assert c.run(steps=100).reason == "steps"
        assert c.info().interior_grains == 300


def test_query_round_trip_is_fast_during_a_run(client):
    client.start_run(steps=10**8)
    times = []
    for _ in range(200):
        t0 = time.perf_counter()
        client.query()
        times.append(time.perf_counter() - t0)
    client.stop()
    times.sort()
    assert times[len(times) // 2] < 0.005  # generous here; docs/performance.md has the figure


def test_frames_leave_the_coordination_out_when_asked_and_the_run_file_keeps_it(server, client):
    import math
    import h5py
    s = client.set_stream(every=20, record_every=40, contacts=False)
    assert s["fields"] == ["observables"]
    frames = []
    listener = type(client)(client.endpoint, timeout=10)
    t = threading.Thread(target=lambda: frames.extend(
        f for _, f in zip(range(20), listener.stream(timeout=10))))
    t.start()
    time.sleep(0.3)
    client.run(steps=1000)
    t.join(timeout=20)
    listener.close()
    assert len(frames) == 20
    assert all(math.isnan(f.state.coordination) for f in frames)
    assert all(math.isfinite(f.state.porosity) for f in frames)  # the rest is there
    assert client.query().coordination > 2  # a query always counts contacts
    assert client.set_stream(contacts=True)["fields"] == ["observables", "contacts"]
    client.shutdown()
    server.process.wait(timeout=10)
    with h5py.File(server.run_file, "r") as f:
        z = f["series/coordination"][:]
    assert len(z) >= 20 and all(math.isfinite(v) and v > 2 for v in z)
