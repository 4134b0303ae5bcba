"""Closed-loop injection: does cutting the pressure when the fault starts to
creep stop it, and how much does it slip first?

An operator's plan raises P_inj in a staircase from a background (setup B's
start: tau = 0.2·sigma_n, P_inj = 0.2·sigma_n) until something happens. A
controller watches the slip rate V every ``sample_every`` [t0]:

* ``none``: no action; the staircase goes on (the reference case);
* ``traffic_light``: amber (V ≥ amber_velocity) holds the pressure, red
  (V ≥ red_velocity) shuts in — P_inj back to the background — after a
  reaction time, and it stays shut in;
* ``ceiling``: a slip-rate ceiling; V > red_velocity lowers P_inj by one
  drop (not below the background) after the reaction time, otherwise the
  staircase goes on.

The trigger is the first sample with V ≥ red_velocity, whatever the
controller (so "no action" has a trigger time too and the outcomes compare
like with like). After it, the run goes on for ``observe_after`` [t0], or
until it has failed (every sample above ``failure_velocity`` for
``failure_window``, then one more window), or — shut in by the traffic
light — until it has arrested (mean |V| over ``arrest_window`` below
``arrest_velocity``) and stayed so for one more window. The ceiling keeps
injecting, so it is watched for the whole ``observe_after``.

Units nondimensional: stresses E, times t0, velocities d̄/t0, slip d̄.
Decisions depend on the replies only, so a run is deterministic and a sweep
case of it is resumable.
"""
from __future__ import annotations

import dataclasses
import math
from typing import Any, Dict, List, Optional

import numpy as np

from gouge.analysis import _ToDict, finite_or_none
from gouge.protocols import window_mean_velocity

CONTROLLERS = ("none", "traffic_light", "ceiling")
SERIES = ("time", "velocity", "slip", "p_inj", "top_pressure", "mean_pressure", "dilation")


@dataclasses.dataclass
class InjectionControlSettings:
    """See the module docstring. Fractions of sigma_n [-]; velocities [d̄/t0];
    times [t0]."""
    controller: str = "traffic_light"
    tau_over_sigma_n: float = 0.2
    background_over_sigma_n: float = 0.2
    step_over_sigma_n: float = 0.01
    hold: float = 4000.0
    sample_every: float = 50.0
    amber_velocity: float = 3e-5
    red_velocity: float = 1e-4
    reaction_time: float = 0.0
    drop_over_sigma_n: float = 0.01
    settle_max: float = 10000.0
    settle_pressure_over_sigma_n: float = 0.002
    observe_after: float = 20000.0
    arrest_velocity: float = 2e-5
    arrest_window: float = 1500.0
    failure_velocity: float = 1e-3
    failure_window: float = 1500.0
    max_p_inj_over_sigma_n: float = 0.9


@dataclasses.dataclass
class InjectionControlResult(_ToDict):
    """Times [t0], pressures [E], velocities [d̄/t0], slip [d̄]; NaN where a
    moment never came. ``actions``: the loads the controller set, with when."""
    controller: str
    settled: bool
    settle_time: float             # from the starting loads to rest (or settle_max)
    triggered: bool
    trigger_time: float
    trigger_p_inj: float
    action_time: float
    arrested: bool
    arrest_time: float
    time_to_arrest: float          # arrest_time − trigger_time
    failed: bool
    failure_time: float
    slip_after_trigger: float
    peak_velocity_after_trigger: float
    top_pressure_at_trigger: float
    top_pressure_min_after_trigger: float
    actions: List[dict]
    series: Dict[str, np.ndarray]

    def scalars(self) -> dict:
        return {"settled": float(self.settled), "settle_time_t0": finite_or_none(self.settle_time),
                "triggered": float(self.triggered), "trigger_time_t0": finite_or_none(self.trigger_time),
                "trigger_p_inj_E": finite_or_none(self.trigger_p_inj),
                "arrested": float(self.arrested), "time_to_arrest_t0": finite_or_none(self.time_to_arrest),
                "failed": float(self.failed),
                "slip_after_trigger_d": finite_or_none(self.slip_after_trigger),
                "peak_velocity_after_trigger_d_per_t0": finite_or_none(self.peak_velocity_after_trigger),
                "top_pressure_at_trigger_E": finite_or_none(self.top_pressure_at_trigger),
                "top_pressure_min_after_trigger_E": finite_or_none(self.top_pressure_min_after_trigger),
                "actions": len(self.actions)}


class _Run:
    """The samples so far and the outcome tests on them."""

    def __init__(self, s: InjectionControlSettings):
        self.s = s
        self.cols: Dict[str, List[float]] = {k: [] for k in SERIES}

    def add(self, q: Any) -> None:
        for k in SERIES:
            self.cols[k].append(float(getattr(q, k)))

    def arrays(self) -> Dict[str, np.ndarray]:
        return {k: np.asarray(v) for k, v in self.cols.items()}

    def arrest_time(self, after: float) -> float:
        """End of the first window after ``after`` whose mean |V| is below arrest_velocity."""
        a = self.arrays()
        t = a["time"]
        for i in np.nonzero(t >= after - 1e-12)[0]:
            if t[-1] < t[i] + self.s.arrest_window - 1e-12:
                break
            v = window_mean_velocity(t, a["velocity"], a["slip"], t[i], t[i] + self.s.arrest_window)
            if abs(v) < self.s.arrest_velocity:
                return float(t[i] + self.s.arrest_window)
        return math.nan

    def failure_time(self, after: float) -> float:
        """End of the first stretch after ``after`` of samples all above
        failure_velocity that spans failure_window (sustained sliding)."""
        since = None
        for t, v in zip(self.cols["time"], self.cols["velocity"]):
            if t < after - 1e-12:
                continue
            if v > self.s.failure_velocity:
                since = t if since is None else since
                if t - since + 1e-12 >= self.s.failure_window:
                    return float(t)
            else:
                since = None
        return math.nan


def _settle(client: Any, s: InjectionControlSettings, sigma_n: float, run: _Run) -> bool:
    """Starting loads, then rest: mean |V| over arrest_window below
    arrest_velocity, and the top-wall pore pressure within
    settle_pressure_over_sigma_n·sigma_n of the background over that window
    (a fresh packing of low permeability compacts and pressurises its own
    fluid for a long time; a dry layer has no pore pressure and passes)."""
    client.set_load(tau=s.tau_over_sigma_n * sigma_n, p_inj=s.background_over_sigma_n * sigma_n)
    t0 = float(client.query().time)
    while True:
        client.run(duration=s.sample_every)
        q = client.query()
        run.add(q)
        if q.time - t0 >= s.arrest_window:
            a = run.arrays()
            v = window_mean_velocity(a["time"], a["velocity"], a["slip"], q.time - s.arrest_window, q.time)
            window = a["time"] >= q.time - s.arrest_window
            drift = np.max(np.abs(a["top_pressure"][window] - q.p_inj)) if q.p_inj else 0.0
            if abs(v) < s.arrest_velocity and drift <= s.settle_pressure_over_sigma_n * sigma_n:
                return True
        if q.time - t0 >= s.settle_max:
            return False


def _decide(s: InjectionControlSettings, q: Any, shut: bool, background: float, step: float
            ) -> tuple[Optional[dict], bool]:
    """The controller's answer to one sample: loads to set after the reaction
    time (or None), and whether the plan is held at this sample."""
    red, amber = q.velocity >= s.red_velocity, q.velocity >= s.amber_velocity
    if s.controller == "traffic_light":
        if red and not shut:
            return {"p_inj": background}, True
        return None, shut or amber
    if s.controller == "ceiling" and red:
        if q.p_inj > background:
            return {"p_inj": max(background, q.p_inj - s.drop_over_sigma_n / s.step_over_sigma_n * step)}, True
        return None, True
    return None, False


def injection_control(client: Any, settings: Optional[InjectionControlSettings] = None,
                      **changes: Any) -> InjectionControlResult:
    """Runs the closed-loop injection experiment on ``client`` (settings: an
    InjectionControlSettings, or its fields as keywords)."""
    s = dataclasses.replace(settings or InjectionControlSettings(), **changes)
    if s.controller not in CONTROLLERS:
        raise ValueError(f"controller = {s.controller!r}: allowed {', '.join(CONTROLLERS)}")
    if not (s.sample_every > 0 and s.red_velocity > s.amber_velocity >= 0 and s.reaction_time >= 0
            and s.step_over_sigma_n > 0):
        raise ValueError("need sample_every > 0, red_velocity > amber_velocity ≥ 0, reaction_time ≥ 0, "
                         "step_over_sigma_n > 0")
    sigma_n = float(client.query().sigma_n)
    background, step = s.background_over_sigma_n * sigma_n, s.step_over_sigma_n * sigma_n
    p_cap = s.max_p_inj_over_sigma_n * sigma_n
    run = _Run(s)
    t_begin = float(client.query().time)
    settled = _settle(client, s, sigma_n, run)
    settle_time = float(client.query().time) - t_begin
    client.set_load(p_inj=min(p_cap, background + step))  # the plan's first step
    q = client.query()
    t_step = q.time
    trigger = action = math.nan
    trigger_p = p_top = math.nan
    shut = False
    pending: Optional[tuple] = None  # (time it takes effect [t0], loads [E])
    actions: List[dict] = []
    while True:
        chunk = s.sample_every if pending is None else max(min(s.sample_every, pending[0] - q.time), 1e-6)
        client.run(duration=chunk)
        q = client.query()
        run.add(q)
        t = q.time
        if math.isnan(trigger) and q.velocity >= s.red_velocity:
            trigger, trigger_p, p_top = t, q.p_inj, q.top_pressure
        loads, held = _decide(s, q, shut, background, step)
        if loads is not None and pending is None:
            pending = (t + s.reaction_time, loads)
            shut = shut or s.controller == "traffic_light"
        if pending is not None and t + 1e-9 >= pending[0]:  # due now (or no reaction time)
            client.set_load(**pending[1])
            actions.append({"time_t0": t, "loads_E": pending[1]})
            action = t if math.isnan(action) else action
            pending = None
            q = client.query()
        if pending is None and not held and t - t_step + 1e-9 >= s.hold and q.p_inj + step <= p_cap + 1e-15:
            client.set_load(p_inj=q.p_inj + step)
            t_step = t
        if math.isfinite(trigger):
            ref = action if math.isfinite(action) else trigger
            arrest = run.arrest_time(ref)
            failure = run.failure_time(trigger)
            if (t >= trigger + s.observe_after
                    or (s.controller == "traffic_light" and pending is None and math.isfinite(arrest)
                        and t >= arrest + s.arrest_window)
                    or (math.isfinite(failure) and t >= failure + s.failure_window)):
                break
        elif q.p_inj + step > p_cap + 1e-15 and t - t_step >= s.hold + s.observe_after:
            break  # the plan ran out and the layer never crept
    return _outcome(s, run, settled, settle_time, trigger, trigger_p, p_top, action, actions)


def _outcome(s, run, settled, settle_time, trigger, trigger_p, p_top, action, actions) -> InjectionControlResult:
    """Arrested: a quiet window after the action (or, with no action, after
    the trigger) with no sustained sliding after it. Failed: sustained
    sliding at any time after the trigger, even if it stopped later."""
    a = run.arrays()
    triggered = math.isfinite(trigger)
    ref = action if math.isfinite(action) else trigger
    arrest = run.arrest_time(ref) if triggered else math.nan
    arrested = math.isfinite(arrest) and math.isnan(run.failure_time(arrest))
    failure = run.failure_time(trigger) if triggered else math.nan
    after = a["time"] >= trigger if triggered else np.zeros(len(a["time"]), bool)
    end = arrest if arrested else float(a["time"][-1])
    slip = (float(np.interp(end, a["time"], a["slip"]) - np.interp(trigger, a["time"], a["slip"]))
            if triggered else math.nan)
    return InjectionControlResult(
        controller=s.controller, settled=settled, settle_time=settle_time, triggered=triggered, trigger_time=trigger,
        trigger_p_inj=trigger_p, action_time=action, arrested=bool(arrested),
        arrest_time=arrest if arrested else math.nan,
        time_to_arrest=(arrest - trigger) if arrested else math.nan,
        failed=math.isfinite(failure), failure_time=failure, slip_after_trigger=slip,
        peak_velocity_after_trigger=float(np.max(a["velocity"][after])) if np.any(after) else math.nan,
        top_pressure_at_trigger=p_top,
        top_pressure_min_after_trigger=float(np.min(a["top_pressure"][after])) if np.any(after) else math.nan,
        actions=actions, series=a)
