"""The experiments layer: hysteresis loops (setups A and B) on a server, their
analysis, ``results.json`` and the figures (used by ``python -m gouge demo``,
``loop`` and ``plot``).

Units are nondimensional (length d̄, stress E, time t0, velocity d̄/t0, shear
rate 1/t0, lambda t0); every key of results.json names its unit
(``_E``, ``_t0``, ``_d``, ``_d_per_t0``, ``_per_t0``, ``_s``; no suffix:
dimensionless), and ``units_si`` gives the SI size of the units.
"""
from __future__ import annotations

import dataclasses
import json
import math
import os
import time
from pathlib import Path
from typing import Any, Callable, Optional, Sequence

import numpy as np

from . import analysis, protocols, run_records
from .analysis import BRANCH_FAILURE, BRANCH_SLIDING, BRANCH_STATIC, field, finite_or_none

#: Small wet layer for tests and ``demo --quick`` (300 grains, l/h = 2, the
#: demo's fluid); prepared in about a second.
QUICK_WET_SCENE = {"name": "quick-wet", "grains": {"interior": 300, "aspect": 2.0, "seed": 3},
                   "integration": {"c_dt": 0.2}, "fluid": {"k_c": 1e-6}}


@dataclasses.dataclass
class LoopSettings:
    """How a loop is driven. setup "A" (tau stepped, dry) or "B" (p_inj
    stepped at tau = 0.2·sigma_n); step_fraction: load step / sigma_n [-];
    hold, max_hold, sample_every, window [t0] (see protocols.hysteresis_loop);
    failure_velocity, arrest_velocity (window-mean), event_velocity (slip-event
    threshold) [d̄/t0]; failure_hold: minimum hold of the failure step [t0]
    (so that its acceleration is seen to the end); settle_max: longest
    settling at the starting loads before the first step [t0], reached over
    preload_ramp [t0]; settle_pressure_over_sigma_n: if set, settling also
    waits until the top-wall pore pressure stays within this fraction of
    sigma_n of P_inj over a window (a layer of low permeability is still
    taking in fluid, or pressurising it by compaction, long after its
    velocity has settled); profile_every [steps] and profile_bins for the run
    file's depth profiles; record_every [steps] for its series; unload:
    False ends the loop at the failure step (no way down)."""
    setup: str = "B"
    step_fraction: float = 0.01
    cycles: int = 1
    hold: float = 1500.0
    max_hold: float = 6000.0
    sample_every: float = 50.0
    window: float = 500.0
    failure_velocity: float = 1e-3
    arrest_velocity: float = 2e-5
    event_velocity: float = 5e-4
    failure_hold: float = 0.0
    settle_max: float = 10000.0
    settle_pressure_over_sigma_n: Optional[float] = None
    preload_ramp: float = 500.0
    profile_every: int = 700
    profile_bins: int = 16
    record_every: int = 50
    unload: bool = True

    def to_json(self) -> dict:
        """The settings with their units in the keys."""
        return {"setup": self.setup, "step_fraction_of_sigma_n": self.step_fraction,
                "cycles": self.cycles, "hold_t0": self.hold, "max_hold_t0": self.max_hold,
                "sample_every_t0": self.sample_every, "window_t0": self.window,
                "failure_velocity_d_per_t0": self.failure_velocity,
                "arrest_velocity_d_per_t0": self.arrest_velocity,
                "event_velocity_d_per_t0": self.event_velocity,
                "failure_hold_t0": self.failure_hold, "settle_max_t0": self.settle_max,
                "settle_pressure_of_sigma_n": self.settle_pressure_over_sigma_n,
                "preload_ramp_t0": self.preload_ramp,
                "profile_every_steps": self.profile_every, "profile_bins": self.profile_bins,
                "record_every_steps": self.record_every, "unload": self.unload}


#: The demo's loop on the default-wet scene: two cycles, steps of 0.01·sigma_n
#: held 4000–12000 t0 and the failure step at least 25000 t0, about three
#: momentum times zeta_v ≈ 8000 t0 of a 24 d̄ layer (lambda ≈ 50 t0); 4–6
#: minutes of wall time on one core (docs/results.md).
DEMO_SETTINGS = LoopSettings(cycles=2, hold=4000.0, max_hold=12000.0, window=1500.0,
                             failure_hold=25000.0)
#: A coarse loop on QUICK_WET_SCENE, for tests (< 1 minute).
QUICK_SETTINGS = LoopSettings(step_fraction=0.04, hold=300.0, max_hold=1200.0,
                              sample_every=25.0, window=150.0, failure_hold=600.0,
                              settle_max=3000.0, preload_ramp=150.0, profile_every=400)


# ---------------------------------------------------------------- running

class ProgressClient:
    """Wraps a Client and prints one line per load change: wall time [s],
    simulated time [t0], the window-mean V [d̄/t0] of the step just held and
    the new load [E]. Everything else is passed through."""

    def __init__(self, client: Any, printer: Callable[[str], None] = print,
                 window: float = 500.0):
        self._client, self._print, self._window = client, printer, window
        self._t_wall = time.monotonic()
        self._samples: list[tuple[float, float]] = []
        self._n = 0

    def __getattr__(self, name: str) -> Any:
        return getattr(self._client, name)

    def query(self, *args, **kwargs):
        q = self._client.query(*args, **kwargs)
        self._samples.append((q.time, q.slip))
        return q

    def set_load(self, **loads):
        loads_text = ", ".join(f"{k} = {v:.6g} E" for k, v in loads.items()
                               if v is not None and k != "ramp")
        self._print(f"[{time.monotonic() - self._t_wall:7.1f} s] t = {self._t():9.0f} t0  "
                    f"mean V (last {self._window:g} t0) = {self._mean_v():+.2e} d̄/t0  "
                    f"-> load step {self._n}: {loads_text}")
        self._n += 1
        return self._client.set_load(**loads)

    def _t(self) -> float:
        return self._samples[-1][0] if self._samples else 0.0

    def _mean_v(self) -> float:
        if len(self._samples) < 2:
            return 0.0
        t, s = np.array(self._samples).T
        return protocols.window_mean_velocity(t, np.zeros_like(t), s, t[-1] - self._window, t[-1])


def settle(client: Any, settings: LoopSettings) -> dict:
    """Brings the loads to the loop's starting point (setup A: as they are;
    B: tau = 0.2·sigma_n and p_inj = 0.2·sigma_n, ramped over preload_ramp
    [t0]) and runs until the window-mean velocity is below arrest_velocity
    and, with settle_pressure_over_sigma_n, the top-wall pressure has stayed
    that close to P_inj over the window (at most settle_max [t0]): a freshly
    prepared layer creeps for a few d̄ under its first load, which would
    otherwise pass for failure at the first step, and one of low
    permeability keeps drawing in fluid or pressurising it as it compacts.
    Returns the settling time [t0], the slip [d̄], whether it settled, and
    the top-wall pressure history over the settling (time [t0], P_top [E])
    with its last excess over P_inj [E], so the drift before the first load
    step can be shown."""
    q = client.query()
    if settings.setup.upper() == "B":
        client.set_load(tau=0.2 * q.sigma_n, p_inj=0.2 * q.sigma_n, ramp=settings.preload_ramp)
    t0, s0 = q.time, q.slip
    t, sl, p_top = [q.time], [q.slip], [_top_pressure(q)]
    tolerance = (None if settings.settle_pressure_over_sigma_n is None
                 else settings.settle_pressure_over_sigma_n * q.sigma_n)

    def result(settled: bool) -> dict:
        return {"settled": settled, "settle_time_t0": q.time - t0, "settle_slip_d": q.slip - s0,
                "top_pressure_excess_E": p_top[-1] - float(q.p_inj or 0.0),
                "history": {"time_t0": t, "top_pressure_E": p_top}}

    while True:
        client.run(duration=settings.sample_every, timeout=None)
        q = client.query()
        t.append(q.time)
        sl.append(q.slip)
        p_top.append(_top_pressure(q))
        elapsed = q.time - t0
        if elapsed >= max(settings.window, settings.preload_ramp) + settings.window:
            ta, sa = np.asarray(t), np.asarray(sl)
            v = protocols.window_mean_velocity(ta, np.zeros_like(ta), sa, ta[-1] - settings.window, ta[-1])
            in_window = ta >= ta[-1] - settings.window
            drift = float(np.max(np.abs(np.asarray(p_top)[in_window] - float(q.p_inj or 0.0))))
            if abs(v) < settings.arrest_velocity and (tolerance is None or drift <= tolerance):
                return result(True)
        if elapsed >= settings.settle_max:
            return result(False)


def _top_pressure(q: Any) -> float:
    """Top-wall pore pressure [E]; 0 for a dry layer."""
    return float(field(q, "top_pressure") or 0.0)


def run_loop(client: Any, settings: LoopSettings) -> protocols.HysteresisResult:
    """Runs setup A or B on ``client`` (records depth profiles to the run file
    as it goes) and returns the protocol's result."""
    client.set_stream(record_every=settings.record_every, profile_every=settings.profile_every,
                      profile_bins=settings.profile_bins)
    kwargs = dict(step_fraction=settings.step_fraction, cycles=settings.cycles,
                  hold=settings.hold, max_hold=settings.max_hold,
                  sample_every=settings.sample_every, window=settings.window,
                  failure_velocity=settings.failure_velocity,
                  arrest_velocity=settings.arrest_velocity, failure_hold=settings.failure_hold,
                  unload=settings.unload)
    if settings.setup.upper() == "A":
        return protocols.setup_a(client, **kwargs)
    if settings.setup.upper() == "B":
        return protocols.setup_b(client, **kwargs)
    raise ValueError(f"setup must be 'A' or 'B', got {settings.setup!r}")


# ---------------------------------------------------------------- analysis

def step_table(records: Sequence[Any]) -> list[dict]:
    """One row per load step, without the time series, units in the keys."""
    rows = []
    for r in records:
        rows.append({"cycle": int(field(r, "cycle", 0)), "phase": field(r, "phase"),
                     "branch": int(field(r, "branch")), "state": field(r, "state"),
                     "load_E": finite_or_none(field(r, "load")), "tau_E": finite_or_none(field(r, "tau")),
                     "sigma_n_E": finite_or_none(field(r, "sigma_n")),
                     "p_inj_E": finite_or_none(field(r, "p_inj")), "mu": finite_or_none(field(r, "mu")),
                     "velocity_d_per_t0": finite_or_none(field(r, "velocity")),
                     "velocity_err_d_per_t0": finite_or_none(field(r, "velocity_err")),
                     "shear_rate_per_t0": finite_or_none(field(r, "shear_rate")),
                     "porosity": finite_or_none(field(r, "porosity")),
                     "coordination": finite_or_none(field(r, "coordination")),
                     "dilation_d": finite_or_none(field(r, "dilation")),
                     "thickness_d": finite_or_none(field(r, "thickness")),
                     "t_start_t0": finite_or_none(field(r, "t_start")),
                     "duration_t0": finite_or_none(field(r, "duration"))})
    return rows


def _series(r: Any) -> dict[str, np.ndarray]:
    return {k: np.asarray(v, dtype=float) for k, v in (field(r, "series") or {}).items()}


def _failure_record(records: Sequence[Any], cycle: int = 0) -> Any | None:
    for r in records:
        if int(field(r, "cycle", 0)) == cycle and int(field(r, "branch")) == BRANCH_FAILURE:
            return r
    return None


def _lambda_of_fit(fit: analysis.TransientFit, r: Any) -> dict:
    """lambda [t0] from a transient's zeta_v with the step's h, sigma_n', nu."""
    h = float(field(r, "thickness"))
    sigma_eff = float(field(r, "sigma_n")) - float(field(r, "p_inj") or 0.0)
    nu = analysis.solid_fraction(float(field(r, "porosity")))
    lam, err = analysis.lambda_from_zeta(fit.zeta_v, h, sigma_eff, nu, zeta_v_err=fit.zeta_v_err)
    return {"v_ss_d_per_t0": finite_or_none(fit.v_ss), "b1_d_per_t0": finite_or_none(fit.b1),
            "zeta_v_t0": finite_or_none(fit.zeta_v), "zeta_v_err_t0": finite_or_none(fit.zeta_v_err),
            "t_start_t0": finite_or_none(fit.t_start), "rms_d_per_t0": finite_or_none(fit.rms),
            "lambda_t0": finite_or_none(lam), "lambda_err_t0": finite_or_none(err),
            "h_d": h, "sigma_eff_E": sigma_eff, "nu_solid_fraction_monolayer": finite_or_none(nu)}


def _fit_step(r: Any, t_start: float | None, sample_every: float
              ) -> tuple[analysis.TransientFit | None, dict | None]:
    """Transient fit of one step from ``t_start`` [t0]; ``resolved`` is False
    when zeta_v [t0] is below two samples, beyond the fitted span, or less
    certain than its own value (then its lambda means nothing)."""
    s = _series(r)
    try:
        fit = analysis.fit_transient(s["time"], s["velocity"], t_start)
    except (RuntimeError, ValueError):
        return None, None
    js = _lambda_of_fit(fit, r)
    span = float(s["time"][-1]) - fit.t_start
    js["resolved"] = bool(2 * sample_every < fit.zeta_v < span and fit.zeta_v_err < fit.zeta_v)
    return fit, js


def transient_fits(records: Sequence[Any], settings: LoopSettings) -> list[tuple[str, Any, Any, dict]]:
    """Fits of v(t) = V_ss + B1·exp(−t/zeta_v): the failure step (from the
    onset of sustained sliding) and the first step down (from the step).
    Returns (label, record, TransientFit, json dict) for each fit that worked."""
    out = []
    fail = _failure_record(records)
    if fail is not None:
        s = _series(fail)
        fd = analysis.failure_delay(s["time"], s["velocity"], float(s["time"][0]),
                                    settings.failure_velocity, settings.window)
        fit, js = _fit_step(fail, fd.onset if fd.failed else None, settings.sample_every)
        if fit is not None:
            out.append(("failure (branch 2)", fail, fit, js))
    downs = [r for r in records if field(r, "phase") == "down"
             and int(field(r, "branch")) == BRANCH_SLIDING and int(field(r, "cycle", 0)) == 0]
    if downs:
        fit, js = _fit_step(downs[0], None, settings.sample_every)
        if fit is not None:
            out.append(("first step down (branch 3)", downs[0], fit, js))
    return out


def up_phase_series(records: Sequence[Any], cycle: int = 0) -> dict[str, np.ndarray]:
    """The series of all steps of the way up of ``cycle`` (to the end of the
    failure step), concatenated in time."""
    parts = [_series(r) for r in records
             if int(field(r, "cycle", 0)) == cycle and field(r, "phase") == "up"]
    if not parts:
        return {}
    return {k: np.concatenate([p[k] for p in parts]) for k in parts[0]}


def failure_analysis(records: Sequence[Any], settings: LoopSettings) -> dict:
    """Failure delay [t0] after the critical load step, the arrested slip
    events before it (over the whole way up and within the delay), and the
    dilation [d̄] accumulated before failure (from the loop start and within
    the delay)."""
    fail = _failure_record(records)
    if fail is None:
        return {"failed": False}
    s = _series(fail)
    fd = analysis.failure_delay(s["time"], s["velocity"], float(s["time"][0]),
                                settings.failure_velocity, settings.window,
                                event_velocity=settings.event_velocity,
                                dilation=s["dilation"])
    up = up_phase_series(records)
    stop = fd.onset if fd.failed else float(up["time"][-1])
    before = up["time"] <= stop
    pressure = up.get("top_pressure")
    cat = analysis.slip_events(up["time"][before], up["velocity"][before],
                               settings.event_velocity, dilation=up["dilation"][before],
                               pressure=None if pressure is None else pressure[before])
    events = [{"onset_t0": e.onset, "duration_t0": e.duration, "slip_d": e.slip,
               "peak_velocity_d_per_t0": e.peak_velocity, "dilation_d": finite_or_none(e.dilation),
               "top_pressure_drop_E": finite_or_none(e.pressure_drop)}
              for e in cat.events]
    return {"failed": bool(fd.failed), "failure_step_load_E": finite_or_none(field(fail, "load")),
            "failure_delay_t0": finite_or_none(fd.delay), "failure_onset_t0": finite_or_none(fd.onset),
            "failure_step_start_t0": finite_or_none(fd.t_step),
            "events_in_delay": len(fd.events),
            "dilation_in_delay_d": finite_or_none(fd.dilation_before),
            "dilation_before_failure_from_loop_start_d":
                finite_or_none(float(up["dilation"][before][-1] - up["dilation"][0])),
            "slip_events_before_failure": events,
            "slip_before_failure_in_events_d": cat.total_slip}


def analyse(result: Any, settings: LoopSettings, info: Any | None = None) -> dict:
    """The results.json content (everything but wall time and file names)."""
    records = field(result, "records")
    amp = analysis.hysteresis_amplitude(records)
    out: dict[str, Any] = {"settings": settings.to_json()}
    if info is not None:
        out["scene"] = {"name": info.scene_name, "grains": info.grains,
                        "interior_grains": info.interior_grains, "box_length_d": info.box_length,
                        "dt_t0": info.dt, "wet": info.wet, "scene_json": json.loads(info.scene_json)}
        out["units_si"] = dataclasses.asdict(info.units)
    h = [float(field(r, "thickness")) for r in records if finite_or_none(field(r, "thickness"))]
    if h and info is not None:
        out["scene"]["l_over_h"] = info.box_length / float(np.mean(h))
    out["failed"] = list(field(result, "failed"))
    out["arrested"] = list(field(result, "arrested"))
    out["mu_static"] = [finite_or_none(x) for x in amp.mu_static]
    out["mu_kinetic"] = [finite_or_none(x) for x in amp.mu_kinetic]
    out["delta_mu"] = [finite_or_none(x) for x in amp.delta_mu]
    out["mu_arrest"] = mu_arrest(records)
    out["branch3_fit"] = _branch3_fit(records)
    out["branch3_fit_per_cycle"] = [_branch3_fit(records, c) for c in analysis.cycles_of(records)]
    out["failure_delay_per_cycle"] = delays_per_cycle(records, settings)
    out["transients"] = [dict(js, label=label) for label, _, _, js in transient_fits(records, settings)]
    out["failure"] = failure_analysis(records, settings)
    out["steps"] = step_table(records)
    out["simulated_time_t0"] = finite_or_none(sum(float(field(r, "duration")) for r in records))
    return out


def mu_arrest(records: Sequence[Any]) -> list[float | None]:
    """Per cycle, mu [-] of the step at which the layer arrested on the way
    down (None if it did not): mu_kinetic lies between it and the last
    sliding step, or between it and mu_static when it arrests at once."""
    out = []
    for c in analysis.cycles_of(records):
        arrested = [r for r in records if int(field(r, "cycle", 0)) == c
                    and field(r, "phase") == "down" and int(field(r, "branch")) == BRANCH_STATIC]
        out.append(finite_or_none(field(arrested[-1], "mu")) if arrested else None)
    return out


def delays_per_cycle(records: Sequence[Any], settings: LoopSettings) -> list[dict]:
    """Per cycle: failure delay [t0] after the critical step and the dilation
    [d̄] accumulated within it (the reference saw the delay in the first
    cycle only)."""
    out = []
    for c in analysis.cycles_of(records):
        fail = _failure_record(records, c)
        if fail is None:
            continue
        s = _series(fail)
        fd = analysis.failure_delay(s["time"], s["velocity"], float(s["time"][0]),
                                    settings.failure_velocity, settings.window,
                                    event_velocity=settings.event_velocity, dilation=s["dilation"])
        out.append({"cycle": c, "failure_delay_t0": finite_or_none(fd.delay),
                    "events_in_delay": len(fd.events),
                    "dilation_in_delay_d": finite_or_none(fd.dilation_before)})
    return out


def _branch3_fit(records: Sequence[Any], cycle: int = 0) -> dict | None:
    """mu = mu_kinetic + lambda·shear_rate on branch 3 of ``cycle`` (≥ 3 points)."""
    b3 = [r for r in records if int(field(r, "branch")) == BRANCH_SLIDING
          and int(field(r, "cycle", 0)) == cycle]
    if len(b3) < 3:
        return {"n": len(b3), "note": "fewer than 3 branch-3 steps: no fit"}
    fit = analysis.fit_branch3(b3)
    return {"mu_kinetic": fit.mu_kinetic, "mu_kinetic_err": finite_or_none(fit.mu_kinetic_err),
            "lambda_t0": fit.lam, "lambda_err_t0": finite_or_none(fit.lam_err), "n": fit.n,
            "rms": fit.rms}


# ---------------------------------------------------------------- figures

def contact_pairs(snap: dict, k_n: float = 1.0) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Touching pairs (i, j) of a snapshot and their elastic normal force
    k_n·overlap [E·d̄²] (k_n [E·d̄]; the dashpot part is left out), found from
    the positions and radii with periodic x. Wall–wall pairs are dropped.
    A snapshot from the server carries the pairs with their full normal force
    (elastic + dashpot); those are used when present."""
    if "contact_i" in snap and len(snap["contact_i"]):
        return (np.asarray(snap["contact_i"]), np.asarray(snap["contact_j"]),
                np.asarray(snap["contact_normal_force"], float))
    from scipy.spatial import cKDTree

    x, z, r = (np.asarray(snap[k], float) for k in ("x", "z", "radius"))
    length = float(snap["box_length"])
    zz = z - z.min()
    tree = cKDTree(np.column_stack([np.mod(x, length), zz]),
                   boxsize=[length, zz.max() + 10.0 * r.max() + 1.0])
    pairs = tree.query_pairs(2.0 * float(r.max()), output_type="ndarray")
    i, j = pairs[:, 0], pairs[:, 1]
    dx = x[j] - x[i]
    dx -= length * np.round(dx / length)
    overlap = r[i] + r[j] - np.hypot(dx, z[j] - z[i])
    kind = np.asarray(snap["kind"])
    keep = (overlap > 0) & ((kind[i] == 0) | (kind[j] == 0))
    return i[keep], j[keep], k_n * overlap[keep]


def write_figures(records: Sequence[Any], results: dict, out: Path, settings: LoopSettings,
                  run_file: Path | None = None, snapshot: dict | None = None) -> list[str]:
    """All figures of a loop as PNG files in ``out``; returns the paths.
    The space–time section and the layer picture come from the run file
    (profiles, last snapshot) or ``snapshot`` (Client.snapshot())."""
    from . import figures

    out.mkdir(parents=True, exist_ok=True)
    paths = []
    fit = None
    b3 = [r for r in records if int(field(r, "branch")) == BRANCH_SLIDING]
    if len(b3) >= 3:
        fit = analysis.fit_branch3(b3)
    setup = results.get("settings", {}).get("setup", settings.setup)
    paths.append(figures.hysteresis(records, out / "hysteresis.png", fit=fit,
                                    title=f"setup {setup}: mu vs V"))
    if setup.upper() == "B":
        paths.append(figures.velocity_vs_pinj(records, out / "velocity_vs_pinj.png"))
    paths.append(figures.state_loops(records, out / "porosity_z_loops.png"))
    fits = transient_fits(records, settings)
    if fits:
        ser = []
        for _, r, f, _ in fits:
            s = _series(r)
            keep = s["time"] >= f.t_start  # the fit holds from its start only
            ser.append((s["time"][keep], s["velocity"][keep]))
        paths.append(figures.transients(ser, out / "transients.png", fits=[f for _, _, f, _ in fits],
                                        labels=[label for label, *_ in fits]))
    up = up_phase_series(records)
    if up:
        fail = results.get("failure", {})
        ev = [{"onset": e["onset_t0"]} for e in fail.get("slip_events_before_failure", [])]
        paths.append(figures.dilation_before_failure(
            up["time"], up["dilation"] - up["dilation"][0], up["velocity"],
            out / "dilation_before_failure.png", t_failure=fail.get("failure_onset_t0"),
            events=ev))
    st = run_records.space_time(run_file) if run_file is not None and run_file.exists() else None
    if st is not None:
        paths.append(figures.space_time(*st[:3], out / "space_time.png", pressure=st[3]))
        # Through the whole delay: from the start of the failure step (or
        # 4000 t0 before the onset, whichever is earlier) to 2000 t0 after it.
        fail = results.get("failure", {})
        onset, step_start = fail.get("failure_onset_t0"), fail.get("failure_step_start_t0")
        begin = min(onset - 4000.0, step_start - 500.0) if onset and step_start else (onset or 0.0) - 4000.0
        near = (st[0] >= begin) & (st[0] <= onset + 2000.0) if onset else None
        if near is not None and np.count_nonzero(near) > 2:
            paths.append(figures.space_time(
                st[0][near], st[1], st[2][:, near], out / "space_time_failure.png",
                pressure=None if st[3] is None else st[3][:, near]))
    snap = snapshot or (run_records.last_snapshot(run_file) if run_file is not None and run_file.exists() else None)
    if snap is not None:
        i, j, f = contact_pairs(snap)
        paths.append(figures.layer(snap["x"], snap["z"], snap["radius"], snap["vx"],
                                   out / "layer.png", i=i, j=j, force=f,
                                   box_length=float(snap["box_length"])))
    return paths


# ---------------------------------------------------------------- reporting

def write_results(results: dict, out: Path) -> Path:
    """results.json (NaN and inf as null)."""
    path = out / "results.json"
    path.write_text(json.dumps(analysis._jsonable(results), indent=2))
    return path


def summary(results: dict) -> str:
    """Human-readable summary: mu_static, mu_kinetic, lambda with error,
    failure delay, dilation before failure, wall time."""
    def num(x, fmt=".4f"):
        return "n/a" if x is None or (isinstance(x, float) and not math.isfinite(x)) else format(x, fmt)

    fit = results.get("branch3_fit") or {}
    fail = results.get("failure", {})
    lines = [f"Gouge {results.get('command', 'loop')}: setup {results['settings']['setup']} "
             f"on {results.get('scene', {}).get('name', '?')} "
             f"({results.get('scene', {}).get('interior_grains', '?')} interior grains)",
             f"  mu_static            {', '.join(num(m) for m in results['mu_static'])}",
             f"  mu_kinetic           {', '.join(num(m) for m in results['mu_kinetic'])}  "
             f"(lowest sliding step on the way down)",
             f"  mu at arrest         {', '.join(num(m) for m in results.get('mu_arrest', []))}",
             f"  delta_mu             {', '.join(num(m) for m in results['delta_mu'])}"]
    if "lambda_t0" in fit:
        lines.append(f"  branch-3 fit         mu_k = {num(fit['mu_kinetic'])} ± {num(fit['mu_kinetic_err'])}, "
                     f"lambda = {num(fit['lambda_t0'], '.1f')} ± {num(fit['lambda_err_t0'], '.1f')} t0 "
                     f"({fit['n']} steps)")
    else:
        lines.append(f"  branch-3 fit         {fit.get('note', 'n/a')}")
    for tr in results.get("transients", []):
        lines.append(f"  transient ({tr['label']}): zeta_v = {num(tr['zeta_v_t0'], '.0f')} ± "
                     f"{num(tr['zeta_v_err_t0'], '.0f')} t0 -> lambda = {num(tr['lambda_t0'], '.1f')} ± "
                     f"{num(tr['lambda_err_t0'], '.1f')} t0"
                     + ("" if tr.get("resolved", True) else "  (not resolved)"))
    lines.append(f"  failure delay        {num(fail.get('failure_delay_t0'), '.0f')} t0 after the "
                 f"critical step, {fail.get('events_in_delay', 0)} arrested events in the delay, "
                 f"{len(fail.get('slip_events_before_failure', []))} on the way up")
    per = results.get("failure_delay_per_cycle", [])
    if len(per) > 1:
        lines.append("  delay per cycle      " + ", ".join(
            f"{num(d['failure_delay_t0'], '.0f')} t0" for d in per))
    lines.append(f"  dilation before failure {num(fail.get('dilation_before_failure_from_loop_start_d'))} d̄ "
                 f"(from loop start), {num(fail.get('dilation_in_delay_d'))} d̄ within the delay")
    lines.append(f"  simulated            {num(results.get('simulated_time_t0'), '.0f')} t0")
    if "wall_time_s" in results:
        lines.append(f"  wall time            {results['wall_time_s']:.1f} s")
    return "\n".join(lines)


def run_experiment(scene: Any, settings: LoopSettings, out: Path, command: str = "loop",
                   printer: Callable[[str], None] = print, cache: Any = None) -> dict:
    """Starts a server on ``scene`` with run file out/run.h5, runs the loop
    with progress lines, records a final snapshot, writes results.json and
    the figures, and returns the results dict."""
    from .server import Server

    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    run_file = out / "run.h5"
    if run_file.exists():
        run_file.unlink()
    t_wall = time.monotonic()
    with Server(scene=scene, run_file=run_file, cache=cache, startup_timeout=600) as srv:
        printer(f"server ready after {time.monotonic() - t_wall:.1f} s (scene {scene})")
        with srv.client(timeout=60) as c:
            info = c.info()
            printer(f"{info.interior_grains} interior grains, l = {info.box_length:.1f} d̄, "
                    f"dt = {info.dt:.4f} t0, wet = {info.wet}")
            c.set_stream(record_every=settings.record_every, profile_every=settings.profile_every,
                         profile_bins=settings.profile_bins)
            settled = settle(c, settings)
            printer(f"settled at the starting loads: {settled}")
            result = run_loop(ProgressClient(c, printer, settings.window), settings)
            snap = c.snapshot(record=True)
    results = analyse(result, settings, info)
    results["command"] = command
    results["settling"] = settled
    results["figures"] = [os.path.basename(p) for p in
                          write_figures(result.records, results, out, settings, run_file, snap)]
    results["run_file"] = str(run_file)
    results["wall_time_s"] = time.monotonic() - t_wall
    write_results(results, out)
    return results


def plot_run(run_file: Path, out: Path, settings: LoopSettings) -> dict:
    """Figures and results.json from a run file (records rebuilt from its
    series; branch labels from the results.json next to it when there is
    one)."""
    beside = Path(run_file).parent / "results.json"
    labels = json.loads(beside.read_text()).get("steps") if beside.exists() else None
    records = run_records.step_records(Path(run_file), settings, labels)
    p_inj = [r["p_inj"] for r in records]
    settings = dataclasses.replace(settings, setup="B" if p_inj and np.ptp(p_inj) > 0 else "A")
    result = {"records": records,
              "failed": [any(r["branch"] == BRANCH_FAILURE for r in records)],
              "arrested": [bool(records) and records[-1]["phase"] == "down"
                           and records[-1]["branch"] == BRANCH_STATIC]}
    results = analyse(result, settings)
    results["scene"] = run_records.scene_of(Path(run_file))
    results["command"] = "plot"
    results["figures"] = [os.path.basename(p) for p in
                          write_figures(records, results, Path(out), settings, Path(run_file))]
    write_results(results, Path(out))
    return results
