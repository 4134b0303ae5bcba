"""Adaptive injection: controllers called between chunks of a run that
return load changes, run in lockstep with the simulation (run_controlled),
and the two standard ones, a slip-rate ceiling and a traffic light."""

from __future__ import annotations

import contextlib
import dataclasses
from typing import Any, Callable, Mapping

from gouge.protocols.sampling import Series
from gouge.records import JsonRecord, field

Controller = Callable[[Any], "Mapping[str, float] | None"]


@dataclasses.dataclass
class ControlledRun(JsonRecord):
    """Frames queried every ``every`` [t0] and the loads the controller set:
    ``actions`` is a list of {"step", "time", "loads"} entries."""
    every: float
    duration: float
    series: dict
    actions: list[dict]


def run_controlled(client: Any, controller: Controller, duration: float, every: float,
                   timeout: float | None = None) -> ControlledRun:
    """Lockstep control loop for ``duration`` [t0]: run for ``every`` [t0],
    query, call ``controller(frame)``; a returned dict of loads (tau,
    sigma_n, p_inj [E], optional ramp [t0]) is applied before the next chunk.
    Deterministic: the controller sees exactly one frame per chunk, in order.
    Each chunk is one server run, but all but the last are sent as continued,
    so the run file holds one run_started and one run_finished event for the
    whole controlled run (docs/decisions.md says why it is chunked)."""
    if not every > 0:
        raise ValueError(f"every = {every!r}: allowed a positive duration [t0]")
    series = Series()
    actions: list[dict] = []
    q = client.query()
    series.add(q)
    t_end = float(field(q, "time")) + duration
    try:
        while float(field(q, "time")) + 1e-12 < t_end:
            last = float(field(q, "time")) + every + 1e-12 >= t_end
            client.run(duration=every, timeout=timeout, continued=not last)
            q = client.query()
            series.add(q)
            loads = controller(q)
            if loads:
                client.set_load(**dict(loads))
                actions.append({"step": int(field(q, "step")), "time": float(field(q, "time")),
                                "loads": dict(loads)})
    except BaseException:
        # Close the continued run in the run file; if the server is gone too,
        # the error worth seeing is the one being raised.
        with contextlib.suppress(Exception):
            client.stop()
        raise
    return ControlledRun(every, duration, series.arrays(), actions)


@dataclasses.dataclass
class SlipRateCeiling:
    """Adaptive injection: keep the slip rate under ``ceiling`` [d̄/t0].

    When V > ceiling, p_inj drops by ``drop`` [E] (not below ``p_min``);
    otherwise it rises at ``rise_rate`` [E/t0] (not above ``p_max``). The rise
    uses the simulated time between frames, so the schedule does not depend
    on how often the controller is called.
    """
    ceiling: float
    p_min: float
    p_max: float
    drop: float
    rise_rate: float
    _last_time: float | None = dataclasses.field(default=None, repr=False)

    def __call__(self, frame: Any) -> dict | None:
        t = float(field(frame, "time"))
        p = float(field(frame, "p_inj") or 0.0)
        dt = 0.0 if self._last_time is None else t - self._last_time
        self._last_time = t
        if float(field(frame, "velocity")) > self.ceiling:
            new = max(self.p_min, p - self.drop)
        else:
            new = min(self.p_max, p + self.rise_rate * dt)
        return None if new == p else {"p_inj": new}


@dataclasses.dataclass
class TrafficLight:
    """Traffic-light injection scheme on the slip rate V [d̄/t0].

    green (V < amber): raise p_inj at ``rise_rate`` [E/t0] up to ``p_max``;
    amber (amber ≤ V < red): hold p_inj; red (V ≥ red): shut in to
    ``background`` [E] and stay shut in (latched) until V has been below
    ``resume`` [d̄/t0] for ``resume_after`` [t0]; then green again.
    ``state`` is the current light ("green", "amber", "red").
    """
    amber: float
    red: float
    background: float
    rise_rate: float
    p_max: float
    resume: float = 0.0
    resume_after: float = float("inf")
    state: str = "green"
    _last_time: float | None = dataclasses.field(default=None, repr=False)
    _quiet_since: float | None = dataclasses.field(default=None, repr=False)

    def __call__(self, frame: Any) -> dict | None:
        t = float(field(frame, "time"))
        v = float(field(frame, "velocity"))
        p = float(field(frame, "p_inj") or 0.0)
        dt = 0.0 if self._last_time is None else t - self._last_time
        self._last_time = t
        if self.state == "red" or v >= self.red:
            return self._red(t, v, p)
        if v >= self.amber:
            self.state = "amber"
            return None
        self.state = "green"
        new = min(self.p_max, p + self.rise_rate * dt)
        return None if new == p else {"p_inj": new}

    def _red(self, t: float, v: float, p: float) -> dict | None:
        if self.state != "red":
            self.state, self._quiet_since = "red", None
        if v < self.resume:
            self._quiet_since = t if self._quiet_since is None else self._quiet_since
            if t - self._quiet_since >= self.resume_after:
                self.state = "green"
        else:
            self._quiet_since = None
        return None if p == self.background else {"p_inj": self.background}
