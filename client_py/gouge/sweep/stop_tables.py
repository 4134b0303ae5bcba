"""What a sweep with a stop rule adds to its tables: the summary counts each
group's first seeds as decided (none past them), with per group the seeds
counted and why it stopped, and per scalar its target; ``comparison.csv``
has each compared pair's B − A with its standard error and whether it was
decided. Units are those of the quantity (in its name)."""
from __future__ import annotations

import csv
import math
from pathlib import Path
from typing import Any, Dict, List, Optional, Sequence

from gouge.sweep.files import read_json
from gouge.sweep.spec import parse_stop_when
from gouge.sweep.stop_rule import StopRule
from gouge.sweep.stopping import Decision, GroupOutcome

#: What summary.csv says of a group the rule has not decided yet.
UNDECIDED = "undecided"
SUMMARY_COLUMNS = ["seeds", "stopped_because", "target_se", "target_relative_se", "target_met"]


def stop_rule_of(out: Path) -> Optional[StopRule]:
    """The stop rule of the spec recorded in a sweep folder (None: it has none)."""
    document = (read_json(Path(out) / "sweep.json", {}) or {}).get("spec")
    return parse_stop_when(document) if isinstance(document, dict) else None


def _outcome_of(decision: Decision, axes: Dict[str, Any]) -> Optional[GroupOutcome]:
    return next((g for g in decision.groups if g.axes == axes), None)


def counted_rows(rule: StopRule, decision: Decision, rows: Sequence[dict]) -> List[dict]:
    """The rows of each group's first ``counted`` seeds."""
    out = []
    for r in rows:
        group = _outcome_of(decision, r["axes"])
        if group is not None and r["seed"] in rule.seeds[:group.counted]:
            out.append(r)
    return out


def add_stop_columns(summary: List[dict], decision: Decision) -> List[dict]:
    """Each summary entry with its group's seeds and reason, and its target."""
    for s in summary:
        group = _outcome_of(decision, s["axes"])
        check = next((c for c in group.checks if c.target.quantity == s["quantity"]), None) if group else None
        s.update(seeds=group.counted if group else 0,
                 stopped_because=(group.stopped_because if group else None) or UNDECIDED,
                 target_se=check.limit if check else None,
                 target_relative_se=check.target.relative_se if check else None,
                 target_met=None if check is None else ("yes" if check.met else "no"))
    return summary


def _describe(axes: Dict[str, Any]) -> str:
    return " ".join(f"{k}={v}" for k, v in axes.items())


def _fmt(value: Any) -> str:
    if isinstance(value, float):
        return repr(value) if math.isfinite(value) else ""
    return "" if value is None else str(value)


def write_comparison_csv(decision: Decision, path: Path) -> Path:
    """One row per compared pair: the two groups, the seeds each counts, the
    means and standard errors, B − A, its se, |B − A|/se, the threshold and
    whether it was decided."""
    with open(path, "w", newline="") as f:
        w = csv.writer(f)
        w.writerow(["group_a", "group_b", "quantity", "seeds", "n_a", "mean_a", "stderr_a", "n_b", "mean_b",
                    "stderr_b", "difference_b_minus_a", "stderr_difference", "standard_errors",
                    "decided_at_standard_errors", "decided", "stopped_because"])
        for p in decision.pairs:
            d = p.result
            w.writerow([_describe(p.a), _describe(p.b), p.quantity, p.seeds, d.a.n, _fmt(d.a.mean), _fmt(d.a.se),
                        d.b.n, _fmt(d.b.mean), _fmt(d.b.se), _fmt(d.difference), _fmt(d.se),
                        _fmt(abs(d.standard_errors)), _fmt(p.standard_errors), "yes" if p.decided else "no",
                        p.stopped_because or UNDECIDED])
    return path


def stop_lines(decision: Decision) -> List[str]:
    """A line per group and per compared pair, for the report."""
    lines = []
    for g in decision.groups:
        where = _describe(g.axes) or "the ensemble"
        if g.stopped_because:
            lines.append(f"{where}: {g.stopped_because} at {g.seeds} seeds")
        else:
            lines.append(f"{where}: {UNDECIDED} after {g.seeds} seeds (the next look at {g.needs})")
    for p in decision.pairs:
        d = p.result
        lines.append(f"{p.quantity}: ({_describe(p.b)}) − ({_describe(p.a)}) = {d.difference:.4g} ± {d.se:.2g} "
                     f"at {p.seeds} seeds each: {'decided' if p.decided else 'not decided'} "
                     f"at {p.standard_errors:g} se")
    return lines
