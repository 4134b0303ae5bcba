"""The series solution of 1D diffusion through a layer sealed at the top, and
the numbers a step of P_inj is judged on against it (the pressure_step
protocol's analysis):

    P_top(t)/ΔP = 1 − Σ_n 4(−1)^n/((2n+1)π) · exp(−(2n+1)²·t/t_diff),

t_diff = 4h²/(π²D) the layer's diffusion time. Quasi-statically a layer
whose skeleton swells is 1D consolidation, the same series with the storage
βφ + 1/M (M the skeleton's constrained modulus): t_c = t_diff·(1 + 1/(M·β·φ))
(docs/accuracy.md). Pure functions on numpy arrays; time t0, pressure E,
length d̄.
"""
from __future__ import annotations

import math
from typing import Any, Dict, Sequence

import numpy as np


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


def layered_ramped_fraction(t: Sequence[float], row_z: Sequence[float], permeability: Sequence[float],
                            storage: Sequence[float], eta: float, height: float, ramp: float = 0.0,
                            cells: int = 240, steps: int = 4000) -> np.ndarray:
    """P_top/ΔP of 1D consolidation through a layered medium: c(z)·∂P/∂t =
    ∂/∂z(k(z)/η·∂P/∂z) on 0 < z < height, P(0) rising linearly by ΔP over
    ``ramp`` [t0], no flux at the top, P_top the top cell's. k [d̄²] and the
    storage c [1/E] (β·φ + 1/M) are given per row at heights row_z [d̄]
    above the reservoir face, each holding over the cells nearest it; η
    [E·t0]. Where the series solution takes one diffusivity for the layer,
    this takes the layer's own profile (walls, layering), so the two differ
    by what the layering does. Finite volumes, Crank–Nicolson over `steps`
    equal steps to the last time (the matrix is constant, so one inverse)."""
    t = np.asarray(t, dtype=float)
    t_end = float(t.max()) if t.size else 0.0
    if t_end <= 0:
        return np.zeros_like(t)
    dz = height / cells
    centres = (np.arange(cells) + 0.5) * dz
    nearest = np.abs(centres[:, None] - np.asarray(row_z, dtype=float)[None, :]).argmin(axis=1)
    k = np.asarray(permeability, dtype=float)[nearest]
    c = np.asarray(storage, dtype=float)[nearest] * dz
    # Face transmissibilities [d̄/(E·t0)]: harmonic between cells, half a cell
    # from the reservoir face; none through the top.
    inner = 2.0 / (dz / k[:-1] + dz / k[1:]) / eta
    bottom = k[0] / (0.5 * dz) / eta
    flow = np.diag(np.concatenate([[bottom], np.zeros(cells - 1)]))
    flow[np.arange(cells - 1), np.arange(cells - 1)] += inner
    flow[np.arange(1, cells), np.arange(1, cells)] += inner
    flow[np.arange(cells - 1), np.arange(1, cells)] -= inner
    flow[np.arange(1, cells), np.arange(cells - 1)] -= inner
    dt = t_end / steps
    implicit = np.linalg.inv(np.diag(c / dt) + 0.5 * flow)
    advance = implicit @ (np.diag(c / dt) - 0.5 * flow)
    inflow = implicit[:, 0] * bottom
    times = np.arange(steps + 1) * dt
    p_inj = np.clip(times / ramp, 0.0, 1.0) if ramp > 0 else np.where(times > 0, 1.0, 0.0)
    p = np.zeros(cells)
    top = np.zeros(steps + 1)
    for n in range(1, steps + 1):
        p = advance @ p + inflow * 0.5 * (p_inj[n - 1] + p_inj[n])
        top[n] = p[-1]
    return np.interp(t, times, top)
