"""What a sweep with a stop rule adds to its tables: the summary counts each
group's first seeds as decided (none past them), with per group the seeds
counted and why it stopped, and per scalar its target (units: the
quantity's, in its name); and the lines that report each outcome."""
from __future__ import annotations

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


def describe_group(axes: Dict[str, Any]) -> str:
    """A group as its axis values: "contact.mu_g=0.4 load.tau=0.0003"."""
    return " ".join(f"{k}={v}" for k, v in axes.items())


def stop_lines(decision: Decision) -> List[str]:
    """A line per group and per compared pair, for the report."""
    lines = []
    for g in decision.groups:
        where = describe_group(g.axes) or "the ensemble"
        if g.stopped_because:
            lines.append(f"{where}: {g.stopped_because} at {g.seeds} seeds")
        else:
            lines.append(f"{where}: {UNDECIDED} after {g.seeds} seeds (the next look at {g.needs})")
    for p in decision.pairs:
        d = p.result
        lines.append(f"{p.quantity}: ({describe_group(p.b)}) − ({describe_group(p.a)}) = {d.difference:.4g} ± {d.se:.2g} "
                     f"at {p.seeds} seeds each: {'decided' if p.decided else 'not decided'} "
                     f"at {p.standard_errors:g} se")
    return lines
