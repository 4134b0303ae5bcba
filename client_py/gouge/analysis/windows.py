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


def window_mean_velocity(t: np.ndarray, v: np.ndarray, slip: np.ndarray | None,
                         t_from: float, t_to: float) -> float:
    """Mean top-wall velocity [d̄/t0] over [t_from, t_to] [t0]: the slip [d̄]
    gained over the window divided by its length when slip is sampled, else
    the trapezoidal mean of v. Unlike the instantaneous V it is blind to the
    elastic ringing of the top wall (±2e-4 d̄/t0 after sliding at low load)."""
    sel = (t >= t_from - _SLACK) & (t <= t_to + _SLACK)
    if np.count_nonzero(sel) < 2:
        return float(v[sel][-1]) if np.any(sel) else float("nan")
    ts = t[sel]
    if ts[-1] <= ts[0]:
        return float(v[sel][-1])
    if slip is not None and np.all(np.isfinite(slip[sel])):
        return float((slip[sel][-1] - slip[sel][0]) / (ts[-1] - ts[0]))
    return float(np.trapz(v[sel], ts) / (ts[-1] - ts[0]))


def arrest_time(t: np.ndarray, v: np.ndarray, slip: np.ndarray | None, after: float,
                arrest_velocity: float, window: float) -> float:
    """End [t0] of the first window [t_i, t_i + ``window``] with t_i ≥ ``after``
    over which the mean velocity (window_mean_velocity) is below
    ``arrest_velocity`` [d̄/t0] in magnitude; NaN if there is none. The end,
    as the server's arrest event marks the step its quiet window is complete."""
    for i in np.nonzero(t >= after - _SLACK)[0]:
        if t[-1] < t[i] + window - _SLACK:
            break
        if abs(window_mean_velocity(t, v, slip, t[i], t[i] + window)) < arrest_velocity:
            return float(t[i] + window)
    return math.nan


def failure_time(t: np.ndarray, v: np.ndarray, after: float, failure_velocity: float,
                 window: float) -> float:
    """End [t0] of the first stretch of samples from ``after`` on spanning
    ``window`` [t0] with every V above ``failure_velocity`` [d̄/t0] (the
    server's failure rule, sustained sliding); NaN if there is none."""
    since = None
    for ti, vi in zip(t, v):
        if ti < after - _SLACK:
            continue
        if vi > failure_velocity:
            since = ti if since is None else since
            if ti - since + _SLACK >= window:
                return float(ti)
        else:
            since = None
    return math.nan
