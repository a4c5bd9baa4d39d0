//! `grainspread dt-rule`: the time step's evidence kept by `scripts/dt-rule.sh`, judged by its
//! three criteria (`validation::dt_rule`), printed and written beside it.

use crate::commands::write_table;
use crate::validation::dt_rule::{read_evidence, rule_of, table_md};
use std::path::Path;
use std::process::ExitCode;

/// Reads `evidence/g<G>/`, prints the table and writes it to `table`, the rule to `rule`. Exit 2
/// when the folder or a file in it cannot be read (named), 1 when a file cannot be written.
pub fn dt_rule_cmd(evidence: &Path, table: &Path, rule: &Path) -> ExitCode {
    match read_evidence(evidence) {
        Ok(ev) if ev.is_empty() => {
            eprintln!(
                "error: --evidence {}: no g<Gamma>/ folder (scripts/dt-rule.sh writes them)",
                evidence.display()
            );
            ExitCode::from(2)
        }
        Ok(ev) => {
            let report = table_md(&ev);
            print!("{report}");
            let code = write_table(table, &report);
            if code != ExitCode::SUCCESS {
                return code;
            }
            write_table(rule, &rule_of(&ev).to_ron())
        }
        Err(e) => {
            eprintln!("error: --evidence: {e}");
            ExitCode::from(2)
        }
    }
}
