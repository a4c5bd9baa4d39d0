#!/usr/bin/env bash
# Issue 16, items 3 and 4, as one chain that goes on wherever it stopped. Item 3: the study's heap
# (scenarios/study.ron, its preparation protocol), then Gamma 1.10 and Gamma 2.47 on it for 120 T
# (validation/full/), then the full tier's checks and fits of those two runs. Item 4: a Ly = 5 d
# heap (23,500 grains, the same protocol) and a second Ly = 10 d heap (seed 2), each driven 40 T
# at Gamma 1.10, then `grainspread compare` of Ly 5 against Ly 10 with the seed-2 run as the noise
# (DIR/ly5-vs-ly10/). About 15 h for item 3 and 18 h for item 4 here. Every step runs in
# chunks: it gets the time left until the chain's deadline as its --max-wall, writes a checkpoint
# and exits 75 when it runs out; the same command, run again (next session), goes on. A step whose
# result is there and whose checkpoint is gone is skipped.
#
#   scripts/study-scale.sh --max-wall 2h40m [--runs DIR] [--relays DIR] [--chunk-steps N]
#                          [--set KEY=VALUE ...] [--dry-run]
#
# --set is passed to the preparation and to both runs (a smoke test of the chain on a small heap:
# --set 'grains.heap=Count(600)' --set preparation.shake_periods=5 --set duration_periods=3).
#
# DIR (default $HOME/grainspread-runs) gets study/ (the heap, its checkpoint), validation-full/
# (the two runs, their analyses, the tier's report), ly5/ and seed2/ (item 4's heaps and runs)
# and ly5-vs-ly10/ (the comparison). Each of those folders keeps
# the grainspread binary that started its work (`gs`, copied from $GS, default
# target/release/grainspread of this checkout) and runs that copy for every chunk: a checkpoint
# resumes only under the build that wrote it (docs/long-runs.md).
#
# The heaps travel with the repository (--relays DIR, default validation/relays/ of this checkout):
# a preparation that stops leaves its relay there (`grainspread relay pack`: 2.5 MB at 47,000
# grains, <name>.relay), a finished heap its gzipped copy (<name>.heap.json.gz), a finished run
# its analysis, summary and time series (<folder>-<name>.tar.gz; the log stays behind). On a
# machine without them (a new machine) the chain starts from these: the heap unzipped, the relay
# unpacked into a checkpoint, the run's analysis unpacked (docs/long-runs.md, "Relays"). A run
# stopped in a chunk leaves its run relay (<folder>-<name>.run-relay, 2-3 MB at 47,000 grains):
# a new machine goes on from it (the run's MCAP log then begins again there; its analysis and
# time series are whole). Commit DIR after each session.
# --chunk-steps N ends each step's chunk after N steps too (`--max-steps`; for tests).
#
# Exit: 0 all done and every check of item 3 passed; 1 all done, some check failed (the report
# says which);
# 75 stopped at the deadline (run again); 2 bad usage; anything else, the failing step's code.
# Settings of the runs (the fastest at the noise floor at this scale, validation/studies/study_scale/study_scale.md):
# Gamma 1.10 at dt 0.04 / 8 substeps, Gamma 2.47 at dt 0.03 / 6 (the drive limits dt to 0.033),
# both soft CCD 0.1, contact damping 2, the grains logged once a period.
set -u
repo=$(cd "$(dirname "$0")/.." && pwd)
runs=$HOME/grainspread-runs
relays=$repo/validation/relays
chunk_steps=""
wall=""
dry=false
sets=()
while [ $# -gt 0 ]; do
    case "$1" in
        --max-wall) wall=${2:-}; shift 2 || { echo "error: --max-wall needs a duration" >&2; exit 2; } ;;
        --runs) runs=${2:-}; shift 2 || { echo "error: --runs needs a folder" >&2; exit 2; } ;;
        --relays) relays=${2:-}; shift 2 || { echo "error: --relays needs a folder" >&2; exit 2; } ;;
        --chunk-steps) chunk_steps=${2:-}; shift 2 || { echo "error: --chunk-steps needs a number" >&2; exit 2; }
            [[ $chunk_steps =~ ^[1-9][0-9]*$ ]] || { echo "error: --chunk-steps: '$chunk_steps' is not a whole number of 1 or more" >&2; exit 2; } ;;
        --set) [ $# -ge 2 ] || { echo "error: --set needs KEY=VALUE" >&2; exit 2; }; sets+=(--set "$2"); shift 2 ;;
        --dry-run) dry=true; shift ;;
        *) echo "error: unknown argument '$1' (usage: $0 --max-wall 2h40m [--runs DIR] [--relays DIR] [--chunk-steps N] [--set KEY=VALUE ...] [--dry-run])" >&2; exit 2 ;;
    esac
done
. "$repo/scripts/lib/duration.sh"
deadline_from "$wall"
# The time a step may still run, in seconds; 60 s kept for the last checkpoint (72 MB at 47k).
left() { echo $(( deadline - $(date +%s) - 60 )); }

# The binary of a step folder: its own copy, made at its first chunk.
binary_of() {
    local dir=$1 src=${GS:-$repo/target/release/grainspread}
    mkdir -p "$dir" || exit 2
    if [ ! -x "$dir/gs" ]; then
        [ -x "$src" ] || { echo "error: no grainspread binary at $src (cargo build --release, or set GS)" >&2; exit 2; }
        if ! $dry; then
            cp "$src" "$dir/gs" || exit 2
            git -C "$repo" rev-parse --short HEAD > "$dir/gs.commit" 2>/dev/null || rm -f "$dir/gs.commit"
        fi
    fi
    echo "$dir/gs"
}

# Runs one chunk of a step in folder $1 (the rest is the command); returns its exit code.
step() {
    local dir=$1; shift
    local s; s=$(left)
    if [ "$s" -lt 60 ]; then
        echo "$(date -Is) chain: deadline reached before '$*'"
        exit 75
    fi
    local limits=(--max-wall "${s}s")
    [ -n "$chunk_steps" ] && limits+=(--max-steps "$chunk_steps")
    echo "$(date -Is) chain: in $dir: $* ${limits[*]}"
    $dry && return 0
    (cd "$dir" && "$@" "${limits[@]}")
}

# A heap of scenarios/study.ron (its protocol) in file $2 of folder $1, with the --set's after:
# skipped when the heap is there and its checkpoint is not.
# On a machine without the heap nor its checkpoint, it starts from the heap or the relay in
# $relays; it leaves the relay of a stopped preparation, or the finished heap, there.
heap_step() {
    local dir=$1 heap=$2; shift 2
    local ck=${heap%.heap.json}.checkpoint name
    name=$(basename "$heap" .heap.json)
    local carried=$relays/$name.heap.json.gz relay=$relays/$name.relay
    if [ ! -f "$heap" ] && [ ! -f "$ck" ] && [ -f "$carried" ] && ! $dry; then
        mkdir -p "$dir" || exit 2
        gzip -dc "$carried" > "$heap.partial" && mv "$heap.partial" "$heap" || exit 1
        echo "$(date -Is) chain: the heap $heap from $carried"
    fi
    if [ -f "$heap" ] && [ ! -f "$ck" ]; then
        echo "chain: the heap is there: $heap"
        return 0
    fi
    local gs rc
    gs=$(binary_of "$dir") || exit 2
    if [ ! -f "$ck" ] && [ -f "$relay" ]; then
        echo "$(date -Is) chain: the preparation goes on from the relay $relay"
        if ! $dry; then
            "$gs" relay unpack "$relay" "$ck" || exit $?
        fi
    fi
    step "$dir" "$gs" prepare "$repo/scenarios/study.ron" --out "$heap" "$@" "${sets[@]}"
    rc=$?
    $dry && return 0
    mkdir -p "$relays" || exit 2
    if [ "$rc" -eq 0 ]; then
        gzip -9c "$heap" > "$carried.partial" && mv "$carried.partial" "$carried" || exit 1
        rm -f "$relay"
        echo "$(date -Is) chain: the heap is carried in $carried (commit it)"
    elif [ -f "$ck" ]; then
        # Packed by this checkout's build: the folder's own copy may predate `relay`.
        "${GS:-$repo/target/release/grainspread}" relay pack "$ck" "$relay" --force || exit $?
        echo "$(date -Is) chain: the preparation is carried in $relay (commit it)"
    fi
    [ "$rc" -eq 0 ] || exit "$rc"
}

# The full tier's run at Gamma $2 (lambda 1) from heap $3, in folder $1, with the --set's after:
# skipped when its analysis is there and its checkpoint is not. A finished run's analysis, summary
# and time series are carried in $relays (<folder>-<name>.tar.gz; not its log) and put back on a
# machine that has neither them nor the run's checkpoint (`validate --reuse` keeps them). A run
# stopped in a chunk leaves its run relay there (<folder>-<name>.run-relay, `grainspread relay
# pack`), from which a machine without the run's checkpoint goes on (its log begins again there).
run_step() {
    local dir=$1 g=$2 heap=$3; shift 3
    local name=full_lambda_1_gamma_$g gs rc dt sub
    local carried relay
    carried=$relays/$(basename "$dir")-$name.tar.gz
    relay=$relays/$(basename "$dir")-$name.run-relay
    if [ ! -f "$dir/$name.analysis/analysis.json" ] && [ ! -f "$dir/$name.checkpoint" ] \
        && [ -f "$carried" ] && ! $dry; then
        mkdir -p "$dir" || exit 2
        tar -xzf "$carried" -C "$dir" || exit 1
        echo "$(date -Is) chain: $name's analysis from $carried (its log stayed on the machine that ran it)"
    fi
    if [ -f "$dir/$name.analysis/analysis.json" ] && [ ! -f "$dir/$name.checkpoint" ]; then
        echo "chain: $name is done: $dir/$name.analysis/"
        return 0
    fi
    case $g in 1.10) dt=0.04 sub=8 ;; 2.47) dt=0.03 sub=6 ;; esac
    gs=$(binary_of "$dir") || exit 2
    if [ ! -f "$dir/$name.checkpoint" ] && [ -f "$relay" ] && ! $dry; then
        echo "$(date -Is) chain: $name goes on from the run relay $relay"
        "$gs" relay unpack "$relay" "$dir/$name.checkpoint" || exit $?
    fi
    step "$dir" "$gs" run "$repo/validation/full/lambda_1_gamma_$g.ron" --out "$dir" \
        --set "start=HeapFile(\"$heap\")" --set solver.dt=$dt --set solver.substeps=$sub \
        --set solver.soft_ccd=0.1 --set solver.contact_damping=2 \
        --set output.grains_every_frames=8 --set output.scene_every_frames=80 "$@" "${sets[@]}"
    rc=$?
    $dry && return 0
    mkdir -p "$relays" || exit 2
    if [ "$rc" -eq 0 ]; then
        tar -czf "$carried.partial" -C "$dir" "$name.analysis" "$name.summary.json" \
            "$name.timeseries.csv" && mv "$carried.partial" "$carried" || exit 1
        rm -f "$relay"
        echo "$(date -Is) chain: $name's analysis is carried in $carried (commit it)"
    elif [ -f "$dir/$name.checkpoint" ]; then
        # Packed by the folder's binary, which wrote the checkpoint.
        "$gs" relay pack "$dir/$name.checkpoint" "$relay" --force || exit $?
        echo "$(date -Is) chain: $name is carried in $relay (commit it)"
    fi
    [ "$rc" -eq 0 ] || exit "$rc"
}

# Item 3: the study's heap, the two 120-period runs, the full tier's checks of them.
heap=$runs/study/study.heap.json
full=$runs/validation-full
heap_step "$runs/study" "$heap"
run_step "$full" 1.10 "$heap"
run_step "$full" 2.47 "$heap"
gs=$(binary_of "$full") || exit 2
echo "$(date -Is) chain: item 3: the full tier's checks of the two runs"
checks=0
if ! $dry; then
    "$gs" --out "$runs" validate --root "$repo/validation" --tier full --reuse --only lambda_1_gamma_1.10,lambda_1_gamma_2.47
    checks=$?
    [ "$checks" -le 1 ] || exit "$checks"
fi

# Item 4: Ly 5 against Ly 10 at Gamma 1.10 over 40 periods, the noise from a second Ly 10 heap
# (seed 2). The Ly 10 seed-1 reference is the first 40 periods of item 3's Gamma 1.10 run (same
# heap, same settings: the same run); `compare` fits all three over the same periods.
ly5=$runs/ly5/ly5.heap.json
seed2=$runs/seed2/seed2.heap.json
# The Ly 5 preparation steps at 0.009, not 0.01: the settling limit (scenario::dt_limit) of a 5 d
# deep lattice refuses 0.01 (allowed up to 0.0094); the runs from the heap are not settled.
heap_step "$runs/ly5" "$ly5" --set 'grains.heap=Count(23500)' --set settle.dt=0.009 --set box.ly=5
run_step "$runs/ly5" 1.10 "$ly5" --set 'grains.heap=Count(23500)' --set box.ly=5 --set duration_periods=40
heap_step "$runs/seed2" "$seed2" --set seed=2
run_step "$runs/seed2" 1.10 "$seed2" --set seed=2 --set duration_periods=40
gs=$(binary_of "$full") || exit 2
echo "$(date -Is) chain: item 4: Ly 5 against Ly 10, the noise from seed 2"
$dry && exit 0
"$gs" --out "$runs" compare --name ly5-vs-ly10 \
    --reference "$full/full_lambda_1_gamma_1.10.analysis" \
    --candidate "$runs/ly5/full_lambda_1_gamma_1.10.analysis" \
    --noise "$runs/seed2/full_lambda_1_gamma_1.10.analysis" || exit $?
echo "$(date -Is) chain: done; item 3's report $full/validation.md, item 4's $runs/ly5-vs-ly10/comparison.md"
exit "$checks"
