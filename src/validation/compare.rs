//! `grainspread compare` (issue 16, item 4): a candidate run set beside a reference run period by
//! period, with the noise of the reference measured by a second realisation of it (another heap
//! seed) against it. The question it answers: does the candidate's approximation (e.g. Ly = 5 d
//! instead of 10 d) move H, W, phi and the spreading exponents by more than two equally valid
//! realisations of the reference differ?
//!
//! Per quantity (H, W, phi, and the basal friction mu where the reference's series has it): the
//! period means (samples with k <= t/T < k + 1), the relative difference (run - reference) /
//! reference per period, its mean and largest |.| over the periods both have. **Within the noise** when the candidate's mean |relative difference| is at most
//! `NOISE_FACTOR` times the noise's: a candidate exactly as far from the reference as a reseeded
//! reference passes with room to spare, and one twice as far does not. Exponents m and n, fitted
//! again on each run's W over the compared periods only (the study's fit, `analysis::spreading`,
//! with the regimes of the run's analysis), so that a 120-period reference and a 40-period
//! candidate are fitted alike: within the noise when |candidate - reference| <=
//! max(`NOISE_FACTOR` |noise - reference|, 2 sigma), sigma the two fits' errors combined.
//!
//! **Several noise runs** (each another realisation of the reference: another seed, velocity
//! noise): the noise is the widest of them, the largest mean |relative difference| per quantity
//! and the largest |noise - reference| per exponent. Each noise run is one draw of the difference
//! chance alone makes; a candidate no farther from the reference than chance has been seen to
//! take it cannot be told from chance. One draw is too narrow a bar: at Gamma 1.10 the seed-3
//! run, judged against the seed-2 run's difference, is 2.89 times it in H
//! (`validation/speed/dt_rule/g1.10/noise-s3/`), so the criterion with one noise run rejects the
//! default step itself. `NOISE_FACTOR` stays for the draws not yet seen.
//!
//! Reported beside the verdicts, never judged: each run's mean signed relative difference (a
//! bias that the mean |.| does not show) and the W gain over the compared periods from
//! [`GAIN_FROM_PERIOD`] T on (a least-squares line through the period means).

use crate::analysis::fit::PowerLaw;
use crate::analysis::spreading::{spreading_of_run, Regimes};
use crate::io::series_csv::{period_means_of, RunSeries};
use crate::plot::{Figure, Mark, Series};
use crate::validation::checks::write_report;
use crate::validation::peer::{compare, line_gain_over, opt, Compared};
use serde::{Deserialize, Serialize};
use std::fmt::Write as _;
use std::path::{Path, PathBuf};

/// How much farther from the reference than the noise a candidate may be and still agree.
pub const NOISE_FACTOR: f64 = 1.5;
/// The first period of the reported W gain (the study's t0 = 5 T, where the spreading's first
/// regime starts).
pub const GAIN_FROM_PERIOD: usize = 5;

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

/// One quantity compared: the candidate and each noise run against the reference.
#[derive(Debug, Clone)]
pub struct Quantity {
    pub name: &'static str,
    pub candidate: Compared,
    /// One per noise run, in the order given.
    pub noise: Vec<Compared>,
    /// The noise: the largest of the noise runs' mean |relative difference| (None without one).
    pub noise_bar: Option<f64>,
    /// candidate's mean |relative difference| / the noise.
    pub ratio: Option<f64>,
    pub within_noise: Option<bool>,
}

/// One exponent compared.
#[derive(Debug, Clone, Serialize)]
pub struct ExponentComparison {
    pub name: &'static str,
    pub reference: Option<Exponent>,
    pub candidate: Option<Exponent>,
    /// One per noise run (None where its fit failed).
    pub noise: Vec<Option<Exponent>>,
    pub within_noise: Option<bool>,
}

/// The W gain over the compared periods, reported and not judged: from [`GAIN_FROM_PERIOD`] to
/// the last compared period, by a least-squares line through the period means (d).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct WGain {
    pub from_period: usize,
    pub to_period: usize,
    pub reference: f64,
    pub candidate: f64,
    /// One per noise run.
    pub noise: Vec<f64>,
}

impl WGain {
    /// (run - reference) / reference of a gain.
    pub fn relative(&self, run: f64) -> f64 {
        (run - self.reference) / self.reference
    }
}

/// The whole comparison.
#[derive(Debug, Clone)]
pub struct Comparison {
    pub reference: RunAnalysis,
    pub candidate: RunAnalysis,
    /// The noise runs (none: no verdicts).
    pub noise: Vec<RunAnalysis>,
    pub periods: usize,
    pub quantities: Vec<Quantity>,
    pub exponents: Vec<ExponentComparison>,
    /// None where the runs cover too few periods or a period mean is missing.
    pub w_gain: Option<WGain>,
}

/// The whole periods every run covers (the shortest run's).
pub fn covered_periods(
    reference: &RunAnalysis,
    candidate: &RunAnalysis,
    noise: &[RunAnalysis],
) -> usize {
    [reference, candidate]
        .into_iter()
        .chain(noise)
        .map(RunAnalysis::periods)
        .min()
        .unwrap_or(0)
}

/// The mean of the relative differences with their sign (NaN without any).
pub fn mean_signed(c: &Compared) -> f64 {
    let v: Vec<f64> = c.relative.iter().flatten().copied().collect();
    if v.is_empty() {
        f64::NAN
    } else {
        v.iter().sum::<f64>() / v.len() as f64
    }
}

/// Compares over `periods` whole periods (None: as many as every run covers).
pub fn compare_runs(
    reference: RunAnalysis,
    candidate: RunAnalysis,
    noise: Vec<RunAnalysis>,
    periods: Option<usize>,
) -> Comparison {
    let periods = periods.unwrap_or_else(|| covered_periods(&reference, &candidate, &noise));
    // mu only where the reference measured it (a series written before mu was has no column).
    let has_mu = reference.series.mu.iter().any(|v| !v.is_nan());
    let quantities = ["H", "W", "phi", "mu"]
        .into_iter()
        .filter(|name| *name != "mu" || has_mu)
        .map(|name| {
            let r = reference.means(name, periods);
            let c = compare(candidate.means(name, periods), r.clone());
            let nz: Vec<Compared> = noise
                .iter()
                .map(|n| compare(n.means(name, periods), r.clone()))
                .collect();
            let noise_bar = nz.iter().map(|n| n.mean_abs).reduce(f64::max);
            let ratio = noise_bar.map(|b| c.mean_abs / b).filter(|v| v.is_finite());
            Quantity {
                name,
                within_noise: ratio.map(|v| v <= NOISE_FACTOR),
                ratio,
                noise_bar,
                candidate: c,
                noise: nz,
            }
        })
        .collect();
    let (er, ec) = (reference.exponents(periods), candidate.exponents(periods));
    let en: Vec<_> = noise.iter().map(|n| n.exponents(periods)).collect();
    let exponents = [
        ("m", er.0, ec.0, en.iter().map(|e| e.0).collect::<Vec<_>>()),
        ("n", er.1, ec.1, en.iter().map(|e| e.1).collect()),
    ]
    .into_iter()
    .map(|(name, r, c, nz)| {
        // The widest noise run's difference; none where any noise run's fit failed.
        let widest = |r: Exponent| {
            nz.iter()
                .map(|n| n.map(|n| (n.value - r.value).abs()))
                .collect::<Option<Vec<f64>>>()
                .and_then(|d| d.into_iter().reduce(f64::max))
        };
        let within_noise = match (r, c) {
            (Some(r), Some(c)) => widest(r).map(|d| {
                let sigma = (r.err.powi(2) + c.err.powi(2)).sqrt();
                (c.value - r.value).abs() <= (NOISE_FACTOR * d).max(2.0 * sigma)
            }),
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
    let gain = |a: &RunAnalysis| {
        (periods > GAIN_FROM_PERIOD + 1)
            .then(|| line_gain_over(&a.means("W", periods), GAIN_FROM_PERIOD, periods - 1))
            .flatten()
    };
    let w_gain = gain(&reference).zip(gain(&candidate)).and_then(|(r, c)| {
        Some(WGain {
            from_period: GAIN_FROM_PERIOD,
            to_period: periods - 1,
            reference: r,
            candidate: c,
            noise: noise.iter().map(gain).collect::<Option<Vec<f64>>>()?,
        })
    });
    Comparison {
        reference,
        candidate,
        noise,
        periods,
        quantities,
        exponents,
        w_gain,
    }
}

fn pct(v: f64) -> String {
    if v.is_finite() {
        format!("{:.2} %", 100.0 * v)
    } else {
        "-".into()
    }
}

fn signed_pct(v: f64) -> String {
    if v.is_finite() {
        format!("{:+.2} %", 100.0 * v)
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
    /// the candidate and of each noise run, the ratio to the noise (the widest noise run) and
    /// the verdict; then the exponents; then what is reported and not judged: each run's mean
    /// signed relative difference and the W gain.
    pub fn summary_table(&self) -> String {
        let mut t = String::from(
            "| quantity | candidate: mean / max rel. difference | noise: mean / max | ratio | verdict |\n\
             |---|---|---|---|---|\n",
        );
        for q in &self.quantities {
            let noise = q
                .noise
                .iter()
                .map(|n| format!("{} / {}", pct(n.mean_abs), pct(n.max_abs)))
                .collect::<Vec<_>>()
                .join("; ");
            let _ = writeln!(
                t,
                "| {} (period means) | {} / {} | {} | {} | {} |",
                q.name,
                pct(q.candidate.mean_abs),
                pct(q.candidate.max_abs),
                if noise.is_empty() { "-".into() } else { noise },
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
            let noise = x
                .noise
                .iter()
                .map(|&n| format!("{} ({})", e(n), diff(n)))
                .collect::<Vec<_>>()
                .join("; ");
            let _ = writeln!(
                t,
                "| exponent {}: reference {} | candidate {} ({}) | noise {} | | {} |",
                x.name,
                e(x.reference),
                e(x.candidate),
                diff(x.candidate),
                if noise.is_empty() { "-".into() } else { noise },
                verdict(x.within_noise)
            );
        }
        t
    }

    /// Reported, not judged (Markdown): each run's mean signed relative difference per quantity
    /// and the W gain over the compared periods.
    pub fn reported_table(&self) -> String {
        let mut t = String::from("| reported (not judged) | candidate | noise |\n|---|---|---|\n");
        for q in &self.quantities {
            let noise: Vec<String> = q.noise.iter().map(|n| signed_pct(mean_signed(n))).collect();
            let _ = writeln!(
                t,
                "| {}: mean signed rel. difference | {} | {} |",
                q.name,
                signed_pct(mean_signed(&q.candidate)),
                if noise.is_empty() {
                    "-".into()
                } else {
                    noise.join("; ")
                }
            );
        }
        if let Some(g) = &self.w_gain {
            let rel = |v: f64| format!("{v:.2} d ({})", signed_pct(g.relative(v)));
            let noise: Vec<String> = g.noise.iter().map(|&v| rel(v)).collect();
            let _ = writeln!(
                t,
                "| W gain {}-{} T (least-squares line; reference {:.2} d) | {} | {} |",
                g.from_period,
                g.to_period,
                g.reference,
                rel(g.candidate),
                if noise.is_empty() {
                    "-".into()
                } else {
                    noise.join("; ")
                }
            );
        }
        t
    }

    /// Period means of every run, one row per period (CSV): per quantity the reference, the
    /// candidate and its relative difference, then each noise run's (`_noise`, `_noise2`, ...).
    pub fn period_csv(&self) -> String {
        let suffix = |j: usize| {
            if j == 0 {
                "noise".to_string()
            } else {
                format!("noise{}", j + 1)
            }
        };
        let mut s = String::from("period");
        for q in &self.quantities {
            let _ = write!(s, ",{0}_reference,{0}_candidate,{0}_candidate_rel", q.name);
            for j in 0..q.noise.len() {
                let _ = write!(s, ",{0}_{1},{0}_{1}_rel", q.name, suffix(j));
            }
        }
        s.push('\n');
        let f = |v: Option<f64>| v.map_or(String::new(), |v| format!("{v}"));
        for k in 0..self.periods {
            let _ = write!(s, "{k}");
            for q in &self.quantities {
                let c = &q.candidate;
                let _ = write!(s, ",{},{},{}", f(c.peer[k]), f(c.ours[k]), f(c.relative[k]));
                for n in &q.noise {
                    let _ = write!(s, ",{},{}", f(n.ours[k]), f(n.relative[k]));
                }
            }
            s.push('\n');
        }
        s
    }

    fn json(&self) -> serde_json::Value {
        let runs = [&self.reference, &self.candidate];
        serde_json::json!({
            "runs": runs.into_iter().chain(&self.noise).map(|r| serde_json::json!({
                "label": r.label, "analysis": r.dir.display().to_string(), "periods": r.periods(),
            })).collect::<Vec<_>>(),
            "noise_runs": self.noise.len(),
            "periods": self.periods,
            "noise_factor": NOISE_FACTOR,
            "quantities": self.quantities.iter().map(|q| serde_json::json!({
                "name": q.name,
                "candidate_mean_abs_rel": q.candidate.mean_abs,
                "candidate_max_abs_rel": q.candidate.max_abs,
                "candidate_mean_rel": mean_signed(&q.candidate),
                "noise_mean_abs_rel": q.noise_bar,
                "noise_runs_mean_abs_rel": q.noise.iter().map(|n| n.mean_abs).collect::<Vec<_>>(),
                "noise_runs_max_abs_rel": q.noise.iter().map(|n| n.max_abs).collect::<Vec<_>>(),
                "noise_runs_mean_rel": q.noise.iter().map(mean_signed).collect::<Vec<_>>(),
                "ratio": q.ratio,
                "within_noise": q.within_noise,
            })).collect::<Vec<_>>(),
            "exponents": self.exponents,
            "w_gain": self.w_gain,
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
            for (j, (n, r)) in q.noise.iter().zip(&self.noise).enumerate() {
                line(format!("noise ({})", r.label), &n.ours, 2 + j, Mark::Dashed);
            }
            files.extend(
                fig.save(dir, &format!("compare_{}", q.name))
                    .map_err(|e| format!("{}: {e}", dir.display()))?,
            );
        }
        let noise = if self.noise.is_empty() {
            "none".to_string()
        } else {
            self.noise
                .iter()
                .map(|n| format!("`{}` ({})", n.dir.display(), n.label))
                .collect::<Vec<_>>()
                .join(", ")
        };
        let mut md = format!(
            "# {} against {}\n\nWritten by `grainspread compare`. Period means over {} periods \
             (samples with k <= t/T < k + 1). Reference: `{}`; candidate: `{}`; noise: {}.\n\
             Within the noise: the candidate's mean |relative difference| at most {} times the \
             noise's (with several noise runs the widest: the largest of their mean |relative \
             difference|); exponents within max({} |noise - reference|, 2 sigma), the widest \
             noise run's difference.\n\n",
            self.candidate.label,
            self.reference.label,
            self.periods,
            self.reference.dir.display(),
            self.candidate.dir.display(),
            noise,
            NOISE_FACTOR,
            NOISE_FACTOR
        );
        md.push_str(&self.summary_table());
        md.push('\n');
        md.push_str(&self.reported_table());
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
