"""The accuracy presets' speed-up on a sliding dry layer: simulated time per
wall second against the reference preset's, over the same simulated time.

    taskset -c 0 build/venv/bin/python bench/preset_speeds_sliding.py [--scene dry-4k-sliding]
        [--steps 40000] [--repeats 3] [--bin build/bin/gouge-bench] [--other OTHER_BIN] [--cache DIR]

Each repeat runs the reference for ``--steps`` steps, balanced for half of
them and fast for a quarter (their time steps are 2 and 4 times the
reference's), each after a warm-up of a tenth, one thread; speed-up =
wall_reference / wall_preset within the repeat. With ``--other`` a second
build runs the same three right after, so that two builds compare in the
same sitting. Prints each run (wall time, neighbour builds, the neighbour
stage's share) and the medians. Pin it to one core and stop other work
first: the figures are only as quiet as the machine.
"""
from __future__ import annotations

import argparse
import json
import statistics
import subprocess
import tempfile
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
# A preset's time step against the reference's (server/core/scene/accuracy_preset.cpp).
STEP_RATIO = {"reference": 1, "balanced": 2, "fast": 4}


def preset_scene(scene: str, bin_dir: Path, preset: str, folder: Path) -> Path:
    """The built-in scene's JSON with its own time step dropped and the preset named."""
    text = subprocess.run([str(bin_dir / "gouge-scene"), scene], check=True, capture_output=True, text=True).stdout
    data = json.loads(text)
    data["integration"].pop("c_dt", None)
    data["integration"].pop("dt", None)
    data["accuracy"] = preset
    path = folder / f"{scene}-{preset}.json"
    path.write_text(json.dumps(data))
    return path


def run(bench: Path, scene: Path, steps: int, cache: Path | None) -> dict:
    cache_args = [] if cache is None else ["--cache", str(cache)]
    out = subprocess.run([str(bench), "--scene", str(scene), "--steps", str(steps), "--warmup", str(steps // 10),
                          "--threads", "1", "--json", *cache_args], check=True, capture_output=True, text=True).stdout
    return json.loads(out.strip().splitlines()[-1])


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--scene", default="dry-4k-sliding")
    parser.add_argument("--steps", type=int, default=40000, help="the reference's steps (balanced half, fast a quarter)")
    parser.add_argument("--repeats", type=int, default=3)
    parser.add_argument("--bin", type=Path, default=ROOT / "build/bin/gouge-bench")
    parser.add_argument("--other", type=Path, help="a second gouge-bench to run in the same repeats")
    parser.add_argument("--cache", type=Path, help="gouge-bench's packing cache (default: its own)")
    args = parser.parse_args()
    builds = {"bin": args.bin} if args.other is None else {"bin": args.bin, "other": args.other}
    speedups: dict[tuple[str, str], list[float]] = {}
    with tempfile.TemporaryDirectory() as tmp:
        scenes = {p: preset_scene(args.scene, args.bin.parent, p, Path(tmp)) for p in STEP_RATIO}
        for repeat in range(1, args.repeats + 1):
            for name, bench in builds.items():
                walls = {}
                for preset, ratio in STEP_RATIO.items():
                    d = run(bench, scenes[preset], args.steps // ratio, args.cache)
                    walls[preset] = d["wall_s"]
                    print(f"repeat {repeat} {name} {preset}: {d['wall_s']:.4g} s for {args.steps // ratio} steps, "
                          f"{d['neighbour_builds']} builds, neighbours {100 * d['stages']['neighbours']:.1f} % "
                          f"of the step, state hash {d['state_hash']}", flush=True)
                for preset in STEP_RATIO:
                    speedups.setdefault((name, preset), []).append(walls["reference"] / walls[preset])
    for (name, preset), values in speedups.items():
        print(f"{name} {preset}: speed-up median {statistics.median(values):.2f} "
              f"({min(values):.2f}-{max(values):.2f}, {len(values)} repeats)")


if __name__ == "__main__":
    main()
