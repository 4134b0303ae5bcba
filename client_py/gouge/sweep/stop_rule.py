"""The spec's ``stop_when``: an ensemble that stops when it is decided.

    "seeds": 32,                                  # the seed budget, in the order they run
    "stop_when": {
      "batch": 4,                                 # seeds added to a group at a time (default 4)
      "min_seeds": 4,                             # the first look (default: batch, at least 2)
      "targets": {"mu_static": {"se": 0.005},     # standard error in the scalar's units
                  "failure_delay_t0": {"relative_se": 0.1}},   # or a fraction of |mean|
      "compare": {"quantity": "mu_static",        # stop when B − A is decided
                  "a": {"fluid.k_c": 1e-7}, "b": {"fluid.k_c": 1e-8},
                  "standard_errors": 2}           # |B − A| ≥ this many se (default 2)
    }

A group is every case sharing all the spec's values but the seed (one
combination of axis values). Its seeds run in order; the rule looks at a
group only when its first min_seeds, min_seeds + batch, …, budget seeds are
all finished, and at each look uses those seeds alone, so what it decides
does not depend on how many workers ran them or on interruptions
(gouge.sweep.stopping). The comparison pairs each group matching ``a`` with
the group matching ``b`` that agrees with it on every other axis; the two
groups of a pair are looked at together.

``stop_when_from_text`` reads the command line's ``--stop-when``: this
object as JSON, or the short form ``mu_static:se=0.005,delta_mu:relative_se=0.1,batch=4``.
"""
from __future__ import annotations

import dataclasses
import json
import math
from typing import Any, Callable, Dict, List, Optional, Tuple

#: error(key, value, allowed) -> the exception to raise (SpecError).
ErrorFactory = Callable[[str, Any, str], Exception]

#: Seeds added to a group at each look, unless the spec says.
DEFAULT_BATCH = 4
DEFAULT_STANDARD_ERRORS = 2.0

_KEYS = {"batch": "seeds added to a group between looks: an integer ≥ 1",
         "min_seeds": "seeds of the first look: an integer ≥ 2 (a standard error needs two)",
         "targets": "an object of scalar name: {\"se\": S} or {\"relative_se\": R}",
         "compare": "an object with 'quantity', 'a', 'b' and optionally 'standard_errors'"}
_TARGET_KINDS = {"se": "a standard error in the scalar's own units, > 0",
                 "relative_se": "a standard error as a fraction of |mean|, > 0"}
_COMPARE_KEYS = {"quantity": "the scalar compared (a name in cases.csv)",
                 "a": "axis values naming group A, e.g. {\"fluid.k_c\": 1e-7}",
                 "b": "axis values naming group B, the same keys as 'a'",
                 "standard_errors": "how many standard errors decide the difference: a number > 0"}


@dataclasses.dataclass(frozen=True)
class Target:
    """The standard error a scalar's mean must reach: ``se`` (absolute, in the
    scalar's units) or ``relative_se`` (a fraction of |mean|)."""
    quantity: str
    se: Optional[float] = None
    relative_se: Optional[float] = None

    def limit(self, mean: float) -> float:
        """The largest standard error that meets the target at this mean."""
        return self.se if self.se is not None else self.relative_se * abs(mean)

    def met(self, mean: float, se: float) -> bool:
        # NaN (fewer than two finite values) meets nothing.
        return math.isfinite(se) and math.isfinite(mean) and se <= self.limit(mean)


@dataclasses.dataclass(frozen=True)
class Comparison:
    """B − A of ``quantity`` is decided when |B − A| ≥ ``standard_errors`` ×
    its standard error. ``agree_on``: the axes a group's partner shares with it."""
    quantity: str
    a: Dict[str, Any]
    b: Dict[str, Any]
    standard_errors: float
    agree_on: Tuple[str, ...]

    def side(self, axes: Dict[str, Any]) -> Optional[str]:
        """"a", "b" or None: which side a group with these axis values is on."""
        for name, values in (("a", self.a), ("b", self.b)):
            if all(axes.get(k) == v for k, v in values.items()):
                return name
        return None

    def partners(self, axes: Dict[str, Any], other: Dict[str, Any]) -> bool:
        """True when ``other`` is the B group of the A group ``axes``."""
        return self.side(other) == "b" and all(axes.get(k) == other.get(k) for k in self.agree_on)


@dataclasses.dataclass(frozen=True)
class StopRule:
    min_seeds: int
    batch: int
    seeds: Tuple[int, ...]            # the spec's seeds, in the order a group runs them
    targets: Tuple[Target, ...]
    comparison: Optional[Comparison]

    @property
    def budget(self) -> int:
        """How many seeds a group may run: all of the spec's."""
        return len(self.seeds)

    def looks(self) -> List[int]:
        """The seed counts at which a group is looked at: min, min + batch, …, budget."""
        counts = list(range(self.min_seeds, self.budget + 1, self.batch))
        return counts if counts[-1] == self.budget else counts + [self.budget]

    @property
    def quantities(self) -> List[str]:
        names = [t.quantity for t in self.targets]
        if self.comparison is not None and self.comparison.quantity not in names:
            names.append(self.comparison.quantity)
        return names


def pairs(comparison: Comparison, groups: List[Dict[str, Any]]) -> List[Tuple[int, int]]:
    """(index of A, index of B) for each A group among ``groups`` (axis values) and its partner."""
    out = []
    for i, axes in enumerate(groups):
        if comparison.side(axes) == "a":
            out.extend((i, j) for j, other in enumerate(groups) if comparison.partners(axes, other))
    return out


def _whole(value: Any, key: str, lo: int, allowed: str, error: ErrorFactory) -> int:
    if isinstance(value, bool) or not isinstance(value, int) or value < lo:
        raise error(key, value, allowed)
    return value


def _positive(value: Any, key: str, allowed: str, error: ErrorFactory) -> float:
    if isinstance(value, bool) or not isinstance(value, (int, float)) or not math.isfinite(value) or value <= 0:
        raise error(key, value, allowed)
    return float(value)


def _unknown(obj: dict, allowed: Dict[str, str], where: str, error: ErrorFactory) -> None:
    for key in obj:
        if key not in allowed:
            raise error(f"{where}.{key}", obj[key], "unknown key; allowed here: " + ", ".join(allowed))


def _targets(document: Any, error: ErrorFactory) -> Tuple[Target, ...]:
    where = "stop_when.targets"
    if not isinstance(document, dict) or not document:
        raise error(where, document, _KEYS["targets"])
    targets = []
    for name, target in document.items():
        key = f"{where}.{name}"
        if not isinstance(name, str) or not name:
            raise error(key, target, "a scalar name of the protocol's results")
        if not isinstance(target, dict) or len(target) != 1:
            raise error(key, target, "one of {\"se\": S} or {\"relative_se\": R}")
        _unknown(target, _TARGET_KINDS, key, error)
        (kind, value), = target.items()
        targets.append(Target(name, **{kind: _positive(value, f"{key}.{kind}", _TARGET_KINDS[kind], error)}))
    return tuple(targets)


def _group_values(document: Any, key: str, axes: Dict[str, list], error: ErrorFactory) -> Dict[str, Any]:
    if not isinstance(document, dict) or not document:
        raise error(key, document, _COMPARE_KEYS[key.rsplit(".", 1)[1]])
    for axis, value in document.items():
        if axis not in axes:
            raise error(f"{key}.{axis}", value, "an axis of the spec: " + (", ".join(axes) or "(the spec has none)"))
        if not any(value == v and isinstance(value, bool) == isinstance(v, bool) for v in axes[axis]):
            raise error(f"{key}.{axis}", value, "one of the axis' values: " + json.dumps(axes[axis]))
    return dict(document)


def _comparison(document: Any, grid: Dict[str, list], zipped: Dict[str, list],
                combinations: List[Dict[str, Any]], error: ErrorFactory) -> Comparison:
    where = "stop_when.compare"
    if not isinstance(document, dict):
        raise error(where, document, _KEYS["compare"])
    _unknown(document, _COMPARE_KEYS, where, error)
    quantity = document.get("quantity")
    if not isinstance(quantity, str) or not quantity:
        raise error(f"{where}.quantity", quantity, _COMPARE_KEYS["quantity"])
    axes = {**grid, **zipped}
    a = _group_values(document.get("a"), f"{where}.a", axes, error)
    b = _group_values(document.get("b"), f"{where}.b", axes, error)
    if set(a) != set(b):
        raise error(f"{where}.b", document.get("b"), f"the same axis keys as 'a' ({', '.join(a)})")
    if a == b:
        raise error(f"{where}.b", document.get("b"), "values other than a's: A and B must differ")
    k = _positive(document.get("standard_errors", DEFAULT_STANDARD_ERRORS), f"{where}.standard_errors",
                  _COMPARE_KEYS["standard_errors"], error)
    # A zipped row is one value of all its keys: naming one of them names the row.
    names_a_row = any(key in zipped for key in a)
    agree_on = tuple(key for key in axes if key not in a and not (names_a_row and key in zipped))
    comparison = Comparison(quantity, a, b, k, agree_on)
    a_groups = [g for g in combinations if comparison.side(g) == "a"]
    if not a_groups:
        raise error(f"{where}.a", a, "values some combination of the axes has")
    found = pairs(comparison, combinations)
    for g in a_groups:
        if not any(combinations[i] == g for i, _ in found):
            raise error(f"{where}.b", b, f"values some group shares with group A {json.dumps(g)} on every "
                                         f"other axis ({', '.join(agree_on)})")
    return comparison


def parse_stop_rule(document: Any, seeds: Optional[List[int]], grid: Dict[str, list],
                    zipped: Dict[str, list], combinations: List[Dict[str, Any]],
                    error: ErrorFactory) -> Optional[StopRule]:
    """The StopRule of a spec's ``stop_when`` (None when it has none), checked
    against its seeds (the budget) and axes."""
    if document is None:
        return None
    if not isinstance(document, dict):
        raise error("stop_when", document, "an object with " + ", ".join(_KEYS))
    _unknown(document, _KEYS, "stop_when", error)
    if "targets" not in document and "compare" not in document:
        raise error("stop_when", document, "'targets', 'compare' or both: what decides a group")
    if not seeds:
        raise error("seeds", seeds, "a seed budget (a count or a list) for stop_when to spend")
    batch = _whole(document.get("batch", DEFAULT_BATCH), "stop_when.batch", 1, _KEYS["batch"], error)
    min_seeds = _whole(document.get("min_seeds", max(batch, 2)), "stop_when.min_seeds", 2, _KEYS["min_seeds"], error)
    if min_seeds > len(seeds):
        raise error("stop_when.min_seeds", min_seeds,
                    f"at most the seed budget: 'seeds' gives {len(seeds)} (raise it, or lower min_seeds)")
    targets = _targets(document["targets"], error) if "targets" in document else ()
    comparison = (_comparison(document["compare"], grid, zipped, combinations, error)
                  if "compare" in document else None)
    return StopRule(min_seeds, batch, tuple(seeds), targets, comparison)


def stop_when_from_text(text: str) -> Any:
    """``--stop-when``'s value as a stop_when object: JSON as it is, or the
    short form of comma-separated ``NAME:se=S``, ``NAME:relative_se=R``,
    ``batch=N`` and ``min_seeds=N`` (ValueError naming the part it cannot read)."""
    if text.lstrip().startswith("{"):
        try:
            return json.loads(text)
        except json.JSONDecodeError as e:
            raise ValueError(f"--stop-when: not valid JSON ({e.msg} at column {e.colno})") from None
    document: Dict[str, Any] = {}
    for part in (p.strip() for p in text.split(",")):
        name, sep, rest = part.rpartition(":")  # a scalar's name may hold a colon itself
        kind, equals, value = rest.partition("=")
        try:
            number = json.loads(value) if equals else None
        except json.JSONDecodeError:
            number = None
        if sep and kind in _TARGET_KINDS and isinstance(number, (int, float)):
            document.setdefault("targets", {})[name] = {kind: number}
        elif not sep and kind in ("batch", "min_seeds") and isinstance(number, int):
            document[kind] = number
        else:
            raise ValueError(f"--stop-when: cannot read '{part}': give NAME:se=S, NAME:relative_se=R, "
                             "batch=N or min_seeds=N, comma-separated, or the spec's stop_when object as JSON")
    return document
