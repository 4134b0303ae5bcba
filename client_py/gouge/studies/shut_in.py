"""Closed-loop shut-in outcomes over packings, from finished
``injection_control_family`` sweeps (``python -m gouge shut-in-study``).

Per k_c and controller variant (its label: the controller and the
thresholds it sets): the probability of arrest and of failure (with their
binomial standard errors), the slip after the trigger [d̄], the time from
trigger to arrest [t0], the peak velocity after the trigger [d̄/t0] and the
lowest top-wall pressure after it [E], each as n, mean and standard error
over the packings. A figure draws the slip after the trigger against the
red velocity, one line per controller and reaction time, one panel per k_c.
"""
from __future__ import annotations

import json
from pathlib import Path
from typing import Any, Dict, List, Sequence

from gouge.analysis.stats import mean_se, number, proportion_se
from gouge.figures.shut_in import figure
from gouge.protocols.injection_control import InjectionControlSettings
from gouge.studies.tables import cell, write_csv

OUTCOMES = ("slip_after_trigger_d", "time_to_arrest_t0", "peak_velocity_after_trigger_d_per_t0",
            "top_pressure_min_after_trigger_E", "trigger_p_inj_E")
CASE_COLUMNS = ("sweep", "case_id", "k_c_d2", "seed", "label", "controller", "red_velocity",
                "reaction_time", "triggered", "arrested", "failed", *OUTCOMES)


def case_rows(sweep_dir: Path) -> List[dict]:
    """One row per variant of each finished case."""
    defaults = InjectionControlSettings()
    rows = []
    for case in sorted((sweep_dir / "cases").iterdir()):
        path = case / "results.json"
        if not path.exists():
            continue
        results = json.loads(path.read_text())
        if "variants" not in results:
            raise ValueError(f"{path}: not a controller family (no 'variants'); "
                             "shut-in-study reads injection_control_family sweeps")
        scene = json.loads((case / "scene.json").read_text())
        k_c = number((scene.get("fluid") or {}).get("k_c"), booleans=False)
        for member in results["variants"]:
            variant, r = member["variant"], member["result"]
            rows.append({"sweep": sweep_dir.name, "case_id": results.get("case_id", case.name), "k_c_d2": k_c,
                         "seed": results.get("seed"), "label": member["label"],
                         "controller": variant.get("controller", defaults.controller),
                         "red_velocity": number(variant.get("red_velocity", defaults.red_velocity), booleans=False),
                         "reaction_time": number(variant.get("reaction_time", defaults.reaction_time), booleans=False),
                         "triggered": bool(r.get("triggered")), "arrested": bool(r.get("arrested")),
                         "failed": bool(r.get("failed")), **_outcomes(r)})
    return rows


def _outcomes(r: dict) -> Dict[str, float]:
    """The result's outcome fields under their unit-suffixed names."""
    names = {"slip_after_trigger_d": "slip_after_trigger", "time_to_arrest_t0": "time_to_arrest",
             "peak_velocity_after_trigger_d_per_t0": "peak_velocity_after_trigger",
             "top_pressure_min_after_trigger_E": "top_pressure_min_after_trigger",
             "trigger_p_inj_E": "trigger_p_inj"}
    return {column: number(r.get(field), booleans=False) for column, field in names.items()}


def summarise(rows: List[dict]) -> List[dict]:
    """Per (k_c, variant): n, the arrest and failure probabilities with their
    standard errors, and n/mean/se of each outcome over the triggered cases."""
    out = []
    keys = sorted({(r["k_c_d2"], r["label"]) for r in rows}, key=lambda k: (-k[0], k[1]))
    for k_c, label in keys:
        group = [r for r in rows if r["k_c_d2"] == k_c and r["label"] == label]
        triggered = [r for r in group if r["triggered"]]
        entry: Dict[str, Any] = {"k_c_d2": k_c, "label": label, "controller": group[0]["controller"],
                                 "red_velocity": group[0]["red_velocity"],
                                 "reaction_time": group[0]["reaction_time"], "cases": len(group),
                                 "triggered": len(triggered)}
        for name in ("arrested", "failed"):
            p, se = proportion_se(sum(r[name] for r in triggered), len(triggered))
            entry[name] = {"n": len(triggered), "mean": p, "se": se}
        for q in OUTCOMES:
            n, m, se = mean_se([r[q] for r in triggered])
            entry[q] = {"n": n, "mean": m, "se": se}
        out.append(entry)
    return out


def format_table(summary: List[dict]) -> str:
    """Markdown table: one row per k_c and controller."""

    lines = ["| k_c [d̄²] | controller | triggered / cases | P(arrest) | P(failure) | slip after trigger [d̄] "
             "| trigger → arrest [t0] | peak V after trigger [d̄/t0] | lowest P_top after trigger [E] |",
             "|---|---|---|---|---|---|---|---|---|"]
    for s in summary:
        lines.append(f"| {s['k_c_d2']:.0e} | {s['label']} | {s['triggered']} / {s['cases']} "
                     f"| {cell(s['arrested'], 2)} | {cell(s['failed'], 2)} | {cell(s['slip_after_trigger_d'])} "
                     f"| {cell(s['time_to_arrest_t0'])} | {cell(s['peak_velocity_after_trigger_d_per_t0'])} "
                     f"| {cell(s['top_pressure_min_after_trigger_E'])} |")
    return "\n".join(lines)


def run(folders: Sequence[Path], out: Path) -> str:
    """Writes shut_in_cases.csv, shut_in_summary.csv and slip_vs_threshold.png
    into `out`; returns the markdown table."""
    rows: List[dict] = []
    for folder in folders:
        if not (folder / "sweep.json").exists():
            raise ValueError(f"{folder} is not a sweep folder (no sweep.json)")
        rows += case_rows(folder)
    if not rows:
        raise ValueError("no finished case in the sweep folders")
    summary = summarise(rows)
    out.mkdir(parents=True, exist_ok=True)
    write_csv(out / "shut_in_cases.csv", rows, CASE_COLUMNS)
    flat = [{"k_c_d2": s["k_c_d2"], "label": s["label"], "quantity": q, **s[q]}
            for s in summary for q in ("arrested", "failed", *OUTCOMES)]
    write_csv(out / "shut_in_summary.csv", flat, ("k_c_d2", "label", "quantity", "n", "mean", "se"))
    figure(summary, out / "slip_vs_threshold.png")
    return format_table(summary)
