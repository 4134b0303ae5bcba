"""A sweep folder's figures (each scalar against each axis, mean ± standard
error over seeds) and the figure of a comparison of two ensembles."""
from __future__ import annotations

import math
from pathlib import Path
from typing import Dict, List, Sequence

import matplotlib

matplotlib.use("Agg")  # files only; never needs a display

import matplotlib.pyplot as plt  # noqa: E402

from gouge.analysis.stats import number  # noqa: E402


def _axis_number(value) -> float:
    """An axis value or scalar as a number to sort and draw by (a yes/no as 1 or 0)."""
    return number(value, booleans=True)


def axis_label(quantity: str) -> str:
    """Axis label with the unit the key's suffix names."""
    for suffix, unit in (("_d_per_t0", "d̄/t0"), ("_per_t0", "1/t0"), ("_t0", "t0"), ("_E", "E"),
                         ("_d", "d̄"), ("_s", "s")):
        if quantity.endswith(suffix) or f"{suffix}_at_" in quantity:
            return f"{quantity} [{unit}]"
    return f"{quantity} [-]"


def write_figures(rows: Sequence[dict], summary: Sequence[dict], folder: Path, axes: Sequence[str],
                  quantities: Sequence[str]) -> List[Path]:
    """Each scalar against each axis (mean ± standard error over seeds; the
    other axes' values as separate lines); with no axes, each scalar by seed
    with the ensemble mean ± standard error."""
    folder.mkdir(parents=True, exist_ok=True)
    paths = []
    done = [r for r in rows if r["state"] == "done"]
    for quantity in quantities:
        entries = [s for s in summary if s["quantity"] == quantity and s["n"] > 0]
        if not entries:
            continue
        if not axes:
            x = [r["seed"] for r in done]
            y = [_axis_number(r["scalars"].get(quantity)) for r in done]
            s = entries[0]
            fig, ax = plt.subplots(figsize=(5, 3.2))
            ax.plot(x, y, "o", color="C0", label="cases")
            ax.axhline(s["mean"], color="C1", label=f"mean {s['mean']:.4g} ± {s['stderr']:.2g} (n = {s['n']})")
            if math.isfinite(s["stderr"]):
                ax.axhspan(s["mean"] - s["stderr"], s["mean"] + s["stderr"], color="C1", alpha=0.2)
            ax.set_xlabel("seed")
            ax.set_ylabel(axis_label(quantity))
            ax.legend(fontsize=7)
            paths.append(_save(fig, folder / f"{quantity}_by_seed.png"))
            continue
        for axis in axes:
            others = [a for a in axes if a != axis]
            lines: Dict[str, list] = {}
            for s in entries:
                lines.setdefault(", ".join(f"{a}={s['axes'][a]}" for a in others), []).append(s)
            fig, ax = plt.subplots(figsize=(5, 3.2))
            for label, members in lines.items():
                members = sorted(members, key=lambda m: _axis_number(m["axes"][axis]))
                xs = [m["axes"][axis] for m in members]
                ax.errorbar(xs, [m["mean"] for m in members],
                            yerr=[0 if not math.isfinite(m["stderr"]) else m["stderr"] for m in members],
                            marker="o", capsize=3, label=label or None)
            numeric = all(isinstance(m["axes"][axis], (int, float)) for m in entries)
            values = [m["axes"][axis] for m in entries]
            if numeric and min(values) > 0 and max(values) / min(values) > 50:
                ax.set_xscale("log")
            ax.set_xlabel(axis)
            ax.set_ylabel(axis_label(quantity))
            ax.set_title("mean ± standard error over seeds", fontsize=8)
            if len(lines) > 1:
                ax.legend(fontsize=7)
            paths.append(_save(fig, folder / f"{quantity}_vs_{axis}.png"))
    return paths


def _save(fig, path: Path) -> Path:
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return path


def comparison_figure(rows: Sequence[dict], a_label: str, b_label: str, path: Path) -> Path:
    """One panel per quantity: both ensembles' means with standard-error bars."""
    fig, axes = plt.subplots(1, len(rows), figsize=(2.3 * len(rows) + 0.6, 3.0), squeeze=False)
    for ax, r in zip(axes[0], rows):
        ax.errorbar([0, 1], [r["mean_a"], r["mean_b"]], yerr=[r["stderr_a"], r["stderr_b"]],
                    fmt="o", capsize=4, color="C0")
        ax.set_xticks([0, 1], [f"{a_label}\n(n={r['n_a']})", f"{b_label}\n(n={r['n_b']})"], fontsize=8)
        ax.set_xlim(-0.5, 1.5)
        ax.set_title(axis_label(r["quantity"]), fontsize=8)
        ax.tick_params(axis="y", labelsize=8)
        ax.annotate(f"Δ = {r['difference']:.3g} ± {r['stderr_difference']:.2g}", (0.5, 0.02),
                    xycoords="axes fraction", ha="center", fontsize=7)
    fig.suptitle("mean ± standard error over seeds", fontsize=9)
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return Path(path)
