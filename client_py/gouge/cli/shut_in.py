"""``python -m gouge shut-in``: the design's headline experiment as one command.

Raise P_inj from a background in steps until a trigger fires (the fault
creeps faster than V, or has dilated by d), return it to the background, and
report whether and when slip stopped (gouge.protocols.shut_in). Every value
may be given in SI with its unit, as in set-load; times are reported since
the injection started, and --out carries the unit of every number.
"""
from __future__ import annotations

import argparse
import json
import math
from pathlib import Path

from gouge import quantities
from gouge.cli.registry import arg, command, connect


def _quantity(kind, field):
    def read(text):
        try:
            return quantities.parse(text, kind, field)
        except ValueError as e:
            raise argparse.ArgumentTypeError(str(e)) from None
    return read


def _trigger(text):
    kind, _, threshold = text.partition(":")
    units = {"velocity_above": "velocity", "dilation_above": "length"}
    if kind not in units or not threshold:
        raise argparse.ArgumentTypeError(
            f"--trigger = {text!r}: allowed velocity_above:V (V in d̄/t0 or e.g. 1mm/s) or "
            "dilation_above:D (D in d̄ or e.g. 0.1mm)")
    return kind, _quantity(units[kind], f"--trigger {kind}")(threshold)


@command("shut-in", "raise P_inj in steps until a trigger, shut in to a background pressure, "
                    "report whether and when slip stops",
         [arg("--background", type=_quantity("stress", "--background"), required=True,
              help="background P_inj, where injection starts and returns [E] or with a unit (2MPa)"),
          arg("--step", type=_quantity("stress", "--step"), required=True,
              help="P_inj increment [E] or with a unit (0.1MPa)"),
          arg("--trigger", type=_trigger, required=True,
              help="velocity_above:V or dilation_above:D (V in d̄/t0 or with a unit, e.g. "
                   "1mm/s; D in d̄ or e.g. 0.1mm)"),
          arg("--tau", type=_quantity("stress", "--tau"),
              help="set tau to this before the injection starts [E] or with a unit (2MPa); "
                   "default: leave it"),
          arg("--hold", type=_quantity("time", "--hold"), default="200",
              help="hold of each pressure step [t0] or with a unit (default 200 t0)"),
          arg("--sample-every", type=_quantity("time", "--sample-every"),
              help="how often the trigger is checked [t0] or with a unit (1ms) (default hold/20)"),
          arg("--arrest-velocity", type=_quantity("velocity", "--arrest-velocity"), default="1e-5",
              help="arrest: mean |V| below this [d̄/t0] or with a unit (default 1e-5, the server's)"),
          arg("--arrest-window", type=_quantity("time", "--arrest-window"), default="50",
              help="... over this window [t0] or with a unit (default 50 t0, the server's)"),
          arg("--max-after", type=_quantity("time", "--max-after"), default="5000",
              help="longest wait for arrest after the shut-in [t0] or with a unit (default 5000)"),
          arg("--max-p-inj", type=_quantity("stress", "--max-p-inj"),
              help="never inject above this [E] or with a unit (default 0.999·sigma_n)"),
          arg("--out", help="also write the whole result (with the sampled series) as JSON here, "
                            "with the unit of every value and their SI sizes")])
def cmd_shut_in(args):
    from gouge.protocols.shut_in import shut_in

    with connect(args) as c:
        info = c.info()
        u = info.units
        if not info.wet:
            raise ValueError(f"shut-in needs a wet scene; {info.scene_name!r} has no pore fluid")
        nd = {name: (getattr(args, name).to_nondimensional(u) if getattr(args, name) is not None
                     else None)
              for name in ("background", "step", "hold", "sample_every", "arrest_velocity",
                           "arrest_window", "max_after", "max_p_inj", "tau")}
        if not nd["step"] > 0:
            raise ValueError(f"--step = {args.step.text}: allowed a positive pressure increment")
        for name in ("hold", "sample_every", "arrest_window", "max_after"):
            if nd[name] is not None and not nd[name] > 0:
                raise ValueError(f"--{name.replace('_', '-')} = {getattr(args, name).text}: "
                                 "allowed a positive duration")
        if nd["tau"] is not None:
            c.set_load(tau=nd["tau"])
        kind, threshold = args.trigger
        res = shut_in(c, background=nd["background"], trigger={kind: threshold.to_nondimensional(u)},
                      step=nd["step"], hold=nd["hold"], max_p_inj=nd["max_p_inj"],
                      sample_every=nd["sample_every"], arrest_velocity=nd["arrest_velocity"],
                      arrest_window=nd["arrest_window"], max_after=nd["max_after"])
    print(summary(res, u))
    if args.out:
        Path(args.out).write_text(json.dumps(with_units(res, u), indent=1, default=float,
                                             ensure_ascii=False))
        print(f"wrote {args.out}")
    return 0 if res.triggered else 1


#: The unit of each value of a ShutInResult (and of its series' columns).
_UNITS = {"background": "E", "trigger_time": "t0", "trigger_p_inj": "E", "arrest_time": "t0",
          "arrest_delay": "t0", "slip_after_shut_in": "d̄", "peak_velocity_after_shut_in": "d̄/t0",
          "steps": "E", "failure_time": "t0", "arrest_velocity": "d̄/t0", "arrest_window": "t0",
          "injection_start": "t0", "triggered": "1", "arrested": "1", "failed_after_shut_in": "1",
          "trigger": "velocity_above [d̄/t0], dilation_above [d̄]"}
_SERIES_UNITS = {"step": "steps", "time": "t0", "tau": "E", "sigma_n": "E", "p_inj": "E", "mu": "1",
                 "velocity": "d̄/t0", "slip": "d̄", "dilation": "d̄", "porosity": "1",
                 "coordination": "1", "thickness": "d̄", "mean_pressure": "E", "top_pressure": "E"}


def with_units(res, units) -> dict:
    """--out's document: the result, the unit of every value, their SI sizes,
    and the times since the injection started in t0 and s."""
    since = {name: res.since_injection(getattr(res, name))
             for name in ("trigger_time", "arrest_time", "failure_time")}
    return {"units": {**_UNITS, "series": {k: v for k, v in _SERIES_UNITS.items()
                                           if k in res.series}},
            "si": {"E": {"Pa": units.stress_pa}, "t0": {"s": units.time_s},
                   "d̄": {"m": units.length_m}, "d̄/t0": {"m/s": units.velocity_m_s}},
            "since_injection_started": {
                name: ({"t0": t, "s": t * units.time_s} if math.isfinite(t) else None)
                for name, t in since.items()},
            **res.to_dict()}


def summary(res, units) -> str:
    """A few lines, every number with its unit (nondimensional and SI)."""
    p = lambda x: quantities.describe(x, "stress", units)  # noqa: E731
    t = lambda x: quantities.describe(x, "time", units)  # noqa: E731
    v = lambda x: quantities.describe(x, "velocity", units)  # noqa: E731
    lines = [f"background P_inj    {p(res.background)}",
             f"pressure steps      {len(res.steps)}"]
    if not res.triggered:
        lines.append(f"trigger {res.trigger} never fired (P_inj reached {p(res.steps[-1])})"
                     if res.steps else f"trigger {res.trigger} never fired")
        return "\n".join(lines)
    since = res.since_injection
    lines += [f"triggered at        {t(since(res.trigger_time))} after the injection started, "
              f"P_inj = {p(res.trigger_p_inj)}",
              f"peak V after        {v(res.peak_velocity_after_shut_in)}",
              f"slip after shut-in  {quantities.describe(res.slip_after_shut_in, 'length', units)}",
              "failure after       " + (f"yes, sustained sliding {t(since(res.failure_time))} "
                                         "after the injection started"
                                        if res.failed_after_shut_in else "no")]
    if res.arrested and math.isfinite(res.arrest_time):
        lines.append(f"arrested            yes, {t(since(res.arrest_time))} after the injection "
                     f"started ({t(res.arrest_delay)} after shut-in; mean |V| < {v(res.arrest_velocity)} "
                     f"over {t(res.arrest_window)})")
    else:
        lines.append("arrested            no, still slipping at the end of the wait")
    return "\n".join(lines)
