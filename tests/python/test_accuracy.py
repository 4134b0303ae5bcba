"""The accuracy battery's bookkeeping on a tiny battery (one member, one
knob, two seeds): the error of a setting is the difference of the
ensembles' means with its standard error; the Pareto front is the set of
settings nothing beats in both speed and error."""
import json
import math
from pathlib import Path

import numpy as np
import pytest

from gouge import sweep
from gouge.analysis.pareto import pareto_front
from gouge.studies import accuracy
from sweep_support import TINY_SCENE


def test_pareto_front_keeps_only_settings_nothing_beats():
    # (speed, error): b beats a in both; c is fastest; d is most accurate.
    points = [(1.0, 0.5), (2.0, 0.4), (5.0, 0.9), (0.5, 0.1), (3.0, float("nan"))]
    assert pareto_front(points) == [3, 1, 2]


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
    assert (tmp_path / "figures" / "steady.png").exists()
    assert "integration.c_dt = 0.2" in accuracy.format_table(table)

    # Speed-ups from a quiet bench (bench/knob_speeds.py) replace the cases'
    # own where the file prices the setting in the member's cost state; the
    # errors, read from the same finished cases (nothing reruns), stay.
    priced = tmp_path / "speeds.json"
    priced.write_text(json.dumps({"states": {"dry-sliding": {"integration.c_dt=0.2": {"speedup": 1.25}}}}))
    again = accuracy.run(tmp_path, seeds=2, battery=[member], knob_table=[knob], cluster=sweep.Cluster(workers=2),
                         printer=lambda line: None, progress=False, speeds=priced, figures=tmp_path / "elsewhere")
    other2, = [r for r in again if r["knob"] == "integration.c_dt"]
    ref2, = [r for r in again if r["knob"] == "reference"]
    assert other2["speedup"] == 1.25 and other2["speedup_source"] == "bench dry-sliding"
    assert ref2["speedup_source"] == "cases" and other2["error"] == other["error"]
    assert (tmp_path / "elsewhere" / "steady.png").exists()
    # Tables of what has finished, running nothing: a case whose result is
    # gone stays pending and its setting's n drops; a member never started
    # is left out.
    folder = next(f for f in (tmp_path / "steady" / "cases").iterdir()
                  if json.loads((f / "case.json").read_text())["axes"]["integration.c_dt"] == 0.2)
    (folder / "status.json").write_text(json.dumps({"state": "pending"}))
    (folder / "results.json").unlink()
    said = []
    never = accuracy.Member("never", TINY_SCENE, member.protocol, member.observables)
    partial = accuracy.run(tmp_path, seeds=2, battery=[member, never], knob_table=[knob], printer=said.append,
                           progress=False, finished_only=True)
    other3, = [r for r in partial if r["knob"] == "integration.c_dt"]
    assert other3["n"] == 1 and {r["member"] for r in partial} == {"steady"}
    assert json.loads((folder / "status.json").read_text())["state"] == "pending", "a finished-only table ran a case"
    assert "battery member never: not started, left out" in said
    assert accuracy.setting_label("fluid.spacing", 3.0) == "fluid.spacing=3"
    assert accuracy.setting_label("fluid.model", "drained") == "fluid.model=drained"


def test_a_finished_only_table_of_a_battery_not_started_is_empty(tmp_path):
    said = []
    assert accuracy.run(tmp_path / "none", members=["loop-wet"], finished_only=True, printer=said.append) == []
    assert said == ["battery member loop-wet: not started, left out"]
    assert json.loads((tmp_path / "none" / "accuracy.json").read_text()) == []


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
        presets = [dict(sorted(k.keys_of(v).items())) for k in knobs if k.sets for v in k.values if v != k.reference]
        for case in cases[1:]:
            moved = {k: v for k, v, r in zip(spec.zipped, case, cases[0]) if v != r}
            assert len(moved) == 1 or dict(sorted(moved.items())) in presets, (member.name, case)
            # Each case is told apart: a preset's case is the preset, not its c_dt.
            knob, value = accuracy._knob_of(dict(zip(spec.zipped, case)), knobs)
            assert knob != "reference" and (knob == "accuracy") == (len(moved) > 1), (member.name, case)
        total += 8 * len(cases)
        if not member.wet:
            assert all(not k.wet for k in knobs)
    delay, = [m for m in accuracy.BATTERY if m.name == "delay-low-k"]
    assert [k.key for k in accuracy.member_knobs(delay, accuracy.KNOBS)] == ["integration.c_dt", "fluid.n_f",
                                                                             "accuracy"]
    assert "integration.skin" not in [k.key for k in accuracy.KNOBS]
    assert total == 448


def test_the_presets_alone_are_run_against_the_reference_time_knobs():
    # More seeds for the presets only (``--knobs accuracy``): the reference
    # case must still set the reference c_dt and n_f, not the scene's
    # defaults, so that its cases are those of the whole battery.
    from pathlib import Path
    from gouge.sweep.spec import parse_spec
    wet, = [m for m in accuracy.BATTERY if m.name == "loop-wet"]
    preset, = [k for k in accuracy.KNOBS if k.key == "accuracy"]
    spec = parse_spec(accuracy.member_spec(wet, [preset], 8, Path(__file__).resolve().parents[2]))
    cases = [dict(zip(spec.zipped, c)) for c in zip(*spec.zipped.values())]
    single = {k.key: k.reference for k in accuracy.KNOBS if not k.sets}
    assert cases == [{key: single[key] for key in ("integration.c_dt", "fluid.n_f")},
                     preset.keys_of("balanced"), preset.keys_of("fast")]
    assert [accuracy._knob_of(c, [preset]) for c in cases] == [("reference", None), ("accuracy", "balanced"),
                                                               ("accuracy", "fast")]


def test_the_preset_knob_sets_what_the_server_does():
    # The battery's preset cases move c_dt and n_f to the values the server
    # resolves "accuracy": NAME to (server/core/scene/accuracy_preset.cpp).
    import subprocess
    from pathlib import Path
    from gouge.server import find_server_binary
    scene_tool = Path(find_server_binary()).with_name("gouge-scene")
    preset, = [k for k in accuracy.KNOBS if k.key == "accuracy"]
    for name in preset.values:
        scene = json.dumps({"accuracy": name, "fluid": {}})
        resolved = json.loads(subprocess.run([str(scene_tool), "-"], input=scene, capture_output=True, text=True,
                                             check=True).stdout)
        reference = {k.key: k.reference for k in accuracy.KNOBS if not k.sets}
        wanted = dict(reference, **preset.keys_of(name))
        assert resolved["integration"]["c_dt"] == wanted["integration.c_dt"], name
        assert resolved["fluid"]["n_f"] == wanted["fluid.n_f"], name


def test_the_committed_preset_table_is_what_its_finished_cases_give(tmp_path):
    # studies/accuracy-presets.jsonl.gz keeps the cases' results.json, not
    # their run files: tabulating them again (as studies/README.md's command
    # does) must give the committed table, studies/accuracy-presets.csv, to
    # the byte.
    from gouge.sweep.archive import unpack

    studies = Path(__file__).resolve().parents[2] / "studies"
    unpack(studies / "accuracy-presets.jsonl.gz", tmp_path)
    accuracy.run(tmp_path, members=["loop-wet"], knobs=["accuracy"], finished_only=True,
                 speeds=studies.parent / "docs" / "figures" / "accuracy" / "speeds.json",
                 figures=tmp_path / "figures", printer=lambda line: None)
    assert (tmp_path / "accuracy.csv").read_text() == (studies / "accuracy-presets.csv").read_text()


def test_the_committed_preset_cases_keep_their_ids(tmp_path):
    # A case's id hashes its resolved scene, its protocol (name and settings
    # as the spec gives them, with this case's protocol axes) and the server
    # build. With the scene and build each case.json recorded, the spec the
    # study ran gives every case the id of its folder again: the protocols'
    # names and settings serialise as they did.
    from gouge.sweep.archive import unpack
    from gouge.sweep.cases import case_id, protocol_of_case
    from gouge.sweep.spec import parse_spec

    unpack(Path(__file__).resolve().parents[2] / "studies" / "accuracy-presets.jsonl.gz", tmp_path)
    folder = tmp_path / "loop-wet"
    recorded = json.loads((folder / "sweep.json").read_text())
    spec = parse_spec(recorded["spec"])
    for cid in recorded["cases"]:
        case = json.loads((folder / "cases" / cid / "case.json").read_text())
        protocol = protocol_of_case(spec, case["axes"])
        assert protocol == case["protocol"]
        assert case_id(case["resolved_scene"], protocol, case["server"]) == cid
