"""The delay study's figure: the wet failure delay against diffusion time over
momentum time, per packing and per k_c, with the dry acceleration time."""
from __future__ import annotations

import math
from pathlib import Path
from typing import List, Optional

import matplotlib
import numpy as np

matplotlib.use("Agg")  # files only; never needs a display

import matplotlib.pyplot as plt  # noqa: E402


def figure(summary: List[dict], rows: List[dict], dry: Optional[tuple[int, float, float]], path: Path) -> None:
    """Delay against t_diff/ζ_v: each case (small points), each k_c's mean
    with standard errors both ways, its mean t_diff beside it (the delay's
    scale once diffusion is the slower), and the dry acceleration time as a
    band. Both axes logarithmic: the delays span two decades."""
    fig, ax = plt.subplots(figsize=(6.4, 4.4), dpi=100)
    x = np.array([r["diffusion_over_momentum"] for r in rows])
    y = np.array([r["failure_delay_t0"] for r in rows])
    ok = np.isfinite(x) & np.isfinite(y)
    ax.plot(x[ok], y[ok], ".", color="0.6", ms=5, label="one packing")
    for s in summary:
        r, d = s["diffusion_over_momentum"], s["failure_delay_t0"]
        if not (math.isfinite(r["mean"]) and math.isfinite(d["mean"])):
            continue
        ax.errorbar(r["mean"], d["mean"], xerr=r["se"] if math.isfinite(r["se"]) else None,
                    yerr=d["se"] if math.isfinite(d["se"]) else None, fmt="o", capsize=3,
                    label=f"k_c = {s['k_c_d2']:.0e} d̄² (n = {d['n']})")
    t = [(s["diffusion_over_momentum"]["mean"], s["diffusion_time_t0"]["mean"]) for s in summary
         if math.isfinite(s["diffusion_over_momentum"]["mean"]) and math.isfinite(s["diffusion_time_t0"]["mean"])]
    if t:
        ax.plot(*zip(*sorted(t)), "k--", lw=0.8, marker="x", ms=5, label="t_diff (mean)")
    if dry is not None and dry[0] > 0:
        n, m, se = dry
        ax.axhspan(m - se, m + se, color="tab:red", alpha=0.2, lw=0)
        ax.axhline(m, color="tab:red", lw=1, label=f"dry acceleration time (n = {n})")
    ax.set_xscale("log")
    ax.set_yscale("log")
    ax.set_xlabel("diffusion time / momentum time of the skeleton ζ_v (dry λ) [-]" if any(math.isfinite(r["zeta_v_dry_lambda_t0"])
                                                                   for r in rows)
                  else "diffusion time / momentum time ζ_v (transient fits) [-]")
    ax.set_ylabel("failure delay after the critical step [t0]")
    ax.set_title("mean ± standard error over packings", fontsize=8)
    ax.legend(fontsize=7)
    fig.tight_layout()
    fig.savefig(path)
    plt.close(fig)
