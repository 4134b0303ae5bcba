"""The model study's figure: each fluid model's paired difference from the
coupled one against t_diff/ζ_v."""
from __future__ import annotations

import math
from pathlib import Path
from typing import Mapping, Sequence

import matplotlib
import numpy as np

matplotlib.use("Agg")  # files only; never needs a display

import matplotlib.pyplot as plt  # noqa: E402


def figure(summary: Sequence[dict], path: Path, quantities: Mapping[str, str], reference: str) -> None:
    """Per quantity: each model's paired difference from the coupled one
    against the ratio, with standard errors. ``quantities``: each quantity's
    label; ``reference``: the model the others are compared with."""
    models = sorted({e["model"] for e in summary if e["model"] != reference})
    fig, axes = plt.subplots(1, len(quantities), figsize=(4.0 * len(quantities), 3.6), dpi=100)
    for ax, (q, label) in zip(np.atleast_1d(axes), quantities.items()):
        for model in models:
            pts = [(e["ratio"]["mean"], e[q + "_minus_coupled"]["mean"], e[q + "_minus_coupled"]["se"])
                   for e in summary if e["model"] == model and math.isfinite(e["ratio"]["mean"])]
            if pts:
                x, y, se = map(np.array, zip(*sorted(pts)))
                ax.errorbar(x, y, yerr=np.where(np.isfinite(se), se, 0), fmt="o-", capsize=3, label=model)
        ax.axhline(0, color="0.5", lw=0.8)
        ax.set_xscale("log")
        ax.set_xlabel("t_diff/ζ_v (Info) [-]")
        ax.set_title(f"{label}: model − coupled", fontsize=8)
        if ax.get_legend_handles_labels()[0]:
            ax.legend(fontsize=7)
    fig.tight_layout()
    fig.savefig(path)
    plt.close(fig)
