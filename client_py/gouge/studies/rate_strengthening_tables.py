"""The λ study's markdown tables (gouge.studies.rate_strengthening): the
groups, wet over dry, the paired changes, and the pooled fits with their
σ' exponents. Formatting only: every number comes from the study."""
from __future__ import annotations

import math
from typing import Sequence

from gouge.studies.tables import cell as table_cell, significant


def _label(s: dict) -> str:
    kind = f"wet, k_c {s['k_c_d2']:.0e}" if s["wet"] else "dry"
    return (f"{kind}, sigma_n {significant(s['sigma_n_E'], 3)}, gamma_n {significant(s['gamma_n'], 3)}, "
            f"hold {significant(s['down_hold_t0'], 3)}")


def format_tables(summary: Sequence[dict], exponents: Sequence[dict], ratios: Sequence[dict],
                  paired: Sequence[dict] = ()) -> str:
    def cell(q: dict, digits: int = 3) -> str:
        return table_cell(q, digits, with_n=True)

    def stress(q: dict) -> str:  # a load the loop set exactly has no spread worth printing
        exact = q["n"] and math.isfinite(q["se"]) and q["se"] <= 1e-9 * abs(q["mean"])
        return f"{significant(q['mean'], 3)} ({q['n']})" if exact else cell(q)

    lines = ["| loop | sigma_n [E] | gamma_n | way down's hold [t0] | k_c [d̄²] | branch-3 λ [t0] (on P_inj) "
             "| λ on the interior's pressure [t0] | σ' on the way down [E] | b = λ/(d̄·√(ρ_s/σ')) "
             "| t_diff/ζ_v |", "|---|---|---|---|---|---|---|---|---|---|"]
    for s in summary:
        k_c = f"{s['k_c_d2']:.0e}" if s["wet"] else "–"
        lines.append(f"| {'wet' if s['wet'] else 'dry'} | {significant(s['sigma_n_E'], 3)} "
                     f"| {significant(s['gamma_n'], 3)} | {significant(s['down_hold_t0'], 3)} | {k_c} | {cell(s['lambda_t0'])} "
                     f"| {cell(s['lambda_interior_t0'])} | {stress(s['sigma_eff_branch3_E'])} "
                     f"| {cell(s['b_inertial'])} | {cell(s['diffusion_over_momentum'], 2) if s['wet'] else '–'} |")
    if ratios:
        lines += ["", "| wet group | dry group's hold [t0] | λ_wet/λ_dry (on P_inj) | on the interior's pressure "
                  "| t_diff/ζ_v |", "|---|---|---|---|---|"]
        for r in ratios:
            lines.append(f"| {_label(r['wet'])} | {significant(r['dry']['down_hold_t0'], 3)} "
                         f"| {cell(r['ratio'], 3)} | {cell(r['ratio_interior'], 3)} "
                         f"| {cell(r['wet']['diffusion_over_momentum'], 2)} |")
    if paired:
        lines += ["", "| from | to | Δλ [t0], packing by packing | σ' exponent, packing by packing |",
                  "|---|---|---|---|"]
        for c in paired:
            alpha = cell(c["alpha"]) if c["changed"] == "sigma_n_E" else "–"
            lines.append(f"| {_label(c['a'])} | {_label(c['b'])} | {cell(c['delta_lambda_t0'])} | {alpha} |")
    for e in exponents:
        lines.append(f"\nσ' exponent of λ, {_label(e['a'])} against {_label(e['b'])}: "
                     f"{significant(e['alpha'], 3)} ± {significant(e['se'], 2)} (μ(I): −0.5)")
    return "\n".join(lines)


def format_pooled(pooled: Sequence[dict], exponents: Sequence[dict]) -> str:
    lines = ["| group | packings | way-down steps | rates [1/t0] | pooled λ [t0] | pooled b |",
             "|---|---|---|---|---|---|"]
    for g in pooled:
        f = g["fit"]
        q = lambda m, e: {"n": f["packings"], "mean": m, "se": e}  # noqa: E731
        lines.append(f"| {_label(g['group'])} | {f['packings']} | {f['steps']} "
                     f"| {significant(f['rate_min_per_t0'], 2)}–{significant(f['rate_max_per_t0'], 2)} "
                     f"| {table_cell(q(f['lambda_t0'], f['lambda_se_t0']), 3)} "
                     f"| {table_cell(q(f['b'], f['b_se']), 3)} |")
    if exponents:
        lines += ["", "| from | to | σ' exponent of the pooled λ (μ(I): −0.5) |", "|---|---|---|"]
        for e in exponents:
            lines.append(f"| {_label(e['a'])} | {_label(e['b'])} "
                         f"| {table_cell({'n': 1, 'mean': e['alpha'], 'se': e['se']}, 3)} |")
    return "\n".join(lines)
