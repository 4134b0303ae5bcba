"""The consolidation test of the wet model, packing by packing, with the
skeleton's modulus measured independently (docs/accuracy.md, "The
consolidation test, at rest"):

    build/venv/bin/python bench/consolidation_acceptance.py --out FILE.jsonl
        [--seeds 1-8] [--fluid '{"spacing": 2}'] [--workers 2]

For each packing of a 600-grain layer prepared at rest (tau = 0):

1. the constrained modulus M from a drained step of sigma_n on the same
   packing (`fluid.model: drained`: P = P_inj everywhere, so the skeleton
   alone answers): sigma_n − 0.05 sigma_n over 1500 t0, the swelling Δh
   3000 t0 after the ramp, less the layer's own drift over as long at rest
   before it; M = 0.05 sigma_n · h / Δh;
2. the P_inj step of the pressure-step protocol (+0.05 sigma_n over 1500 t0,
   k_c = 3e-8 d̄², watched 8 t_diff) on the coupled model with the scene's
   fluid keys;
3. the largest miss of the top pressure from the ramped consolidation
   series with t_c = t_diff·(1 + 1/(M·β·φ)), M from step 1, in fractions of
   the step; and what the layer did during the watch: the largest drop of
   its thickness between two samples (a compaction burst), its slip and its
   largest wall velocity.

One JSON line per packing is appended to FILE as it finishes (units in
every key); a packing already in FILE is not run again, so an interrupted
run resumes. The acceptance asks for a miss below 0.05 on 7 packings of 8.
`--table` prints the table of every form in FILE (docs/accuracy.md).
"""
from __future__ import annotations

import argparse
import json
import math
import sys
from concurrent.futures import ProcessPoolExecutor
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT / "client_py"))

from gouge import Server  # noqa: E402
from gouge.analysis.diffusion import layered_ramped_fraction, ramped_series_fraction  # noqa: E402
from gouge.protocols.pressure_step import PressureStepSettings, pressure_step  # noqa: E402

STEP = 0.05     # of sigma_n, both steps
RAMP = 1500.0   # [t0]
AFTER = 3000.0  # [t0] after the sigma_n ramp
K_C = 3e-8      # [d̄²]: t_diff ≈ 3000 t0, about ten elastic periods
DRAINED_SAMPLE = 100.0  # [t0] between thickness samples of the drained step
# How close to P_inj the top pressure must be before the step [of sigma_n]:
# the rise is counted from the top pressure then, so what is left of the
# preparation's own pressure is added to the step (at 0.002 sigma_n, the
# earlier rule, up to 0.04 of a 0.05 sigma_n step: an elastic lattice ended
# 1.027 of the step above it).
SETTLED_PRESSURE = 1e-4
# A thickness drop between two samples larger than this is a compaction
# event [d̄] in the coupled watch: a packing answering a step elastically
# only swells there (its largest "drop" is then −1e-7 or less), the events
# seen drop by 1e-5 and more. In the drained step nothing damps the top
# wall, which rings by a tenth of the swelling between samples; an event
# there is a drop of more than half the swelling (the one seen: 0.9 of it).
EVENT_DROP = 1e-6
DRAINED_EVENT_SHARE = 0.5
# What a grain's drag (fluid.grain_drag) is relative to, in the records from
# when the grain was left out of the solid around it (compact_coupling.h);
# records without the key counted the grain in its faces' mean, those
# reading "the other grains" had no reaction on them, and "..., pushed
# back" relaxed at the grain's own mass rather than the two bodies' reduced one;
# "..., at the two-body rate" relaxed the pair exactly (a call of expm1) at
# every step, "..., relaxed as backward Euler" as backward Euler does, and
# the present drag with the exponential's 12-term sum; "..., held over the
# fluid step" (n_f > 1) was taken with the fluid step's forces and held with
# them instead of at every step.
DRAG_REFERENCE = "the other grains, pushed back at the two-body rate, its exponential a 12-term sum"
# The form that passes (docs/accuracy.md): its packings' moduli and rattlers
# are the table's.
PASSING = {"coupling": "compact", "grid": "cells", "grain_drag": True, "grain_drag_law": "single_grain",
           "spacing": 2.0}


def layer(seed: int, fluid: dict, grains: dict) -> dict:
    """The scene; `grains` adds grains keys (--grains), e.g. the lattice layout."""
    return {"name": "consolidation-acceptance", "grains": {"interior": 600, "aspect": 1.0, "seed": seed, **grains},
            "fluid": {"k_c": K_C, **fluid}, "load": {"tau_over_sigma_n": 0.0}}


def drained_modulus(seed: int, cache: str, grains: dict) -> dict:
    """M [E] of the packing from a drained unloading step of sigma_n."""
    scene = layer(seed, {"model": "drained"}, grains)
    with Server(scene=scene, cache=cache) as s, s.client(timeout=600) as c:
        c.run(duration=2000.0, timeout=None)  # the packing's first creep under its loads
        q = c.query()
        h_rest, sigma_n = float(q.thickness), float(q.sigma_n)
        c.run(duration=RAMP + AFTER, timeout=None)
        drift = float(c.query().thickness) - h_rest
        h0 = float(c.query().thickness)
        c.set_load(sigma_n=(1.0 - STEP) * sigma_n, ramp=RAMP)
        # Sampled, so that a compaction during the step shows: unloading, a
        # packing only swells, and a drop between samples is an event (its M
        # is then not the skeleton's elastic one).
        thickness = [h0]
        for _ in range(int((RAMP + AFTER) / DRAINED_SAMPLE)):
            c.run(duration=DRAINED_SAMPLE, timeout=None)
            thickness.append(float(c.query().thickness))
        swelling = thickness[-1] - h0 - drift
        drops = -np.diff(np.asarray(thickness))
    return {"modulus_E": STEP * sigma_n * h0 / swelling, "swelling_d": swelling, "drift_d": drift,
            "thickness_d": h0, "largest_compaction_d": float(drops.max())}


def consolidation_step(seed: int, fluid: dict, cache: str, grains: dict) -> dict:
    settings = PressureStepSettings(tau_over_sigma_n=0.0, ramp=RAMP, diffusion_times=8.0,
                                    samples_per_diffusion_time=50, settle_max=40000.0,
                                    settle_pressure_over_sigma_n=SETTLED_PRESSURE)
    with Server(scene=layer(seed, fluid, grains), cache=cache) as s, s.client(timeout=600) as c:
        out = pressure_step(c, settings)
        out["porosity_3d"] = (1.0 + 2.0 * float(c.query().porosity)) / 3.0
        out["grid"] = c.pressure_grid()  # the layer's own rows of k and φ, at the watch's end
        out["rattler_solid_share"] = rattler_share(c.snapshot())
        scene = json.loads(c.info().scene_json)
    out["eta"] = scene["fluid"]["eta"]
    out["beta_per_E"] = scene["fluid"]["beta"]
    out["coupling"] = scene["fluid"].get("coupling"), scene["fluid"].get("grid"), scene["fluid"]["spacing"]
    return out


def rattler_share(snap: dict) -> float:
    """The share of the interior grains' solid volume in grains with fewer
    than two contacts: what carries no load and drifts with the seepage."""
    contacts = np.zeros(len(snap["id"]), dtype=int)
    np.add.at(contacts, snap["contact_i"], 1)
    np.add.at(contacts, snap["contact_j"], 1)
    interior = snap["kind"] == 0
    volume = snap["radius"] ** 3
    return float(volume[interior & (contacts < 2)].sum() / volume[interior].sum())


def layered_consolidation(step: dict, modulus: float, t: np.ndarray) -> np.ndarray:
    """The top pressure's fraction of the step from 1D consolidation through
    the layer's own rows (mean k and β·φ + 1/M per row of the model's grid),
    where the series takes one diffusivity for the whole layer."""
    g = step["grid"]
    rows = g["row_z"] > 0  # a cell grid's row 0 is the reservoir face; wall rows' row 0 is held
    k = g["permeability"].mean(axis=1)[rows]
    storage = step["beta_per_E"] * g["porosity"].mean(axis=1)[rows] + 1.0 / modulus
    height = (g["permeability"].shape[0] - 1) * g["dz"]
    return layered_ramped_fraction(t, g["row_z"][rows], k, storage, step["eta"], height, RAMP)


def run_packing(seed: int, fluid: dict, cache: str, grains: dict) -> dict:
    m = drained_modulus(seed, cache, grains)
    step = consolidation_step(seed, fluid, cache, grains)
    sc, series = step["scalars"], step["series"]
    t = np.asarray(series["time_after_step_t0"])
    f = np.asarray(series["top_pressure_rise_E"]) / step["step_E"]
    thickness = np.asarray(series["thickness_change_d"])
    t_diff = sc["diffusion_time_t0"]
    beta_phi = step["beta_per_E"] * step["porosity_3d"]  # the storage of the fluid [1/E]
    t_c = t_diff * (1.0 + 1.0 / (m["modulus_E"] * beta_phi))
    miss = float(np.max(np.abs(f - ramped_series_fraction(t, t_c, RAMP))))
    layered = float(np.max(np.abs(f - layered_consolidation(step, m["modulus_E"], t))))
    # Rattlers drifting through the skeleton carry solid with the seepage:
    # with the single-grain drag their flux is r times the fluid's, so the
    # layer consolidates as with (1 + r) times the diffusivity
    # (docs/fluid.md, "What the rest of the miss is").
    r_share = step["rattler_solid_share"]
    drifting = float(np.max(np.abs(f - ramped_series_fraction(t, t_c / (1.0 + r_share), RAMP))))
    drops = -np.diff(thickness) if thickness.size > 1 else np.array([0.0])
    return {"seed": seed, **form_of(fluid, grains), "settle_top_pressure_excess_E": sc["settle_top_pressure_excess_E"],
            "coupling_grid_spacing": step["coupling"],
            "modulus_drained_E": m["modulus_E"], "modulus_swelling_E": sc["constrained_modulus_E"],
            "drained_swelling_d": m["swelling_d"], "drained_drift_d": m["drift_d"],
            "drained_largest_compaction_between_samples_d": m["largest_compaction_d"],
            "diffusion_time_t0": t_diff, "consolidation_time_t0": t_c,
            "half_rise_t0": sc["half_rise_t0"], "settled": sc["settled"],
            "max_miss_of_step": miss, "max_miss_swelling_modulus_of_step": sc["consolidation_max_deviation"],
            "max_miss_layered_of_step": layered,
            "rattler_solid_share": r_share, "max_miss_with_rattler_drift_of_step": drifting,
            "largest_compaction_between_samples_d": float(drops.max()),
            "final_swelling_d": float(thickness[-1]) if thickness.size else math.nan}


def parse_seeds(text: str) -> list[int]:
    if "-" in text:
        a, b = text.split("-")
        return list(range(int(a), int(b) + 1))
    return [int(s) for s in text.split(",")]


def events(r: dict) -> list[str]:
    """What a packing did besides answering the step elastically: a
    compaction during the drained step (its M is then not elastic) or
    during the coupled watch. Records from before the drained step was
    sampled name only the watch's."""
    out = []
    drained = r.get("drained_largest_compaction_between_samples_d")
    if drained is not None and drained > DRAINED_EVENT_SHARE * r["drained_swelling_d"]:
        out.append(f"compacts {drained:.1e} d̄ in the drained step")
    if r["largest_compaction_between_samples_d"] > EVENT_DROP:
        out.append(f"compacts {r['largest_compaction_between_samples_d']:.1e} d̄ in the watch")
    return out


def form_of(fluid: dict, grains: dict) -> dict:
    """What a record of this run says of its form (form_key reads it)."""
    return {"fluid": fluid, **({"grains": grains} if grains else {}),
            **({"drag_relative_to": DRAG_REFERENCE} if fluid.get("grain_drag") else {}),
            "settled_pressure_over_sigma_n": SETTLED_PRESSURE}


def form_key(r: dict) -> str:
    """The form a record was run with: its fluid keys, its grains keys, what
    its drag was relative to and the settling rule before its step."""
    key = json.dumps(r["fluid"], sort_keys=True) + ("" if "grains" not in r else " on " + json.dumps(r["grains"]))
    if r["fluid"].get("grain_drag"):
        key += ", drag relative to " + r.get("drag_relative_to", "its faces' mean (the grain in it)")
    return key + f", settled to {r.get('settled_pressure_over_sigma_n', 0.002):g} σ_n"


def table(path: Path) -> str:
    """The acceptance table of every form in the file, as markdown: the miss
    of each packing (seed order) and how many are below 0.05, against the
    consolidation series and, where the rattlers were counted, against the
    series with their drift (1 + r); and the packings with an event
    (events()). Then each packing's moduli and rattlers, from the form that
    passes (PASSING)."""
    forms: dict = {}
    for line in path.read_text().splitlines():
        r = json.loads(line)
        forms.setdefault(form_key(r), []).append(r)
    rows = ["| form | packings | miss of the step, packings 1, 2, … | below 0.05 | "
            "with the rattlers' drift | below 0.05 | events |",
            "|---|---|---|---|---|---|---|"]
    packings: dict = {}
    for keys, rs in forms.items():
        rs.sort(key=lambda r: r["seed"])
        misses = ", ".join(f"{r['max_miss_of_step']:.3f}" for r in rs)
        below = sum(r["max_miss_of_step"] < 0.05 for r in rs)
        drift = [r.get("max_miss_with_rattler_drift_of_step") for r in rs]
        drifting = ", ".join(f"{d:.3f}" for d in drift) if None not in drift else "–"
        below_drifting = f"{sum(d < 0.05 for d in drift)} of {len(rs)}" if None not in drift else "–"
        noted = "; ".join(f"{r['seed']}: " + ", ".join(events(r)) for r in rs if events(r)) or "none"
        rows.append(f"| `{keys}` | {len(rs)} | {misses} | {below} of {len(rs)} | {drifting} | {below_drifting} | "
                    f"{noted} |")
        if "grains" not in rs[0] and rs[0]["fluid"] == PASSING and rs[0].get("drag_relative_to") == DRAG_REFERENCE:
            for r in rs:
                packings[r["seed"]] = r
    rows += ["", "| packing | M drained [E] | M from the swelling [E] | rattlers' share of the solid |",
             "|---|---|---|---|"]
    for seed in sorted(packings):
        r = packings[seed]
        m_s = "–" if r["modulus_swelling_E"] is None else f"{r['modulus_swelling_E']:.3f}"
        share = f"{r['rattler_solid_share']:.3f}" if "rattler_solid_share" in r else "–"
        rows.append(f"| {seed} | {r['modulus_drained_E']:.3f} | {m_s} | {share} |")
    return "\n".join(rows)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--out", required=True, type=Path)
    ap.add_argument("--table", action="store_true", help="print the table of FILE and stop")
    ap.add_argument("--seeds", default="1-8")
    ap.add_argument("--fluid", default="{}", help="fluid keys of the coupled runs (JSON)")
    ap.add_argument("--grains", default="{}", help='extra grains keys (JSON), e.g. {"layout": "lattice"}')
    ap.add_argument("--workers", type=int, default=2)
    ap.add_argument("--cache", default=str(ROOT / "build" / "cache"))
    args = ap.parse_args()
    if args.table:
        print(table(args.out))
        return
    fluid, grains = json.loads(args.fluid), json.loads(args.grains)
    done = set()
    if args.out.exists():
        this_form = form_key(form_of(fluid, grains))
        for line in args.out.read_text().splitlines():
            r = json.loads(line)
            if form_key(r) == this_form:
                done.add(r["seed"])
    remaining = [s for s in parse_seeds(args.seeds) if s not in done]
    print(f"{len(done)} packings in {args.out} already, {len(remaining)} to run", flush=True)
    with ProcessPoolExecutor(max_workers=args.workers) as pool:
        futures = {pool.submit(run_packing, s, fluid, args.cache, grains): s for s in remaining}
        for fut in futures:
            r = fut.result()
            with args.out.open("a") as f:
                f.write(json.dumps(r) + "\n")
            print(f"packing {r['seed']}: M {r['modulus_drained_E']:.3g} E (from the swelling "
                  f"{r['modulus_swelling_E']}), miss {r['max_miss_of_step']:.3f} of the step, largest "
                  f"compaction {r['largest_compaction_between_samples_d']:.2e} d̄", flush=True)


if __name__ == "__main__":
    main()
