"""Sampling a running layer for the protocols: each protocol advances the
simulation in chunks of simulated time and queries after each, so that its
decisions depend only on the simulated state (gouge.protocols)."""

from __future__ import annotations

from typing import Any

import numpy as np

from .analysis import field

#: Quantities sampled from query() into each time series (units: time t0,
#: stresses and pore pressures E, velocity d̄/t0, dilation and thickness d̄,
#: others dimensionless; the pressures are 0 in a dry scene).
SERIES_KEYS = ("step", "time", "tau", "sigma_n", "p_inj", "mu", "velocity", "slip", "dilation",
               "porosity", "coordination", "thickness", "mean_pressure", "top_pressure")



class Series:
    """Accumulates query() samples into named columns."""

    def __init__(self) -> None:
        self.cols: dict[str, list[float]] = {k: [] for k in SERIES_KEYS}

    def add(self, q: Any) -> None:
        for k in SERIES_KEYS:
            val = field(q, k)
            self.cols[k].append(float("nan") if val is None else float(val))

    def __len__(self) -> int:
        return len(self.cols["time"])

    def arrays(self) -> dict[str, np.ndarray]:
        return {k: np.asarray(v, dtype=float) for k, v in self.cols.items()}


def mu_of(q: Any) -> float:
    """mu = tau/(sigma_n − p_inj) [-], from the query's mu if it has one."""
    mu = field(q, "mu")
    if mu is not None:
        return float(mu)
    return float(field(q, "tau")) / (float(field(q, "sigma_n")) - float(field(q, "p_inj", 0.0) or 0.0))


def advance(client: Any, duration: float, timeout: float | None) -> Any:
    client.run(duration=duration, timeout=timeout)
    return client.query()



def window_mean_velocity(t: np.ndarray, v: np.ndarray, slip: np.ndarray | None,
                         t_from: float, t_to: float) -> float:
    """Mean top-wall velocity [d̄/t0] over [t_from, t_to] [t0]: the slip [d̄]
    gained over the window divided by its length when slip is sampled, else
    the trapezoidal mean of v. Unlike the instantaneous V it is blind to the
    elastic ringing of the top wall (±2e-4 d̄/t0 after sliding at low load)."""
    sel = (t >= t_from - 1e-12) & (t <= t_to + 1e-12)
    if np.count_nonzero(sel) < 2:
        return float(v[sel][-1]) if np.any(sel) else float("nan")
    ts = t[sel]
    if ts[-1] <= ts[0]:
        return float(v[sel][-1])
    if slip is not None and np.all(np.isfinite(slip[sel])):
        return float((slip[sel][-1] - slip[sel][0]) / (ts[-1] - ts[0]))
    return float(np.trapz(v[sel], ts) / (ts[-1] - ts[0]))
