"""A sweep with a stop rule, from its folder: each group's seeds in order as
the rule reads them (gouge.sweep.stopping), and which cases run next.

The driver asks for the next cases whenever one finishes: a group that is
undecided needs every case of its first ``needs`` seeds; a decided group
needs nothing more. Each case is submitted once per run, so a group's next
seeds start as soon as its last look's seeds are finished, while the other
groups go on.
"""
from __future__ import annotations

import json
from pathlib import Path
from typing import Dict, Iterable, List, Sequence, Set, Tuple

from gouge.sweep.cases import Case
from gouge.sweep.spec import SpecError
from gouge.sweep.stop_rule import StopRule
from gouge.sweep.stopping import Decision, GroupSeeds, SeedResult, decide
from gouge.sweep.tables import case_rows, scalar_names


def _group(axes: dict) -> str:
    return json.dumps(axes, sort_keys=True)


def _result(row: dict, unfinished: Set[str]) -> SeedResult:
    if row["case_id"] in unfinished or row["state"] not in ("done", "failed"):
        return None
    return row["scalars"] if row["state"] == "done" else {}  # a failed case's values are missing


def group_seeds(rule: StopRule, rows: Sequence[dict], unfinished: Iterable[str] = ()) -> List[GroupSeeds]:
    """Each group of ``rows`` (tables.case_rows), in first-seen order, with a
    result per seed of the rule, in its order; ``unfinished``: ids of cases
    to take as not finished whatever their folder says (failed ones that this
    run tries again)."""
    unfinished = set(unfinished)
    by_group: Dict[str, Tuple[dict, Dict[int, dict]]] = {}
    for r in rows:
        by_group.setdefault(_group(r["axes"]), (r["axes"], {}))[1][r["seed"]] = r
    return [GroupSeeds(axes, tuple(_result(by_seed[s], unfinished) if s in by_seed else None
                                   for s in rule.seeds))
            for axes, by_seed in by_group.values()]


def check_quantities(rule: StopRule, rows: Sequence[dict]) -> None:
    """Refuses a target or comparison naming a scalar that no finished case
    reports (a protocol's scalars are known only from its results)."""
    done = [r for r in rows if r["state"] == "done"]
    if not done:
        return
    known = scalar_names(done)
    allowed = "a scalar the cases report: " + ", ".join(known)
    for t in rule.targets:
        if t.quantity not in known:
            raise SpecError(f"stop_when.targets.{t.quantity}", t.quantity, allowed)
    if rule.comparison is not None and rule.comparison.quantity not in known:
        raise SpecError("stop_when.compare.quantity", rule.comparison.quantity, allowed)


def decision_of_folder(rule: StopRule, out: Path, unfinished: Iterable[str] = ()) -> Tuple[Decision, List[dict]]:
    """The rule's decision on a sweep folder as it stands, and its case rows."""
    rows = case_rows(out)
    check_quantities(rule, rows)
    return decide(rule, group_seeds(rule, rows, unfinished)), rows


class StoppingRun:
    """The cases a stop rule asks for, one call after another as cases finish.
    ``retry``: ids of failed cases this run tries again."""

    def __init__(self, rule: StopRule, cases: Sequence[Case], out: Path, retry: Iterable[str]):
        self.rule, self.out = rule, Path(out)
        self._cases = {(_group(c.axes), c.seed): c for c in cases}
        self._unfinished = set(retry)
        self._submitted: Set[str] = set()

    def next_cases(self, finished: Dict[str, dict]) -> List[Case]:
        """Cases to submit now; ``finished``: the task summaries of this run so far."""
        self._unfinished -= set(finished)  # tried in this run: what its folder says is its result
        decision, rows = decision_of_folder(self.rule, self.out, self._unfinished)
        state = {r["case_id"]: r["state"] for r in rows}
        out = []
        for group in decision.groups:
            if group.stopped_because:
                continue
            for seed in self.rule.seeds[:group.needs]:
                case = self._cases[(_group(group.axes), seed)]
                waiting = state.get(case.id) != "done" and (case.id in self._unfinished
                                                            or state.get(case.id) != "failed")
                if waiting and case.id not in self._submitted and not case.refusal:
                    out.append(case)
                    self._submitted.add(case.id)
        return out
