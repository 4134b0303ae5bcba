"""The shut-in study's figure: the slip after the trigger against the red
velocity, per controller and reaction time, one panel per k_c."""
from __future__ import annotations

import math
from pathlib import Path
from typing import List

import matplotlib

matplotlib.use("Agg")  # files only; never needs a display

import matplotlib.pyplot as plt  # noqa: E402


def figure(summary: List[dict], path: Path) -> None:
    """Slip after the trigger against the red velocity, per controller and
    reaction time; one panel per k_c. "none" is drawn as a band."""
    perms = sorted({s["k_c_d2"] for s in summary}, reverse=True)
    fig, axes = plt.subplots(1, len(perms), figsize=(5.2 * len(perms), 4.2), dpi=100, squeeze=False)
    for ax, k_c in zip(axes[0], perms):
        here = [s for s in summary if s["k_c_d2"] == k_c]
        for s in here:
            if s["controller"] == "none" and s["slip_after_trigger_d"]["n"]:
                m, se = s["slip_after_trigger_d"]["mean"], s["slip_after_trigger_d"]["se"]
                ax.axhspan(m - (se if math.isfinite(se) else 0), m + (se if math.isfinite(se) else 0),
                           color="0.8", lw=0)
                ax.axhline(m, color="0.4", lw=1, label=f"no action (n = {s['slip_after_trigger_d']['n']})")
        lines = sorted({(s["controller"], s["reaction_time"]) for s in here if s["controller"] != "none"})
        for controller, reaction in lines:
            pts = sorted((s for s in here if (s["controller"], s["reaction_time"]) == (controller, reaction)
                          and s["slip_after_trigger_d"]["n"]), key=lambda s: s["red_velocity"])
            if not pts:
                continue
            ax.errorbar([s["red_velocity"] for s in pts], [s["slip_after_trigger_d"]["mean"] for s in pts],
                        yerr=[s["slip_after_trigger_d"]["se"] if math.isfinite(s["slip_after_trigger_d"]["se"])
                              else 0 for s in pts],
                        fmt="o-", capsize=3, label=f"{controller}, reaction {reaction:g} t0")
        ax.set_xscale("log")
        ax.set_yscale("log")
        ax.set_xlabel("red velocity (shut-in threshold) [d̄/t0]")
        ax.set_ylabel("slip after the trigger [d̄]")
        ax.set_title(f"k_c = {k_c:.0e} d̄²; mean ± se over packings", fontsize=8)
        ax.legend(fontsize=7)
    fig.tight_layout()
    fig.savefig(path)
    plt.close(fig)
