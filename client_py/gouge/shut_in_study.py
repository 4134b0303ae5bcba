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
import math
from pathlib import Path
from typing import Any, Dict, List, Sequence

from gouge.study_tables import cell, mean_se, number as _number, proportion_se, write_csv

OUTCOMES = ("slip_after_trigger_d", "time_to_arrest_t0", "peak_velocity_after_trigger_d_per_t0",
            "top_pressure_min_after_trigger_E", "trigger_p_inj_E")
CASE_COLUMNS = ("sweep", "case_id", "k_c_d2", "seed", "label", "controller", "red_velocity",
                "reaction_time", "triggered", "arrested", "failed", *OUTCOMES)


def case_rows(sweep_dir: Path) -> List[dict]:
    """One row per variant of each finished case."""
    from gouge.injection_control import InjectionControlSettings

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
        k_c = _number((scene.get("fluid") or {}).get("k_c"))
        for member in results["variants"]:
            variant, r = member["variant"], member["result"]
            rows.append({"sweep": sweep_dir.name, "case_id": results.get("case_id", case.name), "k_c_d2": k_c,
                         "seed": results.get("seed"), "label": member["label"],
                         "controller": variant.get("controller", defaults.controller),
                         "red_velocity": _number(variant.get("red_velocity", defaults.red_velocity)),
                         "reaction_time": _number(variant.get("reaction_time", defaults.reaction_time)),
                         "triggered": bool(r.get("triggered")), "arrested": bool(r.get("arrested")),
                         "failed": bool(r.get("failed")), **_outcomes(r)})
    return rows


def _outcomes(r: dict) -> Dict[str, float]:
    """The result's outcome fields under their unit-suffixed names."""
    names = {"slip_after_trigger_d": "slip_after_trigger", "time_to_arrest_t0": "time_to_arrest",
             "peak_velocity_after_trigger_d_per_t0": "peak_velocity_after_trigger",
             "top_pressure_min_after_trigger_E": "top_pressure_min_after_trigger",
             "trigger_p_inj_E": "trigger_p_inj"}
    return {column: _number(r.get(field)) for column, field in names.items()}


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


def figure(summary: List[dict], path: Path) -> None:
    """Slip after the trigger against the red velocity, per controller and
    reaction time; one panel per k_c. "none" is drawn as a band."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    perms = sorted({s["k_c_d2"] for s in summary}, reverse=True)
    fig, axes = plt.subplots(1, len(perms), figsize=(5.2 * len(perms), 4.2), dpi=100, squeeze=False)
    for ax, k_c in zip(axes[0], perms):
        here = [s for s in summary if s["k_c_d2"] == k_c]
        for s in here:
            if s["controller"] == "none" and s["slip_after_trigger_d"]["n"]:
                m, se = s["slip_after_trigger_d"]["mean"], s["slip_after_trigger_d"]["se"]
                ax.axhspan(m - (se if math.isfinite(se) else 0), m + (se if math.isfinite(se) else 0),
                           color="0.8", lw=0)
                ax.axhline(m, color="0.4", lw=1, label=f"no action (n = {s['slip_after_trigger_d']['n']})")
        lines = sorted({(s["controller"], s["reaction_time"]) for s in here if s["controller"] != "none"})
        for controller, reaction in lines:
            pts = sorted((s for s in here if (s["controller"], s["reaction_time"]) == (controller, reaction)
                          and s["slip_after_trigger_d"]["n"]), key=lambda s: s["red_velocity"])
            if not pts:
                continue
            ax.errorbar([s["red_velocity"] for s in pts], [s["slip_after_trigger_d"]["mean"] for s in pts],
                        yerr=[s["slip_after_trigger_d"]["se"] if math.isfinite(s["slip_after_trigger_d"]["se"])
                              else 0 for s in pts],
                        fmt="o-", capsize=3, label=f"{controller}, reaction {reaction:g} t0")
        ax.set_xscale("log")
        ax.set_yscale("log")
        ax.set_xlabel("red velocity (shut-in threshold) [d̄/t0]")
        ax.set_ylabel("slip after the trigger [d̄]")
        ax.set_title(f"k_c = {k_c:.0e} d̄²; mean ± se over packings", fontsize=8)
        ax.legend(fontsize=7)
    fig.tight_layout()
    fig.savefig(path)
    plt.close(fig)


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
