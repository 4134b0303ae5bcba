"""The λ study's figures: the wet branch-3 λ over the dry one against the
diffusion time over the skeleton's momentum time, λ against the effective
normal stress beside the inertial-number slope, and the way down's friction
pooled over packings against the inertial number."""
from __future__ import annotations

import math
from pathlib import Path
from typing import List

import matplotlib

matplotlib.use("Agg")  # files only; never needs a display

import matplotlib.pyplot as plt  # noqa: E402


def figure(ratios: List[dict], path: Path) -> None:
    """λ_wet/λ_dry (on P_inj, and on the interior's pressure) per wet group
    against its t_diff/ζ_v, both with standard errors; log axes (the ratio
    spans decades as k_c falls). An empty frame says there was no pair."""
    fig, ax = plt.subplots(figsize=(6.4, 4.4), dpi=100)
    for key, marker, label in (("ratio", "o", "on P_inj"), ("ratio_interior", "s", "on the interior's pressure")):
        pts = [(r["wet"]["diffusion_over_momentum"], r[key]) for r in ratios]
        pts = [(x, y) for x, y in pts if math.isfinite(x["mean"]) and x["mean"] > 0 and math.isfinite(y["mean"])]
        if pts:
            ax.errorbar([x["mean"] for x, _ in pts], [y["mean"] for _, y in pts],
                        xerr=[x["se"] if math.isfinite(x["se"]) else 0 for x, _ in pts],
                        yerr=[y["se"] if math.isfinite(y["se"]) else 0 for _, y in pts],
                        fmt=marker, capsize=3, label=f"λ_wet/λ_dry, {label}")
    ax.axhline(1.0, color="0.5", lw=0.8)
    _save(fig, ax, path, "diffusion time / momentum time of the skeleton ζ_v [-]",
                  "branch-3 λ, wet over dry [-]", "mean ± standard error over packings, same sigma_n and hold")


def _save(fig, ax, path: Path, xlabel: str, ylabel: str, title: str, log_y: bool = True,
          legend_size: float = 7) -> None:
    """The figures' common frame (log x, and log y unless `log_y` is off),
    written to `path`."""
    ax.set_xscale("log")
    if log_y:
        ax.set_yscale("log")
    ax.set_xlabel(xlabel)
    ax.set_ylabel(ylabel)
    ax.set_title(title, fontsize=8)
    if ax.get_legend_handles_labels()[0]:
        ax.legend(fontsize=legend_size)
    fig.tight_layout()
    fig.savefig(path)
    plt.close(fig)


def sigma_figure(summary: List[dict], path: Path) -> None:
    """λ [t0] against σ' [E] on log axes for each series of groups that
    differ in sigma_n only (same wet/dry, k_c, damping and hold) with more
    than one load, each with the slope −1/2 of a μ(I) layer (one b at every
    σ') drawn through its middle point. An empty frame: no such series."""
    series: dict = {}
    for s in summary:
        key = (s["wet"], s["k_c_d2"], s["gamma_n"], s["down_hold_t0"])
        if s["lambda_t0"]["n"] and math.isfinite(s["lambda_t0"]["mean"]):
            series.setdefault(key, []).append(s)
    fig, ax = plt.subplots(figsize=(6.4, 4.4), dpi=100)
    for (wet, k_c, gamma_n, hold), groups in sorted(series.items(), key=lambda kv: str(kv[0])):
        if len({g["sigma_n_E"] for g in groups}) < 2:
            continue
        groups = sorted(groups, key=lambda g: g["sigma_eff_branch3_E"]["mean"])
        x = [g["sigma_eff_branch3_E"]["mean"] for g in groups]
        y = [g["lambda_t0"]["mean"] for g in groups]
        err = [g["lambda_t0"]["se"] if math.isfinite(g["lambda_t0"]["se"]) else 0 for g in groups]
        name = f"wet, k_c {k_c:.0e}" if wet else "dry"
        line = ax.errorbar(x, y, yerr=err, fmt="o-", capsize=3, label=f"{name}, γ_n {gamma_n:g}, hold {hold:g} t0")
        mid = len(x) // 2
        ref = [y[mid] * (xi / x[mid]) ** -0.5 for xi in x]
        ax.plot(x, ref, ":", color=line[0].get_color(), lw=1.0)
    _save(fig, ax, path, "σ' = sigma_n − P_inj on the way down [E]", "branch-3 λ [t0]",
                  "mean ± standard error over packings; dotted: λ ∝ σ'^(−1/2) (μ(I))")


def mu_of_i_figure(pooled: List[dict], path: Path) -> None:
    """mu against the inertial number I on the way down, each group's steps
    pooled over its packings and binned (mean ± standard error per bin):
    groups of a layer that follows a local μ(I) lie on one curve. Dry groups
    filled, wet ones open."""
    fig, ax = plt.subplots(figsize=(6.4, 4.4), dpi=100)
    for g in pooled:
        pts = g["binned"]
        if not pts:
            continue
        grp = g["group"]
        name = f"wet, k_c {grp['k_c_d2']:.0e}" if grp["wet"] else "dry"
        ax.errorbar([p["I"] for p in pts], [p["mu"] for p in pts],
                    yerr=[p["mu_se"] if math.isfinite(p["mu_se"]) else 0 for p in pts], fmt="o-", ms=4,
                    capsize=2, mfc="none" if grp["wet"] else None, lw=0.8,
                    label=f"{name}, σ_n {grp['sigma_n_E']:g}, γ_n {grp['gamma_n']:g}, hold {grp['down_hold_t0']:g}")
    _save(fig, ax, path, "inertial number I = γ̇·d̄·√(ρ_s/σ') [-]", "apparent friction mu on the way down [-]",
          "the way down's steps pooled over packings, binned in I (mean ± se)", log_y=False, legend_size=6)
