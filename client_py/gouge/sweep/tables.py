"""What a sweep folder says: ``cases.csv`` (one row per case: axes, seed,
state, every scalar of results.json — units in the column names),
``summary.csv`` (per combination of axes, over seeds: n, mean, standard
deviation, standard error of each scalar) and ``figures/`` (each scalar
against each axis, with standard-error bars). A sweep with a stop rule
counts only the seeds each group was decided on, says why it stopped, and
writes ``comparison.csv``."""
from __future__ import annotations

import csv
import json
import math
from pathlib import Path
from typing import Any, Dict, List, Sequence

from gouge.analysis.stats import number, spread
from gouge.protocols import registry
from gouge.sweep import stop_tables
from gouge.sweep.cases import status_of
from gouge.sweep.files import read_json, write_json_atomic
from gouge.sweep.stop_rows import decision_of_rows
from gouge.sweep.stop_tables import describe_group
from gouge.sweep.stopping import Decision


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


def scalar_values(rows: Sequence[dict], name: str) -> List[float]:
    """The scalar ``name`` of each row as a number (NaN where missing; a
    yes/no as 1 or 0, so that its mean is a fraction)."""
    return [number(r["scalars"].get(name), booleans=True) for r in rows]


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
            e = spread(scalar_values(members, s))
            out.append({"axes": values_of_axes, "quantity": s, "cases": len(members), "n": e.n,
                        "mean": e.mean, "std": e.std, "stderr": e.se})
    return out


def write_summary_csv(summary: Sequence[dict], axes: Sequence[str], path: Path,
                      extra: Sequence[str] = ()) -> Path:
    """``extra``: more columns, each a key of every summary entry."""
    with open(path, "w", newline="") as f:
        w = csv.writer(f)
        w.writerow([*axes, "quantity", "cases", "n", "mean", "std", "stderr", *extra])
        for s in summary:
            w.writerow([*(s["axes"].get(a) for a in axes), s["quantity"], s["cases"], s["n"],
                        _fmt(s["mean"]), _fmt(s["std"]), _fmt(s["stderr"]), *(_fmt(s[e]) for e in extra)])
    return path


def write_comparison_csv(decision: Decision, path: Path) -> Path:
    """One row per pair a stop rule compares: the two groups, the seeds each
    counts, the means and standard errors, B − A and its se (the quantity's
    units), |B − A|/se, the threshold and whether it was decided."""
    with open(path, "w", newline="") as f:
        w = csv.writer(f)
        w.writerow(["group_a", "group_b", "quantity", "seeds", "n_a", "mean_a", "stderr_a", "n_b", "mean_b",
                    "stderr_b", "difference_b_minus_a", "stderr_difference", "standard_errors",
                    "decided_at_standard_errors", "decided", "stopped_because"])
        for p in decision.pairs:
            d = p.result
            w.writerow([describe_group(p.a), describe_group(p.b), p.quantity, p.seeds, d.a.n, _fmt(d.a.mean),
                        _fmt(d.a.se), d.b.n, _fmt(d.b.mean), _fmt(d.b.se), _fmt(d.difference), _fmt(d.se),
                        _fmt(abs(d.standard_errors)), _fmt(p.standard_errors), "yes" if p.decided else "no",
                        p.stopped_because or stop_tables.UNDECIDED])
    return path


def rescore(out: Path) -> int:
    """Computes the scalars of every finished case again from its
    results.json with the current analysis (protocols registered with a
    ``rescore``), and
    rewrites them there with a note; returns how many changed. The
    simulation is not run again: its results are the same bits."""
    changed = 0
    plan = read_json(Path(out) / "sweep.json", {})
    for case_id in plan.get("cases", []):
        path = Path(out) / "cases" / case_id / "results.json"
        results = read_json(path)
        name = (results or {}).get("protocol", {}).get("name")
        rescore_of = registry.get(name).rescore if name in registry.names() else None
        if rescore_of is None:
            continue
        scalars = rescore_of(results)
        if scalars != results.get("scalars"):
            results["scalars"] = scalars
            results["rescored"] = "scalars computed again from this file by 'sweep tables --rescore'"
            write_json_atomic(path, results)
            changed += 1
    return changed


def write_tables(out: Path, figures: bool = True) -> Dict[str, Any]:
    """cases.csv, summary.csv and figures/ of a sweep folder (and, with a stop
    rule, comparison.csv); returns the rows, the summary and the rule's
    decision (None without one)."""
    out = Path(out)
    rule = stop_tables.stop_rule_of(out)
    decision, extra = None, ()
    rows = case_rows(out)
    if rule is None:
        summary = summarise(rows)
    else:
        decision = decision_of_rows(rule, rows)
        summary = stop_tables.add_stop_columns(summarise(stop_tables.counted_rows(rule, decision, rows)),
                                               decision)
        extra = stop_tables.SUMMARY_COLUMNS
        if rule.comparison is not None:
            write_comparison_csv(decision, out / "comparison.csv")
    write_cases_csv(rows, out / "cases.csv")
    write_summary_csv(summary, axis_names(rows), out / "summary.csv", extra)
    paths = []
    if figures and rows:
        from gouge.figures.sweep import write_figures  # the [analysis] extra: matplotlib

        paths = write_figures(rows, summary, out / "figures", axis_names(rows), scalar_names(rows))
    return {"rows": rows, "summary": summary, "figures": paths, "decision": decision}
