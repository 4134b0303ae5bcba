"""The shut-in protocol: raise P_inj until a trigger (velocity, dilation),
return it to a background and record whether and when the layer stops
(SPEC §6, closed loop; units as in gouge.protocols). Registered as the
sweep protocol ``shut_in``, with its loads as fractions of sigma_n."""

from __future__ import annotations

import dataclasses
import math
from typing import Any, Callable, Mapping, Optional

import numpy as np

from gouge.analysis.windows import arrest_time, failure_time
from gouge.protocols.registry import ErrorFactory, Protocol, register
from gouge.protocols.sampling import Series, advance
from gouge.records import JsonRecord, field, finite_or_none


@dataclasses.dataclass
class ShutInResult(JsonRecord):
    """Closed-loop shut-in. Pressures [E], times [t0], velocities [d̄/t0],
    slip and dilation [d̄].

    ``arrest_time`` is the end of the first window of ``arrest_window`` after
    the shut-in over which the mean velocity (slip gained / window) is below
    ``arrest_velocity``; ``arrest_delay`` is arrest_time − trigger_time. The
    server's ``arrest`` event uses the same threshold and window but asks
    |V| < threshold at every step of the window, after a failure event, so it
    comes at or after arrest_time (the ringing of the top wall delays it).
    ``failed_after_shut_in``: V stayed above ``failure_velocity`` for a whole
    ``failure_window`` after the shut-in (the server's failure rule on the
    sampled series); ``failure_time`` is the end of that window.
    ``injection_start`` is the time the first pressure step was set: the
    times above are the server's clock, and less this the time since the
    injection started."""
    background: float
    triggered: bool
    trigger: dict
    trigger_time: float
    trigger_p_inj: float
    arrested: bool
    arrest_time: float
    arrest_delay: float
    slip_after_shut_in: float
    peak_velocity_after_shut_in: float
    steps: list[float]
    series: dict
    failed_after_shut_in: bool = False
    failure_time: float = float("nan")
    arrest_velocity: float = 1e-5
    arrest_window: float = 50.0
    injection_start: float = float("nan")

    def since_injection(self, time: float) -> float:
        """`time` [t0] on the server's clock as time since the injection started."""
        return time - self.injection_start


def _trigger_hit(q: Any, trigger: Mapping[str, float]) -> bool:
    if "velocity_above" in trigger and float(field(q, "velocity")) > trigger["velocity_above"]:
        return True
    if "dilation_above" in trigger and float(field(q, "dilation")) > trigger["dilation_above"]:
        return True
    return False


def shut_in(client: Any, background: float, trigger: Mapping[str, float],
            step: float, hold: float = 200.0, max_p_inj: float | None = None,
            ramp: float | None = None, sample_every: float | None = None,
            arrest_velocity: float = 1e-5, arrest_window: float = 50.0,
            max_after: float = 5000.0, timeout: float | None = None,
            failure_velocity: float = 1e-3, failure_window: float = 50.0) -> ShutInResult:
    """Raise p_inj [E] from ``background`` in steps of ``step`` [E], each held
    ``hold`` [t0], until the trigger fires ({"velocity_above": V [d̄/t0]} or
    {"dilation_above": d [d̄]}, checked every ``sample_every`` [t0], default
    hold/20); then return p_inj to ``background`` and run up to ``max_after``
    [t0] to see whether slip stops: the mean V over ``arrest_window`` [t0]
    below ``arrest_velocity`` [d̄/t0] (defaults: the server's arrest rule,
    1e-5 d̄/t0 over 50 t0). ``failure_velocity`` [d̄/t0] and
    ``failure_window`` [t0] (the server's failure rule) flag a failure after
    the shut-in; see ShutInResult for the definitions."""
    if not trigger or not set(trigger) <= {"velocity_above", "dilation_above"}:
        raise ValueError("trigger must be {'velocity_above': v} and/or {'dilation_above': d}")
    dt = hold / 20.0 if sample_every is None else sample_every
    win = float(arrest_window)
    q = client.query()
    t_injection = float(field(q, "time"))  # nothing steps before the first pressure step
    p_cap = 0.999 * float(field(q, "sigma_n")) if max_p_inj is None else max_p_inj
    series = Series()
    series.add(q)
    steps: list[float] = []
    hit, k = False, 0
    while not hit:
        p = background + k * step
        if p > p_cap:
            break
        client.set_load(p_inj=p, ramp=ramp)
        steps.append(p)
        t_step = float(field(client.query(), "time"))
        while True:
            q = advance(client, dt, timeout)
            series.add(q)
            if _trigger_hit(q, trigger):
                hit = True
                break
            if float(field(q, "time")) - t_step + 1e-12 >= hold:
                break
        k += 1
    t_trig = float(field(q, "time")) if hit else float("nan")
    p_trig = float(field(q, "p_inj")) if hit else float("nan")
    arrest_t = float("nan")
    if hit:
        client.set_load(p_inj=background, ramp=ramp)
        while True:
            q = advance(client, dt, timeout)
            series.add(q)
            a = series.arrays()
            arrest_t = arrest_time(a["time"], a["velocity"], a["slip"], t_trig, arrest_velocity, win)
            if math.isfinite(arrest_t) or float(field(q, "time")) - t_trig >= max_after:
                break
    a = series.arrays()
    after = a["time"] >= t_trig if hit else np.zeros(len(series), bool)
    end = after & (a["time"] <= arrest_t) if math.isfinite(arrest_t) else after
    slip = float(np.trapz(a["velocity"][end], a["time"][end])) if np.count_nonzero(end) > 1 else 0.0
    peak = float(np.max(a["velocity"][after])) if np.any(after) else float("nan")
    fail_t = (failure_time(a["time"], a["velocity"], t_trig, failure_velocity, failure_window)
              if hit else float("nan"))
    return ShutInResult(background, hit, dict(trigger), t_trig, p_trig,
                        math.isfinite(arrest_t), arrest_t, arrest_t - t_trig, slip, peak,
                        steps, a, math.isfinite(fail_t), fail_t, arrest_velocity, win, t_injection)


@dataclasses.dataclass
class ShutInSettings:
    """The sweep protocol's settings: P_inj raised from
    background_over_sigma_n·sigma_n in steps of step_over_sigma_n·sigma_n,
    each held ``hold`` [t0], until ``trigger`` ({"velocity_above": V [d̄/t0]}
    or {"dilation_above": d [d̄]}); then back to the background and run up to
    ``max_after`` [t0]; arrest = mean V over ``arrest_window`` [t0] below
    ``arrest_velocity`` [d̄/t0]. tau_over_sigma_n sets tau first (None:
    leave it)."""
    trigger: dict = dataclasses.field(default_factory=lambda: {"velocity_above": 1e-3})
    background_over_sigma_n: float = 0.2
    step_over_sigma_n: float = 0.01
    tau_over_sigma_n: Optional[float] = 0.2
    hold: float = 2000.0
    sample_every: float = 50.0
    arrest_velocity: float = 2e-5
    arrest_window: float = 500.0
    max_after: float = 10000.0


def _run(client: Any, settings: dict, log: Callable[[str], None]) -> dict:
    s = ShutInSettings(**settings)
    sigma_n = float(client.query().sigma_n)
    if s.tau_over_sigma_n is not None:
        client.set_load(tau=s.tau_over_sigma_n * sigma_n)
    r = shut_in(client, background=s.background_over_sigma_n * sigma_n, trigger=s.trigger,
                step=s.step_over_sigma_n * sigma_n, hold=s.hold, sample_every=s.sample_every,
                arrest_velocity=s.arrest_velocity, arrest_window=s.arrest_window,
                max_after=s.max_after)
    log(f"triggered {r.triggered} at p_inj = {r.trigger_p_inj:.4g} E; arrested {r.arrested}")
    out = r.to_dict()
    out["scalars"] = {"triggered": float(r.triggered), "trigger_time_t0": finite_or_none(r.trigger_time),
                      "trigger_p_inj_E": finite_or_none(r.trigger_p_inj),
                      "trigger_p_inj_over_sigma_n": finite_or_none(r.trigger_p_inj / sigma_n),
                      "arrested": float(r.arrested), "arrest_delay_t0": finite_or_none(r.arrest_delay),
                      "slip_after_shut_in_d": finite_or_none(r.slip_after_shut_in),
                      "peak_velocity_after_shut_in_d_per_t0": finite_or_none(r.peak_velocity_after_shut_in)}
    return out


def _check(settings: dict, error: ErrorFactory) -> None:
    if "trigger" in settings and not set(settings["trigger"]) <= {"velocity_above", "dilation_above"}:
        raise error("protocol.settings.trigger", settings["trigger"],
                    "{'velocity_above': V [d̄/t0]} and/or {'dilation_above': d [d̄]}")


register(Protocol("shut_in", ShutInSettings, _run, check=_check))
