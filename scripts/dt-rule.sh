#!/usr/bin/env bash
# The time step against its error over 40 periods (issue 39, item 2): on the Ly 5 heap
# (validation/relays/ly5.heap.json.gz, 23,500 grains), at Gamma G, the default step (dt 0.01,
# 4 substeps) from two starts (seed 1 as the heap is; seed 2 with velocity_noise 1e-4) and the
# larger step (the candidate) from the seed-1 start, 40 periods each, one thread each, the two
# default runs side by side; then `grainspread compare` of the candidate against the seed-1 run
# with every noise run as the noise (the seed-2 run and each further one kept by --noise-seed;
# criterion (ii) takes the widest), in DIR/g<G>-compare/, and each run's overlap counts beside.
#
#   scripts/dt-rule.sh --gamma G --max-wall 2h40m [--candidate DT/SUB] [--runs DIR] [--dry-run]
#
# G is one of the full tier's Gamma on lambda 1 (validation/full/lambda_1_gamma_G.ron: 0.39 to
# 6.32); at any but 1.10 and 2.47 the candidate must be named (`grainspread check` of that
# scenario prints the drive's limit on dt; a candidate above it exits 2 when it starts).
#
# Candidates: by default Gamma 1.10 dt 0.04 / 8 substeps, Gamma 2.47 dt 0.03 / 6 (the drive's
# limit there is 0.033), both soft CCD 0.1, contact damping 2: the settings of the 120-period
# runs. At Gamma 1.10 that run exists (validation/relays/ly5-full_lambda_1_gamma_1.10.tar.gz, the
# same heap and settings) and is unpacked instead of run again. `--candidate 0.04/6` runs another
# dt / substeps (soft CCD 0.1, damping 2), in DIR/g<G>-dt<DT>x<SUB>, compared in
# DIR/g<G>-dt<DT>x<SUB>-compare; it runs on every core once the default runs are done.
#
# The comparison is kept beside them with the candidate's summary (candidate.summary.json: its
# overlap counts and cost) and analysis (candidate.analysis/), and `grainspread dt-rule` then
# judges every kept candidate by the three criteria and writes the rule
# (validation/speed/dt_rule/rule.md, scenarios/rules/dt_rule.ron). A candidate whose analysis is
# kept is judged again without running it: the same command compares it anew.
#
# The default runs' analyses (analysis.json, series.csv, summary) are kept in the repository,
# validation/speed/dt_rule/g<G>/, once they finish; on a machine without them in DIR they are
# taken from there, so that a new candidate costs only its own run. A run stopped at the
# deadline leaves its run relay there (<folder>-<name>.run-relay, `grainspread relay pack`), from which
# a machine without its checkpoint goes on; it is removed when the run finishes.
#
# DIR (default $HOME/grainspread-runs/dtrule) holds the heap, the binary that started the runs
# (DIR/gs, copied from $GS, default target/release/grainspread of this checkout; a checkpoint
# resumes only under the build that wrote it; it must know solver.dt_rule, which every run sets
# off) and one folder per run. Every run stops at the
# deadline with a checkpoint (exit 75); the same command goes on. Gamma 1.10's default runs keep
# the folders and names they started with (DIR/s1, DIR/s2: ly5_dt001_s1, ly5_dt001_s2).
# `--noise-seed N` (N >= 3) instead runs a further noise run, judges it as a candidate against
# the others and every kept candidate again against all of them (below, at "--noise-seed N").
# Exit: 0 done; 75 stopped at the deadline (run again); 2 bad usage; else the failing step's code.
set -u
repo=$(cd "$(dirname "$0")/.." && pwd)
runs=$HOME/grainspread-runs/dtrule
gamma="" wall="" dry=false cand_set= noise_seed=
while [ $# -gt 0 ]; do
    case "$1" in
        --gamma) gamma=${2:-}; shift 2 || { echo "error: --gamma needs a Gamma of the full tier, e.g. 1.10" >&2; exit 2; } ;;
        --max-wall) wall=${2:-}; shift 2 || { echo "error: --max-wall needs a duration" >&2; exit 2; } ;;
        --runs) runs=${2:-}; shift 2 || { echo "error: --runs needs a folder" >&2; exit 2; } ;;
        --candidate) cand_set=${2:-}; shift 2 || { echo "error: --candidate needs DT/SUB, e.g. 0.04/6" >&2; exit 2; } ;;
        --noise-seed) noise_seed=${2:-}; shift 2 || { echo "error: --noise-seed needs a seed, e.g. 3" >&2; exit 2; } ;;
        --dry-run) dry=true; shift ;;
        *) echo "error: unknown argument '$1' (usage: $0 --gamma G --max-wall 2h40m [--candidate DT/SUB | --noise-seed N] [--runs DIR] [--dry-run])" >&2; exit 2 ;;
    esac
done
cdt="" csub=""
case $gamma in
    1.10) cdt=0.04 csub=8 ;;
    2.47) cdt=0.03 csub=6 ;;
    *)
        if [ -z "$gamma" ] || [ ! -f "$repo/validation/full/lambda_1_gamma_$gamma.ron" ]; then
            echo "error: --gamma: '$gamma' is not a Gamma of the full tier (validation/full/lambda_1_gamma_<G>.ron: $(cd "$repo/validation/full" && ls lambda_1_gamma_*.ron | sed 's/lambda_1_gamma_//; s/\.ron//' | tr '\n' ' '))" >&2
            exit 2
        fi
        [ -n "$cand_set" ] || { echo "error: --gamma $gamma: name the candidate (--candidate DT/SUB; \`grainspread check validation/full/lambda_1_gamma_$gamma.ron\` prints the drive's limit on dt)" >&2; exit 2; }
        ;;
esac
if [ -n "$noise_seed" ]; then
    [[ $noise_seed =~ ^[1-9][0-9]*$ && $noise_seed -ge 3 ]] \
        || { echo "error: --noise-seed: '$noise_seed' is not a seed of 3 or more (1 is the reference, 2 the noise)" >&2; exit 2; }
    [ -z "$cand_set" ] || { echo "error: --noise-seed and --candidate are separate calls" >&2; exit 2; }
fi
odt=$cdt osub=$csub
if [ -n "$cand_set" ]; then
    [[ $cand_set =~ ^(0\.[0-9]+)/([1-9][0-9]?)$ ]] \
        || { echo "error: --candidate: '$cand_set' is not DT/SUB like 0.04/6" >&2; exit 2; }
    if [ "${BASH_REMATCH[1]}" != "$cdt" ] || [ "${BASH_REMATCH[2]}" != "$csub" ]; then
        cdt=${BASH_REMATCH[1]} csub=${BASH_REMATCH[2]}
    fi
fi
. "$repo/scripts/lib/duration.sh"
deadline_from "$wall"
scenario=$repo/validation/full/lambda_1_gamma_$gamma.ron
heap=$runs/ly5.heap.json
mkdir -p "$runs" || exit 2
if [ ! -x "$runs/gs" ] && ! $dry; then
    src=${GS:-$repo/target/release/grainspread}
    [ -x "$src" ] || { echo "error: no grainspread binary at $src (cargo build --release, or set GS)" >&2; exit 2; }
    cp "$src" "$runs/gs" && git -C "$repo" rev-parse --short HEAD > "$runs/gs.commit"
fi
if [ ! -f "$heap" ] && ! $dry; then
    gzip -dc "$repo/validation/relays/ly5.heap.json.gz" > "$heap.partial" && mv "$heap.partial" "$heap" || exit 1
fi
# Every run sets its step by hand (the default runs dt 0.01 / 4 even where the full tier's file
# takes the time-step rule): solver.dt_rule is off in all of them.
common=(--set "start=HeapFile(\"$heap\")" --set 'grains.heap=Count(23500)' --set box.ly=5
        --set duration_periods=40 --set output.grains_every_frames=8 --set output.scene_every_frames=80
        --set output.flush_every_samples=1 --set solver.dt_rule=false)
if [ "$gamma" = 1.10 ]; then
    d1=s1 n1=ly5_dt001_s1 d2=s2 n2=ly5_dt001_s2
else
    d1=g$gamma-s1 n1=ly5_g${gamma}_dt001_s1 d2=g$gamma-s2 n2=ly5_g${gamma}_dt001_s2
fi
# Runs `gs run` of one of the runs in folder $1 with name $2 (more --set's after), one thread;
# skipped when its analysis is there and its checkpoint is not.
one() {
    local dir=$1 name=$2; shift 2
    if [ -f "$runs/$dir/$name.analysis/analysis.json" ] && [ ! -f "$runs/$dir/$name.checkpoint" ]; then
        echo "dt-rule: $name is done"
        return 0
    fi
    local left=$(( deadline - $(date +%s) - 30 ))
    if [ "$left" -lt 60 ]; then
        echo "$(date -Is) dt-rule: deadline reached before $name"
        return 75
    fi
    echo "$(date -Is) dt-rule: $name in $runs/$dir"
    $dry && return 0
    local ck=$runs/$dir/$name.checkpoint relay=$kept/$dir-$name.run-relay rc
    if [ ! -f "$ck" ] && [ -f "$relay" ]; then
        mkdir -p "$runs/$dir" && "$runs/gs" relay unpack "$relay" "$ck" > /dev/null || return 1
        echo "$(date -Is) dt-rule: $name goes on from the run relay $relay"
    fi
    (cd "$runs" && RAYON_NUM_THREADS=${threads:-1} ./gs run "$scenario" --out "$dir" "${common[@]}" \
        --set "name=\"$name\"" "$@" --quiet --max-wall "${left}s" > "$dir.log" 2>&1)
    rc=$?
    if [ "$rc" -eq 0 ]; then
        rm -f "$relay"
    elif [ -f "$ck" ]; then
        # Stopped in a chunk: carried in the repository, so that another machine goes on.
        mkdir -p "$kept" && "$runs/gs" relay pack "$ck" "$relay" --force > /dev/null || return 1
        echo "$(date -Is) dt-rule: $name stopped; carried in $relay (commit it)"
    fi
    return "$rc"
}
kept=$repo/validation/speed/dt_rule/g$gamma
# A default run's analysis kept in the repository stands in for running it here.
for dn in "$d1/$n1" "$d2/$n2"; do
    d=${dn%/*} n=${dn#*/}
    if [ -f "$kept/$n.analysis/analysis.json" ] && [ ! -f "$runs/$d/$n.analysis/analysis.json" ] && ! $dry; then
        mkdir -p "$runs/$d/$n.analysis" && cp "$kept/$n.analysis/"* "$runs/$d/$n.analysis/" \
            && cp "$kept/$n.summary.json" "$runs/$d/" || exit 1
        echo "dt-rule: $n from $kept"
    fi
done
one "$d1" "$n1" & p1=$!
one "$d2" "$n2" --set seed=2 --set velocity_noise=0.0001 & p2=$!
wait $p1; r1=$?
wait $p2; r2=$?
# Keep each finished default run's analysis in the repository (never over one already there).
for dn in "$d1/$n1" "$d2/$n2"; do
    d=${dn%/*} n=${dn#*/}
    if [ -f "$runs/$d/$n.analysis/analysis.json" ] && [ ! -f "$runs/$d/$n.checkpoint" ] \
        && [ ! -e "$kept/$n.analysis" ] && ! $dry; then
        mkdir -p "$kept/$n.analysis" && cp "$runs/$d/$n.analysis/"{analysis.json,series.csv} "$kept/$n.analysis/" \
            && cp "$runs/$d/$n.summary.json" "$kept/" || exit 1
        echo "dt-rule: kept $n's analysis in $kept"
    fi
done
cname=full_lambda_1_gamma_$gamma
# The comparison reads only the analyses: this checkout's build where there is one.
cmp_gs=$repo/target/release/grainspread
[ -x "$cmp_gs" ] || cmp_gs=$runs/gs
# The folder in DIR of the candidate DT/SUB ($1 $2): Gamma 1.10's dt 0.04 / 8 keeps the folder it
# started with (g1.10-candidate), every other g<G>-dt<DT>x<SUB>.
cand_dir() {
    if [ "$1" = "$odt" ] && [ "$2" = "$osub" ]; then echo "g$gamma-candidate"; else echo "g$gamma-dt$1x$2"; fi
}
# A candidate's analysis and summary kept in the repository ($kept/compare-dt<DT>x<SUB>/) stand in
# for its run folder $1 where that has none, so that judging again costs no run.
restore_cand() {
    local dir=$1 keep=$2
    if [ -f "$keep/candidate.analysis/analysis.json" ] && [ ! -f "$runs/$dir/$cname.analysis/analysis.json" ] && ! $dry; then
        mkdir -p "$runs/$dir/$cname.analysis" && cp "$keep/candidate.analysis/"* "$runs/$dir/$cname.analysis/" \
            && cp "$keep/candidate.summary.json" "$runs/$dir/$cname.summary.json" || return 1
        echo "dt-rule: $dir's analysis from $keep"
    fi
}
# The noise runs' analyses now: the seed-2 run, then every kept further one ($kept/noise-s<N>/),
# less the one named $1 (a noise run judged as a candidate against the others).
noise_runs() {
    noise=(--noise "$runs/$d2/$n2.analysis")
    local a
    for a in "$kept"/noise-s*/*.analysis; do
        [ -f "$a/analysis.json" ] && [ "${a##*/}" != "${1:-}.analysis" ] && noise+=(--noise "$a")
    done
}
# Compares the candidate in DIR/$1 with the reference, against every noise run, in DIR/$2, and
# keeps it in $3 (the comparison, the overlap counts of criterion (i), the candidate's summary
# and analysis), replacing an earlier comparison of that candidate.
judge_candidate() {
    local cand=$1 cmp=$2 keep=$3 s
    noise_runs
    "$cmp_gs" --out "$runs" compare --name "$cmp" \
        --reference "$runs/$d1/$n1.analysis" --candidate "$runs/$cand/$cname.analysis" \
        "${noise[@]}" || return $?
    # The overlap (criterion (i)): touching pair-steps deeper than 0.01 d, of all touching ones.
    : > "$runs/$cmp/overlap.txt"
    for s in "$runs/$d1/$n1.summary.json" "$runs/$d2/$n2.summary.json" "$runs/$cand/$cname.summary.json"; do
        python3 -c '
import json, sys
s = json.load(open(sys.argv[1]))
c = s["max_overlap"]["counts"]
deep, touching = c["above"][2], c["touching"]
name, wall, us = s["name"], s["run_wall_s"], s["us_per_grain_step"]
print(f"dt-rule: {name}: {deep} of {touching} touching pair-steps deeper than 0.01 d "
      f"({deep / max(touching, 1):.2e}); {wall:.0f} s, {us:.2f} us per grain-step")
' "$s" | tee -a "$runs/$cmp/overlap.txt"
    done
    rm -rf "$keep" && mkdir -p "$keep/candidate.analysis" && cp "$runs/$cmp/"* "$keep/" \
        && cp "$runs/$cand/$cname.summary.json" "$keep/candidate.summary.json" \
        && cp "$runs/$cand/$cname.analysis/"{analysis.json,series.csv} "$keep/candidate.analysis/" || return 1
    echo "dt-rule: $cand judged against $(( ${#noise[@]} / 2 )) noise runs: $(grep -c 'OUTSIDE' "$keep/comparison.md") verdicts outside the noise ($keep/comparison.md)"
}
# The evidence judged again: validation/speed/dt_rule/rule.md and scenarios/rules/dt_rule.ron
# (the next build embeds the rule).
write_rule() {
    if [ "$cmp_gs" = "$repo/target/release/grainspread" ]; then
        (cd "$repo" && "$cmp_gs" dt-rule > /dev/null) || return $?
        echo "dt-rule: the rule written: validation/speed/dt_rule/rule.md, scenarios/rules/dt_rule.ron (commit them; rebuild to embed it)"
    fi
}
# --noise-seed N: a further noise run, dt 0.01 / 4 from seed N with velocity noise 1e-4, on every
# core, kept in $kept/noise-sN/. There it is compared as a candidate against the reference with
# the other noise runs as the noise (what criterion (ii) makes of a run that differs by chance
# alone: $kept/noise-sN/<name>-as-candidate/), and then every kept candidate is judged again
# against all the noise runs, this one with them (criterion (ii) takes the widest).
if [ -n "$noise_seed" ]; then
    for r in $r1 $r2; do [ "$r" -eq 0 ] || exit "$r"; done
    if [ "$gamma" = 1.10 ]; then
        d3=s$noise_seed n3=ly5_dt001_s$noise_seed
    else
        d3=g$gamma-s$noise_seed n3=ly5_g${gamma}_dt001_s$noise_seed
    fi
    nk=$kept/noise-s$noise_seed
    if [ -f "$nk/$n3.analysis/analysis.json" ] && [ ! -f "$runs/$d3/$n3.analysis/analysis.json" ] && ! $dry; then
        mkdir -p "$runs/$d3/$n3.analysis" && cp "$nk/$n3.analysis/"* "$runs/$d3/$n3.analysis/" \
            && cp "$nk/$n3.summary.json" "$runs/$d3/" || exit 1
        echo "dt-rule: $n3 from $nk"
    fi
    threads=$(nproc) one "$d3" "$n3" --set seed="$noise_seed" --set velocity_noise=0.0001 || exit $?
    $dry && exit 0
    if [ ! -e "$nk/$n3.analysis" ]; then
        mkdir -p "$nk/$n3.analysis" && cp "$runs/$d3/$n3.analysis/"{analysis.json,series.csv} "$nk/$n3.analysis/" \
            && cp "$runs/$d3/$n3.summary.json" "$nk/" || exit 1
    fi
    noise_runs "$n3"
    as=$n3-as-candidate
    "$cmp_gs" --out "$runs" compare --name "g$gamma-$as" --reference "$runs/$d1/$n1.analysis" \
        --candidate "$runs/$d3/$n3.analysis" "${noise[@]}" > /dev/null || exit $?
    rm -rf "${nk:?}/$as" && mkdir -p "$nk/$as" && cp "$runs/g$gamma-$as/"{comparison.md,comparison.json,periods.csv} "$nk/$as/" || exit 1
    echo "dt-rule: $n3 as a candidate: $(grep -c 'OUTSIDE' "$nk/$as/comparison.md") verdicts outside the other noise runs' ($nk/$as/comparison.md)"
    for keep in "$kept"/compare-dt*x*; do
        [ -d "$keep" ] || continue
        s=${keep##*/compare-dt}
        c=$(cand_dir "${s%x*}" "${s#*x}")
        restore_cand "$c" "$keep" || exit 1
        [ -f "$runs/$c/$cname.analysis/analysis.json" ] || { echo "dt-rule: $keep: no analysis of $c here or kept; not judged again" >&2; continue; }
        judge_candidate "$c" "$c-compare" "$keep" > /dev/null || exit $?
        echo "dt-rule: $c judged again: $(grep -c 'OUTSIDE' "$keep/comparison.md") verdicts outside the noise ($keep/comparison.md)"
    done
    write_rule || exit $?
    echo "dt-rule: done: $nk and $kept/compare-dt*x* (commit them)"
    exit 0
fi
cand=$(cand_dir "$cdt" "$csub") cmp=$(cand_dir "$cdt" "$csub")-compare
[ "$cand" = "g$gamma-candidate" ] && cmp=g$gamma-compare
keep=$kept/compare-dt${cdt}x$csub
restore_cand "$cand" "$keep" || exit 1
if [ "$gamma" = 1.10 ] && [ "$cand" = g1.10-candidate ]; then
    if [ ! -f "$runs/$cand/$cname.analysis/analysis.json" ] && ! $dry; then
        mkdir -p "$runs/$cand" && tar -xzf "$repo/validation/relays/ly5-full_lambda_1_gamma_1.10.tar.gz" -C "$runs/$cand" || exit 1
    fi
elif [ "$r1" -eq 0 ] && [ "$r2" -eq 0 ]; then
    threads=$(nproc) one "$cand" "$cname" --set solver.dt=$cdt --set solver.substeps=$csub \
        --set solver.soft_ccd=0.1 --set solver.contact_damping=2
    rc=$?
    [ "$rc" -eq 0 ] || exit "$rc"
fi
for r in $r1 $r2; do [ "$r" -eq 0 ] || exit "$r"; done
$dry && exit 0
judge_candidate "$cand" "$cmp" "$keep" || exit $?
echo "dt-rule: done: $runs/$cmp/comparison.md (kept in $keep)"
write_rule || exit $?
