"""Sweeps with a stop rule, on real servers: each group runs its seeds in
batches and stops at the first look where its target holds (or its
comparison is decided), or at its budget; the outcome is the one every seed
run without the rule gives, whether one worker or two ran it, and after the
driver is killed mid-batch and the sweep run again."""
import csv
import math
import os
import shutil
import signal

import numpy as np
import pytest

from gouge import sweep
from sweep_support import (alive, results, run_sweep, start_sweep, statuses, steady_spec, wait_for,
                           write_spec)

QUANTITY = "porosity_at_0.4"
AXES = {"grid": {"contact.mu_g": [0.3, 0.6]}}
BUDGET = 8
LOOKS = [2, 4, 6, 8]   # min_seeds 2, batch 2


def spec_with(stop_when=None, seeds=BUDGET, axes=AXES):
    spec = steady_spec(hold=300.0, seeds=seeds, axes=axes)
    if stop_when is not None:
        spec["stop_when"] = stop_when
    return spec


def run(spec, out, cache, workers=2):
    report = sweep.run(spec, out, sweep.Cluster(workers=workers), progress=False, figures=False,
                       cache=str(cache), printer=lambda line: None)
    assert report.ok, report.failed
    return report


@pytest.fixture(scope="module")
def reference(tmp_path_factory, cache_dir):
    """Every seed of both groups run without a rule: (folder, the scalars by mu_g, in seed order)."""
    out = tmp_path_factory.mktemp("every-seed")
    run(spec_with(), out, cache_dir)
    by_group = {}
    for case_id, status in statuses(out).items():
        r = results(out, case_id)
        by_group.setdefault(r["axes"]["contact.mu_g"], {})[r["seed"]] = r["scalars"]
    return out, {mu: [seeds[s] for s in range(1, BUDGET + 1)] for mu, seeds in by_group.items()}


def se_of(values):
    return float(np.std(values, ddof=1) / math.sqrt(len(values)))


def first_look(holds):
    """The first look at which ``holds(k)``, else None."""
    return next((k for k in LOOKS if holds(k)), None)


@pytest.fixture(scope="module")
def target(reference):
    """A standard error that one group first reaches past its first look:
    the lowest se so far at a later look (a value the data decide)."""
    _, values = reference
    for mu in (0.3, 0.6):
        x = [s[QUANTITY] for s in values[mu]]
        ses = [se_of(x[:k]) for k in LOOKS]
        for i in range(1, len(LOOKS) - 1):
            if ses[i] < min(ses[:i]):
                return ses[i]
    pytest.fail(f"no group's se of {QUANTITY} falls below its earlier looks before the budget")


def summary_rows(out):
    with open(out / "summary.csv") as f:
        return [r for r in csv.DictReader(f) if r["quantity"] == QUANTITY]


def rule(target_se):
    return {"batch": 2, "min_seeds": 2, "targets": {QUANTITY: {"se": target_se}}}


def expected_stops(values, target_se):
    """mu_g -> (seeds, why), from every seed's value alone."""
    out = {}
    for mu, seeds in values.items():
        x = [s[QUANTITY] for s in seeds]
        k = first_look(lambda k: se_of(x[:k]) <= target_se)
        out[mu] = (k, "targets met") if k else (BUDGET, "budget spent")
    return out


def test_each_group_stops_at_the_first_look_where_its_target_holds(tmp_path, cache_dir, reference, target):
    _, values = reference
    expected = expected_stops(values, target)
    assert any(LOOKS[0] < k < BUDGET for k, _ in expected.values()), expected
    report = run(spec_with(rule(target)), tmp_path, cache_dir, workers=2)
    rows = summary_rows(tmp_path)
    assert {float(r["contact.mu_g"]): (int(r["seeds"]), r["stopped_because"]) for r in rows} == expected
    for r in rows:
        k, _ = expected[float(r["contact.mu_g"])]
        x = [s[QUANTITY] for s in values[float(r["contact.mu_g"])]][:k]
        assert int(r["n"]) == int(r["cases"]) == k
        assert float(r["mean"]) == pytest.approx(np.mean(x), rel=1e-12)
        assert float(r["stderr"]) == pytest.approx(se_of(x), rel=1e-12)
        assert float(r["target_se"]) == target
        assert r["target_met"] == ("yes" if r["stopped_because"] == "targets met" else "no")
    # Only the seeds the looks needed ran: the first k of each group.
    ran = {(results(tmp_path, i)["axes"]["contact.mu_g"], results(tmp_path, i)["seed"]) for i in report.ran}
    assert ran == {(mu, s) for mu, (k, _) in expected.items() for s in range(1, k + 1)}
    assert sum(s["state"] == "pending" for s in statuses(tmp_path).values()) == 2 * BUDGET - len(ran)

    # One worker instead of two: the same tables, to the byte.
    one = tmp_path.parent / f"{tmp_path.name}-one-worker"
    run(spec_with(rule(target)), one, cache_dir, workers=1)
    assert (one / "summary.csv").read_text() == (tmp_path / "summary.csv").read_text()
    # Every seed already finished (an earlier run without the rule): nothing runs, the same tables.
    every = tmp_path.parent / f"{tmp_path.name}-every-seed"
    shutil.copytree(reference[0], every)
    again = run(spec_with(rule(target)), every, cache_dir)
    assert again.ran == [] and len(again.skipped) == 2 * BUDGET
    assert (every / "summary.csv").read_text() == (tmp_path / "summary.csv").read_text()


def test_a_target_out_of_reach_spends_the_budget(tmp_path, cache_dir, reference):
    _, values = reference
    report = run(spec_with({"batch": 3, "min_seeds": 2, "targets": {QUANTITY: {"relative_se": 1e-9}}},
                           seeds=4, axes=None), tmp_path, cache_dir)
    row, = summary_rows(tmp_path)
    assert (row["seeds"], row["stopped_because"], row["target_met"]) == ("4", "budget spent", "no")
    assert len(report.ran) == 4 and report.decision.groups[0].seeds == 4
    x = [results(tmp_path, i)["scalars"][QUANTITY] for i in report.ran]
    assert float(row["target_relative_se"]) == 1e-9
    assert float(row["target_se"]) == pytest.approx(1e-9 * abs(np.mean(x)), rel=1e-12)


def test_a_comparison_stops_both_groups_once_their_difference_is_decided(tmp_path, cache_dir, reference):
    _, values = reference
    a, b = ([s[QUANTITY] for s in values[mu]] for mu in (0.3, 0.6))

    def decided(k):
        return abs(np.mean(b[:k]) - np.mean(a[:k])) >= 2 * math.hypot(se_of(a[:k]), se_of(b[:k]))

    k = first_look(decided)
    assert k is not None and k < BUDGET, "the two groups' porosities differ by more than 2 se within the budget"
    compare = {"quantity": QUANTITY, "a": {"contact.mu_g": 0.3}, "b": {"contact.mu_g": 0.6}}
    report = run(spec_with({"batch": 2, "min_seeds": 2, "compare": compare}), tmp_path, cache_dir)
    assert len(report.ran) == 2 * k
    assert {(r["seeds"], r["stopped_because"]) for r in summary_rows(tmp_path)} == {(str(k), "comparison decided")}
    with open(tmp_path / "comparison.csv") as f:
        row, = csv.DictReader(f)
    assert (row["group_a"], row["group_b"], row["quantity"]) == ("contact.mu_g=0.3", "contact.mu_g=0.6", QUANTITY)
    assert (row["seeds"], row["n_a"], row["n_b"], row["decided"]) == (str(k), str(k), str(k), "yes")
    assert float(row["difference_b_minus_a"]) == pytest.approx(np.mean(b[:k]) - np.mean(a[:k]), rel=1e-12)
    assert float(row["stderr_difference"]) == pytest.approx(math.hypot(se_of(a[:k]), se_of(b[:k])), rel=1e-12)
    assert float(row["decided_at_standard_errors"]) == 2.0


def test_a_sweep_killed_mid_batch_resumes_to_the_same_outcome(tmp_path, cache_dir, reference, target):
    uninterrupted = tmp_path / "uninterrupted"
    run(spec_with(rule(target)), uninterrupted, cache_dir)
    # The same rule from the command line's short form, on one worker, killed with a batch under way.
    spec = write_spec(tmp_path, spec_with())
    out = tmp_path / "out"
    flag = f"{QUANTITY}:se={target!r},batch=2,min_seeds=2"
    driver = start_sweep(spec, out, cache_dir, "--workers", "1", "--stop-when", flag)

    def odd_count_done_and_one_running():
        states = [s.get("state") for s in statuses(out).values()]
        done = states.count("done")
        return done % 2 == 1 and "running" in states

    try:
        wait_for(odd_count_done_and_one_running, timeout=180, what="a batch half done")
        os.killpg(driver.pid, signal.SIGKILL)
        driver.wait(timeout=10)
    finally:
        if driver.poll() is None:
            os.killpg(driver.pid, signal.SIGKILL)
    for status in statuses(out).values():
        if status.get("server_pid"):
            wait_for(lambda: not alive(status["server_pid"]), timeout=20, what="the killed sweep's servers to die")
    assert any(s.get("state") != "done" for s in statuses(out).values())

    code, output = run_sweep(spec, out, cache_dir, "--workers", "2", "--stop-when", flag)
    assert code == 0, output
    assert (out / "summary.csv").read_text() == (uninterrupted / "summary.csv").read_text()
    assert "targets met at" in output


def test_a_target_naming_no_scalar_of_the_cases_is_refused_with_those_it_has(tmp_path, cache_dir):
    spec = write_spec(tmp_path, spec_with(axes=None, seeds=4))
    code, output = run_sweep(spec, tmp_path / "out", cache_dir, "--workers", "1", "--stop-when", "porosity:se=0.01")
    assert code == 2, output
    assert "sweep spec key 'stop_when.targets.porosity'" in output and QUANTITY in output, output
    assert "Traceback" not in output
    code, output = run_sweep(spec, tmp_path / "other", cache_dir, "--stop-when", "porosity<0.01")
    assert code == 2 and "--stop-when: cannot read 'porosity<0.01'" in output, output
    assert not (tmp_path / "other").exists()
