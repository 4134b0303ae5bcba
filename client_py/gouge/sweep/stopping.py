"""Whether an ensemble is decided: a pure function of the rule and of each
group's finished results in seed order.

A group is looked at only at the rule's seed counts (min_seeds, min_seeds +
batch, …, budget), and only once its first k seeds are all finished; the
look uses those k seeds and nothing else. Seeds past k that happen to be
finished (a batch under way when the group was decided, or cases of an
earlier run) change nothing. So the outcome is the same whatever the number
of workers, the order in which cases finished, or the interruptions on the
way. The two groups of a compared pair are looked at together, at the same
seed count.
"""
from __future__ import annotations

import dataclasses
from typing import Any, Dict, List, Optional, Sequence, Tuple

from gouge.analysis.stats import Difference, difference, number, spread
from gouge.sweep.stop_rule import StopRule, Target, pairs

TARGETS_MET = "targets met"
COMPARISON_DECIDED = "comparison decided"
BUDGET_SPENT = "budget spent"

#: A seed's result: the scalars of its finished case ({} for a failed one,
#: whose values are then missing), or None while it is not finished.
SeedResult = Optional[Dict[str, Any]]


@dataclasses.dataclass(frozen=True)
class GroupSeeds:
    axes: Dict[str, Any]
    results: Tuple[SeedResult, ...]   # one per seed of the budget, in seed order


@dataclasses.dataclass(frozen=True)
class Check:
    """A target at a look: the mean and standard error of the first seeds'
    finite values (n of them), the largest se that meets it, and whether it did."""
    target: Target
    n: int
    mean: float
    se: float
    limit: float
    met: bool


@dataclasses.dataclass(frozen=True)
class GroupOutcome:
    """``seeds``: the seed count of the last look (0 before the first);
    ``stopped_because``: TARGETS_MET, COMPARISON_DECIDED, BUDGET_SPENT, or
    None while undecided; ``needs``: the seed count of the next look (its
    first ``needs`` seeds must finish), equal to ``seeds`` once decided."""
    axes: Dict[str, Any]
    seeds: int
    stopped_because: Optional[str]
    needs: int
    checks: Tuple[Check, ...]

    @property
    def counted(self) -> int:
        """How many of the first seeds its summary counts: those it was
        decided on, or those under way towards its next look."""
        return self.seeds if self.stopped_because else self.needs


@dataclasses.dataclass(frozen=True)
class PairOutcome:
    """B − A at the pair's last look (``seeds`` each); decided when |B − A| ≥
    ``standard_errors`` × its se."""
    a: Dict[str, Any]
    b: Dict[str, Any]
    quantity: str
    seeds: int
    standard_errors: float
    result: Difference
    decided: bool
    stopped_because: Optional[str]


@dataclasses.dataclass(frozen=True)
class Decision:
    groups: Tuple[GroupOutcome, ...]
    pairs: Tuple[PairOutcome, ...]

    @property
    def finished(self) -> bool:
        return all(g.stopped_because for g in self.groups)


def _values(group: GroupSeeds, quantity: str, k: int) -> List[float]:
    return [number((r or {}).get(quantity), booleans=True) for r in group.results[:k]]


def _check(target: Target, group: GroupSeeds, k: int) -> Check:
    s = spread(_values(group, target.quantity, k))
    return Check(target, s.n, s.mean, s.se, target.limit(s.mean), target.met(s.mean, s.se))


def _decided(d: Difference, standard_errors: float) -> bool:
    # A zero se decides any non-zero difference; a NaN se (n < 2) decides nothing.
    return d.se >= 0 and d.difference != 0 and abs(d.difference) >= standard_errors * d.se


def _look_at(rule: StopRule, unit: Sequence[GroupSeeds]):
    """(seed count of the last look, reason or None, count of the next look,
    checks per group, the pair's Difference at the last look or None)."""
    comparison = rule.comparison if len(unit) == 2 else None
    seen, checks, result = 0, [() for _ in unit], None
    for k in rule.looks():
        if any(r is None for g in unit for r in g.results[:k]):
            return seen, None, k, checks, result
        seen = k
        checks = [tuple(_check(t, g, k) for t in rule.targets) for g in unit]
        all_met = all(c.met for group_checks in checks for c in group_checks)
        if comparison is not None:
            result = difference(*(_values(g, comparison.quantity, k) for g in unit))
            if all_met and _decided(result, comparison.standard_errors):
                return k, COMPARISON_DECIDED, k, checks, result
        elif rule.targets and all_met:  # a lone group with no targets has nothing to stop it
            return k, TARGETS_MET, k, checks, result
        if k == rule.budget:
            return k, BUDGET_SPENT, k, checks, result
    raise AssertionError("the last look is at the budget")


def decide(rule: StopRule, groups: Sequence[GroupSeeds]) -> Decision:
    """Each group's outcome (in the order given) and each compared pair's."""
    paired = pairs(rule.comparison, [g.axes for g in groups]) if rule.comparison else []
    partner = {i: (i, j) for i, j in paired} | {j: (i, j) for i, j in paired}
    outcomes: Dict[int, GroupOutcome] = {}
    pair_outcomes = []
    for i in range(len(groups)):
        if i in outcomes:
            continue
        members = partner.get(i, (i,))
        seen, reason, needs, checks, result = _look_at(rule, [groups[m] for m in members])
        for m, group_checks in zip(members, checks):
            outcomes[m] = GroupOutcome(groups[m].axes, seen, reason, needs, group_checks)
        if len(members) == 2:
            c = rule.comparison
            result = result or difference([], [])  # before the first look: NaN
            pair_outcomes.append(PairOutcome(groups[members[0]].axes, groups[members[1]].axes, c.quantity,
                                             seen, c.standard_errors, result,
                                             _decided(result, c.standard_errors), reason))
    return Decision(tuple(outcomes[i] for i in range(len(groups))), tuple(pair_outcomes))
