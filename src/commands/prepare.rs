//! `grainspread prepare`: the scenario's heap by the study's protocol, with its checkpoints (also
//! the `resume` of a stopped preparation).

use super::chunks::{checkpointing, Chunks};
use crate::io::checkpoint_file::Checkpoint;
use crate::pipeline::checkpoint;
use crate::scenario::Scenario;
use std::path::{Path, PathBuf};
use std::process::ExitCode;

/// Where a preparation writing the heap `heap` keeps its checkpoint: beside it.
pub fn prep_checkpoint_path(heap: &Path) -> PathBuf {
    let name = heap
        .file_name()
        .map(|n| n.to_string_lossy().to_string())
        .unwrap_or_default();
    let stem = name
        .strip_suffix(".heap.json")
        .or_else(|| name.strip_suffix(".json"))
        .unwrap_or(&name);
    heap.with_file_name(format!("{stem}.checkpoint"))
}

/// `prepare`: the heap of `s` by its protocol, or (`reseat_from`, a prepared heap of another
/// plate) from that heap's grains put onto the plate of `s` and relaxed there.
pub fn prepare_cmd(
    s: &Scenario,
    out: &Path,
    progress: bool,
    force: bool,
    chunks: &Chunks,
    reseat_from: Option<&Path>,
) -> ExitCode {
    use crate::io::heap_file;
    let path = if out.extension().is_some_and(|e| e == "json") {
        out.to_path_buf()
    } else {
        heap_file::cache_path(s, out)
    };
    prepare_at(s, &path, progress, force, chunks, None, reseat_from)
}

/// `prepare` into the heap file `path`, from the checkpoint `from` (a `resume`) or from the one
/// beside the heap, or from the start (the protocol, or the reseat of the heap `reseat_from`).
pub fn prepare_at(
    s: &Scenario,
    path: &Path,
    progress: bool,
    force: bool,
    chunks: &Chunks,
    from: Option<Checkpoint>,
    reseat_from: Option<&Path>,
) -> ExitCode {
    use crate::pipeline::prepare::{PrepError, PrepOptions};
    use crate::pipeline::start::StartError;
    let started = std::time::Instant::now();
    let ck_path = from
        .as_ref()
        .map_or_else(|| prep_checkpoint_path(path), |c| c.path.clone());
    let (interrupt, stop) = crate::pipeline::checkpoint::stop_signals("run");
    let ckpt = match checkpointing(chunks, ck_path.clone(), path.to_path_buf(), stop, started) {
        Ok(c) => c,
        Err(e) => {
            eprintln!("error: {e}");
            return ExitCode::from(2);
        }
    };
    let from = match from {
        Some(c) => Some(c),
        None if !chunks.restart && ck_path.exists() => {
            match checkpoint::open(&ck_path, "prepare", Some(s), chunks.allow_other_build) {
                Ok((c, _)) => Some(c),
                Err(e) => {
                    eprintln!("error: {e}");
                    return ExitCode::from(2);
                }
            }
        }
        None => None,
    };
    if let Some(c) = &from {
        let h = &c.header;
        eprintln!(
            "resuming the preparation of '{}' from {}: stage `{}`, t = {:.2} ({:.0} s of wall time so far)",
            h.scenario_name,
            c.path.display(),
            h.stage.as_deref().unwrap_or("?"),
            h.t,
            h.wall_s
        );
    } else {
        let mut outputs = vec![path.to_path_buf()];
        outputs.extend(crate::output::prep_log::paths(path));
        if let Err(e) = crate::output::preflight::check_outputs(&outputs, force || chunks.restart) {
            eprintln!("error: {e}");
            return ExitCode::from(2);
        }
    }
    let resume_command = ckpt.resume_command.clone();
    let opts = PrepOptions {
        progress,
        interrupt,
        checkpoints: Some(ckpt),
    };
    let result = match (&from, reseat_from) {
        (None, Some(heap)) => crate::pipeline::start::reseat_to_file(s, path, &opts, heap),
        _ => crate::pipeline::start::prepare_to_file_from(s, path, &opts, from.as_ref()),
    };
    if let Err(e @ StartError::Prep(PrepError::Stopped { .. })) = &result {
        eprintln!(
            "{e}\nresume with: {resume_command}\n   (or: grainspread resume {})",
            ck_path.display()
        );
        return ExitCode::from(e.exit_code());
    }
    match result {
        Ok((heap, _, files)) => {
            let r = &heap.report;
            println!(
                "grainspread prepare '{}': {} grains, protocol: {}",
                s.name,
                heap.grains.len(),
                heap.protocol
            );
            if let Some(stages) = r["stages"].as_array() {
                for st in stages {
                    println!(
                        "  {:<6}: {:8.1} time units, {:7} steps, KE/grain {:.2e}{}, {:.1} s wall",
                        st["name"].as_str().unwrap_or(""),
                        st["time"].as_f64().unwrap_or(0.0),
                        st["steps"].as_u64().unwrap_or(0),
                        st["ke_end"].as_f64().unwrap_or(0.0),
                        if st["converged"].as_bool() == Some(false) {
                            " (NOT converged)"
                        } else {
                            ""
                        },
                        st["wall_s"].as_f64().unwrap_or(0.0)
                    );
                }
            }
            let f = |k: &str| r[k].as_f64().unwrap_or(f64::NAN);
            println!(
                "  heap    : W = {:.1} d, H = {:.2} d, flat top {:.1} d, packing fraction {:.3}, bottom layer covers {:.3} of the plate, slopes {:.1} / {:.1} deg",
                f("width"), f("height"), f("top_width"), f("packing_fraction"), f("bottom_layer_coverage"), f("slope_left_deg"), f("slope_right_deg")
            );
            println!(
                "  walls   : gap {:.1} d, removed at |x| = {:.1} d; wall time {:.1} s, peak memory {:.0} MiB",
                f("wall_gap"), f("walls_removed_at"), f("wall_s"), f("peak_memory_mib")
            );
            for p in files {
                println!("  wrote {}", p.display());
            }
            ExitCode::SUCCESS
        }
        Err(e) => {
            eprintln!("error: {e}");
            ExitCode::from(e.exit_code())
        }
    }
}
