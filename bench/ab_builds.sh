#!/usr/bin/env bash
# Two builds of gouge-bench on the same scene, alternating in every repeat so
# that machine noise hits both alike; prints each run and the median of the
# per-repeat ratios NEW/OLD per thread count, and whether all runs ended in
# the same state_hash (they must, for a change that keeps the bits).
#   OLD=path/to/old/gouge-bench bench/ab_builds.sh SCENE STEPS WARMUP REPEATS
# NEW: default build/bin/gouge-bench. THREADS: thread counts to run (default
# "2 1"). CACHE: packing cache (default build/cache). WRAP: a command each run
# goes through (e.g. one that stops the machine's other work for its length).
set -euo pipefail
cd "$(dirname "$0")/.."
SCENE=${1:?scene}; STEPS=${2:?steps}; WARMUP=${3:-500}; REPEATS=${4:-5}
OLD=${OLD:?set OLD to the other build of gouge-bench}; NEW=${NEW:-build/bin/gouge-bench}
THREADS=${THREADS:-2 1}; CACHE=${CACHE:-build/cache}; WRAP=${WRAP:-}
out=$(mktemp); one=$(mktemp)
for r in $(seq "$REPEATS"); do
    for t in $THREADS; do
        for variant in old new; do
            bin=$OLD; [ $variant = new ] && bin=$NEW
            ${WRAP:-} "$bin" --scene "$SCENE" --steps "$STEPS" --warmup "$WARMUP" --threads "$t" --cache "$CACHE" \
                --json >"$one" 2>/dev/null
            /usr/bin/python3 -c 'import json,sys; d=json.load(open(sys.argv[1])); print(sys.argv[2], sys.argv[3], sys.argv[4], d["grain_steps_per_s"], d["state_hash"])' \
                "$one" "$r" "$t" "$variant" | tee -a "$out"
        done
    done
done
/usr/bin/python3 - "$out" <<'PY'
import collections, statistics, sys
rows = [l.split() for l in open(sys.argv[1]) if l.strip()]
by = collections.defaultdict(dict)
for r, t, variant, rate, _ in rows:
    by[(t, r)][variant] = float(rate)
for t in sorted({t for t, _ in by}):
    pairs = [v for (tt, _), v in by.items() if tt == t]
    ratios = [p["new"] / p["old"] for p in pairs]
    print(f"{t} thread(s): new/old median {statistics.median(ratios):.3f} "
          f"(range {min(ratios):.3f}-{max(ratios):.3f}, {len(ratios)} repeats); "
          f"medians new {statistics.median(p['new'] for p in pairs) / 1e6:.1f} M, "
          f"old {statistics.median(p['old'] for p in pairs) / 1e6:.1f} M grain-steps/s")
print("same state_hash:", len({r[4] for r in rows}) == 1)
PY
rm -f "$out" "$one"
