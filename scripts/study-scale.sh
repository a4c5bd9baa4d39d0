#!/usr/bin/env bash
# Issue 16, item 3, as one chain that goes on wherever it stopped: the study's heap
# (scenarios/study.ron, its preparation protocol), then Gamma 1.10 and Gamma 2.47 on it for 120 T
# (validation/full/), then the full tier's checks and fits of those two runs. Every step runs in
# chunks: it gets the time left until the chain's deadline as its --max-wall, writes a checkpoint
# and exits 75 when it runs out; the same command, run again (next session), goes on. A step whose
# result is there and whose checkpoint is gone is skipped.
#
#   scripts/study-scale.sh --max-wall 2h40m [--runs DIR] [--set KEY=VALUE ...] [--dry-run]
#
# --set is passed to the preparation and to both runs (a smoke test of the chain on a small heap:
# --set 'grains.heap=Count(600)' --set preparation.shake_periods=5 --set duration_periods=3).
#
# DIR (default $HOME/grainspread-runs) gets study/ (the heap, its checkpoint) and
# validation-full/ (the two runs, their analyses, the tier's report). Each of those folders keeps
# the grainspread binary that started its work (`gs`, copied from $GS, default
# target/release/grainspread of this checkout) and runs that copy for every chunk: a checkpoint
# resumes only under the build that wrote it (docs/long-runs.md).
#
# Exit: 0 all done and every check passed; 1 done, some check failed (the report says which);
# 75 stopped at the deadline (run again); 2 bad usage; anything else, the failing step's code.
# Settings of the runs (the fastest at the noise floor at this scale, validation/study_scale.md):
# Gamma 1.10 at dt 0.04 / 8 substeps, Gamma 2.47 at dt 0.03 / 6 (the drive limits dt to 0.033),
# both soft CCD 0.1, contact damping 2, the grains logged once a period.
set -u
repo=$(cd "$(dirname "$0")/.." && pwd)
runs=$HOME/grainspread-runs
wall=""
dry=false
sets=()
while [ $# -gt 0 ]; do
    case "$1" in
        --max-wall) wall=${2:-}; shift 2 || { echo "error: --max-wall needs a duration" >&2; exit 2; } ;;
        --runs) runs=${2:-}; shift 2 || { echo "error: --runs needs a folder" >&2; exit 2; } ;;
        --set) [ $# -ge 2 ] || { echo "error: --set needs KEY=VALUE" >&2; exit 2; }; sets+=(--set "$2"); shift 2 ;;
        --dry-run) dry=true; shift ;;
        *) echo "error: unknown argument '$1' (usage: $0 --max-wall 2h40m [--runs DIR] [--set KEY=VALUE ...] [--dry-run])" >&2; exit 2 ;;
    esac
done
# Duration like 2h40m, 45m, 90s, 1h: seconds.
seconds() {
    local d=$1 total=0 n
    [[ $d =~ ^([0-9]+h)?([0-9]+m)?([0-9]+s)?$ && -n $d ]] || return 1
    for n in h m s; do
        if [[ $d =~ ([0-9]+)$n ]]; then
            case $n in h) total=$((total + BASH_REMATCH[1] * 3600)) ;; m) total=$((total + BASH_REMATCH[1] * 60)) ;; s) total=$((total + BASH_REMATCH[1])) ;; esac
        fi
    done
    echo "$total"
}
total=$(seconds "$wall") || { echo "error: --max-wall: '$wall' is not a duration like 2h40m, 45m or 90s" >&2; exit 2; }
deadline=$(( $(date +%s) + total ))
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
    echo "$(date -Is) chain: in $dir: $* --max-wall ${s}s"
    $dry && return 0
    (cd "$dir" && "$@" --max-wall "${s}s")
}

heap_dir=$runs/study
heap=$heap_dir/study.heap.json
if [ -f "$heap" ] && [ ! -f "$heap_dir/study.checkpoint" ]; then
    echo "chain: the heap is there: $heap"
else
    gs=$(binary_of "$heap_dir") || exit 2
    step "$heap_dir" "$gs" prepare "$repo/scenarios/study.ron" --out "$heap" "${sets[@]}"
    rc=$?
    [ "$rc" -eq 0 ] || exit "$rc"
fi

full=$runs/validation-full
for g in 1.10 2.47; do
    name=full_lambda_1_gamma_$g
    if [ -f "$full/$name.analysis/analysis.json" ] && [ ! -f "$full/$name.checkpoint" ]; then
        echo "chain: $name is done: $full/$name.analysis/"
        continue
    fi
    case $g in 1.10) dt=0.04 sub=8 ;; 2.47) dt=0.03 sub=6 ;; esac
    gs=$(binary_of "$full") || exit 2
    step "$full" "$gs" run "$repo/validation/full/lambda_1_gamma_$g.ron" --out "$full" \
        --set "start=HeapFile(\"$heap\")" --set solver.dt=$dt --set solver.substeps=$sub \
        --set solver.soft_ccd=0.1 --set solver.contact_damping=2 \
        --set output.grains_every_frames=8 --set output.scene_every_frames=80 "${sets[@]}"
    rc=$?
    [ "$rc" -eq 0 ] || exit "$rc"
done

gs=$(binary_of "$full") || exit 2
echo "$(date -Is) chain: the full tier's checks of the two runs"
$dry && exit 0
"$gs" --out "$runs" validate --tier full --reuse --only lambda_1_gamma_1.10,lambda_1_gamma_2.47
