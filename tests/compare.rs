//! `grainspread compare` (issue 16, item 4) on analysis folders with known period means: the
//! relative differences, the ratio to the noise run, the exponents refitted over the compared
//! periods and the verdicts come out as constructed;
//! bad input exits 2 naming the file.

mod common;

use grainspread::analysis::spreading::spreading_of_run;
use grainspread::validation::compare::{compare_runs, mean_signed, RunAnalysis, NOISE_FACTOR};
use std::path::{Path, PathBuf};
use std::process::Command;

const PERIODS: usize = 40;

/// An analysis folder: 8 samples a period over 40 periods and one at 40 T, W = (100 + 3 max(t/T
/// - 5, 0)^e) f(k), H = (20 - 0.1 t/T) f(k), phi = 0.6 f(k), mu = 0.3 f(k) from 7 T on (none
/// before, as a run measures it only after t0 + 2 T) with f of the period k; the first sample of
/// each period has no phi (left out of the means). analysis.json holds the regimes.
fn folder(root: &Path, name: &str, f: impl Fn(usize) -> f64, e: f64) -> PathBuf {
    let dir = root.join(format!("{name}.analysis"));
    std::fs::create_dir_all(&dir).unwrap();
    let mut csv = String::from("t,t_over_T,H,W,centre,phi,mu\n");
    // Like a run: samples from t = 0 to t = 40 T inclusive (the last opens period 40, not compared).
    for k in 0..=PERIODS {
        for j in 0..if k == PERIODS { 1 } else { 8 } {
            let t = k as f64 + j as f64 / 8.0;
            let phi = if j == 0 {
                String::new()
            } else {
                format!("{}", 0.6 * f(k))
            };
            let mu = if t < 7.0 {
                String::new()
            } else {
                format!("{}", 0.3 * f(k))
            };
            csv += &format!(
                "{},{t},{},{},0,{phi},{mu}\n",
                t * 6.0,
                (20.0 - 0.1 * t) * f(k),
                (100.0 + 3.0 * (t - 5.0).max(0.0).powf(e)) * f(k)
            );
        }
    }
    std::fs::write(dir.join("series.csv"), csv).unwrap();
    let json = format!(
        r#"{{"name": "{name}", "spreading": {{"regimes":
           {{"t0_periods": 5.0, "break_periods": 16.0, "min_periods": 0.5}}}}}}"#
    );
    std::fs::write(dir.join("analysis.json"), json).unwrap();
    dir
}

#[test]
fn the_candidate_is_judged_against_the_noise_of_the_reference() {
    let root = common::temp_dir("compare");
    let reference = folder(&root, "ly10", |_| 1.0, 0.8);
    // A second seed: +-1 % alternating by period (mean |rel| 1 %).
    let noise = folder(
        &root,
        "ly10-seed2",
        |k| if k % 2 == 0 { 1.01 } else { 0.99 },
        0.8,
    );
    // 1.2 % everywhere.
    let near = folder(&root, "ly5", |_| 1.012, 0.8);
    // 3 % everywhere.
    let far = folder(&root, "ly2", |_| 1.03, 0.8);
    let read = |l: &str, d: &Path| RunAnalysis::read(l, d).unwrap();
    let c = compare_runs(
        read("r", &reference),
        read("c", &near),
        vec![read("n", &noise)],
        None,
    );
    assert_eq!(c.periods, PERIODS);
    let names: Vec<&str> = c.quantities.iter().map(|q| q.name).collect();
    assert_eq!(names, ["H", "W", "phi", "mu"]);
    for q in &c.quantities {
        let n = &q.noise[0];
        assert!(
            (n.mean_abs - 0.01).abs() < 1e-9,
            "{}: {}",
            q.name,
            n.mean_abs
        );
        assert!((q.candidate.mean_abs - 0.012).abs() < 1e-9, "{}", q.name);
        assert!((q.ratio.unwrap() - 1.2).abs() < 1e-6);
        assert_eq!(q.within_noise, Some(true), "{}", q.name);
    }
    let c = compare_runs(
        read("r", &reference),
        read("c", &far),
        vec![read("n", &noise)],
        Some(20),
    );
    assert_eq!(c.periods, 20);
    for q in &c.quantities {
        assert_eq!(q.within_noise, Some(false), "{}", q.name);
        assert!((q.ratio.unwrap() - 3.0).abs() < 1e-6, "{}", q.name);
    }
    assert!(3.0 > NOISE_FACTOR && 1.2 < NOISE_FACTOR);
    // A reference written before mu was (no such column): H, W and phi only.
    let before_mu = folder(&root, "before-mu", |_| 1.0, 0.8);
    let csv = std::fs::read_to_string(before_mu.join("series.csv")).unwrap();
    let cut: String = csv
        .lines()
        .map(|l| format!("{}\n", l.rsplit_once(',').unwrap().0))
        .collect();
    std::fs::write(before_mu.join("series.csv"), cut).unwrap();
    let c = compare_runs(read("r", &before_mu), read("c", &near), vec![], None);
    let names: Vec<&str> = c.quantities.iter().map(|q| q.name).collect();
    assert_eq!(names, ["H", "W", "phi"]);
    // Without a noise run there is no verdict.
    let c = compare_runs(read("r", &reference), read("c", &far), vec![], None);
    assert!(c.quantities.iter().all(|q| q.within_noise.is_none()));
    assert!(c.exponents.iter().all(|e| e.within_noise.is_none()));

    // Exponents: clean power laws, the noise seed spreading with 0.82 against 0.80. They are
    // the study's fit of W over the compared periods only (checked against that fit run on
    // the series cut at 30 T), so a shorter candidate is fitted like its reference.
    let exp_ref = folder(&root, "e80", |_| 1.0, 0.80);
    let exp_noise = folder(&root, "e82", |_| 1.0, 0.82);
    let exp_near = folder(&root, "e81", |_| 1.0, 0.81);
    let exp_far = folder(&root, "e95", |_| 1.0, 0.95);
    let with = |cand: &Path| {
        compare_runs(
            read("r", &exp_ref),
            read("c", cand),
            vec![read("n", &exp_noise)],
            Some(30),
        )
    };
    let c = with(&exp_near);
    let r = read("r", &exp_ref);
    let k = r
        .series
        .t_over_period
        .partition_point(|&t| t <= 30.0 + 1e-9);
    let fit = spreading_of_run(
        &r.series.t_over_period[..k],
        &r.series.width[..k],
        r.regimes,
    );
    assert_eq!(
        c.exponents[0].reference.unwrap().value,
        fit.first.unwrap().exponent
    );
    assert_eq!(
        c.exponents[1].reference.unwrap().value,
        fit.second.unwrap().exponent
    );
    let whole = spreading_of_run(&r.series.t_over_period, &r.series.width, r.regimes);
    assert!(whole.second.unwrap().exponent != fit.second.unwrap().exponent);
    assert!(
        c.exponents.iter().all(|e| e.within_noise == Some(true)),
        "{:?}",
        c.exponents
    );
    let c = with(&exp_far);
    assert!(
        c.exponents.iter().all(|e| e.within_noise == Some(false)),
        "{:?}",
        c.exponents
    );

    // The command: table, files, exit 0.
    let bin = env!("CARGO_BIN_EXE_grainspread");
    let out = Command::new(bin)
        .args([
            "--out",
            root.to_str().unwrap(),
            "compare",
            "--name",
            "ly5-vs-ly10",
        ])
        .arg("--reference")
        .arg(&reference)
        .arg("--candidate")
        .arg(&near)
        .arg("--noise")
        .arg(&noise)
        .output()
        .unwrap();
    let text = String::from_utf8_lossy(&out.stdout);
    assert_eq!(
        out.status.code(),
        Some(0),
        "{text}{}",
        String::from_utf8_lossy(&out.stderr)
    );
    assert!(
        text.contains(
            "| W (period means) | 1.20 % / 1.20 % | 1.00 % / 1.00 % | 1.20 | within the noise |"
        ),
        "{text}"
    );
    let dir = root.join("ly5-vs-ly10");
    for f in [
        "comparison.md",
        "comparison.json",
        "periods.csv",
        "compare_W.svg",
        "compare_H.png",
        "compare_phi.svg",
    ] {
        assert!(dir.join(f).is_file(), "missing {f}");
    }
    let csv = std::fs::read_to_string(dir.join("periods.csv")).unwrap();
    assert_eq!(csv.lines().count(), PERIODS + 1);
    let json: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(dir.join("comparison.json")).unwrap())
            .unwrap();
    assert_eq!(json["quantities"][1]["within_noise"], true);

    // Bad input: a folder without analysis.json, too many periods.
    std::fs::remove_file(far.join("analysis.json")).unwrap();
    let run = |cand: &Path, extra: &[&str]| {
        Command::new(bin)
            .args(["--out", root.to_str().unwrap(), "compare"])
            .arg("--reference")
            .arg(&reference)
            .arg("--candidate")
            .arg(cand)
            .args(extra)
            .output()
            .unwrap()
    };
    let out = run(&far, &[]);
    assert_eq!(out.status.code(), Some(2));
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(
        err.contains("--candidate") && err.contains("ly2.analysis/analysis.json"),
        "{err}"
    );
    let out = run(&near, &["--periods", "41"]);
    assert_eq!(out.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&out.stderr).contains("--periods 41"));
}

/// Two noise runs: the noise is the wider one (per quantity the larger mean |relative
/// difference|, per exponent the larger |noise - reference|); the mean signed differences and
/// the W gain are reported beside, as constructed.
#[test]
fn with_two_noise_runs_the_noise_is_the_wider() {
    let root = common::temp_dir("compare-two-noise");
    let reference = folder(&root, "ref", |_| 1.0, 0.8);
    // +-1 % and +-2.5 % alternating by period (mean |rel| 1 % and 2.5 %, mean signed 0).
    let narrow = folder(&root, "s2", |k| if k % 2 == 0 { 1.01 } else { 0.99 }, 0.8);
    let wide = folder(&root, "s3", |k| if k % 2 == 0 { 1.025 } else { 0.975 }, 0.8);
    // 3 % everywhere: outside 1.5 x 1 %, within 1.5 x 2.5 %.
    let far = folder(&root, "far", |_| 1.03, 0.8);
    let read = |l: &str, d: &Path| RunAnalysis::read(l, d).unwrap();
    let one = compare_runs(
        read("r", &reference),
        read("c", &far),
        vec![read("n", &narrow)],
        None,
    );
    let two = compare_runs(
        read("r", &reference),
        read("c", &far),
        vec![read("n", &narrow), read("n3", &wide)],
        None,
    );
    for (a, b) in one.quantities.iter().zip(&two.quantities) {
        assert_eq!(a.within_noise, Some(false), "{}", a.name);
        assert_eq!(b.within_noise, Some(true), "{}", b.name);
        assert_eq!(b.noise.len(), 2);
        assert!((b.noise_bar.unwrap() - 0.025).abs() < 1e-9, "{}", b.name);
        assert!((b.ratio.unwrap() - 1.2).abs() < 1e-6, "{}", b.name);
        assert!(
            (mean_signed(&b.candidate) - 0.03).abs() < 1e-9,
            "{}",
            b.name
        );
        // mu from 7 T on: 33 periods, one more of -2.5 % (odd k) than of +2.5 %.
        let odd = if b.name == "mu" { -0.025 / 33.0 } else { 0.0 };
        assert!((mean_signed(&b.noise[1]) - odd).abs() < 1e-9, "{}", b.name);
    }
    // The order of the noise runs does not matter.
    let swapped = compare_runs(
        read("r", &reference),
        read("c", &far),
        vec![read("n3", &wide), read("n", &narrow)],
        None,
    );
    for (a, b) in swapped.quantities.iter().zip(&two.quantities) {
        assert_eq!((a.ratio, a.within_noise), (b.ratio, b.within_noise));
    }
    // The W gain from 5 T to the last compared period: 3 % more than the reference's.
    let g = two.w_gain.as_ref().unwrap();
    assert_eq!((g.from_period, g.to_period), (5, PERIODS - 1));
    assert!((g.relative(g.candidate) - 0.03).abs() < 1e-9, "{g:?}");
    assert_eq!(g.noise.len(), 2);
    // Exponents: 0.95 against 0.80 is outside 1.5 x 0.02 (noise 0.82) and within 1.5 x 0.12
    // (noise 0.92), the wider of the two.
    let e80 = folder(&root, "e80", |_| 1.0, 0.80);
    let e82 = folder(&root, "e82", |_| 1.0, 0.82);
    let e92 = folder(&root, "e92", |_| 1.0, 0.92);
    let e95 = folder(&root, "e95", |_| 1.0, 0.95);
    let one = compare_runs(
        read("r", &e80),
        read("c", &e95),
        vec![read("n", &e82)],
        Some(30),
    );
    let two = compare_runs(
        read("r", &e80),
        read("c", &e95),
        vec![read("n", &e82), read("n3", &e92)],
        Some(30),
    );
    assert_eq!(
        one.exponents[0].within_noise,
        Some(false),
        "{:?}",
        one.exponents
    );
    assert_eq!(
        two.exponents[0].within_noise,
        Some(true),
        "{:?}",
        two.exponents
    );

    // The command takes --noise twice: both in the table, the ratio to the wider.
    let out = Command::new(env!("CARGO_BIN_EXE_grainspread"))
        .args(["--out", root.to_str().unwrap(), "compare", "--name", "two"])
        .arg("--reference")
        .arg(&reference)
        .arg("--candidate")
        .arg(&far)
        .arg("--noise")
        .arg(&narrow)
        .arg("--noise")
        .arg(&wide)
        .output()
        .unwrap();
    let text = String::from_utf8_lossy(&out.stdout);
    assert_eq!(out.status.code(), Some(0), "{text}");
    assert!(
        text.contains(
            "| W (period means) | 3.00 % / 3.00 % | 1.00 % / 1.00 %; 2.50 % / 2.50 % | 1.20 | within the noise |"
        ),
        "{text}"
    );
    assert!(
        text.contains("| W: mean signed rel. difference | +3.00 % |"),
        "{text}"
    );
    let csv = std::fs::read_to_string(root.join("two/periods.csv")).unwrap();
    assert!(
        csv.lines().next().unwrap().contains("W_noise2_rel"),
        "{csv}"
    );
    let json: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(root.join("two/comparison.json")).unwrap())
            .unwrap();
    assert_eq!(json["noise_runs"], 2);
    assert_eq!(
        json["quantities"][1]["noise_runs_mean_abs_rel"]
            .as_array()
            .unwrap()
            .len(),
        2
    );
}

/// Runs of one scenario in different folders (the chain's Ly 10, Ly 5 and seed-2 runs are all
/// `full_lambda_1_gamma_1.10`) keep their parent folder's name in the table and the legends.
#[test]
fn runs_with_the_same_name_are_told_apart_by_their_folders() {
    let root = common::temp_dir("compare-labels");
    let reference = folder(&root.join("validation-full"), "run", |_| 1.0, 0.8);
    let candidate = folder(&root.join("ly5"), "run", |_| 1.01, 0.8);
    let out = Command::new(env!("CARGO_BIN_EXE_grainspread"))
        .args(["--out", root.to_str().unwrap(), "compare", "--quiet"])
        .arg("--reference")
        .arg(&reference)
        .arg("--candidate")
        .arg(&candidate)
        .output()
        .unwrap();
    let text = String::from_utf8_lossy(&out.stdout);
    assert_eq!(out.status.code(), Some(0), "{text}");
    assert!(
        text.contains("compare: ly5/run against validation-full/run over 40 periods"),
        "{text}"
    );
    let md = std::fs::read_to_string(root.join("comparison/comparison.md")).unwrap();
    assert!(md.contains("# ly5/run against validation-full/run"), "{md}");
}
