"""The λ study (`gouge lambda-study`): λ in inertial-number units, the σ'
exponent between two loads, λ_wet/λ_dry by matched groups, and one case per
packing — on hand-made summaries whose answers are known and on the
committed archives."""
import csv
import math
import subprocess
import sys
from pathlib import Path

import pytest

from gouge.studies import rate_strengthening as rs

ROOT = Path(__file__).resolve().parents[2]
DRY = ROOT / "studies" / "dry-600-seeds.jsonl.gz"
WET = ROOT / "studies" / "wet-600-kc-default-form.jsonl.gz"


def group(wet, sigma, hold, lam, se=1.0, n=8, k_c=math.nan, gamma_n=0.5):
    q = lambda m, s: {"n": n, "mean": m, "se": s}  # noqa: E731
    return {"wet": wet, "k_c_d2": k_c if wet else "–", "sigma_n_E": sigma, "gamma_n": gamma_n, "down_hold_t0": hold,
            "lambda_t0": q(lam, se), "lambda_interior_t0": q(lam, se), "b_inertial": q(1.0, 0.1),
            "sigma_eff_branch3_E": q(sigma, 0.0), "diffusion_over_momentum": q(0.1, 0.01)}


def test_inertial_slope_is_lambda_over_the_inertial_time():
    # I = γ̇·d̄·sqrt(ρ_s/σ'), ρ_s = 6/π: at σ' = 6/π·1e-4 the time is 100 t0.
    assert rs.inertial_slope(50.0, 6.0 / math.pi * 1e-4) == pytest.approx(0.5)
    assert math.isnan(rs.inertial_slope(50.0, 0.0)) and math.isnan(rs.inertial_slope(math.nan, 1e-3))


def test_the_sigma_exponent_of_a_mu_of_i_layer_is_minus_one_half():
    a, b = group(False, 1e-3, 4000, 40.0, se=2.0), group(False, 4e-3, 4000, 20.0, se=1.0)
    (e,) = rs.sigma_exponents([a, b])
    assert e["alpha"] == pytest.approx(-0.5)
    # se: the two relative errors (5 % each) in quadrature over ln 4.
    assert e["se"] == pytest.approx(math.hypot(0.05, 0.05) / math.log(4.0))
    # Groups that differ in more than sigma_n are not compared.
    assert rs.sigma_exponents([a, group(False, 4e-3, 12000, 20.0)]) == []


def row(seed, sigma, hold, lam, wet=False, gamma_n=0.5):
    return {"seed": seed, "wet": wet, "k_c_d2": 1e-6 if wet else math.nan, "sigma_n_E": sigma,
            "gamma_n": gamma_n, "down_hold_t0": hold, "lambda_t0": lam, "sigma_eff_branch3_E": sigma}


def test_paired_changes_cancel_the_packings_own_scatter():
    # Each packing its own prefactor (40, 60, 80 t0), each following μ(I):
    # λ ∝ σ'^(−1/2) exactly, so the paired exponent is −1/2 with no spread
    # though the groups' means scatter by ±20 t0.
    prefactor = {1: 40.0, 2: 60.0, 3: 80.0}
    rows = [row(s, sigma, 4000, p * (sigma / 1e-3) ** -0.5) for s, p in prefactor.items() for sigma in (1e-3, 4e-3)]
    rows += [row(s, 1e-3, 12000, p - 5.0 - s) for s, p in prefactor.items()]   # the hold lowers λ by 6, 7, 8
    rows += [row(4, 4e-3, 4000, 99.0)]                     # a packing only one group has: not paired
    rows += [row(5, 1e-3, 4000, math.nan), row(5, 4e-3, 4000, 30.0)]   # no λ on one side: not paired
    rows += [row(1, 4e-3, 12000, 10.0)]                    # differs from 1e-3/4000 in two settings
    changes = rs.paired_changes(rows)
    by = {(c["a"]["sigma_n_E"], c["a"]["down_hold_t0"], c["b"]["sigma_n_E"], c["b"]["down_hold_t0"]): c
          for c in changes}
    sigma = by[(1e-3, 4000, 4e-3, 4000)]
    assert sigma["changed"] == "sigma_n_E" and sigma["alpha"]["n"] == 3
    assert sigma["alpha"]["mean"] == pytest.approx(-0.5) and sigma["alpha"]["se"] == pytest.approx(0.0, abs=1e-12)
    assert sigma["delta_lambda_t0"]["mean"] == pytest.approx(-30.0)   # −(40+60+80)/3 · (1 − 1/2)
    hold = by[(1e-3, 4000, 1e-3, 12000)]
    assert hold["changed"] == "down_hold_t0" and hold["alpha"]["n"] == 0
    assert hold["delta_lambda_t0"]["n"] == 3 and hold["delta_lambda_t0"]["mean"] == pytest.approx(-7.0)
    assert hold["delta_lambda_t0"]["se"] == pytest.approx(1.0 / math.sqrt(3))
    assert (1e-3, 4000, 4e-3, 12000) not in by and (1e-3, 12000, 4e-3, 4000) not in by
    # A change of damping alone is paired too, with no exponent.
    damped = rs.paired_changes([row(s, 1e-3, 4000, 40.0 + s) for s in (1, 2)]
                               + [row(s, 1e-3, 4000, 50.0 + s, gamma_n=1.0) for s in (1, 2)])
    (d,) = damped
    assert d["changed"] == "gamma_n" and d["delta_lambda_t0"]["mean"] == pytest.approx(10.0) and d["alpha"]["n"] == 0


def test_wet_over_dry_takes_the_same_load_and_the_nearest_hold():
    dry4, dry32 = group(False, 1e-3, 4000, 40.0, se=2.0), group(False, 1e-3, 32000, 50.0)
    wet = group(True, 1e-3, 16000, 200.0, se=20.0, k_c=1e-8)
    other_load = group(False, 2e-3, 16000, 30.0)
    other_damping = group(False, 1e-3, 16000, 90.0, gamma_n=1.0)
    (r,) = rs.wet_over_dry([dry4, dry32, wet, other_load, other_damping])
    assert r["dry"] is dry32 and r["ratio"]["mean"] == pytest.approx(4.0)
    assert r["ratio"]["se"] == pytest.approx(4.0 * math.hypot(0.1, 1 / 50.0))


def test_the_archives_rows_and_one_case_per_packing(tmp_path):
    run = lambda *paths, out: subprocess.run(  # noqa: E731
        [sys.executable, "-m", "gouge", "lambda-study", *map(str, paths), "--out", str(out)],
        capture_output=True, text=True, timeout=600)
    once = run(DRY, WET, out=tmp_path / "once")
    assert once.returncode == 0, once.stderr
    rows = list(csv.DictReader(open(tmp_path / "once" / "lambda_cases.csv")))
    assert {r["wet"] for r in rows} == {"True", "False"}
    for r in rows:
        lam, sigma, b = (float(r[k]) for k in ("lambda_t0", "sigma_eff_branch3_E", "b_inertial"))
        if math.isfinite(lam):
            assert b == pytest.approx(lam * math.sqrt(math.pi * sigma / 6.0), rel=1e-12)
    assert all((tmp_path / "once" / f).stat().st_size > 0 for f in ("lambda_vs_ratio.png", "lambda_vs_sigma.png"))
    dry_line = next(line for line in once.stdout.splitlines() if line.startswith("| dry |"))
    assert "| 39.1 ± 1.6 (7) |" in dry_line and "| 0.895 ± 0.037 (7) |" in dry_line
    # The same archive twice: the second copy's cases are the same packings.
    twice = run(DRY, WET, DRY, out=tmp_path / "twice")
    assert twice.returncode == 0, twice.stderr
    assert twice.stdout.startswith(once.stdout.rstrip("\n")) and "8 case(s) left out" in twice.stdout


def test_a_folder_that_is_not_a_sweep_is_refused(tmp_path):
    r = subprocess.run([sys.executable, "-m", "gouge", "lambda-study", str(tmp_path), "--out", str(tmp_path / "o")],
                       capture_output=True, text=True, timeout=120)
    assert r.returncode == 2 and "is not a sweep folder" in r.stderr and "Traceback" not in r.stderr


def test_the_pooled_exponent_compares_groups_that_differ_in_the_load_alone():
    def pooled(sigma, lam, se, hold=4000, wet=False):
        g = {"wet": wet, "k_c_d2": "–", "sigma_n_E": sigma, "gamma_n": 0.5, "down_hold_t0": hold}
        return {"group": g, "fit": {"lambda_t0": lam, "lambda_se_t0": se}, "sigma_eff_E": sigma}
    a, b = pooled(1e-3, 40.0, 2.0), pooled(4e-3, 20.0, 1.0)
    (e,) = rs.pooled_exponents([a, b, pooled(4e-3, 30.0, 1.0, hold=12000)])
    assert e["a"] is a["group"] and e["b"] is b["group"]
    assert e["alpha"] == pytest.approx(-0.5) and e["se"] == pytest.approx(math.hypot(0.05, 0.05) / math.log(4.0))
