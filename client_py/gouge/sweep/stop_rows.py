"""A sweep folder's case rows (gouge.sweep.tables.case_rows) as the stop rule
reads them: each group's seeds in the rule's order, and its decision."""
from __future__ import annotations

import json
from typing import Dict, Iterable, List, Sequence, Tuple

from gouge.sweep.spec import SpecError
from gouge.sweep.stop_rule import StopRule
from gouge.sweep.stopping import Decision, GroupSeeds, SeedResult, decide


def group_of(axes: dict) -> str:
    """A group's key: its axis values (every spec value but the seed)."""
    return json.dumps(axes, sort_keys=True)


def _result(row: dict, unfinished: Iterable[str]) -> SeedResult:
    if row["case_id"] in unfinished or row["state"] not in ("done", "failed"):
        return None
    return row["scalars"] if row["state"] == "done" else {}  # a failed case's values are missing


def group_seeds(rule: StopRule, rows: Sequence[dict], unfinished: Iterable[str] = ()) -> List[GroupSeeds]:
    """Each group of ``rows``, in first-seen order, with a result per seed of
    the rule, in its order; ``unfinished``: ids of cases to take as not
    finished whatever their folder says (failed ones a run tries again)."""
    unfinished = set(unfinished)
    by_group: Dict[str, Tuple[dict, Dict[int, dict]]] = {}
    for r in rows:
        by_group.setdefault(group_of(r["axes"]), (r["axes"], {}))[1][r["seed"]] = r
    return [GroupSeeds(axes, tuple(_result(by_seed[s], unfinished) if s in by_seed else None
                                   for s in rule.seeds))
            for axes, by_seed in by_group.values()]


def check_quantities(rule: StopRule, rows: Sequence[dict]) -> None:
    """Refuses a target or comparison naming a scalar that no finished case
    reports (a protocol's scalars are known only from its results)."""
    known = list(dict.fromkeys(name for r in rows if r["state"] == "done" for name in r["scalars"]))
    if not known:
        return
    allowed = "a scalar the cases report: " + ", ".join(known)
    for t in rule.targets:
        if t.quantity not in known:
            raise SpecError(f"stop_when.targets.{t.quantity}", t.quantity, allowed)
    if rule.comparison is not None and rule.comparison.quantity not in known:
        raise SpecError("stop_when.compare.quantity", rule.comparison.quantity, allowed)


def decision_of_rows(rule: StopRule, rows: Sequence[dict], unfinished: Iterable[str] = ()) -> Decision:
    """The rule's decision on a sweep folder's rows as they stand."""
    check_quantities(rule, rows)
    return decide(rule, group_seeds(rule, rows, unfinished))
