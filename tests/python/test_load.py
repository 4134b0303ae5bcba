"""Load and abuse: floods of commands barely slow the simulation, clients
that come and go leave no memory behind (figures: docs/performance.md)."""
from gouge import Server
from gouge.wire import pb

from load_measures import (InFlightFlood, connection_churn, flood_slowdown, simulation_cpu,
                           smallest_growth, steps_for_cpu_seconds, stream_change_request)

def test_query_and_stream_floods_leave_the_run_alone(server, client):
    client.run(steps=500)
    client.checkpoint("start.state")
    # Runs of about 1.5 s of simulation CPU: /proc counts in 10 ms ticks.
    steps = steps_for_cpu_seconds(server, client, 1.5)
    s = flood_slowdown(server, client, steps, 3, "start.state")
    # The floods really ran at about the asked rate while the runs went on.
    assert s["query_rate"] > 800 and s["stream_rate"] > 800, s
    # The price of a flood is a benchmark (docs/performance.md, "Load and
    # abuse": +0.9 % and +3.5 % on dry-1k); on this shared machine one such
    # figure from 1.5 s runs swings by up to 40 % either way. What a test can
    # hold is the gross bound: under 2x means a request costs the simulation
    # thread less than ~1 ms (the run's CPU over its 1000 requests/s), so no
    # request does work on the scale of a checkpoint or a snapshot.
    assert s["query"] < 2.0 and s["stream"] < 2.0, s
    # And it changes nothing in the physics: the same state after the run.
    hashes = []
    for flood in (None, stream_change_request):
        simulation_cpu(server, client, 2000, "start.state", flood)
        hashes.append(client.query().state_hash)
    assert hashes[0] == hashes[1]


def test_a_client_keeping_64_queries_in_flight_gets_consistent_replies(server, client):
    # How much such a flood slows the run is a benchmark (docs/performance.md,
    # "A Query flood"); what a test holds is that every reply is of one step
    # and current, and that the run ends in the state it ends in unflooded.
    client.run(steps=500)
    client.checkpoint("start.state")
    hashes = []
    for flooded in (False, True):
        client.restore("start.state")
        if flooded:
            with InFlightFlood(server.endpoint, 64, keep_every=7) as f:
                finished = client.run(steps=4000)
                state = client.query()
        else:
            finished = client.run(steps=4000)
            state = client.query()
        # The Query after the run's end shows the state it ended in.
        assert state.status.last_finished == finished.run_id and state.step == finished.end_step
        hashes.append(state.state_hash)
    assert hashes[0] == hashes[1] != 0
    assert f.answered > 64 and f.replies, f.answered
    for reply in f.replies:
        q = reply.query
        assert reply.ok and q.observables.step == reply.step and q.observables.time == reply.time
        if q.status.state == pb.RunStatus.RUNNING:
            assert q.state_hash == 0 and q.status.steps_done == reply.step - 500
        else:
            assert q.state_hash != 0


def test_ten_thousand_connections_leave_no_memory_behind(server, client):
    # A fresh server's heap grows by ~3 MB to its working size, then stays
    # within a few hundred KiB (measured). A leaked connection would hold at
    # least a ZeroMQ session and its pipes, over a KiB: every window of 3000
    # connections would add more than 3 MB, not only the one where the heap
    # took its last step.
    rss = connection_churn(server, 12_000, windows=3)
    assert smallest_growth(rss) < 1024, rss
    assert client.query().step == 0  # and the server still answers


def test_connections_under_curve_leave_no_memory_behind(scene_file, cache_dir, tmp_path):
    from gouge import keys
    keys.keygen("server", tmp_path / "keys")
    public, _ = keys.keygen("churn", tmp_path / "client")
    keys.authorize(public, tmp_path / "keys", "observe")
    (tmp_path / "client" / "server.key").write_bytes((tmp_path / "keys" / "server.key").read_bytes())
    with Server(scene=scene_file, cache=cache_dir, keys=tmp_path / "keys") as server:
        # CURVE sessions bring the heap to its working size in one step of
        # ~4 MB, at connection 1000 on an idle machine and later on a loaded
        # one (once between 2000 and 5000), then it stays flat within ±0.5 MB
        # (measured over 14,000). A leaked session would hold several KiB
        # (ZeroMQ session, pipes, CURVE buffers): every window of 2000 would
        # grow by more than 4 MB.
        rss = connection_churn(server, 8_000, keys=tmp_path / "client", windows=3)
        assert smallest_growth(rss) < 1024, rss
