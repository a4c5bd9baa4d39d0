//! `grainspread sweep SWEEP.ron --slurm`: the sweep as a Slurm job array (one task per point not
//! yet finished) and a collection job that runs `sweep collect` once every task has ended well.
//!
//! Each task runs `grainspread run <point>.ron --out <dir>` with the logic of
//! `scripts/slurm/grainspread-chunked.sbatch` (docs/long-runs.md): Slurm sends USR1 300 s before
//! the time limit (`--signal=B:USR1@300`), the script passes it on, grainspread writes its
//! checkpoint and exits 75, and the script requeues its own task (`scontrol requeue`, the job
//! has `--requeue`); the requeued task runs the same command line, which goes on from the
//! checkpoint. Every task runs the binary copied into `<dir>/slurm/grainspread` when the scripts
//! were written (a checkpoint is only promised to resume exactly on its own build), with
//! `RAYON_NUM_THREADS` = the task's CPUs (default 1: the same trajectories as `sweep --jobs N`
//! on a workstation, each point on one thread).
//!
//! Points with `start: Prepared` share their prepared heap (`<dir>/heaps/`): the task holding
//! the heap's lock (`flock`) prepares it, in chunks like a run; the others requeue themselves
//! until it is there.
//!
//! Files, in `<dir>/slurm/`: `sweep.sbatch` (the array), `tasks.txt` (task k: line k + 1, the
//! point's scenario and its shared heap or `-`, tab-separated), `collect.sbatch`, `submit.sh`
//! (submits both, the collection with `--dependency=afterok:<array job id>`), `logs/`.

use super::plan::Plan;
use crate::io::atomic_file::AtomicFile;
use std::path::{Path, PathBuf};

/// What each array task asks Slurm for.
#[derive(Debug, Clone)]
pub struct SlurmOptions {
    /// `--partition` (None: the cluster's default).
    pub partition: Option<String>,
    /// `--time` per task (chunk), as Slurm writes it (`HH:MM:SS`).
    pub time: String,
    /// `--mem` per task, e.g. `4G`.
    pub mem: String,
    /// `--cpus-per-task` (RAYON_NUM_THREADS of each run).
    pub cpus_per_task: u32,
    /// `--max-wall` as given (e.g. `2h`): each chunk also stops itself after this wall time
    /// (checkpoint, exit 75, requeued), besides Slurm's USR1 before `--time`.
    pub max_wall: Option<String>,
    /// `--max-steps`: each chunk also stops itself after this many steps.
    pub max_steps: Option<u64>,
}

/// The default time per task when no measured cost can be read: 2 hours (runs longer than a
/// task's time go on in further chunks).
pub const DEFAULT_TIME: &str = "02:00:00";

/// `--time` as Slurm's `[D-]HH:MM:SS`: Slurm's own forms (`MM`, `HH:MM:SS`, `D-HH:MM:SS`) are
/// kept, a duration such as `2h30m` or `90m` is converted. It must exceed the 300 s warning.
pub fn parse_time(text: &str) -> Result<String, String> {
    let t = text.trim();
    let secs = if t
        .chars()
        .all(|c| c.is_ascii_digit() || c == ':' || c == '-')
        && !t.is_empty()
    {
        let (days, rest) = match t.split_once('-') {
            Some((d, r)) => (d.parse::<u64>().map_err(|_| bad_time(text))?, r),
            None => (0, t),
        };
        let parts: Vec<u64> = rest
            .split(':')
            .map(|p| p.parse::<u64>().map_err(|_| bad_time(text)))
            .collect::<Result<_, _>>()?;
        let hms = match (t.contains('-'), parts.as_slice()) {
            (false, [m]) => m * 60,
            (false, [m, s]) => m * 60 + s,
            (true, [h]) => h * 3600,
            (true, [h, m]) => h * 3600 + m * 60,
            (_, [h, m, s]) => h * 3600 + m * 60 + s,
            _ => return Err(bad_time(text)),
        };
        days * 86_400 + hms
    } else {
        crate::pipeline::checkpoint::parse_duration(t)
            .map_err(|_| bad_time(text))?
            .as_secs_f64()
            .ceil() as u64
    };
    if secs <= 300 {
        return Err(format!(
            "--time {text}: value is {secs} s; allowed: more than 300 s (the checkpoint signal \
             comes 300 s before the limit)"
        ));
    }
    Ok(hms(secs))
}

fn bad_time(text: &str) -> String {
    format!("--time {text}: not a time (write e.g. 02:00:00, 1-00:00:00, 90 (minutes) or 2h30m)")
}

fn hms(secs: u64) -> String {
    format!(
        "{:02}:{:02}:{:02}",
        secs / 3600,
        (secs % 3600) / 60,
        secs % 60
    )
}

/// A time per task from the measured cost in `scale_json` (`validation/speed/scale.json`, written by
/// `bench-scale`): CPU seconds per grain and period of its largest heap, times the point's
/// grains and periods, over `cpus` CPUs, 1.5 times plus 10 minutes for settling and files,
/// rounded up to 15 minutes, between 30 minutes and 12 hours (longer runs go on in further
/// chunks). The largest over the points. None when the file cannot be read.
pub fn time_from_cost(plan: &Plan, scale_json: &Path, cpus: u32) -> Option<(String, f64)> {
    let j: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(scale_json).ok()?).ok()?;
    let row = j["rows"]
        .as_array()?
        .iter()
        .filter(|r| r["grains"].as_f64().is_some_and(|g| g > 0.0))
        .max_by(|a, b| {
            a["grains"]
                .as_f64()
                .unwrap_or(0.0)
                .total_cmp(&b["grains"].as_f64().unwrap_or(0.0))
        })?;
    let per = row["cpu_s"].as_f64()? / row["periods"].as_f64()? / row["grains"].as_f64()?;
    if !(per.is_finite() && per > 0.0) {
        return None;
    }
    let est = plan
        .points
        .iter()
        .map(|p| {
            let n = crate::io::heap_file::scenario_grain_count(&p.scenario) as f64;
            per * n * p.scenario.duration_periods / cpus.max(1) as f64
        })
        .fold(0.0f64, f64::max);
    let secs = (est * 1.5 + 600.0).clamp(1800.0, 12.0 * 3600.0);
    let q = ((secs / 900.0).ceil() * 900.0) as u64;
    Some((hms(q), est))
}

/// The written scripts.
#[derive(Debug, Clone)]
pub struct Scripts {
    pub array: PathBuf,
    pub collect: PathBuf,
    pub submit: PathBuf,
    /// Array tasks (points not finished when written).
    pub tasks: usize,
    pub files: Vec<PathBuf>,
}

fn quote(p: &Path) -> String {
    format!("'{}'", p.display().to_string().replace('\'', "'\\''"))
}

/// Writes the scripts for the points of `plan` named in `todo` into `<dir>/slurm/`, with the
/// task list `<dir>/slurm/tasks.txt` and a copy of this binary (`<dir>/slurm/grainspread`).
pub fn write(
    plan: &Plan,
    todo: &[usize],
    dir: &Path,
    o: &SlurmOptions,
) -> std::io::Result<Scripts> {
    let dir = std::path::absolute(dir)?;
    let sl = dir.join("slurm");
    std::fs::create_dir_all(sl.join("logs"))?;
    let mut files = Vec::new();
    let bin = sl.join("grainspread");
    let exe = std::env::current_exe()?;
    let tmp = sl.join(".grainspread.partial");
    std::fs::copy(&exe, &tmp)?;
    std::fs::rename(&tmp, &bin)?;
    files.push(bin.clone());
    // One line per task: the point's scenario and, for `start: Prepared`, the heap it shares.
    let tasks: String = todo
        .iter()
        .map(|&k| {
            let s = &plan.points[k].scenario;
            let heap = if s.start == crate::scenario::Start::Prepared {
                crate::io::heap_file::cache_path(s, &dir)
                    .display()
                    .to_string()
            } else {
                "-".to_string()
            };
            format!(
                "{}\t{heap}\n",
                dir.join("points")
                    .join(format!("{}.ron", plan.points[k].name))
                    .display()
            )
        })
        .collect();
    files.push(AtomicFile::write_all(
        &sl.join("tasks.txt"),
        tasks.as_bytes(),
    )?);
    let n = todo.len();
    let name = &plan.file.name;
    let partition = o
        .partition
        .as_ref()
        .map_or(String::new(), |p| format!("#SBATCH --partition={p}\n"));
    let array = format!(
        r#"#!/bin/bash
# grainspread sweep `{name}` ({sweep}): one array task per point, {n} tasks.
# Written by `grainspread sweep --slurm`; submit with {submit} (the collection job waits for
# every task: --dependency=afterok). Each task runs the binary copied beside this script; on
# USR1 (300 s before --time) grainspread writes a checkpoint and exits 75, and the task requeues
# itself and goes on from the checkpoint. See docs/sweeps.md and docs/long-runs.md.
#SBATCH --job-name=gs-{name}
#SBATCH --array=0-{last}
#SBATCH --time={time}
#SBATCH --mem={mem}
#SBATCH --cpus-per-task={cpus}
{partition}#SBATCH --signal=B:USR1@300
#SBATCH --requeue
#SBATCH --open-mode=append
#SBATCH --output={logs}/%A_%a.log
set -u
dir={dir}
bin="$dir/slurm/grainspread"
task=${{SLURM_ARRAY_TASK_ID:?this script runs as a Slurm array task}}
line=$(sed -n "$((task + 1))p" "$dir/slurm/tasks.txt")
scenario=${{line%%$'\t'*}}
heap=${{line#*$'\t'}}
if [ -z "$scenario" ]; then
    echo "error: no point for task $task in $dir/slurm/tasks.txt" >&2
    exit 2
fi
name=$(basename "$scenario" .ron)
if [ -f "$dir/$name.summary.json" ] && [ ! -f "$dir/$name.checkpoint" ] && ! grep -q '"error": "' "$dir/$name.summary.json"; then
    echo "$(date -Is) point $name is finished already"
    exit 0
fi
export RAYON_NUM_THREADS=${{SLURM_CPUS_PER_TASK:-1}}
requeue() {{
    if [ -n "${{SLURM_ARRAY_JOB_ID:-}}" ]; then
        scontrol requeue "${{SLURM_ARRAY_JOB_ID}}_${{SLURM_ARRAY_TASK_ID}}"
    fi
}}
# One chunk of `grainspread "$@"`: USR1 / TERM are passed on (checkpoint, exit 75); rc = its status.
chunk() {{
    echo "$(date -Is) chunk of task ${{SLURM_ARRAY_JOB_ID:-?}}_$task (restart ${{SLURM_RESTART_COUNT:-0}}): $1 $scenario"
    "$bin" "$@" &
    pid=$!
    trap 'kill -USR1 "$pid" 2>/dev/null' USR1 TERM
    # A trapped signal ends `wait` early (status > 128): wait again until grainspread is gone,
    # then take its own exit status (bash keeps it for one more `wait`; 127 if already taken).
    rc=0
    while kill -0 "$pid" 2>/dev/null; do
        wait "$pid"
        rc=$?
    done
    wait "$pid" 2>/dev/null
    last=$?
    [ "$last" -ne 127 ] && rc=$last
    trap - USR1 TERM
    echo "$(date -Is) grainspread $1 exited $rc"
}}
# `start: Prepared`: the points of one heap prepare it once. The task holding the heap's lock
# prepares it (in chunks, like a run); a task finding it locked requeues itself to try later.
if [ -n "$heap" ] && [ "$heap" != "-" ] && [ ! -f "$heap" ]; then
    mkdir -p "$(dirname "$heap")"
    exec 9>"$heap.lock"
    if ! flock -n 9; then
        echo "$(date -Is) the heap $heap is being prepared by another task: requeued to wait"
        sleep 60
        requeue
        exit 75
    fi
    if [ ! -f "$heap" ]; then
        chunk prepare "$scenario" --out "$dir" --quiet{limits}
        if [ "$rc" -ne 0 ]; then
            [ "$rc" -eq 75 ] && requeue
            exit "$rc"
        fi
    fi
    flock -u 9
fi
chunk run "$scenario" --out "$dir" --quiet{limits}
[ "$rc" -eq 75 ] && requeue
exit "$rc"
"#,
        sweep = plan.file.path.display(),
        submit = sl.join("submit.sh").display(),
        last = n.saturating_sub(1),
        time = o.time,
        mem = o.mem,
        cpus = o.cpus_per_task,
        limits = o.max_wall.as_ref().map_or(String::new(), |m| format!(
            " --max-wall {}",
            quote(Path::new(m))
        )) + &o
            .max_steps
            .map_or(String::new(), |n| format!(" --max-steps {n}")),
        logs = sl.join("logs").display(),
        dir = quote(&dir),
    );
    let collect = format!(
        r#"#!/bin/bash
# grainspread sweep `{name}`: the collection (`grainspread sweep collect`), submitted by
# submit.sh with --dependency=afterok:<array job id>: it runs once every point has finished.
#SBATCH --job-name=gs-{name}-collect
#SBATCH --time=01:00:00
#SBATCH --mem={mem}
#SBATCH --cpus-per-task=1
{partition}#SBATCH --output={logs}/collect-%j.log
set -u
dir={dir}
export RAYON_NUM_THREADS=1
"$dir/slurm/grainspread" sweep collect "$dir"
"#,
        mem = o.mem,
        logs = sl.join("logs").display(),
        dir = quote(&dir),
    );
    let submit = format!(
        r#"#!/bin/bash
# Submits the sweep `{name}`: the array of {n} points, then the collection, which waits for the
# whole array (afterok: it runs only if every task ends with exit code 0).
set -eu
dir={dir}
array=$(sbatch --parsable "$dir/slurm/sweep.sbatch")
array=${{array%%;*}}
collect=$(sbatch --parsable --dependency=afterok:$array "$dir/slurm/collect.sbatch")
collect=${{collect%%;*}}
echo "array job $array ({n} tasks), collection job $collect (after the array)"
"#,
        dir = quote(&dir),
    );
    let put = |f: &str, text: &str| -> std::io::Result<PathBuf> {
        let p = AtomicFile::write_all(&sl.join(f), text.as_bytes())?;
        #[cfg(unix)]
        {
            use std::os::unix::fs::PermissionsExt;
            std::fs::set_permissions(&p, std::fs::Permissions::from_mode(0o755))?;
        }
        Ok(p)
    };
    let a = put("sweep.sbatch", &array)?;
    let c = put("collect.sbatch", &collect)?;
    let s = put("submit.sh", &submit)?;
    files.extend([a.clone(), c.clone(), s.clone()]);
    Ok(Scripts {
        array: a,
        collect: c,
        submit: s,
        tasks: n,
        files,
    })
}

/// `sbatch` on PATH, if there is one.
pub fn find_sbatch() -> Option<PathBuf> {
    let path = std::env::var_os("PATH")?;
    std::env::split_paths(&path)
        .map(|d| d.join("sbatch"))
        .find(|p| p.is_file())
}

/// Submits the array, then the collection after it; returns (array job id, collection job id).
/// Err(2, ..) when sbatch is not on PATH, Err(1, ..) when a submission fails.
pub fn submit(s: &Scripts) -> Result<(String, String), (u8, String)> {
    let sbatch = find_sbatch().ok_or((
        2u8,
        format!(
            "sbatch is not on PATH: the scripts are written ({}); submit them on the cluster with {}",
            s.array.display(),
            s.submit.display()
        ),
    ))?;
    let run = |args: &[&str], script: &Path| -> Result<String, (u8, String)> {
        let o = std::process::Command::new(&sbatch)
            .arg("--parsable")
            .args(args)
            .arg(script)
            .output()
            .map_err(|e| (1u8, format!("{}: {e}", sbatch.display())))?;
        if !o.status.success() {
            return Err((
                1,
                format!(
                    "sbatch {} failed ({}): {}",
                    script.display(),
                    o.status,
                    String::from_utf8_lossy(&o.stderr).trim()
                ),
            ));
        }
        let id = String::from_utf8_lossy(&o.stdout).trim().to_string();
        Ok(id.split(';').next().unwrap_or("").to_string())
    };
    let array = run(&[], &s.array)?;
    let dep = format!("--dependency=afterok:{array}");
    let collect = run(&[&dep], &s.collect)?;
    Ok((array, collect))
}
