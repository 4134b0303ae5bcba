"""What each setting of the accuracy battery's knobs costs, measured on a
quiet machine rather than read from the battery's case timings (which share
the machine with whatever else runs).

    build/venv/bin/python bench/knob_speeds.py [--repeats 5] [--steps 40000] [--out docs/figures/accuracy/speeds.json]

For each cost state (a 600-grain layer: dry sliding, wet sliding, wet at
rest; docs/accuracy.md) and each knob setting of gouge.studies.accuracy.KNOBS that
applies to it, one `gouge-bench --threads 1` run of ``--steps`` steps;
the settings alternate within a repeat so that each is compared with the
reference of the same repeat. Speed-up = simulated time per wall second over
the reference's: (c_dt / c_dt_ref) · wall_ref / wall, since every run takes
the same number of steps. Writes the medians and ranges as JSON, which
`python -m gouge accuracy --speeds FILE` puts in its table and figures.
Stop other work first (the numbers are only as quiet as the machine).
"""
from __future__ import annotations

import argparse
import copy
import json
import statistics
import subprocess
import sys
import tempfile
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT / "client_py"))

from gouge.studies.accuracy import KNOBS, setting_label  # noqa: E402
from gouge.sweep.cases import set_dotted  # noqa: E402

# The layer of the battery's members (600 grains, l/h = 1, default-wet's
# k_c), sliding at tau = 0.35 sigma_n or at rest at 0.2 sigma_n.
COST_STATES = {
    "dry-sliding": ({"grains": {"interior": 600}, "load": {"tau_over_sigma_n": 0.35}}, False),
    "wet-sliding": ({"grains": {"interior": 600}, "load": {"tau_over_sigma_n": 0.35}, "fluid": {"k_c": 1e-6}}, True),
    "wet-rest": ({"grains": {"interior": 600}, "load": {"tau_over_sigma_n": 0.2}, "fluid": {"k_c": 1e-6}}, True),
}


def settings(wet: bool) -> list[tuple[str, object]]:
    """("reference", None) and each knob's other values, one at a time."""
    out = [("reference", None)]
    for k in KNOBS:
        if k.wet and not wet:
            continue
        out += [(k.key, v) for v in k.values if v != k.reference]
    return out


def scene_of(base: dict, key: str, value) -> dict:
    scene = copy.deepcopy(base)
    for k in KNOBS:
        if (k.wet and "fluid" not in scene) or k.sets:
            continue
        set_dotted(scene, k.key, k.reference)
    knob = next((k for k in KNOBS if k.key == key), None)
    for dotted, v in (knob.keys_of(value) if knob else {}).items():
        set_dotted(scene, dotted, v)
    return scene


def bench(binary: Path, scene: dict, steps: int, warmup: int, cache: Path) -> dict:
    with tempfile.NamedTemporaryFile("w", suffix=".json", delete=False) as f:
        json.dump(scene, f)
    out = subprocess.run([str(binary), "--scene", f.name, "--steps", str(steps), "--warmup", str(warmup),
                          "--threads", "1", "--json", "--cache", str(cache)],
                         check=True, capture_output=True, text=True).stdout
    Path(f.name).unlink()
    return json.loads(out)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--repeats", type=int, default=5)
    ap.add_argument("--steps", type=int, default=40000)
    ap.add_argument("--warmup", type=int, default=1000)
    ap.add_argument("--bench", type=Path, default=ROOT / "build" / "bin" / "gouge-bench")
    ap.add_argument("--cache", type=Path, default=ROOT / "build" / "cache")
    ap.add_argument("--out", type=Path, default=ROOT / "docs" / "figures" / "accuracy" / "speeds.json")
    ap.add_argument("--table", type=Path, help="print the Markdown table of a speeds file and measure nothing")
    args = ap.parse_args()
    if args.table:
        print(markdown(json.loads(args.table.read_text())))
        return

    ratios: dict[str, dict[str, list[float]]] = {s: {} for s in COST_STATES}
    rates: dict[str, dict[str, list[float]]] = {s: {} for s in COST_STATES}
    c_ref = next(k.reference for k in KNOBS if k.key == "integration.c_dt")
    for repeat in range(args.repeats):
        for state, (base, wet) in COST_STATES.items():
            walls = {}
            for key, value in settings(wet):
                r = bench(args.bench, scene_of(base, key, value), args.steps, args.warmup, args.cache)
                c_dt = scene_of(base, key, value)["integration"]["c_dt"]
                label = setting_label(key, value)
                walls[label] = (r["wall_s"], c_dt)
                rates[state].setdefault(label, []).append(r["grain_steps_per_s"])
            ref_wall, _ = walls["reference"]
            for label, (wall, c_dt) in walls.items():
                ratios[state].setdefault(label, []).append(c_dt / c_ref * ref_wall / wall)
            print(f"repeat {repeat + 1}/{args.repeats} {state}: " +
                  ", ".join(f"{k} {v[-1]:.2f}" for k, v in ratios[state].items()), flush=True)

    result = {"command": " ".join(["bench/knob_speeds.py"] + sys.argv[1:]), "steps": args.steps,
              "repeats": args.repeats, "states": {}}
    for state in COST_STATES:
        result["states"][state] = {
            label: {"speedup": statistics.median(v), "min": min(v), "max": max(v),
                    "grain_steps_per_s": statistics.median(rates[state][label])}
            for label, v in ratios[state].items()}
    args.out.parent.mkdir(parents=True, exist_ok=True)
    args.out.write_text(json.dumps(result, indent=2) + "\n")
    print(f"written {args.out}")
    print(markdown(result))


def markdown(result: dict) -> str:
    """Speed-ups (median, range over the repeats) per setting and state."""
    states = list(result["states"])
    labels = list(dict.fromkeys(label for state in states for label in result["states"][state]))
    lines = ["| setting | " + " | ".join(states) + " |", "|---|" + "---|" * len(states)]
    for label in labels:
        cells = []
        for state in states:
            r = result["states"][state].get(label)
            cells.append(f"{r['speedup']:.2f} ({r['min']:.2f}–{r['max']:.2f})" if r else "")
        lines.append(f"| {label} | " + " | ".join(cells) + " |")
    return "\n".join(lines)


if __name__ == "__main__":
    main()
