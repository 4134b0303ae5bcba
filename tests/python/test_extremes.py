"""The extremes battery's fast cases (docs/extremes.md has them all, with
--full): each ends finite throughout or is refused naming its rule."""
import pytest

from gouge.studies import extremes


def test_the_fast_cases_end_finite_or_refused(tmp_path, cache_dir):
    outcomes = extremes.run(tmp_path, cache=cache_dir, printer=print)
    failed = [(o.name, o.detail) for o in outcomes if not o.passed]
    assert not failed, failed
    by_name = {o.name: o for o in outcomes}
    # The refusals are the ones expected, and name their rule.
    assert {n for n, o in by_name.items() if o.outcome == "refused"} == {
        "dt-above-limit", "p-inj-at-sigma-n", "explicit-past-limit"}
    assert "integration.c_dt" in by_name["dt-above-limit"].detail
    assert "set_load.p_inj" in by_name["p-inj-at-sigma-n"].detail
    assert "fluid.solver" in by_name["explicit-past-limit"].detail
    assert (tmp_path / "extremes.md").read_text().count("| `") == len(outcomes)


def test_a_case_that_misses_its_expected_refusal_fails(tmp_path, cache_dir):
    case = extremes.Case("no-refusal", "a fine layer said to be refused", extremes._dry(interior=50),
                         [("run", 200)], refused="never said")
    outcome = extremes.run_case(case, tmp_path, cache_dir)
    assert not outcome.passed and "expected a refusal" in outcome.detail


def test_unknown_case_names_are_refused(tmp_path):
    with pytest.raises(ValueError, match="unknown case"):
        extremes.run(tmp_path, only=["no-such-case"])
