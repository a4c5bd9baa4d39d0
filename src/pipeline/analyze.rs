//! `grainspread analyze`: the analysis of finished runs from their MCAP logs (the same
//! `Analyzer` as the live run), and the fits across a set of runs (mu(I), phi(I)).

use crate::analysis::analyzer::{Analyzer, Report};
use crate::analysis::fit::{self, LineFit};
use crate::geometry::plate;
use crate::io::atomic_file::AtomicFile;
use crate::io::mcap_reader::{read_log, LogError};
use crate::output::analysis_files;
use crate::plot::{Figure, Mark, Series};
use serde::Serialize;
use std::io;
use std::path::{Path, PathBuf};

/// Why an analysis failed.
#[derive(Debug)]
pub enum AnalyzeError {
    /// The log is unreadable or not a grainspread log (bad input: exit code 2).
    Log(LogError),
    /// An output could not be written.
    Io { path: PathBuf, error: io::Error },
}

impl std::fmt::Display for AnalyzeError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            AnalyzeError::Log(e) => write!(f, "{e}"),
            AnalyzeError::Io { path, error } => {
                write!(f, "cannot write {}: {error}", path.display())
            }
        }
    }
}

impl std::error::Error for AnalyzeError {}

/// Analyses the log at `log` into `dir`; `tick(frames)` after every frame.
pub fn analyze_log(
    log: &Path,
    dir: &Path,
    mut tick: impl FnMut(usize),
) -> Result<(Report, Vec<PathBuf>), AnalyzeError> {
    let mut analyzer: Option<Analyzer> = None;
    let mut n = 0;
    let s = read_log(log, |s, frame, basal, logged_bumps| {
        // The bumps the run stood on (a heap or data-file start brings its own), else the
        // scenario's (a log without a scene at its first frame).
        let a = analyzer.get_or_insert_with(|| match logged_bumps {
            [] => Analyzer::new(s, &plate::bumps(s)),
            b => Analyzer::new(s, b),
        });
        a.add(&frame, basal);
        n += 1;
        tick(n);
    })
    .map_err(AnalyzeError::Log)?;
    let a = analyzer.unwrap_or_else(|| Analyzer::new(&s, &plate::bumps(&s)));
    if a.rows.is_empty() {
        return Err(AnalyzeError::Log(LogError {
            path: log.to_path_buf(),
            message: "the log holds no frames".into(),
        }));
    }
    analysis_files::write(&a, dir).map_err(|error| AnalyzeError::Io {
        path: dir.to_path_buf(),
        error,
    })
}

/// One run's point in the across-runs fits.
#[derive(Debug, Clone, Serialize)]
pub struct RunPoint {
    pub name: String,
    pub lambda: f64,
    pub gamma: f64,
    /// I = a w / sqrt(g d).
    pub inertial_number: f64,
    pub mu: Option<f64>,
    pub phi: Option<f64>,
    /// Whether the plateaus come from the second regime (else from the last window).
    pub second_regime: bool,
    pub m: Option<f64>,
    pub n: Option<f64>,
}

/// mu(I) = mu_0 + a I and phi(I) = phi_0 - b I for the runs on one plate.
#[derive(Debug, Clone, Serialize)]
pub struct PlateFits {
    pub lambda: f64,
    pub runs: Vec<RunPoint>,
    /// mu_0 = intercept, a = slope (None with fewer than 3 runs).
    pub mu_of_i: Option<LineFit>,
    /// phi_0 = intercept, b = -slope.
    pub phi_of_i: Option<LineFit>,
}

/// Groups runs by plate and fits mu(I), phi(I); writes `across_runs.json` and the plots.
pub fn across_runs<R: std::borrow::Borrow<Report>>(
    reports: &[R],
    dir: &Path,
) -> io::Result<(Vec<PlateFits>, Vec<PathBuf>)> {
    let mut plates: Vec<PlateFits> = Vec::new();
    for r in reports.iter().map(|r| r.borrow()) {
        let p = RunPoint {
            name: r.name.clone(),
            lambda: r.lambda,
            gamma: r.gamma,
            inertial_number: r.inertial_number,
            mu: r.mu_plateau.map(|p| p.mean),
            phi: r.phi_plateau.map(|p| p.mean),
            second_regime: r.mu_plateau.is_some_and(|p| p.second_regime),
            m: r.spreading.first.map(|f| f.exponent),
            n: r.spreading.second.map(|f| f.exponent),
        };
        match plates
            .iter_mut()
            .find(|g| (g.lambda - r.lambda).abs() < 1e-9)
        {
            Some(g) => g.runs.push(p),
            None => plates.push(PlateFits {
                lambda: r.lambda,
                runs: vec![p],
                mu_of_i: None,
                phi_of_i: None,
            }),
        }
    }
    for g in &mut plates {
        g.runs
            .sort_by(|a, b| a.inertial_number.total_cmp(&b.inertial_number));
        let pts = |f: &dyn Fn(&RunPoint) -> Option<f64>| -> (Vec<f64>, Vec<f64>) {
            g.runs
                .iter()
                .filter_map(|r| f(r).map(|v| (r.inertial_number, v)))
                .unzip()
        };
        let (x, y) = pts(&|r| r.mu);
        g.mu_of_i = fit::line(&x, &y);
        let (x, y) = pts(&|r| r.phi);
        g.phi_of_i = fit::line(&x, &y);
    }
    std::fs::create_dir_all(dir)?;
    let mut files = vec![AtomicFile::write_all(
        &dir.join("across_runs.json"),
        serde_json::to_string_pretty(&plates)
            .map_err(io::Error::other)?
            .as_bytes(),
    )?];
    for (stem, what, get, fitted) in [
        (
            "mu_of_I",
            "mu",
            (|r: &RunPoint| r.mu) as fn(&RunPoint) -> Option<f64>,
            (|g: &PlateFits| g.mu_of_i) as fn(&PlateFits) -> Option<LineFit>,
        ),
        ("phi_of_I", "phi", |r| r.phi, |g| g.phi_of_i),
    ] {
        let mut fig = Figure {
            title: format!("{what}(I) in the second regime, per plate"),
            x_label: "I = a w / sqrt(g d)".into(),
            y_label: what.into(),
            ..Default::default()
        };
        for (c, g) in plates.iter().enumerate() {
            let pts: Vec<(f64, f64)> = g
                .runs
                .iter()
                .filter_map(|r| get(r).map(|v| (r.inertial_number, v)))
                .collect();
            let (x0, x1) = (
                pts.first().map_or(0.0, |p| p.0),
                pts.last().map_or(1.0, |p| p.0),
            );
            fig.series.push(Series::new(
                format!("lambda = {}", g.lambda),
                pts,
                Mark::Points,
                c,
            ));
            if let Some(l) = fitted(g) {
                fig.series.push(Series::new(
                    format!(
                        "{what} = {:.3} + ({:.3} +/- {:.3}) I",
                        l.intercept, l.slope, l.slope_err
                    ),
                    vec![(x0, l.at(x0)), (x1, l.at(x1))],
                    Mark::Line,
                    c,
                ));
            }
        }
        files.extend(fig.save(dir, stem)?);
    }
    Ok((plates, files))
}
