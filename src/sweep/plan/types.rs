//! What a sweep file is, what it expands to (the plan and its points) and the manifest written
//! beside the points.

use crate::io::atomic_file::AtomicFile;
use crate::scenario::{self, Scenario};
use serde::{Deserialize, Serialize};
use std::fmt;
use std::path::{Path, PathBuf};

/// A sweep that cannot be used (bad input: the CLI prints it and exits with code 2).
#[derive(Debug, Clone, PartialEq)]
pub struct SweepError {
    /// The sweep file (or the sweep folder for `collect`).
    pub file: String,
    /// 1-based line and column of the offending text; 0 when there is none.
    pub line: usize,
    pub col: usize,
    /// What is wrong, naming the field and the value.
    pub message: String,
}

impl fmt::Display for SweepError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        if self.line > 0 {
            write!(
                f,
                "{}:{}:{}: {}",
                self.file, self.line, self.col, self.message
            )
        } else {
            write!(f, "{}: {}", self.file, self.message)
        }
    }
}

impl std::error::Error for SweepError {}

/// How the axes combine into points.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
pub enum Combine {
    /// Every combination: the product of the axes' lengths (the first axis varies slowest).
    Product,
    /// The k-th value of every axis together: all axes must have the same length.
    Zip,
}

/// A value as written in the sweep file, with where it is.
#[derive(Debug, Clone, PartialEq)]
pub struct Written {
    pub text: String,
    pub line: usize,
    pub col: usize,
}

/// One axis: a scenario field (dotted path) and the values it takes.
#[derive(Debug, Clone, PartialEq)]
pub struct Axis {
    pub field: Written,
    pub values: Vec<Written>,
}

/// A parsed sweep file.
#[derive(Debug, Clone)]
pub struct SweepFile {
    pub path: PathBuf,
    /// The sweep's name: the points' name prefix (default: the sweep file's stem).
    pub name: String,
    /// The base scenario's path, as resolved (relative to the sweep file's folder).
    pub base: PathBuf,
    pub combine: Combine,
    /// Fixed changes for every point: (field, value).
    pub set: Vec<(Written, Written)>,
    pub axes: Vec<Axis>,
}

/// One point of a sweep: its scenario (named by its content hash) and its axis values.
#[derive(Debug, Clone)]
pub struct Point {
    /// 0-based position in the expansion.
    pub index: usize,
    pub name: String,
    /// (field, value as written) for every axis, in the sweep file's order.
    pub values: Vec<(String, String)>,
    pub scenario: Scenario,
    /// The point's scenario file as written to `<dir>/points/<name>.ron`.
    pub text: String,
}

/// A sweep expanded.
#[derive(Debug, Clone)]
pub struct Plan {
    pub file: SweepFile,
    pub base: Scenario,
    pub points: Vec<Point>,
}

/// What `<dir>/sweep.json` records of a plan (read back by `sweep collect`).
#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct Manifest {
    pub sweep_file: String,
    pub name: String,
    pub base: String,
    pub combine: Combine,
    /// The axes' fields, in order.
    pub axes: Vec<String>,
    pub points: Vec<ManifestPoint>,
}

/// One point in `sweep.json`.
#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct ManifestPoint {
    pub name: String,
    /// The point's scenario file (`points/<name>.ron`, relative to the sweep folder).
    pub file: String,
    /// The axis values as written, in the order of `Manifest::axes`.
    pub values: Vec<String>,
}

impl Plan {
    /// The manifest of the plan.
    pub fn manifest(&self) -> Manifest {
        Manifest {
            sweep_file: self.file.path.display().to_string(),
            name: self.file.name.clone(),
            base: self.file.base.display().to_string(),
            combine: self.file.combine,
            axes: self
                .file
                .axes
                .iter()
                .map(|a| a.field.text.clone())
                .collect(),
            points: self
                .points
                .iter()
                .map(|p| ManifestPoint {
                    name: p.name.clone(),
                    file: format!("points/{}.ron", p.name),
                    values: p.values.iter().map(|v| v.1.clone()).collect(),
                })
                .collect(),
        }
    }

    /// Writes `points/<name>.ron` for every point, `points.txt` (one scenario path per line, for
    /// Slurm array tasks), `sweep.json` and a copy of the sweep file into `dir`. A point file
    /// already there with the same scenario is kept as it is. Each file is written as a
    /// temporary file and renamed.
    pub fn write(&self, dir: &Path) -> std::io::Result<Vec<PathBuf>> {
        let points = dir.join("points");
        std::fs::create_dir_all(&points)?;
        let mut files = Vec::new();
        for p in &self.points {
            let f = points.join(format!("{}.ron", p.name));
            let same = std::fs::read_to_string(&f)
                .ok()
                .and_then(|t| scenario::parse_str(&t, "").ok())
                .is_some_and(|s| s == p.scenario);
            if !same {
                files.push(AtomicFile::write_all(&f, p.text.as_bytes())?);
            }
        }
        let abs = std::path::absolute(dir).unwrap_or_else(|_| dir.to_path_buf());
        let list: String = self
            .points
            .iter()
            .map(|p| {
                format!(
                    "{}\n",
                    abs.join("points").join(format!("{}.ron", p.name)).display()
                )
            })
            .collect();
        files.push(AtomicFile::write_all(
            &dir.join("points.txt"),
            list.as_bytes(),
        )?);
        let json = serde_json::to_string_pretty(&self.manifest()).map_err(std::io::Error::other)?;
        files.push(AtomicFile::write_all(
            &dir.join("sweep.json"),
            json.as_bytes(),
        )?);
        if let Ok(text) = std::fs::read(&self.file.path) {
            files.push(AtomicFile::write_all(&dir.join("sweep.ron"), &text)?);
        }
        Ok(files)
    }
}
