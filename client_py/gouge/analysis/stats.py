"""Statistics over an ensemble (seeds, packings), and reading a number out of
a results file: the one mean ± standard error every table and comparison
uses, and the one way a JSON value becomes a number."""
from __future__ import annotations

import dataclasses
import math
from typing import Any, Sequence

import numpy as np


def number(value: Any, *, booleans: bool) -> float:
    """A JSON value as a float: NaN for a missing, non-numeric or non-finite one.

    ``booleans`` says what a yes/no is: True, 1.0 or 0.0 (a sweep scalar such
    as "settled", whose mean over seeds is a fraction); False, NaN (a study
    reads measurements, and a flag is not one)."""
    if isinstance(value, bool):
        return float(value) if booleans else math.nan
    if isinstance(value, (int, float)) and math.isfinite(value):
        return float(value)
    return math.nan


@dataclasses.dataclass(frozen=True)
class Spread:
    """n finite values, their mean, sample standard deviation (n − 1) and
    standard error of the mean std/sqrt(n); std and se are NaN below 2."""
    n: int
    mean: float
    std: float
    se: float


def spread(values: Sequence[float]) -> Spread:
    """The Spread of the finite values among ``values`` (NaN and inf left out)."""
    x = np.asarray(values, dtype=float)
    x = x[np.isfinite(x)]
    n = len(x)
    mean = float(np.mean(x)) if n else math.nan
    std = float(np.std(x, ddof=1)) if n > 1 else math.nan
    return Spread(n, mean, std, std / math.sqrt(n) if n > 1 else math.nan)


def mean_se(values: Sequence[float]) -> tuple[int, float, float]:
    """(n, mean, standard error) of the finite values; se NaN below 2."""
    s = spread(values)
    return s.n, s.mean, s.se


@dataclasses.dataclass(frozen=True)
class Difference:
    """B − A of two ensembles' means, with its standard error sqrt(se_A² + se_B²)
    (Welch) and how many standard errors it is (NaN where the se is 0 or NaN)."""
    a: Spread
    b: Spread
    difference: float
    se: float

    @property
    def standard_errors(self) -> float:
        return self.difference / self.se if self.se > 0 else math.nan


def difference(a: Sequence[float], b: Sequence[float]) -> Difference:
    """The Difference of the finite values of ``b`` and of ``a``."""
    sa, sb = spread(a), spread(b)
    return Difference(sa, sb, sb.mean - sa.mean, math.hypot(sa.se, sb.se))


def proportion_se(successes: int, n: int) -> tuple[float, float]:
    """(p, standard error sqrt(p(1 − p)/n)) of a proportion; NaN for n = 0.
    With p = 0 or 1 the se is 0: read it with n (at most one case in n
    would have changed it)."""
    if n == 0:
        return math.nan, math.nan
    p = successes / n
    return p, math.sqrt(p * (1 - p) / n)
