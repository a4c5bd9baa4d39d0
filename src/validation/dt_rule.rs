//! The time step's evidence: what `scripts/dt-rule.sh` measured and kept per Gamma
//! (`validation/speed/dt_rule/g<G>/`), read back and judged by the three criteria of a larger
//! step against the default dt 0.01 over 40 periods from the same heap:
//! (i) touching pair-steps deeper than 0.01 d at most [`DEEP_SHARE_MAX`] of all touching ones;
//! (ii) H, W, phi and the basal friction mu within the noise (`grainspread compare`'s verdict:
//! the candidate's mean |relative difference| of the period means at most 1.5 times the noise,
//! the widest of the noise runs'); (iii) the exponents m and n within their noise. A candidate is
//! accepted when all three hold and it was compared with every noise run kept at its Gamma; a
//! criterion that was not measured (no overlap counts, mu not compared) does not hold. The W
//! gain from 5 T to the last compared period (`compare`'s, a least-squares line through the
//! period means) is reported beside the verdict, not judged.
//!
//! Layout read: `g<G>/compare-dt<DT>x<SUB>/comparison.json` (`compare`'s) and
//! `candidate.summary.json` (the candidate run's summary: overlap counts, cost); the default
//! runs' summaries `g<G>/<name>.summary.json` (the reference `..._s1`, the first noise run
//! `..._s2`) and `g<G>/noise-s<N>/<name>.summary.json` (further noise runs).

use crate::analysis::overlap::{OverlapCounts, OVERLAP_LEVELS};
use crate::scenario::step_rule::{StepRow, StepRule};
use crate::validation::compare::WGain;
use serde_json::Value;
use std::fmt::Write as _;
use std::path::{Path, PathBuf};

/// Criterion (i): the largest share of touching pair-steps deeper than [`DEEP_LEVEL`] d.
pub const DEEP_SHARE_MAX: f64 = 1e-5;
/// The depth of criterion (i), in d: 0.01, the peer's contact has essentially no pair beyond it.
pub const DEEP_LEVEL: f64 = 0.01;
/// The soft CCD distance (d) and contact damping zeta every candidate of `scripts/dt-rule.sh`
/// runs with (its folder names carry only dt and the substeps).
pub const CANDIDATE_SOFT_CCD: f64 = 0.1;
pub const CANDIDATE_CONTACT_DAMPING: f64 = 2.0;
/// The quantities criterion (ii) names.
pub const FIELDS: [&str; 4] = ["H", "W", "phi", "mu"];

/// A run's overlap counts and cost, from its `summary.json`.
#[derive(Debug, Clone, PartialEq)]
pub struct RunFacts {
    pub name: String,
    /// Its touching pair-steps and those deeper than each of [`OVERLAP_LEVELS`].
    pub counts: OverlapCounts,
    pub us_per_grain_step: f64,
    /// Run on every core (a candidate, a further noise run), not on one thread beside another
    /// (the first two default runs).
    pub every_core: bool,
}

impl RunFacts {
    /// The share of criterion (i): touching pair-steps deeper than [`DEEP_LEVEL`].
    pub fn deep_share(&self) -> f64 {
        let level = OVERLAP_LEVELS
            .iter()
            .position(|&l| (l - DEEP_LEVEL).abs() < 1e-12)
            .expect("OVERLAP_LEVELS holds 0.01 d");
        self.counts.percent_above(level) / 100.0
    }

    /// Reads a run's `summary.json`; errors name the file and the missing field.
    pub fn read(path: &Path) -> Result<RunFacts, String> {
        let json = read_json(path)?;
        let counts = serde_json::from_value(json["max_overlap"]["counts"].clone())
            .map_err(|e| format!("{}: max_overlap.counts: {e}", path.display()))?;
        Ok(RunFacts {
            name: json["name"].as_str().unwrap_or("run").to_string(),
            counts,
            us_per_grain_step: json["us_per_grain_step"]
                .as_f64()
                .ok_or_else(|| format!("{}: no us_per_grain_step", path.display()))?,
            every_core: false,
        })
    }
}

/// One quantity's or exponent's verdict from `comparison.json`.
#[derive(Debug, Clone, PartialEq)]
pub struct Verdict {
    pub name: String,
    /// Quantities: the candidate's mean |relative difference| over the noise run's. Exponents:
    /// the candidate's value.
    pub value: Option<f64>,
    pub within_noise: Option<bool>,
}

/// One larger step measured against the default at one Gamma.
#[derive(Debug, Clone, PartialEq)]
pub struct Candidate {
    pub dt: f64,
    pub substeps: u32,
    /// Whole periods compared.
    pub periods: usize,
    pub fields: Vec<Verdict>,
    pub exponents: Vec<Verdict>,
    /// None when the folder has no `candidate.summary.json`.
    pub run: Option<RunFacts>,
    /// The noise runs the comparison took (`comparison.json`'s `noise_runs`; 1 where a
    /// comparison written before several were possible has none).
    pub noise_runs: usize,
    /// The W gain's (run - reference) / reference, reported: the candidate's, then each noise
    /// run's (None where the comparison has no `w_gain`).
    pub w_gain: Option<(f64, Vec<f64>)>,
}

impl Candidate {
    /// The step as the rule holds it.
    pub fn row(&self, gamma: f64) -> StepRow {
        StepRow {
            gamma,
            dt: self.dt,
            substeps: self.substeps,
            soft_ccd: CANDIDATE_SOFT_CCD,
            contact_damping: CANDIDATE_CONTACT_DAMPING,
        }
    }

    /// Criterion (i); None when not measured.
    pub fn overlap_ok(&self) -> Option<bool> {
        self.run.as_ref().map(|r| r.deep_share() <= DEEP_SHARE_MAX)
    }

    /// Criterion (ii): every quantity of [`FIELDS`] compared and within the noise.
    pub fn fields_ok(&self) -> bool {
        all_within(&self.fields, &FIELDS)
    }

    /// Criterion (iii): m and n both within their noise.
    pub fn exponents_ok(&self) -> bool {
        all_within(&self.exponents, &["m", "n"])
    }

    /// All three criteria hold, and over at least 40 periods less the first (39 whole ones).
    pub fn accepted(&self) -> bool {
        self.periods >= MIN_PERIODS
            && self.overlap_ok() == Some(true)
            && self.fields_ok()
            && self.exponents_ok()
    }
}

/// Every one of `names` is among `verdicts` and within the noise.
fn all_within(verdicts: &[Verdict], names: &[&str]) -> bool {
    names.iter().all(|n| {
        verdicts
            .iter()
            .any(|v| v.name == *n && v.within_noise == Some(true))
    })
}

/// The fewest whole periods a comparison must cover: 40 periods, the last one partly sampled.
pub const MIN_PERIODS: usize = 39;

/// What was measured at one Gamma.
#[derive(Debug, Clone, PartialEq)]
pub struct GammaEvidence {
    pub gamma: f64,
    /// The default runs (dt 0.01, 4 substeps): the reference (`..._s1`) and the noise runs.
    pub defaults: Vec<RunFacts>,
    /// Larger steps, by dt then substeps.
    pub candidates: Vec<Candidate>,
}

impl GammaEvidence {
    /// The noise runs kept at this Gamma: the default runs other than the reference.
    pub fn noise_runs(&self) -> usize {
        self.defaults.iter().filter(|d| !is_reference(d)).count()
    }

    /// The candidate's comparison took every noise run kept here.
    pub fn compared_with_all(&self, c: &Candidate) -> bool {
        c.noise_runs >= self.noise_runs()
    }

    /// Accepted by the three criteria, compared with every noise run kept here.
    pub fn accepts(&self, c: &Candidate) -> bool {
        c.accepted() && self.compared_with_all(c)
    }

    /// The fastest accepted step: the largest dt, then the fewest substeps.
    pub fn chosen(&self) -> Option<&Candidate> {
        self.candidates
            .iter()
            .filter(|c| self.accepts(c))
            .max_by(|a, b| {
                a.dt.total_cmp(&b.dt)
                    .then_with(|| b.substeps.cmp(&a.substeps))
            })
    }
}

/// The rule the evidence gives: per Gamma the chosen step, else the default's.
pub fn rule_of(evidence: &[GammaEvidence]) -> StepRule {
    StepRule {
        rows: evidence
            .iter()
            .map(|ev| {
                ev.chosen()
                    .map_or(StepRow::default_at(ev.gamma), |c| c.row(ev.gamma))
            })
            .collect(),
    }
}

/// `scripts/dt-rule.sh` names the reference `..._s1`; every other default run is a noise run.
fn is_reference(d: &RunFacts) -> bool {
    d.name.ends_with("_s1")
}

fn read_json(path: &Path) -> Result<Value, String> {
    let text = std::fs::read_to_string(path).map_err(|e| format!("{}: {e}", path.display()))?;
    serde_json::from_str(&text).map_err(|e| format!("{}: not JSON: {e}", path.display()))
}

/// `dt<DT>x<SUB>` of a comparison folder's name, e.g. `compare-dt0.04x6` -> (0.04, 6).
pub fn step_of_folder(name: &str) -> Option<(f64, u32)> {
    let rest = name.strip_prefix("compare-dt")?;
    let (dt, sub) = rest.split_once('x')?;
    Some((dt.parse().ok()?, sub.parse().ok()?))
}

fn verdicts(json: &Value, key: &str, value: impl Fn(&Value) -> Option<f64>) -> Vec<Verdict> {
    json[key]
        .as_array()
        .map(|a| {
            a.iter()
                .map(|q| Verdict {
                    name: q["name"].as_str().unwrap_or("").to_string(),
                    value: value(q),
                    within_noise: q["within_noise"].as_bool(),
                })
                .collect()
        })
        .unwrap_or_default()
}

fn read_candidate(folder: &Path, dt: f64, substeps: u32) -> Result<Candidate, String> {
    let path = folder.join("comparison.json");
    let json = read_json(&path)?;
    let periods = json["periods"]
        .as_u64()
        .ok_or_else(|| format!("{}: no periods", path.display()))? as usize;
    let summary = folder.join("candidate.summary.json");
    let run = if summary.is_file() {
        Some(RunFacts {
            every_core: true,
            ..RunFacts::read(&summary)?
        })
    } else {
        None
    };
    // Reported only: a comparison without (or with an unreadable) `w_gain` has none.
    let w_gain = serde_json::from_value::<WGain>(json["w_gain"].clone())
        .ok()
        .map(|g| {
            let noise = g.noise.iter().map(|&v| g.relative(v)).collect();
            (g.relative(g.candidate), noise)
        });
    Ok(Candidate {
        dt,
        substeps,
        periods,
        fields: verdicts(&json, "quantities", |q| q["ratio"].as_f64()),
        exponents: verdicts(&json, "exponents", |q| q["candidate"]["value"].as_f64()),
        run,
        noise_runs: json["noise_runs"].as_u64().map_or(1, |n| n as usize),
        w_gain,
    })
}

/// `noise-s<N>`: a further noise run's folder (`scripts/dt-rule.sh --noise-seed N`).
fn is_noise_folder(name: &str) -> bool {
    name.strip_prefix("noise-s")
        .is_some_and(|n| !n.is_empty() && n.bytes().all(|b| b.is_ascii_digit()))
}

fn sorted_entries(dir: &Path) -> Result<Vec<PathBuf>, String> {
    let mut v: Vec<PathBuf> = std::fs::read_dir(dir)
        .map_err(|e| format!("{}: {e}", dir.display()))?
        .filter_map(|e| e.ok().map(|e| e.path()))
        .collect();
    v.sort();
    Ok(v)
}

/// Reads every `g<G>/` folder under `root`, by Gamma.
pub fn read_evidence(root: &Path) -> Result<Vec<GammaEvidence>, String> {
    let mut out = Vec::new();
    for g_dir in sorted_entries(root)? {
        let name = g_dir.file_name().map(|n| n.to_string_lossy().to_string());
        let Some(gamma) = name
            .as_deref()
            .and_then(|n| n.strip_prefix('g'))
            .and_then(|g| g.parse::<f64>().ok())
        else {
            continue;
        };
        if !g_dir.is_dir() {
            continue;
        }
        let mut ev = GammaEvidence {
            gamma,
            defaults: Vec::new(),
            candidates: Vec::new(),
        };
        for p in sorted_entries(&g_dir)? {
            let file = p
                .file_name()
                .map_or(String::new(), |n| n.to_string_lossy().to_string());
            if p.is_dir() {
                if let Some((dt, sub)) = step_of_folder(&file) {
                    ev.candidates.push(read_candidate(&p, dt, sub)?);
                } else if is_noise_folder(&file) {
                    for q in sorted_entries(&p)? {
                        if q.is_file() && q.to_string_lossy().ends_with(".summary.json") {
                            let run = RunFacts::read(&q)?;
                            ev.defaults.push(RunFacts {
                                every_core: true,
                                ..run
                            });
                        }
                    }
                }
            } else if file.ends_with(".summary.json") {
                ev.defaults.push(RunFacts::read(&p)?);
            }
        }
        ev.candidates.sort_by(|a, b| {
            a.dt.total_cmp(&b.dt)
                .then_with(|| a.substeps.cmp(&b.substeps))
        });
        out.push(ev);
    }
    out.sort_by(|a, b| a.gamma.total_cmp(&b.gamma));
    Ok(out)
}

fn share(v: f64) -> String {
    if v == 0.0 {
        "0".into()
    } else {
        format!("{v:.1e}")
    }
}

fn mark(v: Option<bool>) -> &'static str {
    match v {
        Some(true) => "pass",
        Some(false) => "FAIL",
        None => "not measured",
    }
}

/// The evidence table (Markdown): per Gamma the default runs, each candidate with its three
/// criteria, and the step the rule takes there.
pub fn table_md(evidence: &[GammaEvidence]) -> String {
    let mut t = String::from(
        "# The time step against dt 0.01 over 40 periods\n\n\
         Written by `grainspread dt-rule` from the measurements kept here (`scripts/dt-rule.sh`: \
         the Ly 5 heap, 23,500 grains, lambda 1; the default runs at dt 0.01 / 4 substeps: the \
         reference from seed 1, the noise runs from seed 2, 3, ... with velocity noise 1e-4; \
         each candidate with soft CCD 0.1 and contact damping 2). A candidate is accepted when \
         (i) at most 1e-5 of its touching pair-steps are deeper than 0.01 d, (ii) H, W, phi and \
         mu are each within 1.5 times the noise (the ratio shown), and (iii) m and n are within \
         their noise, over at least 39 whole periods, compared with every noise run kept at its \
         Gamma. The noise is the widest of the noise runs: per quantity the largest of their \
         mean |relative difference| of the period means, per exponent the largest |noise - \
         reference| (each noise run is one draw of what chance alone does; one draw is too \
         narrow a bar, see docs/speed.md). The W gain from 5 T to the last compared period \
         (a least-squares line through the period means) against the reference's is reported, \
         not judged: the candidate's, then the noise runs'.\n\n\
         | Gamma | step | periods | (i) deeper than 0.01 d | (ii) H / W / phi / mu, times the noise | (iii) m, n | W gain against the reference (noise runs) | us per grain-step (threads) | verdict |\n\
         |---|---|---|---|---|---|---|---|---|\n",
    );
    for ev in evidence {
        for d in &ev.defaults {
            let role = if is_reference(d) {
                "the reference"
            } else {
                "a noise run"
            };
            let _ = writeln!(
                t,
                "| {:.2} | dt 0.01 / 4 ({}) | | {} | {role} | | | {:.2} ({}) | the default |",
                ev.gamma,
                d.name,
                share(d.deep_share()),
                d.us_per_grain_step,
                if d.every_core {
                    "every core"
                } else {
                    "1, two side by side"
                }
            );
        }
        for c in &ev.candidates {
            let ratio = |f: &str| {
                c.fields
                    .iter()
                    .find(|v| v.name == f)
                    .map_or("-".into(), |v| {
                        let r = v.value.map_or("-".into(), |r| format!("{r:.2}"));
                        if v.within_noise == Some(false) {
                            format!("**{r}**")
                        } else {
                            r
                        }
                    })
            };
            let fields: Vec<String> = FIELDS.iter().map(|f| ratio(f)).collect();
            let exps: Vec<String> = ["m", "n"]
                .iter()
                .map(|f| {
                    c.exponents
                        .iter()
                        .find(|v| v.name == *f)
                        .map_or("-".into(), |v| {
                            v.value.map_or("-".into(), |x| format!("{x:.3}"))
                        })
                })
                .collect();
            let pct = |v: f64| format!("{:+.1} %", 100.0 * v);
            let gain = c.w_gain.as_ref().map_or("-".into(), |(g, noise)| {
                let n: Vec<String> = noise.iter().map(|&v| pct(v)).collect();
                format!("{} ({})", pct(*g), n.join("; "))
            });
            let verdict = if ev.accepts(c) {
                "accepted".to_string()
            } else if c.accepted() {
                format!(
                    "rejected: compared with {} of the {} noise runs",
                    c.noise_runs,
                    ev.noise_runs()
                )
            } else {
                "rejected".to_string()
            };
            let _ = writeln!(
                t,
                "| {:.2} | dt {} / {} | {} | {} ({}) | {} ({}) | {} ({}) | {gain} | {} | {verdict} |",
                ev.gamma,
                c.dt,
                c.substeps,
                if c.periods >= MIN_PERIODS {
                    c.periods.to_string()
                } else {
                    format!("{} (FAIL)", c.periods)
                },
                c.run.as_ref().map_or("-".into(), |r| share(r.deep_share())),
                mark(c.overlap_ok()),
                fields.join(" / "),
                mark(Some(c.fields_ok())),
                exps.join(", "),
                mark(Some(c.exponents_ok())),
                c.run.as_ref().map_or("-".into(), |r| format!(
                    "{:.2} (every core)",
                    r.us_per_grain_step
                )),
            );
        }
    }
    t.push_str(
        "\nThe rule (`scenarios/rules/dt_rule.ron`, taken by a scenario with `solver.dt_rule: true`):\n\n\
         | Gamma | the rule's step |\n|---|---|\n",
    );
    for (ev, row) in evidence.iter().zip(rule_of(evidence).rows) {
        let why = if ev.chosen().is_some() {
            "the fastest accepted"
        } else if ev.candidates.is_empty() {
            "the default: no larger step measured"
        } else {
            "the default: no larger step accepted"
        };
        let _ = writeln!(t, "| {:.2} | {} ({why}) |", ev.gamma, row.label());
    }
    t
}
