"""Every command against a real server."""
import numpy as np
import pytest

from gouge import ServerError
from gouge.wire import pb


def test_info(client):
    info = client.info()
    assert info.protocol == 1
    assert info.scene_name == "pytest-small"
    assert info.interior_grains == 300
    assert info.grains > 300
    assert info.dt > 0
    assert info.units.time_s == pytest.approx(3.7e-6, rel=0.01)
    assert info.units.stress_pa == 1e10
    assert info.pub_endpoint.startswith("tcp://127.0.0.1:")
    assert "ramp" in info.capabilities and "until.failure" in info.capabilities
    assert info.loads["sigma_n"] == pytest.approx(1e-3)


def test_set_load_step_and_ramp(client):
    change = client.set_load(tau=0.25e-3)
    assert change["step"] == 0 and change["ramp_steps"] == 0
    assert client.query().tau == 0.25e-3
    dt = client.info().dt
    change = client.set_load(sigma_n=1.2e-3, ramp=100 * dt)
    assert change["ramp_steps"] == 100
    assert change["target"]["sigma_n"] == 1.2e-3
    client.run(steps=50)
    q = client.query()
    assert q.sigma_n == pytest.approx(1.1e-3, rel=1e-9)  # halfway along the ramp
    assert q.tau == 0.25e-3
    client.run(steps=60)
    assert client.query().sigma_n == 1.2e-3


def test_run_steps_duration_until(client):
    r = client.run(steps=500)
    assert (r.start_step, r.end_step, r.reason) == (0, 500, "steps")
    dt = client.info().dt
    r = client.run(duration=100 * dt)
    assert r.end_step - r.start_step == 100 and r.reason == "duration"
    client.set_load(tau=0.5e-3)
    r = client.run(until=("velocity_above", 1e-3), max_duration=5e4, timeout=60)
    assert r.reason == "condition:velocity_above"
    assert client.query().velocity > 1e-3
    r = client.run(until=["arrest", ("dilation_above", 1e9)], max_duration=20 * dt)
    assert r.reason == "max_duration" and r.end_step - r.start_step == 20


def test_query_observables(client):
    client.run(steps=200)
    q = client.query()
    assert q.step == 200 and q.time == pytest.approx(200 * client.info().dt)
    for name in ("tau", "sigma_n", "p_inj", "velocity", "dilation", "porosity", "coordination", "mu"):
        assert np.isfinite(getattr(q, name))
    assert 0 < q.porosity < 0.5 and q.coordination > 1
    assert q.mu == pytest.approx(q.tau / q.sigma_n)
    si = q.si(client.info().units)
    assert si["tau"] == pytest.approx(q.tau * 1e10)


def test_profiles_and_snapshot(client):
    p = client.profiles(bins=8)
    assert set(p) == {"z", "velocity_x", "shear_rate", "porosity"}
    assert all(len(v) == 8 for v in p.values())
    s = client.snapshot(record=True)
    info = client.info()
    assert len(s["x"]) == info.grains
    assert np.array_equal(s["id"], np.sort(s["id"]))
    assert set(np.unique(s["kind"])) == {0, 1, 2}
    assert np.all((s["radius"] > 0.39) & (s["radius"] < 0.61))


def test_checkpoint_restore_bit_identical(client, tmp_path):
    client.set_load(tau=0.4e-3)
    client.run(steps=300)
    path = "a.state"  # in the data directory: the run file's folder, tmp_path
    saved = client.checkpoint(path)
    assert (tmp_path / path).is_file()
    assert saved == client.query().state_hash
    client.run(steps=700)
    expected = client.query().state_hash
    assert client.restore(path) == saved
    assert client.query().step == 300
    client.run(steps=700)
    assert client.query().state_hash == expected


def test_pause_resume_stop(client):
    started = client.start_run(steps=10**9)
    status = client.pause()
    assert status.state == "paused"
    step = client.query().step
    assert client.query().step == step  # nothing moves while paused
    assert client.resume().state == "running"
    assert client.stop().state == "idle"
    status = client.status()
    assert status.last_finished == started["run_id"] and status.last_reason == "stopped"


def test_stream_settings(client):
    s = client.set_stream(every=50, record_every=25, profile_every=100, profile_bins=5, profiles=True)
    assert (s["every"], s["record_every"], s["profile_every"], s["profile_bins"]) == (50, 25, 100, 5)
    assert "profiles" in s["fields"]
    with pytest.raises(ServerError) as e:
        client.request(stream=pb.StreamRequest(every=-1))
    assert e.value.field == "stream.every"


def test_shutdown(server):
    with server.client() as c:
        c.run(steps=100)
        assert c.shutdown() == 100
    assert server.process.wait(timeout=10) == 0


def test_a_client_of_a_server_that_dies_mid_request_says_so_at_once(scene_file, cache_dir):
    # The client of a server it started watches the process: a reply that
    # will never come is reported within a second, not at the reply timeout.
    import time
    from gouge import Server
    from gouge.errors import ServerExited
    with Server(scene=scene_file, cache=cache_dir) as s, s.client(timeout=60) as c:
        c.start_run(steps=10**9)
        s.process.kill()
        t0 = time.monotonic()
        with pytest.raises(ServerExited, match="exited before replying"):
            c.query()
        assert time.monotonic() - t0 < 5
