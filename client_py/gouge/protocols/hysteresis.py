"""The hysteresis loop (SPEC §6): a load stepped up until the layer fails and
down until it arrests, each step held until it has relaxed or slides
steadily, driven through a Gouge client.

Written against this client contract (units nondimensional: stress E, time
t0, velocity d̄/t0, length d̄):

* ``client.set_load(tau=None, sigma_n=None, p_inj=None, ramp=None)``
* ``client.run(steps=None, duration=None, until=None, timeout=None)`` — blocks
  until the run ends (``timeout``: wall-clock seconds). The protocols only
  use ``steps`` or ``duration`` and ignore the returned value.
* ``client.query()`` — dict or object with step, time, tau, sigma_n, p_inj,
  velocity, dilation, porosity, coordination, mu (and, when available,
  thickness).

The loop runs the simulation in chunks of ``sample_every`` [t0] and queries
after each chunk, so its decisions depend only on the simulated state: the
same server state and arguments give the same experiment. Results are
dataclasses with ``to_dict()`` for JSON. The loop as the commands and sweeps
run it (settings, settling, presets) is gouge.protocols.loop.
"""

from __future__ import annotations

import dataclasses
from typing import Any, Mapping

import numpy as np

from gouge.analysis.fits import HysteresisAmplitude, hysteresis_amplitude, steady_state
from gouge.analysis.slip_events import EventCatalogue, failure_delay, slip_events
from gouge.analysis.windows import window_mean_velocity
from gouge.protocols.sampling import Series, advance
from gouge.records import BRANCH_FAILURE, BRANCH_SLIDING, BRANCH_STATIC, JsonRecord, field


# ---------------------------------------------------------------- hysteresis loop

@dataclasses.dataclass
class StepRecord(JsonRecord):
    """One load step of a hysteresis loop.

    load: the driven quantity (tau or p_inj) [E]; branch: 1 static, 2 failure,
    3 sliding on the way down; phase "up" or "down"; state at the end of the
    hold: "relaxed", "sliding" or "timeout". velocity, velocity_err [d̄/t0]
    (steady value of the last window); tau, sigma_n, p_inj [E]; mu [-];
    porosity, coordination [-]; dilation, thickness [d̄]; shear_rate [1/t0];
    t_start, duration [t0]; series: the query() samples of the hold;
    mu_interior [-]: tau/(sigma_n − mean pore pressure of the layer), the
    friction on the pressure the grains feel where the boundary's P_inj has
    not reached the interior yet (mu takes sigma_n − p_inj).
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
    mu_interior: float = float("nan")


@dataclasses.dataclass
class HysteresisResult(JsonRecord):
    """All steps of all cycles, plus per-cycle outcome and mu_s/mu_k summary."""
    drive: str
    start: float
    step: float
    records: list[StepRecord]
    failed: list[bool]
    arrested: list[bool]
    amplitude: HysteresisAmplitude | None = None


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


def _hold(client: Any, s: HoldSettings, sliding_velocity: float) -> tuple[str, Series]:
    """Run in chunks until the layer has relaxed (|V| < arrest_velocity over a
    whole window) or slides steadily (V > ``sliding_velocity`` [d̄/t0] over the
    window and steady), never shorter than ``hold`` nor longer than ``max_hold``.

    On the way up "sliding" must mean failure (V > failure_velocity); on the
    way down any motion above arrest_velocity is still sliding, so a slow
    steady slide is recognised without waiting for the time cap."""
    series = Series()
    q = client.query()
    series.add(q)
    t_start = float(field(q, "time"))
    while True:
        q = advance(client, s.sample_every, s.timeout)
        series.add(q)
        elapsed = float(field(q, "time")) - t_start
        if elapsed + 1e-12 >= s.hold:
            state = _hold_state(series, s, sliding_velocity)
            if state is not None:
                return state, series
        if elapsed + 1e-12 >= s.max_hold:
            return "timeout", series


def _hold_state(series: Series, s: HoldSettings, sliding_velocity: float) -> str | None:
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
        ss = steady_state(t, v, window=s.window, rel_tol=s.rel_tol)
        if ss.steady:
            return "sliding"
    return None


def _confirm_failure(client: Any, s: HoldSettings, series: Series) -> str:
    """Keeps holding a step that looks like failure until ``failure_hold`` [t0]
    after its start, then until it slides steadily, arrests, or another
    ``max_hold`` [t0] has passed. A layer can sit on a plateau of slow sliding
    before it accelerates, or arrest after a long slip event; this tells them
    from failure and lets the acceleration be fitted. Returns the new state."""
    t_start = series.cols["time"][0]
    while True:
        q = advance(client, s.sample_every, s.timeout)
        series.add(q)
        elapsed = float(field(q, "time")) - t_start
        if elapsed + 1e-12 >= s.failure_hold:
            state = _hold_state(series, s, s.failure_velocity)
            if state is not None:
                return state
        if elapsed + 1e-12 >= s.failure_hold + s.max_hold:
            return "timeout"


def _sustained(series: Series, s: HoldSettings) -> bool:
    """V > failure_velocity over the whole last window: sustained sliding.
    A single fast sample at the time cap may be an elastic transient."""
    a = series.arrays()
    t, v = a["time"], a["velocity"]
    return bool(np.all(v[t >= t[-1] - s.window] > s.failure_velocity))


def _record(cycle: int, index: int, phase: str, load: float, branch: int, state: str,
            series: Series, s: HoldSettings) -> StepRecord:
    a = series.arrays()
    t, v = a["time"], a["velocity"]
    ss = steady_state(t, v, window=s.window, rel_tol=s.rel_tol)
    last = t >= t[-1] - s.window

    def tail_of(x: np.ndarray) -> float:
        x = x[last]
        return float(np.nanmean(x)) if np.any(np.isfinite(x)) else float("nan")

    def tail(key: str) -> float:
        return tail_of(a[key])

    with np.errstate(divide="ignore", invalid="ignore"):
        mu_interior = tail_of(a["tau"] / (a["sigma_n"] - a["mean_pressure"]))

    h = tail("thickness")
    delay = float("nan")
    if branch == BRANCH_FAILURE:
        fd = failure_delay(t, v, float(t[0]), s.failure_velocity,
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
        series={k: val for k, val in a.items()}, mu_interior=mu_interior)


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
                    failure_hold: float = 0.0, unload: bool = True, down_hold: float | None = None,
                    down_max_hold: float | None = None) -> HysteresisResult:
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
    With ``unload`` False the loop ends at the failure step: for a layer
    whose way down would not arrest in any affordable time, where only the
    way up is wanted (the failure delay, the slip events before failure).
    ``down_hold``, ``down_max_hold`` [t0]: the way down's steps held so
    long instead (the sliding steps of branch 3, whose λ a hold shorter than
    the momentum time may not have settled); None: ``hold``, ``max_hold``.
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
    s_down = dataclasses.replace(s, hold=s.hold if down_hold is None else float(down_hold),
                                 max_hold=s.max_hold if down_max_hold is None else float(down_max_hold))
    if s_down.max_hold < s_down.hold:
        raise ValueError(f"down_max_hold {s_down.max_hold:g} t0 is below down_hold {s_down.hold:g} t0")
    records: list[StepRecord] = []
    failed: list[bool] = []
    arrested: list[bool] = []
    for c in range(cycles):
        up = _cycle_up(client, c, drive, start, step, max_load, s, ramp, records)
        failed.append(up)
        if not up or not unload:
            arrested.append(False)
            break
        down = _cycle_down(client, c, drive, records[-1].load, step, min_load, s_down, ramp,
                           records)
        arrested.append(down)
        if not down:
            break
    amp = hysteresis_amplitude(records) if records else None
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


def events_of_step(record: StepRecord | Mapping[str, Any], threshold: float,
                   end_threshold: float | None = None) -> EventCatalogue:
    """Slip-event catalogue of one step's time series (see gouge.analysis.slip_events)."""
    s = field(record, "series")
    return slip_events(s["time"], s["velocity"], threshold, end_threshold,
                       dilation=s.get("dilation"))
