"""gouge.studies.pooled_rheology: one λ per group from every packing's way
down, with an intercept per packing (exact on synthetic loops), its
jackknife error, b against the inertial number, and the binned μ(I)."""
import math

import pytest

from gouge.studies import pooled_rheology as pr
from gouge.studies.rate_strengthening import GRAIN_DENSITY as RHO


def packing(mu_k, lam, rates, sigma=1e-3):
    return [(r, sigma, mu_k + lam * r) for r in rates]


def test_the_common_slope_is_exact_whatever_each_packings_mu_k():
    # Three packings with the same λ = 40 t0 but mu_k 0.22–0.26, and the
    # packing with the lowest mu_k reaching only the slowest rates: a fit of
    # all steps with one intercept would tilt (it sees the low packing's
    # steps at low rates and reads a steeper slope); one intercept per
    # packing reads 40.
    packs = [packing(0.26, 40.0, [1e-3, 2e-3, 3e-3]), packing(0.24, 40.0, [5e-4, 1.5e-3, 2.5e-3]),
             packing(0.22, 40.0, [1e-4, 2e-4, 3e-4])]
    fit = pr.pooled_fit(packs, RHO)
    assert fit["lambda_t0"] == pytest.approx(40.0, rel=1e-12)
    assert fit["lambda_se_t0"] == pytest.approx(0.0, abs=1e-9)      # every leave-one-out reads 40
    assert fit["packings"] == 3 and fit["steps"] == 9
    assert (fit["rate_min_per_t0"], fit["rate_max_per_t0"]) == (1e-4, 3e-3)
    # b at one σ' is λ over the inertial time √(ρ_s/σ').
    assert fit["b"] == pytest.approx(40.0 / math.sqrt(RHO / 1e-3), rel=1e-12)
    single = [p for pts in packs for p in pts]
    x = [r for r, _, _ in single]
    y = [m for _, _, m in single]
    mx, my = sum(x) / len(x), sum(y) / len(y)
    one_intercept = sum((a - mx) * (b - my) for a, b in zip(x, y)) / sum((a - mx) ** 2 for a in x)
    assert one_intercept > 45.0          # the tilt this estimator avoids, on the same steps


def test_the_jackknife_sees_the_packings_scatter():
    packs = [packing(0.25, lam, [1e-3, 2e-3, 3e-3]) for lam in (30.0, 40.0, 50.0, 60.0)]
    fit = pr.pooled_fit(packs, RHO)
    # Equal rate spreads: the common slope is the packings' mean λ, and the
    # jackknife of a mean is its standard error, sd/√n.
    assert fit["lambda_t0"] == pytest.approx(45.0)
    sd = math.sqrt(sum((v - 45.0) ** 2 for v in (30.0, 40.0, 50.0, 60.0)) / 3)
    assert fit["lambda_se_t0"] == pytest.approx(sd / 2.0)


def test_a_packing_with_one_step_or_none_adds_nothing():
    packs = [packing(0.25, 40.0, [1e-3, 2e-3]), packing(0.30, 40.0, [5e-4, 9e-4])]
    base = pr.pooled_fit(packs, RHO)
    more = pr.pooled_fit(packs + [packing(0.9, -500.0, [1e-3])] + [[]], RHO)
    assert more["lambda_t0"] == pytest.approx(base["lambda_t0"]) and more["packings"] == 3
    assert math.isnan(pr.pooled_fit([packing(0.25, 40.0, [1e-3])], RHO)["lambda_t0"])


def test_b_takes_each_steps_own_effective_stress():
    # A μ(I) layer, mu = 0.25 + 0.9·I, whose steps sit at two σ': its b is
    # 0.9 though its λ in t0 differs between the two loads.
    pts = [(r, s, 0.25 + 0.9 * r * math.sqrt(RHO / s)) for s in (5e-4, 2e-3) for r in (1e-3, 2e-3, 3e-3)]
    assert pr.pooled_fit([pts], RHO)["b"] == pytest.approx(0.9, rel=1e-12)


def test_binned_mu_counts_each_step_once():
    pts = [(r, 1e-3, 0.25 + r) for r in (1e-4, 1.1e-4, 2e-3, 1.0)]
    i = [pr.inertial_number(r, 1e-3, RHO) for r, _, _ in pts]
    bins = pr.binned_mu(pts, RHO, [i[0] * 0.99, i[1] * 1.01, i[2] * 1.01])
    assert [b["n"] for b in bins] == [2, 1]            # the last step lies beyond the edges
    assert bins[0]["mu"] == pytest.approx(0.25 + 1.05e-4) and math.isnan(bins[1]["mu_se"])


def test_way_down_points_skip_steps_without_a_rate():
    steps = [{"branch": 3, "cycle": 0, "shear_rate_per_t0": 1e-3, "sigma_n_E": 1e-3, "p_inj_E": 2e-4, "mu": 0.3},
             {"branch": 3, "cycle": 0, "shear_rate_per_t0": None, "sigma_n_E": 1e-3, "mu": 0.29}]
    points = pr.way_down_points({"steps": steps})
    assert points == [(1e-3, pytest.approx(8e-4), 0.3)]
