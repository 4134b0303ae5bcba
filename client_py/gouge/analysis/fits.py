"""Fits and summaries of a loop's records and series: steady state, mu_static
and mu_kinetic, the rate-strengthening fit, velocity transients and the
strengthening coefficient lambda from them. Pure functions on numpy arrays
(units: gouge.analysis).

Per-step records (as produced by ``gouge.protocols.hysteresis.hysteresis_loop``) may be
dicts or objects; the functions here read these fields by name:
``cycle`` (int, default 0), ``branch`` (1 static, 2 failure, 3 sliding on the
way down), ``load``, ``mu`` [-], ``velocity`` [d̄/t0], ``thickness`` [d̄],
``shear_rate`` [1/t0], ``porosity`` [-], ``coordination`` [-] and, optionally,
``series`` (a dict of equally long arrays sampled during the step's hold).
"""

from __future__ import annotations

import dataclasses
import math
from typing import Any, Iterable, Mapping, Sequence

import numpy as np

from gouge.records import BRANCH_FAILURE, BRANCH_SLIDING, JsonRecord, as_float_arrays, field

#: Grain density in nondimensional units [m̄/d̄³]: m̄ = rho_s·pi·d̄³/6.
RHO_S = 6.0 / math.pi


# ---------------------------------------------------------------- helpers

def _block_stderr(x: np.ndarray, n_blocks: int = 5) -> float:
    """Standard error of the mean of ``x`` from ``n_blocks`` block means.

    Block averaging is used because successive DEM samples are correlated;
    the naive std/sqrt(n) would understate the uncertainty.
    """
    n = x.size
    if n < 2:
        return float("nan")
    if n < 2 * n_blocks:
        return float(np.std(x, ddof=1) / math.sqrt(n))
    m = n // n_blocks
    means = x[: m * n_blocks].reshape(n_blocks, m).mean(axis=1)
    return float(np.std(means, ddof=1) / math.sqrt(n_blocks))


def _linear_slope(t: np.ndarray, y: np.ndarray) -> tuple[float, float]:
    """Least-squares slope of y(t) and its standard error [y-unit per t-unit]."""
    if t.size < 3 or np.ptp(t) == 0:
        return float("nan"), float("nan")
    tc = t - t.mean()
    sxx = float(np.sum(tc * tc))
    slope = float(np.sum(tc * (y - y.mean())) / sxx)
    resid = y - y.mean() - slope * tc
    s2 = float(np.sum(resid * resid) / (t.size - 2))
    return slope, math.sqrt(s2 / sxx)


# ---------------------------------------------------------------- steady state

@dataclasses.dataclass
class SteadyState(JsonRecord):
    """Result of :func:`steady_state`.

    value, stderr, mean_previous: [unit of the series, e.g. d̄/t0];
    slope, slope_err: [series unit / t0]; window: [t0].
    """
    steady: bool
    value: float
    stderr: float
    mean_previous: float
    slope: float
    slope_err: float
    window: float
    n: int


def steady_state(t: Sequence[float], v: Sequence[float], window: float | None = None,
                 rel_tol: float = 0.02, abs_tol: float = 0.0,
                 n_blocks: int = 5) -> SteadyState:
    """Decide whether a time series (e.g. top-wall velocity) has reached steady state.

    t [t0], v [any unit, typically d̄/t0]. The last ``window`` [t0] (default a
    quarter of the span) is compared with the window before it. The series is
    steady when the two window means differ by at most
    ``rel_tol·|mean| + abs_tol``, or when the drift is statistically
    invisible: the fitted slope of the last window is within 2 standard errors
    of 0 and the two means agree within 2 standard errors of their difference.
    ``abs_tol`` (same unit as v) keeps a series fluctuating around 0 from
    never being "relatively" steady.

    Returns the mean of the last window as the steady value with its
    block-averaged standard error.
    """
    t, v = as_float_arrays(t, v)
    if t.size == 0:
        raise ValueError("empty series")
    span = float(t[-1] - t[0])
    w = span / 4.0 if window is None else float(window)
    last = t >= t[-1] - w
    prev = (t >= t[-1] - 2.0 * w) & ~last
    value = float(np.mean(v[last]))
    stderr = _block_stderr(v[last], n_blocks)
    slope, slope_err = _linear_slope(t[last], v[last])
    if np.count_nonzero(prev) < 3 or np.count_nonzero(last) < 3 or span < 2.0 * w * 0.999:
        # Not enough history to compare two windows: cannot claim steady.
        return SteadyState(False, value, stderr, float("nan"), slope, slope_err, w,
                           int(np.count_nonzero(last)))
    mean_prev = float(np.mean(v[prev]))
    se_prev = _block_stderr(v[prev], n_blocks)
    drift = abs(value - mean_prev)
    within_tol = drift <= rel_tol * abs(value) + abs_tol
    se_diff = math.hypot(stderr, se_prev)
    flat = (math.isfinite(slope_err) and abs(slope) <= 2.0 * slope_err
            and drift <= 2.0 * se_diff)
    return SteadyState(bool(within_tol or flat), value, stderr, mean_prev, slope,
                       slope_err, w, int(np.count_nonzero(last)))


# ---------------------------------------------------------------- hysteresis

def _records_of_cycle(records: Iterable[Any], cycle: int | None) -> list[Any]:
    recs = list(records)
    if cycle is None:
        return recs
    return [r for r in recs if int(field(r, "cycle", 0) or 0) == cycle]


def cycles_of(records: Iterable[Any]) -> list[int]:
    """Distinct cycle numbers present in the records, in order."""
    seen: list[int] = []
    for r in records:
        c = int(field(r, "cycle", 0) or 0)
        if c not in seen:
            seen.append(c)
    return seen


def mu_static(records: Iterable[Any], cycle: int | None = None, key: str = "mu") -> float:
    """Static friction mu_s = tau/sigma_n' [-] at the first failing step (branch 2).

    NaN if the layer did not fail. With ``cycle`` None all records are one cycle.
    ``key``: the records' friction to take ("mu_interior": on the layer's
    mean pore pressure).
    """
    for r in _records_of_cycle(records, cycle):
        if int(field(r, "branch")) == BRANCH_FAILURE:
            return float(field(r, key, float("nan")))
    return float("nan")


def mu_kinetic(records: Iterable[Any], cycle: int | None = None, key: str = "mu") -> float:
    """Kinetic friction mu_k [-]: the lowest mu at which the layer still slid on
    the way down (branch 3), i.e. the last step before arrest. NaN if none."""
    mus = [float(field(r, key, float("nan"))) for r in _records_of_cycle(records, cycle)
           if int(field(r, "branch")) == BRANCH_SLIDING]
    return min(mus) if mus else float("nan")


@dataclasses.dataclass
class HysteresisAmplitude(JsonRecord):
    """Per-cycle mu_static, mu_kinetic and delta_mu = mu_s − mu_k [-], with means
    and sample standard deviations over the cycles that have both."""
    cycles: list[int]
    mu_static: list[float]
    mu_kinetic: list[float]
    delta_mu: list[float]
    mean_mu_static: float
    std_mu_static: float
    mean_mu_kinetic: float
    std_mu_kinetic: float
    mean_delta_mu: float
    std_delta_mu: float


def _mean_std(x: list[float]) -> tuple[float, float]:
    a = np.asarray([v for v in x if math.isfinite(v)], dtype=float)
    if a.size == 0:
        return float("nan"), float("nan")
    return float(a.mean()), float(a.std(ddof=1)) if a.size > 1 else 0.0


def hysteresis_amplitude(records: Sequence[Any]) -> HysteresisAmplitude:
    """mu_static, mu_kinetic and their difference for every cycle in ``records``."""
    cyc = cycles_of(records)
    ms = [mu_static(records, c) for c in cyc]
    mk = [mu_kinetic(records, c) for c in cyc]
    dm = [a - b for a, b in zip(ms, mk)]
    return HysteresisAmplitude(cyc, ms, mk, dm, *_mean_std(ms), *_mean_std(mk),
                               *_mean_std(dm))


# ---------------------------------------------------------------- rate strengthening

@dataclasses.dataclass
class RateStrengtheningFit(JsonRecord):
    """mu = mu_kinetic + lam·shear_rate. mu_kinetic [-], lam [t0], shear_rate [1/t0];
    errors are one standard error; covariance is 2×2 in (mu_kinetic, lam)."""
    mu_kinetic: float
    lam: float
    mu_kinetic_err: float
    lam_err: float
    covariance: list[list[float]]
    n: int
    rms: float

    def predict(self, shear_rate: Any) -> np.ndarray:
        """Friction [-] at shear rates [1/t0]."""
        return self.mu_kinetic + self.lam * np.asarray(shear_rate, dtype=float)


def fit_rate_strengthening(shear_rate: Sequence[float], mu: Sequence[float],
                           mu_err: Sequence[float] | None = None,
                           absolute_sigma: bool = False) -> RateStrengtheningFit:
    """Weighted linear least squares of mu [-] against shear rate [1/t0].

    Without ``absolute_sigma`` the covariance is scaled by the reduced chi²
    (the scatter of the data sets the error bars), which is the honest choice
    when the per-point errors are unknown or only relative.
    """
    x, y = as_float_arrays(shear_rate, mu)
    n = x.size
    if n < 2:
        raise ValueError("need at least two points for a linear fit")
    w = np.ones(n) if mu_err is None else 1.0 / np.asarray(mu_err, dtype=float) ** 2
    a = np.column_stack([np.ones(n), x])
    sw = np.sqrt(w)
    coef, *_ = np.linalg.lstsq(a * sw[:, None], y * sw, rcond=None)
    resid = y - a @ coef
    cov = np.linalg.inv(a.T @ (a * w[:, None]))
    if not absolute_sigma or mu_err is None:
        dof = n - 2
        cov = cov * (float(np.sum(w * resid ** 2)) / dof if dof > 0 else float("inf"))
    err = np.sqrt(np.diag(cov))
    return RateStrengtheningFit(float(coef[0]), float(coef[1]), float(err[0]),
                                float(err[1]), cov.tolist(), int(n),
                                float(np.sqrt(np.mean(resid ** 2))))


def shear_rate_of(record: Any) -> float:
    """Shear rate [1/t0] of a record: its ``shear_rate``, else velocity/thickness."""
    sr = field(record, "shear_rate")
    if sr is not None and math.isfinite(float(sr)):
        return float(sr)
    h = field(record, "thickness")
    if h is None or not float(h) > 0:
        raise ValueError("record has neither shear_rate nor a positive thickness")
    return float(field(record, "velocity")) / float(h)


def fit_branch3(records: Sequence[Any], cycle: int | None = None) -> RateStrengtheningFit:
    """Fit mu = mu_kinetic + lam·shear_rate to the branch-3 (sliding, way down) records."""
    recs = [r for r in _records_of_cycle(records, cycle)
            if int(field(r, "branch")) == BRANCH_SLIDING]
    return fit_rate_strengthening([shear_rate_of(r) for r in recs],
                                  [float(field(r, "mu")) for r in recs])


# ---------------------------------------------------------------- transients

@dataclasses.dataclass
class TransientFit(JsonRecord):
    """v(t) = v_ss + b1·exp(−(t − t_start)/zeta_v). v_ss, b1 [d̄/t0]; zeta_v, t_start
    [t0]; errors one standard error from the fit covariance; rms [d̄/t0]."""
    v_ss: float
    b1: float
    zeta_v: float
    v_ss_err: float
    b1_err: float
    zeta_v_err: float
    t_start: float
    rms: float

    def predict(self, t: Any) -> np.ndarray:
        """Model velocity [d̄/t0] at times t [t0]."""
        tau = np.asarray(t, dtype=float) - self.t_start
        return self.v_ss + self.b1 * np.exp(-tau / self.zeta_v)


def _exp_model(tau: np.ndarray, v_ss: float, b1: float, zeta: float) -> np.ndarray:
    return v_ss + b1 * np.exp(-tau / zeta)


def _zeta_guess(tau: np.ndarray, v: np.ndarray, v_ss: float, b1: float) -> float:
    """First time the excess |v − v_ss| falls below |b1|/e: the e-folding time."""
    span = float(tau[-1] - tau[0])
    if b1 == 0:
        return span / 3.0
    below = np.nonzero(np.abs(v - v_ss) <= abs(b1) / math.e)[0]
    guess = float(tau[below[0]]) if below.size else span / 3.0
    return min(max(guess, span / max(tau.size, 1)), span)


def fit_transient(t: Sequence[float], v: Sequence[float],
                  t_start: float | None = None) -> TransientFit:
    """Fit a velocity transient after a load step with curve_fit.

    t [t0], v [d̄/t0]; ``t_start`` [t0] is the time of the step (default t[0]);
    samples before it are ignored. The initial guess takes v_ss from the last
    10 % of the samples, b1 from the first sample and zeta_v from the 1/e
    crossing; zeta_v is bounded to (span/(100·n), 100·span) so the optimiser
    cannot wander to a flat line or an infinitely fast jump.
    """
    from scipy.optimize import curve_fit  # the [analysis] extra: only a fit needs it

    t, v = as_float_arrays(t, v)
    t0 = float(t[0]) if t_start is None else float(t_start)
    keep = t >= t0
    tau, v = t[keep] - t0, v[keep]
    if tau.size < 4:
        raise ValueError("need at least four samples after t_start")
    span = float(tau[-1] - tau[0])
    tail = max(tau.size // 10, 1)
    v_ss0 = float(np.mean(v[-tail:]))
    b10 = float(v[0] - v_ss0)
    z0 = _zeta_guess(tau, v, v_ss0, b10)
    lo, hi = span / (100.0 * tau.size), 100.0 * span
    z0 = min(max(z0, lo * 1.01), hi * 0.99)
    popt, pcov = curve_fit(_exp_model, tau, v, p0=[v_ss0, b10, z0],
                           bounds=([-np.inf, -np.inf, lo], [np.inf, np.inf, hi]),
                           maxfev=20000)
    err = np.sqrt(np.abs(np.diag(pcov)))
    rms = float(np.sqrt(np.mean((v - _exp_model(tau, *popt)) ** 2)))
    return TransientFit(float(popt[0]), float(popt[1]), float(popt[2]),
                        float(err[0]), float(err[1]), float(err[2]), t0, rms)


def solid_fraction(porosity2d: Any, model: str = "monolayer") -> Any:
    """Solid fraction nu [-] from the 2D porosity phi2 reported by the server.

    ``"monolayer"``: mass-consistent value for a monolayer of spheres of depth
    d̄, nu = 1 − phi with phi = (1 + 2·phi2)/3 (SPEC §4, equal grains), i.e.
    nu = 2·(1 − phi2)/3. ``"2d"``: nu = 1 − phi2, the literal reading of
    "nu = 1 − phi" with the 2D porosity.
    """
    p = np.asarray(porosity2d, dtype=float)
    if model == "monolayer":
        out = 2.0 * (1.0 - p) / 3.0
    elif model == "2d":
        out = 1.0 - p
    else:
        raise ValueError(f"unknown model {model!r}; allowed: 'monolayer', '2d'")
    return float(out) if out.ndim == 0 else out


def lambda_from_zeta(zeta_v: float, h: float, sigma_eff: float, nu: float,
                     rho_s: float = RHO_S, zeta_v_err: float = 0.0) -> tuple[float, float]:
    """Strengthening coefficient lambda [t0] from the transient time zeta_v [t0].

    zeta_v = 4·rho_s·nu·h²/(pi²·sigma_n'·lambda), h [d̄], sigma_eff = sigma_n'
    [E], nu [-], rho_s [m̄/d̄³] (6/pi). Returns (lambda, its error), the error
    propagated from ``zeta_v_err`` only (lambda ∝ 1/zeta_v).
    """
    lam = 4.0 * rho_s * nu * h * h / (math.pi ** 2 * sigma_eff * zeta_v)
    return lam, lam * abs(zeta_v_err / zeta_v)


def zeta_from_lambda(lam: float, h: float, sigma_eff: float, nu: float,
                     rho_s: float = RHO_S) -> float:
    """Transient time zeta_v [t0] predicted for lambda [t0] (inverse of lambda_from_zeta)."""
    return 4.0 * rho_s * nu * h * h / (math.pi ** 2 * sigma_eff * lam)


@dataclasses.dataclass
class LambdaComparison(JsonRecord):
    """lambda from a transient vs from the steady-state fit, both [t0]; ratio [-]."""
    lam_transient: float
    lam_transient_err: float
    lam_steady: float
    lam_steady_err: float
    ratio: float
    ratio_err: float
    within_factor_2: bool


def compare_lambda(lam_transient: float, lam_steady: float, lam_transient_err: float = 0.0,
                   lam_steady_err: float = 0.0) -> LambdaComparison:
    """Ratio lambda_transient/lambda_steady with propagated error. The reference
    study found agreement within a factor of 2, hence that flag."""
    ratio = lam_transient / lam_steady
    rerr = abs(ratio) * math.hypot(lam_transient_err / lam_transient,
                                   lam_steady_err / lam_steady)
    return LambdaComparison(lam_transient, lam_transient_err, lam_steady, lam_steady_err,
                            ratio, rerr, bool(0.5 <= ratio <= 2.0))


# ---------------------------------------------------------------- state along the loop

def _tail_mean(series: Mapping[str, Any] | None, key: str, tail: float) -> float | None:
    if not series or key not in series:
        return None
    x = np.asarray(series[key], dtype=float)
    if x.size == 0:
        return None
    n = max(int(round(x.size * tail)), 1)
    return float(np.mean(x[-n:]))


def loop_state(records: Sequence[Any], keys: Sequence[str] = ("porosity", "coordination"),
               tail: float = 0.25) -> dict[str, np.ndarray]:
    """Per-step arrays along the loop: cycle, branch, load, mu [-], velocity
    [d̄/t0] and each of ``keys`` (porosity [-], coordination Z [-], ...).

    Each state value is the mean over the last ``tail`` fraction of the step's
    time series (the relaxed or steady part of the hold) when the record has
    one, else the record's own value.
    """
    out: dict[str, list[float]] = {k: [] for k in ("cycle", "branch", "load", "mu",
                                                   "velocity", *keys)}
    for r in records:
        out["cycle"].append(int(field(r, "cycle", 0) or 0))
        out["branch"].append(int(field(r, "branch")))
        for k in ("load", "mu", "velocity"):
            val = field(r, k)
            out[k].append(float("nan") if val is None else float(val))
        series = field(r, "series")
        for k in keys:
            val = _tail_mean(series, k, tail)
            if val is None:
                raw = field(r, k)
                val = float("nan") if raw is None else float(raw)
            out[k].append(val)
    return {k: np.asarray(v, dtype=int if k in ("cycle", "branch") else float)
            for k, v in out.items()}
