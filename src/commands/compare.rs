//! `grainspread compare`: a candidate run beside a reference run, with a second realisation of
//! the reference (or several) for the noise (`validation::compare`), printed and written.

use crate::validation::compare::{compare_runs, covered_periods, RunAnalysis};
use std::path::{Path, PathBuf};
use std::process::ExitCode;

/// Reads the analysis folders, compares, prints the table and writes the files to `out/name/`.
/// Exit 2 when a folder is missing or unreadable (the file named), 1 when the files cannot be
/// written, 0 otherwise (the verdicts are findings, printed and written).
pub fn compare_cmd(
    reference: &Path,
    candidate: &Path,
    noise: &[PathBuf],
    periods: Option<usize>,
    name: &str,
    out: &Path,
) -> ExitCode {
    let read = |label: &str, dir: &Path| {
        RunAnalysis::read(label, dir).map_err(|e| {
            eprintln!("error: --{label}: {e}");
            ExitCode::from(2)
        })
    };
    let r = match read("reference", reference) {
        Ok(r) => r,
        Err(c) => return c,
    };
    let c = match read("candidate", candidate) {
        Ok(r) => r,
        Err(c) => return c,
    };
    let n = match noise
        .iter()
        .map(|n| read("noise", n))
        .collect::<Result<Vec<_>, _>>()
    {
        Ok(r) => r,
        Err(c) => return c,
    };
    let given = [("reference", reference), ("candidate", candidate)]
        .into_iter()
        .chain(noise.iter().map(|p| ("noise", p.as_path())));
    for (label, dir) in given {
        let ck = dir.with_extension("checkpoint");
        if ck.is_file() {
            eprintln!(
                "warning: --{label}: {} is beside it: that run is not finished; compared as far as it got",
                ck.display()
            );
        }
    }
    let covered = covered_periods(&r, &c, &n);
    if let Some(p) = periods.filter(|&p| p > covered) {
        eprintln!("error: --periods {p}: the runs cover {covered} whole periods (the shortest)");
        return ExitCode::from(2);
    }
    if covered == 0 {
        eprintln!("error: the runs cover no whole period: nothing to compare");
        return ExitCode::from(2);
    }
    let mut folders = vec![reference, candidate];
    folders.extend(noise.iter().map(|p| p.as_path()));
    let labels = labels(&folders);
    let relabel = |mut a: RunAnalysis, i: usize| {
        a.label = labels[i].clone();
        a
    };
    let cmp = compare_runs(
        relabel(r, 0),
        relabel(c, 1),
        n.into_iter()
            .enumerate()
            .map(|(j, a)| relabel(a, 2 + j))
            .collect(),
        periods,
    );
    println!(
        "compare: {} against {} over {} periods{}",
        cmp.candidate.label,
        cmp.reference.label,
        cmp.periods,
        if cmp.noise.is_empty() {
            " (no noise run)".into()
        } else {
            format!(
                ", noise from {}",
                cmp.noise
                    .iter()
                    .map(|n| n.label.as_str())
                    .collect::<Vec<_>>()
                    .join(", ")
            )
        }
    );
    print!("{}", cmp.summary_table());
    print!("{}", cmp.reported_table());
    let dir = out.join(name);
    match cmp.write(&dir) {
        Ok(files) => {
            println!("wrote {} files in {}", files.len(), dir.display());
            ExitCode::SUCCESS
        }
        Err(e) => {
            eprintln!("error: cannot write {e}");
            ExitCode::from(1)
        }
    }
}

/// The runs' labels in the table and the figures' legends: each analysis folder's name less
/// `.analysis`, with its parent folder's name before it (`ly5/full_lambda_1_gamma_1.10`) where
/// two folders have the same name, as the chain's runs do (one scenario, three folders).
pub fn labels(folders: &[&Path]) -> Vec<String> {
    let stem = |p: &Path| {
        p.file_name().map_or("run".into(), |s| {
            s.to_string_lossy()
                .trim_end_matches(".analysis")
                .to_string()
        })
    };
    let stems: Vec<String> = folders.iter().map(|p| stem(p)).collect();
    let unique = (1..stems.len()).all(|i| !stems[..i].contains(&stems[i]));
    if unique {
        return stems;
    }
    folders
        .iter()
        .zip(stems)
        .map(|(p, s)| {
            let parent = p
                .parent()
                .and_then(|q| q.file_name())
                .map(|q| q.to_string_lossy().to_string());
            parent.map_or(s.clone(), |q| format!("{q}/{s}"))
        })
        .collect()
}
