"""The tables the studies write: CSV rows, and numbers to significant digits
for their Markdown tables."""
from __future__ import annotations

import csv
import math
from pathlib import Path
from typing import List, Sequence

import numpy as np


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
