"""The records the protocols and analyses pass around: dicts or objects read
by field name, dataclasses turned into JSON, the columns of a sampled time
series and the branch numbers of a loop's steps."""

from __future__ import annotations

import dataclasses
import math
from typing import Any, Mapping

import numpy as np

#: Quantities sampled from query() into each time series (units: time t0,
#: stresses and pore pressures E, velocity d̄/t0, dilation and thickness d̄,
#: others dimensionless; the pressures are 0 in a dry scene).
SERIES_KEYS = ("step", "time", "tau", "sigma_n", "p_inj", "mu", "velocity", "slip", "dilation",
               "porosity", "coordination", "thickness", "mean_pressure", "top_pressure")

#: The branch of a load step of a hysteresis loop: static (1), the failure
#: (2), sliding on the way down (3).
BRANCH_STATIC = 1
BRANCH_FAILURE = 2
BRANCH_SLIDING = 3


def finite_or_none(x) -> float | None:
    """x as a float, or None when it is not a finite number (JSON null)."""
    try:
        x = float(x)
    except (TypeError, ValueError):
        return None
    return x if math.isfinite(x) else None


def field(record: Any, name: str, default: Any = None) -> Any:
    """Read ``name`` from a dict-like or attribute-style record."""
    if isinstance(record, Mapping):
        return record.get(name, default)
    return getattr(record, name, default)


def to_jsonable(value: Any) -> Any:
    """Convert numpy scalars/arrays (and nested containers) to JSON types."""
    if isinstance(value, np.ndarray):
        return value.tolist()
    if isinstance(value, np.generic):
        return value.item()
    if isinstance(value, float) and not math.isfinite(value):
        return None  # JSON has no NaN/inf
    if isinstance(value, Mapping):
        return {str(k): to_jsonable(v) for k, v in value.items()}
    if isinstance(value, (list, tuple)):
        return [to_jsonable(v) for v in value]
    if dataclasses.is_dataclass(value) and not isinstance(value, type):
        return {f.name: to_jsonable(getattr(value, f.name))
                for f in dataclasses.fields(value)}
    return value


class JsonRecord:
    """Mixin of a dataclass: ``to_dict()`` returns it as a JSON-serialisable dict."""

    def to_dict(self) -> dict:
        return to_jsonable(self)


def as_float_arrays(*arrays: Any) -> list[np.ndarray]:
    """The arrays as float arrays of one shape (ValueError if they differ)."""
    out = [np.asarray(a, dtype=float) for a in arrays]
    n = out[0].shape
    for a in out[1:]:
        if a.shape != n:
            raise ValueError(f"arrays differ in shape: {n} vs {a.shape}")
    return out
