#!/usr/bin/env bash
# The full tier's runs at the study's scale (validation/full/*.ron: 47,000 grains, 120 periods),
# one after another on every core, in chunks that cross sessions, then the tier's report of every
# finished run. Each run takes its file's step (the time-step rule where the file sets
# `dt_rule: true`, dt 0.01 / 4 where it sets that by hand) and starts from its plate's heap:
# lambda 1 from the study's heap (validation/relays/study.heap.json.gz, the study's preparation);
# the other plates from the study's heap reseated onto their plate (`grainspread prepare
# --reseat-from`, 20-40 min at 47,000 grains), made once into DIR/heaps/lambda_<L>.heap.json and
# kept gzipped in validation/full/heaps/ (commit it), from which a clone takes it; a reseat
# stopped at the deadline is carried there as its relay (lambda_<L>.relay; commit it).
#
#   scripts/full-tier.sh --max-wall 2h40m [--only NAME,NAME] [--runs DIR] [--keep DIR]
#                        [--study-heap FILE] [--set KEY=VALUE ...] [--chunk-steps N] [--dry-run]
#
# --only: the files' names (lambda_1_gamma_1.10, ...) in the order to run them; default every
# file: the rule's Gammas on lambda 1 first (the cheapest), the other plates at Gamma 1.10, then
# lambda 1's other Gammas.
# --keep DIR (default validation/full of this checkout) gets runs/ (the kept analyses, the
# report) and relays/ (the run relays); --study-heap FILE is lambda 1's heap instead of the
# carried study heap; --set goes to every run after the script's own; --chunk-steps N ends every
# chunk after N steps as well (`--max-steps`). The last four are for tests on small heaps.
#
# DIR (default $HOME/grainspread-runs/full) holds the binary that started the runs (DIR/gs, copied
# from $GS, default target/release/grainspread of this checkout: a checkpoint resumes only under
# the build that wrote it), the heaps, and DIR/validation-full/ with each run's log, checkpoint,
# analysis and summary. The grains are logged once a period and the log is flushed at every
# sample, so that a relay carries no unflushed grains frame (1.8 MB at 47,000 grains). Every run
# stops at the deadline with a checkpoint (exit 75): it is then
# carried in the repository as its run relay (validation/full/relays/<name>.run-relay; commit
# it), from which a machine without the checkpoint goes on (its MCAP log begins again there; the
# analysis and time series are whole); the same command goes on. A finished run's analysis
# (analysis.json, series.csv, summary.json, the spreading and height/width plots: under 1 MB) is
# kept in validation/full/runs/<name>/ and its relay removed; a machine without the run takes the
# kept analysis instead of running it again. Once every run named is done: `grainspread validate
# --tier full --reuse --only <the finished runs>` on them, its report (validation.md, .json) and
# its figures across runs copied to validation/full/runs/.
# Exit: 0 every run named is done (the report written; its checks are findings); 75 stopped at
# the deadline (run again); 2 bad usage; else the failing step's code.
set -u
repo=$(cd "$(dirname "$0")/.." && pwd)
runs=$HOME/grainspread-runs/full
wall="" dry=false only="" keep_root="" study_heap="" chunk_steps="" sets=()
while [ $# -gt 0 ]; do
    case "$1" in
        --keep) keep_root=${2:-}; shift 2 || { echo "error: --keep needs a folder" >&2; exit 2; } ;;
        --study-heap) study_heap=${2:-}; shift 2 || { echo "error: --study-heap needs a heap file" >&2; exit 2; }
            [ -f "$study_heap" ] || { echo "error: --study-heap: no file '$study_heap'" >&2; exit 2; } ;;
        --set) [ $# -ge 2 ] || { echo "error: --set needs KEY=VALUE" >&2; exit 2; }; sets+=(--set "$2"); shift 2 ;;
        --chunk-steps) chunk_steps=${2:-}; shift 2 || { echo "error: --chunk-steps needs a number" >&2; exit 2; }
            [[ $chunk_steps =~ ^[1-9][0-9]*$ ]] || { echo "error: --chunk-steps: '$chunk_steps' is not a whole number of 1 or more" >&2; exit 2; } ;;
        --max-wall) wall=${2:-}; shift 2 || { echo "error: --max-wall needs a duration" >&2; exit 2; } ;;
        --runs) runs=${2:-}; shift 2 || { echo "error: --runs needs a folder" >&2; exit 2; } ;;
        --only) only=${2:-}; shift 2 || { echo "error: --only needs names, e.g. lambda_1_gamma_1.10" >&2; exit 2; } ;;
        --dry-run) dry=true; shift ;;
        *) echo "error: unknown argument '$1' (usage: $0 --max-wall 2h40m [--only NAME,NAME] [--runs DIR] [--keep DIR] [--study-heap FILE] [--set KEY=VALUE ...] [--chunk-steps N] [--dry-run])" >&2; exit 2 ;;
    esac
done
. "$repo/scripts/lib/duration.sh"
deadline_from "$wall"
tier=$repo/validation/full
if [ -z "$only" ]; then
    only="lambda_1_gamma_1.10,lambda_1_gamma_2.47,lambda_0p5_gamma_1.10,lambda_0p25_gamma_1.10,lambda_0_gamma_1.10,lambda_1_gamma_1.58,lambda_1_gamma_0.39,lambda_1_gamma_0.49,lambda_1_gamma_0.62,lambda_1_gamma_0.80,lambda_1_gamma_4.39,lambda_1_gamma_6.32"
fi
IFS=, read -r -a names <<< "$only"
for n in "${names[@]}"; do
    [ -f "$tier/$n.ron" ] || { echo "error: --only: '$n' is not a file of the full tier (validation/full/$n.ron; there: $(cd "$tier" && ls *.ron | sed 's/\.ron$//' | tr '\n' ' '))" >&2; exit 2; }
done
keep_root=${keep_root:-$tier}
out=$runs/validation-full kept=$keep_root/runs relays=$keep_root/relays heaps_kept=$keep_root/heaps
mkdir -p "$out" || exit 2
if [ ! -x "$runs/gs" ] && ! $dry; then
    src=${GS:-$repo/target/release/grainspread}
    [ -x "$src" ] || { echo "error: no grainspread binary at $src (cargo build --release, or set GS)" >&2; exit 2; }
    cp "$src" "$runs/gs" && git -C "$repo" rev-parse --short HEAD > "$runs/gs.commit" || exit 1
fi
[ -n "$study_heap" ] && study_heap=$(cd "$(dirname "$study_heap")" && pwd)/$(basename "$study_heap")
study_heap=${study_heap:-$runs/study.heap.json}
if [ ! -f "$study_heap" ] && ! $dry; then
    gzip -dc "$repo/validation/relays/study.heap.json.gz" > "$study_heap.partial" && mv "$study_heap.partial" "$study_heap" || exit 1
fi
# The plate's lambda of scenario file $1 (`plate: Bumpy(lambda: L)`, 0 for `plate: Smooth`).
lambda_of() {
    if grep -q '^ *plate: Smooth' "$1"; then echo 0; return; fi
    sed -n 's/^ *plate: Bumpy(lambda: \([0-9.]*\)).*/\1/p' "$1"
}
# The plate's heap of scenario file $1.
heap_of() {
    local lambda
    lambda=$(lambda_of "$1")
    case $lambda in
        1|1.0) echo "$study_heap" ;;
        *) echo "$runs/heaps/lambda_${lambda}.heap.json" ;;
    esac
}
# Sets `left` to the seconds until the deadline less 60 for the last checkpoint; exit 75, naming
# what $1 would have started, when under 300 are left.
time_for() {
    left=$(( deadline - $(date +%s) - 60 ))
    [ "$left" -ge 300 ] || { echo "$(date -Is) full-tier: deadline reached before $1"; return 75; }
}
# The checkpoint $2 rebuilt from its relay $1 (a machine without the checkpoint); says "$3 $1".
from_relay() {
    "$runs/gs" relay unpack "$1" "$2" > /dev/null || return 1
    echo "$(date -Is) full-tier: $3 $1"
}
# The checkpoint $1 carried as its relay $2 in the repository; says "$3; carried in $2".
to_relay() {
    mkdir -p "$(dirname "$2")" && "$runs/gs" relay pack "$1" "$2" --force > /dev/null || return 1
    echo "$(date -Is) full-tier: $3; carried in $2 (commit it)"
}
# Makes the heap $2 of scenario file $1 (not lambda 1's) if it is not there: from its kept copy
# (validation/full/heaps/), else the study's heap reseated onto the plate, then kept gzipped.
# Exit 75 when the deadline stops the reseat: its checkpoint is then carried as a relay
# (validation/full/heaps/lambda_<L>.relay; commit it), from which the same command goes on here
# or on a machine without the checkpoint; the relay is removed once the heap is made.
make_heap() {
    local file=$1 heap=$2 kept_heap ck kept_relay rc
    kept_heap=$heaps_kept/$(basename "$heap").gz
    ck=${heap%.heap.json}.checkpoint
    kept_relay=$heaps_kept/$(basename "${heap%.heap.json}").relay
    [ -f "$heap" ] && return 0
    mkdir -p "$(dirname "$heap")" || return 1
    if [ -f "$kept_heap" ]; then
        gzip -dc "$kept_heap" > "$heap.partial" && mv "$heap.partial" "$heap" || return 1
        echo "full-tier: $(basename "$heap") from $kept_heap"
        return 0
    fi
    time_for "reseating $(basename "$heap")" || return
    if [ ! -f "$ck" ] && [ -f "$kept_relay" ]; then
        from_relay "$kept_relay" "$ck" "the reseat of $(basename "$heap") goes on from its relay" || return 1
    fi
    echo "$(date -Is) full-tier: reseating the study's heap onto the plate of $(basename "$file") ($left s left)"
    RAYON_NUM_THREADS=$(nproc) "$runs/gs" prepare "$file" --reseat-from "$study_heap" --out "$heap" \
        --quiet "${sets[@]}" ${chunk_steps:+--max-steps "$chunk_steps"} --max-wall "${left}s" >> "$heap.log" 2>&1
    rc=$?
    if [ "$rc" -eq 75 ] && [ -f "$ck" ]; then
        to_relay "$ck" "$kept_relay" "the reseat of $(basename "$heap") stopped at the deadline" || return 1
        return 75
    fi
    [ "$rc" -eq 0 ] || { echo "$(date -Is) full-tier: the reseat stopped (exit $rc; $heap.log)"; return "$rc"; }
    mkdir -p "$heaps_kept" && gzip -9c "$heap" > "$kept_heap.partial" && mv "$kept_heap.partial" "$kept_heap" || return 1
    rm -f "$kept_relay"
    echo "$(date -Is) full-tier: $(basename "$heap") made; kept in $kept_heap (commit it)"
}
# Runs made before this script whose step is the one their file takes now, carried as
# validation/relays/validation-full-full_<name>.tar.gz (analysis, summary, time series): Gamma
# 2.47, made by scripts/study-scale.sh at dt 0.03 / 6, soft CCD 0.1, zeta 2, the rule's step there
# (validation/speed/dt_rule/rule.md). Gamma 1.10's carried run is at dt 0.04 / 8, not the rule's
# dt 0.04 / 6, and is run again.
carried_ok=" lambda_1_gamma_2.47 "
# Keeps the finished run $1's analysis in the repository (validation/full/runs/<name>/).
keep_run() {
    local n=$1 name=full_$1 f
    mkdir -p "$kept/$n" && cp "$out/$name.analysis/"{analysis.json,series.csv} "$kept/$n/" \
        && cp "$out/$name.summary.json" "$kept/$n/summary.json" || return 1
    for f in spreading_loglog height_width; do
        cp "$out/$name.analysis/$f".{svg,png} "$kept/$n/" 2> /dev/null
    done
    echo "$(date -Is) full-tier: $n's analysis kept in $kept/$n (commit it)"
}
# One run, skipped when done (here or kept in the repository); exit 75 at the deadline.
one() {
    local n=$1 file=$tier/$1.ron name heap ck relay left rc carried
    name=full_$n
    heap=$(heap_of "$file")
    ck=$out/$name.checkpoint relay=$relays/$name.run-relay
    carried=$repo/validation/relays/validation-full-$name.tar.gz
    if [[ $carried_ok == *" $n "* ]] && [ -f "$carried" ] && [ ! -f "$kept/$n/analysis.json" ] \
        && [ ! -f "$out/$name.analysis/analysis.json" ] && [ ! -f "$ck" ] && ! $dry; then
        tar -xzf "$carried" -C "$out" "$name.analysis" "$name.summary.json" || return 1
        echo "full-tier: $n from $carried (made at the step its file takes now)"
        keep_run "$n" || return 1
    fi
    if [ -f "$kept/$n/analysis.json" ] && [ ! -f "$out/$name.analysis/analysis.json" ] && [ ! -f "$ck" ] && ! $dry; then
        mkdir -p "$out/$name.analysis" && cp "$kept/$n/"{analysis.json,series.csv} "$out/$name.analysis/" \
            && cp "$kept/$n/summary.json" "$out/$name.summary.json" || return 1
        echo "full-tier: $n's analysis from $kept/$n"
    fi
    if [ -f "$out/$name.analysis/analysis.json" ] && [ ! -f "$ck" ]; then
        echo "full-tier: $n is done"
        return 0
    fi
    if [ "$heap" != "$study_heap" ] && ! $dry; then
        make_heap "$file" "$heap" || return $?
    fi
    time_for "$n" || return
    echo "$(date -Is) full-tier: $n in $out ($left s left)"
    $dry && return 0
    if [ ! -f "$ck" ] && [ -f "$relay" ]; then
        from_relay "$relay" "$ck" "$n goes on from the run relay" || return 1
    fi
    (cd "$out" && RAYON_NUM_THREADS=$(nproc) ../gs run "$file" --out . --set "start=HeapFile(\"$heap\")" \
        --set output.grains_every_frames=8 --set output.scene_every_frames=80 \
        --set output.flush_every_samples=1 "${sets[@]}" \
        ${chunk_steps:+--max-steps "$chunk_steps"} --max-wall "${left}s" >> "$name.log" 2>&1)
    rc=$?
    if [ "$rc" -eq 0 ]; then
        keep_run "$n" || return 1
        rm -f "$relay"
    elif [ -f "$ck" ]; then
        to_relay "$ck" "$relay" "$n stopped" || return 1
    fi
    return "$rc"
}
done_names=()
for n in "${names[@]}"; do
    one "$n"
    rc=$?
    [ "$rc" -eq 0 ] || exit "$rc"
    done_names+=("$n")
done
$dry && exit 0
if [ "${#done_names[@]}" -gt 0 ]; then
    list=$(IFS=,; echo "${done_names[*]}")
    "$runs/gs" --out "$runs" validate --root "$repo/validation" --tier full --reuse --only "$list" > "$runs/validate.log" 2>&1
    rc=$?
    [ "$rc" -le 1 ] || { echo "full-tier: validate exited $rc ($runs/validate.log)" >&2; exit "$rc"; }
    # The figures across runs (m and n against Gamma, the collapse, mu(I) and phi(I)), where
    # there are enough runs for them.
    for f in "$out"/*.svg "$out"/*.png; do
        [ -f "$f" ] && cp "$f" "$kept/"
    done
    # The report with its links as they resolve in the kept folder: a run's kept plots
    # (<run>/spreading_loglog.svg, height_width.svg) for DIR's full_<run>.analysis/ ones; a figure
    # not kept is left out, and the gallery (DIR's) is named where it is written instead.
    image='^!\[[^]]*\]\(([^)]*)\)$'
    sed -e 's#](full_\([^)/]*\)\.analysis/\([a-z_]*\.svg\))#](\1/\2)#' \
        -e 's#^Every figure, with what to look at: \[gallery.md\](gallery.md)\.$#Kept here per run: its spreading and height and width plots (`<run>/`); its other figures and the gallery are written beside the runs, in `validation-full/` of the runs'"'"' folder (`scripts/full-tier.sh --runs DIR`).#' \
        "$out/validation.md" | while IFS= read -r line; do
            if [[ $line =~ $image ]] && [ ! -f "$kept/${BASH_REMATCH[1]}" ]; then
                continue
            fi
            printf '%s\n' "$line"
        done > "$kept/validation.md" && cp "$out/validation.json" "$kept/" || exit 1
    echo "full-tier: the report of ${#done_names[@]} runs: $kept/validation.md ($(grep -m1 'checks pass' "$kept/validation.md"))"
fi
exit 0
