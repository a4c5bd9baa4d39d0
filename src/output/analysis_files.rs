//! Writes an analyzer's results: JSON for scalars and fits, CSV for series, SVG and PNG plots
//! (one figure per file, named after what it shows), all in one folder.

use crate::analysis::analyzer::{Analyzer, Report};
use crate::analysis::fit::poly_eval;
use crate::analysis::shape;
use crate::io::atomic_file::AtomicFile;
use crate::plot::{velocity_map, Figure, Mark, Series};
use std::fmt::Write as _;
use std::io;
use std::path::{Path, PathBuf};

fn opt(v: Option<f64>) -> String {
    v.map_or(String::new(), |x| format!("{x}"))
}

/// The per-frame series as CSV.
pub fn series_csv(a: &Analyzer) -> String {
    let mut s = String::from(
        "t,t_over_T,H,W,centre,phi,shape_index,parabola_rms,ke_trans,ke_rot,ke_period_mean,\
         basal_fx,basal_abs_fx,basal_fz,mu,above_abs_fx,above_fz,mu_plate,H_centre,W_centre,W_body\n",
    );
    for r in &a.rows {
        let b = r.basal;
        let _ = writeln!(
            s,
            "{},{},{},{},{},{},{},{},{},{},{},{},{},{},{},{},{},{},{},{},{}",
            r.t,
            r.t_over_period,
            r.height,
            r.width,
            r.centre,
            opt(r.phi),
            opt(r.shape_index),
            opt(r.parabola_rms),
            r.ke_trans,
            r.ke_rot,
            opt(r.ke_period_mean),
            opt(b.map(|b| b.fx)),
            opt(b.map(|b| b.abs_fx)),
            opt(b.map(|b| b.fz)),
            opt(r.mu),
            opt(b.and_then(|b| b.above).map(|a| a.abs_fx)),
            opt(b.and_then(|b| b.above).map(|a| a.fz)),
            opt(r.mu_plate),
            r.height_centre,
            r.width_centre,
            r.width_body,
        );
    }
    s
}

fn label(t: f64) -> String {
    format!("t = {t:.2} T")
}

fn stem_t(t: f64) -> String {
    format!("{t:.1}").replace('.', "p")
}

/// Writes everything into `dir` (created if needed); returns the files written.
pub fn write(a: &Analyzer, dir: &Path) -> io::Result<(Report, Vec<PathBuf>)> {
    std::fs::create_dir_all(dir)?;
    let report = a.report();
    let mut files = Vec::new();
    let mut put = |name: &str, text: &str| -> io::Result<()> {
        files.push(AtomicFile::write_all(&dir.join(name), text.as_bytes())?);
        Ok(())
    };
    put("series.csv", &series_csv(a))?;
    // Profiles drawn, with their parabolic fits and normalised forms.
    let drawn = a.drawn_profiles();
    let mut prof = String::from("t_over_T,x,z,z_parabola,x_over_W,z_over_H\n");
    for (r, p) in a.drawn_rows(&drawn) {
        let fit = shape::shape(p);
        let zmin = p.z.iter().cloned().fold(f64::INFINITY, f64::min);
        for i in p.span.0..=p.span.1 {
            let x = p.x0 + (i as f64 + 0.5) * p.cell;
            let zf = fit.map_or(String::new(), |f| format!("{}", poly_eval(&f.parabola, x)));
            let _ = writeln!(
                prof,
                "{},{},{},{},{},{}",
                r.t_over_period,
                x,
                p.z[i],
                zf,
                (x - p.centre) / p.width.max(1e-12),
                (p.z[i] - zmin) / p.height.max(1e-12)
            );
        }
    }
    put("profiles.csv", &prof)?;
    for f in &a.fields {
        let mut v = String::from("x,z,vx,vz,speed,samples\n");
        for n in f.nodes() {
            let _ = writeln!(
                v,
                "{},{},{},{},{},{}",
                n.x, n.z, n.vx, n.vz, n.speed, n.samples
            );
        }
        put(
            &format!("velocity_field_{}T.csv", stem_t(f.t_over_period)),
            &v,
        )?;
        let half = a.half_width_at(f.t_over_period);
        let mut vp = String::from("x_over_half_width,x,z,vx,vz,speed\n");
        for &q in &a.options.velocity_profiles_at {
            for n in f.vertical_profile(q * half) {
                let _ = writeln!(vp, "{q},{},{},{},{},{}", n.x, n.z, n.vx, n.vz, n.speed);
            }
        }
        put(
            &format!("velocity_profiles_{}T.csv", stem_t(f.t_over_period)),
            &vp,
        )?;
    }
    let json = serde_json::to_string_pretty(&report).map_err(io::Error::other)?;
    put("analysis.json", &json)?;
    if a.options.plots {
        files.extend(plots(a, &report, dir)?);
    }
    Ok((report, files))
}

fn series_of(
    a: &Analyzer,
    f: impl Fn(&crate::analysis::analyzer::Row) -> Option<f64>,
) -> Vec<(f64, f64)> {
    a.rows
        .iter()
        .filter_map(|r| f(r).map(|v| (r.t_over_period, v)))
        .collect()
}

/// Every figure of the analysis that one run can give, written to `dir` (SVG and PNG).
pub fn plots(a: &Analyzer, rep: &Report, dir: &Path) -> io::Result<Vec<PathBuf>> {
    let mut files = Vec::new();
    for (stem, fig) in figures(a, rep) {
        files.extend(fig.save(dir, &stem)?);
    }
    // The velocity maps: a field coloured by speed with a colour bar (no legend).
    for f in &a.fields {
        files.extend(velocity_map::save(
            f,
            &format!(
                "{}: velocity, t = {} T +/- {} T",
                a.name,
                f.t_over_period,
                a.options.window_periods / 2.0
            ),
            dir,
            &format!("velocity_map_{}T", stem_t(f.t_over_period)),
        )?);
    }
    Ok(files)
}

/// Every figure of the analysis that one run can give, with its file stem.
pub fn figures(a: &Analyzer, rep: &Report) -> Vec<(String, Figure)> {
    let mut files: Vec<(String, Figure)> = Vec::new();
    let drawn = a.drawn_profiles();
    // Profiles with parabolic fits.
    let mut fig = Figure {
        title: format!("{}: profiles z(x) and parabolic fits", a.name),
        x_label: "x (d)".into(),
        y_label: "z (d)".into(),
        ..Default::default()
    };
    let mut norm = Figure {
        title: format!("{}: normalised profiles", a.name),
        x_label: "x / W".into(),
        y_label: "z / H".into(),
        ..Default::default()
    };
    for (c, (r, p)) in a.drawn_rows(&drawn).enumerate() {
        let xs: Vec<f64> = (p.span.0..=p.span.1)
            .map(|i| p.x0 + (i as f64 + 0.5) * p.cell)
            .collect();
        let pts: Vec<(f64, f64)> = xs
            .iter()
            .zip(&p.z[p.span.0..=p.span.1])
            .map(|(&x, &z)| (x, z))
            .collect();
        fig.series
            .push(Series::new(label(r.t_over_period), pts, Mark::Line, c));
        if let Some(s) = shape::shape(p) {
            let fit: Vec<(f64, f64)> = xs.iter().map(|&x| (x, poly_eval(&s.parabola, x))).collect();
            fig.series.push(Series::new("", fit, Mark::Dashed, c));
        }
        norm.series.push(Series::new(
            label(r.t_over_period),
            shape::normalised(p),
            Mark::Points,
            c,
        ));
    }
    let u: Vec<f64> = (0..=100).map(|i| -0.5 + i as f64 / 100.0).collect();
    norm.series.push(Series::new(
        "parabola 1 - (2x)^2",
        u.iter().map(|&x| (x, 1.0 - 4.0 * x * x)).collect(),
        Mark::Line,
        7,
    ));
    norm.series.push(Series::new(
        "triangle 1 - 2|x|",
        u.iter().map(|&x| (x, 1.0 - 2.0 * x.abs())).collect(),
        Mark::Dashed,
        7,
    ));
    files.push(("profiles".into(), fig));
    files.push(("normalised_profiles".into(), norm));
    // H(t), W(t).
    let hw = Figure {
        title: format!("{}: height H and contact width W", a.name),
        x_label: "t / T".into(),
        y_label: "length (d)".into(),
        series: vec![
            Series::new("H", series_of(a, |r| Some(r.height)), Mark::Line, 0),
            Series::new("W", series_of(a, |r| Some(r.width)), Mark::Line, 1),
            Series::new(
                "H, peer's centre rule",
                series_of(a, |r| Some(r.height_centre)),
                Mark::Dashed,
                0,
            ),
            Series::new(
                "W, peer's centre rule",
                series_of(a, |r| Some(r.width_centre)),
                Mark::Dashed,
                1,
            ),
            Series::new(
                format!(
                    "W_body, >= {} d over the minimum (diagnostic)",
                    a.options.body_height
                ),
                a.rows
                    .iter()
                    .map(|r| (r.t_over_period, r.width_body))
                    .collect(),
                Mark::Points,
                2,
            ),
        ],
        ..Default::default()
    };
    files.push(("height_width".into(), hw));
    // Spreading, log-log, with the fitted regimes.
    let sp = &rep.spreading;
    let t0 = sp.regimes.t0_periods;
    let dw: Vec<(f64, f64)> = a
        .rows
        .iter()
        .map(|r| (r.t_over_period - t0, r.width - sp.w0))
        .filter(|p| p.0 > 0.0 && p.1 > 0.0)
        .collect();
    let mut ll = Figure {
        title: format!("{}: spreading W(t) - W(t0), t0 = {t0} T", a.name),
        x_label: "(t - t0) / T".into(),
        y_label: "W - W(t0) (d)".into(),
        log_x: true,
        log_y: true,
        series: vec![Series::new("W - W(t0), T/8 samples", dw, Mark::Points, 0)],
    };
    // The fits are made on the period means (`spreading::period_means`).
    let (tt, ww): (Vec<f64>, Vec<f64>) = a.rows.iter().map(|r| (r.t_over_period, r.width)).unzip();
    let means: Vec<(f64, f64)> = crate::analysis::spreading::period_means(&tt, &ww)
        .into_iter()
        .map(|(t, w)| (t - t0, w - sp.w0))
        .filter(|p| p.0 > 0.0 && p.1 > 0.0)
        .collect();
    ll.series
        .push(Series::new("period means (fitted)", means, Mark::Points, 4));
    let study = crate::analysis::study_exponents::at(rep.gamma, rep.lambda);
    for (c, (name, fit)) in [("m", sp.first), ("n", sp.second)].into_iter().enumerate() {
        if let Some(f) = fit {
            let xs: Vec<f64> = (0..=20)
                .map(|i| f.x_min * (f.x_max / f.x_min).powf(i as f64 / 20.0))
                .collect();
            ll.series.push(Series::new(
                format!(
                    "{name} = {:.3} +/- {:.3} (fit error)",
                    f.exponent, f.exponent_err
                ),
                xs.iter().map(|&x| (x, f.at(x))).collect(),
                Mark::Line,
                c + 1,
            ));
            // The band (`Report::exponent_band`: W(t0) one cell either way, the break at 12 T
            // and 20 T) as the two slopes e -/+ band through the fit's middle, over its window.
            let band = rep
                .exponent_band
                .and_then(|b| if c == 0 { b.m } else { b.n });
            if let Some(b) = band {
                let xm = (f.x_min * f.x_max).sqrt();
                let ym = f.at(xm);
                for (k, e) in [f.exponent - b, f.exponent + b].into_iter().enumerate() {
                    let label = match k {
                        0 => format!(
                            "{name} band {:.3} to {:.3} (W(t0) +/- 1 cell, break 12-20 T)",
                            f.exponent - b,
                            f.exponent + b
                        ),
                        _ => String::new(),
                    };
                    ll.series.push(Series::new(
                        label,
                        xs.iter().map(|&x| (x, ym * (x / xm).powf(e))).collect(),
                        Mark::Dotted,
                        c + 1,
                    ));
                }
            }
            // The study's exponent over the same window, through the middle of ours, so that
            // the two slopes can be compared by eye.
            if let Some((m, n, table)) = study {
                let e = if c == 0 { m } else { n };
                let xm = (f.x_min * f.x_max).sqrt();
                let ym = f.at(xm);
                ll.series.push(Series::new(
                    format!("study {name} = {e:.2} ({table})"),
                    xs.iter().map(|&x| (x, ym * (x / xm).powf(e))).collect(),
                    Mark::Dashed,
                    c + 1,
                ));
            }
        }
    }
    if let Some(b) = sp.automatic {
        ll.series.push(Series::new(
            format!(
                "automatic: {:.3} / {:.3}, break at {:.1} T",
                b.first, b.second, b.x_break
            ),
            vec![],
            Mark::Dashed,
            3,
        ));
    }
    files.push(("spreading_loglog".into(), ll));
    let w3: Vec<(f64, f64)> = a
        .rows
        .iter()
        .map(|r| (r.t_over_period - t0, r.width.powi(3) - sp.w0.powi(3)))
        .filter(|p| p.0 >= 0.0)
        .collect();
    let mut cube = Figure {
        title: format!("{}: W^3 law test", a.name),
        x_label: "(t - t0) / T".into(),
        y_label: "W^3 - W(t0)^3 (d^3)".into(),
        series: vec![Series::new("W^3 - W(t0)^3", w3.clone(), Mark::Points, 0)],
        ..Default::default()
    };
    if let Some(l) = sp.cube_line {
        let x1 = w3.last().map_or(1.0, |p| p.0);
        cube.series.push(Series::new(
            format!("straight line, R^2 = {:.4}", l.r2),
            vec![(0.0, l.at(0.0)), (x1, l.at(x1))],
            Mark::Dashed,
            1,
        ));
    }
    files.push(("w_cubed".into(), cube));
    let phi = Figure {
        title: format!("{}: packing fraction", a.name),
        x_label: "t / T".into(),
        y_label: "phi".into(),
        series: vec![Series::new(
            "phi (planar cuts)",
            series_of(a, |r| r.phi),
            Mark::Line,
            0,
        )],
        ..Default::default()
    };
    files.push(("packing_fraction".into(), phi));
    let mu = Figure {
        title: format!(
            "{}: basal friction mu = <|F_x|> / <F_z> over {} T",
            a.name, a.options.window_periods
        ),
        x_label: "t / T".into(),
        y_label: "mu".into(),
        series: vec![
            Series::new(
                "mu (above the cut plane)",
                series_of(a, |r| r.mu),
                Mark::Line,
                0,
            ),
            Series::new(
                "mu_plate (all grains)",
                series_of(a, |r| r.mu_plate),
                Mark::Line,
                1,
            ),
        ],
        ..Default::default()
    };
    files.push(("basal_friction".into(), mu));
    let ke = Figure {
        title: format!("{}: kinetic energy per grain", a.name),
        x_label: "t / T".into(),
        y_label: "E / grain (m g d)".into(),
        log_y: true,
        series: vec![
            Series::new(
                "total",
                series_of(a, |r| Some(r.ke_trans + r.ke_rot)),
                Mark::Line,
                0,
            ),
            Series::new(
                "translational",
                series_of(a, |r| Some(r.ke_trans)),
                Mark::Line,
                1,
            ),
            Series::new(
                "rotational",
                series_of(a, |r| Some(r.ke_rot)),
                Mark::Line,
                2,
            ),
            Series::new(
                "period mean",
                series_of(a, |r| r.ke_period_mean),
                Mark::Dashed,
                3,
            ),
        ],
        ..Default::default()
    };
    files.push(("kinetic_energy".into(), ke));
    for f in &a.fields {
        let st = stem_t(f.t_over_period);
        let half = a.half_width_at(f.t_over_period);
        let mut vp = Figure {
            title: format!(
                "{}: vertical velocity profiles, t = {} T",
                a.name, f.t_over_period
            ),
            x_label: "velocity (sqrt(g d))".into(),
            y_label: "z (d)".into(),
            ..Default::default()
        };
        for (c, &q) in a.options.velocity_profiles_at.iter().enumerate() {
            let col = f.vertical_profile(q * half);
            vp.series.push(Series::new(
                format!("v_x at x = {q} W/2"),
                col.iter().map(|n| (n.vx, n.z)).collect(),
                Mark::Line,
                c,
            ));
            vp.series.push(Series::new(
                format!("v_z at x = {q} W/2"),
                col.iter().map(|n| (n.vz, n.z)).collect(),
                Mark::Dashed,
                c,
            ));
        }
        files.push((format!("velocity_profiles_{st}T"), vp));
    }
    files
}
