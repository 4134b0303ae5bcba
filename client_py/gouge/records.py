"""Reading and writing the records the protocols and analyses pass around:
dicts or objects read by field name, dataclasses turned into JSON."""

from __future__ import annotations

import dataclasses
import math
from typing import Any, Mapping

import numpy as np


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


def _jsonable(value: Any) -> Any:
    """Convert numpy scalars/arrays (and nested containers) to JSON types."""
    if isinstance(value, np.ndarray):
        return value.tolist()
    if isinstance(value, np.generic):
        return value.item()
    if isinstance(value, float) and not math.isfinite(value):
        return None  # JSON has no NaN/inf
    if isinstance(value, Mapping):
        return {str(k): _jsonable(v) for k, v in value.items()}
    if isinstance(value, (list, tuple)):
        return [_jsonable(v) for v in value]
    if dataclasses.is_dataclass(value) and not isinstance(value, type):
        return {f.name: _jsonable(getattr(value, f.name))
                for f in dataclasses.fields(value)}
    return value


class _ToDict:
    """Mixin: ``to_dict()`` returns a JSON-serialisable dict."""

    def to_dict(self) -> dict:
        return _jsonable(self)


def _as_arrays(*arrays: Any) -> list[np.ndarray]:
    out = [np.asarray(a, dtype=float) for a in arrays]
    n = out[0].shape
    for a in out[1:]:
        if a.shape != n:
            raise ValueError(f"arrays differ in shape: {n} vs {a.shape}")
    return out
