//! `grainspread compare` (issue 16, item 4): a candidate run set beside a reference run period by
//! period, with the noise of the reference measured by a second realisation of it (another heap
//! seed) against it. The question it answers: does the candidate's approximation (e.g. Ly = 5 d
//! instead of 10 d) move H, W, phi and the spreading exponents by more than two equally valid
//! realisations of the reference differ?
//!
//! Per quantity (H, W, phi, and the basal friction mu where the reference's series has it): the
//! period means (samples with k <= t/T < k + 1), the relative difference (run - reference) /
//! reference per period, its mean and largest |.| over the periods both have. **Within the noise** when the candidate's mean |relative difference| is at most
//! `NOISE_FACTOR` times the noise run's: with one noise realisation its own mean scatters, so a
//! candidate exactly as far from the reference as a reseeded reference passes with room to spare,
//! and one twice as far does not. Exponents m and n, fitted again on each run's W over the
//! compared periods only (the study's fit, `analysis::spreading`, with the regimes of the run's
//! analysis), so that a 120-period reference and a 40-period candidate are fitted alike: within
//! the noise when |candidate - reference| <= max(`NOISE_FACTOR` |noise - reference|, 2 sigma),
//! sigma the two fits' errors combined.

use crate::analysis::fit::PowerLaw;
use crate::analysis::spreading::{spreading_of_run, Regimes};
use crate::io::series_csv::{period_means_of, RunSeries};
use crate::plot::{Figure, Mark, Series};
use crate::validation::checks::write_report;
use crate::validation::peer::{compare, opt, Compared};
use serde::Serialize;
use std::fmt::Write as _;
use std::path::{Path, PathBuf};

/// How much farther from the reference than the noise run a candidate may be and still agree.
pub const NOISE_FACTOR: f64 = 1.5;

/// An exponent of a run's spreading fit and its one-sigma error.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct Exponent {
    pub value: f64,
    pub err: f64,
}

/// What a comparison reads of one run: its analysis folder (`<name>.analysis/`).
#[derive(Debug, Clone)]
pub struct RunAnalysis {
    pub label: String,
    pub dir: PathBuf,
    pub series: RunSeries,
    /// The fits' regimes of `analysis.json` (`spreading.regimes`).
    pub regimes: Regimes,
}

impl RunAnalysis {
    /// Reads `dir/series.csv` and `dir/analysis.json`; errors name the file.
    pub fn read(label: &str, dir: &Path) -> Result<RunAnalysis, String> {
        let series = RunSeries::read(&dir.join("series.csv"))?;
        let json_path = dir.join("analysis.json");
        let text = std::fs::read_to_string(&json_path)
            .map_err(|e| format!("{}: {e}", json_path.display()))?;
        let json: serde_json::Value = serde_json::from_str(&text)
            .map_err(|e| format!("{}: not an analysis.json: {e}", json_path.display()))?;
        let regimes = serde_json::from_value(json["spreading"]["regimes"].clone())
            .map_err(|e| format!("{}: spreading.regimes: {e}", json_path.display()))?;
        Ok(RunAnalysis {
            label: label.to_string(),
            dir: dir.to_path_buf(),
            regimes,
            series,
        })
    }

    /// m and n fitted on W for t/T <= `periods` (period means, as `analyze` fits them).
    pub fn exponents(&self, periods: usize) -> (Option<Exponent>, Option<Exponent>) {
        let s = &self.series;
        let k = s
            .t_over_period
            .partition_point(|&t| t <= periods as f64 + 1e-9);
        let fit = spreading_of_run(&s.t_over_period[..k], &s.width[..k], self.regimes);
        let e = |p: Option<PowerLaw>| {
            p.map(|p| Exponent {
                value: p.exponent,
                err: p.exponent_err,
            })
        };
        (e(fit.first), e(fit.second))
    }

    /// Whole periods the run covers (its last sample's t/T, rounded down).
    pub fn periods(&self) -> usize {
        self.series
            .t_over_period
            .last()
            .map_or(0, |t| (t + 1e-9).floor().max(0.0) as usize)
    }

    fn means(&self, quantity: &str, periods: usize) -> Vec<Option<f64>> {
        let s = &self.series;
        let v = match quantity {
            "H" => &s.height,
            "W" => &s.width,
            "mu" => &s.mu,
            _ => &s.phi,
        };
        period_means_of(&s.t_over_period, v, periods)
    }
}

/// One quantity compared: the candidate and the noise run against the reference.
#[derive(Debug, Clone)]
pub struct Quantity {
    pub name: &'static str,
    pub candidate: Compared,
    pub noise: Option<Compared>,
    /// candidate's mean |relative difference| / the noise run's.
    pub ratio: Option<f64>,
    pub within_noise: Option<bool>,
}

/// One exponent compared.
#[derive(Debug, Clone, Copy, Serialize)]
pub struct ExponentComparison {
    pub name: &'static str,
    pub reference: Option<Exponent>,
    pub candidate: Option<Exponent>,
    pub noise: Option<Exponent>,
    pub within_noise: Option<bool>,
}

/// The whole comparison.
#[derive(Debug, Clone)]
pub struct Comparison {
    pub reference: RunAnalysis,
    pub candidate: RunAnalysis,
    pub noise: Option<RunAnalysis>,
    pub periods: usize,
    pub quantities: Vec<Quantity>,
    pub exponents: Vec<ExponentComparison>,
}

/// The whole periods every run covers (the shortest run's).
pub fn covered_periods(
    reference: &RunAnalysis,
    candidate: &RunAnalysis,
    noise: Option<&RunAnalysis>,
) -> usize {
    [Some(reference), Some(candidate), noise]
        .into_iter()
        .flatten()
        .map(RunAnalysis::periods)
        .min()
        .unwrap_or(0)
}

/// Compares over `periods` whole periods (None: as many as every run covers).
pub fn compare_runs(
    reference: RunAnalysis,
    candidate: RunAnalysis,
    noise: Option<RunAnalysis>,
    periods: Option<usize>,
) -> Comparison {
    let periods =
        periods.unwrap_or_else(|| covered_periods(&reference, &candidate, noise.as_ref()));
    // mu only where the reference measured it (a series written before mu was has no column).
    let has_mu = reference.series.mu.iter().any(|v| !v.is_nan());
    let quantities = ["H", "W", "phi", "mu"]
        .into_iter()
        .filter(|name| *name != "mu" || has_mu)
        .map(|name| {
            let r = reference.means(name, periods);
            let c = compare(candidate.means(name, periods), r.clone());
            let nz = noise.as_ref().map(|n| compare(n.means(name, periods), r));
            let ratio = nz
                .as_ref()
                .map(|n| c.mean_abs / n.mean_abs)
                .filter(|v| v.is_finite());
            Quantity {
                name,
                within_noise: ratio.map(|v| v <= NOISE_FACTOR),
                ratio,
                candidate: c,
                noise: nz,
            }
        })
        .collect();
    let (er, ec) = (reference.exponents(periods), candidate.exponents(periods));
    let en = noise.as_ref().map(|n| n.exponents(periods));
    let exponents = [
        ("m", er.0, ec.0, en.and_then(|e| e.0)),
        ("n", er.1, ec.1, en.and_then(|e| e.1)),
    ]
    .into_iter()
    .map(|(name, r, c, nz)| {
        let within_noise = match (r, c, nz) {
            (Some(r), Some(c), Some(n)) => {
                let sigma = (r.err.powi(2) + c.err.powi(2)).sqrt();
                let bound = (NOISE_FACTOR * (n.value - r.value).abs()).max(2.0 * sigma);
                Some((c.value - r.value).abs() <= bound)
            }
            _ => None,
        };
        ExponentComparison {
            name,
            reference: r,
            candidate: c,
            noise: nz,
            within_noise,
        }
    })
    .collect();
    Comparison {
        reference,
        candidate,
        noise,
        periods,
        quantities,
        exponents,
    }
}

fn pct(v: f64) -> String {
    if v.is_finite() {
        format!("{:.2} %", 100.0 * v)
    } else {
        "-".into()
    }
}

fn verdict(v: Option<bool>) -> &'static str {
    match v {
        Some(true) => "within the noise",
        Some(false) => "OUTSIDE the noise",
        None => "no noise run",
    }
}

impl Comparison {
    /// The summary table (Markdown): per quantity the mean and largest |relative difference| of
    /// the candidate and of the noise run, their ratio and the verdict; then the exponents.
    pub fn summary_table(&self) -> String {
        let mut t = String::from(
            "| quantity | candidate: mean / max rel. difference | noise: mean / max | ratio | verdict |\n\
             |---|---|---|---|---|\n",
        );
        for q in &self.quantities {
            let _ = writeln!(
                t,
                "| {} (period means) | {} / {} | {} | {} | {} |",
                q.name,
                pct(q.candidate.mean_abs),
                pct(q.candidate.max_abs),
                q.noise.as_ref().map_or("-".into(), |n| format!(
                    "{} / {}",
                    pct(n.mean_abs),
                    pct(n.max_abs)
                )),
                opt(q.ratio, 2),
                verdict(q.within_noise)
            );
        }
        let e = |x: Option<Exponent>| {
            x.map_or("-".into(), |x| format!("{:.3} +/- {:.3}", x.value, x.err))
        };
        for x in &self.exponents {
            let diff = |o: Option<Exponent>| {
                x.reference
                    .zip(o)
                    .map_or("-".into(), |(r, o)| format!("{:+.3}", o.value - r.value))
            };
            let _ = writeln!(
                t,
                "| exponent {}: reference {} | candidate {} ({}) | noise {} ({}) | | {} |",
                x.name,
                e(x.reference),
                e(x.candidate),
                diff(x.candidate),
                e(x.noise),
                diff(x.noise),
                verdict(x.within_noise)
            );
        }
        t
    }

    /// Period means of every run, one row per period (CSV).
    pub fn period_csv(&self) -> String {
        let mut s = String::from("period");
        for q in &self.quantities {
            let _ = write!(s, ",{0}_reference,{0}_candidate,{0}_candidate_rel", q.name);
            if q.noise.is_some() {
                let _ = write!(s, ",{0}_noise,{0}_noise_rel", q.name);
            }
        }
        s.push('\n');
        let f = |v: Option<f64>| v.map_or(String::new(), |v| format!("{v}"));
        for k in 0..self.periods {
            let _ = write!(s, "{k}");
            for q in &self.quantities {
                let c = &q.candidate;
                let _ = write!(s, ",{},{},{}", f(c.peer[k]), f(c.ours[k]), f(c.relative[k]));
                if let Some(n) = &q.noise {
                    let _ = write!(s, ",{},{}", f(n.ours[k]), f(n.relative[k]));
                }
            }
            s.push('\n');
        }
        s
    }

    fn json(&self) -> serde_json::Value {
        let runs = [
            Some(&self.reference),
            Some(&self.candidate),
            self.noise.as_ref(),
        ];
        serde_json::json!({
            "runs": runs.iter().flatten().map(|r| serde_json::json!({
                "label": r.label, "analysis": r.dir.display().to_string(), "periods": r.periods(),
            })).collect::<Vec<_>>(),
            "periods": self.periods,
            "noise_factor": NOISE_FACTOR,
            "quantities": self.quantities.iter().map(|q| serde_json::json!({
                "name": q.name,
                "candidate_mean_abs_rel": q.candidate.mean_abs,
                "candidate_max_abs_rel": q.candidate.max_abs,
                "noise_mean_abs_rel": q.noise.as_ref().map(|n| n.mean_abs),
                "noise_max_abs_rel": q.noise.as_ref().map(|n| n.max_abs),
                "ratio": q.ratio,
                "within_noise": q.within_noise,
            })).collect::<Vec<_>>(),
            "exponents": self.exponents,
        })
    }

    /// Writes `comparison.md`, `comparison.json`, `periods.csv` and one figure per quantity
    /// (period means of every run, SVG and PNG) into `dir`; returns the files.
    pub fn write(&self, dir: &Path) -> Result<Vec<PathBuf>, String> {
        std::fs::create_dir_all(dir).map_err(|e| format!("{}: {e}", dir.display()))?;
        let mut files = Vec::new();
        for q in &self.quantities {
            let mut fig = Figure {
                title: format!("{}: period means", q.name),
                x_label: "t / T".into(),
                y_label: if q.name == "phi" {
                    "phi".into()
                } else {
                    format!("{} (d)", q.name)
                },
                ..Default::default()
            };
            let mut line = |label: String, v: &[Option<f64>], c: usize, mark: Mark| {
                let pts: Vec<(f64, f64)> = v
                    .iter()
                    .enumerate()
                    .filter_map(|(k, v)| v.map(|v| (k as f64 + 0.5, v)))
                    .collect();
                fig.series.push(Series::new(label, pts, mark, c));
            };
            line(
                format!("reference ({})", self.reference.label),
                &q.candidate.peer,
                0,
                Mark::Line,
            );
            line(
                format!("candidate ({})", self.candidate.label),
                &q.candidate.ours,
                1,
                Mark::Line,
            );
            if let (Some(n), Some(r)) = (&q.noise, &self.noise) {
                line(format!("noise ({})", r.label), &n.ours, 2, Mark::Dashed);
            }
            files.extend(
                fig.save(dir, &format!("compare_{}", q.name))
                    .map_err(|e| format!("{}: {e}", dir.display()))?,
            );
        }
        let mut md =
            format!(
            "# {} against {}\n\nWritten by `grainspread compare`. Period means over {} periods \
             (samples with k <= t/T < k + 1). Reference: `{}`; candidate: `{}`; noise: {}.\n\
             Within the noise: the candidate's mean |relative difference| at most {} times the \
             noise run's; exponents within max({} |noise - reference|, 2 sigma).\n\n",
            self.candidate.label,
            self.reference.label,
            self.periods,
            self.reference.dir.display(),
            self.candidate.dir.display(),
            self.noise
                .as_ref()
                .map_or("none".into(), |n| format!("`{}` ({})", n.dir.display(), n.label)),
            NOISE_FACTOR,
            NOISE_FACTOR
        );
        md.push_str(&self.summary_table());
        md.push_str("\nPeriod by period: `periods.csv`. Figures: ");
        md.push_str(
            &self
                .quantities
                .iter()
                .map(|q| format!("`compare_{}.svg`", q.name))
                .collect::<Vec<_>>()
                .join(", "),
        );
        md.push('\n');
        files.push(write_report(dir, "comparison.md", &md)?);
        files.push(write_report(dir, "periods.csv", &self.period_csv())?);
        let json = serde_json::to_string_pretty(&self.json()).map_err(|e| e.to_string())?;
        files.push(write_report(dir, "comparison.json", &json)?);
        Ok(files)
    }
}
