//! `grainspread analyze`: every measurement of the study from run logs, printed and written.

use std::path::{Path, PathBuf};
use std::process::ExitCode;

pub fn analyze_cmd(logs: &[PathBuf], out: &Path, progress: bool) -> ExitCode {
    use crate::pipeline::analyze::{across_runs, analyze_log, AnalyzeError};
    let mut reports = Vec::new();
    for log in logs {
        let stem = log
            .file_stem()
            .map_or("log".into(), |s| s.to_string_lossy().to_string());
        let dir = out.join(format!("{stem}.analysis"));
        let bar = crate::output::progress::Progress::new(0, progress);
        bar.stage(&format!("analyze {}", log.display()), 0);
        let result = analyze_log(log, &dir, |n| {
            if n % 8 == 0 {
                bar.update(n as u64, format!("{n} frames"));
            }
        });
        bar.done();
        match result {
            Ok((report, files)) => {
                println!("{}: {} frames analysed", log.display(), report.frames);
                print_report(&report);
                println!("wrote {} files in {}", files.len(), dir.display());
                for f in &files {
                    println!("  {}", f.display());
                }
                reports.push(report);
            }
            Err(AnalyzeError::Log(e)) => {
                eprintln!("error: {e}");
                return ExitCode::from(2);
            }
            Err(e) => {
                eprintln!("error: {e}");
                return ExitCode::from(1);
            }
        }
    }
    if reports.len() > 1 {
        let dir = out.join("across_runs");
        match across_runs(&reports, &dir) {
            Ok((plates, files)) => {
                for g in &plates {
                    let f = |l: Option<crate::analysis::fit::LineFit>| {
                        l.map_or("(needs 3 runs)".to_string(), |l| {
                            format!(
                                "{:.4} + ({:.4} +/- {:.4}) I",
                                l.intercept, l.slope, l.slope_err
                            )
                        })
                    };
                    println!(
                        "lambda = {}: {} runs; mu(I) = {}; phi(I) = {}",
                        g.lambda,
                        g.runs.len(),
                        f(g.mu_of_i),
                        f(g.phi_of_i)
                    );
                }
                println!("wrote {} files in {}", files.len(), dir.display());
            }
            Err(e) => {
                eprintln!("error: cannot write {}: {e}", dir.display());
                return ExitCode::from(1);
            }
        }
    }
    ExitCode::SUCCESS
}

pub fn print_report(r: &crate::analysis::analyzer::Report) {
    let o = |v: Option<f64>| v.map_or("-".to_string(), |v| format!("{v:.3}"));
    if let (Some(a), Some(b)) = (&r.first, &r.last) {
        println!(
            "  H {:.2} -> {:.2} d, W {:.1} -> {:.1} d, phi {} -> {}",
            a.height,
            b.height,
            a.width,
            b.width,
            o(a.phi),
            o(b.phi)
        );
    }
    let sp = &r.spreading;
    let pl = |p: Option<crate::analysis::fit::PowerLaw>| {
        p.map_or("-".to_string(), |p| {
            format!("{:.3} +/- {:.3}", p.exponent, p.exponent_err)
        })
    };
    println!(
        "  m = {}, n = {}, automatic break {}",
        pl(sp.first),
        pl(sp.second),
        sp.automatic.map_or("-".to_string(), |b| format!(
            "{:.1} T ({:.3} / {:.3})",
            b.x_break, b.first, b.second
        ))
    );
    println!(
        "  shape index at 3 T {}, at the end {}; mu plateau {}, max {}",
        o(r.shape_at_3t.map(|s| s.1.shape_index)),
        o(r.shape_last.map(|s| s.1.shape_index)),
        o(r.mu_plateau.map(|p| p.mean)),
        o(r.mu_max)
    );
    let mut fields: Vec<f64> = r.velocity_columns.iter().map(|c| c.t_over_period).collect();
    fields.dedup();
    for t in fields {
        let cols: Vec<_> = r
            .velocity_columns
            .iter()
            .filter(|c| c.t_over_period == t)
            .collect();
        let cells: Vec<String> = cols
            .iter()
            .map(|c| format!("{}: {:.3} / {:.3}", c.x_over_half_width, c.vx, c.vz))
            .collect();
        println!(
            "  depth-mean v_x / v_z at {t} T (lab; droplet drift v_x {:.3}), at x/(W/2) = {}",
            cols[0].drift_vx,
            cells.join(", ")
        );
    }
}
