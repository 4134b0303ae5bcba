"""bench/preset_speeds_sliding.py, the command docs/performance.md and
docs/accuracy.md quote for the presets' speed-ups on a sliding layer, run
small: each preset over the same simulated time (fast a quarter of the
reference's steps, balanced half), both builds in every repeat, and the
medians it reports are the ratios of the wall times it printed."""
import re
import subprocess
import sys
from pathlib import Path

from gouge.server import find_server_binary

ROOT = Path(__file__).resolve().parents[2]


def test_preset_speeds_over_the_same_simulated_time(cache_dir):
    bench = find_server_binary().with_name("gouge-bench")
    r = subprocess.run([sys.executable, str(ROOT / "bench/preset_speeds_sliding.py"), "--scene", "dry-1k-sliding",
                        "--steps", "2000", "--repeats", "1", "--bin", str(bench), "--other", str(bench),
                        "--cache", str(cache_dir)], capture_output=True, text=True, timeout=600)
    assert r.returncode == 0, r.stderr
    runs = re.findall(r"repeat 1 (bin|other) (\w+): ([0-9.]+) s for (\d+) steps, \d+ builds, .* state hash (\w+)",
                      r.stdout)
    assert len(runs) == 6, r.stdout
    steps = {(build, preset): int(n) for build, preset, _, n, _ in runs}
    assert steps[("bin", "reference")] == 2000 and steps[("bin", "balanced")] == 1000 and steps[("bin", "fast")] == 500
    # The same binary twice: the same trajectory, so the same state hashes.
    hashes = {(build, preset): h for build, preset, _, _, h in runs}
    for preset in ("reference", "balanced", "fast"):
        assert hashes[("bin", preset)] == hashes[("other", preset)]
    wall = {(build, preset): float(t) for build, preset, t, _, _ in runs}
    for build in ("bin", "other"):
        said = float(re.search(rf"{build} fast: speed-up median ([0-9.]+)", r.stdout).group(1))
        # Both printed to 4 digits, the ratio to 2 decimals.
        assert abs(said - wall[(build, "reference")] / wall[(build, "fast")]) < 0.006 + 2e-3 * said, r.stdout
