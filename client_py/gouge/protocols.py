"""Experiment protocols driven through a Gouge client (SPEC §6).

Written against this client contract (units nondimensional: stress E, time
t0, velocity d̄/t0, length d̄):

* ``client.set_load(tau=None, sigma_n=None, p_inj=None, ramp=None)``
* ``client.run(steps=None, duration=None, until=None, timeout=None)`` — blocks
  until the run ends (``timeout``: wall-clock seconds). The protocols only
  use ``steps`` or ``duration`` and ignore the returned value.
* ``client.query()`` — dict or object with step, time, tau, sigma_n, p_inj,
  velocity, dilation, porosity, coordination, mu (and, when available,
  thickness).

Every protocol runs the simulation in chunks of ``sample_every`` [t0] and
queries after each chunk, so its decisions depend only on the simulated
state: the same server state and arguments give the same experiment.
Results are dataclasses with ``to_dict()`` for JSON.
"""

from __future__ import annotations

import contextlib
import dataclasses
import math
from typing import Any, Callable, Mapping, Sequence

import numpy as np

from . import analysis
from .analysis import BRANCH_FAILURE, BRANCH_SLIDING, BRANCH_STATIC, field

#: Quantities sampled from query() into each time series (units: time t0,
#: stresses and pore pressures E, velocity d̄/t0, dilation and thickness d̄,
#: others dimensionless; the pressures are 0 in a dry scene).
SERIES_KEYS = ("step", "time", "tau", "sigma_n", "p_inj", "mu", "velocity", "slip", "dilation",
               "porosity", "coordination", "thickness", "mean_pressure", "top_pressure")


# ---------------------------------------------------------------- sampling

class _Series:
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


def _mu_of(q: Any) -> float:
    """mu = tau/(sigma_n − p_inj) [-], from the query's mu if it has one."""
    mu = field(q, "mu")
    if mu is not None:
        return float(mu)
    return float(field(q, "tau")) / (float(field(q, "sigma_n")) - float(field(q, "p_inj", 0.0) or 0.0))


def _advance(client: Any, duration: float, timeout: float | None) -> Any:
    client.run(duration=duration, timeout=timeout)
    return client.query()


# ---------------------------------------------------------------- hysteresis loop

@dataclasses.dataclass
class StepRecord(analysis._ToDict):
    """One load step of a hysteresis loop.

    load: the driven quantity (tau or p_inj) [E]; branch: 1 static, 2 failure,
    3 sliding on the way down; phase "up" or "down"; state at the end of the
    hold: "relaxed", "sliding" or "timeout". velocity, velocity_err [d̄/t0]
    (steady value of the last window); tau, sigma_n, p_inj [E]; mu [-];
    porosity, coordination [-]; dilation, thickness [d̄]; shear_rate [1/t0];
    t_start, duration [t0]; series: the query() samples of the hold.
    """
    cycle: int
    index: int
    phase: str
    load: float
    branch: int
    state: str
    arrested: bool
    velocity: float
    velocity_err: float
    steady: bool
    tau: float
    sigma_n: float
    p_inj: float
    mu: float
    porosity: float
    coordination: float
    dilation: float
    thickness: float
    shear_rate: float
    t_start: float
    duration: float
    failure_delay: float = float("nan")
    series: dict = dataclasses.field(default_factory=dict)


@dataclasses.dataclass
class HysteresisResult(analysis._ToDict):
    """All steps of all cycles, plus per-cycle outcome and mu_s/mu_k summary."""
    drive: str
    start: float
    step: float
    records: list[StepRecord]
    failed: list[bool]
    arrested: list[bool]
    amplitude: analysis.HysteresisAmplitude | None = None


@dataclasses.dataclass
class HoldSettings:
    """How each load step is held. hold: minimum hold [t0]; max_hold: cap [t0];
    sample_every: chunk between queries [t0]; window: steady-state window [t0]
    (default hold/2); failure_velocity, arrest_velocity [d̄/t0]; rel_tol [-];
    failure_hold: minimum hold [t0] of a step that looks like failure (0: hold)."""
    hold: float
    max_hold: float
    sample_every: float
    window: float
    failure_velocity: float
    arrest_velocity: float
    rel_tol: float
    timeout: float | None
    failure_hold: float = 0.0


def _hold(client: Any, s: HoldSettings, sliding_velocity: float) -> tuple[str, _Series]:
    """Run in chunks until the layer has relaxed (|V| < arrest_velocity over a
    whole window) or slides steadily (V > ``sliding_velocity`` [d̄/t0] over the
    window and steady), never shorter than ``hold`` nor longer than ``max_hold``.

    On the way up "sliding" must mean failure (V > failure_velocity); on the
    way down any motion above arrest_velocity is still sliding, so a slow
    steady slide is recognised without waiting for the time cap."""
    series = _Series()
    q = client.query()
    series.add(q)
    t_start = float(field(q, "time"))
    while True:
        q = _advance(client, s.sample_every, s.timeout)
        series.add(q)
        elapsed = float(field(q, "time")) - t_start
        if elapsed + 1e-12 >= s.hold:
            state = _hold_state(series, s, sliding_velocity)
            if state is not None:
                return state, series
        if elapsed + 1e-12 >= s.max_hold:
            return "timeout", series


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


def _hold_state(series: _Series, s: HoldSettings, sliding_velocity: float) -> str | None:
    """"relaxed" when the mean velocity over the last window is below
    arrest_velocity; "sliding" when the layer moves (every sample above
    ``sliding_velocity`` for failure on the way up, the window mean above it
    on the way down, where the wall rings) and is steady; else None."""
    a = series.arrays()
    t, v = a["time"], a["velocity"]
    last = v[t >= t[-1] - s.window]
    mean = window_mean_velocity(t, v, a["slip"], t[-1] - s.window, t[-1])
    if abs(mean) < s.arrest_velocity:
        return "relaxed"
    moving = (np.all(last > sliding_velocity) if sliding_velocity > s.arrest_velocity
              else mean > sliding_velocity)
    if moving:
        ss = analysis.steady_state(t, v, window=s.window, rel_tol=s.rel_tol)
        if ss.steady:
            return "sliding"
    return None


def _confirm_failure(client: Any, s: HoldSettings, series: _Series) -> str:
    """Keeps holding a step that looks like failure until ``failure_hold`` [t0]
    after its start, then until it slides steadily, arrests, or another
    ``max_hold`` [t0] has passed. A layer can sit on a plateau of slow sliding
    before it accelerates, or arrest after a long slip event; this tells them
    from failure and lets the acceleration be fitted. Returns the new state."""
    t_start = series.cols["time"][0]
    while True:
        q = _advance(client, s.sample_every, s.timeout)
        series.add(q)
        elapsed = float(field(q, "time")) - t_start
        if elapsed + 1e-12 >= s.failure_hold:
            state = _hold_state(series, s, s.failure_velocity)
            if state is not None:
                return state
        if elapsed + 1e-12 >= s.failure_hold + s.max_hold:
            return "timeout"


def _sustained(series: _Series, s: HoldSettings) -> bool:
    """V > failure_velocity over the whole last window: sustained sliding.
    A single fast sample at the time cap may be an elastic transient."""
    a = series.arrays()
    t, v = a["time"], a["velocity"]
    return bool(np.all(v[t >= t[-1] - s.window] > s.failure_velocity))


def _record(cycle: int, index: int, phase: str, load: float, branch: int, state: str,
            series: _Series, s: HoldSettings) -> StepRecord:
    a = series.arrays()
    t, v = a["time"], a["velocity"]
    ss = analysis.steady_state(t, v, window=s.window, rel_tol=s.rel_tol)
    last = t >= t[-1] - s.window

    def tail(key: str) -> float:
        x = a[key][last]
        return float(np.nanmean(x)) if np.any(np.isfinite(x)) else float("nan")

    h = tail("thickness")
    delay = float("nan")
    if branch == BRANCH_FAILURE:
        fd = analysis.failure_delay(t, v, float(t[0]), s.failure_velocity,
                                    sustain=s.window, dilation=a["dilation"])
        delay = fd.delay
    return StepRecord(
        cycle=cycle, index=index, phase=phase, load=load, branch=branch, state=state,
        arrested=(phase == "down" and state == "relaxed"),
        velocity=ss.value, velocity_err=ss.stderr, steady=ss.steady,
        tau=float(a["tau"][-1]), sigma_n=float(a["sigma_n"][-1]),
        p_inj=float(np.nan_to_num(a["p_inj"][-1])),
        mu=tail("mu"), porosity=tail("porosity"), coordination=tail("coordination"),
        dilation=float(a["dilation"][-1]), thickness=h,
        shear_rate=ss.value / h if h > 0 else float("nan"),
        t_start=float(t[0]), duration=float(t[-1] - t[0]), failure_delay=delay,
        series={k: val for k, val in a.items()})


def _set_drive(client: Any, drive: str, value: float, ramp: float | None) -> None:
    client.set_load(**{drive: value}, ramp=ramp)


def _cycle_up(client, cycle, drive, start, step, max_load, s, ramp, records) -> bool:
    """Step the load up from ``start`` until failure. True if the layer failed."""
    k = 0
    while True:
        load = start + k * step  # no accumulated round-off over many steps
        if (step > 0 and load > max_load) or (step < 0 and load < max_load):
            return False
        _set_drive(client, drive, load, ramp)
        state, series = _hold(client, s, s.failure_velocity)
        failed = state == "sliding" or (state == "timeout" and _sustained(series, s))
        if failed and s.failure_hold > series.cols["time"][-1] - series.cols["time"][0]:
            state = _confirm_failure(client, s, series)
            failed = state == "sliding" or (state == "timeout" and _sustained(series, s))
        branch = BRANCH_FAILURE if failed else BRANCH_STATIC
        records.append(_record(cycle, len(records), "up", load, branch, state, series, s))
        if failed:
            return True
        k += 1


def _cycle_down(client, cycle, drive, top, step, min_load, s, ramp, records) -> bool:
    """Step the load down from ``top`` until arrest. True if the layer arrested."""
    k = 1
    while True:
        load = top - k * step
        if (step > 0 and load < min_load) or (step < 0 and load > min_load):
            return False
        _set_drive(client, drive, load, ramp)
        state, series = _hold(client, s, s.arrest_velocity)
        arrested = state == "relaxed"
        branch = BRANCH_STATIC if arrested else BRANCH_SLIDING
        records.append(_record(cycle, len(records), "down", load, branch, state, series, s))
        if arrested:
            return True
        k += 1


def hysteresis_loop(client: Any, drive: str = "tau", start: float | None = None,
                    step: float | None = None, cycles: int = 1, hold: float = 200.0,
                    max_hold: float = 5000.0, sample_every: float | None = None,
                    window: float | None = None, failure_velocity: float = 1e-3,
                    arrest_velocity: float = 1e-5, rel_tol: float = 0.02,
                    max_load: float | None = None, min_load: float = 0.0,
                    ramp: float | None = None, timeout: float | None = None,
                    failure_hold: float = 0.0) -> HysteresisResult:
    """Step ``drive`` ("tau" or "p_inj") [E] up by ``step`` [E] from ``start``
    [E] (default: its current value) until the layer fails, then down until it
    arrests; repeat ``cycles`` times, each cycle restarting from ``start``.

    Each step is held at least ``hold`` [t0] and at most ``max_hold`` [t0],
    sampled every ``sample_every`` [t0] (default hold/20), until relaxed
    (mean V over ``window`` below ``arrest_velocity`` [d̄/t0]) or steadily sliding
    (V > ``failure_velocity`` [d̄/t0] and steady within ``rel_tol``). A step
    on the way up that ends sliding is the failure (branch 2); steps on the
    way down that still slide are branch 3; the step that arrests is static
    (branch 1, ``arrested`` True). The load never exceeds ``max_load``
    (default sigma_n) nor goes below ``min_load``. ``timeout`` [s of wall
    time] is passed to each client.run.

    A step is held at least ``hold`` even when it looks relaxed, so ``hold``
    must exceed the expected failure delay of a wet layer; otherwise a delayed
    failure is credited to a later, higher step. A step that looks like
    failure is held at least ``failure_hold`` [t0] (see _confirm_failure).
    """
    if drive not in ("tau", "p_inj"):
        raise ValueError(f"drive must be 'tau' or 'p_inj', got {drive!r}")
    q = client.query()
    sigma_n = float(field(q, "sigma_n"))
    start = float(field(q, drive) or 0.0) if start is None else float(start)
    step = 0.01 * sigma_n if step is None else float(step)
    if step <= 0:
        raise ValueError("step must be positive")
    # p_inj must stay below sigma_n and |tau| ≤ sigma_n (server limits).
    max_load = (sigma_n * (0.999 if drive == "p_inj" else 1.0) if max_load is None
                else float(max_load))
    s = HoldSettings(hold, max_hold, hold / 20.0 if sample_every is None else sample_every,
                     hold / 2.0 if window is None else window, failure_velocity,
                     arrest_velocity, rel_tol, timeout, failure_hold)
    records: list[StepRecord] = []
    failed: list[bool] = []
    arrested: list[bool] = []
    for c in range(cycles):
        up = _cycle_up(client, c, drive, start, step, max_load, s, ramp, records)
        failed.append(up)
        if not up:
            arrested.append(False)
            break
        down = _cycle_down(client, c, drive, records[-1].load, step, min_load, s, ramp,
                           records)
        arrested.append(down)
        if not down:
            break
    amp = analysis.hysteresis_amplitude(records) if records else None
    return HysteresisResult(drive, start, step, records, failed, arrested, amp)


def setup_a(client: Any, step_fraction: float = 0.01, cycles: int = 1,
            **kwargs: Any) -> HysteresisResult:
    """Setup A (dry): tau stepped by ``step_fraction``·sigma_n from the current
    tau until failure, then down until arrest. kwargs go to hysteresis_loop."""
    q = client.query()
    sigma_n = float(field(q, "sigma_n"))
    return hysteresis_loop(client, drive="tau", start=float(field(q, "tau")),
                           step=step_fraction * sigma_n, cycles=cycles, **kwargs)


def setup_b(client: Any, step_fraction: float = 0.01, cycles: int = 1,
            tau_fraction: float = 0.2, p_start_fraction: float = 0.2,
            **kwargs: Any) -> HysteresisResult:
    """Setup B (wet): tau fixed at ``tau_fraction``·sigma_n, p_inj stepped by
    ``step_fraction``·sigma_n from ``p_start_fraction``·sigma_n until failure,
    then down until arrest. kwargs go to hysteresis_loop."""
    sigma_n = float(field(client.query(), "sigma_n"))
    client.set_load(tau=tau_fraction * sigma_n, ramp=kwargs.get("ramp"))
    return hysteresis_loop(client, drive="p_inj", start=p_start_fraction * sigma_n,
                           step=step_fraction * sigma_n, cycles=cycles, **kwargs)


# ---------------------------------------------------------------- shut-in

@dataclasses.dataclass
class ShutInResult(analysis._ToDict):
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
    sampled series); ``failure_time`` is the end of that window."""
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


def _trigger_hit(q: Any, trigger: Mapping[str, float]) -> bool:
    if "velocity_above" in trigger and float(field(q, "velocity")) > trigger["velocity_above"]:
        return True
    if "dilation_above" in trigger and float(field(q, "dilation")) > trigger["dilation_above"]:
        return True
    return False


def _arrest_time(t: np.ndarray, v: np.ndarray, after: float, arrest_velocity: float,
                 window: float, slip: np.ndarray | None = None) -> float:
    """End [t0] of the first window [t_i, t_i + ``window``] with t_i ≥ ``after``
    over which the mean velocity (window_mean_velocity) is below
    arrest_velocity [d̄/t0] in magnitude; NaN if never. The end, as the
    server's arrest event marks the step its quiet window is complete."""
    for i in np.nonzero(t >= after)[0]:
        if t[-1] < t[i] + window - 1e-12:
            break
        if abs(window_mean_velocity(t, v, slip, t[i], t[i] + window)) < arrest_velocity:
            return float(t[i] + window)
    return float("nan")


def _failure_time(t: np.ndarray, v: np.ndarray, after: float, failure_velocity: float,
                  window: float) -> float:
    """End [t0] of the first stretch of samples after ``after`` spanning
    ``window`` [t0] with every V above failure_velocity [d̄/t0]; NaN if none."""
    since = None
    for ti, vi in zip(t, v):
        if ti < after:
            continue
        if vi > failure_velocity:
            since = ti if since is None else since
            if ti - since + 1e-12 >= window:
                return float(ti)
        else:
            since = None
    return float("nan")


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
    p_cap = 0.999 * float(field(q, "sigma_n")) if max_p_inj is None else max_p_inj
    series = _Series()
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
            q = _advance(client, dt, timeout)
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
            q = _advance(client, dt, timeout)
            series.add(q)
            a = series.arrays()
            arrest_t = _arrest_time(a["time"], a["velocity"], t_trig, arrest_velocity, win,
                                    a["slip"])
            if math.isfinite(arrest_t) or float(field(q, "time")) - t_trig >= max_after:
                break
    a = series.arrays()
    after = a["time"] >= t_trig if hit else np.zeros(len(series), bool)
    end = after & (a["time"] <= arrest_t) if math.isfinite(arrest_t) else after
    slip = float(np.trapz(a["velocity"][end], a["time"][end])) if np.count_nonzero(end) > 1 else 0.0
    peak = float(np.max(a["velocity"][after])) if np.any(after) else float("nan")
    fail_t = (_failure_time(a["time"], a["velocity"], t_trig, failure_velocity, failure_window)
              if hit else float("nan"))
    return ShutInResult(background, hit, dict(trigger), t_trig, p_trig,
                        math.isfinite(arrest_t), arrest_t, arrest_t - t_trig, slip, peak,
                        steps, a, math.isfinite(fail_t), fail_t, arrest_velocity, win)


# ---------------------------------------------------------------- controllers

Controller = Callable[[Any], "Mapping[str, float] | None"]


@dataclasses.dataclass
class ControlledRun(analysis._ToDict):
    """Frames queried every ``every`` [t0] and the loads the controller set:
    ``actions`` is a list of {"step", "time", "loads"} entries."""
    every: float
    duration: float
    series: dict
    actions: list[dict]


def run_controlled(client: Any, controller: Controller, duration: float, every: float,
                   timeout: float | None = None) -> ControlledRun:
    """Lockstep control loop for ``duration`` [t0]: run for ``every`` [t0],
    query, call ``controller(frame)``; a returned dict of loads (tau,
    sigma_n, p_inj [E], optional ramp [t0]) is applied before the next chunk.
    Deterministic: the controller sees exactly one frame per chunk, in order.
    Each chunk is one server run, but all but the last are sent as continued,
    so the run file holds one run_started and one run_finished event for the
    whole controlled run (docs/decisions.md says why it is chunked)."""
    if not every > 0:
        raise ValueError(f"every = {every!r}: allowed a positive duration [t0]")
    series = _Series()
    actions: list[dict] = []
    q = client.query()
    series.add(q)
    t_end = float(field(q, "time")) + duration
    try:
        while float(field(q, "time")) + 1e-12 < t_end:
            last = float(field(q, "time")) + every + 1e-12 >= t_end
            client.run(duration=every, timeout=timeout, continued=not last)
            q = client.query()
            series.add(q)
            loads = controller(q)
            if loads:
                client.set_load(**dict(loads))
                actions.append({"step": int(field(q, "step")), "time": float(field(q, "time")),
                                "loads": dict(loads)})
    except BaseException:
        # Close the continued run in the run file; if the server is gone too,
        # the error worth seeing is the one being raised.
        with contextlib.suppress(Exception):
            client.stop()
        raise
    return ControlledRun(every, duration, series.arrays(), actions)


@dataclasses.dataclass
class SlipRateCeiling:
    """Adaptive injection: keep the slip rate under ``ceiling`` [d̄/t0].

    When V > ceiling, p_inj drops by ``drop`` [E] (not below ``p_min``);
    otherwise it rises at ``rise_rate`` [E/t0] (not above ``p_max``). The rise
    uses the simulated time between frames, so the schedule does not depend
    on how often the controller is called.
    """
    ceiling: float
    p_min: float
    p_max: float
    drop: float
    rise_rate: float
    _last_time: float | None = dataclasses.field(default=None, repr=False)

    def __call__(self, frame: Any) -> dict | None:
        t = float(field(frame, "time"))
        p = float(field(frame, "p_inj") or 0.0)
        dt = 0.0 if self._last_time is None else t - self._last_time
        self._last_time = t
        if float(field(frame, "velocity")) > self.ceiling:
            new = max(self.p_min, p - self.drop)
        else:
            new = min(self.p_max, p + self.rise_rate * dt)
        return None if new == p else {"p_inj": new}


@dataclasses.dataclass
class TrafficLight:
    """Traffic-light injection scheme on the slip rate V [d̄/t0].

    green (V < amber): raise p_inj at ``rise_rate`` [E/t0] up to ``p_max``;
    amber (amber ≤ V < red): hold p_inj; red (V ≥ red): shut in to
    ``background`` [E] and stay shut in (latched) until V has been below
    ``resume`` [d̄/t0] for ``resume_after`` [t0]; then green again.
    ``state`` is the current light ("green", "amber", "red").
    """
    amber: float
    red: float
    background: float
    rise_rate: float
    p_max: float
    resume: float = 0.0
    resume_after: float = float("inf")
    state: str = "green"
    _last_time: float | None = dataclasses.field(default=None, repr=False)
    _quiet_since: float | None = dataclasses.field(default=None, repr=False)

    def __call__(self, frame: Any) -> dict | None:
        t = float(field(frame, "time"))
        v = float(field(frame, "velocity"))
        p = float(field(frame, "p_inj") or 0.0)
        dt = 0.0 if self._last_time is None else t - self._last_time
        self._last_time = t
        if self.state == "red" or v >= self.red:
            return self._red(t, v, p)
        if v >= self.amber:
            self.state = "amber"
            return None
        self.state = "green"
        new = min(self.p_max, p + self.rise_rate * dt)
        return None if new == p else {"p_inj": new}

    def _red(self, t: float, v: float, p: float) -> dict | None:
        if self.state != "red":
            self.state, self._quiet_since = "red", None
        if v < self.resume:
            self._quiet_since = t if self._quiet_since is None else self._quiet_since
            if t - self._quiet_since >= self.resume_after:
                self.state = "green"
        else:
            self._quiet_since = None
        return None if p == self.background else {"p_inj": self.background}


def events_of_step(record: StepRecord | Mapping[str, Any], threshold: float,
                   end_threshold: float | None = None) -> analysis.EventCatalogue:
    """Slip-event catalogue of one step's time series (see analysis.slip_events)."""
    s = field(record, "series")
    return analysis.slip_events(s["time"], s["velocity"], threshold, end_threshold,
                                dilation=s.get("dilation"))


__all__: Sequence[str] = (
    "StepRecord", "HysteresisResult", "hysteresis_loop", "setup_a", "setup_b",
    "ShutInResult", "shut_in", "ControlledRun", "run_controlled", "SlipRateCeiling",
    "TrafficLight", "events_of_step", "SERIES_KEYS", "window_mean_velocity",
)
