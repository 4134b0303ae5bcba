#!/usr/bin/env bash
# One run on 1 and 2 threads against a reference build, alternated in the same
# run so machine noise hits every variant alike.
#   bench/threads.sh SCENE STEPS [WARMUP] [REPEATS]    e.g. bench/threads.sh dry-16k-sliding 3000 500 3
# BASE: a reference gouge-bench (default: none; e.g. an older build's
# build/bin/gouge-bench), run with BASE_ARGS (default --threads 1; empty for a
# build from before --threads). CACHE: the packing cache
# (default build/cache). WRAP: a command each run goes through (e.g. one that
# stops the machine's other work for its length). Each run writes to a file
# and is read after it ended: a parser starting beside a run takes a core from
# it (python3 through a pyenv shim costs half a second of CPU), which is what
# two threads need. Prints every run as a JSON line, then the medians,
# the speed-up of 2 threads over 1 (median of the per-repeat ratios), one
# thread against BASE, and whether every variant ended in the same state_hash.
# PER_CORE=1: each repeat also runs one thread pinned to each core (taskset),
# for machines whose cores differ in speed (virtual ones may: docs/performance.md);
# the summary then gives 2 threads over each core's one thread, and the
# parallel efficiency, 2 threads over the sum of the two cores' speeds.
set -euo pipefail
cd "$(dirname "$0")/.."
SCENE=${1:?scene}; STEPS=${2:?steps}; WARMUP=${3:-500}; REPEATS=${4:-3}
BASE=${BASE:-}; BASE_ARGS=${BASE_ARGS---threads 1}; CACHE=${CACHE:-build/cache}; WRAP=${WRAP:-}
PER_CORE=${PER_CORE:-}
out=$(mktemp)
build/bin/gouge-bench --scene "$SCENE" --steps 10 --warmup 0 --cache "$CACHE" >/dev/null 2>&1  # prepare, untimed
one=$(mktemp)
run() {  # label, command...
    local label=$1; shift
    ${WRAP:-} "$@" --scene "$SCENE" --steps "$STEPS" --warmup "$WARMUP" --cache "$CACHE" --json >"$one" 2>/dev/null
    /usr/bin/python3 -c 'import json,sys; r=json.load(open(sys.argv[2])); r["variant"]=sys.argv[1]; print(json.dumps(r))' \
        "$label" "$one" | tee -a "$out"
}
for r in $(seq "$REPEATS"); do
    [ -n "$BASE" ] && run base "$BASE" $BASE_ARGS
    run threads1 build/bin/gouge-bench --threads 1
    run threads2 build/bin/gouge-bench --threads 2
    if [ -n "$PER_CORE" ]; then
        run core0 taskset -c 0 build/bin/gouge-bench --threads 1
        run core1 taskset -c 1 build/bin/gouge-bench --threads 1
    fi
done
/usr/bin/python3 - "$out" <<'PY'
import json, statistics, sys
rows = [json.loads(l) for l in open(sys.argv[1]) if l.strip()]
by = {}
for r in rows:
    by.setdefault(r["variant"], []).append(r["grain_steps_per_s"])
med = {k: statistics.median(v) for k, v in by.items()}
ratios = [b / a for a, b in zip(by["threads1"], by["threads2"])]
pair = statistics.median(ratios)
summary = {"scene": rows[0]["scene"], "steps": rows[0]["steps"], "runs": len(by["threads1"]),
           "median_grain_steps_per_s": med, "speedup_2_over_1": round(pair, 3),
           "speedup_range": [round(min(ratios), 3), round(max(ratios), 3)],
           "same_state_hash": len({r["state_hash"] for r in rows}) == 1}
if "base" in by:
    against = [a / b for a, b in zip(by["threads1"], by["base"])]
    summary["threads1_over_base"] = round(statistics.median(against), 3)
    summary["threads1_over_base_range"] = [round(min(against), 3), round(max(against), 3)]
if "core0" in by:
    for c in ("core0", "core1"):
        over = [b / a for a, b in zip(by[c], by["threads2"])]
        summary[f"threads2_over_{c}"] = round(statistics.median(over), 3)
    summary["core0_over_core1"] = round(statistics.median([a / b for a, b in zip(by["core0"], by["core1"])]), 3)
    eff = [t / (a + b) for t, a, b in zip(by["threads2"], by["core0"], by["core1"])]
    summary["efficiency"] = round(statistics.median(eff), 3)
print(json.dumps(summary))
PY
rm -f "$out" "$one"
