"""Progress of a long protocol, for a person watching it: a client wrapper
that prints one line per load change."""
from __future__ import annotations

import time
from typing import Any, Callable

import numpy as np

from gouge.analysis.windows import window_mean_velocity


class ProgressClient:
    """Wraps a Client and prints one line per load change: wall time [s],
    simulated time [t0], the window-mean V [d̄/t0] of the step just held and
    the new load [E]. Everything else is passed through."""

    def __init__(self, client: Any, printer: Callable[[str], None] = print,
                 window: float = 500.0):
        self._client, self._print, self._window = client, printer, window
        self._t_wall = time.monotonic()
        self._samples: list[tuple[float, float]] = []
        self._n = 0

    def __getattr__(self, name: str) -> Any:
        return getattr(self._client, name)

    def query(self, *args, **kwargs):
        q = self._client.query(*args, **kwargs)
        self._samples.append((q.time, q.slip))
        return q

    def set_load(self, **loads):
        loads_text = ", ".join(f"{k} = {v:.6g} E" for k, v in loads.items()
                               if v is not None and k != "ramp")
        self._print(f"[{time.monotonic() - self._t_wall:7.1f} s] t = {self._t():9.0f} t0  "
                    f"mean V (last {self._window:g} t0) = {self._mean_v():+.2e} d̄/t0  "
                    f"-> load step {self._n}: {loads_text}")
        self._n += 1
        return self._client.set_load(**loads)

    def _t(self) -> float:
        return self._samples[-1][0] if self._samples else 0.0

    def _mean_v(self) -> float:
        if len(self._samples) < 2:
            return 0.0
        t, s = np.array(self._samples).T
        return window_mean_velocity(t, np.zeros_like(t), s, t[-1] - self._window, t[-1])
