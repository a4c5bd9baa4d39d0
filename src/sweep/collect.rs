//! `grainspread sweep collect DIR`: the sweep's table and figures from its finished points.
//!
//! Each point's measurements are its run's own analysis (`<name>.analysis/analysis.json`,
//! written by `run`; analysed from `<name>.mcap` with `analyze` when it is missing); the fits
//! across points (mu(I) and phi(I) per plate) are `analyze`'s (`pipeline::analyze::across_runs`).
//! The study's exponents (`validation/reference/study.ron`, the lambda = 1 plate) stand beside
//! the points at the study's Gamma. Writes into `DIR/collected/`: `sweep.md`, `sweep.csv`,
//! `m_n_vs_gamma.svg/.png`, `m_n_vs_lambda.svg/.png`, and `across_runs.json`,
//! `mu_of_I.svg/.png`, `phi_of_I.svg/.png`.

use super::plan::{Manifest, SweepError};
use super::runner::{state_of, State};
use crate::analysis::analyzer::Report;
use crate::analysis::fit::LineFit;
use crate::analysis::study_exponents::{
    at_lambda_1 as study_at, lambda_1 as study_exponents, ExponentRow,
};
use crate::io::atomic_file::AtomicFile;
use crate::io::series_csv::RunSeries;
use crate::output::across_figures::{collapse_figures, m_n_figures, COLLAPSE_PERIODS};
use crate::output::gallery::{gallery, sort_stems, svg_stems, Section};
use crate::pipeline::analyze::{across_runs, analyze_log, PlateFits};
use std::fmt::Write as _;
use std::path::{Path, PathBuf};

/// One point's row.
#[derive(Debug, Clone)]
pub struct Row {
    pub name: String,
    pub values: Vec<String>,
    /// The run's analysis; None when the point is not finished (`status` says why).
    pub report: Option<Report>,
    pub status: String,
}

/// What `collect` produced.
#[derive(Debug)]
pub struct Collected {
    pub rows: Vec<Row>,
    pub plates: Vec<PlateFits>,
    pub markdown: String,
    pub files: Vec<PathBuf>,
}

/// Reads the sweep folder `dir` (written by `grainspread sweep`) and writes `dir/collected/`.
/// Err: not a sweep folder (bad input), or an output that cannot be written (the message says).
pub fn collect(dir: &Path, say: impl Fn(&str)) -> Result<Collected, (u8, String)> {
    let manifest_path = dir.join("sweep.json");
    let bad = |m: String| {
        (
            2u8,
            SweepError {
                file: dir.display().to_string(),
                line: 0,
                col: 0,
                message: m,
            }
            .to_string(),
        )
    };
    let text = std::fs::read_to_string(&manifest_path).map_err(|e| {
        bad(format!(
            "not a sweep folder: cannot read {}: {e} (`grainspread sweep SWEEP.ron` writes it)",
            manifest_path.display()
        ))
    })?;
    let m: Manifest = serde_json::from_str(&text)
        .map_err(|e| bad(format!("{}: {e}", manifest_path.display())))?;
    let out = dir.join("collected");
    let mut rows = Vec::new();
    for p in &m.points {
        let analysis = dir.join(format!("{}.analysis", p.name));
        let json = analysis.join("analysis.json");
        let state = state_of(dir, &p.name);
        let (report, status) = match state {
            State::Finished => match read_report(&json) {
                Ok(r) => (Some(r), "finished".to_string()),
                Err(_) if dir.join(format!("{}.mcap", p.name)).exists() => {
                    say(&format!(
                        "sweep collect: {}: analysing {}.mcap",
                        p.name, p.name
                    ));
                    match analyze_log(&dir.join(format!("{}.mcap", p.name)), &analysis, |_| {}) {
                        Ok((r, _)) => (Some(r), "finished (analysed now)".into()),
                        Err(e) => (None, format!("no analysis: {e}")),
                    }
                }
                Err(e) => (None, format!("no analysis: {e}")),
            },
            State::Failed(e) => (None, format!("failed: {e}")),
            State::Checkpoint => (None, "not finished (has a checkpoint)".into()),
            State::New => (None, "not run".into()),
        };
        rows.push(Row {
            name: p.name.clone(),
            values: p.values.clone(),
            report,
            status,
        });
    }
    let reports: Vec<Report> = rows.iter().filter_map(|r| r.report.clone()).collect();
    let io = |e: std::io::Error| (1u8, format!("cannot write {}: {e}", out.display()));
    std::fs::create_dir_all(&out).map_err(io)?;
    let (plates, mut files) = if reports.is_empty() {
        (Vec::new(), Vec::new())
    } else {
        across_runs(&reports, &out).map_err(io)?
    };
    let study = study_exponents();
    let csv = csv_table(&m, &rows, &study);
    files.push(AtomicFile::write_all(&out.join("sweep.csv"), csv.as_bytes()).map_err(io)?);
    let finished: Vec<&Report> = reports.iter().collect();
    let mut across = m_n_figures(&finished, &out).map_err(io)?;
    // The collapse from each finished point's series (a point without one is left out).
    let series: Vec<(&Report, RunSeries)> = finished
        .iter()
        .filter_map(|r| {
            RunSeries::read(&dir.join(format!("{}.analysis/series.csv", r.name)))
                .ok()
                .map(|s| (*r, s))
        })
        .collect();
    let pairs: Vec<(&Report, &RunSeries)> = series.iter().map(|(r, s)| (*r, s)).collect();
    across.extend(collapse_figures(&pairs, COLLAPSE_PERIODS, &out).map_err(io)?);
    files.extend(across.iter().cloned());
    let mut stems = svg_stems(&files);
    sort_stems(&mut stems);
    let markdown = markdown(&m, &rows, &plates, &study, &stems);
    files.push(AtomicFile::write_all(&out.join("sweep.md"), markdown.as_bytes()).map_err(io)?);
    let mut sections = vec![Section {
        heading: "Across points".into(),
        figures: stems,
    }];
    for r in &finished {
        sections.push(Section::of_run(
            format!("{} (Gamma {:.2}, lambda {})", r.name, r.gamma, r.lambda),
            dir,
            &r.name,
            "../",
        ));
    }
    let page = gallery(&format!("Sweep `{}`", m.name), "sweep.md", &sections);
    files.push(AtomicFile::write_all(&out.join("gallery.md"), page.as_bytes()).map_err(io)?);
    Ok(Collected {
        rows,
        plates,
        markdown,
        files,
    })
}

fn read_report(path: &Path) -> Result<Report, String> {
    let t = std::fs::read_to_string(path).map_err(|e| format!("{}: {e}", path.display()))?;
    serde_json::from_str(&t).map_err(|e| format!("{}: {e}", path.display()))
}

fn csv_field(s: &str) -> String {
    if s.contains([',', '"', '\n']) {
        format!("\"{}\"", s.replace('"', "\"\""))
    } else {
        s.to_string()
    }
}

fn num(v: Option<f64>) -> String {
    v.map_or(String::new(), |v| format!("{v}"))
}

/// The CSV: one line per point; empty cells where a value could not be measured.
fn csv_table(m: &Manifest, rows: &[Row], study: &[ExponentRow]) -> String {
    let mut t = String::from("name,");
    for a in &m.axes {
        t.push_str(&csv_field(a));
        t.push(',');
    }
    t.push_str(
        "status,gamma,lambda,inertial_number,m,m_err,n,n_err,study_m,study_n,\
         mu_plateau,mu_plateau_std,mu_second_regime,phi_plateau,phi_plateau_std,width_start,width_end\n",
    );
    for r in rows {
        let mut line = vec![csv_field(&r.name)];
        line.extend(r.values.iter().map(|v| csv_field(v)));
        line.push(csv_field(&r.status));
        if let Some(rep) = &r.report {
            let sp = &rep.spreading;
            let st = study_at(study, rep.gamma, rep.lambda);
            line.extend([
                format!("{}", rep.gamma),
                format!("{}", rep.lambda),
                format!("{}", rep.inertial_number),
                num(sp.first.map(|f| f.exponent)),
                num(sp.first.map(|f| f.exponent_err)),
                num(sp.second.map(|f| f.exponent)),
                num(sp.second.map(|f| f.exponent_err)),
                num(st.map(|s| s.m)),
                num(st.map(|s| s.n)),
                num(rep.mu_plateau.map(|p| p.mean)),
                num(rep.mu_plateau.map(|p| p.std)),
                rep.mu_plateau
                    .map_or(String::new(), |p| p.second_regime.to_string()),
                num(rep.phi_plateau.map(|p| p.mean)),
                num(rep.phi_plateau.map(|p| p.std)),
                num(rep.first.map(|f| f.width)),
                num(rep.last.map(|f| f.width)),
            ]);
        } else {
            line.extend(std::iter::repeat_n(String::new(), 16));
        }
        t.push_str(&line.join(","));
        t.push('\n');
    }
    t
}

fn pm(v: Option<(f64, f64)>) -> String {
    v.map_or("-".into(), |(v, e)| format!("{v:.3} +/- {e:.3}"))
}

fn md(s: &str) -> String {
    s.replace('|', "\\|")
}

fn markdown(
    m: &Manifest,
    rows: &[Row],
    plates: &[PlateFits],
    study: &[ExponentRow],
    figures: &[String],
) -> String {
    let done = rows.iter().filter(|r| r.report.is_some()).count();
    let mut t = format!(
        "# Sweep `{}`\n\n{done} of {} points collected. Sweep file `{}`, base `{}`, {:?} of the axes {}.\n\n\
         m and n: W(t) - W(t0) ~ (t - t0)^m in the first regime and ^n in the second (one-sigma \
         errors of the fits); study: `validation/reference/study.ron` (lambda = 1 only). Plateaus: \
         mean +/- standard deviation over the second regime (or the last window, marked *).\n\n",
        m.name,
        rows.len(),
        m.sweep_file,
        m.base,
        m.combine,
        m.axes.iter().map(|a| format!("`{a}`")).collect::<Vec<_>>().join(", ")
    );
    let _ = writeln!(
        t,
        "| point | {} | Gamma | lambda | m | study m | n | study n | mu plateau | phi plateau | status |",
        m.axes.iter().map(|a| md(a)).collect::<Vec<_>>().join(" | ")
    );
    let _ = writeln!(
        t,
        "|---|{}---|---|---|---|---|---|---|---|---|---|",
        "---|".repeat(m.axes.len())
    );
    for r in rows {
        let vals = r
            .values
            .iter()
            .map(|v| md(v))
            .collect::<Vec<_>>()
            .join(" | ");
        match &r.report {
            Some(rep) => {
                let sp = &rep.spreading;
                let st = study_at(study, rep.gamma, rep.lambda);
                let plateau = |p: Option<crate::analysis::analyzer::Plateau>| {
                    p.map_or("-".into(), |p| {
                        format!(
                            "{:.3} +/- {:.3}{}",
                            p.mean,
                            p.std,
                            if p.second_regime { "" } else { " *" }
                        )
                    })
                };
                let _ = writeln!(
                    t,
                    "| {} | {vals} | {:.2} | {} | {} | {} | {} | {} | {} | {} | {} |",
                    r.name,
                    rep.gamma,
                    rep.lambda,
                    pm(sp.first.map(|f| (f.exponent, f.exponent_err))),
                    st.map_or("-".into(), |s| format!("{:.2}", s.m)),
                    pm(sp.second.map(|f| (f.exponent, f.exponent_err))),
                    st.map_or("-".into(), |s| format!("{:.2}", s.n)),
                    plateau(rep.mu_plateau),
                    plateau(rep.phi_plateau),
                    md(&r.status)
                );
            }
            None => {
                let _ = writeln!(
                    t,
                    "| {} | {vals} | - | - | - | - | - | - | - | - | {} |",
                    r.name,
                    md(&r.status)
                );
            }
        }
    }
    t.push_str(
        "\n## mu(I) and phi(I) per plate\n\nmu = mu_0 + a I and phi = phi_0 - b I over the points on \
         each plate (I = a w / sqrt(g d); a fit needs 3 points).\n\n\
         | lambda | points | mu_0 | a | phi_0 | b |\n|---|---|---|---|---|---|\n",
    );
    for g in plates {
        let f = |l: Option<LineFit>, neg: bool| {
            l.map_or(("-".to_string(), "-".to_string()), |l| {
                let s = if neg { -l.slope } else { l.slope };
                (
                    format!("{:.4} +/- {:.4}", l.intercept, l.intercept_err),
                    format!("{s:.4} +/- {:.4}", l.slope_err),
                )
            })
        };
        let (mu0, a) = f(g.mu_of_i, false);
        let (phi0, b) = f(g.phi_of_i, true);
        let _ = writeln!(
            t,
            "| {} | {} | {mu0} | {a} | {phi0} | {b} |",
            g.lambda,
            g.runs.len()
        );
    }
    t.push_str(
        "\n## Figures\n\nEvery figure, each point's too, with what to look at: \
         [gallery.md](gallery.md).\n\n",
    );
    for f in figures {
        let _ = writeln!(t, "![{f}]({f}.svg)\n");
    }
    t.push_str("Data: `sweep.csv`, `across_runs.json`.\n");
    t
}
