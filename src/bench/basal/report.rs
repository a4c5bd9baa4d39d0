//! The table and figures of `bench-basal`: per case (layers x Gamma), each quantity of both
//! codes (mean over the seeds and the seeds' spread), the difference, the tolerance
//! max(5 % of the peer's, the peer's seed-to-seed difference) and pass or fail.

use super::stats::{Summary, PHASES};
use super::Run;
use crate::plot::{Figure, Mark, Series};
use std::fmt::Write as _;
use std::path::{Path, PathBuf};

/// The relative part of the tolerance (the goal).
pub const RELATIVE_TOLERANCE: f64 = 0.05;

/// The compared quantities: name, unit, value.
type Quantity = (&'static str, &'static str, fn(&Summary) -> f64);

/// The quantities counted as pass or fail.
pub const COMPARED: [Quantity; 7] = [
    (
        "bottom layer slip, rms of <v_x - v_plate>",
        "sqrt(g d)",
        |s| s.slip_rms,
    ),
    (
        "grain/plate contacts sliding (friction >= 0.99 of its cap)",
        "share",
        |s| s.sliding,
    ),
    (
        "friction mobilised at the plate, <|F_t|/(mu_p F_n)>",
        "",
        |s| s.mobilised,
    ),
    ("basal friction mu = <|F_x|>/<F_z>", "", |s| s.mu_plate),
    ("KE per grain, translational", "m g d", |s| s.ke_t),
    ("KE per grain, rotational", "m g d", |s| s.ke_r),
    ("granular temperature, column mean", "g d", |s| s.tg),
];

/// Reported only (never counted): what explains a difference.
pub const REPORTED: [Quantity; 3] = [
    (
        "grain/plate contacts above Coulomb (|F_t| > 1.01 mu_p F_n)",
        "share",
        |s| s.above_coulomb,
    ),
    (
        "grain/plate pairs new this step (ours only)",
        "share",
        |s| s.new_pairs,
    ),
    (
        "grain/plate contacts with the hook's raised cap (ours only)",
        "share",
        |s| s.raised_cap,
    ),
];

/// One row of the comparison.
#[derive(Debug, Clone, serde::Serialize)]
pub struct Row {
    pub layers: u32,
    pub gamma: f64,
    pub quantity: String,
    pub peer: f64,
    pub peer_spread: f64,
    pub ours: f64,
    pub ours_spread: f64,
    /// ours / peer - 1.
    pub diff: f64,
    /// Absolute tolerance.
    pub tolerance: f64,
    /// None for reported rows.
    pub pass: Option<bool>,
}

fn seeds<'a>(runs: &'a [Run], code: &str, layers: u32, gamma: f64) -> Vec<&'a Run> {
    runs.iter()
        .filter(|r| r.code == code && r.layers == layers && (r.gamma - gamma).abs() < 1e-9)
        .collect()
}

fn mean_spread(v: &[f64]) -> (f64, f64) {
    let n = v.len().max(1) as f64;
    let mean = v.iter().sum::<f64>() / n;
    let lo = v.iter().cloned().fold(f64::INFINITY, f64::min);
    let hi = v.iter().cloned().fold(f64::NEG_INFINITY, f64::max);
    (mean, if v.len() > 1 { hi - lo } else { f64::NAN })
}

/// Every row, in case order.
pub fn rows(runs: &[Run]) -> Vec<Row> {
    let mut cases: Vec<(u32, f64)> = Vec::new();
    for r in runs.iter().filter(|r| r.code == "ours") {
        if !cases
            .iter()
            .any(|c| c.0 == r.layers && (c.1 - r.gamma).abs() < 1e-9)
        {
            cases.push((r.layers, r.gamma));
        }
    }
    let mut out = Vec::new();
    for (layers, gamma) in cases {
        let (o, p) = (
            seeds(runs, "ours", layers, gamma),
            seeds(runs, "peer", layers, gamma),
        );
        if p.is_empty() {
            continue;
        }
        for (k, (name, _, f)) in COMPARED.iter().chain(REPORTED.iter()).enumerate() {
            let (om, os) = mean_spread(&o.iter().map(|r| f(&r.summary)).collect::<Vec<_>>());
            let (pm, ps) = mean_spread(&p.iter().map(|r| f(&r.summary)).collect::<Vec<_>>());
            let tol = (RELATIVE_TOLERANCE * pm.abs()).max(if ps.is_finite() { ps } else { 0.0 });
            let counted = k < COMPARED.len();
            out.push(Row {
                layers,
                gamma,
                quantity: name.to_string(),
                peer: pm,
                peer_spread: ps,
                ours: om,
                ours_spread: os,
                diff: om / pm - 1.0,
                tolerance: tol,
                pass: counted.then(|| (om - pm).abs() <= tol),
            });
        }
    }
    out
}

fn num(v: f64) -> String {
    if !v.is_finite() {
        "-".into()
    } else if v != 0.0 && (v.abs() < 1e-3 || v.abs() >= 1e4) {
        format!("{v:.3e}")
    } else {
        format!("{v:.4}")
    }
}

/// The Markdown report; `command` is the command line that made it.
pub fn markdown(runs: &[Run], rows: &[Row], command: &str, setup: &str) -> String {
    let mut s = String::new();
    let counted: Vec<&Row> = rows.iter().filter(|r| r.pass.is_some()).collect();
    let passed = counted.iter().filter(|r| r.pass == Some(true)).count();
    let _ = writeln!(
        s,
        "# The plate contact, isolated: grains on the vibrated plate against the peer\n"
    );
    let _ = writeln!(s, "Made by `{command}`.\n");
    let _ = writeln!(s, "{setup}\n");
    let _ = writeln!(
        s,
        "**{passed} of {} compared quantities pass** (ours within max({:.0} % of the peer's, the peer's \
         seed-to-seed difference) of the peer's, both as the mean over their seeds). Rows marked \
         *reported* are never counted.\n",
        counted.len(),
        RELATIVE_TOLERANCE * 100.0
    );
    let _ = writeln!(
        s,
        "| layers | Gamma | quantity | peer (seed spread) | ours (seed spread) | ours/peer - 1 | tolerance | verdict |\n|---|---|---|---|---|---|---|---|"
    );
    for r in rows {
        let _ = writeln!(
            s,
            "| {} | {:.2} | {} | {} ({}) | {} ({}) | {:+.1} % | {} | {} |",
            r.layers,
            r.gamma,
            r.quantity,
            num(r.peer),
            num(r.peer_spread),
            num(r.ours),
            num(r.ours_spread),
            r.diff * 100.0,
            if r.pass.is_some() {
                num(r.tolerance)
            } else {
                "-".into()
            },
            match r.pass {
                Some(true) => "pass",
                Some(false) => "**fail**",
                None => "reported",
            }
        );
    }
    let _ = writeln!(s, "\n## Runs\n\n| code | layers | Gamma | seed | grains | wall (s) |\n|---|---|---|---|---|---|");
    for r in runs {
        let _ = writeln!(
            s,
            "| {} | {} | {:.2} | {} | {} | {:.0} |",
            r.code, r.layers, r.gamma, r.seed, r.grains, r.wall_s
        );
    }
    s
}

/// A per-bin series as (phase t/T, value) over one closed period (bin 0 again at t/T = 1).
fn over_phase(v: &[f64]) -> Vec<(f64, f64)> {
    (0..=PHASES)
        .map(|k| (k as f64 / PHASES as f64, v[k % PHASES]))
        .collect()
}

/// The figures, per layer count: slip, sliding share and <F_x>/<F_z> against the phase, and
/// the granular temperature against height; peer solid, ours dashed, one colour per Gamma.
pub fn plots(runs: &[Run], dir: &Path, stem_prefix: &str) -> std::io::Result<Vec<PathBuf>> {
    let mut files = Vec::new();
    let mut layers: Vec<u32> = runs.iter().map(|r| r.layers).collect();
    layers.sort();
    layers.dedup();
    let mut gammas: Vec<f64> = runs.iter().map(|r| r.gamma).collect();
    gammas.sort_by(f64::total_cmp);
    gammas.dedup();
    type Curve = fn(&Summary) -> Vec<(f64, f64)>;
    let kinds: [(&str, &str, &str, Curve); 4] = [
        (
            "slip",
            "bottom layer <v_x - v_plate> (sqrt(g d))",
            "phase t/T",
            |s| over_phase(&s.slip),
        ),
        (
            "sliding",
            "share of grain/plate contacts sliding",
            "phase t/T",
            |s| over_phase(&s.sliding_phase),
        ),
        (
            "friction",
            "<F_x> / <F_z> of the plate's force",
            "phase t/T",
            |s| over_phase(&s.mu_phase),
        ),
        (
            "temperature",
            "height z (d)",
            "granular temperature T_g (g d)",
            |s| {
                s.tg_profile
                    .iter()
                    .filter(|p| p.2 >= 50)
                    .map(|p| (p.1, p.0))
                    .collect()
            },
        ),
    ];
    for &l in &layers {
        for (stem, y_label, x_label, curve) in &kinds {
            let mut fig = Figure {
                title: format!("{l} layers: {stem} (peer solid, ours dashed; mean of the seeds)"),
                x_label: x_label.to_string(),
                y_label: y_label.to_string(),
                ..Default::default()
            };
            for (gi, &g) in gammas.iter().enumerate() {
                for (code, mark) in [("peer", Mark::Line), ("ours", Mark::Dashed)] {
                    let rs = seeds(runs, code, l, g);
                    if rs.is_empty() {
                        continue;
                    }
                    let curves: Vec<Vec<(f64, f64)>> =
                        rs.iter().map(|r| curve(&r.summary)).collect();
                    let n = curves.iter().map(|c| c.len()).min().unwrap_or(0);
                    let pts = (0..n)
                        .map(|k| {
                            let x =
                                curves.iter().map(|c| c[k].0).sum::<f64>() / curves.len() as f64;
                            let y =
                                curves.iter().map(|c| c[k].1).sum::<f64>() / curves.len() as f64;
                            (x, y)
                        })
                        .collect();
                    fig.series
                        .push(Series::new(format!("{code} Gamma {g:.2}"), pts, mark, gi));
                }
            }
            files.extend(fig.save(dir, &format!("{stem_prefix}_{l}layers_{stem}"))?);
        }
    }
    Ok(files)
}
