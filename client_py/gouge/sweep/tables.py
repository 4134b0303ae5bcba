"""What a sweep folder says: ``cases.csv`` (one row per case: axes, seed,
state, every scalar of results.json — units in the column names),
``summary.csv`` (per combination of axes, over seeds: n, mean, standard
deviation, standard error of each scalar) and ``figures/`` (each scalar
against each axis, with standard-error bars)."""
from __future__ import annotations

import csv
import json
import math
from pathlib import Path
from typing import Any, Dict, List, Sequence

import numpy as np

from gouge.sweep.cases import status_of
from gouge.sweep.files import read_json


def case_rows(out: Path) -> List[Dict[str, Any]]:
    """One dict per case of the sweep (the ids in sweep.json): id, axes, seed,
    state, attempts, wall time, error, the scalars."""
    rows = []
    plan = read_json(Path(out) / "sweep.json", {})
    for case_id in plan.get("cases", []):
        folder = Path(out) / "cases" / case_id
        case = read_json(folder / "case.json")
        if case is None:
            continue
        status = status_of(folder)
        results = read_json(folder / "results.json", {}) if status.get("state") == "done" else {}
        rows.append({"case_id": case["id"], "axes": case["axes"], "seed": case["seed"],
                     "state": status.get("state", "pending"), "attempts": status.get("attempt", 0),
                     "wall_time_s": status.get("wall_time_s"), "error": status.get("error"),
                     "state_hash": results.get("state_hash"),
                     "grain_steps_per_s": results.get("grain_steps_per_s"),
                     "protocol_wall_time_s": results.get("protocol_wall_time_s"),
                     "simulated_t0_per_wall_s": results.get("simulated_t0_per_wall_s"),
                     "scalars": results.get("scalars", {})})
    return rows


def _number(value: Any) -> float:
    if isinstance(value, bool):
        return float(value)
    if isinstance(value, (int, float)) and math.isfinite(value):
        return float(value)
    return math.nan


def _keys_in_order(rows: Sequence[dict], part: str) -> List[str]:
    """The keys of every row's ``part`` dict, in first-seen order."""
    names: Dict[str, None] = {}
    for r in rows:
        names.update(dict.fromkeys(r[part]))
    return list(names)


def scalar_names(rows: Sequence[dict]) -> List[str]:
    return _keys_in_order(rows, "scalars")


def axis_names(rows: Sequence[dict]) -> List[str]:
    return _keys_in_order(rows, "axes")


def write_cases_csv(rows: Sequence[dict], path: Path) -> Path:
    axes, scalars = axis_names(rows), scalar_names(rows)
    with open(path, "w", newline="") as f:
        w = csv.writer(f)
        w.writerow(["case_id", *axes, "seed", "state", "attempts", "wall_time_s", "grain_steps_per_s",
                    "state_hash", *scalars, "error"])
        for r in rows:
            w.writerow([r["case_id"], *(r["axes"].get(a) for a in axes), r["seed"], r["state"],
                        r["attempts"], _fmt(r["wall_time_s"]), _fmt(r["grain_steps_per_s"]), r["state_hash"] or "",
                        *(_fmt(r["scalars"].get(s)) for s in scalars), r["error"] or ""])
    return path


def _fmt(value: Any) -> str:
    if value is None:
        return ""
    if isinstance(value, float):
        return "" if not math.isfinite(value) else repr(value)
    return str(value)


def summarise(rows: Sequence[dict]) -> List[Dict[str, Any]]:
    """Per combination of axis values and scalar, over the finished cases
    (every seed): n (finite values), mean, std (n−1), stderr = std/sqrt(n)."""
    axes, scalars = axis_names(rows), scalar_names(rows)
    groups: Dict[str, List[dict]] = {}
    for r in rows:
        if r["state"] == "done":
            groups.setdefault(json.dumps([r["axes"].get(a) for a in axes]), []).append(r)
    out = []
    for key, members in groups.items():
        values_of_axes = dict(zip(axes, json.loads(key)))
        for s in scalars:
            x = np.array([_number(m["scalars"].get(s)) for m in members])
            x = x[np.isfinite(x)]
            n = len(x)
            mean = float(np.mean(x)) if n else math.nan
            std = float(np.std(x, ddof=1)) if n > 1 else math.nan
            out.append({"axes": values_of_axes, "quantity": s, "cases": len(members), "n": n,
                        "mean": mean, "std": std, "stderr": std / math.sqrt(n) if n > 1 else math.nan})
    return out


def write_summary_csv(summary: Sequence[dict], axes: Sequence[str], path: Path) -> Path:
    with open(path, "w", newline="") as f:
        w = csv.writer(f)
        w.writerow([*axes, "quantity", "cases", "n", "mean", "std", "stderr"])
        for s in summary:
            w.writerow([*(s["axes"].get(a) for a in axes), s["quantity"], s["cases"], s["n"],
                        _fmt(s["mean"]), _fmt(s["std"]), _fmt(s["stderr"])])
    return path


def _label(quantity: str) -> str:
    """Axis label with the unit the key's suffix names."""
    for suffix, unit in (("_d_per_t0", "d̄/t0"), ("_per_t0", "1/t0"), ("_t0", "t0"), ("_E", "E"),
                         ("_d", "d̄"), ("_s", "s")):
        if quantity.endswith(suffix) or f"{suffix}_at_" in quantity:
            return f"{quantity} [{unit}]"
    return f"{quantity} [-]"


def write_figures(rows: Sequence[dict], summary: Sequence[dict], folder: Path) -> List[Path]:
    """Each scalar against each axis (mean ± standard error over seeds; the
    other axes' values as separate lines); with no axes, each scalar by seed
    with the ensemble mean ± standard error."""
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    folder.mkdir(parents=True, exist_ok=True)
    axes, paths = axis_names(rows), []
    done = [r for r in rows if r["state"] == "done"]
    for quantity in scalar_names(rows):
        entries = [s for s in summary if s["quantity"] == quantity and s["n"] > 0]
        if not entries:
            continue
        if not axes:
            x = [r["seed"] for r in done]
            y = [_number(r["scalars"].get(quantity)) for r in done]
            s = entries[0]
            fig, ax = plt.subplots(figsize=(5, 3.2))
            ax.plot(x, y, "o", color="C0", label="cases")
            ax.axhline(s["mean"], color="C1", label=f"mean {s['mean']:.4g} ± {s['stderr']:.2g} (n = {s['n']})")
            if math.isfinite(s["stderr"]):
                ax.axhspan(s["mean"] - s["stderr"], s["mean"] + s["stderr"], color="C1", alpha=0.2)
            ax.set_xlabel("seed")
            ax.set_ylabel(_label(quantity))
            ax.legend(fontsize=7)
            paths.append(_save(fig, folder / f"{quantity}_by_seed.png"))
            continue
        for axis in axes:
            others = [a for a in axes if a != axis]
            lines: Dict[str, list] = {}
            for s in entries:
                lines.setdefault(", ".join(f"{a}={s['axes'][a]}" for a in others), []).append(s)
            fig, ax = plt.subplots(figsize=(5, 3.2))
            for label, members in lines.items():
                members = sorted(members, key=lambda m: _number(m["axes"][axis]))
                xs = [m["axes"][axis] for m in members]
                ax.errorbar(xs, [m["mean"] for m in members],
                            yerr=[0 if not math.isfinite(m["stderr"]) else m["stderr"] for m in members],
                            marker="o", capsize=3, label=label or None)
            numeric = all(isinstance(m["axes"][axis], (int, float)) for m in entries)
            values = [m["axes"][axis] for m in entries]
            if numeric and min(values) > 0 and max(values) / min(values) > 50:
                ax.set_xscale("log")
            ax.set_xlabel(axis)
            ax.set_ylabel(_label(quantity))
            ax.set_title("mean ± standard error over seeds", fontsize=8)
            if len(lines) > 1:
                ax.legend(fontsize=7)
            paths.append(_save(fig, folder / f"{quantity}_vs_{axis}.png"))
    return paths


def _save(fig, path: Path) -> Path:
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    import matplotlib.pyplot as plt
    plt.close(fig)
    return path


def rescore(out: Path) -> int:
    """Computes the scalars of every finished case again from its
    results.json with the current analysis (protocols in RESCORERS), and
    rewrites them there with a note; returns how many changed. The
    simulation is not run again: its results are the same bits."""
    from gouge.sweep.files import write_json_atomic
    from gouge.sweep.protocols import RESCORERS

    changed = 0
    plan = read_json(Path(out) / "sweep.json", {})
    for case_id in plan.get("cases", []):
        path = Path(out) / "cases" / case_id / "results.json"
        results = read_json(path)
        if results is None or results.get("protocol", {}).get("name") not in RESCORERS:
            continue
        scalars = RESCORERS[results["protocol"]["name"]](results)
        if scalars != results.get("scalars"):
            results["scalars"] = scalars
            results["rescored"] = "scalars computed again from this file by 'sweep tables --rescore'"
            write_json_atomic(path, results)
            changed += 1
    return changed


def write_tables(out: Path, figures: bool = True) -> Dict[str, Any]:
    """cases.csv, summary.csv and figures/ of a sweep folder; returns the rows
    and the summary."""
    out = Path(out)
    rows = case_rows(out)
    summary = summarise(rows)
    write_cases_csv(rows, out / "cases.csv")
    write_summary_csv(summary, axis_names(rows), out / "summary.csv")
    paths = write_figures(rows, summary, out / "figures") if figures and rows else []
    return {"rows": rows, "summary": summary, "figures": paths}
