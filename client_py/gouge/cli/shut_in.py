"""``python -m gouge shut-in``: the design's headline experiment as one command.

Raise P_inj from a background in steps until a trigger fires (the fault
creeps faster than V, or has dilated by d), return it to the background, and
report whether and when slip stopped (gouge.protocols.shut_in).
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
              help="velocity_above:V or dilation_above:D"),
          arg("--hold", type=_quantity("time", "--hold"), default="200",
              help="hold of each pressure step [t0] or with a unit (default 200 t0)"),
          arg("--sample-every", type=_quantity("time", "--sample-every"),
              help="how often the trigger is checked [t0] (default hold/20)"),
          arg("--arrest-velocity", type=_quantity("velocity", "--arrest-velocity"), default="1e-5",
              help="arrest: mean |V| below this [d̄/t0] or with a unit (default 1e-5, the server's)"),
          arg("--arrest-window", type=_quantity("time", "--arrest-window"), default="50",
              help="... over this window [t0] or with a unit (default 50 t0, the server's)"),
          arg("--max-after", type=_quantity("time", "--max-after"), default="5000",
              help="longest wait for arrest after the shut-in [t0] (default 5000)"),
          arg("--max-p-inj", type=_quantity("stress", "--max-p-inj"),
              help="never inject above this [E] (default 0.999·sigma_n)"),
          arg("--out", help="also write the whole result (with the sampled series) as JSON here")])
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
                           "arrest_window", "max_after", "max_p_inj")}
        if not nd["step"] > 0:
            raise ValueError(f"--step = {args.step.text}: allowed a positive pressure increment")
        kind, threshold = args.trigger
        res = shut_in(c, background=nd["background"], trigger={kind: threshold.to_nondimensional(u)},
                      step=nd["step"], hold=nd["hold"], max_p_inj=nd["max_p_inj"],
                      sample_every=nd["sample_every"], arrest_velocity=nd["arrest_velocity"],
                      arrest_window=nd["arrest_window"], max_after=nd["max_after"])
    print(summary(res, u))
    if args.out:
        Path(args.out).write_text(json.dumps(res.to_dict(), indent=1, default=float))
        print(f"wrote {args.out}")
    return 0 if res.triggered else 1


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
    lines += [f"triggered at        t = {t(res.trigger_time)}, P_inj = {p(res.trigger_p_inj)}",
              f"peak V after        {v(res.peak_velocity_after_shut_in)}",
              f"slip after shut-in  {quantities.describe(res.slip_after_shut_in, 'length', units)}",
              "failure after       " + (f"yes, sustained sliding at t = {t(res.failure_time)}"
                                        if res.failed_after_shut_in else "no")]
    if res.arrested and math.isfinite(res.arrest_time):
        lines.append(f"arrested            yes, at t = {t(res.arrest_time)} "
                     f"({t(res.arrest_delay)} after shut-in; mean |V| < {v(res.arrest_velocity)} "
                     f"over {t(res.arrest_window)})")
    else:
        lines.append("arrested            no, still slipping at the end of the wait")
    return "\n".join(lines)
