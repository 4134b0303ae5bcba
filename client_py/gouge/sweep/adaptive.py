"""Which cases a sweep with a stop rule runs next, from its folder as it stands.

The driver asks for the next cases whenever one finishes: a group that is
undecided needs every case of its first ``needs`` seeds; a decided group
needs nothing more. Each case is submitted once per run, so a group's next
seeds start as soon as its last look's seeds are finished, while the other
groups go on.
"""
from __future__ import annotations

from pathlib import Path
from typing import Dict, Iterable, List, Sequence, Set

from gouge.sweep.cases import Case
from gouge.sweep.stop_rows import decision_of_rows, group_of
from gouge.sweep.stop_rule import StopRule
from gouge.sweep.tables import case_rows


class StoppingRun:
    """The cases a stop rule asks for, one call after another as cases finish.
    ``retry``: ids of failed cases this run tries again."""

    def __init__(self, rule: StopRule, cases: Sequence[Case], out: Path, retry: Iterable[str]):
        self.rule, self.out = rule, Path(out)
        self._cases = {(group_of(c.axes), c.seed): c for c in cases}
        self._unfinished = set(retry)
        self._submitted: Set[str] = set()

    def next_cases(self, finished: Dict[str, dict]) -> List[Case]:
        """Cases to submit now; ``finished``: the task summaries of this run so far."""
        self._unfinished -= set(finished)  # tried in this run: what its folder says is its result
        rows = case_rows(self.out)
        decision = decision_of_rows(self.rule, rows, self._unfinished)
        state = {r["case_id"]: r["state"] for r in rows}
        out = []
        for group in decision.groups:
            if group.stopped_because:
                continue
            for seed in self.rule.seeds[:group.needs]:
                case = self._cases[(group_of(group.axes), seed)]
                waiting = state.get(case.id) != "done" and (case.id in self._unfinished
                                                            or state.get(case.id) != "failed")
                if waiting and case.id not in self._submitted and not case.refusal:
                    out.append(case)
                    self._submitted.add(case.id)
        return out
