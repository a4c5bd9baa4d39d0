//! `grainspread validate --tier peer` (issue 16, item 1): the peer's own settled heap
//! (`validation/peer/quarter/settled-quarter.data.gz`, 11,958 grains, LAMMPS) driven 20 periods at
//! Gamma 1.10 (a = 1, w = 1.05, as the peer's `in.vibrate`) with our defaults, and H and W by the
//! peer's grain-centre rule (`analysis::centre_rule`) on our frames against the peer's
//! `gamma1.10-HW.csv`, period by period.
//!
//! Period means: the samples with k <= t/T < k + 1, k = 0 .. 19 (ours every T/8, the peer's
//! every 0.5 time units, 12 a period). The W gain from 5 T to 18 T is the mean of period 18
//! (18 <= t/T < 19) minus that of period 5. Goals (issue 16): the period means within 3 % on
//! average over the 20 periods, and the W gain within 10 %; the largest single-period
//! difference is reported beside them (the rule's W moves by whole bins when one grain moves).

use crate::analysis::fit::PowerLaw;
use crate::analysis::spreading::{spreading_of_run, Regimes};
use crate::pipeline::run::{run, RunOptions};
use crate::plot::{Figure, Mark, Series};
use crate::scenario;
use crate::validation::checks::{checks_table, write_report, Check, Validation};
pub use crate::validation::series::HwSeries;
use std::fmt::Write as _;
use std::path::{Path, PathBuf};

/// Periods compared (the peer's run).
pub const PERIODS: usize = 20;
/// Goal for the mean relative difference of the period means of W and H.
pub const MEAN_GOAL: f64 = 0.03;
/// Goal for the relative difference of the W gain from 5 T to 18 T.
pub const GAIN_GOAL: f64 = 0.10;
/// The periods whose means give the W gain.
pub const GAIN_FROM: usize = 5;
pub const GAIN_TO: usize = 18;

/// One quantity (H or W) compared period by period.
#[derive(Debug, Clone, PartialEq)]
pub struct Compared {
    pub ours: Vec<Option<f64>>,
    pub peer: Vec<Option<f64>>,
    /// (ours - peer) / peer per period.
    pub relative: Vec<Option<f64>>,
    /// Mean and largest |relative| over the periods both have.
    pub mean_abs: f64,
    pub max_abs: f64,
}

pub fn compare(ours: Vec<Option<f64>>, peer: Vec<Option<f64>>) -> Compared {
    let relative: Vec<Option<f64>> = ours
        .iter()
        .zip(&peer)
        .map(|(o, p)| match (o, p) {
            (Some(o), Some(p)) if *p != 0.0 => Some((o - p) / p),
            _ => None,
        })
        .collect();
    let abs: Vec<f64> = relative.iter().flatten().map(|r| r.abs()).collect();
    Compared {
        mean_abs: if abs.is_empty() {
            f64::NAN
        } else {
            abs.iter().sum::<f64>() / abs.len() as f64
        },
        max_abs: abs.iter().cloned().fold(f64::NAN, f64::max),
        ours,
        peer,
        relative,
    }
}

/// The W gain from period `GAIN_FROM` to period `GAIN_TO` of period means.
pub fn gain(w: &[Option<f64>]) -> Option<f64> {
    Some((*w.get(GAIN_TO)?)? - (*w.get(GAIN_FROM)?)?)
}

fn pct(v: f64) -> String {
    format!("{:+.1} %", 100.0 * v)
}

/// `v` with `digits` decimals, `-` for none (the validation reports' cells).
pub(crate) fn opt(v: Option<f64>, digits: usize) -> String {
    v.map_or("-".into(), |v| format!("{v:.digits$}"))
}

/// Where the tier's files are, under the `validation/` folder `root`.
pub struct PeerFiles {
    pub scenario: PathBuf,
    pub peer_hw: PathBuf,
}

impl PeerFiles {
    pub fn under(root: &Path) -> PeerFiles {
        PeerFiles {
            scenario: root.join("peer/quarter_gamma_1.10.ron"),
            peer_hw: root.join("peer/quarter/gamma1.10-HW.csv"),
        }
    }
}

/// Runs the tier (or with `reuse`, analyses the existing log in `out` again) and compares.
pub fn validate(
    root: &Path,
    out: &Path,
    progress: bool,
    reuse: bool,
    mut log: impl FnMut(&str),
) -> Result<Validation, String> {
    let t0 = std::time::Instant::now();
    let files = PeerFiles::under(root);
    let (s, text) = scenario::load_file(&files.scenario).map_err(|e| e.to_string())?;
    let peer = HwSeries::read(&files.peer_hw, "H", "W")?;
    let mcap = out.join(format!("{}.mcap", s.name));
    let adir = out.join(format!("{}.analysis", s.name));
    let mut written: Vec<PathBuf> = Vec::new();
    if reuse && mcap.exists() {
        log(&format!(
            "validate peer: analysing the existing {}",
            mcap.display()
        ));
        let (_, f) = crate::pipeline::analyze::analyze_log(&mcap, &adir, |_| {})
            .map_err(|e| e.to_string())?;
        written.extend(f);
    } else {
        log(&format!(
            "validate peer: {} from {} ({} periods)",
            s.name,
            files.scenario.display(),
            s.duration_periods
        ));
        let opts = RunOptions {
            progress,
            ..RunOptions::in_dir(out)
        };
        let summary = run(&s, &text, &opts).map_err(|e| e.to_string())?;
        written.extend(summary.files.iter().map(PathBuf::from));
    }
    let series = adir.join("series.csv");
    let centre = HwSeries::read(&series, "H_centre", "W_centre")?;
    let own = HwSeries::read(&series, "H", "W")?;
    let w = compare(
        centre.period_means(&centre.width, PERIODS),
        peer.period_means(&peer.width, PERIODS),
    );
    let h = compare(
        centre.period_means(&centre.height, PERIODS),
        peer.period_means(&peer.height, PERIODS),
    );
    let own_w = own.period_means(&own.width, PERIODS);
    let own_h = own.period_means(&own.height, PERIODS);
    let (g_ours, g_peer, g_own) = (gain(&w.ours), gain(&w.peer), gain(&own_w));
    let g_rel = match (g_ours, g_peer) {
        (Some(o), Some(p)) if p != 0.0 => Some((o - p) / p),
        _ => None,
    };
    // The first regime's exponent m, fitted as the analysis fits it (20 periods: no second).
    let regimes = Regimes {
        t0_periods: s.analysis.t0_periods,
        break_periods: s.analysis.break_periods,
        min_periods: s.analysis.min_periods,
    };
    let m_of = |h: &HwSeries| spreading_of_run(&h.t_over_period, &h.width, regimes).first;
    let (m_ours, m_peer, m_own) = (m_of(&centre), m_of(&peer), m_of(&own));
    let m_text = |m: &Option<PowerLaw>| {
        m.as_ref().map_or("-".into(), |m| {
            format!("{:.3} +/- {:.3}", m.exponent, m.exponent_err)
        })
    };
    let means_check = |what: &str, c: &Compared| Check {
        finding: format!(
            "{what} period means, centre rule: mean |difference| over {PERIODS} periods"
        ),
        study: "peer".into(),
        grainspread: format!(
            "{:.1} % (largest {:.1} %)",
            100.0 * c.mean_abs,
            100.0 * c.max_abs
        ),
        tolerance: format!("<= {:.0} %", 100.0 * MEAN_GOAL),
        pass: c.mean_abs <= MEAN_GOAL,
    };
    let checks = vec![
        means_check("W", &w),
        means_check("H", &h),
        Check {
            finding: format!("W gain from {GAIN_FROM} T to {GAIN_TO} T (period means)"),
            study: format!("peer {} d", opt(g_peer, 1)),
            grainspread: format!("{} d ({})", opt(g_ours, 1), g_rel.map_or("-".into(), pct)),
            tolerance: format!("within {:.0} %", 100.0 * GAIN_GOAL),
            pass: g_rel.is_some_and(|r| r.abs() <= GAIN_GOAL),
        },
    ];
    let table = checks_table(&checks, "peer");
    let mut per = String::from(
        "| period | W ours | W peer | dW | H ours | H peer | dH | W own rule | H own rule |\n\
         |---|---|---|---|---|---|---|---|---|\n",
    );
    let mut csv = String::from("period,W_ours,W_peer,dW_rel,H_ours,H_peer,dH_rel,W_own,H_own\n");
    for k in 0..PERIODS {
        let _ = writeln!(
            per,
            "| {k} | {} | {} | {} | {} | {} | {} | {} | {} |",
            opt(w.ours[k], 2),
            opt(w.peer[k], 2),
            w.relative[k].map_or("-".into(), pct),
            opt(h.ours[k], 2),
            opt(h.peer[k], 2),
            h.relative[k].map_or("-".into(), pct),
            opt(own_w[k], 2),
            opt(own_h[k], 2),
        );
        let c = |v: Option<f64>| v.map_or(String::new(), |v| format!("{v}"));
        let _ = writeln!(
            csv,
            "{k},{},{},{},{},{},{},{},{}",
            c(w.ours[k]),
            c(w.peer[k]),
            c(w.relative[k]),
            c(h.ours[k]),
            c(h.peer[k]),
            c(h.relative[k]),
            c(own_w[k]),
            c(own_h[k]),
        );
    }
    std::fs::create_dir_all(out).map_err(|e| format!("{}: {e}", out.display()))?;
    let points = |s: &HwSeries, v: &[f64]| -> Vec<(f64, f64)> {
        s.t_over_period
            .iter()
            .cloned()
            .zip(v.iter().cloned())
            .collect()
    };
    let means = |v: &[Option<f64>]| -> Vec<(f64, f64)> {
        v.iter()
            .enumerate()
            .filter_map(|(k, m)| m.map(|m| (k as f64 + 0.5, m)))
            .collect()
    };
    for (stem, what, ours, theirs, pm_ours, pm_peer) in [
        (
            "peer_width",
            "contact width W",
            points(&centre, &centre.width),
            points(&peer, &peer.width),
            means(&w.ours),
            means(&w.peer),
        ),
        (
            "peer_height",
            "height H",
            points(&centre, &centre.height),
            points(&peer, &peer.height),
            means(&h.ours),
            means(&h.peer),
        ),
    ] {
        let fig = Figure {
            title: format!("{what} by the peer's centre rule: grainspread and LAMMPS"),
            x_label: "t / T".into(),
            y_label: format!("{what} (d)"),
            series: vec![
                Series::new("grainspread", ours, Mark::Line, 0),
                Series::new("LAMMPS (peer)", theirs, Mark::Line, 1),
                Series::new("grainspread, period means", pm_ours, Mark::Points, 0),
                Series::new("LAMMPS, period means", pm_peer, Mark::Points, 1),
            ],
            ..Default::default()
        };
        written.extend(
            fig.save(out, stem)
                .map_err(|e| format!("{}: {e}", out.display()))?,
        );
    }
    let wall_s = t0.elapsed().as_secs_f64();
    let passed = checks.iter().filter(|c| c.pass).count();
    let md = format!(
        "# grainspread against the peer (LAMMPS) on the peer's heap\n\n\
         {passed} of {} checks pass; wall time {wall_s:.0} s on this machine. Scenario: \
         `{}`; peer: `{}` (its README: `validation/peer/quarter/README.md`). H and W by the \
         peer's grain-centre rule (`src/analysis/centre_rule.rs`) on our T/8 frames; period k \
         holds the samples with k <= t/T < k + 1; the W gain is the mean of period {GAIN_TO} \
         minus that of period {GAIN_FROM}. Our own rule (grain tops, span around the highest \
         bin) is in the last two columns, for comparison: its W gain is {} d.\n\n{table}\n\
         The first regime's exponent m (W - W(t0) ~ (t - t0)^m, t0 = {} T, fitted on period \
         means as the analysis does; 20 periods hold no second regime): ours {} by the centre \
         rule, the peer's {} by the same rule and fit, ours {} by our own rule.\n\n\
         ## Period means\n\n{per}\n![W](peer_width.svg)\n\n![H](peer_height.svg)\n\n\
         Data: `peer.csv`; our series: `{}.analysis/series.csv` (`H_centre`, `W_centre`).\n",
        checks.len(),
        files.scenario.display(),
        files.peer_hw.display(),
        opt(g_own, 1),
        s.analysis.t0_periods,
        m_text(&m_ours),
        m_text(&m_peer),
        m_text(&m_own),
        s.name,
    );
    written.push(write_report(out, "validation.md", &md)?);
    written.push(write_report(out, "peer.csv", &csv)?);
    let json = serde_json::json!({
        "tier": "peer", "wall_s": wall_s, "checks": checks, "passed": passed,
        "w_mean_abs": w.mean_abs, "w_max_abs": w.max_abs,
        "h_mean_abs": h.mean_abs, "h_max_abs": h.max_abs,
        "w_gain_ours": g_ours, "w_gain_peer": g_peer, "w_gain_own_rule": g_own,
        "m_ours": m_ours, "m_peer": m_peer, "m_own_rule": m_own,
    });
    Validation::with_json(out, &json, checks, table, written, wall_s)
}
