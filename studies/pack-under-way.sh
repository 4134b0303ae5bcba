#!/usr/bin/env bash
# Packs every study folder named in a lane file (studies/queue/*.txt) or on
# the command line into studies/under-way/, every PERIOD seconds (default 900),
# and commits those archives alone, so a machine lost mid-study loses at most
# one period's cases:
#
#     studies/pack-under-way.sh [--period S] [FOLDER ...] &
set -uo pipefail
cd "$(dirname "${BASH_SOURCE[0]}")/.."
period=900
if [[ ${1:-} == --period ]]; then period=$2; shift 2; fi
PY=build/venv/bin/python
mkdir -p studies/under-way
while true; do
    sleep "$period"
    folders=("$@")
    while read -r spec folder _; do
        [[ -z $spec || $spec == \#* ]] || folders+=("$folder")
    done < <(cat studies/queue/*.txt)
    for folder in $(printf '%s\n' "${folders[@]}" | sort -u); do
        [[ -f studies/$folder/sweep.json ]] || continue
        "$PY" -m gouge study pack "studies/$folder" "studies/under-way/$folder.jsonl.gz" >/dev/null
    done
    git add studies/under-way/*.jsonl.gz 2>/dev/null
    if ! git diff --cached --quiet -- studies/under-way; then
        git commit -q --only -m "Studies under way: archives packed as they stand" -- studies/under-way || true
    fi
done
