#!/usr/bin/env bash
# Cost per grain-step of gouge-bench across layer sizes, interleaved so that
# machine noise hits every size alike. Every run gets the same work (about
# GRAIN_STEPS grain-steps: steps = GRAIN_STEPS / interior grains), so small
# layers are timed for as long as large ones and a burst of load on a shared
# machine weighs on each run alike.
#   bench/scaling.sh [REPEATS] [GRAIN_STEPS] [SIZES...]    e.g. bench/scaling.sh 5 1.3e8 1k 4k 16k 64k
# Prints every run as a JSON line, then per size the median grain-steps/s, the
# cost relative to the first size, and the peak memory per grain.
set -euo pipefail
cd "$(dirname "$0")/.."
REPEATS=${1:-5}; GRAIN_STEPS=${2:-1.3e8}; shift 2 || true
SIZES=("$@"); [ ${#SIZES[@]} -gt 0 ] || SIZES=(1k 4k 16k 64k)
CORE=${CORE:-1}
steps_for() {  # 1k -> GRAIN_STEPS / 1000, at least 500
    /usr/bin/python3 -c "import sys; n=int(sys.argv[1].rstrip('k'))*1000; print(max(500, round(float(sys.argv[2])/n)))" "$1" "$GRAIN_STEPS"
}
out=$(mktemp)
for s in "${SIZES[@]}"; do build/bin/gouge-bench --scene "dry-$s-sliding" --steps 10 --warmup 0 >/dev/null 2>&1; done
for r in $(seq "$REPEATS"); do
    for s in "${SIZES[@]}"; do
        taskset -c "$CORE" build/bin/gouge-bench --scene "dry-$s-sliding" --steps "$(steps_for "$s")" --json 2>/dev/null | tee -a "$out"
    done
done
/usr/bin/python3 - "$out" <<'PY'
import json, statistics, sys
rows = [json.loads(l) for l in open(sys.argv[1]) if l.strip()]
order = list(dict.fromkeys(r["scene"] for r in rows))
base = None
for scene in order:
    rs = [r for r in rows if r["scene"] == scene]
    rate = statistics.median(r["grain_steps_per_s"] for r in rs)
    base = base or rate
    print(json.dumps({"scene": scene, "grains": rs[0]["grains"], "median_grain_steps_per_s": rate,
                      "cost_relative_to_first": base / rate,
                      "peak_rss_bytes_per_grain": max(r.get("peak_rss_bytes_per_grain", 0) for r in rs),
                      "runs": len(rs)}))
PY
rm -f "$out"
