"""What each speed knob costs in accuracy: a fixed battery of experiments run
at each knob setting over an ensemble of seeds, compared with the reference
setting, with standard errors.

    python -m gouge accuracy --out DIR [--seeds 8] [--members NAME ...] [--knobs KEY ...]

Each battery member is one sweep (gouge.sweep) with the knob values as axes,
one knob at a time away from the reference setting, so DIR/<member>/ is an
ordinary, resumable sweep folder. The error of a setting is |mean(setting) −
mean(reference)| with the standard error of that difference (the two
ensembles' standard errors in quadrature); its speed is the median
simulated time its cases' protocols advanced per wall second (preparing a
packing left out: a setting that halves the time step halves it), given as
the speed-up over the reference, beside the median protocol wall time and
grain-steps per second. Written:
DIR/accuracy.json, DIR/accuracy.csv and one error-versus-cost figure per
observable with the Pareto front (DIR/figures/).
"""
from __future__ import annotations

import copy
import csv
import dataclasses
import json
import math
from pathlib import Path
from typing import Any, Callable, Dict, List, Optional, Sequence

import numpy as np

from gouge import sweep
from gouge.analysis.stats import mean_se, number
from gouge.figures.accuracy import write_figures
from gouge.sweep.tables import case_rows, scalar_values

LOOP = {"cycles": 1, "hold": 4000, "max_hold": 12000, "window": 1500, "failure_hold": 25000}
STEADY = {"tau_over_sigma_n": [0.40, 0.45, 0.50], "hold": 6000, "window": 3000, "sample_every": 50}


@dataclasses.dataclass(frozen=True)
class Member:
    """One experiment of the battery: a scene, a protocol and the scalars it
    is judged on, with the tolerance each is compared with (absolute, or
    relative to the reference mean when ``relative``)."""
    name: str
    scene: Any
    protocol: dict
    observables: Dict[str, float]
    relative: Sequence[str] = ()
    wet: bool = False
    # The knobs this member is run at (None: every knob that applies).
    knobs: Optional[Sequence[str]] = None
    # Which state of bench/knob_speeds.py prices its settings (``--speeds``).
    cost_state: str = "dry-sliding"


@dataclasses.dataclass(frozen=True)
class Knob:
    """A speed knob: a dotted scene key, its reference value and the values
    tried (the reference among them); ``wet``: only for wet members.
    ``sets``: for a knob that is a combination (a preset), the scene keys and
    values each of its values stands for, so that its cases move those keys
    together and are told apart from the single knobs' cases."""
    key: str
    reference: Any
    values: Sequence[Any]
    wet: bool = False
    sets: Optional[Dict[Any, Dict[str, Any]]] = None

    def keys_of(self, value: Any) -> Dict[str, Any]:
        """The scene keys a value of this knob sets."""
        return dict(self.sets[value]) if self.sets else {self.key: value}


def _steady(f: float) -> Dict[str, float]:
    return {f"velocity_d_per_t0_at_{f:g}": 0.10, f"porosity_at_{f:g}": 0.002}


# The wet failure delay at a low permeability, where the fluid's timing
# matters (t_diff/ζ_v ≈ 0.14 at k_c = 1e-7 d̄²): the holds and the settling
# of the permeability study (docs/results.md, "The delay against
# permeability").
LOW_K_LOOP = dict(LOOP, setup="B", hold=4000, max_hold=12000, failure_hold=25000,
                  settle_pressure_over_sigma_n=0.02)

# Cheapest members first, so that a battery cut short has its dry rows.
BATTERY = [
    Member("steady-dry", "scenes/dry-600-lh1.json", {"name": "steady_shear", "settings": STEADY},
           {k: v for f in STEADY["tau_over_sigma_n"] for k, v in _steady(f).items()},
           relative=[f"velocity_d_per_t0_at_{f:g}" for f in STEADY["tau_over_sigma_n"]]),
    Member("loop-dry", "scenes/dry-600-lh1.json", {"name": "loop", "settings": dict(LOOP, setup="A")},
           {"mu_static": 0.02, "mu_kinetic": 0.01, "delta_mu": 0.02, "branch3_lambda_t0": 0.10},
           relative=["branch3_lambda_t0"]),
    # The diffusion time within 5 % (the goal of the fast preset), on the
    # curve's half rise and its late-time constant.
    Member("pressure-step", "default-wet", {"name": "pressure_step", "settings": {}},
           {"half_rise_t0": 0.05, "time_constant_t0": 0.05}, relative=["half_rise_t0", "time_constant_t0"],
           wet=True, cost_state="wet-rest"),
    Member("steady-wet", "default-wet", {"name": "steady_shear", "settings": STEADY},
           {k: v for f in STEADY["tau_over_sigma_n"] for k, v in _steady(f).items()},
           relative=[f"velocity_d_per_t0_at_{f:g}" for f in STEADY["tau_over_sigma_n"]], wet=True,
           cost_state="wet-sliding"),
    Member("loop-wet", "default-wet", {"name": "loop", "settings": dict(LOOP, setup="B")},
           {"mu_static": 0.02, "mu_kinetic": 0.01, "delta_mu": 0.02, "branch3_lambda_t0": 0.10,
            "failure_delay_t0": 0.25}, relative=["branch3_lambda_t0", "failure_delay_t0"], wet=True,
           cost_state="wet-sliding"),
    # The time knobs and the presets only: the grid spacing and the drained
    # model are priced by the members above, and each setting here costs 8
    # loops of 5e4 t0.
    Member("delay-low-k", {"name": "default-wet-k1e-7", "grains": {"interior": 600}, "fluid": {"k_c": 1e-7}},
           {"name": "loop", "settings": LOW_K_LOOP},
           {"failure_delay_t0": 0.25, "mu_static": 0.02}, relative=["failure_delay_t0"], wet=True,
           knobs=["integration.c_dt", "fluid.n_f", "accuracy"], cost_state="wet-sliding"),
]

# The reference setting's time knobs: the single knobs' references, and what
# the "reference" preset stands for.
REFERENCE_TIME = {"integration.c_dt": 0.05, "fluid.n_f": 1}

# The neighbour skin is not among them: it changes only when the list is
# rebuilt and so the order of force sums, which a deterministic test shows
# directly (tests/core/skin_speed_only_test.cpp: a skin of 0.1 or 0.4 stays
# within 2e-14 d̄ of 0.2 where a 1e-6 change of the contact damping moves
# grains by 2e-8 d̄); an ensemble could only fail to see a difference.
KNOBS = [
    Knob("integration.c_dt", REFERENCE_TIME["integration.c_dt"], [0.025, 0.05, 0.1, 0.2]),
    Knob("fluid.n_f", REFERENCE_TIME["fluid.n_f"], [1, 2, 4, 8], wet=True),
    Knob("fluid.spacing", 2.0, [1.5, 2.0, 3.0], wet=True),
    # Not a resolution but a model: the drained and undrained limits at a dry
    # step's cost (docs/fluid.md), priced against the coupled field like any knob.
    Knob("fluid.model", "coupled", ["coupled", "drained", "undrained"], wet=True),
    # The presets as a whole: the time knobs moved together, which the single
    # knobs do not price (their errors need not add). The values are those of
    # server/core/scene/accuracy_preset.cpp (test_accuracy checks they agree).
    # Wet members only: on a dry layer a preset is its c_dt case.
    Knob("accuracy", "reference", ["reference", "balanced", "fast"], wet=True,
         sets={"reference": REFERENCE_TIME,
               "balanced": {"integration.c_dt": 0.1, "fluid.n_f": 2},
               "fast": {"integration.c_dt": 0.2, "fluid.n_f": 4}}),
]


def setting_label(key: str, value: Any) -> str:
    """"reference", or "knob=value" as the speeds file names a setting."""
    if key == "reference":
        return key
    return f"{key}={value:g}" if isinstance(value, (int, float)) else f"{key}={value}"


def member_knobs(member: Member, knobs: Sequence[Knob]) -> List[Knob]:
    """The knobs ``member`` is run at, out of ``knobs``."""
    return [k for k in knobs if (member.wet or not k.wet) and (member.knobs is None or k.key in member.knobs)]


def member_spec(member: Member, knobs: Sequence[Knob], seeds: int, root: Path) -> dict:
    """The sweep spec of one member: the reference setting everywhere, and
    each knob's other values one at a time (a zipped axis per knob would
    vary two at once)."""
    scene = member.scene
    if isinstance(scene, str) and scene.endswith(".json"):
        scene = str((root / scene).resolve())
    cases = []
    active = member_knobs(member, knobs)
    # Every key any case moves, at its reference value: a preset run alone
    # (``--knobs accuracy``) still needs the reference's own time knobs.
    reference = {}
    for k in active:
        reference.update(k.keys_of(k.reference))
    cases.append(dict(reference))
    for k in active:
        for v in k.values:
            if v != k.reference:
                cases.append(dict(reference, **k.keys_of(v)))
    zipped = {key: [c[key] for c in cases] for key in reference}
    return {"name": f"accuracy-{member.name}", "scene": scene, "axes": {"zip": zipped} if zipped else None,
            "seeds": seeds, "protocol": copy.deepcopy(member.protocol), "checkpoint_every_s": 60}


def _knob_of(axes: dict, knobs: Sequence[Knob]) -> tuple[str, Any]:
    """Which knob a case moves away from the reference ("reference" if none):
    a preset when every key it sets has its value, else the single knob."""
    for k in knobs:
        for v in (k.values if k.sets else []):
            if v != k.reference and all(axes.get(key) == val for key, val in k.keys_of(v).items()):
                return k.key, v
    for k in knobs:
        if not k.sets and k.key in axes and axes[k.key] != k.reference:
            return k.key, axes[k.key]
    return "reference", None


def analyse_member(member: Member, knobs: Sequence[Knob], out: Path, speeds: Optional[dict] = None) -> List[dict]:
    """Rows of (knob, value, observable): mean ± se, error against the
    reference ± se, tolerance, whether the error is within it, cost. The
    speed-up is the cases' own unless ``speeds`` (bench/knob_speeds.py's
    file) prices the setting in the member's cost state."""
    rows = [r for r in case_rows(out) if r["state"] == "done"]
    groups: Dict[tuple, List[dict]] = {}
    for r in rows:
        groups.setdefault(_knob_of(r["axes"], knobs), []).append(r)
    ref = groups.get(("reference", None), [])
    ref_speed = _median(ref, "simulated_t0_per_wall_s")
    table = []
    for (key, value), members in sorted(groups.items(), key=lambda kv: (kv[0][0], str(kv[0][1]))):
        speed = _median(members, "simulated_t0_per_wall_s")
        speedup, source = speed / ref_speed if ref_speed else math.nan, "cases"
        priced = (speeds or {}).get("states", {}).get(member.cost_state, {}).get(setting_label(key, value))
        if priced:
            speedup, source = priced["speedup"], f"bench {member.cost_state}"
        rate = _median(members, "grain_steps_per_s")
        wall = _median(members, "protocol_wall_time_s")
        for obs, tol in member.observables.items():
            nx, mx, sx = mean_se(scalar_values(members, obs))
            _, my, sy = mean_se(scalar_values(ref, obs))
            scale = abs(my) if obs in member.relative else 1.0
            error = abs(mx - my) / scale if scale else math.nan
            se = math.hypot(sx, sy) / scale if scale else math.nan
            table.append({"member": member.name, "knob": key, "value": value, "observable": obs,
                          "n": nx, "mean": mx, "stderr": sx, "error": error, "error_stderr": se,
                          "relative": obs in member.relative, "tolerance": tol,
                          "within": bool(error + se <= tol) if math.isfinite(error) else None,
                          "simulated_t0_per_wall_s": speed, "speedup": speedup, "speedup_source": source,
                          "protocol_wall_time_s": wall, "grain_steps_per_s": rate})
    return table


def _median(rows: Sequence[dict], key: str) -> float:
    values = [number(r.get(key), booleans=True) for r in rows]
    values = [v for v in values if math.isfinite(v)]
    return float(np.median(values)) if values else math.nan


def run(out: Path, seeds: int = 8, members: Optional[Sequence[str]] = None,
        knobs: Optional[Sequence[str]] = None, cluster=None, root: Optional[Path] = None,
        battery: Sequence[Member] = BATTERY, knob_table: Sequence[Knob] = KNOBS,
        printer: Callable[[str], None] = print, progress: bool = True,
        speeds: Optional[Path] = None, figures: Optional[Path] = None,
        finished_only: bool = False, draw_figures: bool = True) -> List[dict]:
    """Runs (or resumes) the battery into ``out`` and writes the tables and
    figures; returns the rows. ``speeds``: a bench/knob_speeds.py file whose
    quiet-machine speed-ups replace the cases' own; ``figures``: where the
    figures go (default DIR/figures); ``finished_only``: run nothing, and
    tabulate the cases finished so far (a battery that runs elsewhere, or for
    longer than one sitting: each row's n says how many seeds it has);
    ``draw_figures``: False for the tables alone."""
    root = Path(root or Path(__file__).resolve().parents[3])  # the repository (scenes/)
    chosen = [m for m in battery if not members or m.name in members]
    unknown = set(members or []) - {m.name for m in battery}
    if unknown:
        raise ValueError(f"unknown battery members {sorted(unknown)}; allowed: {[m.name for m in battery]}")
    active = [k for k in knob_table if not knobs or k.key in knobs]
    unknown = set(knobs or []) - {k.key for k in knob_table}
    if unknown:
        raise ValueError(f"unknown knobs {sorted(unknown)}; allowed: {[k.key for k in knob_table]}")
    out = Path(out)
    priced = json.loads(Path(speeds).read_text()) if speeds else None
    table: List[dict] = []
    for m in chosen:
        if finished_only:
            if not (out / m.name / "sweep.json").exists():
                printer(f"battery member {m.name}: not started, left out")
                continue
            printer(f"battery member {m.name}: the cases finished so far")
        else:
            printer(f"battery member {m.name}")
            sweep.run(member_spec(m, active, seeds, root), out / m.name, cluster=cluster, progress=progress,
                      figures=False, printer=printer)
        table += analyse_member(m, member_knobs(m, active), out / m.name, priced)
    out.mkdir(parents=True, exist_ok=True)  # a finished-only table of a battery not yet started
    (out / "accuracy.json").write_text(json.dumps(table, indent=2, default=str))
    with open(out / "accuracy.csv", "w", newline="") as f:
        w = csv.DictWriter(f, fieldnames=list(table[0]) if table else ["member"])
        w.writeheader()
        w.writerows(table)
    if draw_figures:
        write_figures(table, Path(figures) if figures else out / "figures")
    return table


def format_table(table: Sequence[dict]) -> str:
    """The rows as text: setting, observable, mean ± se, error ± se against
    the tolerance, cost."""
    lines = [f"{'member':11s} {'knob = value':28s} {'observable':30s} {'mean ± se':>20s} "
             f"{'|error| ± se':>20s} {'tol':>6s} {'ok':>3s} {'speed-up':>8s}"]
    for r in table:
        setting = "reference" if r["knob"] == "reference" else f"{r['knob']} = {r['value']}"
        ok = {True: "yes", False: "no", None: "?"}[r["within"]] if r["knob"] != "reference" else ""
        lines.append(f"{r['member']:11s} {setting:28s} {r['observable']:30s} "
                     f"{r['mean']:>11.4g} ± {r['stderr']:<7.2g}{r['error']:>11.3g} ± {r['error_stderr']:<7.2g}"
                     f"{r['tolerance']:>6g} {ok:>3s} {r['speedup']:>8.2f}")
    return "\n".join(lines)


def format_markdown(table: Sequence[dict]) -> str:
    """The rows as one Markdown table per member, a setting per row and an
    observable per column: |error| ± se (relative ones in %), ✓ where error
    + se is within the tolerance, ✗ where error − se is beyond it (a
    difference the ensemble resolves), nothing where it cannot tell; and the
    speed-up with where it was measured."""
    out = []
    for member in dict.fromkeys(r["member"] for r in table):
        rows = [r for r in table if r["member"] == member]
        observables = list(dict.fromkeys(r["observable"] for r in rows))
        settings = list(dict.fromkeys((r["knob"], r["value"]) for r in rows))
        head = [f"{o} (tol {_amount(rows, o, 'tolerance')})" for o in observables]
        out += [f"**{member}**", "", "| setting | " + " | ".join(head) + " | speed-up |",
                "|---|" + "---|" * (len(observables) + 1)]
        for key, value in settings:
            cells = []
            for o in observables:
                r = next(x for x in rows if x["observable"] == o and (x["knob"], x["value"]) == (key, value))
                if key == "reference":
                    cells.append(f"{r['mean']:.4g} ± {r['stderr']:.2g}")
                    continue
                scale = 100.0 if r["relative"] else 1.0
                mark = ("✓" if r["within"] else "✗" if r["error"] - r["error_stderr"] > r["tolerance"] else "")
                unit = " %" if r["relative"] else ""
                cells.append(f"{_two_figures(scale * r['error'])} ± {_two_figures(scale * r['error_stderr'])}"
                             f"{unit} {mark}".rstrip())
            first = next(x for x in rows if (x["knob"], x["value"]) == (key, value))
            label = "reference (mean ± se)" if key == "reference" else setting_label(key, value)
            out.append(f"| {label} | " + " | ".join(cells) + f" | {first['speedup']:.2f} |")
        out.append("")
    return "\n".join(out)


def _two_figures(x: float) -> str:
    """Two significant figures without an exponent from 0.001 up (120, 4.1,
    0.0046), as a table of errors reads best."""
    if not math.isfinite(x) or x == 0 or abs(x) < 1e-3:
        return f"{x:.2g}"
    return f"{x:.{max(0, 1 - math.floor(math.log10(abs(x))))}f}"


def _amount(rows: Sequence[dict], observable: str, key: str) -> str:
    r = next(x for x in rows if x["observable"] == observable)
    return f"{100 * r[key]:g} %" if r["relative"] else f"{r[key]:g}"
