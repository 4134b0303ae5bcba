#!/usr/bin/env bash
# Build, test or run the Gouge demo on Debian 12.
#
#   deploy/quickstart.sh demo [extra args]   build, then run the demo (output in build/demo)
#   deploy/quickstart.sh test [extra args]   build, run all tests, then the sanitizer builds' tests
#
# Extra args go to the demo, or to ctest for "test". Safe to re-run.
set -euo pipefail

usage() {
    echo "usage: deploy/quickstart.sh demo|test [extra args]" >&2
    echo "  demo  build and run the demo (output in build/demo)" >&2
    echo "  test  build, run ctest, then the ASan/UBSan (build/asan) and ThreadSanitizer (build/tsan) test builds" >&2
    exit 2
}

[[ $# -ge 1 ]] || usage
mode=$1
shift
case "$mode" in
    demo | test) ;;
    -h | --help | help) usage ;;
    *)
        echo "quickstart: unknown command '$mode'" >&2
        usage
        ;;
esac

cd "$(dirname "${BASH_SOURCE[0]}")/.."
ROOT=$PWD
SYS_PYTHON=/usr/bin/python3
VENV=$ROOT/build/venv
JOBS=2

header() { echo "== $* =="; }

# --- Debian packages --------------------------------------------------------
install_deps() {
    local pkgs=() missing=() pkg status
    mapfile -t pkgs < <(sed -e 's/#.*//' -e 's/[[:space:]]//g' -e '/^$/d' deploy/debian-packages.txt)
    # One dpkg-query call for all packages; unknown packages are simply not listed.
    local -A installed=()
    while IFS=$'\t' read -r pkg status; do
        if [[ $status == "install ok installed" ]]; then installed[$pkg]=1; fi
    done < <(dpkg-query -W -f='${Package}\t${Status}\n' "${pkgs[@]}" 2>/dev/null || true)
    for pkg in "${pkgs[@]}"; do
        [[ -n ${installed[$pkg]:-} ]] || missing+=("$pkg")
    done
    [[ ${#missing[@]} -eq 0 ]] && return 0

    header "installing Debian packages: ${missing[*]}"
    local sudo=()
    if [[ $(id -u) -ne 0 ]]; then
        if command -v sudo >/dev/null; then
            sudo=(sudo)
        else
            echo "quickstart: missing packages (${missing[*]}) and not root/no sudo" >&2
            exit 1
        fi
    fi
    "${sudo[@]}" apt-get update -qq
    "${sudo[@]}" env DEBIAN_FRONTEND=noninteractive apt-get install -y -qq "${missing[@]}"
}

# --- Python venv --------------------------------------------------------------
setup_venv() {
    if [[ ! -x $VENV/bin/python ]]; then
        header "venv"
        mkdir -p build
        "$SYS_PYTHON" -m venv --system-site-packages "$VENV"
    fi
    if [[ -f client_py/pyproject.toml ]]; then
        local stamp=$VENV/.gouge-client-installed
        if [[ ! -f $stamp || client_py/pyproject.toml -nt $stamp ]] \
            || ! "$VENV/bin/python" -c 'import gouge' >/dev/null 2>&1; then
            header "installing client_py"
            # Offline over Debian's packages, every extra the tests use (docs/install.md).
            "$VENV/bin/pip" install -q --no-build-isolation --no-index -e 'client_py[analysis,sweep,dashboard]'
            touch "$stamp"
        fi
    fi
}

# --- CMake --------------------------------------------------------------------
build_release() {
    header "configure"
    cmake -S . -B build -DCMAKE_BUILD_TYPE=Release -DGOUGE_PYTHON="$VENV/bin/python" >/dev/null
    header "build"
    cmake --build build -j"$JOBS"
}

install_deps
setup_venv
build_release
export GOUGE_BUILD_DIR=$ROOT/build

if [[ $mode == demo ]]; then
    header "demo"
    main_py=client_py/gouge/__main__.py
    if [[ -f $main_py ]] && grep -Eq "[\"']demo[\"']|def (cmd_|_)?demo\b" "$main_py"; then
        exec "$VENV/bin/python" -m gouge demo --out build/demo "$@"
    elif [[ -x build/bin/gouge-demo ]]; then
        exec build/bin/gouge-demo --out build/demo "$@"
    else
        echo "quickstart: no demo available (neither gouge/__main__.py demo nor build/bin/gouge-demo)" >&2
        exit 1
    fi
fi

# mode == test
status=0
header "test (Release)"
ctest --test-dir build --output-on-failure -j"$JOBS" "$@" || status=1

header "configure (asan)"
cmake -S . -B build/asan -DCMAKE_BUILD_TYPE=RelWithDebInfo -DGOUGE_SANITIZE=ON \
    -DGOUGE_TESTS_ONLY=ON -DGOUGE_NATIVE=OFF -DGOUGE_PYTHON="$VENV/bin/python" >/dev/null
header "build (asan)"
cmake --build build/asan -j"$JOBS"
header "test (asan)"
GOUGE_SANITIZER_BUILD=1 ASAN_OPTIONS=detect_leaks=1 UBSAN_OPTIONS=print_stacktrace=1 \
    ctest --test-dir build/asan --output-on-failure -j"$JOBS" "$@" || status=1

# ThreadSanitizer: the tests whose code runs on several threads — the
# threaded step (thread-count and pool tests, the threaded contact pass,
# reading the state between threaded steps) and
# every service test (simulation thread, sockets, run-file writer). The rest
# of the core tests step on one thread, where TSan has nothing to watch, and
# the ASan build runs them. Its own build: TSan cannot be combined with ASan.
# The pool is plain std::thread and atomics, so TSan sees every
# synchronisation of the step (no uninstrumented OpenMP runtime). libzmq is
# not instrumented: reports inside it are suppressed, the server's own
# threads' data still checked (tests/service/tsan_suppressions.cpp).
header "configure (tsan)"
cmake -S . -B build/tsan -DCMAKE_BUILD_TYPE=RelWithDebInfo -DGOUGE_TSAN=ON \
    -DGOUGE_NATIVE=OFF -DGOUGE_PYTHON="$VENV/bin/python" >/dev/null
header "build (tsan)"
cmake --build build/tsan -j"$JOBS" --target gouge_core_tests gouge_service_tests
header "test (tsan)"
export GOUGE_SANITIZER_BUILD=1 TSAN_OPTIONS="halt_on_error=1 second_deadlock_stack=1"
ctest --test-dir build/tsan --output-on-failure -j"$JOBS" -L core \
    -R '^(ThreadCount|ThreadPool|BalancedSplit|ContactPass\.Threaded|Layers/StepTail\.)' "$@" || status=1
ctest --test-dir build/tsan --output-on-failure -j"$JOBS" -L service "$@" || status=1
unset GOUGE_SANITIZER_BUILD TSAN_OPTIONS

if [[ $status -ne 0 ]]; then
    header "FAILED"
else
    header "all tests passed"
fi
exit "$status"
