"""Sampling a running layer for the protocols: each protocol advances the
simulation in chunks of simulated time and queries after each, so that its
decisions depend only on the simulated state (gouge.protocols)."""

from __future__ import annotations

from typing import Any, Sequence

import numpy as np

from gouge.records import SERIES_KEYS, field


class Series:
    """Accumulates query() samples into named columns (``keys``: the
    quantities kept, SERIES_KEYS unless a protocol keeps fewer); a missing
    quantity is NaN."""

    def __init__(self, keys: Sequence[str] = SERIES_KEYS) -> None:
        self.cols: dict[str, list[float]] = {k: [] for k in keys}

    def add(self, q: Any) -> None:
        for k, column in self.cols.items():
            val = field(q, k)
            column.append(float("nan") if val is None else float(val))

    def __len__(self) -> int:
        return len(self.cols["time"])

    def arrays(self) -> dict[str, np.ndarray]:
        return {k: np.asarray(v, dtype=float) for k, v in self.cols.items()}


def advance(client: Any, duration: float, timeout: float | None) -> Any:
    """Runs ``duration`` [t0] and returns the query after it."""
    client.run(duration=duration, timeout=timeout)
    return client.query()
