"""Closed-loop injection on a real server (the quick wet layer, coarse
steps): each controller does what it says, at the moment it says."""

import numpy as np
import pytest

from gouge import Server
from gouge.protocols.injection_control import injection_control
from gouge.protocols.loop import QUICK_WET_SCENE

QUICK = dict(hold=300.0, sample_every=25.0, arrest_window=150.0, failure_window=150.0, observe_after=3000.0,
             settle_max=3000.0, step_over_sigma_n=0.04)


@pytest.fixture
def wet(cache_dir):
    with Server(scene=QUICK_WET_SCENE, cache=cache_dir) as s, s.client() as c:
        yield c


def test_no_action_keeps_raising_the_pressure_and_the_layer_fails(wet):
    r = injection_control(wet, controller="none", **QUICK)
    assert r.settled and r.triggered and r.failed and not r.actions
    p = r.series["p_inj"]
    assert np.all(np.diff(p) >= 0)  # the plan only goes up
    assert r.slip_after_trigger > 0.1 and r.peak_velocity_after_trigger > 1e-3


def test_the_traffic_light_shuts_in_after_its_reaction_time_and_stays_shut(wet):
    r = injection_control(wet, controller="traffic_light", reaction_time=100.0, **QUICK)
    assert r.triggered and len(r.actions) == 1
    sigma_n = wet.query().sigma_n
    assert r.actions[0]["loads_E"] == {"p_inj": pytest.approx(0.2 * sigma_n, rel=1e-12)}
    assert 100.0 - 1e-6 <= r.action_time - r.trigger_time < 100.0 + 1.0  # one time step of slack
    t, p = r.series["time"], r.series["p_inj"]
    assert np.all(p[t > r.action_time] == pytest.approx(0.2 * sigma_n, rel=1e-12))
    if r.arrested:
        assert r.arrest_time >= r.action_time and r.time_to_arrest == r.arrest_time - r.trigger_time


def test_the_ceiling_lowers_the_pressure_by_its_drop_each_time(wet):
    r = injection_control(wet, controller="ceiling", drop_over_sigma_n=0.02, **QUICK)
    sigma_n = wet.query().sigma_n
    assert r.triggered and r.actions
    t, p = r.series["time"], r.series["p_inj"]
    for action in r.actions:
        before = p[t <= action["time_t0"]][-1]  # the sample it acted on
        assert action["loads_E"]["p_inj"] == pytest.approx(max(0.2 * sigma_n, before - 0.02 * sigma_n), rel=1e-9)


def test_settings_are_checked(wet):
    with pytest.raises(ValueError, match="controller = 'stoplight': allowed none, traffic_light, ceiling"):
        injection_control(wet, controller="stoplight")
    with pytest.raises(ValueError, match="red_velocity > amber_velocity"):
        injection_control(wet, red_velocity=1e-5, amber_velocity=1e-4)


def test_a_family_gives_each_controller_the_run_it_would_have_alone(cache_dir, tmp_path):
    # The shared run is checkpointed where the first controller would act;
    # each variant restores it. Each variant's samples must equal, bit for
    # bit, those of that controller run alone on a fresh server.
    from gouge.protocols.injection_control import InjectionControlSettings, injection_control_family
    settings = InjectionControlSettings(**QUICK)
    variants = [{"controller": "none"}, {"controller": "traffic_light", "reaction_time": 100.0},
                {"controller": "ceiling", "drop_over_sigma_n": 0.02}]
    with Server(scene=QUICK_WET_SCENE, cache=cache_dir, run_file=tmp_path / "family.h5") as s, \
            s.client() as c:
        family = injection_control_family(c, settings, variants)
    assert family["branch_time_t0"] > 0 and len(family["variants"]) == 3
    for variant, member in zip(variants, family["variants"]):
        with Server(scene=QUICK_WET_SCENE, cache=cache_dir) as s, s.client() as c:
            alone = injection_control(c, settings, **variant)
        got = member["result"]
        assert got.controller == variant["controller"]
        for key in alone.series:
            assert np.array_equal(got.series[key], alone.series[key]), (variant, key)
        assert got.actions == alone.actions and got.scalars() == alone.scalars()
    # The branch point comes before any variant's trigger.
    assert all(m["result"].trigger_time >= family["branch_time_t0"] for m in family["variants"])


def test_a_family_refuses_variants_that_differ_in_the_shared_run(wet):
    from gouge.protocols.injection_control import InjectionControlSettings, injection_control_family
    with pytest.raises(ValueError, match="hold cannot differ between variants"):
        injection_control_family(wet, InjectionControlSettings(**QUICK), [{"controller": "none", "hold": 10.0}])


def test_the_family_protocol_of_a_sweep_case_reports_each_variant(cache_dir, tmp_path):
    from gouge.sweep.protocol_spec import ProtocolSpec, run_protocol
    variants = [{"controller": "none"}, {"controller": "traffic_light", "red_velocity": 1e-3}]
    spec = ProtocolSpec(name="injection_control_family", settings=dict(QUICK, variants=variants))
    with Server(scene=QUICK_WET_SCENE, cache=cache_dir, run_file=tmp_path / "run.h5") as s, \
            s.client() as c:
        out = run_protocol(c, spec, log=lambda line: None)
    assert [m["label"] for m in out["variants"]] == ["none", "traffic_light,red_velocity=0.001"]
    assert out["scalars"]["none:triggered"] == 1.0 and out["scalars"]["branch_time_t0"] > 0
    assert out["scalars"]["traffic_light,red_velocity=0.001:actions"] == 1
    # What the case writes is what shut-in-study reads.
    import json
    from gouge.studies import shut_in as shut_in_study
    case = tmp_path / "sweep" / "cases" / "one"
    case.mkdir(parents=True)
    (tmp_path / "sweep" / "sweep.json").write_text("{}")
    (case / "scene.json").write_text(json.dumps(QUICK_WET_SCENE))
    (case / "results.json").write_text(json.dumps(dict(out, case_id="one", seed=3), default=float))
    rows = shut_in_study.case_rows(tmp_path / "sweep")
    assert [r["label"] for r in rows] == ["none", "traffic_light,red_velocity=0.001"]
    assert rows[0]["triggered"] and rows[0]["slip_after_trigger_d"] > 0
