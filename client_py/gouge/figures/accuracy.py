"""The accuracy battery's figures: per member, each observable's error
against the speed-up of every knob setting, with the Pareto front and the
tolerance."""
from __future__ import annotations

import math
from pathlib import Path
from typing import List, Sequence

import matplotlib

matplotlib.use("Agg")  # files only; never needs a display

import matplotlib.pyplot as plt  # noqa: E402

from gouge.analysis.pareto import pareto_front  # noqa: E402


def write_figures(table: Sequence[dict], folder: Path) -> List[Path]:
    """One figure per member, a panel per observable: error against
    speed-up, every setting labelled, the Pareto front drawn, the tolerance
    as a line."""
    folder.mkdir(parents=True, exist_ok=True)
    paths = []
    for member in dict.fromkeys(r["member"] for r in table):
        observables = list(dict.fromkeys(r["observable"] for r in table
                                         if r["member"] == member and r["knob"] != "reference"))
        if not observables:
            continue
        cols = min(3, len(observables))
        nrows = math.ceil(len(observables) / cols)
        fig, axes = plt.subplots(nrows, cols, figsize=(4.3 * cols, 3.3 * nrows), squeeze=False)
        for ax, obs in zip(axes.flat, observables):
            rows = [r for r in table if r["member"] == member and r["observable"] == obs and r["knob"] != "reference"]
            for r in rows:
                ax.errorbar(r["speedup"], r["error"], yerr=r["error_stderr"], fmt="o", capsize=3)
                ax.annotate(f"{r['knob'].split('.')[-1]}={r['value']}", (r["speedup"], r["error"]),
                            fontsize=6, xytext=(3, 3), textcoords="offset points")
            points = [(r["speedup"], r["error"]) for r in rows]
            front = pareto_front(points)
            if len(front) > 1:
                ax.plot([points[i][0] for i in front], [points[i][1] for i in front], "k--", lw=0.8,
                        label="Pareto front")
            ax.axhline(rows[0]["tolerance"], color="C3", lw=0.8, label="tolerance")
            source = "quiet bench" if rows[0].get("speedup_source", "cases").startswith("bench") else "case timings"
            ax.set_xlabel(f"speed-up over the reference ({source})", fontsize=7)
            ax.set_ylabel(f"|error| of {obs}" + (" (relative)" if rows[0]["relative"] else ""), fontsize=7)
            ax.tick_params(labelsize=7)
            ax.legend(fontsize=6)
        for ax in list(axes.flat)[len(observables):]:
            ax.axis("off")
        fig.suptitle(f"{member}: error ± se against the reference setting", fontsize=9)
        fig.tight_layout()
        path = folder / f"{member}.png"
        fig.savefig(path, dpi=100)
        plt.close(fig)
        paths.append(path)
    return paths
