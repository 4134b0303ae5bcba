#!/usr/bin/env bash
# Runs the studies listed in a lane file, one after another, pinned to one
# core, each resumed from its archive if it has one:
#
#     GOUGE_SERVER=/work/frozen2/build/bin/gouge-server studies/run-lane.sh CORE studies/queue/lane-a.txt
#
# Each line of the lane file is "SPEC FOLDER" (SPEC a file of experiments/
# without .json; FOLDER the sweep folder under studies/, kept out of git;
# '#' starts a comment). A folder that does not exist yet is unpacked from
# studies/under-way/FOLDER.jsonl.gz, else from studies/FOLDER.jsonl.gz, so
# the finished cases are skipped. When a study ends it is packed into
# studies/under-way/; studies/pack-under-way.sh packs the running ones.
set -uo pipefail
cd "$(dirname "${BASH_SOURCE[0]}")/.."
[[ $# -eq 2 ]] || { echo "usage: studies/run-lane.sh CORE LANE-FILE" >&2; exit 2; }
core=$1 lane=$2
[[ -x ${GOUGE_SERVER:-} ]] || {
    echo "run-lane: GOUGE_SERVER must name the frozen build's gouge-server (studies/README.md); it is '${GOUGE_SERVER:-}'" >&2
    exit 2
}
PY=build/venv/bin/python
mkdir -p studies/under-way
while read -r spec folder _; do
    [[ -z $spec || $spec == \#* ]] && continue
    [[ -f experiments/$spec.json ]] || { echo "run-lane: $lane: no experiments/$spec.json" >&2; continue; }
    if [[ ! -d studies/$folder ]]; then
        for archive in "studies/under-way/$folder.jsonl.gz" "studies/$folder.jsonl.gz"; do
            if [[ -f $archive ]]; then
                "$PY" -m gouge study unpack "$archive" "studies/$folder"
                break
            fi
        done
    fi
    echo "$(date -u +%FT%TZ) start $spec into studies/$folder"
    taskset -c "$core" "$PY" -m gouge sweep "experiments/$spec.json" --out "studies/$folder" --workers 1
    status=$?
    echo "$(date -u +%FT%TZ) end $spec (exit $status)"
    "$PY" -m gouge study pack "studies/$folder" "studies/under-way/$folder.jsonl.gz"
done < "$lane"
