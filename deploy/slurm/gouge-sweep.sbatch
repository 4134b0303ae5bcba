#!/bin/bash
# A Gouge sweep on a Slurm allocation: one Dask scheduler on the first node,
# one single-threaded Dask worker per allocated core (srun), and the sweep
# driver; the case folders in OUT must be on a filesystem every node sees.
#
#   sbatch --nodes=4 --ntasks-per-node=32 deploy/slurm/gouge-sweep.sbatch SPEC.json OUT
#
# Re-submitting the same command after a time-out or a node failure resumes:
# finished cases are skipped, interrupted ones continue from their checkpoint.
#SBATCH --job-name=gouge-sweep
#SBATCH --cpus-per-task=1
#SBATCH --time=12:00:00
set -euo pipefail

SPEC=${1:?usage: sbatch gouge-sweep.sbatch SPEC.json OUT}
OUT=${2:?usage: sbatch gouge-sweep.sbatch SPEC.json OUT}
GOUGE_ROOT=${GOUGE_ROOT:-$SLURM_SUBMIT_DIR}
PYTHON=${GOUGE_PYTHON:-$GOUGE_ROOT/build/venv/bin/python}
export GOUGE_BUILD_DIR=${GOUGE_BUILD_DIR:-$GOUGE_ROOT/build}
mkdir -p "$OUT"
SCHEDULER_FILE=$OUT/scheduler-$SLURM_JOB_ID.json

# The scheduler runs beside this script, on the first node of the allocation.
"$PYTHON" -m distributed.cli.dask_scheduler --scheduler-file "$SCHEDULER_FILE" --no-dashboard &
scheduler=$!
trap 'kill $scheduler $workers 2>/dev/null || true' EXIT
for _ in $(seq 120); do [[ -f $SCHEDULER_FILE ]] && break; sleep 1; done
[[ -f $SCHEDULER_FILE ]] || { echo "gouge-sweep: the scheduler did not start" >&2; exit 1; }

# One worker per task slot; each case is one gouge-server on one core.
srun --ntasks="$SLURM_NTASKS" --cpus-per-task=1 \
    "$PYTHON" -m distributed.cli.dask_worker --scheduler-file "$SCHEDULER_FILE" \
    --nthreads 1 --nworkers 1 --no-dashboard --local-directory "${TMPDIR:-/tmp}" &
workers=$!

"$PYTHON" -m gouge sweep "$SPEC" --out "$OUT" --scheduler-file "$SCHEDULER_FILE" --no-progress
