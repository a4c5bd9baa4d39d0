//! `grainspread validate` and `grainspread stability`: a validation tier against the study, and
//! the hard cases.

use super::write_table;
use std::path::{Path, PathBuf};
use std::process::ExitCode;

/// `grainspread validate`: the tier's runs against the study, the table on stdout, the report in
/// `out/validation-<tier>/`; exit code 0 only if every check passes.
pub fn validate_cmd(
    tier: String,
    root: PathBuf,
    reuse: bool,
    jobs: usize,
    only: &[String],
    lammps: bool,
    out: &Path,
    progress: bool,
) -> ExitCode {
    let dir = out.join(format!("validation-{tier}"));
    if lammps {
        if tier != "peer" {
            eprintln!("error: --lammps is for --tier peer (the tier {tier} has no peer run)");
            return ExitCode::from(2);
        }
        return match crate::validation::peer::make_references(&root, &dir, only, |m| {
            eprintln!("{m}")
        }) {
            Ok(v) => {
                print!("{}", v.table);
                println!(
                    "{:.0} s; the references are in {} (as listed)",
                    v.wall_s,
                    root.join("peer").display()
                );
                ExitCode::SUCCESS
            }
            Err(e) => {
                eprintln!("error: {e}");
                ExitCode::from(2)
            }
        };
    }
    match crate::validation::validate::validate(
        &root,
        &tier,
        &dir,
        progress,
        reuse,
        jobs,
        only,
        |m| eprintln!("{m}"),
    ) {
        Ok(v) => {
            print!("{}", v.table);
            let tally = crate::validation::checks::Tally::of(&v.checks);
            println!(
                "{tally}; {:.0} s; report {}",
                v.wall_s,
                dir.join("validation.md").display()
            );
            if tally.all_pass() {
                ExitCode::SUCCESS
            } else {
                ExitCode::from(1)
            }
        }
        Err(e) => {
            eprintln!("error: {e}");
            ExitCode::from(2)
        }
    }
}

/// `grainspread stability`: the hard cases' table, printed and written to `table`.
pub fn stability_cmd(table: PathBuf) -> ExitCode {
    let report = crate::validation::stability::report(|m| eprintln!("{m}"));
    print!("{report}");
    write_table(&table, &report)
}
