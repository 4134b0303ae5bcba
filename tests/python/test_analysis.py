"""Tests of gouge.analysis on synthetic series with known answers (no server)."""

import json

import numpy as np
import pytest

from gouge import analysis  # importable via conftest.py

# ---------------------------------------------------------------- transients

def test_transient_fit_recovers_zeta_within_one_percent():
    # Realistic scale: lambda = 80 t0, h = 20 d̄, sigma_n' = 1e-3 E, nu = 0.55
    # gives zeta_v ≈ 2e3 t0 (the reference study's order of magnitude).
    lam, h, sig, nu = 80.0, 20.0, 1e-3, 0.55
    zeta = analysis.zeta_from_lambda(lam, h, sig, nu)
    t = np.linspace(0.0, 8.0 * zeta, 400) + 1000.0  # step at t = 1000 t0
    rng = np.random.default_rng(1)
    v_ss, b1 = 0.01, -0.01
    v = v_ss + b1 * np.exp(-(t - 1000.0) / zeta) + rng.normal(0.0, 1e-5, t.size)
    fit = analysis.fit_transient(t, v, t_start=1000.0)
    # 1 %: noise is 0.1 % of the amplitude over 400 samples, so the statistical
    # error on zeta is ~0.1 %; 1 % leaves room without hiding a biased fit.
    assert fit.zeta_v == pytest.approx(zeta, rel=0.01)
    assert fit.v_ss == pytest.approx(v_ss, rel=0.01)
    assert fit.b1 == pytest.approx(b1, rel=0.01)
    # The reported error bar must cover the truth (3 sigma) and be meaningful.
    assert abs(fit.zeta_v - zeta) < 3 * fit.zeta_v_err
    assert fit.zeta_v_err < 0.01 * zeta
    lam_fit, lam_err = analysis.lambda_from_zeta(fit.zeta_v, h, sig, nu,
                                                 zeta_v_err=fit.zeta_v_err)
    assert lam_fit == pytest.approx(lam, rel=0.01)
    cmp = analysis.compare_lambda(lam_fit, lam, lam_err, 0.0)
    assert cmp.within_factor_2 and cmp.ratio == pytest.approx(1.0, rel=0.01)
    json.dumps(fit.to_dict())


def test_transient_fit_deceleration_from_poor_guess():
    # Deceleration (branch 3) with a fast transient: the 1/e guess must still
    # lead curve_fit to the right minimum.
    t = np.arange(0.0, 300.0, 1.0)
    v = 0.002 + 0.006 * np.exp(-t / 7.0)
    fit = analysis.fit_transient(t, v)
    # Noise-free: the optimum is exact up to optimiser tolerance, hence 1e-3.
    assert fit.zeta_v == pytest.approx(7.0, rel=1e-3)
    assert fit.v_ss == pytest.approx(0.002, rel=1e-3)


def test_solid_fraction_models():
    assert analysis.solid_fraction(0.2) == pytest.approx(2 * 0.8 / 3)
    assert analysis.solid_fraction(0.2, "2d") == pytest.approx(0.8)
    with pytest.raises(ValueError):
        analysis.solid_fraction(0.2, "3d")


# ---------------------------------------------------------------- linear law

def test_rate_strengthening_fit_slope_within_error_bar():
    rng = np.random.default_rng(7)
    mu_k, lam = 0.26, 80.0  # lam [t0], shear rate [1/t0]
    x = np.linspace(1e-5, 5e-4, 15)
    mu = mu_k + lam * x + rng.normal(0.0, 5e-4, x.size)
    fit = analysis.fit_rate_strengthening(x, mu)
    # Truth within 3 standard errors (a 3-sigma miss has ~0.3 % probability),
    # and the error bar not absurdly large: below 20 % of the slope.
    assert abs(fit.lam - lam) < 3 * fit.lam_err
    assert fit.lam_err < 0.2 * abs(fit.lam)
    assert abs(fit.mu_kinetic - mu_k) < 3 * fit.mu_kinetic_err
    assert fit.n == 15
    assert np.asarray(fit.covariance).shape == (2, 2)
    json.dumps(fit.to_dict())


def test_rate_strengthening_error_scales_with_noise():
    # Scatter sets the error bar (reduced-chi² scaling): 10x noise, ~10x error.
    x = np.linspace(0.0, 1e-3, 20)
    noise = np.random.default_rng(3).normal(0.0, 1.0, x.size)
    f1 = analysis.fit_rate_strengthening(x, 0.25 + 50 * x + 1e-4 * noise)
    f2 = analysis.fit_rate_strengthening(x, 0.25 + 50 * x + 1e-3 * noise)
    assert f2.lam_err / f1.lam_err == pytest.approx(10.0, rel=1e-6)


# ---------------------------------------------------------------- steady state

def _relaxing(t, rng):
    return 0.01 * (1.0 + 0.5 * np.exp(-t / 20.0)) + rng.normal(0.0, 1e-5, t.size)


def test_steady_state_not_reached_during_transient():
    rng = np.random.default_rng(2)
    t = np.arange(0.0, 40.0, 0.2)
    res = analysis.steady_state(t, _relaxing(t, rng), window=10.0)
    assert not res.steady
    assert res.slope < 0 and abs(res.slope) > 2 * res.slope_err


def test_steady_state_reached_after_relaxation():
    rng = np.random.default_rng(2)
    t = np.arange(0.0, 400.0, 0.5)
    res = analysis.steady_state(t, _relaxing(t, rng), window=100.0)
    assert res.steady
    # The remaining excess 0.005·exp(−15) ≈ 1.5e-9 is far below the noise, so
    # the value must agree with 0.01 within its standard error; 4 sigma since
    # a 5-block standard error is itself uncertain by ~35 %.
    assert abs(res.value - 0.01) < 4 * res.stderr
    assert res.stderr < 1e-5  # below the per-sample noise: it is a mean's error


def test_steady_state_around_zero_needs_abs_tol_or_flatness():
    rng = np.random.default_rng(4)
    t = np.arange(0.0, 200.0, 1.0)
    v = rng.normal(0.0, 1e-6, t.size)  # a relaxed layer: noise about V = 0
    assert analysis.steady_state(t, v, abs_tol=1e-6).steady


def test_steady_state_short_series_is_not_steady():
    t = np.arange(0.0, 10.0)
    assert not analysis.steady_state(t, np.ones_like(t), window=8.0).steady


# ---------------------------------------------------------------- hysteresis records

def _records():
    """Two synthetic cycles: mu_s 0.30 then 0.29, mu_k 0.27 both times."""
    recs = []
    for c, mu_s in enumerate((0.30, 0.29)):
        for mu in np.arange(0.20, mu_s - 1e-9, 0.01):
            recs.append({"cycle": c, "branch": 1, "mu": mu, "load": mu, "velocity": 0.0})
        recs.append({"cycle": c, "branch": 2, "mu": mu_s, "load": mu_s, "velocity": 0.01})
        for mu in (0.29, 0.28, 0.27):
            recs.append({"cycle": c, "branch": 3, "mu": mu, "load": mu,
                         "velocity": (mu - 0.26) / 80 * 20, "thickness": 20.0})
        recs.append({"cycle": c, "branch": 1, "mu": 0.26, "load": 0.26, "velocity": 0.0})
    return recs


def test_mu_static_kinetic_and_amplitude():
    recs = _records()
    assert analysis.mu_static(recs, 0) == pytest.approx(0.30)
    assert analysis.mu_static(recs, 1) == pytest.approx(0.29)
    assert analysis.mu_kinetic(recs, 0) == pytest.approx(0.27)
    amp = analysis.hysteresis_amplitude(recs)
    assert amp.cycles == [0, 1]
    assert amp.delta_mu == pytest.approx([0.03, 0.02])
    assert amp.mean_mu_kinetic == pytest.approx(0.27)
    assert amp.std_mu_kinetic == pytest.approx(0.0, abs=1e-12)
    json.dumps(amp.to_dict())


def test_no_failure_gives_nan():
    recs = [{"branch": 1, "mu": 0.2}]
    assert np.isnan(analysis.mu_static(recs))
    assert np.isnan(analysis.mu_kinetic(recs))


def test_fit_branch3_from_records():
    fit = analysis.fit_branch3(_records(), cycle=0)
    # Exact linear data: slope and intercept to round-off.
    assert fit.lam == pytest.approx(80.0, rel=1e-9)
    assert fit.mu_kinetic == pytest.approx(0.26, abs=1e-12)


def test_loop_state_uses_series_tail():
    recs = [{"branch": 1, "mu": 0.2, "load": 1.0, "velocity": 0.0,
             "series": {"porosity": [0.3, 0.3, 0.2, 0.2], "coordination": [3, 3, 4, 4]}},
            {"branch": 2, "mu": 0.3, "load": 2.0, "velocity": 0.01, "porosity": 0.25,
             "coordination": 3.5}]
    st = analysis.loop_state(recs, tail=0.5)
    assert st["porosity"] == pytest.approx([0.2, 0.25])
    assert st["coordination"] == pytest.approx([4.0, 3.5])
    assert list(st["branch"]) == [1, 2]


# ---------------------------------------------------------------- slip events

def _planted(dt=1.0):
    t = np.arange(0.0, 1000.0, dt)
    rng = np.random.default_rng(5)
    v = np.abs(rng.normal(0.0, 1e-6, t.size))  # background creep noise
    plan = [(100, 10, 1e-3), (300, 20, 2e-3), (550, 5, 5e-4)]  # onset idx, samples, V
    dil = np.zeros_like(t)
    p = np.full_like(t, 2e-4)
    for i, n, a in plan:
        v[i:i + n] = a
        dil[i + n:] += 0.01 * a / 1e-3  # each event dilates the layer
        p[i:i + n] -= 1e-5              # and transiently drops the pore pressure
    v[900:] = 3e-3  # sustained sliding to the end
    return t, v, dil, p, plan


def test_planted_slip_events_found():
    t, v, dil, p, plan = _planted()
    cat = analysis.slip_events(t, v, threshold=1e-4, dilation=dil, pressure=p)
    assert len(cat.events) == len(plan)
    for ev, (i, n, a) in zip(cat.events, plan):
        assert abs(ev.onset_index - i) <= 1          # onset ±1 sample
        # Slip = a·n·dt; the background noise adds ~1e-6 d̄: 1 % tolerance.
        assert ev.slip == pytest.approx(a * n, rel=0.01)
        assert ev.duration == pytest.approx(n, abs=1.0)
        assert ev.dilation == pytest.approx(0.01 * a / 1e-3, rel=1e-9)
        assert ev.pressure_drop == pytest.approx(1e-5, rel=1e-9)
    assert cat.failure and cat.failure_index == 900 and cat.failure_onset == 900.0
    json.dumps(cat.to_dict())


def test_smooth_event_onset_within_one_sample():
    # Gaussian pulse: the analytic threshold crossing is tc − w·sqrt(ln(A/thr)).
    dt = 0.37
    t = np.arange(0.0, 200.0, dt)
    a, tc, w, thr = 2e-3, 80.0, 6.0, 1e-4
    v = a * np.exp(-((t - tc) / w) ** 2)
    cat = analysis.slip_events(t, v, threshold=thr)
    assert len(cat.events) == 1 and not cat.failure
    t_cross = tc - w * np.sqrt(np.log(a / thr))
    assert abs(cat.events[0].onset - t_cross) <= dt
    # ∫ a·exp(−x²/w²) = a·w·sqrt(pi); the tails below threshold are excluded,
    # about 1 % of the area here, hence 2 %.
    assert cat.events[0].slip == pytest.approx(a * w * np.sqrt(np.pi), rel=0.02)


def test_min_duration_and_end_threshold():
    t = np.arange(100.0)
    v = np.zeros(100)
    v[10] = 1.0                       # one-sample spike: noise
    v[40:60] = 1.0
    v[50] = 0.5                       # dip that stays above the end threshold
    cat = analysis.slip_events(t, v, threshold=0.8, end_threshold=0.2, min_duration=2.0)
    assert [e.onset_index for e in cat.events] == [40]
    assert cat.events[0].end_index == 60


def test_failure_delay_with_precursors():
    t = np.arange(0.0, 1000.0, 1.0)
    v = np.zeros_like(t)
    v[150:155] = 2e-3                 # arrested micro-slips
    v[300:310] = 2e-3
    v[500:] = 5e-3                    # sustained sliding from t = 500
    # Dilation accumulated up to (not including) each sample: 10 d̄ per d̄ slipped.
    dil = np.concatenate([[0.0], np.cumsum(v)[:-1]]) * 10.0
    fd = analysis.failure_delay(t, v, t_step=100.0, failure_velocity=1e-3, sustain=50.0,
                                dilation=dil)
    assert fd.failed
    assert fd.delay == pytest.approx(400.0)
    assert [e.onset_index for e in fd.events] == [150, 300]
    assert fd.dilation_before == pytest.approx(10.0 * 2e-3 * 15)


def test_failure_delay_without_failure():
    t = np.arange(0.0, 100.0)
    fd = analysis.failure_delay(t, np.zeros_like(t), 10.0, 1e-3, 20.0)
    assert not fd.failed and np.isnan(fd.delay)
