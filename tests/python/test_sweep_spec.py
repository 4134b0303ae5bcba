"""The sweep spec is refused before anything runs, with the key, the value and
what is allowed; planning resolves scenes through the server's own reader."""
import copy

import pytest

from gouge import sweep
from gouge.sweep import cases as sweep_cases
from gouge.sweep.spec import SpecError, parse_spec
from sweep_support import changed

SCENE = {"name": "spec-test", "grains": {"interior": 300, "aspect": 2.0, "seed": 3},
         "integration": {"c_dt": 0.2}}
GOOD = {"scene": SCENE, "axes": {"grid": {"contact.mu_g": [0.4, 0.5]}}, "seeds": 2,
        "protocol": {"name": "steady_shear", "settings": {"tau_over_sigma_n": [0.4]}}}


def with_change(path, value):
    return changed(GOOD, path, value)


@pytest.mark.parametrize("path, value, key, allowed", [
    (("colour",), "red", "colour", "unknown key"),
    (("protocol",), KeyError, "protocol", "required"),
    (("seeds",), 0, "seeds", "count from 1"),
    (("seeds",), [1, 1], "seeds", "distinct"),
    (("seeds",), "eight", "seeds", "positive count"),
    (("axes", "grid", "contact.mu_g"), [], "axes.grid.contact.mu_g", "non-empty list"),
    (("axes", "grid", "contact.mu_g"), 0.5, "axes.grid.contact.mu_g", "non-empty list"),
    (("axes", "grid", "contact.mu_g"), [0.4, 0.4], "axes.grid.contact.mu_g", "distinct"),
    (("axes", "grid", "contact.mu_g"), [0.4, float("nan")], "axes.grid.contact.mu_g", "finite"),
    (("axes", "grid", "grains.seed"), [1, 2], "axes.grid", "seeds"),
    (("axes", "grid", "mu_g"), [1, 2], "axes.grid", "dotted scene key"),
    (("axes", "zip"), {"load.tau": [1e-4, 2e-4], "fluid.k_c": [1e-6]}, "axes.zip", "equal length"),
    (("axes", "zip"), {"load.tau": [1e-4, 1e-4], "fluid.k_c": [1e-6, 1e-6]}, "axes.zip", "distinct cases"),
    (("axes", "zip"), {"load.tau": [1e-4, 1e-4]}, "axes.zip", "distinct cases"),
    (("axes", "shuffle"), {}, "axes.shuffle", "unknown key"),
    (("protocol", "name"), "hysteresis", "protocol.name", "one of loop, steady_shear"),
    (("protocol", "settings", "hold"), -5, "protocol.settings.hold", "non-negative"),
    (("protocol", "settings", "hold"), "long", "protocol.settings.hold", "float"),
    (("protocol", "settings", "taus"), [0.4], "protocol.settings.taus", "unknown setting"),
    (("protocol", "settings", "tau_over_sigma_n"), [], "protocol.settings.tau_over_sigma_n", "non-empty"),
    (("limits", "wall_time_s"), 0, "limits.wall_time_s", "> 0"),
    (("limits", "cpu"), 3, "limits.cpu", "unknown key"),
    (("checkpoint_every_s",), float("inf"), "checkpoint_every_s", "finite"),
    (("retries",), 11, "retries", "0 to 10"),
    (("scene",), "missing/scene.json", "scene", "readable scene file"),
])
def test_bad_spec_is_refused_with_key_value_and_rule(path, value, key, allowed):
    with pytest.raises(SpecError) as e:
        parse_spec(with_change(path, value))
    assert e.value.key == key
    assert allowed in e.value.allowed, str(e.value)
    assert key in str(e.value)


def test_a_zip_axis_may_repeat_a_value_when_the_cases_differ():
    # One knob at a time away from a reference (the accuracy battery): each
    # key repeats its reference value, no two cases are the same.
    zipped = {"integration.c_dt": [0.1, 0.05, 0.1], "contact.mu_g": [0.5, 0.5, 0.4]}
    spec = parse_spec(dict(GOOD, axes={"zip": zipped}))
    assert spec.zipped == zipped


def test_loop_protocol_needs_a_setup_and_known_settings():
    with pytest.raises(SpecError, match="protocol.settings.setup"):
        parse_spec(dict(GOOD, protocol={"name": "loop", "settings": {"hold": 100}}))
    with pytest.raises(SpecError, match="protocol.settings.holdd.*unknown setting"):
        parse_spec(dict(GOOD, protocol={"name": "loop", "settings": {"setup": "A", "holdd": 1}}))
    assert parse_spec(dict(GOOD, protocol={"name": "loop", "settings": {"setup": "B"}})).protocol.name == "loop"


def test_a_loops_way_down_may_be_held_longer_but_not_past_its_cap():
    loop = {"name": "loop", "settings": {"setup": "B", "hold": 4000, "max_hold": 12000, "down_hold": 16000}}
    with pytest.raises(SpecError) as e:
        parse_spec(dict(GOOD, protocol=loop))
    assert e.value.key == "protocol.settings.down_hold" and "16000" in str(e.value) and "12000" in str(e.value)
    loop["settings"]["down_max_hold"] = 48000
    assert parse_spec(dict(GOOD, protocol=loop)).protocol.settings["down_hold"] == 16000


def test_a_controller_family_names_what_its_variants_may_change():
    def family(**settings):
        return dict(GOOD, protocol={"name": "injection_control_family", "settings": settings})
    with pytest.raises(SpecError, match="protocol.settings.variants.*non-empty list"):
        parse_spec(family())
    with pytest.raises(SpecError, match=r"protocol.settings.variants\[1\].hold.*the rest is shared"):
        parse_spec(family(variants=[{"controller": "none"}, {"hold": 10}]))
    with pytest.raises(SpecError, match="protocol.settings.controller.*one of none, traffic_light, ceiling"):
        parse_spec(family(variants=[{"controller": "stoplight"}]))
    with pytest.raises(SpecError, match="differ from each other"):
        parse_spec(family(variants=[{"controller": "none"}, {"controller": "none"}]))
    with pytest.raises(SpecError, match="protocol.settings.holdd.*unknown setting"):
        parse_spec(family(variants=[{"controller": "none"}], holdd=1))
    spec = parse_spec(family(variants=[{"controller": "none"}, {"red_velocity": 1e-3}], hold=100))
    assert spec.protocol.name == "injection_control_family"


def test_function_protocol_must_name_an_importable_function():
    with pytest.raises(SpecError, match="protocol.function.*cannot be imported"):
        parse_spec(dict(GOOD, protocol={"name": "function", "function": "no_such_module:f"}))
    with pytest.raises(SpecError, match="has no function 'nothing'"):
        parse_spec(dict(GOOD, protocol={"name": "function", "function": "gouge.protocols:nothing"}))
    spec = parse_spec(dict(GOOD, protocol={"name": "function", "function": "gouge.protocols.shut_in:shut_in"}))
    assert spec.protocol.function == "gouge.protocols.shut_in:shut_in"


def test_axes_and_seeds_expand_to_every_combination():
    spec = parse_spec(dict(GOOD, axes={"grid": {"contact.mu_g": [0.4, 0.5], "grains.aspect": [1.0, 2.0]},
                                       "zip": {"load.tau": [1e-4, 2e-4], "contact.kt_over_kn": [0.5, 0.4]}},
                           seeds=[4, 9]))
    combos = sweep_cases.combinations(spec)
    assert len(combos) == 2 * 2 * 2
    assert {(c["load.tau"], c["contact.kt_over_kn"]) for c in combos} == {(1e-4, 0.5), (2e-4, 0.4)}
    planned = sweep_cases.plan(spec)
    assert len(planned) == 16 and len({c.id for c in planned}) == 16
    assert sorted({c.seed for c in planned}) == [4, 9]
    first = planned[0]
    assert first.resolved["grains"]["seed"] == first.seed
    assert first.resolved["contact"]["mu_g"] == first.axes["contact.mu_g"]


def test_case_id_is_stable_and_follows_what_determines_the_result():
    a = sweep_cases.plan(parse_spec(GOOD))
    b = sweep_cases.plan(parse_spec(copy.deepcopy(GOOD)))
    assert [c.id for c in a] == [c.id for c in b]
    other = copy.deepcopy(GOOD)
    other["protocol"]["settings"]["hold"] = 999.0
    c = sweep_cases.plan(parse_spec(other))
    assert not {x.id for x in a} & {x.id for x in c}


def test_an_unknown_axis_key_is_a_spec_error_but_a_bad_value_fails_its_case_only():
    with pytest.raises(SpecError, match="grains.colour"):
        sweep_cases.plan(parse_spec(dict(GOOD, axes={"grid": {"grains.colour": [1, 2]}})))
    planned = sweep_cases.plan(parse_spec(dict(GOOD, axes={"grid": {"grains.d_min": [0.8, 1.5]}}, seeds=1)))
    refused = [c for c in planned if c.refusal]
    assert len(refused) == 1 and refused[0].axes["grains.d_min"] == 1.5
    assert "grains.d_min" in refused[0].refusal


def test_built_in_scene_names_are_resolved_and_unknown_ones_refused():
    planned = sweep_cases.plan(parse_spec(dict(GOOD, scene="dry-1k", axes=None, seeds=1)))
    assert planned[0].resolved["grains"]["interior"] == 1000
    with pytest.raises(SpecError, match="scene"):
        sweep_cases.plan(parse_spec(dict(GOOD, scene="dry-3k", seeds=1)))


def test_status_of_a_folder_that_is_no_sweep_says_so(tmp_path):
    with pytest.raises(FileNotFoundError, match="not a sweep folder"):
        sweep.status(tmp_path)


def test_protocol_settings_can_be_axes_and_are_checked_per_case():
    spec = parse_spec(dict(GOOD, axes={"grid": {"protocol.settings.hold": [100.0, 200.0]}}, seeds=1))
    planned = sweep_cases.plan(spec)
    assert [c.protocol["settings"]["hold"] for c in planned] == [100.0, 200.0]
    assert planned[0].id != planned[1].id and planned[0].resolved == planned[1].resolved
    with pytest.raises(SpecError, match="protocol.settings.hold.*non-negative"):
        sweep_cases.plan(parse_spec(dict(GOOD, axes={"grid": {"protocol.settings.hold": [100.0, -1.0]}})))
    with pytest.raises(SpecError, match="protocol.settings.holdd.*unknown setting"):
        sweep_cases.plan(parse_spec(dict(GOOD, axes={"grid": {"protocol.settings.holdd": [1.0]}})))
    with pytest.raises(SpecError, match="'protocol.settings.NAME'"):
        parse_spec(dict(GOOD, axes={"grid": {"protocol.hold": [1.0]}}))
