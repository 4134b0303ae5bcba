"""What the study commands (delay-study, shut-in-study) share: statistics
over packings, CSV rows, numbers for tables."""
from __future__ import annotations

import csv
import math
from pathlib import Path
from typing import List, Sequence

import numpy as np


def number(x) -> float:
    """A JSON value as a float; NaN for a missing or non-numeric one (and for
    booleans, which are not measurements)."""
    return float(x) if isinstance(x, (int, float)) and not isinstance(x, bool) else math.nan


def mean_se(values: Sequence[float]) -> tuple[int, float, float]:
    """(n, mean, standard error) of the finite values; se NaN below 2."""
    x = np.asarray([v for v in values if math.isfinite(v)], float)
    if len(x) == 0:
        return 0, math.nan, math.nan
    return len(x), float(x.mean()), float(x.std(ddof=1) / math.sqrt(len(x))) if len(x) > 1 else math.nan


def proportion_se(successes: int, n: int) -> tuple[float, float]:
    """(p, standard error sqrt(p(1 − p)/n)) of a proportion; NaN for n = 0.
    With p = 0 or 1 the se is 0: read it with n (at most one case in n
    would have changed it)."""
    if n == 0:
        return math.nan, math.nan
    p = successes / n
    return p, math.sqrt(p * (1 - p) / n)


def write_csv(path: Path, rows: List[dict], columns: Sequence[str]) -> None:
    with path.open("w", newline="") as f:
        w = csv.DictWriter(f, fieldnames=list(columns))
        w.writeheader()
        for r in rows:
            w.writerow({c: r.get(c) for c in columns})


def significant(x: float, digits: int) -> str:
    """x to `digits` significant digits, without an exponent (1000, not 1e+03)."""
    return np.format_float_positional(x, precision=digits, unique=False, fractional=False, trim="-")


def cell(q: dict, digits: int = 3, with_n: bool = False) -> str:
    """A table cell of a {"n", "mean", "se"} summary: "mean ± se" (and "(n)")
    to `digits` significant digits; "–" when nothing was measured."""
    if q["n"] == 0 or not math.isfinite(q["mean"]):
        return "–"
    se = f" ± {significant(q['se'], 2)}" if math.isfinite(q["se"]) else ""
    return f"{significant(q['mean'], digits)}{se}" + (f" ({q['n']})" if with_n else "")
