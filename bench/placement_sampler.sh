#!/usr/bin/env bash
# Samples, every PERIOD seconds until STOP_FILE exists, the two-thread speed-up
# of the 4k and 16k scenes between two measurements of what it costs to move
# a cache line between the machine's two vCPUs (docs/performance.md, "The
# host decides"): a virtual machine's vCPUs may sit near each other (a line
# crosses in ~30 ns) or far apart (~180 ns), and the 4k step's figure
# follows. One line per measurement is appended to LOG.
#   bench/placement_sampler.sh                 # defaults below
# BASE: a build to compare one thread with (bench/threads.sh); WRAP: what each
# run goes through (e.g. a command that stops the machine's other work for
# its length); REPEATS per scene (default 3); PERIOD (default 300 s);
# LOG (default build/placement-samples.log); STOP_FILE (default
# build/placement-sampler.stop). Needs build/machine_limits (the command in
# the head of bench/machine_limits.cpp).
set -uo pipefail
cd "$(dirname "$0")/.." || exit 2
PERIOD=${PERIOD:-300}; REPEATS=${REPEATS:-3}; WRAP=${WRAP:-}
LOG=${LOG:-build/placement-samples.log}; STOP_FILE=${STOP_FILE:-build/placement-sampler.stop}
[ -x build/machine_limits ] || { echo "build/machine_limits is missing: build it as bench/machine_limits.cpp says" >&2; exit 2; }
stamp() { date -u +%H:%M; }
while [ ! -e "$STOP_FILE" ]; do
    echo "$(stamp) $(${WRAP:-} build/machine_limits handover)" >>"$LOG"
    for scene in "dry-4k-sliding 20000 2000" "wet-4k-sliding 10000 1000" "dry-16k-sliding 4000 500"; do
        # shellcheck disable=SC2086
        echo "$(stamp) $(WRAP="$WRAP" bench/threads.sh $scene "$REPEATS" 2>/dev/null | tail -1)" >>"$LOG"
    done
    echo "$(stamp) $(${WRAP:-} build/machine_limits handover)" >>"$LOG"
    sleep "$PERIOD"
done
