#!/usr/bin/env bash
# Checks deploy/gouge-server.service without running systemd:
#   systemd-analyze verify        (syntax, directives, the executable exists)
#   systemd-analyze security      (exposure score at most 3.0)
# The unit names the installed binary (/usr/local/bin/gouge-server); a copy
# pointing at the freshly built one (argument 1) is what gets checked, so
# verify also proves that ExecStart's binary runs here.
#   tests/deploy/check_service_unit.sh BUILD/bin/gouge-server
set -euo pipefail
binary=$(realpath "$1")
max_exposure=3.0
unit_src="$(dirname "${BASH_SOURCE[0]}")/../../deploy/gouge-server.service"
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
sed "s|/usr/local/bin/gouge-server|$binary|g" "$unit_src" >"$work/gouge-server.service"

# verify prints problems as warnings and still exits 0 for some of them, so
# any output at all counts as a failure.
out=$(cd "$work" && systemd-analyze verify ./gouge-server.service 2>&1) || {
    echo "$out"
    exit 1
}
if [[ -n $out ]]; then
    echo "systemd-analyze verify complained:"
    echo "$out"
    exit 1
fi

report=$(cd "$work" && systemd-analyze security --offline=true ./gouge-server.service 2>&1)
exposure=$(sed -n 's/.*Overall exposure level for gouge-server.service: \([0-9.]*\).*/\1/p' <<<"$report")
if [[ -z $exposure ]]; then
    echo "no exposure score in:"
    echo "$report"
    exit 1
fi
echo "exposure $exposure (at most $max_exposure)"
awk -v e="$exposure" -v m="$max_exposure" 'BEGIN { exit !(e <= m) }' || {
    echo "$report"
    exit 1
}
# What the unit must say, whatever the score.
for directive in DynamicUser=yes StateDirectory= ProtectSystem=strict NoNewPrivileges=yes MemoryMax=; do
    grep -q "^$directive" "$unit_src" || {
        echo "deploy/gouge-server.service lacks $directive"
        exit 1
    }
done
