"""Each figure function writes a non-empty PNG of the requested pixel size."""

import pathlib

import numpy as np
import pytest

from gouge import analysis, figures  # importable via conftest.py
from gouge.figures import plots

import matplotlib.image as mpimg  # noqa: E402  (after figures has chosen Agg)

FIGSIZE, DPI = (4.0, 3.0), 50  # small and fast; 200×150 px


def _check_png(path):
    path = pathlib.Path(path)
    assert path.exists() and path.stat().st_size > 0
    img = mpimg.imread(path)
    # Exact size: the figures must not be cropped (no bbox_inches="tight").
    assert img.shape[:2] == (int(FIGSIZE[1] * DPI), int(FIGSIZE[0] * DPI))
    assert np.ptp(img[..., :3]) > 0  # something was drawn


def _records():
    rng = np.random.default_rng(0)
    recs = []
    for c in range(2):
        for k, mu in enumerate(np.arange(0.20, 0.30, 0.01)):
            recs.append({"cycle": c, "branch": 1, "mu": mu, "load": mu * 1e-3,
                         "p_inj": 2e-4 + k * 1e-5, "velocity": 0.0,
                         "porosity": 0.16 + 0.001 * rng.random(), "coordination": 3.9})
        recs.append({"cycle": c, "branch": 2, "mu": 0.30, "load": 3e-4, "p_inj": 3.3e-4,
                     "velocity": 0.01, "thickness": 20.0, "porosity": 0.18,
                     "coordination": 3.5})
        for mu in (0.29, 0.28, 0.27):
            recs.append({"cycle": c, "branch": 3, "mu": mu, "load": mu * 1e-3,
                         "p_inj": 3e-4, "velocity": (mu - 0.26) / 80 * 20,
                         "thickness": 20.0, "porosity": 0.17, "coordination": 3.6})
    return recs


def test_hysteresis(tmp_path):
    recs = _records()
    fit = analysis.fit_branch3(recs)
    _check_png(figures.hysteresis(recs, tmp_path / "h.png", fit=fit, figsize=FIGSIZE,
                                  dpi=DPI, title="dry"))


def test_velocity_vs_pinj(tmp_path):
    _check_png(figures.velocity_vs_pinj(_records(), tmp_path / "v.png", figsize=FIGSIZE,
                                        dpi=DPI))


def test_state_loops(tmp_path):
    _check_png(figures.state_loops(_records(), tmp_path / "s.png", figsize=FIGSIZE,
                                   dpi=DPI))


def test_transients(tmp_path):
    t = np.linspace(0, 100, 200)
    v1, v2 = 0.01 * (1 - np.exp(-t / 10)), 0.002 + 0.008 * np.exp(-t / 15)
    fits = [analysis.fit_transient(t, v1), analysis.fit_transient(t, v2)]
    _check_png(figures.transients([(t, v1), (t, v2)], tmp_path / "t.png", fits=fits,
                                  labels=["up", "down"], figsize=FIGSIZE, dpi=DPI))


def test_space_time(tmp_path):
    t, z = np.linspace(0, 50, 30), np.linspace(0, 20, 12)
    sr = np.outer(np.sin(z / 5) ** 2, np.ones_like(t)) * 1e-4
    zp = np.linspace(0, 20, 6)
    p = np.outer(np.ones_like(zp), np.cos(t / 10)) * 1e-5 + 2e-4
    _check_png(figures.space_time(t, z, sr, tmp_path / "st.png", pressure=p, z_pressure=zp,
                                  figsize=FIGSIZE, dpi=DPI))


def test_dilation_before_failure(tmp_path):
    t = np.arange(0.0, 500.0)
    v = np.zeros_like(t)
    v[100:105] = 2e-3
    v[400:] = 5e-3
    dil = np.cumsum(v)
    cat = analysis.slip_events(t, v, 1e-3, dilation=dil)
    _check_png(figures.dilation_before_failure(t, dil, v, tmp_path / "d.png",
                                               t_failure=cat.failure_onset, events=cat,
                                               pressure=2e-4 - 1e-6 * v / 5e-3,
                                               figsize=FIGSIZE, dpi=DPI))


def test_layer_with_force_chains(tmp_path):
    rng = np.random.default_rng(1)
    n, box = 60, 10.0
    x, z = rng.uniform(0, box, n), rng.uniform(0, 6, n)
    r = rng.uniform(0.4, 0.6, n)
    vx = z * 1e-3
    i = np.arange(n - 1)
    j = i + 1
    j[0] = n - 1  # and some pairs wrap around the periodic seam
    x[0], x[n - 1] = 0.2, 9.8
    force = rng.uniform(0, 1e-4, i.size)
    _check_png(figures.layer(x, z, r, vx, tmp_path / "l.png", i=i, j=j, force=force,
                             box_length=box, figsize=FIGSIZE, dpi=DPI))


def test_periodic_segments_use_nearest_image():
    x = np.array([0.5, 9.5])
    z = np.array([1.0, 1.0])
    segs, which = plots._periodic_segments(x, z, np.array([0]), np.array([1]), 10.0)
    # Two half-chains across the seam, each of length 1 d̄, not one of 9 d̄.
    assert segs.shape == (2, 2, 2) and list(which) == [0, 0]
    lengths = np.hypot(*(segs[:, 1] - segs[:, 0]).T)
    assert lengths == pytest.approx([1.0, 1.0])
