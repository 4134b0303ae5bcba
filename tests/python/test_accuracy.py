"""The accuracy battery's bookkeeping on a tiny battery (one member, one
knob, two seeds): the error of a setting is the difference of the
ensembles' means with its standard error; the Pareto front is the set of
settings nothing beats in both speed and error."""
import json
import math

import numpy as np
import pytest

from gouge import accuracy, sweep
from sweep_support import TINY_SCENE


def test_pareto_front_keeps_only_settings_nothing_beats():
    # (speed, error): b beats a in both; c is fastest; d is most accurate.
    points = [(1.0, 0.5), (2.0, 0.4), (5.0, 0.9), (0.5, 0.1), (3.0, float("nan"))]
    assert accuracy.pareto_front(points) == [3, 1, 2]


def test_a_tiny_battery_compares_each_setting_with_the_reference(tmp_path, cache_dir):
    member = accuracy.Member("steady", TINY_SCENE,
                             {"name": "steady_shear", "settings": {"tau_over_sigma_n": [0.45], "hold": 300.0,
                                                                    "window": 150.0, "sample_every": 25.0}},
                             {"velocity_d_per_t0_at_0.45": 0.1}, relative=["velocity_d_per_t0_at_0.45"])
    knob = accuracy.Knob("integration.c_dt", 0.15, [0.15, 0.2])
    table = accuracy.run(tmp_path, seeds=2, battery=[member], knob_table=[knob], cluster=sweep.Cluster(workers=2),
                         printer=lambda line: None, progress=False)
    ref, = [r for r in table if r["knob"] == "reference"]
    other, = [r for r in table if r["knob"] == "integration.c_dt"]
    assert other["value"] == 0.2 and ref["n"] == other["n"] == 2
    by_c_dt = {}
    for folder in (tmp_path / "steady" / "cases").iterdir():
        r = json.loads((folder / "results.json").read_text())
        by_c_dt.setdefault(r["axes"]["integration.c_dt"], []).append(r["scalars"]["velocity_d_per_t0_at_0.45"])
    a, b = np.array(by_c_dt[0.15]), np.array(by_c_dt[0.2])
    assert other["error"] == pytest.approx(abs(b.mean() - a.mean()) / abs(a.mean()), rel=1e-12)
    se = math.hypot(a.std(ddof=1) / math.sqrt(2), b.std(ddof=1) / math.sqrt(2)) / abs(a.mean())
    assert other["error_stderr"] == pytest.approx(se, rel=1e-12)
    assert other["grain_steps_per_s"] > 0
    # The speed is simulated time per wall second of the protocol: a larger
    # time step is faster, whatever the overhead of starting a case.
    speeds = {}
    for folder in (tmp_path / "steady" / "cases").iterdir():
        r = json.loads((folder / "results.json").read_text())
        # The protocol's time excludes starting the server and preparing.
        assert 0 < r["protocol_wall_time_s"] < r["wall_time_s"] and r["simulated_t0_per_wall_s"] > 0
        speeds.setdefault(r["axes"]["integration.c_dt"], []).append(r["simulated_t0_per_wall_s"])
    assert other["speedup"] == pytest.approx(np.median(speeds[0.2]) / np.median(speeds[0.15]), rel=1e-12)
    assert ref["speedup"] == pytest.approx(1.0)
    assert (tmp_path / "accuracy.csv").exists()
    assert (tmp_path / "figures" / "steady_velocity_d_per_t0_at_0.45.png").exists()
    assert "integration.c_dt = 0.2" in accuracy.format_table(table)


def test_unknown_members_and_knobs_are_refused(tmp_path):
    with pytest.raises(ValueError, match="unknown battery members.*allowed"):
        accuracy.run(tmp_path, members=["loop-dryy"])
    with pytest.raises(ValueError, match="unknown knobs.*allowed"):
        accuracy.run(tmp_path, knobs=["integration.dt"])


def test_every_member_of_the_battery_is_a_valid_sweep(tmp_path):
    # The whole battery at 8 seeds: each member's spec passes the sweep
    # reader, moves one knob at a time, and only the knobs it names.
    from pathlib import Path
    from gouge.sweep.spec import parse_spec
    root = Path(__file__).resolve().parents[2]
    total = 0
    for member in accuracy.BATTERY:
        spec = parse_spec(accuracy.member_spec(member, accuracy.KNOBS, 8, root))
        knobs = accuracy.member_knobs(member, accuracy.KNOBS)
        cases = list(zip(*spec.zipped.values()))
        # The reference, then each knob's other values.
        assert len(cases) == 1 + sum(len(k.values) - 1 for k in knobs), member.name
        for case in cases[1:]:
            moved = [k for k, v, r in zip(spec.zipped, case, cases[0]) if v != r]
            assert len(moved) == 1, (member.name, case)
        total += 8 * len(cases)
        if not member.wet:
            assert all(not k.wet for k in knobs)
    delay, = [m for m in accuracy.BATTERY if m.name == "delay-low-k"]
    assert [k.key for k in accuracy.member_knobs(delay, accuracy.KNOBS)] == ["integration.c_dt", "fluid.n_f"]
    assert "integration.skin" not in [k.key for k in accuracy.KNOBS]
    assert total == 384
