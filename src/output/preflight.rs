//! Before a run writes anything: existing outputs are not replaced unless asked (`--force`),
//! and the output folder must be writable. Both are the user's input, refused with exit code 2.

use crate::io::atomic_file::AtomicFile;
use std::fmt;
use std::path::{Path, PathBuf};

/// Why the outputs cannot be written.
#[derive(Debug)]
pub enum Refused {
    /// An output exists and `--force` was not given.
    Exists(PathBuf),
    /// The folder or file cannot be created or written.
    Unwritable {
        path: PathBuf,
        error: std::io::Error,
    },
}

impl fmt::Display for Refused {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Refused::Exists(p) if p.extension().is_some_and(|e| e == "partial") => write!(
                f,
                "{} exists: the unfinished output of an earlier run (killed?); recover it with \
                 `grainspread recover {}`, or pass --force to discard it",
                p.display(),
                p.display()
            ),
            Refused::Exists(p) => write!(
                f,
                "{} exists; pass --force to replace it (it is replaced only once the new file is complete), \
                 or choose another --out folder or scenario name",
                p.display()
            ),
            Refused::Unwritable { path, error } => {
                write!(f, "{}: cannot write the output here: {error}", path.display())
            }
        }
    }
}

impl std::error::Error for Refused {}

/// Checks that every path in `outputs` can be written: its folder is created if missing, a
/// temporary file is created and removed there, and an existing file is refused unless `force`.
pub fn check_outputs(outputs: &[PathBuf], force: bool) -> Result<(), Refused> {
    check(outputs, force, true)
}

/// Checks that output folders may be written: an existing one (or a file of its name) is
/// refused unless `force`; a file of its name is refused always.
pub fn check_folders(folders: &[PathBuf], force: bool) -> Result<(), Refused> {
    for p in folders {
        if p.exists() && !p.is_dir() {
            return Err(Refused::Unwritable {
                path: p.clone(),
                error: std::io::Error::other("a file has this name, where a folder goes"),
            });
        }
        if p.exists() && !force {
            return Err(Refused::Exists(p.clone()));
        }
    }
    Ok(())
}

/// As `check_outputs`, without refusing an existing `<output>.partial` (`recover` reads it).
pub fn check_output_file(output: &Path, force: bool) -> Result<(), Refused> {
    check(&[output.to_path_buf()], force, false)
}

fn check(outputs: &[PathBuf], force: bool, partials: bool) -> Result<(), Refused> {
    for p in outputs {
        if !force && p.exists() {
            return Err(Refused::Exists(p.clone()));
        }
        let mut partial = p.as_os_str().to_owned();
        partial.push(".partial");
        let partial = PathBuf::from(partial);
        if partials && !force && partial.exists() {
            // A killed run's log: the next run would start it afresh.
            return Err(Refused::Exists(partial));
        }
        if p.is_dir() {
            return Err(Refused::Unwritable {
                path: p.clone(),
                error: std::io::Error::other("a folder has this name"),
            });
        }
        let dir = p
            .parent()
            .filter(|d| !d.as_os_str().is_empty())
            .unwrap_or(Path::new("."));
        std::fs::create_dir_all(dir).map_err(|error| Refused::Unwritable {
            path: dir.to_path_buf(),
            error,
        })?;
        // A probe next to the output, created and dropped uncommitted: it removes itself
        // (never the output's own `.partial`, which may be a killed run's log).
        let suffix = format!(".probe-{}", std::process::id());
        AtomicFile::create_with_suffix(p, &suffix).map_err(|error| Refused::Unwritable {
            path: p.clone(),
            error,
        })?;
    }
    Ok(())
}
