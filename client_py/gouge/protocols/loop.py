"""The hysteresis loop as the commands and sweeps run it: its settings (setup
A: tau stepped on a dry layer; B: P_inj stepped at tau = 0.2·sigma_n), the
presets of the demo and the tests, settling at the starting loads, and the
sweep protocol ``loop``. The stepping itself is gouge.protocols.hysteresis,
the loop's numbers gouge.analysis.loop.

Units are nondimensional (length d̄, stress E, time t0, velocity d̄/t0).
"""
from __future__ import annotations

import dataclasses
from typing import Any, Callable, Optional

from gouge.analysis.loop import analyse, loop_scalars, run_file_events
from gouge.protocols.hysteresis import HysteresisResult, setup_a, setup_b
from gouge.protocols.progress import ProgressClient
from gouge.protocols.registry import ErrorFactory, Protocol, register
from gouge.protocols.settle import Rest, settle as settle_at_rest, settling_line

#: Small wet layer for tests and ``demo --quick`` (300 grains, l/h = 2, the
#: demo's fluid); prepared in about a second.
QUICK_WET_SCENE = {"name": "quick-wet", "grains": {"interior": 300, "aspect": 2.0, "seed": 3},
                   "integration": {"c_dt": 0.2}, "fluid": {"k_c": 1e-6}}


@dataclasses.dataclass
class LoopSettings:
    """How a loop is driven. setup "A" (tau stepped, dry) or "B" (p_inj
    stepped at tau = 0.2·sigma_n); step_fraction: load step / sigma_n [-];
    hold, max_hold, sample_every, window [t0] (see gouge.protocols.hysteresis.hysteresis_loop);
    failure_velocity, arrest_velocity (window-mean), event_velocity (slip-event
    threshold) [d̄/t0]; failure_hold: minimum hold of the failure step [t0]
    (so that its acceleration is seen to the end); settle_max: longest
    settling at the starting loads before the first step [t0], reached over
    preload_ramp [t0]; settle_pressure_over_sigma_n: if set, settling also
    waits until the top-wall pore pressure stays within this fraction of
    sigma_n of P_inj over a window (a layer of low permeability is still
    taking in fluid, or pressurising it by compaction, long after its
    velocity has settled); profile_every [steps] and profile_bins for the run
    file's depth profiles; record_every [steps] for its series; unload:
    False ends the loop at the failure step (no way down); down_hold,
    down_max_hold [t0]: the way down's holds, if not hold and max_hold (how
    long branch 3's steps are held, for λ against the hold)."""
    setup: str = "B"
    step_fraction: float = 0.01
    cycles: int = 1
    hold: float = 1500.0
    max_hold: float = 6000.0
    sample_every: float = 50.0
    window: float = 500.0
    failure_velocity: float = 1e-3
    arrest_velocity: float = 2e-5
    event_velocity: float = 5e-4
    failure_hold: float = 0.0
    settle_max: float = 10000.0
    settle_pressure_over_sigma_n: Optional[float] = None
    preload_ramp: float = 500.0
    profile_every: int = 700
    profile_bins: int = 16
    record_every: int = 50
    unload: bool = True
    down_hold: Optional[float] = None
    down_max_hold: Optional[float] = None

    def to_json(self) -> dict:
        """The settings with their units in the keys."""
        return {"setup": self.setup, "step_fraction_of_sigma_n": self.step_fraction,
                "cycles": self.cycles, "hold_t0": self.hold, "max_hold_t0": self.max_hold,
                "sample_every_t0": self.sample_every, "window_t0": self.window,
                "failure_velocity_d_per_t0": self.failure_velocity,
                "arrest_velocity_d_per_t0": self.arrest_velocity,
                "event_velocity_d_per_t0": self.event_velocity,
                "failure_hold_t0": self.failure_hold, "settle_max_t0": self.settle_max,
                "settle_pressure_of_sigma_n": self.settle_pressure_over_sigma_n,
                "preload_ramp_t0": self.preload_ramp,
                "profile_every_steps": self.profile_every, "profile_bins": self.profile_bins,
                "record_every_steps": self.record_every, "unload": self.unload,
                "down_hold_t0": self.hold if self.down_hold is None else self.down_hold,
                "down_max_hold_t0": self.max_hold if self.down_max_hold is None else self.down_max_hold}


#: The demo's loop on the default-wet scene: two cycles, steps of 0.01·sigma_n
#: held 4000–12000 t0 and the failure step at least 25000 t0, about three
#: momentum times zeta_v ≈ 8000 t0 of a 24 d̄ layer (lambda ≈ 50 t0); 4–6
#: minutes of wall time on one core (docs/results.md).
DEMO_SETTINGS = LoopSettings(cycles=2, hold=4000.0, max_hold=12000.0, window=1500.0,
                             failure_hold=25000.0)
#: A coarse loop on QUICK_WET_SCENE, for tests (< 1 minute).
QUICK_SETTINGS = LoopSettings(step_fraction=0.04, hold=300.0, max_hold=1200.0,
                              sample_every=25.0, window=150.0, failure_hold=600.0,
                              settle_max=3000.0, preload_ramp=150.0, profile_every=400)


# ---------------------------------------------------------------- running

def settle(client: Any, settings: LoopSettings) -> dict:
    """Brings the loads to the loop's starting point (setup A: as they are;
    B: tau = 0.2·sigma_n and p_inj = 0.2·sigma_n, ramped over preload_ramp
    [t0]) and runs until the window-mean velocity is below arrest_velocity
    and, with settle_pressure_over_sigma_n, the top-wall pressure has stayed
    that close to P_inj over the window (at most settle_max [t0]); see
    gouge.protocols.settle for what it returns."""
    rest = Rest(settings.sample_every, settings.window, settings.arrest_velocity,
                judge_after=max(settings.window, settings.preload_ramp) + settings.window,
                give_up_after=settings.settle_max,
                pressure_over_sigma_n=settings.settle_pressure_over_sigma_n)
    loads = {"tau": 0.2, "p_inj": 0.2} if settings.setup.upper() == "B" else None
    return settle_at_rest(client, rest, loads, ramp=settings.preload_ramp)


def run_loop(client: Any, settings: LoopSettings) -> HysteresisResult:
    """Runs setup A or B on ``client`` (records depth profiles to the run file
    as it goes) and returns the protocol's result."""
    client.set_stream(record_every=settings.record_every, profile_every=settings.profile_every,
                      profile_bins=settings.profile_bins)
    kwargs = dict(step_fraction=settings.step_fraction, cycles=settings.cycles,
                  hold=settings.hold, max_hold=settings.max_hold,
                  sample_every=settings.sample_every, window=settings.window,
                  failure_velocity=settings.failure_velocity,
                  arrest_velocity=settings.arrest_velocity, failure_hold=settings.failure_hold,
                  unload=settings.unload, down_hold=settings.down_hold, down_max_hold=settings.down_max_hold)
    if settings.setup.upper() == "A":
        return setup_a(client, **kwargs)
    if settings.setup.upper() == "B":
        return setup_b(client, **kwargs)
    raise ValueError(f"setup must be 'A' or 'B', got {settings.setup!r}")


# ---------------------------------------------------------------- as a sweep protocol

def _run(client: Any, settings: dict, log: Callable[[str], None]) -> dict:
    s = LoopSettings(**settings)
    info = client.info()
    client.set_stream(record_every=s.record_every, profile_every=s.profile_every,
                      profile_bins=s.profile_bins)
    settled = settle(client, s)
    log(settling_line(settled))
    result = run_loop(ProgressClient(client, log, s.window), s)
    results = analyse(result, s, info)
    results["failure"].update(run_file_events(info.run_file, result.records, results["failure"], s))
    results["settling"] = settled
    results["scalars"] = loop_scalars(results)
    return results


def _check(settings: dict, error: ErrorFactory) -> None:
    if settings.get("setup") not in ("A", "B"):
        raise error("protocol.settings.setup", settings.get("setup"), "'A' (tau stepped) or 'B' (P_inj stepped)")
    merged = dataclasses.replace(LoopSettings(), **settings)
    down_hold = merged.hold if merged.down_hold is None else merged.down_hold
    down_max = merged.max_hold if merged.down_max_hold is None else merged.down_max_hold
    if down_max < down_hold:
        key = "down_max_hold" if merged.down_max_hold is not None else "down_hold"
        raise error(f"protocol.settings.{key}", settings.get(key),
                    f"a way-down hold no longer than its cap (down_hold {down_hold:g} ≤ down_max_hold {down_max:g} t0)")


register(Protocol("loop", LoopSettings, _run, check=_check, rescore=loop_scalars))
