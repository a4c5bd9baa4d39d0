//! `grainspread validate --tier peer`: common heaps (`peer_cases::HEAPS`: the peer's own settled
//! heap, `validation/peer/quarter/settled-quarter.data.gz`, 11,958 grains; the quick tier's
//! settled heap, `validation/peer/small/settled-small.data.gz`, 1,500 grains) driven by the
//! peer's `in.vibrate` and by us with our defaults, H and W by the peer's grain-centre rule
//! (`analysis::centre_rule`) on our frames against the peer's series, period by period; on the
//! small heap also the exponents m and n.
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

pub use crate::io::series_csv::HwSeries;
use crate::output::gallery::{gallery, svg_stems, Section};
use crate::validation::checks::{checks_table, write_report, Check, Tally, Validation};
use crate::validation::peer_cases::{make_reference, Case, Heap, NOISE};
use std::fmt::Write as _;
use std::path::{Path, PathBuf};

/// Periods compared on the peer's heap (the peer's run; `Heap::periods` of each heap).
pub const PERIODS: usize = crate::validation::peer_cases::HEAPS[0].periods;
/// Goal for the seed-mean exponents m and n on a heap whose periods reach the second regime:
/// the study's own tolerance (validation/reference/study.ron, standard and full tiers), or twice
/// the measured noise where that is larger.
pub const EXPONENT_GOAL: f64 = 0.05;
/// Goal for the mean relative difference of the period means of W and H.
pub const MEAN_GOAL: f64 = 0.03;
/// Goal for the relative difference of the W gain from 5 T to 18 T.
pub const GAIN_GOAL: f64 = 0.10;
/// The periods whose means give the W gain.
pub const GAIN_FROM: usize = 5;
pub const GAIN_TO: usize = 18;
/// The W gain's bar in units of its measured noise (the standard error of the difference).
pub const NOISE_SIGMAS: f64 = 2.0;
pub use crate::io::lammps_run::PEER_RANKS;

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

/// The W gain from period `GAIN_FROM` to `GAIN_TO` of the least-squares line through the period
/// means between them (every one needed): less at the mercy of one period's jump than [`gain`].
pub fn line_gain(w: &[Option<f64>]) -> Option<f64> {
    line_gain_over(w, GAIN_FROM, GAIN_TO)
}

/// The gain from period `from` to `to` (to > from) of the least-squares line through the period
/// means `w[from..=to]` (every one needed; None otherwise).
pub fn line_gain_over(w: &[Option<f64>], from: usize, to: usize) -> Option<f64> {
    if to <= from {
        return None;
    }
    let pts: Option<Vec<(f64, f64)>> = (from..=to)
        .map(|k| w.get(k).copied().flatten().map(|v| (k as f64, v)))
        .collect();
    let pts = pts?;
    let n = pts.len() as f64;
    let (mx, my) = (
        pts.iter().map(|p| p.0).sum::<f64>() / n,
        pts.iter().map(|p| p.1).sum::<f64>() / n,
    );
    let sxy: f64 = pts.iter().map(|p| (p.0 - mx) * (p.1 - my)).sum();
    let sxx: f64 = pts.iter().map(|p| (p.0 - mx).powi(2)).sum();
    Some(sxy / sxx * (to - from) as f64)
}

/// The mean of one side's runs (None without any).
fn side_mean(v: &[f64]) -> Option<f64> {
    (!v.is_empty()).then(|| v.iter().sum::<f64>() / v.len() as f64)
}

/// The noise of the difference of two sides' seed means: each mean's standard error s / sqrt(K)
/// (s the sample standard deviation of its K seeds; |x1 - x2| / 2 for two), the two added in
/// quadrature. None unless both sides have at least two runs.
fn seed_noise(ours: &[f64], peer: &[f64]) -> Option<f64> {
    let (a, b) = (standard_error(ours)?, standard_error(peer)?);
    Some((a * a + b * b).sqrt())
}

/// The standard error of the mean of `v`, s / sqrt(K) (None for fewer than two values).
fn standard_error(v: &[f64]) -> Option<f64> {
    let k = v.len();
    if k < 2 {
        return None;
    }
    let mean = side_mean(v)?;
    let var = v.iter().map(|x| (x - mean).powi(2)).sum::<f64>() / (k - 1) as f64;
    Some((var / k as f64).sqrt())
}

fn pct(v: f64) -> String {
    format!("{:+.1} %", 100.0 * v)
}

/// `v` with `digits` decimals, `-` for none (the validation reports' cells).
pub(crate) fn opt(v: Option<f64>, digits: usize) -> String {
    v.map_or("-".into(), |v| format!("{v:.digits$}"))
}

/// The seed-mean of the first `periods` period means (None where a seed lacks that period).
fn seed_mean(runs: &[Vec<Option<f64>>], periods: usize) -> Vec<Option<f64>> {
    (0..periods)
        .map(|k| {
            let v: Option<Vec<f64>> = runs.iter().map(|r| r.get(k).copied().flatten()).collect();
            v.filter(|v| !v.is_empty())
                .map(|v| v.iter().sum::<f64>() / v.len() as f64)
        })
        .collect()
}

/// One case's series, ours and the peer's.
struct CaseSeries {
    case: Case,
    /// Our run's name (its analysis folder is `<run>.analysis/`).
    run: String,
    /// The run's fit windows (its scenario's analysis section).
    regimes: Regimes,
    ours: HwSeries,
    own: HwSeries,
    peer: HwSeries,
}

/// `validate --tier peer --lammps`: makes the peer's references of the selected cases (LAMMPS
/// on `PEER_RANKS` ranks; their work folders under `out/lammps/`), and reports each one's W gain.
pub fn make_references(
    root: &Path,
    out: &Path,
    only: &[String],
    mut log: impl FnMut(&str),
) -> Result<Validation, String> {
    let t0 = std::time::Instant::now();
    crate::io::lammps_run::lammps_binaries()?;
    let inputs = root.join("peer/lammps");
    let mut table = String::from(
        "| case | LAMMPS loop time (s) | W gain 5 T -> 18 T (d) | reference |\n|---|---|---|---|\n",
    );
    let mut files = Vec::new();
    for c in selected(only) {
        log(&format!(
            "validate peer --lammps: {} (LAMMPS on {PEER_RANKS} ranks)",
            c.label()
        ));
        let loop_s = make_reference(
            &c,
            root,
            &inputs,
            &out.join("lammps").join(c.label()),
            PEER_RANKS,
        )?;
        let r = c.made_reference(root);
        let p = HwSeries::read(&r, "H", "W")?;
        let g = gain(&p.period_means(&p.width, c.heap.periods));
        log(&format!(
            "  {}: {loop_s:.0} s, W gain {} d",
            r.display(),
            opt(g, 1)
        ));
        let _ = writeln!(
            table,
            "| {} | {loop_s:.0} | {} | `{}` |",
            c.label(),
            opt(g, 1),
            r.display()
        );
        files.push(r);
    }
    let wall_s = t0.elapsed().as_secs_f64();
    std::fs::create_dir_all(out).map_err(|e| format!("{}: {e}", out.display()))?;
    files.push(write_report(
        out,
        "references.md",
        &format!("# The peer's references\n\n{table}"),
    )?);
    Ok(Validation {
        checks: Vec::new(),
        table,
        files,
        wall_s,
    })
}

/// The cases whose label begins with one of `only` (all when empty): `gamma1.10` selects both
/// starts at Gamma 1.10 on the peer's heap, `small` every case on the small heap.
fn selected(only: &[String]) -> Vec<Case> {
    Case::all()
        .into_iter()
        .filter(|c| only.is_empty() || only.iter().any(|o| c.label().starts_with(o.as_str())))
        .collect()
}

/// Runs the tier's cases (or with `reuse`, analyses the logs in `out` again where they exist)
/// and compares each Gamma with the peer's references.
pub fn validate(
    root: &Path,
    out: &Path,
    progress: bool,
    reuse: bool,
    only: &[String],
    mut log: impl FnMut(&str),
) -> Result<Validation, String> {
    let t0 = std::time::Instant::now();
    let cases = selected(only);
    if cases.is_empty() {
        return Err(format!(
            "--only {} selects none of the peer tier's cases ({})",
            only.join(","),
            Case::all()
                .iter()
                .map(Case::label)
                .collect::<Vec<_>>()
                .join(", ")
        ));
    }
    for c in &cases {
        let r = c.reference(root);
        if !r.is_file() {
            return Err(format!(
                "the peer's reference {} does not exist: make it with `grainspread validate --tier peer --lammps --only {}` (needs lmp on PATH)",
                r.display(),
                c.label()
            ));
        }
    }
    let mut written: Vec<PathBuf> = Vec::new();
    let mut all: Vec<CaseSeries> = Vec::new();
    for c in cases {
        let (s, text) = c.scenario(root)?;
        let mcap = out.join(format!("{}.mcap", s.name));
        let adir = out.join(format!("{}.analysis", s.name));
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
                c.scenario_path(root).display(),
                s.duration_periods
            ));
            let opts = RunOptions {
                progress,
                ..RunOptions::in_dir(out)
            };
            let summary = run(&s, &text, &opts).map_err(|e| e.to_string())?;
            written.extend(summary.files.iter().map(PathBuf::from));
        }
        let regimes = Regimes {
            t0_periods: s.analysis.t0_periods,
            break_periods: s.analysis.break_periods,
            min_periods: s.analysis.min_periods,
        };
        let series = adir.join("series.csv");
        all.push(CaseSeries {
            ours: HwSeries::read(&series, "H_centre", "W_centre")?,
            own: HwSeries::read(&series, "H", "W")?,
            peer: HwSeries::read(&c.reference(root), "H", "W")?,
            regimes,
            run: s.name.clone(),
            case: c,
        });
    }
    let t0_periods = all[0].regimes.t0_periods;
    std::fs::create_dir_all(out).map_err(|e| format!("{}: {e}", out.display()))?;
    let fits_of = |h: &HwSeries, r: Regimes| {
        let sp = spreading_of_run(&h.t_over_period, &h.width, r);
        (sp.first, sp.second)
    };
    let m_text = |m: &Option<PowerLaw>| {
        m.as_ref().map_or("-".into(), |m| {
            format!("{:.3} +/- {:.3}", m.exponent, m.exponent_err)
        })
    };
    let mut checks = Vec::new();
    let mut runs_table = String::from(
        "| case | W gain ours (d) | W gain peer (d) | W gain, own rule (d) | line gain ours / peer (d) | m ours | m peer | n ours | n peer |\n|---|---|---|---|---|---|---|---|---|\n",
    );
    let mut per = String::new();
    let mut sections: Vec<Section> = Vec::new();
    let mut csv = String::from("case,period,W_ours,W_peer,dW_rel,H_ours,H_peer,dH_rel\n");
    let mut json_gammas = Vec::new();
    let mut groups: Vec<(String, Heap, &str)> = Vec::new();
    for c in &all {
        if !groups.iter().any(|g| g.0 == c.case.group()) {
            groups.push((c.case.group(), c.case.heap, c.case.gamma));
        }
    }
    for (group, heap, g) in groups {
        let of: Vec<&CaseSeries> = all.iter().filter(|c| c.case.group() == group).collect();
        let periods = heap.periods;
        let title = match heap.name {
            "quarter" => format!("Gamma {g}"),
            h => format!("{h} heap, Gamma {g}"),
        };
        let pm = |f: &dyn Fn(&CaseSeries) -> (&HwSeries, bool)| -> Vec<Vec<Option<f64>>> {
            of.iter()
                .map(|c| {
                    let (h, width) = f(c);
                    h.period_means(if width { &h.width } else { &h.height }, periods)
                })
                .collect()
        };
        let (wo, wp) = (pm(&|c| (&c.ours, true)), pm(&|c| (&c.peer, true)));
        let (ho, hp) = (pm(&|c| (&c.ours, false)), pm(&|c| (&c.peer, false)));
        let w = compare(seed_mean(&wo, periods), seed_mean(&wp, periods));
        let h = compare(seed_mean(&ho, periods), seed_mean(&hp, periods));
        let gains = |runs: &[Vec<Option<f64>>]| -> Vec<f64> {
            runs.iter().filter_map(|r| gain(r)).collect()
        };
        let (go, gp) = (gains(&wo), gains(&wp));
        let (g_ours, g_peer) = (side_mean(&go), side_mean(&gp));
        let noise = seed_noise(&go, &gp);
        let (diff, bar) = match (g_ours, g_peer) {
            (Some(o), Some(p)) => (
                Some(o - p),
                Some((GAIN_GOAL * p.abs()).max(NOISE_SIGMAS * noise.unwrap_or(0.0))),
            ),
            _ => (None, None),
        };
        let seeds = of.len();
        let means_check = |what: &str, c: &Compared| {
            Check {
            finding: format!(
                "{title}: {what} period means, centre rule, seeds a side {seeds}: mean |difference| over {periods} periods"
            ),
            study: "peer".into(),
            grainspread: format!("{:.1} % (largest {:.1} %)", 100.0 * c.mean_abs, 100.0 * c.max_abs),
            tolerance: format!("<= {:.0} %", 100.0 * MEAN_GOAL),
            pass: Some(c.mean_abs <= MEAN_GOAL),
        }
        };
        checks.push(means_check("W", &w));
        checks.push(means_check("H", &h));
        checks.push(Check {
            finding: format!(
                "{title}: W gain from {GAIN_FROM} T to {GAIN_TO} T, seeds a side {seeds}"
            ),
            study: format!("peer {} d", opt(g_peer, 1)),
            grainspread: format!(
                "{} d ({} d; seeds: ours {}, peer {})",
                opt(g_ours, 1),
                diff.map_or("-".into(), |d| format!("{d:+.1}")),
                go.iter()
                    .map(|v| format!("{v:.1}"))
                    .collect::<Vec<_>>()
                    .join(", "),
                gp.iter()
                    .map(|v| format!("{v:.1}"))
                    .collect::<Vec<_>>()
                    .join(", ")
            ),
            tolerance: format!(
                "+/- {} d: max({:.0} % of the peer's, {NOISE_SIGMAS:.0} x the noise {} d)",
                opt(bar, 1),
                100.0 * GAIN_GOAL,
                opt(noise, 1)
            ),
            pass: Some(matches!((diff, bar), (Some(d), Some(b)) if d.abs() <= b)),
        });
        let mut ms = Vec::new();
        // Each run's exponents, ours and the peer's: [m ours, m peer, n ours, n peer].
        let mut exps: [Vec<Option<f64>>; 4] = Default::default();
        // The runs in the order of `of`, with their W period means (`wo`, `wp`).
        for (c, (w_ours, w_peer)) in of.iter().zip(wo.iter().zip(&wp)) {
            let (mo, no) = fits_of(&c.ours, c.regimes);
            let (mp, np) = fits_of(&c.peer, c.regimes);
            let own = c.own.period_means(&c.own.width, periods);
            let _ = writeln!(
                runs_table,
                "| {} | {} | {} | {} | {} / {} | {} | {} | {} | {} |",
                c.case.label(),
                opt(gain(w_ours), 1),
                opt(gain(w_peer), 1),
                opt(gain(&own), 1),
                opt(line_gain(w_ours), 1),
                opt(line_gain(w_peer), 1),
                m_text(&mo),
                m_text(&mp),
                m_text(&no),
                m_text(&np)
            );
            for (k, f) in [mo, mp, no, np].iter().enumerate() {
                exps[k].push(f.map(|f| f.exponent));
            }
            ms.push(serde_json::json!({"case": c.case.label(), "m_ours": mo, "m_peer": mp, "n_ours": no, "n_peer": np}));
        }
        if heap.exponents {
            for (name, ours, peer) in [("m", &exps[0], &exps[1]), ("n", &exps[2], &exps[3])] {
                checks.push(exponent_check(&title, name, ours, peer));
            }
        }
        let _ = writeln!(
            per,
            "### {title}\n\n| period | W ours | W peer | dW | H ours | H peer | dH |\n|---|---|---|---|---|---|---|"
        );
        for k in 0..periods {
            let _ = writeln!(
                per,
                "| {k} | {} | {} | {} | {} | {} | {} |",
                opt(w.ours[k], 2),
                opt(w.peer[k], 2),
                w.relative[k].map_or("-".into(), pct),
                opt(h.ours[k], 2),
                opt(h.peer[k], 2),
                h.relative[k].map_or("-".into(), pct),
            );
            let c = |v: Option<f64>| v.map_or(String::new(), |v| format!("{v}"));
            let _ = writeln!(
                csv,
                "{group},{k},{},{},{},{},{},{}",
                c(w.ours[k]),
                c(w.peer[k]),
                c(w.relative[k]),
                c(h.ours[k]),
                c(h.peer[k]),
                c(h.relative[k]),
            );
        }
        let _ = writeln!(
            per,
            "\n![W, {title}](peer_width_{group}.svg)\n\n![H, {title}](peer_height_{group}.svg)\n"
        );
        let drawn = figures(out, &group, &title, &of)?;
        sections.push(Section {
            heading: title.clone(),
            figures: svg_stems(&drawn),
        });
        for c in &of {
            sections.push(Section::of_run(
                format!("{title}: our run {}", c.run),
                out,
                &c.run,
                "",
            ));
        }
        written.extend(drawn);
        json_gammas.push(serde_json::json!({
            "case": group, "heap": heap.name, "gamma": g, "seeds": seeds,
            "w_mean_abs": w.mean_abs, "w_max_abs": w.max_abs,
            "h_mean_abs": h.mean_abs, "h_max_abs": h.max_abs,
            "w_gain_ours": go, "w_gain_peer": gp, "gain_noise": noise, "gain_bar": bar,
            "m": ms,
        }));
    }
    let table = checks_table(&checks, "peer");
    let wall_s = t0.elapsed().as_secs_f64();
    let tally = Tally::of(&checks);
    let md = format!(
        "# grainspread against the peer (LAMMPS) on common heaps\n\n\
         {tally}; wall time {wall_s:.0} s on this machine. Heaps: the peer's \
         own settled heap (11,958 grains, 20 periods; scenarios \
         `validation/peer/quarter_gamma_<Gamma>.ron`, the peer's series \
         `validation/peer/quarter/gamma<Gamma>-s<seed>-HW.csv.gz`) and the quick tier's settled \
         heap (1,500 grains, 32 periods, so that both regimes are inside; \
         `validation/peer/small_gamma_<Gamma>.ron`, `validation/peer/small/`); the peer's series \
         are made by `grainspread validate --tier peer --lammps`. Seed 1 starts from the heap \
         as it is, seed k > 1 from it with every grain's velocity kicked by up to {NOISE} sqrt(g d) \
         (drawn from seed k; the same kicks in both codes). H and W by the peer's grain-centre rule \
         (`src/analysis/centre_rule.rs`) on our T/8 frames and the peer's frames every 0.5 time \
         units; period k holds the samples with k <= t/T < k + 1, and each side's period means \
         are averaged over its seeds before they are compared. The W gain is the mean of period \
         {GAIN_TO} minus that of period {GAIN_FROM}; its noise is the standard error of the \
         difference of the two sides' seed means, sqrt(s_o^2 / K_o + s_p^2 / K_p) with s the \
         sample standard deviation of a side's K seeds (for two seeds \
         sqrt(((o1 - o2)/2)^2 + ((p1 - p2)/2)^2)); the exponents' noise likewise.\n\n\
         {table}\n## Each run\n\nThe exponents m and n (W - W(t0) ~ (t - t0)^m, then ^n, t0 = {} T, \
         fitted on period means as the analysis does; the peer's heap's 20 periods hold no \
         second regime, the small heap's 32 do), by the centre rule on both sides; the W gain by our own rule (grain tops, span around the \
         highest bin) and the gain of the least-squares line through the period means \
         {GAIN_FROM}-{GAIN_TO} (both rules' period means jump when one grain moves) beside it, \
         reported, never counted.\n\n{runs_table}\n## Period means (the seeds' mean)\n\n{per}\n\
         Data: `peer.csv`; our series: `<name>.analysis/series.csv` (`H_centre`, `W_centre`). \
         Every figure, with what to look at: [gallery.md](gallery.md).\n",
        t0_periods,
    );
    written.push(write_report(out, "validation.md", &md)?);
    written.push(write_report(out, "peer.csv", &csv)?);
    written.push(write_report(
        out,
        "gallery.md",
        &gallery("The peer tier", "validation.md", &sections),
    )?);
    let json = serde_json::json!({
        "tier": "peer", "wall_s": wall_s, "checks": checks, "passed": tally.passed, "counted": tally.counted,
        "gammas": json_gammas,
    });
    Validation::with_json(out, &json, checks, table, written, wall_s)
}

/// The check of one exponent's seed mean against the peer's: within max(`EXPONENT_GOAL`,
/// `NOISE_SIGMAS` x the measured noise), the noise from the seeds a side as for the W gain;
/// a run without that fit fails.
fn exponent_check(title: &str, name: &str, ours: &[Option<f64>], peer: &[Option<f64>]) -> Check {
    let all = |v: &[Option<f64>]| -> Option<Vec<f64>> { v.iter().copied().collect() };
    let list = |v: &[Option<f64>]| v.iter().map(|x| opt(*x, 3)).collect::<Vec<_>>().join(", ");
    let (o, p) = (all(ours), all(peer));
    let noise = o
        .as_deref()
        .zip(p.as_deref())
        .and_then(|(o, p)| seed_noise(o, p));
    let bar = EXPONENT_GOAL.max(NOISE_SIGMAS * noise.unwrap_or(0.0));
    let (om, pm) = (
        o.as_deref().and_then(side_mean),
        p.as_deref().and_then(side_mean),
    );
    let diff = om.zip(pm).map(|(a, b)| a - b);
    Check {
        finding: format!(
            "{title}: exponent {name} (centre rule), seeds a side {}",
            ours.len()
        ),
        study: format!("peer {} ({})", opt(pm, 3), list(peer)),
        grainspread: format!(
            "{} ({}; {})",
            opt(om, 3),
            diff.map_or("-".into(), |d| format!("{d:+.3}")),
            list(ours)
        ),
        tolerance: format!(
            "+/- {bar:.3}: max({EXPONENT_GOAL}, {NOISE_SIGMAS:.0} x the noise {})",
            opt(noise, 3)
        ),
        pass: Some(diff.is_some_and(|d| d.abs() <= bar)),
    }
}

/// W and H against t/T of one group of cases (`Case::group`): every seed of both codes.
fn figures(
    out: &Path,
    group: &str,
    title: &str,
    of: &[&CaseSeries],
) -> Result<Vec<PathBuf>, String> {
    let points = |s: &HwSeries, v: &[f64]| -> Vec<(f64, f64)> {
        s.t_over_period
            .iter()
            .cloned()
            .zip(v.iter().cloned())
            .collect()
    };
    let mut files = Vec::new();
    for (stem, what, width) in [
        ("peer_width", "contact width W", true),
        ("peer_height", "height H", false),
    ] {
        let mut series = Vec::new();
        for c in of {
            let pick = |h: &HwSeries| {
                if width {
                    h.width.clone()
                } else {
                    h.height.clone()
                }
            };
            let seed = c.case.seed;
            let mark = match seed {
                1 => Mark::Line,
                2 => Mark::Dashed,
                _ => Mark::Dotted,
            };
            series.push(Series::new(
                format!("grainspread, seed {seed}"),
                points(&c.ours, &pick(&c.ours)),
                mark,
                0,
            ));
            series.push(Series::new(
                format!("LAMMPS (peer), seed {seed}"),
                points(&c.peer, &pick(&c.peer)),
                mark,
                1,
            ));
        }
        let fig = Figure {
            title: format!("{what}, {title}, by the peer's centre rule: grainspread and LAMMPS"),
            x_label: "t / T".into(),
            y_label: format!("{what} (d)"),
            series,
            ..Default::default()
        };
        files.extend(
            fig.save(out, &format!("{stem}_{group}"))
                .map_err(|e| format!("{}: {e}", out.display()))?,
        );
    }
    Ok(files)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_line_gain_is_the_slope_through_the_period_means_times_13_periods() {
        let w: Vec<Option<f64>> = (0..20).map(|k| Some(100.0 + 2.0 * k as f64)).collect();
        assert!((line_gain(&w).unwrap() - 26.0).abs() < 1e-9);
        // One period's jump moves the two-period gain by all of it, the line's by a fraction.
        let mut j = w.clone();
        j[GAIN_TO] = Some(j[GAIN_TO].unwrap() + 10.0);
        assert!((gain(&j).unwrap() - 36.0).abs() < 1e-9);
        let l = line_gain(&j).unwrap();
        assert!(l > 26.0 && l < 30.0, "{l}");
        j[7] = None;
        assert_eq!(line_gain(&j), None);
    }

    #[test]
    fn the_seed_noise_is_the_standard_error_of_each_sides_mean_for_any_number_of_seeds() {
        // Two seeds: |x1 - x2| / 2 a side, as the tier has always used.
        assert!((standard_error(&[1.0, 3.0]).unwrap() - 1.0).abs() < 1e-12);
        // Three: s = 1, s / sqrt(3).
        assert!((standard_error(&[1.0, 2.0, 3.0]).unwrap() - (1.0f64 / 3.0).sqrt()).abs() < 1e-12);
        assert_eq!(standard_error(&[1.0]), None);
        let n = seed_noise(&[1.0, 3.0], &[1.0, 2.0, 3.0]).unwrap();
        assert!((n - (1.0f64 + 1.0 / 3.0).sqrt()).abs() < 1e-12, "{n}");
        assert_eq!(seed_noise(&[1.0], &[1.0, 2.0]), None);
    }

    #[test]
    fn an_exponent_passes_within_the_goal_or_twice_the_noise_and_fails_outside_or_unfitted() {
        let c = exponent_check(
            "t",
            "m",
            &[Some(0.80), Some(0.84)],
            &[Some(0.82), Some(0.86)],
        );
        // Difference -0.02; noise sqrt(0.02^2 + 0.02^2) = 0.028, bar max(0.05, 0.057).
        assert!(
            c.pass == Some(true) && c.tolerance.starts_with("+/- 0.057"),
            "{c:?}"
        );
        let c = exponent_check(
            "t",
            "n",
            &[Some(0.40), Some(0.41)],
            &[Some(0.47), Some(0.47)],
        );
        // Difference -0.065 against the bar 0.05 (noise 0.005).
        assert!(
            c.pass == Some(false) && c.tolerance.starts_with("+/- 0.050"),
            "{c:?}"
        );
        let c = exponent_check("t", "n", &[None, Some(0.41)], &[Some(0.47), Some(0.47)]);
        assert!(c.pass == Some(false), "{c:?}");
    }

    #[test]
    fn the_cases_cover_both_heaps_and_select_by_the_start_of_their_names() {
        let labels: Vec<String> = Case::all().iter().map(Case::label).collect();
        assert_eq!(labels.len(), 9);
        assert_eq!(labels[0], "gamma0.62-s1");
        assert_eq!(labels[4], "gamma1.10-s3");
        assert_eq!(labels[8], "small-gamma1.10-s2");
        let l = |o: &str| -> Vec<String> {
            selected(&[o.to_string()]).iter().map(Case::label).collect()
        };
        assert_eq!(
            l("gamma1.10"),
            ["gamma1.10-s1", "gamma1.10-s2", "gamma1.10-s3"]
        );
        assert_eq!(l("small"), ["small-gamma1.10-s1", "small-gamma1.10-s2"]);
        let root = Path::new("v");
        let c = &selected(&["small-gamma1.10-s2".into()])[0];
        assert_eq!(
            c.scenario_path(root),
            root.join("peer/small_gamma_1.10.ron")
        );
        assert_eq!(
            c.made_reference(root),
            root.join("peer/small/gamma1.10-s2-HW.csv.gz")
        );
        let q = &selected(&["gamma2.47-s1".into()])[0];
        assert_eq!(
            q.made_reference(root),
            root.join("peer/quarter/gamma2.47-s1-HW.csv.gz")
        );
    }
}
