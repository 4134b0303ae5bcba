"""Slip events and the failure delay, from a time series of the top-wall
velocity (and, optionally, dilation): pure functions on numpy arrays, units
as in gouge.analysis."""

from __future__ import annotations

import dataclasses
from typing import Sequence

import numpy as np

from gouge.records import JsonRecord, as_float_arrays


def _excursions(v: np.ndarray, threshold: float, end_threshold: float,
                start: int = 0) -> list[tuple[int, int | None]]:
    """(onset, end) index pairs of excursions of v above ``threshold`` that end at
    the first sample below ``end_threshold``; end is None if still above at the end."""
    out: list[tuple[int, int | None]] = []
    i, n = start, v.size
    while i < n:
        if v[i] > threshold:
            k = i + 1
            while k < n and not v[k] < end_threshold:
                k += 1
            out.append((i, k if k < n else None))
            i = k + 1
        else:
            i += 1
    return out


@dataclasses.dataclass
class SlipEvent(JsonRecord):
    """One arrested slip event. onset, duration [t0]; slip [d̄] (∫v dt);
    peak_velocity [d̄/t0]; dilation [d̄] (change across the event);
    pressure_drop [E] (pre-event value minus the minimum during the event)."""
    onset_index: int
    end_index: int
    onset: float
    duration: float
    slip: float
    peak_velocity: float
    dilation: float = float("nan")
    pressure_drop: float = float("nan")


@dataclasses.dataclass
class EventCatalogue(JsonRecord):
    """Slip events of a series; ``failure`` marks sustained sliding to the end of
    the series from ``failure_onset`` [t0] (index ``failure_index``)."""
    events: list[SlipEvent]
    failure: bool
    failure_index: int | None
    failure_onset: float | None
    threshold: float
    end_threshold: float

    @property
    def onsets(self) -> np.ndarray:
        """Event onset times [t0]."""
        return np.array([e.onset for e in self.events])

    @property
    def total_slip(self) -> float:
        """Sum of event slips [d̄]."""
        return float(sum(e.slip for e in self.events))


def _event(t: np.ndarray, v: np.ndarray, i: int, k: int, dilation: np.ndarray | None,
           pressure: np.ndarray | None) -> SlipEvent:
    # Integrate from the last sub-threshold sample before onset to the first
    # sample after the end, so that the ramps in and out are counted.
    a = max(i - 1, 0)
    slip = float(np.trapz(v[a:k + 1], t[a:k + 1]))
    dil = float(dilation[k] - dilation[a]) if dilation is not None else float("nan")
    dp = (float(pressure[a] - np.min(pressure[i:k + 1])) if pressure is not None
          else float("nan"))
    return SlipEvent(int(i), int(k), float(t[i]), float(t[k] - t[i]), slip,
                     float(np.max(v[i:k])), dil, dp)


def slip_events(t: Sequence[float], v: Sequence[float], threshold: float,
                end_threshold: float | None = None, min_duration: float = 0.0,
                dilation: Sequence[float] | None = None,
                pressure: Sequence[float] | None = None) -> EventCatalogue:
    """Catalogue of slip events in a top-wall velocity series.

    t [t0], v [d̄/t0]; optional dilation [d̄] and pore pressure [E] (e.g. at the
    top wall) sampled at the same times. An event starts at the first sample
    with v > ``threshold`` [d̄/t0] and ends at the first later sample with
    v < ``end_threshold`` (default ``threshold``; a lower value adds
    hysteresis against noise). Events shorter than ``min_duration`` [t0] are
    dropped as noise. An excursion still above at the end of the series is
    sustained sliding: it is reported as failure, not as an event.
    """
    t, v = as_float_arrays(t, v)
    end_thr = threshold if end_threshold is None else float(end_threshold)
    dil = None if dilation is None else as_float_arrays(t, dilation)[1]
    prs = None if pressure is None else as_float_arrays(t, pressure)[1]
    events: list[SlipEvent] = []
    failure_index = None
    for i, k in _excursions(v, threshold, end_thr):
        if k is None:
            failure_index = i
            break
        if t[k] - t[i] >= min_duration:
            events.append(_event(t, v, i, k, dil, prs))
    return EventCatalogue(events, failure_index is not None, failure_index,
                          None if failure_index is None else float(t[failure_index]),
                          float(threshold), end_thr)


@dataclasses.dataclass
class FailureDelay(JsonRecord):
    """Delay [t0] from a load step at ``t_step`` [t0] to the onset [t0] of
    sustained sliding, the arrested events in between and the dilation [d̄]
    accumulated before the onset. ``failed`` False: no sustained sliding."""
    failed: bool
    delay: float
    t_step: float
    onset: float
    onset_index: int | None
    events: list[SlipEvent]
    dilation_before: float


def failure_delay(t: Sequence[float], v: Sequence[float], t_step: float,
                  failure_velocity: float, sustain: float,
                  event_velocity: float | None = None,
                  dilation: Sequence[float] | None = None,
                  pressure: Sequence[float] | None = None) -> FailureDelay:
    """Failure delay of a (wet) layer after the load step at ``t_step`` [t0].

    Sustained sliding starts at the first excursion of v [d̄/t0] above
    ``failure_velocity`` that lasts at least ``sustain`` [t0] or runs to the
    end of the series. The arrested excursions before it above
    ``event_velocity`` (default ``failure_velocity``) are the precursory slip
    events. NaN delay when the layer did not fail.
    """
    t, v = as_float_arrays(t, v)
    dil = None if dilation is None else as_float_arrays(t, dilation)[1]
    prs = None if pressure is None else as_float_arrays(t, pressure)[1]
    i0 = int(np.searchsorted(t, t_step, side="left"))
    onset_index = None
    for i, k in _excursions(v, failure_velocity, failure_velocity, start=i0):
        if k is None or t[k] - t[i] >= sustain:
            onset_index = i
            break
    stop = v.size if onset_index is None else onset_index
    ev_thr = failure_velocity if event_velocity is None else float(event_velocity)
    events = [_event(t, v, i, k, dil, prs)
              for i, k in _excursions(v[:stop], ev_thr, ev_thr, start=i0) if k is not None]
    if onset_index is None:
        d_before = float(dil[-1] - dil[i0]) if dil is not None and i0 < v.size else float("nan")
        return FailureDelay(False, float("nan"), float(t_step), float("nan"), None, events,
                            d_before)
    d_before = float(dil[onset_index] - dil[i0]) if dil is not None else float("nan")
    return FailureDelay(True, float(t[onset_index] - t_step), float(t_step),
                        float(t[onset_index]), int(onset_index), events, d_before)
