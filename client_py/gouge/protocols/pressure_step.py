"""The pressure_step protocol: a step of P_inj on a wet layer brought to rest,
against the series solution of 1D diffusion through a layer sealed at the
top (gouge.analysis.diffusion), t_diff = 4h²/(π²D) the layer's diffusion time (the observable
``diffusion_time``, rigid-skeleton D). The measured curve differs from it
where the grains move: the rising pressure lowers the effective stress, the
skeleton swells and draws fluid, which slows the rise. Quasi-statically that
is 1D consolidation, the same series with the storage βφ + 1/M (M the
skeleton's constrained modulus): t_c = t_diff·(1 + 1/(M·β·φ)). M is measured
from the step itself, ΔP·h/Δh with Δh the layer's swelling at the end of the
watch, so the rigid series and the consolidation series bound the curve
(docs/accuracy.md). What the protocol reports is the curve itself and the
numbers a knob's error is measured on: the half-rise time, the late-time
constant of the approach and the overshoot, each beside its series value,
and the consolidation figures. Units: time t0, pressure E, length d̄.
"""
from __future__ import annotations

import dataclasses
import json
import math
from typing import Any, Callable, Optional

import numpy as np

from gouge.analysis.diffusion import analyse, consolidation, consolidation_deviation, ramped_series_fraction
from gouge.protocols.registry import Protocol, register
from gouge.protocols.settle import Rest, settle
from gouge.records import finite_or_none

#: How the layer is brought to rest: sampled every 50 t0, at rest when the
#: mean V over 1500 t0 is below 2e-5 d̄/t0 (the demo loop's rule), judged
#: from 3000 t0 on; a shear stress of the caller's choosing is reached over
#: PRELOAD_RAMP [t0].
REST = dict(sample_every=50.0, window=1500.0, arrest_velocity=2e-5, judge_after=3000.0)
PRELOAD_RAMP = 500.0


@dataclasses.dataclass
class PressureStepSettings:
    """The layer is first brought to rest, at setup B's preload (tau = P_inj
    = 0.2·sigma_n) or, with tau_over_sigma_n set, at that shear stress and
    the scene's P_inj, until the top pressure stays within
    settle_pressure_over_sigma_n·sigma_n of P_inj (at most settle_max [t0]);
    then P_inj rises by step_over_sigma_n·sigma_n over ``ramp`` [t0] (0: one
    step), and the top pressure is sampled samples_per_diffusion_time times
    per t_diff until diffusion_times t_diff after the end of the ramp."""
    step_over_sigma_n: float = 0.05
    ramp: float = 0.0
    diffusion_times: float = 4.0
    samples_per_diffusion_time: int = 40
    settle_max: float = 20000.0
    settle_pressure_over_sigma_n: float = 0.02
    tau_over_sigma_n: Optional[float] = None


def pressure_step(client: Any, settings: PressureStepSettings,
                  log: Callable[[str], None] = lambda s: None) -> dict:
    """Settles the layer, steps P_inj and watches the top pressure rise."""
    s = settings
    preload = {"tau": 0.2, "p_inj": 0.2}  # setup B's
    if s.tau_over_sigma_n is not None:
        # At a shear stress of the caller's choosing (0: a layer at rest, the
        # consolidation test), at the scene's P_inj.
        client.set_load(tau=s.tau_over_sigma_n * float(client.query().sigma_n), ramp=PRELOAD_RAMP)
        preload = None
    rest = Rest(**REST, give_up_after=s.settle_max, pressure_over_sigma_n=s.settle_pressure_over_sigma_n)
    settled = settle(client, rest, preload, ramp=PRELOAD_RAMP)
    q = client.query()
    t_diff = float(q.diffusion_time)
    step = s.step_over_sigma_n * float(q.sigma_n)
    t_step, p_before = float(q.time), float(q.top_pressure)
    client.set_load(p_inj=float(q.p_inj) + step, ramp=s.ramp or None)
    if not t_diff > 0:
        # The drained model: P is P_inj at every step, nothing diffuses. Its
        # rise is instant, which is its error on this member.
        client.run(duration=max(s.ramp, 1.0), timeout=None)
        q = client.query()
        numbers = {"diffusion_time_t0": 0.0, "half_rise_t0": 0.0, "series_half_rise_t0": math.nan,
                   "half_rise_error": math.nan, "time_constant_t0": 0.0, "time_constant_error": math.nan,
                   "overshoot": (float(q.top_pressure) - p_before) / step - 1.0, "max_deviation": math.nan,
                   **consolidation(step, 0.0, 0.0, 0.0, 0.0, 0.0), "consolidation_half_rise_error": math.nan,
                   "consolidation_max_deviation": math.nan}
        log(f"P_inj step of {step:.3g} E on a drained layer: the top pressure follows at once")
        return _result(numbers, settled, [], [], step, t_diff)
    every = t_diff / s.samples_per_diffusion_time
    h_before, phi2 = float(q.thickness), float(q.porosity)
    t, rise, swell = [], [], []
    while not t or t[-1] < s.diffusion_times * t_diff + s.ramp:
        client.run(duration=every, timeout=None)
        q = client.query()
        t.append(float(q.time) - t_step)
        rise.append(float(q.top_pressure) - p_before)
        swell.append(float(q.thickness) - h_before)
    numbers = analyse(t, rise, step, t_diff, s.ramp)
    # The swelling at the end of the watch: the mean of its last tenth.
    tail = max(1, len(swell) // 10)
    beta = json.loads(client.info().scene_json)["fluid"]["beta"]
    numbers.update(consolidation(step, h_before, float(np.mean(swell[-tail:])), beta,
                                 (1 + 2 * phi2) / 3, t_diff, s.ramp))
    numbers["consolidation_half_rise_error"] = numbers["half_rise_t0"] / numbers["consolidation_half_rise_t0"] - 1.0
    numbers["consolidation_max_deviation"] = consolidation_deviation(
        t, rise, step, numbers["consolidation_diffusion_time_t0"], s.ramp)
    log(f"P_inj step of {step:.3g} E: half rise {numbers['half_rise_t0']:.4g} t0 "
        f"(series {numbers['series_half_rise_t0']:.4g}), time constant {numbers['time_constant_t0']:.4g} t0 "
        f"(t_diff {t_diff:.4g}), overshoot {numbers['overshoot']:+.3f}; M = "
        f"{numbers['constrained_modulus_E']:.3g} E, consolidation half rise "
        f"{numbers['consolidation_half_rise_t0']:.4g} t0")
    result = _result(numbers, settled, t, rise, step, t_diff, s.ramp)
    result["series"]["thickness_change_d"] = swell
    if math.isfinite(numbers["consolidation_diffusion_time_t0"]):
        result["series"]["consolidation_fraction"] = ramped_series_fraction(
            np.asarray(t), numbers["consolidation_diffusion_time_t0"], s.ramp).tolist()
    return result


def _result(numbers: dict, settle: dict, t: list, rise: list, step: float, t_diff: float,
            ramp: float = 0.0) -> dict:
    scalars = {k: finite_or_none(v) for k, v in numbers.items()}
    scalars["settled"] = bool(settle["settled"])
    scalars["settle_top_pressure_excess_E"] = finite_or_none(settle["top_pressure_excess_E"])
    series = ramped_series_fraction(np.asarray(t), t_diff, ramp).tolist() if t_diff > 0 else []
    return {"scalars": scalars, "step_E": step,
            "series": {"time_after_step_t0": t, "top_pressure_rise_E": rise, "series_fraction": series}}


def _run(client: Any, settings: dict, log: Callable[[str], None]) -> dict:
    return pressure_step(client, PressureStepSettings(**settings), log)


register(Protocol("pressure_step", PressureStepSettings, _run))
