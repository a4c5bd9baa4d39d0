//! The spreading fits `validate` relies on (issue 7): period means of W against single T/8
//! samples, on a synthetic droplet whose W sloshes with the drive and moves in whole profile
//! cells, as the reduced heaps of the validation tiers do.

use grainspread::analysis::spreading::{period_means, spreading, spreading_of_run, Regimes};

fn regimes() -> Regimes {
    Regimes {
        t0_periods: 5.0,
        break_periods: 16.0,
        min_periods: 0.5,
    }
}

/// W(t) = 55 + 3 tau^0.8 up to tau = 16, then continuous with exponent 0.45 (tau = t/T - t0),
/// before t0 a linear rise from 42; plus a sloshing +-2.4 d at the drive frequency, rounded to
/// profile cells of 1.2 d; sampled every T/8 for 30 periods.
fn synthetic() -> (Vec<f64>, Vec<f64>) {
    let (m, n) = (0.8f64, 0.45f64);
    let a = 3.0;
    let b = a * 16f64.powf(m) / 16f64.powf(n);
    let mut t = Vec::new();
    let mut w = Vec::new();
    for k in 0..=240 {
        let tt = k as f64 / 8.0;
        let tau = tt - 5.0;
        let smooth = if tau <= 0.0 {
            42.0 + 13.0 * tt / 5.0
        } else if tau <= 16.0 {
            55.0 + a * tau.powf(m)
        } else {
            55.0 + b * tau.powf(n)
        };
        let slosh = 2.4 * (2.0 * std::f64::consts::PI * tt + 1.0).sin();
        t.push(tt);
        w.push(((smooth + slosh) / 1.2).round() * 1.2);
    }
    (t, w)
}

#[test]
fn period_means_average_each_period() {
    let t: Vec<f64> = (0..=16).map(|k| k as f64 / 8.0).collect();
    let v: Vec<f64> = t
        .iter()
        .map(|&x| if x <= 1.0 { 1.0 } else { 3.0 })
        .collect();
    let m = period_means(&t, &v);
    assert_eq!(m.len(), 2);
    assert_eq!(m[0], (0.5, 1.0));
    assert_eq!(m[1], (1.5, 3.0));
}

#[test]
fn period_means_recover_both_exponents_where_single_samples_do_not() {
    let (t, w) = synthetic();
    let fitted = spreading_of_run(&t, &w, regimes());
    let (m, n) = (
        fitted.first.unwrap().exponent,
        fitted.second.unwrap().exponent,
    );
    println!(
        "period means: m = {m:.3}, n = {n:.3}, W(t0) = {:.2}",
        fitted.w0
    );
    assert!((m - 0.8).abs() < 0.05, "m = {m}");
    assert!((n - 0.45).abs() < 0.05, "n = {n}");
    assert!((fitted.w0 - 55.0).abs() < 1.0, "W(t0) = {}", fitted.w0);
    // The same data fitted sample by sample: W(t0) is one sloshing sample and m is far off.
    let raw = spreading(&t, &w, regimes());
    let m_raw = raw.first.unwrap().exponent;
    println!("single samples: m = {m_raw:.3}, W(t0) = {:.2}", raw.w0);
    assert!((m_raw - 0.8).abs() > 0.1, "m from single samples = {m_raw}");
}

/// The band of m and n: near zero on an exact power law whose W(t0) is exact (every window gives
/// nearly the same exponent), and on a broken law it is the largest move over the variants (W(t0) one cell
/// either way, the break at 12 T and 20 T), each computed here again by hand.
#[test]
fn the_exponent_band_is_the_largest_move_over_the_fit_variants() {
    use grainspread::analysis::fit::power_law;
    use grainspread::analysis::spreading::{exponent_band, interpolate, BREAK_VARIANTS};
    let t: Vec<f64> = (0..=400).map(|k| k as f64 / 8.0).collect();
    let pure: Vec<f64> = t
        .iter()
        .map(|&t| 55.0 + 3.0 * (t - 5.0).max(0.0).powf(0.7))
        .collect();
    let b = exponent_band(&t, &pure, &spreading_of_run(&t, &pure, regimes()), 0.0);
    // Period means sit 1/16 T from their periods' middles, which bends the law near t0: the
    // windows then differ by about 0.02 in m (measured 0.021), not by nothing.
    assert!(b.m.unwrap() < 0.03 && b.n.unwrap() < 0.01, "{b:?}");
    // One cell in W(t0) moves m far more than that.
    let cell = exponent_band(&t, &pure, &spreading_of_run(&t, &pure, regimes()), 1.2);
    assert!(
        cell.m.unwrap() > 3.0 * b.m.unwrap(),
        "{cell:?} against {b:?}"
    );
    let (t, w) = synthetic();
    let b = exponent_band(&t, &w, &spreading_of_run(&t, &w, regimes()), 1.2);
    let (pt, pw): (Vec<f64>, Vec<f64>) = period_means(&t, &w).into_iter().unzip();
    let central = spreading(&pt, &pw, regimes());
    let (m0, n0) = (
        central.first.unwrap().exponent,
        central.second.unwrap().exponent,
    );
    let mut moves_m: Vec<f64> = Vec::new();
    let mut moves_n: Vec<f64> = Vec::new();
    // W(t0) moved by one cell: the power laws of W - (W(t0) +/- 1.2) over the same windows.
    let w0 = interpolate(&pt, &pw, 5.0).unwrap();
    let tau: Vec<f64> = pt.iter().map(|t| t - 5.0).collect();
    for dw in [-1.2, 1.2] {
        let y: Vec<f64> = pw.iter().map(|v| v - (w0 + dw)).collect();
        let m = power_law(&tau, &y, 0.5, 16.0).unwrap().exponent;
        let n = power_law(&tau, &y, 16.0 + 1e-9, f64::INFINITY)
            .unwrap()
            .exponent;
        moves_m.push((m - m0).abs());
        moves_n.push((n - n0).abs());
    }
    for f in BREAK_VARIANTS {
        let r = Regimes {
            break_periods: 16.0 * f,
            ..regimes()
        };
        let s = spreading(&pt, &pw, r);
        moves_m.push((s.first.unwrap().exponent - m0).abs());
        moves_n.push((s.second.unwrap().exponent - n0).abs());
    }
    let max = |v: &[f64]| v.iter().cloned().fold(0.0, f64::max);
    assert!(
        (b.m.unwrap() - max(&moves_m)).abs() < 1e-12,
        "{b:?} {moves_m:?}"
    );
    assert!(
        (b.n.unwrap() - max(&moves_n)).abs() < 1e-12,
        "{b:?} {moves_n:?}"
    );
    // The break at 20 T puts n's points into m's window: the band is wider than the fit error.
    assert!(b.m.unwrap() > central.first.unwrap().exponent_err, "{b:?}");
}

/// A second seed of the same scene widens the band to the seeds' difference where that is the
/// larger, and leaves it where the run's own band is; alone, the band is the run's own.
#[test]
fn a_second_seed_folds_its_difference_into_the_band() {
    use grainspread::analysis::spreading::{exponent_band, fold_seeds};
    let t: Vec<f64> = (0..=400).map(|k| k as f64 / 8.0).collect();
    let law = |m: f64| -> Vec<f64> {
        t.iter()
            .map(|&t| 55.0 + 3.0 * (t - 5.0).max(0.0).powf(m))
            .collect()
    };
    let (w1, w2) = (law(0.7), law(0.8));
    let (s1, s2) = (
        spreading_of_run(&t, &w1, regimes()),
        spreading_of_run(&t, &w2, regimes()),
    );
    let own = exponent_band(&t, &w1, &s1, 0.0);
    assert_eq!(fold_seeds(Some(own), &s1, &[]), Some(own));
    let folded = fold_seeds(Some(own), &s1, &[&s2]).unwrap();
    let dm = (s1.first.unwrap().exponent - s2.first.unwrap().exponent).abs();
    let dn = (s1.second.unwrap().exponent - s2.second.unwrap().exponent).abs();
    // The two laws differ by 0.1 in m (fitted: about that), far more than one run's band.
    assert!(dm > 0.08 && own.m.unwrap() < 0.03, "{dm} {own:?}");
    assert_eq!(folded.m, Some(dm.max(own.m.unwrap())));
    assert_eq!(folded.n, Some(dn.max(own.n.unwrap())));
    // Without a band of its own (no profile), the seeds alone make it.
    assert_eq!(fold_seeds(None, &s1, &[&s2]).unwrap().m, Some(dm));
}
