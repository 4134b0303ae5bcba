"""Is a difference between two ensembles real? Mean of B minus mean of A for
each scalar both report, with the standard error of the difference
(sqrt(se_A² + se_B²), Welch) and how many standard errors it is.

    python -m gouge sweep compare DIR_A DIR_B [--quantity failure_delay_t0 ...]

Each folder's finished cases are pooled over seeds (a folder with axes is
compared combination by combination only through its summary.csv; here the
pool is the whole folder, which is what an ensemble of seeds is).
"""
from __future__ import annotations

import math
from pathlib import Path
from typing import Dict, List, Optional, Sequence

import numpy as np

from gouge.sweep.tables import _number, case_rows, scalar_names


def _pool(out: Path) -> Dict[str, np.ndarray]:
    rows = [r for r in case_rows(out) if r["state"] == "done"]
    pooled = {}
    for name in scalar_names(rows):
        x = np.array([_number(r["scalars"].get(name)) for r in rows])
        pooled[name] = x[np.isfinite(x)]
    return pooled


def _stats(x: np.ndarray) -> tuple[int, float, float]:
    n = len(x)
    mean = float(np.mean(x)) if n else math.nan
    se = float(np.std(x, ddof=1) / math.sqrt(n)) if n > 1 else math.nan
    return n, mean, se


def compare(a: Path, b: Path, quantities: Optional[Sequence[str]] = None) -> List[dict]:
    """One dict per scalar in both folders: n, mean, se of each, the
    difference b − a, its standard error and the ratio of the two."""
    pa, pb = _pool(Path(a)), _pool(Path(b))
    names = [q for q in (quantities or pa) if q in pa and q in pb]
    missing = [q for q in (quantities or []) if q not in names]
    if missing:
        raise KeyError(f"not a scalar of both sweeps: {', '.join(missing)}")
    out = []
    for q in names:
        na, ma, sa = _stats(pa[q])
        nb, mb, sb = _stats(pb[q])
        se = math.hypot(sa, sb)
        diff = mb - ma
        out.append({"quantity": q, "n_a": na, "mean_a": ma, "stderr_a": sa, "n_b": nb, "mean_b": mb,
                    "stderr_b": sb, "difference": diff, "stderr_difference": se,
                    "standard_errors": diff / se if se > 0 else math.nan})
    return out


def format_comparison(rows: Sequence[dict], a: str, b: str) -> str:
    lines = [f"B − A with A = {a}, B = {b} (means over finished cases; se = standard error)",
             f"{'quantity':34s} {'A: mean ± se (n)':>26s} {'B: mean ± se (n)':>26s} {'B − A ± se':>24s} {'/se':>6s}"]
    for r in rows:
        lines.append(f"{r['quantity']:34s} {r['mean_a']:>12.5g} ± {r['stderr_a']:<7.2g}({r['n_a']:>2d}) "
                     f"{r['mean_b']:>12.5g} ± {r['stderr_b']:<7.2g}({r['n_b']:>2d}) "
                     f"{r['difference']:>12.4g} ± {r['stderr_difference']:<9.2g} {r['standard_errors']:>6.1f}")
    return "\n".join(lines)


def comparison_figure(rows: Sequence[dict], a_label: str, b_label: str, path: Path) -> Path:
    """One panel per quantity: both ensembles' means with standard-error bars."""
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    from gouge.sweep.tables import _label

    fig, axes = plt.subplots(1, len(rows), figsize=(2.3 * len(rows) + 0.6, 3.0), squeeze=False)
    for ax, r in zip(axes[0], rows):
        ax.errorbar([0, 1], [r["mean_a"], r["mean_b"]], yerr=[r["stderr_a"], r["stderr_b"]],
                    fmt="o", capsize=4, color="C0")
        ax.set_xticks([0, 1], [f"{a_label}\n(n={r['n_a']})", f"{b_label}\n(n={r['n_b']})"], fontsize=8)
        ax.set_xlim(-0.5, 1.5)
        ax.set_title(_label(r["quantity"]), fontsize=8)
        ax.tick_params(axis="y", labelsize=8)
        ax.annotate(f"Δ = {r['difference']:.3g} ± {r['stderr_difference']:.2g}", (0.5, 0.02),
                    xycoords="axes fraction", ha="center", fontsize=7)
    fig.suptitle("mean ± standard error over seeds", fontsize=9)
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return Path(path)
