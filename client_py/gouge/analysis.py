"""Analysis of Gouge experiments: pure functions on numpy arrays.

Units are Gouge's nondimensional ones (SPEC §1): length d̄ (mean grain
diameter), mass m̄ = rho_s·pi·d̄³/6, stress E (grain Young's modulus), time
t0 = sqrt(m̄/(E·d̄)). Hence velocity is in d̄/t0, shear rate in 1/t0, the
strengthening coefficient lambda in t0, and the grain density is
rho_s = 6/pi m̄/d̄³.

Per-step records (as produced by ``gouge.protocols.hysteresis_loop``) may be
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
from scipy.optimize import curve_fit

#: Grain density in nondimensional units [m̄/d̄³]: m̄ = rho_s·pi·d̄³/6.
RHO_S = 6.0 / math.pi

BRANCH_STATIC = 1
BRANCH_FAILURE = 2
BRANCH_SLIDING = 3


# ---------------------------------------------------------------- helpers

def finite_or_none(x) -> float | None:
    """x as a float, or None when it is not a finite number (JSON null)."""
    try:
        x = float(x)
    except (TypeError, ValueError):
        return None
    return x if math.isfinite(x) else None


def field(record: Any, name: str, default: Any = None) -> Any:
    """Read ``name`` from a dict-like or attribute-style record."""
    if isinstance(record, Mapping):
        return record.get(name, default)
    return getattr(record, name, default)


def _jsonable(value: Any) -> Any:
    """Convert numpy scalars/arrays (and nested containers) to JSON types."""
    if isinstance(value, np.ndarray):
        return value.tolist()
    if isinstance(value, np.generic):
        return value.item()
    if isinstance(value, float) and not math.isfinite(value):
        return None  # JSON has no NaN/inf
    if isinstance(value, Mapping):
        return {str(k): _jsonable(v) for k, v in value.items()}
    if isinstance(value, (list, tuple)):
        return [_jsonable(v) for v in value]
    if dataclasses.is_dataclass(value) and not isinstance(value, type):
        return {f.name: _jsonable(getattr(value, f.name))
                for f in dataclasses.fields(value)}
    return value


class _ToDict:
    """Mixin: ``to_dict()`` returns a JSON-serialisable dict."""

    def to_dict(self) -> dict:
        return _jsonable(self)


def _as_arrays(*arrays: Any) -> list[np.ndarray]:
    out = [np.asarray(a, dtype=float) for a in arrays]
    n = out[0].shape
    for a in out[1:]:
        if a.shape != n:
            raise ValueError(f"arrays differ in shape: {n} vs {a.shape}")
    return out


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
class SteadyState(_ToDict):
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
    t, v = _as_arrays(t, v)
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


def mu_static(records: Iterable[Any], cycle: int | None = None) -> float:
    """Static friction mu_s = tau/sigma_n' [-] at the first failing step (branch 2).

    NaN if the layer did not fail. With ``cycle`` None all records are one cycle.
    """
    for r in _records_of_cycle(records, cycle):
        if int(field(r, "branch")) == BRANCH_FAILURE:
            return float(field(r, "mu"))
    return float("nan")


def mu_kinetic(records: Iterable[Any], cycle: int | None = None) -> float:
    """Kinetic friction mu_k [-]: the lowest mu at which the layer still slid on
    the way down (branch 3), i.e. the last step before arrest. NaN if none."""
    mus = [float(field(r, "mu")) for r in _records_of_cycle(records, cycle)
           if int(field(r, "branch")) == BRANCH_SLIDING]
    return min(mus) if mus else float("nan")


@dataclasses.dataclass
class HysteresisAmplitude(_ToDict):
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
class RateStrengtheningFit(_ToDict):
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
    x, y = _as_arrays(shear_rate, mu)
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
class TransientFit(_ToDict):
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
    t, v = _as_arrays(t, v)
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
class LambdaComparison(_ToDict):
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


# ---------------------------------------------------------------- slip events

def _excursions(v: np.ndarray, threshold: float, end_threshold: float,
                start: int = 0) -> list[tuple[int, int | None]]:
    """(onset, end) index pairs of excursions of v above ``threshold`` that end at
    the first sample below ``end_threshold``; end is None if still above at the end."""
    out: list[tuple[int, int | None]] = []
    i, n = start, v.size
    while i < n:
        if v[i] > threshold:
            k = i + 1
            while k < n and not v[k] < end_threshold:
                k += 1
            out.append((i, k if k < n else None))
            i = k + 1
        else:
            i += 1
    return out


@dataclasses.dataclass
class SlipEvent(_ToDict):
    """One arrested slip event. onset, duration [t0]; slip [d̄] (∫v dt);
    peak_velocity [d̄/t0]; dilation [d̄] (change across the event);
    pressure_drop [E] (pre-event value minus the minimum during the event)."""
    onset_index: int
    end_index: int
    onset: float
    duration: float
    slip: float
    peak_velocity: float
    dilation: float = float("nan")
    pressure_drop: float = float("nan")


@dataclasses.dataclass
class EventCatalogue(_ToDict):
    """Slip events of a series; ``failure`` marks sustained sliding to the end of
    the series from ``failure_onset`` [t0] (index ``failure_index``)."""
    events: list[SlipEvent]
    failure: bool
    failure_index: int | None
    failure_onset: float | None
    threshold: float
    end_threshold: float

    @property
    def onsets(self) -> np.ndarray:
        """Event onset times [t0]."""
        return np.array([e.onset for e in self.events])

    @property
    def total_slip(self) -> float:
        """Sum of event slips [d̄]."""
        return float(sum(e.slip for e in self.events))


def _event(t: np.ndarray, v: np.ndarray, i: int, k: int, dilation: np.ndarray | None,
           pressure: np.ndarray | None) -> SlipEvent:
    # Integrate from the last sub-threshold sample before onset to the first
    # sample after the end, so that the ramps in and out are counted.
    a = max(i - 1, 0)
    slip = float(np.trapz(v[a:k + 1], t[a:k + 1]))
    dil = float(dilation[k] - dilation[a]) if dilation is not None else float("nan")
    dp = (float(pressure[a] - np.min(pressure[i:k + 1])) if pressure is not None
          else float("nan"))
    return SlipEvent(int(i), int(k), float(t[i]), float(t[k] - t[i]), slip,
                     float(np.max(v[i:k])), dil, dp)


def slip_events(t: Sequence[float], v: Sequence[float], threshold: float,
                end_threshold: float | None = None, min_duration: float = 0.0,
                dilation: Sequence[float] | None = None,
                pressure: Sequence[float] | None = None) -> EventCatalogue:
    """Catalogue of slip events in a top-wall velocity series.

    t [t0], v [d̄/t0]; optional dilation [d̄] and pore pressure [E] (e.g. at the
    top wall) sampled at the same times. An event starts at the first sample
    with v > ``threshold`` [d̄/t0] and ends at the first later sample with
    v < ``end_threshold`` (default ``threshold``; a lower value adds
    hysteresis against noise). Events shorter than ``min_duration`` [t0] are
    dropped as noise. An excursion still above at the end of the series is
    sustained sliding: it is reported as failure, not as an event.
    """
    t, v = _as_arrays(t, v)
    end_thr = threshold if end_threshold is None else float(end_threshold)
    dil = None if dilation is None else _as_arrays(t, dilation)[1]
    prs = None if pressure is None else _as_arrays(t, pressure)[1]
    events: list[SlipEvent] = []
    failure_index = None
    for i, k in _excursions(v, threshold, end_thr):
        if k is None:
            failure_index = i
            break
        if t[k] - t[i] >= min_duration:
            events.append(_event(t, v, i, k, dil, prs))
    return EventCatalogue(events, failure_index is not None, failure_index,
                          None if failure_index is None else float(t[failure_index]),
                          float(threshold), end_thr)


@dataclasses.dataclass
class FailureDelay(_ToDict):
    """Delay [t0] from a load step at ``t_step`` [t0] to the onset [t0] of
    sustained sliding, the arrested events in between and the dilation [d̄]
    accumulated before the onset. ``failed`` False: no sustained sliding."""
    failed: bool
    delay: float
    t_step: float
    onset: float
    onset_index: int | None
    events: list[SlipEvent]
    dilation_before: float


def failure_delay(t: Sequence[float], v: Sequence[float], t_step: float,
                  failure_velocity: float, sustain: float,
                  event_velocity: float | None = None,
                  dilation: Sequence[float] | None = None,
                  pressure: Sequence[float] | None = None) -> FailureDelay:
    """Failure delay of a (wet) layer after the load step at ``t_step`` [t0].

    Sustained sliding starts at the first excursion of v [d̄/t0] above
    ``failure_velocity`` that lasts at least ``sustain`` [t0] or runs to the
    end of the series. The arrested excursions before it above
    ``event_velocity`` (default ``failure_velocity``) are the precursory slip
    events. NaN delay when the layer did not fail.
    """
    t, v = _as_arrays(t, v)
    dil = None if dilation is None else _as_arrays(t, dilation)[1]
    prs = None if pressure is None else _as_arrays(t, pressure)[1]
    i0 = int(np.searchsorted(t, t_step, side="left"))
    onset_index = None
    for i, k in _excursions(v, failure_velocity, failure_velocity, start=i0):
        if k is None or t[k] - t[i] >= sustain:
            onset_index = i
            break
    stop = v.size if onset_index is None else onset_index
    ev_thr = failure_velocity if event_velocity is None else float(event_velocity)
    events = [_event(t, v, i, k, dil, prs)
              for i, k in _excursions(v[:stop], ev_thr, ev_thr, start=i0) if k is not None]
    if onset_index is None:
        d_before = float(dil[-1] - dil[i0]) if dil is not None and i0 < v.size else float("nan")
        return FailureDelay(False, float("nan"), float(t_step), float("nan"), None, events,
                            d_before)
    d_before = float(dil[onset_index] - dil[i0]) if dil is not None else float("nan")
    return FailureDelay(True, float(t[onset_index] - t_step), float(t_step),
                        float(t[onset_index]), int(onset_index), events, d_before)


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
