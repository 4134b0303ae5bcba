"""Bringing a layer to rest before an experiment starts.

A freshly prepared layer creeps for a few d̄ under its first load, which
would otherwise pass for failure at the first step, and one of low
permeability keeps drawing in fluid, or pressurising it as it compacts, long
after its velocity has settled. Every protocol that starts from rest (the
loop, the pressure step, closed-loop injection) waits here, on one rule
(Rest), sampling as it goes.
"""
from __future__ import annotations

import dataclasses
from typing import Any, Dict, Optional

import numpy as np

from gouge.analysis.windows import window_mean_velocity
from gouge.protocols.sampling import Series


@dataclasses.dataclass(frozen=True)
class Rest:
    """When a layer is at rest: the mean velocity over the last ``window``
    [t0] is below ``arrest_velocity`` [d̄/t0] and, with
    ``pressure_over_sigma_n``, the top-wall pore pressure has stayed within
    that fraction of sigma_n of P_inj over the window. Sampled every
    ``sample_every`` [t0], judged once ``judge_after`` [t0] have passed,
    given up after ``give_up_after`` [t0]."""
    sample_every: float
    window: float
    arrest_velocity: float
    judge_after: float
    give_up_after: float
    pressure_over_sigma_n: Optional[float] = None


def at_rest(a: Dict[str, np.ndarray], rest: Rest, p_inj: float, sigma_n: float) -> bool:
    """Whether the samples ``a`` (Series.arrays(), the last one now) say the
    layer is at rest under P_inj [E] and sigma_n [E]."""
    t = a["time"]
    now = t[-1]
    v = window_mean_velocity(t, a["velocity"], a["slip"], now - rest.window, now)
    if not abs(v) < rest.arrest_velocity:
        return False
    if rest.pressure_over_sigma_n is None:
        return True
    in_window = t >= now - rest.window
    drift = float(np.max(np.abs(a["top_pressure"][in_window] - p_inj)))
    return drift <= rest.pressure_over_sigma_n * sigma_n


def wait_for_rest(client: Any, rest: Rest, series: Series, since: float, sigma_n: float) -> bool:
    """Runs in chunks of ``rest.sample_every`` [t0], adding each query to
    ``series``, until the layer is at rest (True) or ``rest.give_up_after``
    [t0] have passed since ``since`` [t0] (False)."""
    while True:
        client.run(duration=rest.sample_every, timeout=None)
        q = client.query()
        series.add(q)
        elapsed = q.time - since
        if elapsed >= rest.judge_after and at_rest(series.arrays(), rest, float(q.p_inj or 0.0), sigma_n):
            return True
        if elapsed >= rest.give_up_after:
            return False


def settle(client: Any, rest: Rest, loads_over_sigma_n: Optional[Dict[str, float]] = None,
           ramp: Optional[float] = None) -> dict:
    """Sets the starting loads (fractions of sigma_n, e.g. {"tau": 0.2,
    "p_inj": 0.2}, ramped over ``ramp`` [t0]; None: as they are) and waits
    for rest. Returns whether it settled, the settling time [t0] and slip
    [d̄], the last top-wall pressure excess over P_inj [E] and the top-wall
    pressure history (time [t0], P_top [E]), so that the drift before the
    experiment can be shown."""
    q = client.query()
    if loads_over_sigma_n:
        client.set_load(**{k: f * q.sigma_n for k, f in loads_over_sigma_n.items()}, ramp=ramp)
    series = Series()
    series.add(q)
    settled = wait_for_rest(client, rest, series, since=q.time, sigma_n=q.sigma_n)
    c = series.cols
    return {"settled": settled, "settle_time_t0": c["time"][-1] - q.time, "settle_slip_d": c["slip"][-1] - q.slip,
            "top_pressure_excess_E": c["top_pressure"][-1] - c["p_inj"][-1],
            "history": {"time_t0": c["time"], "top_pressure_E": c["top_pressure"]}}


def settling_line(settled: dict) -> str:
    """One line for a log: what settle() returned, without its history."""
    verdict = "settled" if settled["settled"] else "not settled (gave up)"
    return (f"{verdict} at the starting loads after {settled['settle_time_t0']:.0f} t0: slip "
            f"{settled['settle_slip_d']:.3g} d̄, top pressure {settled['top_pressure_excess_E']:.3g} E "
            f"from P_inj")
