"""A step of P_inj on a wet layer brought to rest, against the series
solution of 1D diffusion through a layer sealed at the top:

    P_top(t)/ΔP = 1 − Σ_n 4(−1)^n/((2n+1)π) · exp(−(2n+1)²·t/t_diff),

t_diff = 4h²/(π²D) the layer's diffusion time (the observable
``diffusion_time``, rigid-skeleton D). The measured curve differs from it
where the grains move: the rising pressure lowers the effective stress, the
skeleton swells and draws fluid, which slows the rise. Quasi-statically that
is 1D consolidation, the same series with the storage βφ + 1/M (M the
skeleton's constrained modulus): t_c = t_diff·(1 + 1/(M·β·φ)). M is measured
from the step itself, ΔP·h/Δh with Δh the layer's swelling at the end of the
watch, so the rigid series and the consolidation series bound the curve
(docs/accuracy.md). What the protocol reports is the curve itself and the
numbers a knob's error is measured on: the half-rise time, the late-time
constant of the approach and the overshoot, each beside its series value,
and the consolidation figures. Units: time t0, pressure E, length d̄.
"""
from __future__ import annotations

import dataclasses
import json
import math
from typing import Any, Callable, Dict, Optional, Sequence

import numpy as np

from . import experiments
from .analysis import finite_or_none


@dataclasses.dataclass
class PressureStepSettings:
    """The layer is first brought to rest, at setup B's preload (tau = P_inj
    = 0.2·sigma_n) or, with tau_over_sigma_n set, at that shear stress and
    the scene's P_inj, until the top pressure stays within
    settle_pressure_over_sigma_n·sigma_n of P_inj (at most settle_max [t0]);
    then P_inj rises by step_over_sigma_n·sigma_n over ``ramp`` [t0] (0: one
    step), and the top pressure is sampled samples_per_diffusion_time times
    per t_diff until diffusion_times t_diff after the end of the ramp."""
    step_over_sigma_n: float = 0.05
    ramp: float = 0.0
    diffusion_times: float = 4.0
    samples_per_diffusion_time: int = 40
    settle_max: float = 20000.0
    settle_pressure_over_sigma_n: float = 0.02
    tau_over_sigma_n: Optional[float] = None


def _series_terms(terms: int) -> tuple[np.ndarray, np.ndarray]:
    """The series' odd wave numbers m = 2n + 1 and amplitudes
    a_n = 4(−1)^n/(mπ), as columns for broadcasting against times."""
    n = np.arange(terms)[:, None]
    m = 2 * n + 1
    return m, np.where(n % 2, -4.0, 4.0) / (m * math.pi)


def series_fraction(t: np.ndarray, t_diff: float, terms: int = 200) -> np.ndarray:
    """P_top/ΔP of the series solution at times t [t0] after the step."""
    t = np.asarray(t, dtype=float)
    m, a = _series_terms(terms)
    decay = np.exp(-(m ** 2) * np.clip(t, 0.0, None)[None, :] / t_diff)
    return 1.0 - np.sum(a * decay, axis=0)


def ramped_series_fraction(t: np.ndarray, t_diff: float, ramp: float, terms: int = 200) -> np.ndarray:
    """P_top/ΔP when P_inj rises linearly by ΔP over ``ramp`` [t0] from t = 0
    (Duhamel's superposition of the step response f): (F(t) − F(t − ramp))
    / ramp with F(t) = ∫_0^t f = t − Σ a_n·(t_diff/m²)·(1 − exp(−m²·t/t_diff))
    and F = 0 before 0; the step's series when ramp is 0."""
    if ramp <= 0:
        return series_fraction(t, t_diff, terms)
    m, a = _series_terms(terms)

    def integral(u: np.ndarray) -> np.ndarray:
        u = np.clip(np.asarray(u, dtype=float), 0.0, None)
        return u - np.sum(a * t_diff / m ** 2 * (1.0 - np.exp(-(m ** 2) * u[None, :] / t_diff)), axis=0)

    t = np.asarray(t, dtype=float)
    return (integral(t) - integral(t - ramp)) / ramp


def series_half_rise(t_diff: float, ramp: float = 0.0) -> float:
    """When the (ramped) series solution reaches half the step [t0] (bisection)."""
    lo, hi = 0.0, 4.0 * t_diff + ramp
    for _ in range(60):
        mid = 0.5 * (lo + hi)
        lo, hi = (mid, hi) if ramped_series_fraction(np.array([mid]), t_diff, ramp)[0] < 0.5 else (lo, mid)
    return 0.5 * (lo + hi)


def _half_rise(t: np.ndarray, f: np.ndarray) -> float:
    above = np.nonzero(f >= 0.5)[0]
    if above.size == 0:
        return math.nan
    k = above[0]
    if k == 0:
        return float(t[0])
    return float(t[k - 1] + (0.5 - f[k - 1]) * (t[k] - t[k - 1]) / (f[k] - f[k - 1]))


def _late_time_constant(t: np.ndarray, f: np.ndarray) -> float:
    """The time constant of 1 − f over the samples where one mode is left
    (0.6 < f < 0.97, monotone part): −1/slope of log(1 − f) against t."""
    sel = (f > 0.6) & (f < 0.97)
    if np.count_nonzero(sel) < 3:
        return math.nan
    slope = np.polyfit(t[sel], np.log(1.0 - f[sel]), 1)[0]
    return -1.0 / slope if slope < 0 else math.nan


def analyse(t: Sequence[float], top_excess: Sequence[float], step: float, t_diff: float,
            ramp: float = 0.0) -> Dict[str, Any]:
    """The step's numbers from the top-pressure rise above its value before
    the step [E] at times t after its start [t0], against the series of a
    step reached over ``ramp`` [t0]."""
    t, f = np.asarray(t, float), np.asarray(top_excess, float) / step
    series = ramped_series_fraction(t, t_diff, ramp)
    half, half_series = _half_rise(t, f), series_half_rise(t_diff, ramp)
    tau_fit = _late_time_constant(t, f)
    return {"diffusion_time_t0": t_diff, "half_rise_t0": half, "series_half_rise_t0": half_series,
            "half_rise_error": half / half_series - 1.0, "time_constant_t0": tau_fit,
            "time_constant_error": tau_fit / t_diff - 1.0, "overshoot": float(np.max(f)) - 1.0,
            "max_deviation": float(np.max(np.abs(f - series)))}


def consolidation(step: float, height: float, swelling: float, beta: float, porosity: float,
                  t_diff: float, ramp: float = 0.0) -> Dict[str, float]:
    """Constrained modulus M = ΔP·h/Δh [E] of a layer that swelled by Δh
    [d̄] when its pore pressure rose by ΔP [E] everywhere, and the
    consolidation diffusion time t_diff·(1 + 1/(M·β·φ)) [t0] (β [1/E], φ the
    3D porosity) with its (ramped) series half-rise time."""
    if not (swelling > 0 and beta > 0 and porosity > 0 and t_diff > 0):
        return {"constrained_modulus_E": math.nan, "consolidation_diffusion_time_t0": math.nan,
                "consolidation_half_rise_t0": math.nan}
    modulus = step * height / swelling
    t_c = t_diff * (1.0 + 1.0 / (modulus * beta * porosity))
    return {"constrained_modulus_E": modulus, "consolidation_diffusion_time_t0": t_c,
            "consolidation_half_rise_t0": series_half_rise(t_c, ramp)}


def consolidation_deviation(t: Sequence[float], top_excess: Sequence[float], step: float, t_c: float,
                            ramp: float = 0.0) -> float:
    """The largest |P_top/ΔP − consolidation series| over the watch, in
    fractions of the step (nan without a consolidation time)."""
    if not (t_c > 0 and len(t)):
        return math.nan
    f = np.asarray(top_excess, float) / step
    return float(np.max(np.abs(f - ramped_series_fraction(np.asarray(t, float), t_c, ramp))))


def pressure_step(client: Any, settings: PressureStepSettings,
                  log: Callable[[str], None] = lambda s: None) -> dict:
    """Settles the layer, steps P_inj and watches the top pressure rise."""
    s = settings
    preload = "B"
    if s.tau_over_sigma_n is not None:
        # At a shear stress of the caller's choosing (0: a layer at rest, the
        # consolidation test), reached over the loops' preload ramp.
        client.set_load(tau=s.tau_over_sigma_n * float(client.query().sigma_n),
                        ramp=experiments.DEMO_SETTINGS.preload_ramp)
        preload = "A"
    settle = experiments.settle(client, dataclasses.replace(
        experiments.DEMO_SETTINGS, setup=preload, settle_max=s.settle_max,
        settle_pressure_over_sigma_n=s.settle_pressure_over_sigma_n))
    q = client.query()
    t_diff = float(q.diffusion_time)
    step = s.step_over_sigma_n * float(q.sigma_n)
    t_step, p_before = float(q.time), float(q.top_pressure)
    client.set_load(p_inj=float(q.p_inj) + step, ramp=s.ramp or None)
    if not t_diff > 0:
        # The drained model: P is P_inj at every step, nothing diffuses. Its
        # rise is instant, which is its error on this member.
        client.run(duration=max(s.ramp, 1.0), timeout=None)
        q = client.query()
        numbers = {"diffusion_time_t0": 0.0, "half_rise_t0": 0.0, "series_half_rise_t0": math.nan,
                   "half_rise_error": math.nan, "time_constant_t0": 0.0, "time_constant_error": math.nan,
                   "overshoot": (float(q.top_pressure) - p_before) / step - 1.0, "max_deviation": math.nan,
                   **consolidation(step, 0.0, 0.0, 0.0, 0.0, 0.0), "consolidation_half_rise_error": math.nan,
                   "consolidation_max_deviation": math.nan}
        log(f"P_inj step of {step:.3g} E on a drained layer: the top pressure follows at once")
        return _result(numbers, settle, [], [], step, t_diff)
    every = t_diff / s.samples_per_diffusion_time
    h_before, phi2 = float(q.thickness), float(q.porosity)
    t, rise, swell = [], [], []
    while not t or t[-1] < s.diffusion_times * t_diff + s.ramp:
        client.run(duration=every, timeout=None)
        q = client.query()
        t.append(float(q.time) - t_step)
        rise.append(float(q.top_pressure) - p_before)
        swell.append(float(q.thickness) - h_before)
    numbers = analyse(t, rise, step, t_diff, s.ramp)
    # The swelling at the end of the watch: the mean of its last tenth.
    tail = max(1, len(swell) // 10)
    beta = json.loads(client.info().scene_json)["fluid"]["beta"]
    numbers.update(consolidation(step, h_before, float(np.mean(swell[-tail:])), beta,
                                 (1 + 2 * phi2) / 3, t_diff, s.ramp))
    numbers["consolidation_half_rise_error"] = numbers["half_rise_t0"] / numbers["consolidation_half_rise_t0"] - 1.0
    numbers["consolidation_max_deviation"] = consolidation_deviation(
        t, rise, step, numbers["consolidation_diffusion_time_t0"], s.ramp)
    log(f"P_inj step of {step:.3g} E: half rise {numbers['half_rise_t0']:.4g} t0 "
        f"(series {numbers['series_half_rise_t0']:.4g}), time constant {numbers['time_constant_t0']:.4g} t0 "
        f"(t_diff {t_diff:.4g}), overshoot {numbers['overshoot']:+.3f}; M = "
        f"{numbers['constrained_modulus_E']:.3g} E, consolidation half rise "
        f"{numbers['consolidation_half_rise_t0']:.4g} t0")
    result = _result(numbers, settle, t, rise, step, t_diff, s.ramp)
    result["series"]["thickness_change_d"] = swell
    if math.isfinite(numbers["consolidation_diffusion_time_t0"]):
        result["series"]["consolidation_fraction"] = ramped_series_fraction(
            np.asarray(t), numbers["consolidation_diffusion_time_t0"], s.ramp).tolist()
    return result


def _result(numbers: dict, settle: dict, t: list, rise: list, step: float, t_diff: float,
            ramp: float = 0.0) -> dict:
    scalars = {k: finite_or_none(v) for k, v in numbers.items()}
    scalars["settled"] = bool(settle["settled"])
    scalars["settle_top_pressure_excess_E"] = finite_or_none(settle["top_pressure_excess_E"])
    series = ramped_series_fraction(np.asarray(t), t_diff, ramp).tolist() if t_diff > 0 else []
    return {"scalars": scalars, "step_E": step,
            "series": {"time_after_step_t0": t, "top_pressure_rise_E": rise, "series_fraction": series}}
