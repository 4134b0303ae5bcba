"""Closed-loop injection on a real server (the quick wet layer, coarse
steps): each controller does what it says, at the moment it says."""

import numpy as np
import pytest

from gouge import Server, experiments
from gouge.injection_control import injection_control

QUICK = dict(hold=300.0, sample_every=25.0, arrest_window=150.0, failure_window=150.0, observe_after=3000.0,
             settle_max=3000.0, step_over_sigma_n=0.04)


@pytest.fixture
def wet(cache_dir):
    with Server(scene=experiments.QUICK_WET_SCENE, cache=cache_dir) as s, s.client() as c:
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
