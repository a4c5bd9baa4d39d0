#!/bin/bash
# A grainspread run (or preparation) as a Slurm job that requeues itself until it is done.
#
#   sbatch scripts/slurm/grainspread-chunked.sbatch RUN_DIR run SCENARIO.ron
#   sbatch scripts/slurm/grainspread-chunked.sbatch RUN_DIR prepare SCENARIO.ron
#
# Slurm sends USR1 to this script 300 s before the job's time limit (--signal=B:USR1@300); the
# script passes it on to grainspread, which writes a checkpoint and exits 75 ("resume me"); the
# script then requeues the job, and the requeued job runs the same command line, which goes on
# from the checkpoint in RUN_DIR. Every chunk runs the binary that started the job (copied into
# RUN_DIR on the first chunk): a checkpoint is only promised to resume exactly on its own build.
# See docs/long-runs.md.
#SBATCH --job-name=grainspread
#SBATCH --time=02:00:00
#SBATCH --cpus-per-task=2
#SBATCH --signal=B:USR1@300
#SBATCH --requeue
#SBATCH --open-mode=append
#SBATCH --output=grainspread-%j.log
set -u
dir=${1:?RUN_DIR}
what=${2:?run or prepare}
scenario=${3:?SCENARIO.ron}
mkdir -p "$dir"
if [ ! -x "$dir/grainspread" ]; then
    cp "$(command -v grainspread)" "$dir/grainspread" || exit 2
fi
case "$what" in
    run) out=(--out "$dir") ;;
    prepare) out=(--out "$dir/$(basename "$scenario" .ron).heap.json") ;;
    *) echo "error: the second argument is run or prepare, not '$what'" >&2; exit 2 ;;
esac
echo "$(date -Is) chunk of job ${SLURM_JOB_ID:-?} (restart ${SLURM_RESTART_COUNT:-0}): $what $scenario"
"$dir/grainspread" "$what" "$scenario" "${out[@]}" --quiet &
pid=$!
trap 'kill -USR1 "$pid" 2>/dev/null' USR1 TERM
# A trapped signal ends `wait` early (status > 128): wait again until grainspread is gone, then
# take its own exit status (bash keeps it for one more `wait`; 127 if already taken).
rc=0
while kill -0 "$pid" 2>/dev/null; do
    wait "$pid"
    rc=$?
done
wait "$pid" 2>/dev/null
last=$?
[ "$last" -ne 127 ] && rc=$last
echo "$(date -Is) grainspread exited $rc"
if [ "$rc" -eq 75 ] && [ -n "${SLURM_JOB_ID:-}" ]; then
    scontrol requeue "$SLURM_JOB_ID"
fi
exit "$rc"
