"""The arrest and failure rules watched sample by sample give what the rules
give on the whole series, and judge each window once (a closed-loop run of
n samples no longer costs O(n²) a look)."""
import math

import numpy as np
import pytest

from gouge.analysis import windows
from gouge.analysis.windows import (QuietWindowWatch, SustainedSlidingWatch, arrest_time, failure_time,
                                    window_mean_velocity)


def layer_series(seed: int, n: int = 600):
    """A slip history with quiet stretches, creep bursts and one long slide:
    times every 50 t0 with jitter, velocity [d̄/t0] and its integral, slip [d̄]."""
    rng = np.random.default_rng(seed)
    t = np.cumsum(rng.uniform(40.0, 60.0, n))
    regime = np.repeat(rng.choice([1e-6, 3e-4, 2e-3], size=n // 20), 20)[:n]
    v = regime * rng.lognormal(0.0, 0.5, n)
    slip = np.concatenate([[0.0], np.cumsum(0.5 * (v[1:] + v[:-1]) * np.diff(t))])
    return t, v, slip


def masked_mean(t, v, slip, t_from, t_to):
    """The window mean as a mask over the whole series (the form before bisection)."""
    sel = (t >= t_from - 1e-12) & (t <= t_to + 1e-12)
    if np.count_nonzero(sel) < 2:
        return float(v[sel][-1]) if np.any(sel) else math.nan
    ts = t[sel]
    return float((slip[sel][-1] - slip[sel][0]) / (ts[-1] - ts[0]))


@pytest.mark.parametrize("seed", [1, 2, 3])
def test_the_window_mean_by_bisection_is_the_masked_one(seed):
    t, v, slip = layer_series(seed)
    rng = np.random.default_rng(seed + 100)
    for t_from in rng.uniform(t[0] - 100.0, t[-1], 200):
        t_to = t_from + rng.uniform(0.0, 2000.0)
        # Bit for bit: the same samples, the same arithmetic.
        assert window_mean_velocity(t, v, slip, t_from, t_to) == masked_mean(t, v, slip, t_from, t_to) or \
            math.isnan(masked_mean(t, v, slip, t_from, t_to))
    # A window on sample times exactly, as the protocols ask.
    assert window_mean_velocity(t, v, slip, t[10], t[30]) == (slip[30] - slip[10]) / (t[30] - t[10])


@pytest.mark.parametrize("seed", [1, 2, 3, 4])
def test_watching_sample_by_sample_gives_the_rules_on_each_prefix(seed):
    t, v, slip = layer_series(seed)
    after = float(t[50])
    quiet = QuietWindowWatch(after, 1e-4, 500.0)
    sliding = SustainedSlidingWatch(after, 1e-3, 400.0)
    found = {"arrest": False, "failure": False}
    for n in range(1, t.size + 1):
        a = quiet.update(t[:n], v[:n], slip[:n])
        f = sliding.update(t[:n], v[:n])
        a_ref = arrest_time(t[:n], v[:n], slip[:n], after, 1e-4, 500.0)
        f_ref = failure_time(t[:n], v[:n], after, 1e-3, 400.0)
        assert (a == a_ref) or (math.isnan(a) and math.isnan(a_ref)), n
        assert (f == f_ref) or (math.isnan(f) and math.isnan(f_ref)), n
        found["arrest"] |= math.isfinite(a)
        found["failure"] |= math.isfinite(f)
    # The series were drawn so that both rules fire: otherwise this compared NaNs only.
    assert found == {"arrest": True, "failure": True}


def test_each_window_is_judged_once(monkeypatch):
    t, v, slip = layer_series(5, n=400)
    v = np.full_like(v, 1e-3)  # never quiet: every window start is judged
    slip = np.concatenate([[0.0], np.cumsum(1e-3 * np.diff(t))])
    calls = []
    original = windows.window_mean_velocity
    monkeypatch.setattr(windows, "window_mean_velocity", lambda *a: calls.append(1) or original(*a))
    quiet = QuietWindowWatch(float(t[0]), 1e-4, 500.0)
    for n in range(1, t.size + 1):
        assert math.isnan(quiet.update(t[:n], v[:n], slip[:n]))
    # At most one judgement per window start; asking arrest_time at each
    # sample instead judged ~n²/2 = 80,000.
    assert 0 < len(calls) <= t.size, len(calls)
