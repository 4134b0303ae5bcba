"""The P_inj step protocol: its analysis against the series solution it is
measured by, and one live step on the wet test layer."""
import json
import math

import numpy as np
import pytest

from gouge import Server
from gouge.analysis.diffusion import (analyse, consolidation, consolidation_deviation, ramped_series_fraction,
                                      series_fraction, series_half_rise)
from gouge.protocols.pressure_step import PressureStepSettings, pressure_step


def test_the_series_solution_is_the_diffusion_curve():
    t_diff = 100.0
    # At t = t_diff one mode is left: 1 − (4/pi)·e^{-1} to 1e-4 (the next term
    # is (4/(3pi))·e^{-9}).
    assert series_fraction(np.array([t_diff]), t_diff)[0] == pytest.approx(1 - 4 / math.pi / math.e, abs=1e-4)
    assert series_fraction(np.array([0.0]), t_diff)[0] == pytest.approx(0.0, abs=0.01)
    half = series_half_rise(t_diff)
    assert series_fraction(np.array([half]), t_diff)[0] == pytest.approx(0.5, abs=1e-9)


def test_the_ramped_series_is_the_step_response_averaged_over_the_ramp():
    # Duhamel: a linear rise over T is (1/T)∫_0^min(t,T) f(t − s) ds. Checked
    # against the trapezoidal rule on 20001 nodes (error ~ T²·max|f''|/(12·N²)
    # over T, below 1e-7 here; f'' is bounded away from t = 0).
    t_diff, ramp = 100.0, 250.0
    for t in (40.0, 250.0, 400.0):
        s = np.linspace(0.0, min(t, ramp), 20001)
        quadrature = np.trapz(series_fraction(t - s, t_diff), s) / ramp
        assert ramped_series_fraction(np.array([t]), t_diff, ramp)[0] == pytest.approx(quadrature, abs=2e-6)
    # A vanishing ramp is the step; long after the ramp the boundary's value.
    t = np.array([30.0, 120.0])
    assert np.allclose(ramped_series_fraction(t, t_diff, 1e-6), series_fraction(t, t_diff), atol=1e-7)
    assert ramped_series_fraction(np.array([ramp + 20 * t_diff]), t_diff, ramp)[0] == pytest.approx(1.0, abs=1e-9)
    half = series_half_rise(t_diff, ramp)
    assert ramped_series_fraction(np.array([half]), t_diff, ramp)[0] == pytest.approx(0.5, abs=1e-9)
    # A curve that is the consolidation series has no deviation from it; the
    # rigid series, against t_c = 1.5 t_diff, misses it by the gap between them.
    tt = np.linspace(5.0, 800.0, 200)
    curve = 2e-5 * ramped_series_fraction(tt, 150.0, ramp)
    assert consolidation_deviation(tt, curve, 2e-5, 150.0, ramp) < 1e-12
    gap = np.max(np.abs(ramped_series_fraction(tt, 100.0, ramp) - ramped_series_fraction(tt, 150.0, ramp)))
    assert consolidation_deviation(tt, 2e-5 * ramped_series_fraction(tt, 100.0, ramp), 2e-5, 150.0, ramp) \
        == pytest.approx(gap, rel=1e-12)


def test_a_curve_that_is_the_series_has_no_error_and_a_slower_one_shows_it():
    t_diff, step = 80.0, 5e-5
    t = np.linspace(2.0, 320.0, 160)
    exact = analyse(t, step * series_fraction(t, t_diff), step, t_diff)
    # Sampling every 2 t0 and linear interpolation: 1e-3 on the half rise; the
    # late-time fit over 0.6 < f < 0.97 still sees the second mode (e^{-8t/t_diff}
    # relative): 3 %.
    assert abs(exact["half_rise_error"]) < 1e-3
    assert abs(exact["time_constant_error"]) < 0.03
    assert exact["max_deviation"] < 1e-12 and exact["overshoot"] < 1e-3
    slower = analyse(t, step * series_fraction(t, 1.25 * t_diff), step, t_diff)
    assert slower["half_rise_error"] == pytest.approx(0.25, abs=0.01)
    assert slower["time_constant_error"] == pytest.approx(0.25, abs=0.05)


def test_consolidation_adds_the_skeleton_to_the_storage():
    # A layer 20 d̄ thick swelling 0.004 d̄ under a 1e-4 E rise: M = 0.5 E;
    # with β·φ = 10/E · 0.4 = 4/E the storage grows by 1/(M·β·φ) = 0.5.
    out = consolidation(1e-4, 20.0, 0.004, 10.0, 0.4, 100.0)
    assert out["constrained_modulus_E"] == pytest.approx(0.5)
    assert out["consolidation_diffusion_time_t0"] == pytest.approx(150.0)
    assert out["consolidation_half_rise_t0"] == pytest.approx(series_half_rise(150.0))
    # No swelling measured (a drained layer, or no data): nothing to say.
    assert math.isnan(consolidation(1e-4, 20.0, 0.0, 10.0, 0.4, 100.0)["constrained_modulus_E"])


def test_a_live_step_on_the_wet_test_layer(wet_scene_file, cache_dir):
    with Server(scene=wet_scene_file, cache=cache_dir) as s, s.client(timeout=60) as c:
        out = pressure_step(c, PressureStepSettings(diffusion_times=3.0, settle_max=3000.0))
    sc = out["scalars"]
    assert sc["diffusion_time_t0"] > 0
    assert all(math.isfinite(sc[k]) for k in ("half_rise_t0", "series_half_rise_t0", "overshoot"))
    rise = np.asarray(out["series"]["top_pressure_rise_E"])
    assert rise[-1] > 0.5 * out["step_E"]  # the step reached the top after three diffusion times
    print({k: round(v, 4) if isinstance(v, float) else v for k, v in sc.items()})
    # The rising pressure unloads the skeleton, which swells and draws fluid:
    # the rise is slower than through a rigid skeleton and, the skeleton
    # needing time to swell, no slower than consolidation with the modulus
    # of its final swelling (measured: 9.5 between 7.7 and 11.1 t0).
    assert out["series"]["thickness_change_d"][-1] > 0
    assert 0 < sc["constrained_modulus_E"] < 10
    assert sc["series_half_rise_t0"] < sc["half_rise_t0"] < sc["consolidation_half_rise_t0"]


def test_a_drained_layer_follows_the_step_at_once(wet_scene_file, cache_dir):
    import json
    scene = json.loads(open(wet_scene_file).read())
    scene["fluid"] = dict(scene.get("fluid", {}), model="drained")
    with Server(scene=scene, cache=cache_dir) as s, s.client(timeout=60) as c:
        out = pressure_step(c, PressureStepSettings(settle_max=2000.0))
    sc = out["scalars"]
    assert sc["half_rise_t0"] == 0.0 and sc["time_constant_t0"] == 0.0
    assert sc["overshoot"] == pytest.approx(0.0, abs=1e-12)  # P_top is P_inj exactly


#: The form that passes the consolidation test (docs/accuracy.md).
VALIDATED = {"coupling": "compact", "grid": "cells", "spacing": 2.0, "grain_drag": True,
             "grain_drag_law": "single_grain"}
CONSOLIDATION_SETTINGS = PressureStepSettings(tau_over_sigma_n=0.0, ramp=1500.0, diffusion_times=8.0,
                                              samples_per_diffusion_time=50, settle_max=40000.0,
                                              settle_pressure_over_sigma_n=1e-4)


def test_a_layer_at_rest_follows_consolidation_on_the_validated_form(cache_dir):
    # The consolidation test (docs/accuracy.md, "The consolidation test, at
    # rest"): a 600-grain layer prepared at tau = 0 (at rest: no drift of the
    # top pressure), k_c = 3e-8 d̄² so that t_diff ≈ 3200 t0 is about ten
    # elastic periods, P_inj + 0.05 σ_n ramped over 1500 t0 (no elastic
    # impulse), settled until the top pressure is within 1e-4 σ_n of P_inj
    # (what is left of the preparation's pressure is counted in the rise),
    # watched 8 t_diff so that the final swelling, and with it M, is reached.
    # The top pressure must stay within 5 % of the step of the ramped
    # consolidation series, c_v = (k/η)/(φβ + 1/M), over the whole watch, on
    # the validated form (compact coupling, 2 d̄ cells, the grains'
    # single-grain drag).
    # Measured on 8 packings (M from a drained step there): within 0.05 on 7;
    # seed 3 is checked here. The central coupling on 2 d̄ wall rows missed by
    # 0.50–1.7, the compact one without the drag by 0.37–0.72.
    scene = {"name": "consolidation", "grains": {"interior": 600, "aspect": 1.0, "seed": 3},
             "fluid": dict(VALIDATED, k_c=3e-8), "load": {"tau_over_sigma_n": 0.0}}
    with Server(scene=scene, cache=cache_dir) as s, s.client(timeout=120) as c:
        out = pressure_step(c, CONSOLIDATION_SETTINGS)
        fluid = json.loads(c.info().scene_json)["fluid"]
    sc = out["scalars"]
    print({k: round(v, 4) if isinstance(v, float) else v for k, v in sc.items()})
    assert (fluid["coupling"], fluid["grid"], fluid["spacing"], fluid["grain_drag"]) == ("compact", "cells", 2.0, True)
    assert sc["settled"]
    # The rigid-skeleton series is far off (0.2 of the step): what is
    # compared is the consolidation one, which needs the skeleton's storage.
    assert sc["max_deviation"] > 0.1
    assert sc["consolidation_max_deviation"] < 0.05


@pytest.mark.parametrize("spacing", [1.0, 2.0])
def test_an_elastic_lattice_follows_consolidation_within_two_percent(cache_dir, spacing):
    # Equal discs in hexagonal rows: no rattlers, no rearrangement, so what is
    # left is the coupling's numerics. Measured: 0.003 of the step at 1 d̄
    # (docs/accuracy.md), with M from the layer's own swelling here (the
    # drained step gives 1.55 E against 1.45 E from the swelling; the test of
    # docs/accuracy.md takes the drained one). Tolerance: the 2 % the
    # acceptance asks on the lattice.
    scene = {"name": "consolidation-lattice", "grains": {"interior": 600, "aspect": 1.0, "seed": 1,
                                                          "layout": "lattice"},
             "fluid": dict(VALIDATED, k_c=3e-8, spacing=spacing), "load": {"tau_over_sigma_n": 0.0}}
    with Server(scene=scene, cache=cache_dir) as s, s.client(timeout=120) as c:
        out = pressure_step(c, CONSOLIDATION_SETTINGS)
    sc = out["scalars"]
    assert sc["settled"]
    assert sc["consolidation_max_deviation"] < 0.02
