"""Is a difference between two ensembles real? Mean of B minus mean of A for
each scalar both report, with the standard error of the difference
(sqrt(se_A² + se_B²), Welch) and how many standard errors it is.

    python -m gouge sweep compare DIR_A DIR_B [--quantity failure_delay_t0 ...]

Each folder's finished cases are pooled over seeds (a folder with axes is
compared combination by combination only through its summary.csv; here the
pool is the whole folder, which is what an ensemble of seeds is).
"""
from __future__ import annotations

from pathlib import Path
from typing import Dict, List, Optional, Sequence

from gouge.analysis.stats import difference
from gouge.sweep.tables import case_rows, scalar_names, scalar_values


def _pool(out: Path) -> Dict[str, List[float]]:
    """Each scalar's values over the folder's finished cases."""
    rows = [r for r in case_rows(out) if r["state"] == "done"]
    return {name: scalar_values(rows, name) for name in scalar_names(rows)}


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
        d = difference(pa[q], pb[q])
        out.append({"quantity": q, "n_a": d.a.n, "mean_a": d.a.mean, "stderr_a": d.a.se, "n_b": d.b.n,
                    "mean_b": d.b.mean, "stderr_b": d.b.se, "difference": d.difference,
                    "stderr_difference": d.se, "standard_errors": d.standard_errors})
    return out


def format_comparison(rows: Sequence[dict], a: str, b: str) -> str:
    lines = [f"B − A with A = {a}, B = {b} (means over finished cases; se = standard error)",
             f"{'quantity':34s} {'A: mean ± se (n)':>26s} {'B: mean ± se (n)':>26s} {'B − A ± se':>24s} {'/se':>6s}"]
    for r in rows:
        lines.append(f"{r['quantity']:34s} {r['mean_a']:>12.5g} ± {r['stderr_a']:<7.2g}({r['n_a']:>2d}) "
                     f"{r['mean_b']:>12.5g} ± {r['stderr_b']:<7.2g}({r['n_b']:>2d}) "
                     f"{r['difference']:>12.4g} ± {r['stderr_difference']:<9.2g} {r['standard_errors']:>6.1f}")
    return "\n".join(lines)
