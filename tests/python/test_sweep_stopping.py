"""The stop rule alone, without servers: its spec is refused with the key, the
value and what is allowed; its decision is a function of each group's first
seeds at the looks, so seeds finished past a look, or in another order,
change nothing."""
import math

import numpy as np
import pytest

from gouge.sweep.spec import SpecError, parse_spec, parse_stop_when
from gouge.sweep.stop_rule import stop_when_from_text
from gouge.sweep.stopping import BUDGET_SPENT, COMPARISON_DECIDED, TARGETS_MET, GroupSeeds, decide
from sweep_support import changed

SCENE = {"name": "stop-test", "grains": {"interior": 300, "aspect": 2.0, "seed": 3}}
GOOD = {"scene": SCENE, "seeds": 10,
        "axes": {"grid": {"contact.mu_g": [0.4, 0.5], "load.tau": [3e-4, 4e-4]}},
        "protocol": {"name": "steady_shear", "settings": {"tau_over_sigma_n": [0.4]}},
        "stop_when": {"batch": 3, "min_seeds": 4, "targets": {"x": {"se": 0.1}},
                      "compare": {"quantity": "x", "a": {"contact.mu_g": 0.4}, "b": {"contact.mu_g": 0.5}}}}


def rule_of(**stop_when):
    return parse_stop_when(dict(GOOD, stop_when=stop_when))


def seeds_of(values, finished=None):
    """Seed results with the scalar x; ``finished``: how many are (the rest None)."""
    finished = len(values) if finished is None else finished
    return tuple({"x": v} if i < finished else None for i, v in enumerate(values))


def se(values):
    return np.std(values, ddof=1) / math.sqrt(len(values))


def test_the_looks_are_at_min_seeds_then_every_batch_and_at_the_budget():
    assert rule_of(batch=3, min_seeds=4, targets={"x": {"se": 1}}).looks() == [4, 7, 10]
    assert rule_of(batch=2, min_seeds=4, targets={"x": {"se": 1}}).looks() == [4, 6, 8, 10]
    assert rule_of(targets={"x": {"se": 1}}).looks() == [4, 8, 10]  # batch 4, min_seeds = batch
    assert rule_of(batch=1, targets={"x": {"se": 1}}).looks() == list(range(2, 11))  # at least 2 seeds
    assert parse_spec(dict(GOOD, stop_when=None)).stop_rule is None


# Seed values whose standard error first falls to 0.1 or below at 7 seeds.
VALUES = [1.0, 1.4, 0.7, 1.2, 1.0, 1.05, 0.95, 1.0, 1.0, 1.0]


def test_a_group_stops_at_the_first_look_where_its_target_holds():
    assert se(VALUES[:4]) > 0.1 >= se(VALUES[:7])
    rule = rule_of(batch=3, min_seeds=4, targets={"x": {"se": 0.1}})
    group, = decide(rule, [GroupSeeds({}, seeds_of(VALUES))]).groups
    assert (group.seeds, group.stopped_because) == (7, TARGETS_MET)
    check, = group.checks
    assert check.n == 7 and check.se == pytest.approx(se(VALUES[:7]), rel=1e-12) and check.met
    assert check.mean == pytest.approx(np.mean(VALUES[:7]), rel=1e-12)


def test_a_relative_target_is_a_fraction_of_the_mean():
    rule = rule_of(batch=3, min_seeds=4, targets={"x": {"relative_se": 0.1}})
    group, = decide(rule, [GroupSeeds({}, seeds_of(VALUES))]).groups
    k = next(k for k in (4, 7, 10) if se(VALUES[:k]) <= 0.1 * abs(np.mean(VALUES[:k])))
    assert group.seeds == k and group.checks[0].limit == pytest.approx(0.1 * np.mean(VALUES[:k]))


def test_a_group_that_never_meets_its_target_spends_its_budget():
    rule = rule_of(batch=3, min_seeds=4, targets={"x": {"se": 1e-6}})
    group, = decide(rule, [GroupSeeds({}, seeds_of(VALUES))]).groups
    assert (group.seeds, group.stopped_because, group.checks[0].met) == (10, BUDGET_SPENT, False)
    assert group.checks[0].n == 10


def test_an_undecided_group_needs_its_next_look_and_ignores_seeds_past_it():
    rule = rule_of(batch=3, min_seeds=4, targets={"x": {"se": 0.1}})
    # Seeds 1-6 finished: the look at 4 is taken (not met), the one at 7 waits for seed 7.
    group, = decide(rule, [GroupSeeds({}, seeds_of(VALUES, finished=6))]).groups
    assert (group.seeds, group.stopped_because, group.needs) == (4, None, 7)
    # Seed 5 missing while 6-10 are finished (another order of finishing): still the look at 4.
    holes = list(seeds_of(VALUES))
    holes[4] = None
    group, = decide(rule, [GroupSeeds({}, tuple(holes))]).groups
    assert (group.seeds, group.needs) == (4, 7)


def test_the_decision_counts_only_the_first_seeds_of_a_look():
    rule = rule_of(batch=3, min_seeds=4, targets={"x": {"se": 0.1}})
    # Seeds past the decision (a batch under way, an earlier run's cases), whatever they hold:
    wild = VALUES[:7] + [50.0, -50.0, 1e6]
    for results in (seeds_of(VALUES, finished=7), seeds_of(wild), seeds_of(wild, finished=8)):
        group, = decide(rule, [GroupSeeds({}, results)]).groups
        assert (group.seeds, group.stopped_because) == (7, TARGETS_MET)
        assert group.checks[0].se == pytest.approx(se(VALUES[:7]), rel=1e-12)


def test_a_failed_case_is_a_missing_value_not_a_wait():
    rule = rule_of(batch=3, min_seeds=4, targets={"x": {"se": 0.1}})
    results = list(seeds_of(VALUES))
    results[1] = {}  # seed 2 failed
    group, = decide(rule, [GroupSeeds({}, tuple(results))]).groups
    kept = [v for i, v in enumerate(VALUES) if i != 1]
    k = next(k for k in (4, 7, 10) if se(kept[:k - 1]) <= 0.1)
    assert group.seeds == k and group.checks[0].n == k - 1


def pair_groups(a_values, b_values, other=3e-4, finished=None):
    return [GroupSeeds({"contact.mu_g": 0.4, "load.tau": other}, seeds_of(a_values, finished)),
            GroupSeeds({"contact.mu_g": 0.5, "load.tau": other}, seeds_of(b_values, finished))]


def test_a_comparison_stops_both_groups_when_the_difference_is_decided():
    rule = rule_of(batch=3, min_seeds=4, compare={"quantity": "x", "a": {"contact.mu_g": 0.4},
                                                    "b": {"contact.mu_g": 0.5}, "standard_errors": 2})
    a = VALUES
    b = [v + 0.4 for v in VALUES]  # B − A = 0.4 at every seed count; its se falls with n
    decided_at = next(k for k in (4, 7, 10) if 0.4 >= 2 * math.hypot(se(a[:k]), se(b[:k])))
    assert decided_at == 7
    groups = pair_groups(a, b) + pair_groups(a, [v + 10 for v in a], other=4e-4)
    decision = decide(rule, groups)
    assert [(g.seeds, g.stopped_because) for g in decision.groups[:2]] == [(7, COMPARISON_DECIDED)] * 2
    # The other tau's pair differs by 10: decided at the first look.
    assert [g.seeds for g in decision.groups[2:]] == [4, 4]
    first, second = decision.pairs
    assert first.a["load.tau"] == first.b["load.tau"] == 3e-4 and first.decided and first.seeds == 7
    assert first.result.difference == pytest.approx(0.4, rel=1e-9)
    assert first.result.se == pytest.approx(math.hypot(se(a[:7]), se(b[:7])), rel=1e-12)
    assert first.result.a.n == first.result.b.n == 7


def test_a_comparison_that_is_never_decided_spends_the_budget_of_both():
    rule = rule_of(batch=3, min_seeds=4, compare={"quantity": "x", "a": {"contact.mu_g": 0.4},
                                                    "b": {"contact.mu_g": 0.5}})
    decision = decide(rule, pair_groups(VALUES, VALUES[::-1]))
    assert [(g.seeds, g.stopped_because) for g in decision.groups] == [(10, BUDGET_SPENT)] * 2
    assert not decision.pairs[0].decided and decision.pairs[0].seeds == 10
    # The pair looks together: B's missing seed 5 holds A back at 4 as well.
    b = list(seeds_of(VALUES[::-1]))
    b[4] = None
    groups = [pair_groups(VALUES, VALUES)[0], GroupSeeds(pair_groups(VALUES, VALUES)[1].axes, tuple(b))]
    assert [(g.seeds, g.needs) for g in decide(rule, groups).groups] == [(4, 7), (4, 7)]


def test_targets_and_a_comparison_must_all_hold():
    rule = rule_of(batch=3, min_seeds=4, targets={"x": {"se": 1e-6}},
                   compare={"quantity": "x", "a": {"contact.mu_g": 0.4}, "b": {"contact.mu_g": 0.5}})
    decision = decide(rule, pair_groups(VALUES, [v + 10 for v in VALUES]))
    assert decision.pairs[0].decided  # decided at every look, but the se target is not met
    assert [g.stopped_because for g in decision.groups] == [BUDGET_SPENT] * 2


@pytest.mark.parametrize("path, value, key, allowed", [
    (("stop_when",), [], "stop_when", "an object"),
    (("stop_when",), {"batch": 2}, "stop_when", "'targets', 'compare' or both"),
    (("stop_when", "until"), 3, "stop_when.until", "unknown key"),
    (("stop_when", "batch"), 0, "stop_when.batch", "integer ≥ 1"),
    (("stop_when", "batch"), 2.5, "stop_when.batch", "integer ≥ 1"),
    (("stop_when", "min_seeds"), 1, "stop_when.min_seeds", "a standard error needs two"),
    (("stop_when", "min_seeds"), 11, "stop_when.min_seeds", "at most the seed budget: 'seeds' gives 10"),
    (("seeds",), KeyError, "seeds", "a seed budget"),
    (("stop_when", "targets"), {}, "stop_when.targets", "scalar name"),
    (("stop_when", "targets", "x"), {"se": 0}, "stop_when.targets.x.se", "> 0"),
    (("stop_when", "targets", "x"), {"se": -0.1}, "stop_when.targets.x.se", "> 0"),
    (("stop_when", "targets", "x"), {"relative_se": "ten percent"}, "stop_when.targets.x.relative_se", "> 0"),
    (("stop_when", "targets", "x"), {"sd": 0.1}, "stop_when.targets.x.sd", "unknown key; allowed here: se, relative_se"),
    (("stop_when", "targets", "x"), {"se": 0.1, "relative_se": 0.1}, "stop_when.targets.x", "one of"),
    (("stop_when", "compare", "quantity"), "", "stop_when.compare.quantity", "the scalar compared"),
    (("stop_when", "compare", "a"), {"fluid.k_c": 1e-7}, "stop_when.compare.a.fluid.k_c", "an axis of the spec: contact.mu_g, load.tau"),
    (("stop_when", "compare", "a"), {"contact.mu_g": 0.45}, "stop_when.compare.a.contact.mu_g", "one of the axis' values: [0.4, 0.5]"),
    (("stop_when", "compare", "b"), {"load.tau": 4e-4}, "stop_when.compare.b", "the same axis keys as 'a'"),
    (("stop_when", "compare", "b"), {"contact.mu_g": 0.4}, "stop_when.compare.b", "A and B must differ"),
    (("stop_when", "compare", "standard_errors"), 0, "stop_when.compare.standard_errors", "a number > 0"),
    (("stop_when", "compare", "sigma"), 2, "stop_when.compare.sigma", "unknown key"),
])
def test_a_bad_stop_rule_is_refused_with_key_value_and_rule(path, value, key, allowed):
    with pytest.raises(SpecError) as e:
        parse_spec(changed(GOOD, path, value))
    assert e.value.key == key, str(e.value)
    assert allowed in e.value.allowed, str(e.value)
    assert f"'{key}'" in str(e.value)


def test_naming_one_key_of_a_zipped_row_names_the_row():
    spec = dict(GOOD, axes={"zip": {"fluid.k_c": [1e-7, 1e-8], "protocol.settings.hold": [100.0, 400.0]}},
                stop_when={"compare": {"quantity": "x", "a": {"fluid.k_c": 1e-7}, "b": {"fluid.k_c": 1e-8}}})
    comparison = parse_spec(spec).stop_rule.comparison
    assert comparison.agree_on == ()
    # On a grid, the groups that are compared agree on every other axis.
    assert parse_spec(GOOD).stop_rule.comparison.agree_on == ("load.tau",)


def test_the_command_lines_short_form_reads_as_the_spec_object():
    assert stop_when_from_text("mu_static:se=0.005,delta_mu:relative_se=0.1,batch=4,min_seeds=6") == {
        "targets": {"mu_static": {"se": 0.005}, "delta_mu": {"relative_se": 0.1}}, "batch": 4, "min_seeds": 6}
    assert stop_when_from_text('{"targets": {"x": {"se": 1}}}') == {"targets": {"x": {"se": 1}}}
    # A variant's scalar of a controller family holds a colon: the kind follows the last one.
    assert stop_when_from_text("none:arrested:se=0.1") == {"targets": {"none:arrested": {"se": 0.1}}}
    for bad in ("mu_static<0.005", "mu_static:sd=1", "batch=four", "{\"targets\": "):
        with pytest.raises(ValueError, match="--stop-when"):
            stop_when_from_text(bad)
