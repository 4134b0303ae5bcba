"""The layered 1D consolidation solve (gouge.analysis.diffusion.
layered_ramped_fraction), against the series solution it must reduce to on
a uniform layer, and against the exact steady state and the series'
diffusion time a layered one must keep."""
import math

import numpy as np

from gouge.analysis.diffusion import layered_ramped_fraction, ramped_series_fraction

HEIGHT = 24.0   # [d̄]
ETA = 1.0       # [E·t0]
K = 5e-9        # [d̄²]
STORAGE = 3.0   # [1/E]: β·φ + 1/M
T_DIFF = 4 * HEIGHT ** 2 * STORAGE * ETA / (math.pi ** 2 * K)


def test_a_uniform_layer_follows_the_series_solution():
    t = np.linspace(0.0, 6 * T_DIFF, 300)
    for ramp in (0.0, 0.3 * T_DIFF):
        layered = layered_ramped_fraction(t, [HEIGHT / 2], [K], [STORAGE], ETA, HEIGHT, ramp)
        series = ramped_series_fraction(t, T_DIFF, ramp)
        # 240 cells and 4000 Crank–Nicolson steps: the top cell sits 1/480 of
        # the layer below the sealed face and the step's first instants are
        # resolved to t_diff/670; 2e-3 of the step covers both (measured 7e-4
        # with the ramp, the step's start is the larger).
        assert np.max(np.abs(layered - series)) < 2e-3


def test_a_layered_medium_ends_at_the_step_and_its_slow_layer_sets_the_pace():
    t = np.linspace(0.0, 80 * T_DIFF, 400)
    rows = np.linspace(0.5, HEIGHT - 0.5, 24)
    # The upper half ten times less permeable: its own diffusion time alone
    # is 10/4 of the uniform layer's, so the top rises far later.
    k = np.where(rows < HEIGHT / 2, K, K / 10)
    f = layered_ramped_fraction(t, rows, k, np.full(rows.size, STORAGE), ETA, HEIGHT)
    assert abs(f[-1] - 1.0) < 1e-6, "no flow at the end: the whole layer at the step"
    assert np.all(np.diff(f) > -1e-12), "a step from below only raises the sealed top"
    uniform_fast = layered_ramped_fraction(t, [HEIGHT / 2], [K], [STORAGE], ETA, HEIGHT)
    half = lambda g: float(np.interp(0.5, g, t))
    assert half(f) > 2 * half(uniform_fast)
