"""The way down's steps pooled over packings: one λ and one μ(I) per group.

A packing's own branch-3 fit (mu = mu_k + λ·γ̇ over its way down) is a
secant over the rates that packing happened to reach: one that failed at a
low mu_static starts its way down low and fits λ over a few slow steps,
with a large error that the ensemble's mean does not see. Here every
packing's steps of a group enter one fit with a common slope and an
intercept of each packing's own (its mu_k: packings differ in it), so each
step counts once, a packing weighs by the spread of rates it covered, and
the packings' offsets do not tilt the slope. The error comes from a
jackknife over packings (leave one out), not from the fit's residuals (a
packing's steps are not independent of each other).

Per group: the pooled λ [t0] (mu against γ̇), the pooled b (mu against the
inertial number I = γ̇·d̄·√(ρ_s/σ'), each step at its own σ'), both with
jackknife standard errors, and mu binned in I for the figure, where a layer
that follows a local μ(I) lies on one curve at every load.

Units nondimensional: t0, d̄, E.
"""
from __future__ import annotations

import math
from typing import Dict, List, Sequence, Tuple

import numpy as np

from gouge.analysis.loop import first_way_down
from gouge.analysis.stats import number

#: (γ̇ [1/t0], σ' [E], mu [-]) of one step of the way down.
Point = Tuple[float, float, float]


def way_down_points(results: dict) -> List[Point]:
    """The first way down's steps of a loop case with a finite rate, σ' and mu."""
    out = []
    for s in first_way_down(results.get("steps", [])):
        rate = number(s.get("shear_rate_per_t0"), booleans=False)
        sigma = number(s.get("sigma_n_E"), booleans=False) - number(s.get("p_inj_E") or 0.0, booleans=False)
        mu = number(s.get("mu"), booleans=False)
        if all(math.isfinite(v) for v in (rate, sigma, mu)) and sigma > 0:
            out.append((rate, sigma, mu))
    return out


def inertial_number(rate: float, sigma_eff: float, density: float) -> float:
    return rate * math.sqrt(density / sigma_eff)


def _slope(packings: Sequence[List[Point]], density: float, against_i: bool) -> float:
    """The common slope of mu against γ̇ (or I) with an intercept per packing:
    the steps' deviations from their packing's means, fitted through zero."""
    num = den = 0.0
    for pts in packings:
        if len(pts) < 2:
            continue
        x = np.array([inertial_number(r, s, density) if against_i else r for r, s, _ in pts])
        y = np.array([m for _, _, m in pts])
        dx, dy = x - x.mean(), y - y.mean()
        num += float(dx @ dy)
        den += float(dx @ dx)
    return num / den if den > 0 else math.nan


def _jackknife(packings: Sequence[List[Point]], density: float, against_i: bool) -> Tuple[float, float]:
    """The pooled slope and its jackknife standard error over packings."""
    whole = _slope(packings, density, against_i)
    n = len(packings)
    if n < 2 or not math.isfinite(whole):
        return whole, math.nan
    leave_one = [_slope([pts for j, pts in enumerate(packings) if j != i], density, against_i)
                 for i in range(n)]
    leave_one = [v for v in leave_one if math.isfinite(v)]
    if len(leave_one) < 2:
        return whole, math.nan
    mean = sum(leave_one) / len(leave_one)
    k = len(leave_one)
    return whole, math.sqrt((k - 1) / k * sum((v - mean) ** 2 for v in leave_one))


def pooled_fit(packings: Sequence[List[Point]], density: float) -> Dict[str, float]:
    """λ and b of one group's pooled steps (a list of points per packing)."""
    packings = [pts for pts in packings if pts]
    pooled = [p for pts in packings for p in pts]
    lam, lam_se = _jackknife(packings, density, against_i=False)
    b, b_se = _jackknife(packings, density, against_i=True)
    rates = [r for r, _, _ in pooled]
    return {"packings": len(packings), "steps": len(pooled), "lambda_t0": lam, "lambda_se_t0": lam_se,
            "b": b, "b_se": b_se, "rate_min_per_t0": min(rates, default=math.nan),
            "rate_max_per_t0": max(rates, default=math.nan)}


def binned_mu(points: Sequence[Point], density: float, edges: Sequence[float]) -> List[Dict[str, float]]:
    """mu binned in I: per bin with steps, the mean I, mean mu, its standard
    error (NaN for one step) and the number of steps."""
    i = np.array([inertial_number(r, s, density) for r, s, _ in points])
    mu = np.array([m for _, _, m in points])
    out = []
    for lo, hi in zip(edges[:-1], edges[1:]):
        sel = (i >= lo) & (i < hi)
        n = int(sel.sum())
        if n:
            se = float(mu[sel].std(ddof=1) / math.sqrt(n)) if n > 1 else math.nan
            out.append({"I": float(i[sel].mean()), "mu": float(mu[sel].mean()), "mu_se": se, "n": n})
    return out
