"""The fluid models against each other over t_diff/ζ_v, from a finished
steady-shear sweep with the axes fluid.k_c × fluid.model
(``python -m gouge model-study``; experiments/fluid-models-over-ratio.json).

Every model of a seed starts from the same packing under the same load
step, so each model's error is taken per packing, as the difference from
the coupled model on that packing, and then averaged: n, mean and standard
error of the paired differences (the packings' own scatter, which all
models share, drops out). The ratio is the one Info reports for the layer
before the shear (``diffusion_over_momentum``), averaged over the k_c's
cases. Units nondimensional: t0, d̄, E.
"""
from __future__ import annotations

import json
import math
from pathlib import Path
from typing import Dict, List, Sequence

from gouge.analysis.stats import mean_se, number
from gouge.figures.models import figure
from gouge.studies.tables import cell, write_csv

REFERENCE = "coupled"
# Scalars of a steady-shear case judged here (the protocol's names end in
# _at_<tau/sigma'>), with the figure's labels.
QUANTITIES = {"velocity_d_per_t0": "mean V over the window [d̄/t0]",
              "dilation_d": "dilation at the end [d̄]",
              "porosity": "porosity φ2 over the window [-]"}


def case_rows(sweep_dir: Path) -> List[dict]:
    """One row per finished case: k_c, model, seed, ratio and the quantities."""
    rows = []
    for results in sorted((sweep_dir / "cases").glob("*/results.json")):
        r = json.loads(results.read_text())
        axes, scalars = r.get("axes", {}), r.get("scalars", {})
        if "fluid.k_c" not in axes or "fluid.model" not in axes:
            raise ValueError(f"{results}: the sweep must have the axes fluid.k_c and fluid.model "
                             f"(this case has {sorted(axes)})")
        row = {"case_id": r.get("case_id"), "k_c_d2": float(axes["fluid.k_c"]), "model": axes["fluid.model"],
               "seed": r.get("seed"),
               "diffusion_over_momentum": number(scalars.get("diffusion_over_momentum"), booleans=False)}
        for q in QUANTITIES:
            found = [v for k, v in scalars.items() if k.startswith(q + "_at_")]
            row[q] = number(found[0], booleans=False) if len(found) == 1 else math.nan
        rows.append(row)
    if not rows:
        raise ValueError(f"{sweep_dir}: no finished case (cases/*/results.json)")
    return rows


def summarise(rows: Sequence[dict]) -> List[dict]:
    """Per k_c and model: each quantity's mean, and (for the other models)
    the paired difference from the coupled model over the seeds both ran."""
    out = []
    for k_c in sorted({r["k_c_d2"] for r in rows}, reverse=True):
        group = [r for r in rows if r["k_c_d2"] == k_c]
        ref = {r["seed"]: r for r in group if r["model"] == REFERENCE}
        n, ratio, ratio_se = mean_se([r["diffusion_over_momentum"] for r in group])
        for model in sorted({r["model"] for r in group}, key=lambda m: (m != REFERENCE, m)):
            mine = [r for r in group if r["model"] == model]
            entry = {"k_c_d2": k_c, "model": model, "ratio": {"n": n, "mean": ratio, "se": ratio_se}}
            for q in QUANTITIES:
                m = mean_se([r[q] for r in mine])
                entry[q] = {"n": m[0], "mean": m[1], "se": m[2]}
                d = mean_se([r[q] - ref[r["seed"]][q] for r in mine if r["seed"] in ref]) \
                    if model != REFERENCE else (0, math.nan, math.nan)
                entry[q + "_minus_coupled"] = {"n": d[0], "mean": d[1], "se": d[2]}
            out.append(entry)
    return out


def format_table(summary: Sequence[dict]) -> str:
    head = ("| k_c [d̄²] | t_diff/ζ_v (Info) | model | " +
            " | ".join(f"{q}: mean | − coupled" for q in QUANTITIES) + " |")
    lines = [head, "|" + "---|" * (3 + 2 * len(QUANTITIES))]
    for e in summary:
        cells = [f"{e['k_c_d2']:.0e}", cell(e["ratio"], 2), e["model"]]
        for q in QUANTITIES:
            cells += [cell(e[q], 3, with_n=True),
                      "–" if e["model"] == REFERENCE else cell(e[q + "_minus_coupled"], 2)]
        lines.append("| " + " | ".join(cells) + " |")
    return "\n".join(lines)


def run(sweep_dir: Path, out: Path) -> str:
    """Writes model_cases.csv, model_summary.csv and models_vs_ratio.png into
    ``out``; returns the markdown table."""
    rows = case_rows(sweep_dir)
    summary = summarise(rows)
    out.mkdir(parents=True, exist_ok=True)
    write_csv(out / "model_cases.csv", rows, ["case_id", "k_c_d2", "model", "seed", "diffusion_over_momentum",
                                              *QUANTITIES])
    flat = []
    for e in summary:
        row: Dict[str, object] = {"k_c_d2": e["k_c_d2"], "model": e["model"], "ratio": e["ratio"]["mean"]}
        for q in QUANTITIES:
            for part in ("", "_minus_coupled"):
                for stat in ("n", "mean", "se"):
                    row[f"{q}{part}_{stat}"] = e[q + part][stat]
        flat.append(row)
    write_csv(out / "model_summary.csv", flat, list(flat[0]))
    figure(summary, out / "models_vs_ratio.png", QUANTITIES, REFERENCE)
    return format_table(summary)
