"""Windows of a sampled series: the mean velocity over a stretch of time, the
first quiet window after a moment (arrest) and the first stretch of
sustained sliding (failure). Pure functions on numpy arrays; time t0,
velocity d̄/t0, slip d̄."""
from __future__ import annotations

import math

import numpy as np

# Sample times are the server's; a moment given as one of them may come back
# from arithmetic a rounding error away, and must still count as "after".
_SLACK = 1e-12


def _span(t: np.ndarray, t_from: float, t_to: float) -> tuple[int, int]:
    """The index range of the samples in [t_from, t_to] of ascending times t,
    found by bisection: what a caller looking at each new sample of a long
    run needs, where a mask over the whole series made every look O(n)."""
    return (int(np.searchsorted(t, t_from - _SLACK, side="left")),
            int(np.searchsorted(t, t_to + _SLACK, side="right")))


def window_mean_velocity(t: np.ndarray, v: np.ndarray, slip: np.ndarray | None,
                         t_from: float, t_to: float) -> float:
    """Mean top-wall velocity [d̄/t0] over [t_from, t_to] [t0] of a series
    sampled at ascending times t: the slip [d̄] gained over the window divided
    by its length when slip is sampled, else the trapezoidal mean of v. Unlike
    the instantaneous V it is blind to the elastic ringing of the top wall
    (±2e-4 d̄/t0 after sliding at low load)."""
    lo, hi = _span(t, t_from, t_to)
    if hi - lo < 2:
        return float(v[hi - 1]) if hi > lo else float("nan")
    ts = t[lo:hi]
    if ts[-1] <= ts[0]:
        return float(v[hi - 1])
    if slip is not None and np.all(np.isfinite(slip[lo:hi])):
        return float((slip[hi - 1] - slip[lo]) / (ts[-1] - ts[0]))
    return float(np.trapz(v[lo:hi], ts) / (ts[-1] - ts[0]))


class QuietWindowWatch:
    """arrest_time for a series that grows a sample at a time: each candidate
    window is judged once, when its last sample has come (its samples cannot
    change after that), so watching a run of n samples costs O(n log n) in
    all where asking arrest_time at every sample cost O(n²) each time."""

    def __init__(self, after: float, arrest_velocity: float, window: float) -> None:
        self.after, self.arrest_velocity, self.window = after, arrest_velocity, window
        self._next = 0                 # the first window start not judged yet
        self.time = math.nan           # the arrest, once found

    def update(self, t: np.ndarray, v: np.ndarray, slip: np.ndarray | None) -> float:
        if math.isfinite(self.time) or t.size == 0:
            return self.time
        i = max(self._next, int(np.searchsorted(t, self.after - _SLACK, side="left")))
        while i < t.size and t[-1] >= t[i] + self.window - _SLACK:
            if abs(window_mean_velocity(t, v, slip, t[i], t[i] + self.window)) < self.arrest_velocity:
                self.time = float(t[i] + self.window)
                break
            i += 1
        self._next = i
        return self.time


class SustainedSlidingWatch:
    """failure_time for a series that grows a sample at a time: the stretch
    above failure_velocity is carried from one look to the next, each sample
    read once."""

    def __init__(self, after: float, failure_velocity: float, window: float) -> None:
        self.after, self.failure_velocity, self.window = after, failure_velocity, window
        self._next = 0
        self._since: float | None = None
        self.time = math.nan

    def update(self, t: np.ndarray, v: np.ndarray) -> float:
        if math.isfinite(self.time):
            return self.time
        for k in range(self._next, t.size):
            ti, vi = float(t[k]), float(v[k])
            self._next = k + 1
            if ti < self.after - _SLACK:
                continue
            if vi > self.failure_velocity:
                self._since = ti if self._since is None else self._since
                if ti - self._since + _SLACK >= self.window:
                    self.time = ti
                    break
            else:
                self._since = None
        return self.time


def arrest_time(t: np.ndarray, v: np.ndarray, slip: np.ndarray | None, after: float,
                arrest_velocity: float, window: float) -> float:
    """End [t0] of the first window [t_i, t_i + ``window``] with t_i ≥ ``after``
    over which the mean velocity (window_mean_velocity) is below
    ``arrest_velocity`` [d̄/t0] in magnitude; NaN if there is none. The end,
    as the server's arrest event marks the step its quiet window is complete."""
    return QuietWindowWatch(after, arrest_velocity, window).update(t, v, slip)


def failure_time(t: np.ndarray, v: np.ndarray, after: float, failure_velocity: float,
                 window: float) -> float:
    """End [t0] of the first stretch of samples from ``after`` on spanning
    ``window`` [t0] with every V above ``failure_velocity`` [d̄/t0] (the
    server's failure rule, sustained sliding); NaN if there is none."""
    return SustainedSlidingWatch(after, failure_velocity, window).update(t, v)
