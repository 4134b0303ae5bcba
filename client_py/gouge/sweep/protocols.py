"""What a sweep runs on each case: a named protocol and its settings.

Built in: ``loop`` (hysteresis loop, setup A or B: gouge.experiments),
``steady_shear`` (steady sliding at a list of tau/sigma_n'), ``shut_in``
(raise P_inj until a trigger, shut in, watch for arrest: gouge.protocols),
``injection_control`` (an injection plan under a traffic light or a
slip-rate ceiling, or none: gouge.injection_control),
``injection_control_family`` (several of those controllers branching from
one shared run where the first of them acts), ``pressure_step`` (a P_inj
step on a layer at rest against the series solution: gouge.pressure_step),
and ``function`` ("module:function" called as f(client, **settings)).

A protocol is a plain function of a live client and returns a dict whose
``scalars`` (numbers, units in the keys) become the columns of cases.csv;
everything else lands in results.json as it is. It must take its decisions
from the simulated state only (the replies it gets), never from wall time:
that is what lets an interrupted case be replayed up to its checkpoint and
continued (gouge.sweep.journal).
"""
from __future__ import annotations

import dataclasses
import importlib
import math
from typing import Any, Callable, Dict, List, Optional

import numpy as np

from gouge import experiments
from gouge import protocols as gp
from gouge.analysis import finite_or_none
from gouge.pressure_step import PressureStepSettings, pressure_step
from gouge.injection_control import (CONTROLLERS, VARIANT_FIELDS, InjectionControlSettings, injection_control,
                                     injection_control_family)


@dataclasses.dataclass(frozen=True)
class ProtocolSpec:
    name: str
    settings: Dict[str, Any]
    function: Optional[str] = None  # "module:function" for name == "function"

    def to_json(self) -> dict:
        out = {"name": self.name, "settings": self.settings}
        if self.function:
            out["function"] = self.function
        return out


@dataclasses.dataclass
class SteadyShearSettings:
    """tau_over_sigma_n: the list of tau/sigma_n' held in turn [-]; each held
    ``hold`` [t0], the last ``window`` [t0] averaged, sampled every
    ``sample_every`` [t0]; p_inj_over_sigma_n: P_inj/sigma_n [-] of a wet
    scene (None: leave it)."""
    tau_over_sigma_n: list = dataclasses.field(default_factory=list)
    hold: float = 2000.0
    window: float = 1000.0
    sample_every: float = 50.0
    p_inj_over_sigma_n: Optional[float] = None


@dataclasses.dataclass
class ShutInSettings:
    """P_inj raised from background_over_sigma_n·sigma_n in steps of
    step_over_sigma_n·sigma_n, each held ``hold`` [t0], until ``trigger``
    ({"velocity_above": V [d̄/t0]} or {"dilation_above": d [d̄]}); then back
    to the background and run up to ``max_after`` [t0]; arrest = mean V over
    ``arrest_window`` [t0] below ``arrest_velocity`` [d̄/t0]. tau_over_sigma_n
    sets tau first (None: leave it)."""
    trigger: dict = dataclasses.field(default_factory=lambda: {"velocity_above": 1e-3})
    background_over_sigma_n: float = 0.2
    step_over_sigma_n: float = 0.01
    tau_over_sigma_n: Optional[float] = 0.2
    hold: float = 2000.0
    sample_every: float = 50.0
    arrest_velocity: float = 2e-5
    arrest_window: float = 500.0
    max_after: float = 10000.0


_SETTINGS = {"loop": experiments.LoopSettings, "steady_shear": SteadyShearSettings,
             "shut_in": ShutInSettings, "injection_control": InjectionControlSettings,
             "pressure_step": PressureStepSettings}
NAMES = (*_SETTINGS, "injection_control_family", "function")


def _check_family(settings: dict, error: Callable) -> None:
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


def variant_label(variant: dict) -> str:
    """A family member's name in the scalars: its controller and what it sets,
    e.g. "traffic_light,red_velocity=0.0001,reaction_time=1000"."""
    return ",".join([variant.get("controller", "traffic_light"),
                     *(f"{k}={variant[k]:g}" for k in VARIANT_FIELDS[1:] if k in variant)])


def check_settings(name: str, settings: dict, error: Callable) -> None:
    """Refuses (with ``error(key, value, allowed)``) a setting ``name``'s protocol does not have or
    a value of the wrong kind."""
    if name == "injection_control_family":
        return _check_family(settings, error)
    cls = _SETTINGS[name]
    fields = {f.name: f for f in dataclasses.fields(cls)}
    defaults = cls()
    for key, value in settings.items():
        where = f"protocol.settings.{key}"
        if key not in fields:
            raise error(where, value, f"unknown setting of '{name}'; allowed: " + ", ".join(fields))
        default = getattr(defaults, key)
        if isinstance(default, str):
            ok = isinstance(value, str)
        elif isinstance(default, list):
            ok = (isinstance(value, list) and value and all(
                isinstance(v, (int, float)) and not isinstance(v, bool) and math.isfinite(v)
                for v in value))
        elif isinstance(default, dict):
            ok = isinstance(value, dict) and value
        elif isinstance(default, bool):
            ok = isinstance(value, bool)
        elif isinstance(default, int):
            ok = isinstance(value, int) and not isinstance(value, bool) and value >= 0
        else:  # float or optional float
            ok = (isinstance(value, (int, float)) and not isinstance(value, bool)
                  and math.isfinite(value) and value >= 0)
        if not ok:
            kind = type(default).__name__ if default is not None else "float"
            raise error(where, value, f"a {'non-empty ' if kind in ('list', 'dict') else ''}"
                                      f"{'non-negative ' if kind in ('int', 'float') else ''}{kind}")
    if name == "loop" and settings.get("setup") not in ("A", "B"):
        raise error("protocol.settings.setup", settings.get("setup"), "'A' (tau stepped) or 'B' (P_inj stepped)")
    if name == "steady_shear" and not settings.get("tau_over_sigma_n"):
        raise error("protocol.settings.tau_over_sigma_n", settings.get("tau_over_sigma_n"),
                    "required: a non-empty list of tau/sigma_n' [-]")
    if name == "injection_control" and settings.get("controller", "traffic_light") not in CONTROLLERS:
        raise error("protocol.settings.controller", settings.get("controller"), "one of " + ", ".join(CONTROLLERS))
    if name == "shut_in" and "trigger" in settings and not set(settings["trigger"]) <= {
            "velocity_above", "dilation_above"}:
        raise error("protocol.settings.trigger", settings["trigger"],
                    "{'velocity_above': V [d̄/t0]} and/or {'dilation_above': d [d̄]}")


def resolve_function(path: str) -> Callable:
    """The callable named by "module:function" (ValueError if there is none)."""
    module_name, _, attribute = path.partition(":")
    if not module_name or not attribute:
        raise ValueError("give it as 'module:function'")
    try:
        module = importlib.import_module(module_name)
    except ImportError as e:
        raise ValueError(f"module '{module_name}' cannot be imported ({e})") from None
    function = getattr(module, attribute, None)
    if not callable(function):
        raise ValueError(f"module '{module_name}' has no function '{attribute}'")
    return function


def parse_protocol(document: Any, error: Callable) -> ProtocolSpec:
    """A ProtocolSpec from the spec's "protocol" object; ``error(key, value,
    allowed)`` builds the exception raised for a mistake."""
    if not isinstance(document, dict):
        raise error("protocol", document, "an object with 'name' and 'settings'")
    for key in document:
        if key not in ("name", "settings", "function"):
            raise error(f"protocol.{key}", document[key], "unknown key; allowed here: name, settings, function")
    name = document.get("name")
    if name not in NAMES:
        raise error("protocol.name", name, "one of " + ", ".join(NAMES))
    settings = document.get("settings", {})
    if not isinstance(settings, dict):
        raise error("protocol.settings", settings, "an object of settings")
    function = document.get("function")
    if name == "function":
        if not isinstance(function, str):
            raise error("protocol.function", function, "'module:function', a function taking a live client")
        try:
            resolve_function(function)
        except ValueError as e:
            raise error("protocol.function", function, str(e)) from None
    elif function is not None:
        raise error("protocol.function", function, "only with protocol.name 'function'")
    else:
        check_settings(name, settings, error)
    return ProtocolSpec(name, dict(settings), function)


# ---------------------------------------------------------------- running

def _per_cycle(scalars: dict, key: str, values: List[Any]) -> None:
    """Cycle 0 as ``key``, later cycles as ``key_cN``."""
    for c, v in enumerate(values):
        scalars[key if c == 0 else f"{key}_c{c}"] = finite_or_none(v)


def run_loop(client: Any, settings: dict, log: Callable[[str], None]) -> dict:
    s = experiments.LoopSettings(**settings)
    info = client.info()
    client.set_stream(record_every=s.record_every, profile_every=s.profile_every,
                      profile_bins=s.profile_bins)
    settled = experiments.settle(client, s)
    log(f"settled at the starting loads: {settled}")
    result = experiments.run_loop(experiments.ProgressClient(client, log, s.window), s)
    results = experiments.analyse(result, s, info)
    results["settling"] = settled
    results["scalars"] = loop_scalars(results)
    return results


def loop_scalars(results: dict) -> Dict[str, Any]:
    """The scalars of a loop case, from its results.json content alone (so
    they can be scored again with a newer analysis: ``sweep tables --rescore``)."""
    scalars: Dict[str, Any] = {}
    _per_cycle(scalars, "mu_static", results["mu_static"])
    _per_cycle(scalars, "mu_kinetic", results["mu_kinetic"])
    _per_cycle(scalars, "delta_mu", results["delta_mu"])
    _per_cycle(scalars, "mu_arrest", results["mu_arrest"])
    fit = results.get("branch3_fit") or {}
    scalars["branch3_mu_kinetic"] = finite_or_none(fit.get("mu_kinetic"))
    scalars["branch3_lambda_t0"] = finite_or_none(fit.get("lambda_t0"))
    fail = results.get("failure", {})
    scalars["failed"] = float(bool(fail.get("failed")))
    scalars["failure_delay_t0"] = finite_or_none(fail.get("failure_delay_t0"))
    scalars["events_in_delay"] = fail.get("events_in_delay")
    scalars["slip_events_before_failure"] = len(fail.get("slip_events_before_failure", []))
    scalars["dilation_before_failure_d"] = finite_or_none(fail.get("dilation_before_failure_from_loop_start_d"))
    transient = [t for t in results.get("transients", []) if t.get("label", "").startswith("failure")]
    scalars["failure_transient_lambda_t0"] = (finite_or_none(transient[0]["lambda_t0"])
                                              if transient and transient[0].get("resolved") else None)
    settling = results["settling"]
    scalars["settle_slip_d"] = finite_or_none(settling["settle_slip_d"])
    scalars["settle_time_t0"] = finite_or_none(settling.get("settle_time_t0"))
    scalars["settle_top_pressure_excess_E"] = finite_or_none(settling.get("top_pressure_excess_E"))
    scalars.update(_state_along_loop(results["steps"]))
    return scalars


#: Protocols whose scalars can be computed again from results.json.
RESCORERS = {"loop": loop_scalars}


def _state_along_loop(steps: List[dict]) -> Dict[str, Any]:
    """Porosity and coordination of the first cycle at three places of the
    loop: the last static step before failure, the failure step, and the
    sliding steps on the way down (their mean): the porosity and Z loops as
    numbers an ensemble can average."""
    first = [s for s in steps if s["cycle"] == 0]
    static = [s for s in first if s["phase"] == "up" and s["branch"] == 1]
    failure = [s for s in first if s["branch"] == 2]
    sliding = [s for s in first if s["branch"] == 3]
    out: Dict[str, Any] = {}
    for name, group in (("before_failure", static[-1:]), ("failure_step", failure[:1]),
                        ("sliding_down", sliding)):
        for key in ("porosity", "coordination"):
            values = [s[key] for s in group if s[key] is not None]
            out[f"{key}_{name}"] = float(np.mean(values)) if values else None
    return out


def run_steady_shear(client: Any, settings: dict, log: Callable[[str], None]) -> dict:
    s = SteadyShearSettings(**settings)
    q = client.query()
    sigma_n = float(q.sigma_n)
    if s.p_inj_over_sigma_n is not None:
        client.set_load(p_inj=s.p_inj_over_sigma_n * sigma_n)
    rows, scalars = [], {}
    info = client.info()
    if info.wet:
        # What Info says of the fluid model for this layer, before the shear:
        # the x-axis on which the models' errors are read.
        scalars["diffusion_over_momentum"] = finite_or_none(info.diffusion_over_momentum)
    for f in s.tau_over_sigma_n:
        p_inj = float(client.query().p_inj)
        client.set_load(tau=f * (sigma_n - p_inj))
        series = []
        t_start = float(client.query().time)
        while True:
            client.run(duration=s.sample_every, timeout=None)
            q = client.query()
            series.append([q.time, q.slip, q.velocity, q.porosity, q.coordination, q.mu, q.dilation])
            if q.time - t_start + 1e-12 >= s.hold:
                break
        a = np.asarray(series)
        tail = a[:, 0] >= a[-1, 0] - s.window
        v = gp.window_mean_velocity(a[:, 0], a[:, 2], a[:, 1], a[-1, 0] - s.window, a[-1, 0])
        row = {"tau_over_sigma_eff": f, "velocity_d_per_t0": v,
               "porosity": float(np.mean(a[tail, 3])), "coordination": float(np.mean(a[tail, 4])),
               "mu": float(np.mean(a[tail, 5])), "dilation_d": float(a[-1, 6])}
        log(f"tau/sigma_n' = {f:g}: V = {v:.4g} d̄/t0, porosity {row['porosity']:.4f}")
        rows.append(row)
        for key, value in row.items():
            if key != "tau_over_sigma_eff":
                scalars[f"{key}_at_{f:g}"] = finite_or_none(value)
    return {"steps": rows, "scalars": scalars}


def run_shut_in(client: Any, settings: dict, log: Callable[[str], None]) -> dict:
    s = ShutInSettings(**settings)
    sigma_n = float(client.query().sigma_n)
    if s.tau_over_sigma_n is not None:
        client.set_load(tau=s.tau_over_sigma_n * sigma_n)
    r = gp.shut_in(client, background=s.background_over_sigma_n * sigma_n, trigger=s.trigger,
                   step=s.step_over_sigma_n * sigma_n, hold=s.hold, sample_every=s.sample_every,
                   arrest_velocity=s.arrest_velocity, arrest_window=s.arrest_window,
                   max_after=s.max_after)
    log(f"triggered {r.triggered} at p_inj = {r.trigger_p_inj:.4g} E; arrested {r.arrested}")
    out = r.to_dict()
    out["scalars"] = {"triggered": float(r.triggered), "trigger_time_t0": finite_or_none(r.trigger_time),
                      "trigger_p_inj_E": finite_or_none(r.trigger_p_inj),
                      "trigger_p_inj_over_sigma_n": finite_or_none(r.trigger_p_inj / sigma_n),
                      "arrested": float(r.arrested), "arrest_delay_t0": finite_or_none(r.arrest_delay),
                      "slip_after_shut_in_d": finite_or_none(r.slip_after_shut_in),
                      "peak_velocity_after_shut_in_d_per_t0": finite_or_none(r.peak_velocity_after_shut_in)}
    return out


def run_injection_control(client: Any, settings: dict, log: Callable[[str], None]) -> dict:
    r = injection_control(client, InjectionControlSettings(**settings))
    log(f"{r.controller}: triggered {r.triggered} at p_inj = {r.trigger_p_inj:.4g} E, "
        f"arrested {r.arrested}, failed {r.failed}, slip after trigger {r.slip_after_trigger:.4g} d̄")
    out = r.to_dict()
    out["scalars"] = r.scalars()
    return out


def run_injection_control_family(client: Any, settings: dict, log: Callable[[str], None]) -> dict:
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


def run_pressure_step(client: Any, settings: dict, log: Callable[[str], None]) -> dict:
    return pressure_step(client, PressureStepSettings(**settings), log)


def run_function(client: Any, spec: ProtocolSpec, log: Callable[[str], None]) -> dict:
    out = resolve_function(spec.function)(client, **spec.settings)
    if not isinstance(out, dict):
        raise TypeError(f"{spec.function} returned {type(out).__name__}, not a dict of results")
    if "scalars" not in out:
        out = dict(out, scalars={k: v for k, v in out.items()
                                 if isinstance(v, (int, float)) and not isinstance(v, bool)})
    return out


def run_protocol(client: Any, spec: ProtocolSpec, log: Callable[[str], None]) -> dict:
    """Runs ``spec`` on a live client; returns the results dict (with "scalars")."""
    if spec.name == "function":
        return run_function(client, spec, log)
    runner = {"loop": run_loop, "steady_shear": run_steady_shear, "shut_in": run_shut_in,
              "injection_control": run_injection_control,
              "injection_control_family": run_injection_control_family,
              "pressure_step": run_pressure_step}[spec.name]
    return runner(client, spec.settings, log)
