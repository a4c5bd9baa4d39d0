//! The figures across runs (a tier's, a sweep's): the exponents m and n against Gamma (with the
//! study's Table 3.1) and against the plate's bumpiness lambda (with its Table 3.2), and the
//! collapse of H(t) and W(t) across Gamma on each plate. mu(I) and phi(I) are drawn with their
//! fits by `pipeline::analyze::across_runs`.

use crate::analysis::analyzer::Report;
use crate::analysis::study_exponents::{gamma_1_10, lambda_1};
use crate::io::series_csv::RunSeries;
use crate::plot::{Figure, Mark, Series};
use std::io;
use std::path::{Path, PathBuf};

/// The file stems `m_n_figures` writes (those with data).
pub const M_N_STEMS: [&str; 2] = ["m_n_vs_gamma", "m_n_vs_lambda"];

/// m and n with their uncertainty (vertical bars: the larger of the one-sigma fit error and the
/// run's band, `Report::exponent_band`) against Gamma (one colour pair per
/// plate, the study's Table 3.1 dashed in the lambda = 1 pair's colours) and against lambda (one
/// colour pair per Gamma, Table 3.2 dashed in the Gamma 1.10 pair's colours). A figure is written
/// only where its x takes two values or more.
pub fn m_n(reports: &[&Report]) -> Vec<(String, Figure)> {
    let mut figs = Vec::new();
    for (stem, by_gamma) in [(M_N_STEMS[0], true), (M_N_STEMS[1], false)] {
        let x = |r: &Report| if by_gamma { r.gamma } else { r.lambda };
        let mut xs: Vec<f64> = reports.iter().map(|r| x(r)).collect();
        xs.sort_by(f64::total_cmp);
        xs.dedup_by(|a, b| (*a - *b).abs() < 0.015);
        if xs.len() < 2 {
            continue;
        }
        let mut fig = Figure {
            title: if by_gamma {
                "Spreading exponents against Gamma (bars: fit error or band, the larger)".into()
            } else {
                "Spreading exponents against the plate's bumpiness (bars: fit error or band)".into()
            },
            x_label: if by_gamma {
                "Gamma = a w^2 / g".into()
            } else {
                "lambda (bump diameter / d; 0: smooth)".into()
            },
            y_label: "exponent m (first regime), n (second)".into(),
            log_x: by_gamma,
            ..Default::default()
        };
        // Groups: per plate (against Gamma) or per Gamma (against lambda).
        let key = |r: &Report| {
            if by_gamma {
                r.lambda
            } else {
                (r.gamma * 100.0).round() / 100.0
            }
        };
        let mut groups: Vec<f64> = reports.iter().map(|r| key(r)).collect();
        groups.sort_by(f64::total_cmp);
        groups.dedup();
        for (c, g) in groups.iter().enumerate() {
            let mut members: Vec<&&Report> = reports
                .iter()
                .filter(|r| (key(r) - g).abs() < 1e-9)
                .collect();
            members.sort_by(|a, b| x(a).total_cmp(&x(b)));
            let label = if by_gamma {
                format!("lambda = {g}")
            } else {
                format!("Gamma = {g:.2}")
            };
            for (which, colour) in [("m", 2 * c), ("n", 2 * c + 1)] {
                let fit = |r: &Report| {
                    if which == "m" {
                        r.spreading.first
                    } else {
                        r.spreading.second
                    }
                };
                let bar = |r: &Report, err: f64| {
                    let band = r
                        .exponent_band
                        .and_then(|b| if which == "m" { b.m } else { b.n });
                    err.max(band.unwrap_or(0.0))
                };
                let pts: Vec<(f64, f64)> = members
                    .iter()
                    .filter_map(|r| fit(r).map(|f| (x(r), f.exponent)))
                    .collect();
                fig.series.push(Series::new(
                    format!("{which}, {label}"),
                    pts,
                    Mark::Points,
                    colour,
                ));
                for r in &members {
                    if let Some(f) = fit(r) {
                        fig.series.push(Series::new(
                            "",
                            vec![
                                (x(r), f.exponent - bar(r, f.exponent_err)),
                                (x(r), f.exponent + bar(r, f.exponent_err)),
                            ],
                            Mark::Line,
                            colour,
                        ));
                    }
                }
            }
            // The study's table for this group, where it has one.
            let study: Vec<(f64, f64, f64)> = if by_gamma && (g - 1.0).abs() < 1e-9 {
                lambda_1().iter().map(|e| (e.gamma, e.m, e.n)).collect()
            } else if !by_gamma && (g - 1.10).abs() < 0.015 {
                gamma_1_10().iter().map(|e| (e.lambda, e.m, e.n)).collect()
            } else {
                Vec::new()
            };
            if !study.is_empty() {
                let table = if by_gamma { "3.1" } else { "3.2" };
                for (which, colour) in [("m", 2 * c), ("n", 2 * c + 1)] {
                    let pts = study
                        .iter()
                        .map(|&(x, m, n)| (x, if which == "m" { m } else { n }))
                        .collect();
                    fig.series.push(Series::new(
                        format!("study {which}, {label} (Table {table})"),
                        pts,
                        Mark::Dashed,
                        colour,
                    ));
                }
            }
        }
        figs.push((stem.to_string(), fig));
    }
    figs
}

/// `m_n`'s figures written as `<stem>.svg/.png` in `dir`.
pub fn m_n_figures(reports: &[&Report], dir: &Path) -> io::Result<Vec<PathBuf>> {
    save_all(m_n(reports), dir)
}

fn save_all(figs: Vec<(String, Figure)>, dir: &Path) -> io::Result<Vec<PathBuf>> {
    let mut files = Vec::new();
    for (stem, fig) in figs {
        files.extend(fig.save(dir, &stem)?);
    }
    Ok(files)
}

/// Periods the collapse figures show: the study's transient (5 T) and as long again after it.
pub const COLLAPSE_PERIODS: f64 = 10.0;

/// The stem of the collapse figure of plate `lambda`.
pub fn collapse_stem(lambda: f64) -> String {
    format!("collapse_lambda_{}", format!("{lambda}").replace('.', "p"))
}

/// On each plate with two Gamma or more: W / W(0) (solid) and H / H(0) (dashed) against t/T,
/// period means over each run's first period as the 0, one colour per run (by Gamma), over the
/// first `periods` periods (the study: one curve for t <~ 5 T); stems `collapse_lambda_<lambda>`.
pub fn collapse(runs: &[(&Report, &RunSeries)], periods: f64) -> Vec<(String, Figure)> {
    let mut lambdas: Vec<f64> = runs.iter().map(|r| r.0.lambda).collect();
    lambdas.sort_by(f64::total_cmp);
    lambdas.dedup();
    let mut figs = Vec::new();
    for l in lambdas {
        let mut on: Vec<&(&Report, &RunSeries)> = runs.iter().filter(|r| r.0.lambda == l).collect();
        if on.len() < 2 {
            continue;
        }
        on.sort_by(|a, b| a.0.gamma.total_cmp(&b.0.gamma));
        let mut fig = Figure {
            title: format!(
                "H and W across Gamma, lambda = {l}, period means over the first {periods} T"
            ),
            x_label: "t / T".into(),
            y_label: "W / W(0) (solid), H / H(0) (dashed), period means".into(),
            ..Default::default()
        };
        for (c, (r, s)) in on.iter().enumerate() {
            for (what, v, mark) in [("W", &s.width, Mark::Line), ("H", &s.height, Mark::Dashed)] {
                let (t, m) = s.means(v);
                let first = m.first().copied().unwrap_or(f64::NAN);
                let pts = t
                    .into_iter()
                    .zip(m)
                    .map(|(t, m)| (t, m / first))
                    .filter(|(t, m)| *t <= periods && m.is_finite())
                    .collect();
                fig.series.push(Series::new(
                    format!("{what}, Gamma {:.2}", r.gamma),
                    pts,
                    mark,
                    c,
                ));
            }
        }
        figs.push((collapse_stem(l), fig));
    }
    figs
}

/// `collapse`'s figures written as `<stem>.svg/.png` in `dir`.
pub fn collapse_figures(
    runs: &[(&Report, &RunSeries)],
    periods: f64,
    dir: &Path,
) -> io::Result<Vec<PathBuf>> {
    save_all(collapse(runs, periods), dir)
}
