//! `grainspread validate`: runs a tier's scenarios (`validation/<tier>/*.ron`), analyses them and
//! holds the results against the study's findings (`validation/reference/study.ron`): one table
//! (finding, study, grainspread, tolerance, pass/fail), a Markdown report and JSON. A check that
//! cannot be evaluated fails.

use super::across::across_checks;
use super::checks::{checks_table, run_checks, write_report, Check, Tally, Validation};
use super::reference::load_reference;
use crate::analysis::analyzer::Report;
use crate::analysis::spreading::{exponent_band, fold_seeds, Spreading};
use crate::io::atomic_file::AtomicFile;
use crate::io::series_csv::RunSeries;
use crate::output::across_figures::{collapse_figures, m_n_figures, COLLAPSE_PERIODS};
use crate::output::gallery::{gallery, svg_stems, Section};
use crate::pipeline::run::{run, RunOptions};
use crate::scenario::{self, Scenario};
use std::collections::BTreeMap;
use std::fmt::Write as _;
use std::path::{Path, PathBuf};
use std::sync::Mutex;

/// The runs of a tier that settle the same generated heap (same grains, box, plate, contacts,
/// solver and settling: the runs at other Gamma) settle it once: the first writes it to
/// `<out>/heaps/settled-<key>.heap.json` and every run starts from that file (`start:
/// HeapFile`, so each log names the heap it started from). Other starts are left as they are.
fn shared_start(
    s: &Scenario,
    out: &Path,
    heaps: &mut BTreeMap<String, PathBuf>,
    log: &mut impl FnMut(&str),
) -> Result<(Scenario, Vec<PathBuf>), String> {
    if s.start != scenario::Start::Generated {
        return Ok((s.clone(), vec![]));
    }
    let key = crate::io::heap_file::settled_heap_key(s);
    let mut files = Vec::new();
    let path = match heaps.get(&key) {
        Some(p) => p.clone(),
        None => {
            let p = out.join("heaps").join(format!("settled-{key}.heap.json"));
            log(&format!(
                "validate: settling the heap once for the runs that share it -> {}",
                p.display()
            ));
            let heap = crate::pipeline::start::settled_heap(s)?;
            std::fs::create_dir_all(out.join("heaps"))
                .map_err(|e| format!("{}: {e}", p.display()))?;
            files.push(
                AtomicFile::write_all(&p, heap.to_json().as_bytes())
                    .map_err(|e| format!("{}: {e}", p.display()))?,
            );
            heaps.insert(key, p.clone());
            p
        }
    };
    let mut s = s.clone();
    s.start = scenario::Start::HeapFile(path.display().to_string());
    Ok((s, files))
}

/// How one scenario of a tier is had: its existing log analysed again (`--reuse`), a run from
/// this start (with the files its start wrote), or a failure before it could run.
enum Task {
    Reuse(PathBuf),
    /// A finished run's live analysis whose log is not here (carried from another machine:
    /// `scripts/study-scale.sh`) or begins late (a run relay's): kept as it is.
    KeepLive(PathBuf),
    Run(Box<Scenario>, Vec<PathBuf>),
    Failed(String),
}

/// Whether the log at `mcap` was written with `output.grains_every_frames` > 1 and its run's
/// live analysis (`live/analysis.json`) is there: analysing the log again would lose frames.
fn sparse_log_with_live_analysis(mcap: &Path, live: &Path) -> bool {
    live.join("analysis.json").is_file()
        && crate::io::mcap_reader::logged_scenario(mcap)
            .is_ok_and(|s| s.output.grains_every_frames > 1)
}

/// Whether the run `name` in `out` was carried by a run relay (its summary's `relays`): its log
/// there begins where the relay was packed, its live analysis covers the whole run.
fn relayed_run(out: &Path, name: &str) -> bool {
    std::fs::read_to_string(out.join(format!("{name}.summary.json")))
        .ok()
        .and_then(|t| serde_json::from_str::<serde_json::Value>(&t).ok())
        .is_some_and(|v| v["relays"].as_array().is_some_and(|a| !a.is_empty()))
}

/// The report with its exponent band: an analysis written before the band was kept
/// (`Report::exponent_band` missing) gets it from its own T/8 series, W(t0) moved by one profile
/// cell (2 r_max = `diameter_max`), as the analyser computes it.
fn with_band(mut r: Report, w: &RunSeries, diameter_max: f64) -> Report {
    if r.exponent_band.is_none() && !w.width.is_empty() {
        r.exponent_band = Some(exponent_band(
            &w.t_over_period,
            &w.width,
            &r.spreading,
            diameter_max,
        ));
    }
    r
}

/// Whether `out` holds the live analysis (`<name>.analysis/analysis.json`) and the summary of a
/// finished run of `name` (neither stopped to be resumed nor failed).
fn finished_live_analysis(out: &Path, name: &str) -> bool {
    let summary = out.join(format!("{name}.summary.json"));
    out.join(format!("{name}.analysis/analysis.json")).is_file()
        && std::fs::read_to_string(summary)
            .ok()
            .and_then(|t| serde_json::from_str::<serde_json::Value>(&t).ok())
            .is_some_and(|v| v["stopped"].is_null() && v["error"].is_null())
}

/// Runs the tier `tier` from `root` (the `validation/` folder) into `out`, `jobs` runs at a
/// time (each then on one thread; see `jobs.rs`).
pub fn validate(
    root: &Path,
    tier: &str,
    out: &Path,
    progress: bool,
    reuse: bool,
    jobs: usize,
    only: &[String],
    mut log: impl FnMut(&str) + Send,
) -> Result<Validation, String> {
    if tier == "peer" {
        return crate::validation::peer::validate(root, out, progress, reuse, only, log);
    }
    let t0 = std::time::Instant::now();
    let reference = load_reference(&root.join("reference/study.ron"))?;
    let tol = reference
        .tiers
        .get(tier)
        .ok_or(format!(
            "no tier `{tier}` in the reference (known: {:?})",
            reference.tiers.keys()
        ))?
        .clone();
    let dir = root.join(tier);
    let mut files: Vec<PathBuf> = std::fs::read_dir(&dir)
        .map_err(|e| format!("{}: {e}", dir.display()))?
        .filter_map(|e| e.ok().map(|e| e.path()))
        .filter(|p| p.extension().is_some_and(|x| x == "ron"))
        .collect();
    files.sort();
    if files.is_empty() {
        return Err(format!("{}: no scenarios (*.ron)", dir.display()));
    }
    let mut scenarios: Vec<(Scenario, String)> = files
        .iter()
        .map(|p| scenario::load_file(p).map_err(|e| e.to_string()))
        .collect::<Result<_, _>>()?;
    // `--only`: the scenarios whose name contains one of the given parts.
    if !only.is_empty() {
        scenarios.retain(|(s, _)| only.iter().any(|o| s.name.contains(o.as_str())));
        if scenarios.is_empty() {
            return Err(format!(
                "{}: no scenario's name contains any of --only {}",
                dir.display(),
                only.join(",")
            ));
        }
    }
    let mut checks = Vec::new();
    let mut written = Vec::new();
    let mut reused: Vec<String> = Vec::new();
    let mut heaps: BTreeMap<String, PathBuf> = BTreeMap::new();
    // What each scenario needs, decided in order (the shared heap is settled here, once; with
    // jobs > 1 on one thread too, so that the runs start from the one-thread heap).
    let mut decide = || {
        let mut tasks = Vec::new();
        for (s, _) in &scenarios {
            let mcap = out.join(format!("{}.mcap", s.name));
            let checkpoint = out.join(format!("{}.checkpoint", s.name));
            tasks.push(if reuse && checkpoint.exists() {
                // A run stopped in a chunk: its log ends where the chunk did.
                Task::Failed(format!(
                    "not finished: {} is there; go on with `grainspread resume {}`",
                    checkpoint.display(),
                    checkpoint.display()
                ))
            } else if reuse && mcap.exists() && !relayed_run(out, &s.name) {
                reused.push(s.name.clone());
                Task::Reuse(mcap)
            } else if reuse && finished_live_analysis(out, &s.name) {
                reused.push(s.name.clone());
                Task::KeepLive(out.join(format!("{}.analysis", s.name)))
            } else {
                match shared_start(s, out, &mut heaps, &mut log) {
                    Ok((s, files)) => Task::Run(Box::new(s), files),
                    Err(e) => Task::Failed(e),
                }
            });
        }
        tasks
    };
    let tasks: Vec<Task> = if jobs > 1 {
        crate::pipeline::jobs::on_one_thread(decide)
    } else {
        decide()
    };
    let n = scenarios.len();
    let log = Mutex::new(log);
    let say = |m: &str| {
        if let Ok(mut log) = log.lock() {
            (*log)(m)
        }
    };
    // Side by side, each run's progress bar would overwrite the others': one line per run instead.
    let progress = progress && jobs <= 1;
    let results = crate::pipeline::jobs::run_each(n, jobs, |k| {
        let (s, text) = (&scenarios[k].0, &scenarios[k].1);
        let t_run = std::time::Instant::now();
        let result = match &tasks[k] {
            Task::Reuse(mcap) => {
                let live = out.join(format!("{}.analysis", s.name));
                if sparse_log_with_live_analysis(mcap, &live) {
                    // The log holds every k-th frame's grains only (`output.grains_every_frames`):
                    // the run's own analysis of every frame is kept.
                    say(&format!(
                        "validate {tier}: run {}/{n}: {}: keeping the live analysis in {} (the log holds the grains of every k-th frame only)",
                        k + 1,
                        s.name,
                        live.display()
                    ));
                    Ok(vec![])
                } else {
                    say(&format!(
                        "validate {tier}: run {}/{n}: {}: analysing the existing {}",
                        k + 1,
                        s.name,
                        mcap.display()
                    ));
                    crate::pipeline::analyze::analyze_log(mcap, &live, |_| {})
                        .map(|(_, files)| files)
                        .map_err(|e| e.to_string())
                }
            }
            Task::KeepLive(live) => {
                say(&format!(
                    "validate {tier}: run {}/{n}: {}: keeping the live analysis in {} (the run's log is not here, or begins where a relay carried the run)",
                    k + 1,
                    s.name,
                    live.display()
                ));
                Ok(vec![])
            }
            Task::Failed(e) => Err(e.clone()),
            Task::Run(started, files) => {
                say(&format!("validate {tier}: run {}/{n}: {}", k + 1, s.name));
                let opts = RunOptions {
                    progress,
                    ..RunOptions::in_dir(out)
                };
                run(started, text, &opts)
                    .map(|summary| {
                        files
                            .iter()
                            .cloned()
                            .chain(summary.files.iter().map(PathBuf::from))
                            .collect()
                    })
                    .map_err(|e| e.to_string())
            }
        };
        if jobs > 1 {
            say(&format!(
                "validate {tier}: run {}/{n}: {} ended after {:.0} s",
                k + 1,
                s.name,
                t_run.elapsed().as_secs_f64()
            ));
        }
        result
    });
    // Each run's report and series, or the row that says why it has none.
    let read: Vec<Result<(Report, RunSeries), Check>> = scenarios
        .iter()
        .zip(results)
        .map(|((s, _), result)| match result {
            Ok(files) => {
                written.extend(files);
                let json = out.join(format!("{}.analysis/analysis.json", s.name));
                let series = out.join(format!("{}.analysis/series.csv", s.name));
                let report: Result<Report, String> = std::fs::read_to_string(&json)
                    .map_err(|e| e.to_string())
                    .and_then(|t| serde_json::from_str(&t).map_err(|e| e.to_string()));
                let w = RunSeries::read(&series);
                report
                    .and_then(|r| w.map(|w| (with_band(r, &w, s.grains.diameter_max), w)))
                    .map_err(|e| Check {
                        finding: format!("{}: analysis", s.name),
                        study: "-".into(),
                        grainspread: format!("no analysis: {e}"),
                        tolerance: "-".into(),
                        pass: Some(false),
                    })
            }
            Err(e) => Err(Check {
                finding: format!("{}: run", s.name),
                study: "-".into(),
                grainspread: format!("run failed: {e}"),
                tolerance: "-".into(),
                pass: Some(false),
            }),
        })
        .collect();
    // Runs of one scene (the same Gamma and plate) from other seeds widen each other's band.
    let reports: Vec<&Report> = read
        .iter()
        .filter_map(|r| r.as_ref().ok())
        .map(|r| &r.0)
        .collect();
    for entry in read.iter() {
        match entry {
            Ok((r, _)) => {
                let others: Vec<&Spreading> = reports
                    .iter()
                    .filter(|o| o.name != r.name && same_scene(o, r))
                    .map(|o| &o.spreading)
                    .collect();
                let band = fold_seeds(r.exponent_band, &r.spreading, &others);
                checks.extend(run_checks(r, band, others.len() + 1, &reference, &tol));
            }
            Err(c) => checks.push(c.clone()),
        }
    }
    let runs: Vec<(Report, RunSeries)> = read.into_iter().filter_map(Result::ok).collect();
    checks.extend(across_checks(&runs, &tol));
    let wall_s = t0.elapsed().as_secs_f64();
    let table = checks_table(&checks, "study");
    let tally = Tally::of(&checks);
    let mut md = format!(
        "# grainspread validation, tier `{tier}`\n\n{tally}; wall time {wall_s:.0} s \
         on this machine. Scenarios: `validation/{tier}/`; reference: `validation/reference/study.ron`.\n\n{table}\n"
    );
    if !reused.is_empty() {
        let _ = writeln!(
            md,
            "Analysed from existing logs in the output folder (`--reuse`, not run now): {}.\n",
            reused.join(", ")
        );
    }
    std::fs::create_dir_all(out).map_err(|e| format!("{}: {e}", out.display()))?;
    let across = across_files(&runs, out)?;
    let _ = writeln!(
        md,
        "Every figure, with what to look at: [gallery.md](gallery.md).\n"
    );
    if !across.is_empty() {
        let _ = writeln!(md, "## Across runs\n");
        for f in &across {
            let _ = writeln!(md, "![{f}]({f}.svg)");
        }
        let _ = writeln!(md);
    }
    for (r, _) in &runs {
        let _ = writeln!(
            md,
            "## {} (Gamma {:.2}, lambda {})\n",
            r.name, r.gamma, r.lambda
        );
        for fig in [
            "height_width",
            "spreading_loglog",
            "normalised_profiles",
            "basal_friction",
            "packing_fraction",
        ] {
            let _ = writeln!(md, "![{fig}]({}.analysis/{fig}.svg)", r.name);
        }
        let _ = writeln!(md, "\n{}", super::width_rules::width_rules_table(r));
    }
    written.push(write_report(out, "validation.md", &md)?);
    written.push(write_report(
        out,
        "gallery.md",
        &gallery(
            &format!("Tier `{tier}`"),
            "validation.md",
            &gallery_sections(&runs, &across, out),
        ),
    )?);
    let json = serde_json::json!({
        "tier": tier, "wall_s": wall_s, "checks": checks, "passed": tally.passed, "counted": tally.counted, "reused": reused,
    });
    Validation::with_json(out, &json, checks, table, written, wall_s)
}

/// The tier's figures across runs in `out` (m and n against Gamma and lambda, the collapse per
/// plate, mu(I) and phi(I) with `across_runs.json` from three runs on a plate): their stems.
fn across_files(runs: &[(Report, RunSeries)], out: &Path) -> Result<Vec<String>, String> {
    let e = |e: std::io::Error| format!("{}: {e}", out.display());
    let reports: Vec<&Report> = runs.iter().map(|r| &r.0).collect();
    let mut files = m_n_figures(&reports, out).map_err(e)?;
    let pairs: Vec<(&Report, &RunSeries)> = runs.iter().map(|(r, s)| (r, s)).collect();
    files.extend(collapse_figures(&pairs, COLLAPSE_PERIODS, out).map_err(e)?);
    if runs.len() >= 3 {
        let (_, f) = crate::pipeline::analyze::across_runs(&reports, out).map_err(e)?;
        files.extend(f);
    }
    Ok(svg_stems(&files))
}

/// The gallery's sections: the figures across runs, then every figure of each run (what its
/// analysis folder holds, in the order of `gallery::CAPTIONS`).
fn gallery_sections(runs: &[(Report, RunSeries)], across: &[String], out: &Path) -> Vec<Section> {
    let mut sections = Vec::new();
    if !across.is_empty() {
        sections.push(Section {
            heading: "Across runs".into(),
            figures: across.to_vec(),
        });
    }
    for (r, _) in runs {
        sections.push(Section::of_run(
            format!("{} (Gamma {:.2}, lambda {})", r.name, r.gamma, r.lambda),
            out,
            &r.name,
            "",
        ));
    }
    sections
}

/// Two runs of one scene: the same Gamma (to 1e-6) on the same plate (lambda).
fn same_scene(a: &Report, b: &Report) -> bool {
    (a.gamma - b.gamma).abs() < 1e-6 && a.lambda == b.lambda
}

#[cfg(test)]
mod tests {
    use super::{relayed_run, with_band};
    use crate::analysis::analyzer::Report;
    use crate::analysis::spreading::{exponent_band, spreading_of_run, Regimes};
    use crate::io::series_csv::RunSeries;

    /// An analysis written before the band was kept gets the band the analyser would have
    /// written from the same W(t) (a broken law, m 0.8 then n 0.45, in whole 1.2 d cells); one
    /// that has its band keeps it.
    #[test]
    fn an_analysis_without_its_band_gets_it_from_its_series() {
        let r = Regimes {
            t0_periods: 5.0,
            break_periods: 16.0,
            min_periods: 0.5,
        };
        let t: Vec<f64> = (0..=320).map(|k| k as f64 / 8.0).collect();
        let w: Vec<f64> = t
            .iter()
            .map(|&t| {
                let tau = (t - 5.0).max(0.0);
                let law = if tau <= 16.0 {
                    3.0 * tau.powf(0.8)
                } else {
                    3.0 * 16f64.powf(0.35) * tau.powf(0.45)
                };
                ((55.0 + law) / 1.2).round() * 1.2
            })
            .collect();
        let spreading = spreading_of_run(&t, &w, r);
        let json = serde_json::json!({
            "name": "a", "n_grains": 1, "lambda": 1.0, "gamma": 1.1, "omega": 1.0,
            "inertial_number": 1.0, "period": 6.0, "frames": t.len(), "first": null,
            "last": null, "spreading": spreading, "shape_at_3t": null, "shape_last": null,
            "mu_plateau": null, "mu_max": null, "first_mu": null, "phi_plateau": null,
            "velocity_fields": [],
        });
        let old: Report = serde_json::from_value(json).unwrap();
        assert_eq!(old.exponent_band, None);
        let series = RunSeries {
            t_over_period: t.clone(),
            width: w.clone(),
            height: vec![1.0; t.len()],
            phi: vec![0.6; t.len()],
            mu: vec![f64::NAN; t.len()],
        };
        let want = exponent_band(&t, &w, &spreading, 1.2);
        assert!(want.m.unwrap() > 0.0 && want.n.unwrap() > 0.0, "{want:?}");
        let mended = with_band(old.clone(), &series, 1.2);
        assert_eq!(mended.exponent_band, Some(want));
        let kept = with_band(mended.clone(), &series, 2.4);
        assert_eq!(kept.exponent_band, Some(want), "a band it had is kept");
        // No series: nothing to compute it from.
        assert_eq!(
            with_band(old, &RunSeries::default(), 1.2).exponent_band,
            None
        );
    }

    #[test]
    fn a_run_is_relayed_when_its_summary_lists_relays() {
        let dir = std::env::temp_dir().join(format!("gs-relayed-run-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        assert!(!relayed_run(&dir, "a"), "no summary");
        for (text, want) in [
            (r#"{"relays": [8.0]}"#, true),
            (r#"{"relays": []}"#, false),
            (r#"{"name": "a"}"#, false),
            ("not json", false),
        ] {
            std::fs::write(dir.join("a.summary.json"), text).unwrap();
            assert_eq!(relayed_run(&dir, "a"), want, "{text}");
        }
        let _ = std::fs::remove_dir_all(&dir);
    }
}
