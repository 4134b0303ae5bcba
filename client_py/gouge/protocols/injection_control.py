"""Closed-loop injection: does cutting the pressure when the fault starts to
creep stop it, and how much does it slip first?

An operator's plan raises P_inj in a staircase from a background (setup B's
start: tau = 0.2·sigma_n, P_inj = 0.2·sigma_n) until something happens. A
controller watches the slip rate V every ``sample_every`` [t0]:

* ``none``: no action; the staircase goes on (the reference case);
* ``traffic_light``: amber (V ≥ amber_velocity) holds the pressure, red
  (V ≥ red_velocity) shuts in — P_inj back to the background — after a
  reaction time, and it stays shut in;
* ``ceiling``: a slip-rate ceiling; V > red_velocity lowers P_inj by one
  drop (not below the background) after the reaction time, otherwise the
  staircase goes on.

The trigger is the first sample with V ≥ red_velocity, whatever the
controller (so "no action" has a trigger time too and the outcomes compare
like with like). After it, the run goes on for ``observe_after`` [t0], or
until it has failed (every sample above ``failure_velocity`` for
``failure_window``, then one more window), or — shut in by the traffic
light — until it has arrested (mean |V| over ``arrest_window`` below
``arrest_velocity``) and stayed so for one more window. The ceiling keeps
injecting, so it is watched for the whole ``observe_after``.

Units nondimensional: stresses E, times t0, velocities d̄/t0, slip d̄.
Decisions depend on the replies only, so a run is deterministic and a sweep
case of it is resumable.
"""
from __future__ import annotations

import copy
import dataclasses
import math
from typing import Any, Callable, Dict, List, Optional

import numpy as np

from gouge.analysis.windows import QuietWindowWatch, SustainedSlidingWatch, arrest_time, failure_time
from gouge.protocols.registry import ErrorFactory, Protocol, check_settings, register
from gouge.protocols.sampling import Series
from gouge.protocols.settle import Rest, wait_for_rest
from gouge.records import JsonRecord, finite_or_none

CONTROLLERS = ("none", "traffic_light", "ceiling")
#: What the run keeps of each sample (its result's ``series``).
SERIES = ("time", "velocity", "slip", "p_inj", "top_pressure", "mean_pressure", "dilation")


@dataclasses.dataclass
class InjectionControlSettings:
    """See the module docstring. Fractions of sigma_n [-]; velocities [d̄/t0];
    times [t0]."""
    controller: str = "traffic_light"
    tau_over_sigma_n: float = 0.2
    background_over_sigma_n: float = 0.2
    step_over_sigma_n: float = 0.01
    hold: float = 4000.0
    sample_every: float = 50.0
    amber_velocity: float = 3e-5
    red_velocity: float = 1e-4
    reaction_time: float = 0.0
    drop_over_sigma_n: float = 0.01
    settle_max: float = 10000.0
    settle_pressure_over_sigma_n: float = 0.002
    observe_after: float = 20000.0
    arrest_velocity: float = 2e-5
    arrest_window: float = 1500.0
    failure_velocity: float = 1e-3
    failure_window: float = 1500.0
    max_p_inj_over_sigma_n: float = 0.9


@dataclasses.dataclass
class InjectionControlResult(JsonRecord):
    """Times [t0], pressures [E], velocities [d̄/t0], slip [d̄]; NaN where a
    moment never came. ``actions``: the loads the controller set, with when."""
    controller: str
    settled: bool
    settle_time: float             # from the starting loads to rest (or settle_max)
    triggered: bool
    trigger_time: float
    trigger_p_inj: float
    action_time: float
    arrested: bool
    arrest_time: float
    time_to_arrest: float          # arrest_time − trigger_time
    failed: bool
    failure_time: float
    slip_after_trigger: float
    peak_velocity_after_trigger: float
    top_pressure_at_trigger: float
    top_pressure_min_after_trigger: float
    actions: List[dict]
    series: Dict[str, np.ndarray]

    def scalars(self) -> dict:
        return {"settled": float(self.settled), "settle_time_t0": finite_or_none(self.settle_time),
                "triggered": float(self.triggered), "trigger_time_t0": finite_or_none(self.trigger_time),
                "trigger_p_inj_E": finite_or_none(self.trigger_p_inj),
                "arrested": float(self.arrested), "time_to_arrest_t0": finite_or_none(self.time_to_arrest),
                "failed": float(self.failed),
                "slip_after_trigger_d": finite_or_none(self.slip_after_trigger),
                "peak_velocity_after_trigger_d_per_t0": finite_or_none(self.peak_velocity_after_trigger),
                "top_pressure_at_trigger_E": finite_or_none(self.top_pressure_at_trigger),
                "top_pressure_min_after_trigger_E": finite_or_none(self.top_pressure_min_after_trigger),
                "actions": len(self.actions)}


def _arrest_time(s: InjectionControlSettings, run: Series, after: float) -> float:
    """End of the first window after ``after`` whose mean |V| is below arrest_velocity."""
    a = run.arrays()
    return arrest_time(a["time"], a["velocity"], a["slip"], after, s.arrest_velocity, s.arrest_window)


def _failure_time(s: InjectionControlSettings, run: Series, after: float) -> float:
    """End of the first stretch after ``after`` of samples all above
    failure_velocity that spans failure_window (sustained sliding)."""
    a = run.arrays()
    return failure_time(a["time"], a["velocity"], after, s.failure_velocity, s.failure_window)


def _settle(client: Any, s: InjectionControlSettings, sigma_n: float, run: Series) -> bool:
    """Starting loads, then rest: mean |V| over arrest_window below
    arrest_velocity, and the top-wall pore pressure within
    settle_pressure_over_sigma_n·sigma_n of the background over that window
    (a fresh packing of low permeability compacts and pressurises its own
    fluid for a long time; with no background there is nothing to compare
    with, and a dry layer has no pore pressure and passes)."""
    client.set_load(tau=s.tau_over_sigma_n * sigma_n, p_inj=s.background_over_sigma_n * sigma_n)
    t0 = float(client.query().time)
    rest = Rest(s.sample_every, s.arrest_window, s.arrest_velocity, judge_after=s.arrest_window,
                give_up_after=s.settle_max,
                pressure_over_sigma_n=s.settle_pressure_over_sigma_n if s.background_over_sigma_n else None)
    return wait_for_rest(client, rest, run, since=t0, sigma_n=sigma_n)


def _decide(s: InjectionControlSettings, q: Any, shut: bool, background: float, step: float
            ) -> tuple[Optional[dict], bool]:
    """The controller's answer to one sample: loads to set after the reaction
    time (or None), and whether the plan is held at this sample."""
    red, amber = q.velocity >= s.red_velocity, q.velocity >= s.amber_velocity
    if s.controller == "traffic_light":
        if red and not shut:
            return {"p_inj": background}, True
        return None, shut or amber
    if s.controller == "ceiling" and red:
        if q.p_inj > background:
            return {"p_inj": max(background, q.p_inj - s.drop_over_sigma_n / s.step_over_sigma_n * step)}, True
        return None, True
    return None, False


def _checked(settings: Optional[InjectionControlSettings], changes: dict) -> InjectionControlSettings:
    s = dataclasses.replace(settings or InjectionControlSettings(), **changes)
    if s.controller not in CONTROLLERS:
        raise ValueError(f"controller = {s.controller!r}: allowed {', '.join(CONTROLLERS)}")
    if not (s.sample_every > 0 and s.red_velocity > s.amber_velocity >= 0 and s.reaction_time >= 0
            and s.step_over_sigma_n > 0):
        raise ValueError("need sample_every > 0, red_velocity > amber_velocity ≥ 0, reaction_time ≥ 0, "
                         "step_over_sigma_n > 0")
    return s


class _Experiment:
    """One closed-loop injection run, sample by sample: ``advance`` runs to
    the next sample, ``act`` applies a controller's settings to it and says
    whether the run is over. Between the two, the state (server and this
    object) is where a family of controllers can branch."""

    def __init__(self, client: Any, s: InjectionControlSettings):
        self.client = client
        self.sigma_n = float(client.query().sigma_n)
        self.background = s.background_over_sigma_n * self.sigma_n
        self.step = s.step_over_sigma_n * self.sigma_n
        self.p_cap = s.max_p_inj_over_sigma_n * self.sigma_n
        self.run = Series(SERIES)
        t_begin = float(client.query().time)
        self.settled = _settle(client, s, self.sigma_n, self.run)
        self.settle_time = float(client.query().time) - t_begin
        client.set_load(p_inj=min(self.p_cap, self.background + self.step))  # the plan's first step
        self.q = client.query()
        self.t_step = self.q.time
        self.trigger = self.action = math.nan
        self.trigger_p = self.p_top = math.nan
        self.shut = False
        self.pending: Optional[tuple] = None  # (time it takes effect [t0], loads [E])
        self.actions: List[dict] = []
        # The arrest and failure watches, by what they watch for: each reads
        # only the samples that came since it last looked.
        self.watches: dict = {}

    def _watch(self, kind: type, *rule: float) -> Any:
        return self.watches.setdefault((kind.__name__, *rule), kind(*rule))

    def advance(self, s: InjectionControlSettings) -> None:
        q, pending = self.q, self.pending
        chunk = s.sample_every if pending is None else max(min(s.sample_every, pending[0] - q.time), 1e-6)
        self.client.run(duration=chunk)
        self.q = self.client.query()
        self.run.add(self.q)

    def act(self, s: InjectionControlSettings) -> bool:
        """The controller `s` on the sample just taken; True when the run is over."""
        client, q = self.client, self.q
        t = q.time
        if math.isnan(self.trigger) and q.velocity >= s.red_velocity:
            self.trigger, self.trigger_p, self.p_top = t, q.p_inj, q.top_pressure
        loads, held = _decide(s, q, self.shut, self.background, self.step)
        if loads is not None and self.pending is None:
            self.pending = (t + s.reaction_time, loads)
            self.shut = self.shut or s.controller == "traffic_light"
        if self.pending is not None and t + 1e-9 >= self.pending[0]:  # due now (or no reaction time)
            client.set_load(**self.pending[1])
            self.actions.append({"time_t0": t, "loads_E": self.pending[1]})
            self.action = t if math.isnan(self.action) else self.action
            self.pending = None
            q = self.q = client.query()
        if (self.pending is None and not held and t - self.t_step + 1e-9 >= s.hold
                and q.p_inj + self.step <= self.p_cap + 1e-15):
            client.set_load(p_inj=q.p_inj + self.step)
            self.t_step = t
        if math.isfinite(self.trigger):
            ref = self.action if math.isfinite(self.action) else self.trigger
            a = self.run.arrays()
            arrest = self._watch(QuietWindowWatch, ref, s.arrest_velocity, s.arrest_window).update(
                a["time"], a["velocity"], a["slip"])
            failure = self._watch(SustainedSlidingWatch, self.trigger, s.failure_velocity, s.failure_window).update(
                a["time"], a["velocity"])
            return (t >= self.trigger + s.observe_after
                    or (s.controller == "traffic_light" and self.pending is None and math.isfinite(arrest)
                        and t >= arrest + s.arrest_window)
                    or (math.isfinite(failure) and t >= failure + s.failure_window))
        # the plan ran out and the layer never crept
        return q.p_inj + self.step > self.p_cap + 1e-15 and t - self.t_step >= s.hold + s.observe_after

    def outcome(self, s: InjectionControlSettings) -> InjectionControlResult:
        return _outcome(s, self.run, self.settled, self.settle_time, self.trigger, self.trigger_p,
                        self.p_top, self.action, self.actions)


def injection_control(client: Any, settings: Optional[InjectionControlSettings] = None,
                      **changes: Any) -> InjectionControlResult:
    """Runs the closed-loop injection experiment on ``client`` (settings: an
    InjectionControlSettings, or its fields as keywords)."""
    s = _checked(settings, changes)
    experiment = _Experiment(client, s)
    while True:
        experiment.advance(s)
        if experiment.act(s):
            return experiment.outcome(s)


#: What may differ between the members of a family: the controller and its
#: thresholds. Everything else (loads, plan, windows) is the shared run's.
VARIANT_FIELDS = ("controller", "amber_velocity", "red_velocity", "reaction_time", "drop_over_sigma_n")


def _first_difference_velocity(s: InjectionControlSettings) -> float:
    """The lowest V [d̄/t0] at which controller `s` does anything a run
    without action would not: the traffic light holds the plan at amber;
    every controller (and the trigger time of "none") starts at red."""
    return min(s.amber_velocity, s.red_velocity) if s.controller == "traffic_light" else s.red_velocity


def injection_control_family(client: Any, settings: InjectionControlSettings, variants: List[dict],
                             branch_checkpoint: str = "branch.state") -> dict:
    """Several controllers on one packing, sharing the run up to the branch
    point: the first sample at which any of them would act differently from
    the others (V reaching the lowest amber or red velocity among them). The
    server state there is checkpointed to ``branch_checkpoint`` (in its data
    directory) and each variant restores it and goes on alone, so each
    result is the one a run of that controller alone would give — bit for
    bit, since the checkpoint is exact — for the price of one shared run.
    ``variants``: dicts of VARIANT_FIELDS. Returns {"branch_time_t0",
    "branch_state_hash", "variants": [{"settings", "result"}]}."""
    if not variants:
        raise ValueError("variants: allowed a non-empty list of controller settings")
    members = []
    for v in variants:
        extra = sorted(set(v) - set(VARIANT_FIELDS))
        if extra:
            raise ValueError(f"variant {v}: {', '.join(extra)} cannot differ between variants "
                             f"(allowed: {', '.join(VARIANT_FIELDS)})")
        members.append(_checked(settings, dict(v)))
    shared = members[0]
    branch_velocity = min(_first_difference_velocity(m) for m in members)
    experiment = _Experiment(client, shared)
    while True:
        experiment.advance(shared)
        if experiment.q.velocity >= branch_velocity:
            break
        if experiment.act(shared):  # the plan ran out before any controller had to act
            return {"branch_time_t0": None, "branch_state_hash": None,
                    "variants": [{"settings": dataclasses.asdict(m), "result": experiment.outcome(m)}
                                 for m in members]}
    branch_hash = client.checkpoint(branch_checkpoint)
    at_branch = copy.deepcopy({k: v for k, v in vars(experiment).items() if k != "client"})
    out = []
    for m in members:
        client.restore(branch_checkpoint)
        vars(experiment).update(copy.deepcopy(at_branch))
        while not experiment.act(m):
            experiment.advance(m)
        out.append({"settings": dataclasses.asdict(m), "result": experiment.outcome(m)})
    return {"branch_time_t0": float(at_branch["q"].time), "branch_state_hash": branch_hash, "variants": out}


def _outcome(s, run, settled, settle_time, trigger, trigger_p, p_top, action, actions) -> InjectionControlResult:
    """Arrested: a quiet window after the action (or, with no action, after
    the trigger) with no sustained sliding after it. Failed: sustained
    sliding at any time after the trigger, even if it stopped later."""
    a = run.arrays()
    triggered = math.isfinite(trigger)
    ref = action if math.isfinite(action) else trigger
    arrest = _arrest_time(s, run, ref) if triggered else math.nan
    arrested = math.isfinite(arrest) and math.isnan(_failure_time(s, run, arrest))
    failure = _failure_time(s, run, trigger) if triggered else math.nan
    after = a["time"] >= trigger if triggered else np.zeros(len(a["time"]), bool)
    end = arrest if arrested else float(a["time"][-1])
    slip = (float(np.interp(end, a["time"], a["slip"]) - np.interp(trigger, a["time"], a["slip"]))
            if triggered else math.nan)
    return InjectionControlResult(
        controller=s.controller, settled=settled, settle_time=settle_time, triggered=triggered, trigger_time=trigger,
        trigger_p_inj=trigger_p, action_time=action, arrested=bool(arrested),
        arrest_time=arrest if arrested else math.nan,
        time_to_arrest=(arrest - trigger) if arrested else math.nan,
        failed=math.isfinite(failure), failure_time=failure, slip_after_trigger=slip,
        peak_velocity_after_trigger=float(np.max(a["velocity"][after])) if np.any(after) else math.nan,
        top_pressure_at_trigger=p_top,
        top_pressure_min_after_trigger=float(np.min(a["top_pressure"][after])) if np.any(after) else math.nan,
        actions=actions, series=a)


# ---------------------------------------------------------------- as sweep protocols

def variant_label(variant: dict) -> str:
    """A family member's name in the scalars: its controller and what it sets,
    e.g. "traffic_light,red_velocity=0.0001,reaction_time=1000"."""
    return ",".join([variant.get("controller", "traffic_light"),
                     *(f"{k}={variant[k]:g}" for k in VARIANT_FIELDS[1:] if k in variant)])


def _run(client: Any, settings: dict, log: Callable[[str], None]) -> dict:
    r = injection_control(client, InjectionControlSettings(**settings))
    log(f"{r.controller}: triggered {r.triggered} at p_inj = {r.trigger_p_inj:.4g} E, "
        f"arrested {r.arrested}, failed {r.failed}, slip after trigger {r.slip_after_trigger:.4g} d̄")
    out = r.to_dict()
    out["scalars"] = r.scalars()
    return out


def _run_family(client: Any, settings: dict, log: Callable[[str], None]) -> dict:
    shared = InjectionControlSettings(**{k: v for k, v in settings.items() if k != "variants"})
    family = injection_control_family(client, shared, settings["variants"])
    log(f"branched at t = {family['branch_time_t0']} t0 into {len(family['variants'])} controllers")
    members, scalars = [], {}
    for variant, member in zip(settings["variants"], family["variants"]):
        r, label = member["result"], variant_label(variant)
        log(f"{label}: triggered {r.triggered}, arrested {r.arrested}, failed {r.failed}, "
            f"slip after trigger {r.slip_after_trigger:.4g} d̄")
        members.append({"label": label, "variant": variant, "result": r.to_dict()})
        scalars.update({f"{label}:{k}": v for k, v in r.scalars().items()})
    scalars["branch_time_t0"] = finite_or_none(family["branch_time_t0"])
    return {"branch_time_t0": family["branch_time_t0"], "branch_state_hash": family["branch_state_hash"],
            "variants": members, "scalars": scalars}


def _check(settings: dict, error: ErrorFactory) -> None:
    if settings.get("controller", "traffic_light") not in CONTROLLERS:
        raise error("protocol.settings.controller", settings.get("controller"), "one of " + ", ".join(CONTROLLERS))


def _check_family(settings: dict, error: ErrorFactory) -> None:
    """injection_control's settings for the shared run, and ``variants``: a
    list of the controller settings (VARIANT_FIELDS) that branch from it."""
    variants = settings.get("variants")
    allowed = "a non-empty list of controller settings with keys among " + ", ".join(VARIANT_FIELDS)
    if not isinstance(variants, list) or not variants:
        raise error("protocol.settings.variants", variants, allowed)
    for i, variant in enumerate(variants):
        if not isinstance(variant, dict) or not variant:
            raise error(f"protocol.settings.variants[{i}]", variant, allowed)
        for key, value in variant.items():
            if key not in VARIANT_FIELDS:
                raise error(f"protocol.settings.variants[{i}].{key}", value,
                            "one of " + ", ".join(VARIANT_FIELDS) + " (the rest is shared: set it beside variants)")
        check_settings("injection_control", variant, error)
    if len({variant_label(v) for v in variants}) != len(variants):
        raise error("protocol.settings.variants", variants, "variants that differ from each other")
    check_settings("injection_control", {k: v for k, v in settings.items() if k != "variants"}, error)


register(Protocol("injection_control", InjectionControlSettings, _run, check=_check))
register(Protocol("injection_control_family", None, _run_family, check=_check_family))
