"""The branch-3 rate-strengthening coefficient λ over loop sweeps, dry and
wet (``python -m gouge lambda-study``): what sets it, measured.

For each finished loop case: λ [t0] of mu = mu_k + λ·γ̇ on the way down
(on the boundary's P_inj, and for a wet loop also on the interior's mean
pore pressure), the effective normal stress of those steps σ' = σ_n − P_inj
[E] (their mean), and λ in units of the inertial number,

    b = λ / (d̄·sqrt(ρ_s/σ'))   (mu = mu_k + b·I, I = γ̇·d̄·sqrt(ρ_s/σ')),

with ρ_s = 6/π in the core's units (a mean grain's mass m̄ = ρ_s·π·d̄³/6 is
1). A granular layer that follows a local μ(I) rheology has the same b at
every σ', so λ ∝ σ'^(−1/2); the fluid adds to it what the drag and the
pore pressure's lag add, which grows with the diffusion time t_diff over
the skeleton's momentum time ζ_v (SPEC §6).

Cases are grouped by what was varied: wet or dry, k_c, sigma_n, the
contacts' normal damping gamma_n and the way down's hold. Per group: n, mean and standard error of λ, of λ on the
interior's pressure, of b, of σ' and of t_diff/ζ_v. Then what the groups
say together:

* the σ' exponent of λ between two groups that differ in sigma_n only,
  α = Δln λ / Δln σ' (μ(I) predicts −1/2), its error from the two means';
* λ_wet/λ_dry for each wet group against the dry group with the same
  sigma_n and hold, against t_diff/ζ_v (the figure);
* packing by packing, between groups that differ in sigma_n, gamma_n or
  the hold only: the change of λ and (for sigma_n) the σ' exponent, over the
  packings both groups ran.

Units nondimensional: t0, d̄, E.
"""
from __future__ import annotations

import json
import math
from pathlib import Path
from typing import Any, Dict, Iterator, List, Optional, Sequence, Tuple

from gouge.analysis.loop import first_way_down, loop_scalars
from gouge.analysis.stats import mean_se, number
from gouge.studies.delay import skeleton_momentum_time
from gouge.studies.pooled_rheology import Point, binned_mu, pooled_fit, way_down_points
from gouge.studies.rate_strengthening_tables import format_pooled, format_tables
from gouge.studies.tables import write_csv

#: ρ_s in units of m̄/d̄³: m̄ = ρ_s·π·d̄³/6 = 1 (SPEC §1).
GRAIN_DENSITY = 6.0 / math.pi

GROUP_KEYS = ("wet", "k_c_d2", "sigma_n_E", "gamma_n", "down_hold_t0")
CASE_COLUMNS = ("sweep", "case_id", "seed", *GROUP_KEYS, "lambda_t0", "lambda_interior_t0",
                "sigma_eff_branch3_E", "b_inertial", "diffusion_time_t0", "zeta_v_skeleton_t0",
                "diffusion_over_momentum")
QUANTITIES = ("lambda_t0", "lambda_interior_t0", "b_inertial", "sigma_eff_branch3_E", "diffusion_over_momentum")


def _measured(value) -> float:
    return number(value, booleans=False)


def inertial_slope(lam: float, sigma_eff: float) -> float:
    """b of mu = mu_k + b·I for a λ [t0] at σ' [E]."""
    if not (math.isfinite(lam) and math.isfinite(sigma_eff) and sigma_eff > 0):
        return math.nan
    return lam / math.sqrt(GRAIN_DENSITY / sigma_eff)


def case_row(sweep: str, case: Path) -> Optional[Tuple[dict, dict]]:
    """One finished loop case's row and its results.json; None for a case
    without results. The row's ζ_v (and t_diff/ζ_v) wait for the dry λ:
    with_skeleton_time."""
    path = case / "results.json"
    if not path.exists():
        return None
    results = json.loads(path.read_text())
    if "mu_static" not in results:
        return None
    scene = json.loads((case / "scene.json").read_text())
    settings = results.get("settings", {})
    scalars = loop_scalars(results)
    down = first_way_down(results.get("steps", []))
    sigma_eff = [_measured(s.get("sigma_n_E")) - _measured(s.get("p_inj_E") or 0.0) for s in down]
    sigma_eff = [x for x in sigma_eff if math.isfinite(x)]
    s_mean = sum(sigma_eff) / len(sigma_eff) if sigma_eff else math.nan
    lam = _measured(scalars.get("branch3_lambda_t0"))
    wet = bool((results.get("scene") or {}).get("wet", scene.get("fluid") is not None))
    k_c = _measured((scene.get("fluid") or {}).get("k_c")) if wet else math.nan
    t_diff = _measured(results.get("failure", {}).get("run_file_diffusion_time_t0")) if wet else math.nan
    hold = settings.get("down_hold_t0") or settings.get("hold_t0")
    contact = ((results.get("scene") or {}).get("scene_json") or {}).get("contact") or {}
    row = {"sweep": sweep, "case_id": results.get("case_id", case.name), "seed": results.get("seed"),
           # sigma_n as the loop applied it (a scene may leave it to its default)
           "wet": wet, "k_c_d2": k_c, "sigma_n_E": _measured((results.get("steps") or [{}])[0].get("sigma_n_E")),
           "gamma_n": _measured(contact.get("gamma_n", math.nan)), "down_hold_t0": _measured(hold),
           "lambda_t0": lam,
           "lambda_interior_t0": _measured(scalars.get("branch3_lambda_interior_t0")) if wet else lam,
           "sigma_eff_branch3_E": s_mean, "b_inertial": inertial_slope(lam, s_mean),
           "diffusion_time_t0": t_diff, "zeta_v_skeleton_t0": math.nan,
           "diffusion_over_momentum": math.nan if wet else 0.0}
    return row, results


def with_skeleton_time(row: dict, results: dict, lam_dry: float) -> dict:
    """A wet row with the skeleton's momentum time ζ_v [t0] for the dry λ
    (the delay study's, SPEC §6) and t_diff/ζ_v; a dry row as it is."""
    if not row["wet"]:
        return row
    zeta = skeleton_momentum_time(results, lam_dry)
    return {**row, "zeta_v_skeleton_t0": zeta,
            "diffusion_over_momentum": row["diffusion_time_t0"] / zeta if zeta > 0 else math.nan}


def _one_per_packing(rows: Sequence[dict]) -> Tuple[List[dict], List[str]]:
    """The rows with one case per group and seed (the first): two sweeps of
    the same scene, seed and way down — e.g. a two-cycle loop's first cycle
    beside the one-cycle ensemble — are one packing, not two samples.
    Returns the kept rows and the left-out cases as "sweep/case_id"."""
    seen, kept, repeated = set(), [], []
    for r in rows:
        key = (_key(r), r["seed"])
        if key in seen:
            repeated.append(f"{r['sweep']}/{r['case_id']}")
            continue
        seen.add(key)
        kept.append(r)
    return kept, repeated


def _key(row: dict) -> Tuple:
    return tuple("–" if isinstance(row[k], float) and not math.isfinite(row[k]) else row[k] for k in GROUP_KEYS)


def _group_key(entry: dict) -> Tuple:
    """The group key of a summary entry or a pooled group (its GROUP_KEYS, as _key made them)."""
    return tuple(entry[k] for k in GROUP_KEYS)


def _order(key: Tuple) -> Tuple:
    """Groups in the tables' order: dry first, then k_c falling, then the
    settings rising."""
    return (key[0], -(key[1] if key[1] != "–" else 1.0), *key[2:])


def summarise(rows: Sequence[dict]) -> List[dict]:
    """Per group of GROUP_KEYS: its keys and n, mean, se of each quantity."""
    groups: Dict[Tuple, List[dict]] = {}
    for r in rows:
        groups.setdefault(_key(r), []).append(r)
    out = []
    for key in sorted(groups, key=_order):
        entry: Dict[str, Any] = dict(zip(GROUP_KEYS, key))
        entry["cases"] = len(groups[key])
        for q in QUANTITIES:
            n, m, se = mean_se([r[q] for r in groups[key]])
            entry[q] = {"n": n, "mean": m, "se": se}
        out.append(entry)
    return out


def _ratio(a: dict, b: dict) -> dict:
    """a/b of two {"n", "mean", "se"} with relative errors added in quadrature."""
    if not (a["n"] and b["n"] and b["mean"]):
        return {"n": 0, "mean": math.nan, "se": math.nan}
    r = a["mean"] / b["mean"]
    rel = math.hypot(a["se"] / a["mean"], b["se"] / b["mean"]) if a["mean"] else math.nan
    return {"n": min(a["n"], b["n"]), "mean": r, "se": abs(r) * rel}


def _one_setting_apart(keys: Sequence[Tuple]) -> Iterator[Tuple[int, int, str]]:
    """(i, j, setting) for each two group keys, i < j in their order, that
    differ in one of GROUP_KEYS alone."""
    for i, ka in enumerate(keys):
        for j in range(i + 1, len(keys)):
            differs = [k for k, a, b in zip(GROUP_KEYS, ka, keys[j]) if a != b]
            if len(differs) == 1:
                yield i, j, differs[0]


def _log_slope(lam_a: float, sigma_a: float, lam_b: float, sigma_b: float) -> float:
    """The σ' exponent α = ln(λ_b/λ_a)/ln(σ'_b/σ'_a); NaN unless both λ and
    both σ' are positive and the σ' differ."""
    if not (lam_a > 0 and lam_b > 0 and sigma_a > 0 and sigma_b > 0 and sigma_a != sigma_b):
        return math.nan
    return math.log(lam_b / lam_a) / math.log(sigma_b / sigma_a)


def exponent_between(lam_a: dict, sigma_a: float, lam_b: dict, sigma_b: float) -> Optional[dict]:
    """α of λ ∝ σ'^α between two groups' λ ({"mean", "se"}) at their mean σ',
    its error from the two relative errors in quadrature; None where it is
    not defined."""
    alpha = _log_slope(lam_a["mean"], sigma_a, lam_b["mean"], sigma_b)
    if not math.isfinite(alpha):
        return None
    se = math.hypot(lam_a["se"] / lam_a["mean"], lam_b["se"] / lam_b["mean"]) / abs(math.log(sigma_b / sigma_a))
    return {"alpha": alpha, "se": se}


def sigma_exponents(summary: Sequence[dict]) -> List[dict]:
    """α of λ ∝ σ'^α between each two groups that differ in sigma_n only."""
    out = []
    for i, j, changed in _one_setting_apart([_group_key(s) for s in summary]):
        a, b = summary[i], summary[j]
        e = exponent_between(a["lambda_t0"], a["sigma_eff_branch3_E"]["mean"],
                             b["lambda_t0"], b["sigma_eff_branch3_E"]["mean"]) if changed == "sigma_n_E" else None
        if e is not None:
            out.append({"a": a, "b": b, **e})
    return out


#: The settings a paired comparison may change, one at a time.
PAIRED_KEYS = ("sigma_n_E", "gamma_n", "down_hold_t0")


def paired_changes(rows: Sequence[dict]) -> List[dict]:
    """Packing by packing, between each two groups that differ in one of
    PAIRED_KEYS only: Δλ = λ_b − λ_a [t0] over the seeds both have (the
    packings' own scatter, most of a group's spread, cancels), and for a
    change of sigma_n the σ' exponent per packing, α = ln(λ_b/λ_a) /
    ln(σ'_b/σ'_a). Each as n, mean and standard error over the packings."""
    groups: Dict[Tuple, Dict[Any, dict]] = {}
    for r in rows:
        groups.setdefault(_key(r), {})[r["seed"]] = r
    keys = sorted(groups, key=_order)
    out = []
    for i, j, changed in _one_setting_apart(keys):
        if changed not in PAIRED_KEYS:
            continue
        a, b = groups[keys[i]], groups[keys[j]]
        pairs = [(a[s], b[s]) for s in sorted(set(a) & set(b), key=str)
                 if math.isfinite(a[s]["lambda_t0"]) and math.isfinite(b[s]["lambda_t0"])]
        delta = [rb["lambda_t0"] - ra["lambda_t0"] for ra, rb in pairs]
        alpha = [_log_slope(ra["lambda_t0"], ra["sigma_eff_branch3_E"], rb["lambda_t0"], rb["sigma_eff_branch3_E"])
                 for ra, rb in pairs] if changed == "sigma_n_E" else []
        n_d, m_d, se_d = mean_se(delta)
        n_a, m_a, se_a = mean_se(alpha)     # the finite ones: packings with a defined exponent
        out.append({"a": dict(zip(GROUP_KEYS, keys[i])), "b": dict(zip(GROUP_KEYS, keys[j])), "changed": changed,
                    "delta_lambda_t0": {"n": n_d, "mean": m_d, "se": se_d},
                    "alpha": {"n": n_a, "mean": m_a, "se": se_a}})
    return out


def _same_contact_load(a: dict, b: dict) -> bool:
    return a["sigma_n_E"] == b["sigma_n_E"] and a["gamma_n"] == b["gamma_n"]


def wet_over_dry(summary: Sequence[dict]) -> List[dict]:
    """λ_wet/λ_dry of each wet group against the dry group of the same
    sigma_n and damping and the nearest hold (the same where there is one;
    the table names the dry hold)."""
    out = []
    for s in summary:
        dry = [d for d in summary if not d["wet"] and _same_contact_load(d, s)]
        d = min(dry, key=lambda d: abs(math.log(d["down_hold_t0"] / s["down_hold_t0"])), default=None)
        if s["wet"] and d is not None:
            out.append({"wet": s, "dry": d, "ratio": _ratio(s["lambda_t0"], d["lambda_t0"]),
                        "ratio_interior": _ratio(s["lambda_interior_t0"], d["lambda_t0"])})
    return out


POOLED_COLUMNS = ("packings", "steps", "lambda_t0", "lambda_se_t0", "b", "b_se", "rate_min_per_t0",
                  "rate_max_per_t0")
#: Bins of the inertial number for the μ(I) figure: 4 per decade.
I_EDGES = tuple(10 ** (k / 4) for k in range(-16, 1))


def pooled_groups(rows: Sequence[dict], steps: Dict[Tuple[str, str], List[Point]]) -> List[dict]:
    """Per group (the summary's order): the way down's steps of its packings
    pooled (pooled_rheology), their fit and mu binned in I."""
    groups: Dict[Tuple, List[List[Point]]] = {}
    for r in rows:
        groups.setdefault(_key(r), []).append(steps.get((r["sweep"], r["case_id"]), []))
    out = []
    for key in sorted(groups, key=_order):
        points = [p for pts in groups[key] for p in pts]
        sigma = [p[1] for p in points]
        out.append({"group": dict(zip(GROUP_KEYS, key)), "fit": pooled_fit(groups[key], GRAIN_DENSITY),
                    "binned": binned_mu(points, GRAIN_DENSITY, I_EDGES),
                    "sigma_eff_E": sum(sigma) / len(sigma) if sigma else math.nan})
    return out


def pooled_exponents(pooled: Sequence[dict]) -> List[dict]:
    """The σ' exponent of the pooled λ between each two groups that differ
    in sigma_n only (exponent_between on the jackknife errors)."""
    out = []
    for i, j, changed in _one_setting_apart([_group_key(g["group"]) for g in pooled]):
        a, b = pooled[i], pooled[j]
        lam = lambda g: {"mean": g["fit"]["lambda_t0"], "se": g["fit"]["lambda_se_t0"]}  # noqa: E731
        e = exponent_between(lam(a), a["sigma_eff_E"], lam(b), b["sigma_eff_E"]) if changed == "sigma_n_E" else None
        if e is not None:
            out.append({"a": a["group"], "b": b["group"], **e})
    return out


def run(folders: Sequence[Path], out: Path, dry_lambda_for_zeta: Optional[float] = None) -> str:
    """Writes lambda_cases.csv, lambda_summary.csv, lambda_pooled.csv,
    lambda_vs_ratio.png, lambda_vs_sigma.png and mu_of_i.png into `out`; returns the markdown tables. ζ_v of a wet case is the
    skeleton's, from the λ of the dry group at the case's sigma_n and the
    nearest hold (or `dry_lambda_for_zeta`; none without a dry group at that
    sigma_n)."""
    from gouge.figures.rate_strengthening import figure, mu_of_i_figure, sigma_figure

    for folder in folders:
        if not (folder / "sweep.json").exists():
            raise ValueError(f"{folder} is not a sweep folder (no sweep.json)")
    read = [r for f in folders for c in sorted((f / "cases").iterdir()) if (r := case_row(f.name, c)) is not None]
    if not read:
        raise ValueError("no finished loop case in the sweep folders")
    # The dry λ at each sigma_n and hold: the skeleton's ζ_v of the wet cases.
    dry: Dict[Tuple[float, float, float], List[float]] = {}
    for r, _ in read:
        if not r["wet"]:
            dry.setdefault((r["sigma_n_E"], r["gamma_n"], r["down_hold_t0"]), []).append(r["lambda_t0"])
    lam_dry = {key: mean_se(v)[1] for key, v in dry.items()}

    def skeleton_lambda(row: dict) -> float:
        """The dry λ of the row's sigma_n and damping at the nearest hold (as wet_over_dry pairs them)."""
        keys = [k for k in lam_dry if k[:2] == (row["sigma_n_E"], row["gamma_n"])]
        if not keys:
            return math.nan
        return lam_dry[min(keys, key=lambda k: abs(math.log(k[2] / row["down_hold_t0"])))]

    rows = [with_skeleton_time(r, results, dry_lambda_for_zeta if dry_lambda_for_zeta is not None
                               else skeleton_lambda(r)) for r, results in read]
    rows, repeated = _one_per_packing(rows)
    steps = {(r["sweep"], r["case_id"]): way_down_points(results) for r, results in read}
    pooled = pooled_groups(rows, steps)
    summary = summarise(rows)
    exponents, ratios = sigma_exponents(summary), wet_over_dry(summary)
    out.mkdir(parents=True, exist_ok=True)
    write_csv(out / "lambda_cases.csv", rows, CASE_COLUMNS)
    flat = [{**{k: s[k] for k in GROUP_KEYS}, "quantity": q, **s[q]} for s in summary for q in QUANTITIES]
    write_csv(out / "lambda_summary.csv", flat, (*GROUP_KEYS, "quantity", "n", "mean", "se"))
    figure(ratios, out / "lambda_vs_ratio.png")
    sigma_figure(summary, out / "lambda_vs_sigma.png")
    write_csv(out / "lambda_pooled.csv", [{**g["group"], **g["fit"]} for g in pooled],
              (*GROUP_KEYS, *POOLED_COLUMNS))
    mu_of_i_figure(pooled, out / "mu_of_i.png")
    table = (format_tables(summary, exponents, ratios, paired_changes(rows)) + "\n\n"
             + format_pooled(pooled, pooled_exponents(pooled)))
    if repeated:
        table += (f"\n{len(repeated)} case(s) left out as the same packing and setting as one before "
                  f"(same group and seed): {', '.join(repeated)}")
    return table
