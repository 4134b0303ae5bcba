#!/usr/bin/env bash
# Side-by-side throughput of gouge-bench and LAMMPS on the same sheared layer,
# alternating the two codes on the same core so machine noise hits both.
#   bench/compare_lammps.sh N TAU [REPEATS] [STEPS]     e.g. bench/compare_lammps.sh 4000 0.35 3 20000
# Needs build/bin/gouge-bench and the LAMMPS peer script (PEER, default ../shared/peers/lammps/bench.sh).
# THREADS=N (default 1): gouge on N threads against LAMMPS on N MPI ranks, neither pinned.
# Prints every run as a JSON line, then the medians and their ratio.
set -euo pipefail
cd "$(dirname "$0")/.."
N=${1:?N interior grains}; TAU=${2:?tau/sigma_n}; REPEATS=${3:-3}; STEPS=${4:-20000}
PEER=${PEER:-$(cd .. && pwd)/shared/peers/lammps/bench.sh}
CORE=${CORE:-1}; THREADS=${THREADS:-1}
case "$N" in 1000) size=1k ;; 4000) size=4k ;; 16000) size=16k ;; 64000) size=64k ;; *) echo "N must be 1000, 4000, 16000 or 64000" >&2; exit 2 ;; esac
case "$TAU" in 0.35) scene=dry-$size-sliding ;; 0.2) scene=dry-$size ;; *) echo "TAU must be 0.35 or 0.2 (the built-in scenes)" >&2; exit 2 ;; esac
out=$(mktemp)
build/bin/gouge-bench --scene "$scene" --steps 100 --warmup 0 >/dev/null 2>&1  # prepare (cached, not timed)
if [ "$THREADS" -gt 1 ]; then pin=(); else pin=(taskset -c "$CORE"); fi
for r in $(seq "$REPEATS"); do
    NP=$THREADS CORE=$CORE bash "$PEER" "$N" 1 "$TAU" "$STEPS" | tee -a "$out"
    "${pin[@]}" build/bin/gouge-bench --scene "$scene" --steps "$STEPS" --threads "$THREADS" --json 2>/dev/null | tee -a "$out"
done
/usr/bin/python3 - "$out" <<'PY'
import json, statistics, sys
rows = [json.loads(l) for l in open(sys.argv[1]) if l.strip()]
lmp = [r["atom_steps_per_s"] for r in rows if r.get("code") == "lammps"]
gg = [r["grain_steps_per_s"] for r in rows if "grain_steps_per_s" in r]
ratios = [g / l for g, l in zip(gg, lmp)]
print(json.dumps({"lammps_median": statistics.median(lmp), "gouge_median": statistics.median(gg),
                  "ratio_of_medians": statistics.median(gg) / statistics.median(lmp),
                  "median_pairwise_ratio": statistics.median(ratios), "runs": len(ratios)}))
PY
rm -f "$out"
