"""Protocols against a toy fake client implementing the client contract.

The toy fault: static until mu = tau/(sigma_n − p_inj) reaches mu_s (after an
optional delay, like a wet layer), then slides at V = h·(mu − mu_k)/lambda,
approached exponentially with time constant zeta; it arrests when that target
is 0 and V has decayed. Hence mu_s > mu_k gives a hysteresis loop with known
answers.
"""

import json
import math
import types

import numpy as np
import pytest

from gouge import analysis  # importable via conftest.py
from gouge.protocols.controllers import SlipRateCeiling, TrafficLight, run_controlled
from gouge.protocols.hysteresis import hysteresis_loop, setup_a, setup_b
from gouge.protocols.shut_in import shut_in

SIGMA_N = 1e-3  # 10 MPa in units of E = 10 GPa


class ToyClient:
    """Fake client with toy physics; same methods as the real one."""

    def __init__(self, tau=0.2 * SIGMA_N, p_inj=0.0, mu_s=0.295, mu_k=0.26, lam=80.0,
                 h=20.0, zeta=10.0, dt=0.5, delay=0.0, interior_share=None):
        self.tau, self.sigma_n, self.p_inj = tau, SIGMA_N, p_inj
        # With a share, the layer's mean pore pressure is that share of P_inj
        # (an interior the boundary's pressure has not reached); without,
        # the toy reports none, as a client of a dry server.
        self.interior_share = interior_share
        self.mu_s, self.mu_k, self.lam, self.h = mu_s, mu_k, lam, h
        self.zeta, self.dt, self.delay = zeta, dt, delay
        self.step, self.time, self.v, self.dilation = 0, 0.0, 0.0, 0.0
        self.sliding, self.critical_since = False, None
        self.calls = []

    # -- contract
    def set_load(self, tau=None, sigma_n=None, p_inj=None, ramp=None):
        self.calls.append(("set_load", tau, sigma_n, p_inj, ramp))
        if tau is not None:
            self.tau = tau
        if sigma_n is not None:
            self.sigma_n = sigma_n
        if p_inj is not None:
            self.p_inj = p_inj
        return {"step": self.step, "time": self.time}

    def run(self, steps=None, duration=None, until=None, timeout=None, continued=False):
        n = int(steps) if steps else int(round(duration / self.dt))
        for _ in range(n):
            self._advance()
            if until and self._holds(until):
                return {"reason": f"condition:{until['condition']}", "step": self.step}
        return {"reason": "steps" if steps else "duration", "step": self.step}

    def query(self):
        mu = self.tau / (self.sigma_n - self.p_inj)
        interior = {} if self.interior_share is None else {"mean_pressure": self.interior_share * self.p_inj}
        return types.SimpleNamespace(
            step=self.step, time=self.time, tau=self.tau, sigma_n=self.sigma_n,
            p_inj=self.p_inj, velocity=self.v, dilation=self.dilation,
            porosity=0.16 + 2.0 * self.v, coordination=3.9 - 30.0 * self.v, mu=mu,
            thickness=self.h, **interior)

    def stream(self):
        while True:
            self.run(steps=1)
            yield vars(self.query())

    # -- toy physics
    def _advance(self):
        mu = self.tau / (self.sigma_n - self.p_inj)
        if not self.sliding and mu >= self.mu_s:
            self.critical_since = self.time if self.critical_since is None else self.critical_since
            if self.time - self.critical_since >= self.delay:
                self.sliding = True
        elif mu < self.mu_s:
            self.critical_since = None
        target = max(0.0, self.h * (mu - self.mu_k) / self.lam) if self.sliding else 0.0
        self.v += (target - self.v) * (1.0 - math.exp(-self.dt / self.zeta))
        if self.sliding and target == 0.0 and self.v < 1e-8:
            self.sliding, self.v = False, 0.0
        self.dilation = 10.0 * self.v  # dilates while sliding
        self.step += 1
        self.time += self.dt

    def _holds(self, until):
        c, val = until["condition"], until.get("value", 0.0)
        return (c == "velocity_above" and self.v > val) or (c == "velocity_below" and self.v < val)


HOLD = dict(hold=100.0, max_hold=2000.0, sample_every=5.0)  # toy zeta = 10 t0


def _branches(result):
    return [(r.phase, round(r.mu, 6), r.branch) for r in result.records]


def test_setup_a_reaches_failure_and_arrest():
    client = ToyClient()
    res = setup_a(client, step_fraction=0.01, **HOLD)
    assert res.failed == [True] and res.arrested == [True]
    br = _branches(res)
    ups = [b for b in br if b[0] == "up"]
    downs = [b for b in br if b[0] == "down"]
    # mu 0.20 … 0.29 relax (branch 1); 0.30 ≥ mu_s = 0.295 fails (branch 2).
    assert [b[2] for b in ups] == [1] * 10 + [2]
    assert ups[-1][1] == pytest.approx(0.30)
    # Down: 0.29, 0.28, 0.27 still slide (> mu_k = 0.26): branch 3; 0.26 arrests.
    assert [b[1] for b in downs] == pytest.approx([0.29, 0.28, 0.27, 0.26])
    assert [b[2] for b in downs] == [3, 3, 3, 1]
    assert res.records[-1].arrested and not any(r.arrested for r in res.records[:-1])
    amp = res.amplitude
    assert amp.mu_static == pytest.approx([0.30])
    assert amp.mu_kinetic == pytest.approx([0.27])
    # Steady velocities on branch 3 follow the toy law; steady detection at 2 %
    # relative tolerance means the held value is within ~2 % of the target.
    for r in res.records:
        if r.branch == 3:
            assert r.steady
            assert r.velocity == pytest.approx(20.0 * (r.mu - 0.26) / 80.0, rel=0.02)
    fit = analysis.fit_branch3(res.records)
    assert fit.lam == pytest.approx(80.0, rel=0.05)  # 5 %: the 2 % steady tolerance per point
    # Porosity rises and Z drops while sliding (toy state laws).
    st = analysis.loop_state(res.records)
    assert st["porosity"][st["branch"] == 3].min() > st["porosity"][st["branch"] == 1].max() - 1e-12
    json.dumps(res.to_dict())


def test_multiple_cycles_restart_from_start():
    client = ToyClient()
    res = hysteresis_loop(client, drive="tau", start=0.25 * SIGMA_N,
                                    step=0.01 * SIGMA_N, cycles=2, **HOLD)
    assert res.failed == [True, True] and res.arrested == [True, True]
    assert analysis.cycles_of(res.records) == [0, 1]
    assert res.amplitude.delta_mu == pytest.approx([0.03, 0.03])


def test_setup_b_wet_with_failure_delay():
    # Delay shorter than the hold: the protocol holds a step at least `hold`,
    # so a layer that fails later than that would be credited to a later step.
    client = ToyClient(delay=60.0)
    res = setup_b(client, step_fraction=0.01, **HOLD)
    assert res.failed == [True] and res.arrested == [True]
    fail = [r for r in res.records if r.branch == 2]
    assert len(fail) == 1
    # tau = 0.2·sigma_n fails when 0.2/(1 − p/sigma_n) ≥ 0.295: p = 0.33·sigma_n.
    assert fail[0].p_inj == pytest.approx(0.33 * SIGMA_N)
    # The toy slides 60 t0 after the critical step; V crosses 1e-3 d̄/t0
    # zeta·ln(1/(1 − 1e-3/V_target)) ≈ 1.3 t0 later; sampling every 5 t0.
    assert fail[0].failure_delay == pytest.approx(60.0, abs=HOLD["sample_every"] + 2.0)
    downs = [r for r in res.records if r.phase == "down"]
    assert [r.branch for r in downs][-1] == 1 and all(r.branch == 3 for r in downs[:-1])
    assert res.amplitude.mu_kinetic[0] > 0.26 and res.amplitude.mu_static[0] > 0.295


def test_the_friction_on_the_interior_pressure_is_kept_beside_the_boundarys():
    # The interior at three quarters of P_inj: the layer fails on P_inj (the
    # toy's physics), and each step also gives tau/(sigma_n − mean pressure).
    res = setup_b(ToyClient(delay=60.0, interior_share=0.75), step_fraction=0.01, **HOLD)
    fail = next(r for r in res.records if r.branch == 2)
    assert fail.mu_interior == pytest.approx(fail.tau / (fail.sigma_n - 0.75 * fail.p_inj), rel=1e-12)
    assert fail.mu_interior < fail.mu - 0.01  # p_inj ≈ 0.33 sigma_n: 0.27 against 0.30
    assert analysis.mu_static(res.records, key="mu_interior") == fail.mu_interior
    kinetic = min(r.mu_interior for r in res.records if r.branch == 3)
    assert analysis.mu_kinetic(res.records, key="mu_interior") == kinetic
    # Without a mean pressure (a client that reports none) there is none.
    plain = setup_b(ToyClient(delay=60.0), step_fraction=0.01, **HOLD)
    assert all(math.isnan(r.mu_interior) for r in plain.records)


def test_the_way_down_may_be_held_longer_than_the_way_up():
    res = setup_b(ToyClient(delay=60.0), step_fraction=0.01, down_hold=400.0, down_max_hold=3000.0, **HOLD)
    ups = [r for r in res.records if r.phase == "up"]
    downs = [r for r in res.records if r.phase == "down"]
    assert downs and all(r.duration >= 400.0 - 1e-9 for r in downs)
    assert any(r.duration < 400.0 for r in ups), "the way up keeps its own hold"
    same = setup_b(ToyClient(delay=60.0), step_fraction=0.01, **HOLD)
    assert [r.duration for r in same.records if r.phase == "up"] == [r.duration for r in ups]
    with pytest.raises(ValueError, match="down_max_hold"):
        setup_b(ToyClient(), step_fraction=0.01, down_hold=4000.0, **HOLD)


def test_a_loop_without_unloading_ends_at_the_failure_step():
    client = ToyClient(delay=60.0)
    res = setup_b(client, step_fraction=0.01, unload=False, **HOLD)
    assert res.failed == [True] and res.arrested == [False]
    assert res.records[-1].branch == 2 and not [r for r in res.records if r.phase == "down"]
    # The way up is the same as with unloading.
    full = setup_b(ToyClient(delay=60.0), step_fraction=0.01, **HOLD)
    assert [r.load for r in res.records] == [r.load for r in full.records if r.phase == "up"]
    assert res.records[-1].failure_delay == full.records[len(res.records) - 1].failure_delay


def test_no_failure_within_max_load():
    client = ToyClient(mu_s=2.0)  # never fails below tau = sigma_n
    res = hysteresis_loop(client, drive="tau", step=0.2 * SIGMA_N, **HOLD)
    assert res.failed == [False] and all(r.branch == 1 for r in res.records)


def test_shut_in_reports_arrest():
    client = ToyClient(p_inj=0.2 * SIGMA_N)
    res = shut_in(client, background=0.2 * SIGMA_N, trigger={"velocity_above": 1e-3},
                            step=0.01 * SIGMA_N, hold=100.0, sample_every=5.0)
    assert res.triggered and res.arrested
    assert res.trigger_p_inj == pytest.approx(0.33 * SIGMA_N)
    assert client.p_inj == pytest.approx(0.2 * SIGMA_N)  # returned to background
    assert res.arrest_delay > 0 and res.slip_after_shut_in > 0
    assert res.peak_velocity_after_shut_in > 1e-3
    json.dumps(res.to_dict())


def test_shut_in_arrest_time_is_the_end_of_the_quiet_window():
    client = ToyClient(p_inj=0.2 * SIGMA_N)
    res = shut_in(client, background=0.2 * SIGMA_N, trigger={"velocity_above": 1e-3},
                            step=0.01 * SIGMA_N, hold=100.0, sample_every=5.0, arrest_window=50.0)
    t, v = res.series["time"], res.series["velocity"]
    quiet = analysis.window_mean_velocity(t, v, None, res.arrest_time - 50.0, res.arrest_time)
    assert abs(quiet) < res.arrest_velocity and res.arrest_time - 50.0 >= res.trigger_time
    earlier = analysis.window_mean_velocity(t, v, None, res.arrest_time - 55.0, res.arrest_time - 5.0)
    assert abs(earlier) >= res.arrest_velocity  # the first such window
    assert not res.failed_after_shut_in


def test_shut_in_flags_a_failure_after_the_shut_in():
    # The background itself is above the kinetic friction: shutting in does not stop the slide.
    client = ToyClient(p_inj=0.3 * SIGMA_N)
    res = shut_in(client, background=0.3 * SIGMA_N, trigger={"velocity_above": 2e-4},
                            step=0.01 * SIGMA_N, hold=100.0, sample_every=5.0, max_after=1000.0)
    assert res.triggered and not res.arrested
    assert res.failed_after_shut_in and res.failure_time >= res.trigger_time + 50.0
    assert client.p_inj == pytest.approx(0.3 * SIGMA_N)


def test_shut_in_dilation_trigger():
    client = ToyClient(p_inj=0.2 * SIGMA_N)
    res = shut_in(client, background=0.2 * SIGMA_N, trigger={"dilation_above": 0.01},
                            step=0.01 * SIGMA_N, hold=100.0, sample_every=5.0)
    assert res.triggered and res.arrested


def test_run_controlled_slip_rate_ceiling_is_deterministic():
    def once():
        client = ToyClient(p_inj=0.3 * SIGMA_N)
        ctl = SlipRateCeiling(ceiling=2e-3, p_min=0.2 * SIGMA_N, p_max=0.4 * SIGMA_N,
                                        drop=0.02 * SIGMA_N, rise_rate=1e-7)
        return run_controlled(client, ctl, duration=3000.0, every=5.0)
    a, b = once(), once()
    assert np.array_equal(a.series["velocity"], b.series["velocity"])
    assert a.actions == b.actions
    assert a.series["time"][-1] >= 3000.0
    # The ceiling was hit and p_inj was cut back at least once.
    p = a.series["p_inj"]
    assert a.series["velocity"].max() > 2e-3 and np.any(np.diff(p) < 0)
    json.dumps(a.to_dict())


def test_traffic_light_shuts_in_on_red():
    client = ToyClient(p_inj=0.3 * SIGMA_N)
    ctl = TrafficLight(amber=5e-4, red=2e-3, background=0.2 * SIGMA_N,
                                 rise_rate=1e-7, p_max=0.4 * SIGMA_N)
    res = run_controlled(client, ctl, duration=3000.0, every=5.0)
    assert ctl.state == "red"  # latched: resume_after is infinite by default
    assert client.p_inj == pytest.approx(0.2 * SIGMA_N)
    assert res.series["velocity"][-1] < 1e-5  # slip stopped after shut-in


def test_stream_contract_of_fake():
    # The fake honours stream() too, so frame-based code can be tried on it.
    frames = ToyClient().stream()
    assert next(frames)["step"] == 1
