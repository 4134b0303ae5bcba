"""The steady_shear protocol: steady sliding held at a list of tau/sigma_n',
each step's window-mean velocity, porosity, coordination, friction and
dilation as scalars (units in the keys), and whether each step was steady.

A hold too short for the layer leaves V still rising or falling, and a mean
over the window then passes for a steady velocity it is not: each step
compares the mean V over the two halves of its window and, when they differ
by more than ``steadiness_tolerance`` of their mean, says so (``steady_at_f``
= 0, the drift in ``velocity_drift_at_f``, a warning in the case log and in
results.json's ``warnings``)."""
from __future__ import annotations

import dataclasses
from typing import Any, Callable, Optional

import numpy as np

from gouge.analysis.windows import window_mean_velocity
from gouge.protocols.registry import ErrorFactory, Protocol, register
from gouge.records import finite_or_none


@dataclasses.dataclass
class SteadyShearSettings:
    """tau_over_sigma_n: the list of tau/sigma_n' held in turn [-]; each held
    ``hold`` [t0], the last ``window`` [t0] averaged, sampled every
    ``sample_every`` [t0]; p_inj_over_sigma_n: P_inj/sigma_n [-] of a wet
    scene (None: leave it). steadiness_tolerance [-]: the largest relative
    difference of the mean V over the window's two halves of a steady step;
    rest_velocity [d̄/t0]: below it in both halves the layer is at rest, and
    steady however the tiny velocities compare."""
    tau_over_sigma_n: list = dataclasses.field(default_factory=list)
    hold: float = 2000.0
    window: float = 1000.0
    sample_every: float = 50.0
    p_inj_over_sigma_n: Optional[float] = None
    steadiness_tolerance: float = 0.1
    rest_velocity: float = 1e-6


def velocity_drift(t: np.ndarray, v: np.ndarray, slip: np.ndarray, t_from: float,
                   t_to: float, rest_velocity: float) -> float:
    """(V late − V early) / their mean [-], V the mean velocity over each half
    of [t_from, t_to]; 0 when both are below rest_velocity [d̄/t0]."""
    middle = 0.5 * (t_from + t_to)
    early = window_mean_velocity(t, v, slip, t_from, middle)
    late = window_mean_velocity(t, v, slip, middle, t_to)
    if max(abs(early), abs(late)) < rest_velocity:
        return 0.0
    return float((late - early) / (0.5 * abs(early + late) or max(abs(early), abs(late))))


def steady_shear(client: Any, settings: dict, log: Callable[[str], None]) -> dict:
    s = SteadyShearSettings(**settings)
    q = client.query()
    sigma_n = float(q.sigma_n)
    if s.p_inj_over_sigma_n is not None:
        client.set_load(p_inj=s.p_inj_over_sigma_n * sigma_n)
    rows, scalars, warnings = [], {}, []
    info = client.info()
    if info.wet:
        # What Info says of the fluid model for this layer, before the shear:
        # the x-axis on which the models' errors are read.
        scalars["diffusion_over_momentum"] = finite_or_none(info.diffusion_over_momentum)
    for f in s.tau_over_sigma_n:
        p_inj = float(client.query().p_inj)
        client.set_load(tau=f * (sigma_n - p_inj))
        series = []
        t_start = float(client.query().time)
        while True:
            client.run(duration=s.sample_every, timeout=None)
            q = client.query()
            series.append([q.time, q.slip, q.velocity, q.porosity, q.coordination, q.mu, q.dilation])
            if q.time - t_start + 1e-12 >= s.hold:
                break
        a = np.asarray(series)
        tail = a[:, 0] >= a[-1, 0] - s.window
        v = window_mean_velocity(a[:, 0], a[:, 2], a[:, 1], a[-1, 0] - s.window, a[-1, 0])
        # A window longer than the hold averages the whole hold.
        window = min(s.window, a[-1, 0] - t_start)
        drift = velocity_drift(a[:, 0], a[:, 2], a[:, 1], a[-1, 0] - window, a[-1, 0],
                               s.rest_velocity)
        steady = abs(drift) <= s.steadiness_tolerance
        row = {"tau_over_sigma_eff": f, "velocity_d_per_t0": v,
               "porosity": float(np.mean(a[tail, 3])), "coordination": float(np.mean(a[tail, 4])),
               "mu": float(np.mean(a[tail, 5])), "dilation_d": float(a[-1, 6]),
               "velocity_drift": drift, "steady": float(steady)}
        log(f"tau/sigma_n' = {f:g}: V = {v:.4g} d̄/t0, porosity {row['porosity']:.4f}")
        if not steady:
            warnings.append(
                f"tau/sigma_n' = {f:g} not steady: the mean V changed by {100 * drift:+.0f} % "
                f"between the halves of the {window:g} t0 window (allowed ±"
                f"{100 * s.steadiness_tolerance:g} %, steadiness_tolerance); hold it longer than "
                f"{s.hold:g} t0")
            log("warning: " + warnings[-1])
        rows.append(row)
        for key, value in row.items():
            if key != "tau_over_sigma_eff":
                scalars[f"{key}_at_{f:g}"] = finite_or_none(value)
    return {"steps": rows, "scalars": scalars, "warnings": warnings}


def _check(settings: dict, error: ErrorFactory) -> None:
    if not settings.get("tau_over_sigma_n"):
        raise error("protocol.settings.tau_over_sigma_n", settings.get("tau_over_sigma_n"),
                    "required: a non-empty list of tau/sigma_n' [-]")
    s = SteadyShearSettings(**settings)
    if not s.steadiness_tolerance > 0:
        raise error("protocol.settings.steadiness_tolerance", s.steadiness_tolerance, "> 0")


register(Protocol("steady_shear", SteadyShearSettings, steady_shear, check=_check))
