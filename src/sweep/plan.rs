//! A sweep file, and its expansion into one scenario per point.
//!
//! ```ron
//! // Gamma on two plates: 2 x 2 = 4 points.
//! (
//!     base: "quick.ron",                  // the base scenario, relative to this file's folder
//!     combine: Product,                   // Product: every combination; Zip: the k-th values together
//!     set: { "duration_periods": 8.0 },   // optional: fixed changes for every point
//!     axes: {
//!         "drive.gamma": [0.62, 1.10],
//!         "plate": [Bumpy(lambda: 1.0), Smooth],
//!     },
//! )
//! ```
//!
//! An axis names any scenario field by its dotted path (as `--set` does: `drive.gamma`,
//! `box.ly`, `contacts.rolling`, `plate`); each value is written as in a scenario file. Every
//! value is checked against the base scenario with the scenario's own checks
//! (`scenario::overrides::apply`), so a wrong field, type or range is refused naming the sweep
//! file, its line and column, the field and the value.
//!
//! Each point is named `<sweep name>-<hash>`: `hash` is 12 hex digits of FNV-1a 64 over the
//! point's scenario fields that differ from the scenario defaults (its name left out), so a
//! point's name depends on what it simulates, not on the order of the axes or on how the sweep
//! file is written, and does not change when grainspread adds a field with a default.

use crate::io::heap_file::fnv1a64;
use crate::output::atomic_file::AtomicFile;
use crate::scenario::{self, overrides, Scenario};
use serde::{Deserialize, Serialize};
use serde_json::Value;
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

/// How many points `axes` give when combined by `combine` (saturating; Zip: the first axis's
/// length, the lengths being checked equal by `parse`).
pub fn count(combine: Combine, axes: &[Axis]) -> usize {
    match combine {
        Combine::Product => axes
            .iter()
            .fold(1usize, |n, a| n.saturating_mul(a.values.len())),
        Combine::Zip => axes.first().map_or(0, |a| a.values.len()),
    }
}

/// Reads and parses the sweep file at `path` (structure only: see `expand` for the values).
pub fn read(path: &Path) -> Result<SweepFile, SweepError> {
    let text = std::fs::read_to_string(path).map_err(|e| SweepError {
        file: path.display().to_string(),
        line: 0,
        col: 0,
        message: format!("cannot read the sweep file: {e}"),
    })?;
    parse(&text, path)
}

/// Parses sweep text; `path` names it in errors and anchors the base scenario's path.
pub fn parse(text: &str, path: &Path) -> Result<SweepFile, SweepError> {
    let mut sc = Scanner::new(text, path);
    sc.expect(
        b'(',
        "a sweep file is a RON struct `( base: ..., axes: { ... } )`",
    )?;
    let (mut base, mut name, mut combine, mut set, mut axes) = (None, None, None, Vec::new(), None);
    loop {
        if sc.eat(b')') {
            break;
        }
        let key = sc.key()?;
        sc.expect(b':', &format!("expected `:` after `{}`", key.text))?;
        match key.text.as_str() {
            "base" => base = Some(sc.string_value("base")?),
            "name" => name = Some(sc.string_value("name")?),
            "combine" => {
                let v = sc.value()?;
                combine = Some(match v.text.as_str() {
                    "Product" => Combine::Product,
                    "Zip" => Combine::Zip,
                    other => {
                        return Err(sc.at(
                            &v,
                            format!("field `combine`: value `{other}`; allowed: Product or Zip"),
                        ))
                    }
                })
            }
            "set" => set = sc.map(|sc, _| sc.value())?,
            "axes" => {
                axes = Some(sc.map(|sc, field| {
                    let open = sc.pos();
                    if !sc.eat(b'[') {
                        return Err(sc.error_at(
                            open,
                            format!(
                                "axis `{}`: its values are a list `[v1, v2, ...]`",
                                field.text
                            ),
                        ));
                    }
                    let mut values = Vec::new();
                    loop {
                        if sc.eat(b']') {
                            break;
                        }
                        values.push(sc.value()?);
                        if !sc.eat(b',') {
                            sc.expect(b']', &format!("axis `{}`: expected `,` or `]`", field.text))?;
                            break;
                        }
                    }
                    Ok(Written {
                        text: String::new(),
                        line: open.0,
                        col: open.1,
                    })
                    .map(|w| (w, values))
                })?)
            }
            other => {
                return Err(sc.at(
                    &key,
                    format!(
                        "unknown field `{other}`; the fields of a sweep: base, name, combine, set, axes"
                    ),
                ))
            }
        }
        if !sc.eat(b',') {
            sc.expect(b')', "expected `,` or `)`")?;
            break;
        }
    }
    sc.end()?;
    let file = path.display().to_string();
    let missing = |f: &str| SweepError {
        file: file.clone(),
        line: 0,
        col: 0,
        message: format!("field `{f}` is missing"),
    };
    let base = base.ok_or_else(|| missing("base"))?;
    let combine = combine.ok_or_else(|| missing("combine (Product or Zip)"))?;
    let raw_axes = axes.ok_or_else(|| missing("axes"))?;
    let mut axes: Vec<Axis> = Vec::new();
    for (field, (_, values)) in raw_axes {
        if values.is_empty() {
            return Err(sc.at(
                &field,
                format!("axis `{}` is empty: give it at least one value", field.text),
            ));
        }
        if axes.iter().any(|a| a.field.text == field.text) {
            return Err(sc.at(&field, format!("axis `{}` is given twice", field.text)));
        }
        axes.push(Axis { field, values });
    }
    if axes.is_empty() {
        return Err(missing("axes (at least one axis)").with_message(
            "field `axes` has no axis: name at least one field, e.g. `axes: { \"drive.gamma\": [0.62, 1.10] }`",
        ));
    }
    if combine == Combine::Zip {
        let n = axes[0].values.len();
        if let Some(a) = axes.iter().find(|a| a.values.len() != n) {
            return Err(sc.at(
                &a.field,
                format!(
                    "combine: Zip needs axes of equal length: `{}` has {} values, `{}` has {}",
                    axes[0].field.text,
                    n,
                    a.field.text,
                    a.values.len()
                ),
            ));
        }
    }
    let name = match name {
        Some(n) => {
            if n.text.is_empty()
                || !n
                    .text
                    .chars()
                    .all(|c| c.is_ascii_alphanumeric() || "-_.".contains(c))
            {
                return Err(sc.at(
                    &n,
                    format!(
                        "field `name`: value {:?} is not a usable file name; allowed: letters, digits, - _ .",
                        n.text
                    ),
                ));
            }
            n.text
        }
        None => path
            .file_stem()
            .map(|s| s.to_string_lossy().to_string())
            .filter(|s| {
                s.chars()
                    .all(|c| c.is_ascii_alphanumeric() || "-_.".contains(c))
            })
            .unwrap_or_else(|| "sweep".into()),
    };
    let dir = path.parent().unwrap_or(Path::new(""));
    Ok(SweepFile {
        path: path.to_path_buf(),
        name,
        base: dir.join(&base.text),
        combine,
        set,
        axes,
    })
}

impl SweepError {
    fn with_message(mut self, m: &str) -> SweepError {
        self.message = m.to_string();
        self
    }
}

/// Expands a parsed sweep: loads the base scenario, checks every fixed change and axis value
/// against it (the error names the sweep file, line, column, field and value), then builds and
/// checks every point. `max_points`: refuse a larger sweep (None: no limit).
pub fn expand(file: SweepFile, max_points: Option<usize>) -> Result<Plan, SweepError> {
    let fname = file.path.display().to_string();
    let n = count(file.combine, &file.axes);
    if let Some(max) = max_points {
        if n > max {
            let sizes: Vec<String> = file
                .axes
                .iter()
                .map(|a| format!("{} ({})", a.field.text, a.values.len()))
                .collect();
            return Err(SweepError {
                file: fname,
                line: 0,
                col: 0,
                message: format!(
                    "the sweep has {n} points ({:?} of axes {}), more than --max-points {max}; \
                     pass --yes to run it anyway, or --max-points N",
                    file.combine,
                    sizes.join(" x ")
                ),
            });
        }
    }
    let (base, base_text) = scenario::load_file(&file.base).map_err(|e| SweepError {
        file: fname.clone(),
        line: 0,
        col: 0,
        message: format!("field `base`: {e}"),
    })?;
    let _ = base_text;
    let refuse = |w: &Written, field: &str, value: &str, e: scenario::ScenarioError| SweepError {
        file: fname.clone(),
        line: w.line,
        col: w.col,
        message: format!(
            "field `{field}`, value `{value}`: {}",
            e.message
                .strip_prefix(&format!("field `{field}`: "))
                .unwrap_or(&e.message)
        ),
    };
    let fixed: Vec<String> = file
        .set
        .iter()
        .map(|(f, v)| format!("{}={}", f.text, v.text))
        .collect();
    for ((f, v), s) in file.set.iter().zip(&fixed) {
        overrides::apply(&base, std::slice::from_ref(s))
            .map_err(|e| refuse(v, &f.text, &v.text, e))?;
    }
    let base_set = overrides::apply(&base, &fixed).map_err(|e| SweepError {
        file: fname.clone(),
        line: 0,
        col: 0,
        message: format!("field `set`: {}", e.message),
    })?;
    for a in &file.axes {
        for v in &a.values {
            let s = format!("{}={}", a.field.text, v.text);
            overrides::apply(&base_set, &[s]).map_err(|e| refuse(v, &a.field.text, &v.text, e))?;
        }
    }
    let combos: Vec<Vec<usize>> = match file.combine {
        Combine::Zip => (0..n).map(|k| vec![k; file.axes.len()]).collect(),
        Combine::Product => {
            let mut out = vec![vec![]];
            for a in &file.axes {
                out = out
                    .into_iter()
                    .flat_map(|c: Vec<usize>| {
                        (0..a.values.len()).map(move |k| {
                            let mut c = c.clone();
                            c.push(k);
                            c
                        })
                    })
                    .collect();
            }
            out
        }
    };
    let defaults = defaults_tree();
    let mut points: Vec<Point> = Vec::new();
    for (index, combo) in combos.iter().enumerate() {
        let values: Vec<(String, String)> = file
            .axes
            .iter()
            .zip(combo)
            .map(|(a, &k)| (a.field.text.clone(), a.values[k].text.clone()))
            .collect();
        let sets: Vec<String> = values.iter().map(|(f, v)| format!("{f}={v}")).collect();
        let mut s = overrides::apply(&base_set, &sets).map_err(|e| SweepError {
            file: fname.clone(),
            line: 0,
            col: 0,
            message: format!("point {} ({}): {}", index + 1, sets.join(", "), e.message),
        })?;
        let name = format!("{}-{}", file.name, content_hash(&s, &defaults));
        s.name = name.clone();
        if let Err((field, message)) = scenario::check_ranges(&s) {
            return Err(SweepError {
                file: fname.clone(),
                line: 0,
                col: 0,
                message: format!(
                    "point {} ({}): field `{field}`: {message}",
                    index + 1,
                    sets.join(", ")
                ),
            });
        }
        if let Some(other) = points.iter().find(|p| p.name == name) {
            return Err(SweepError {
                file: fname.clone(),
                line: 0,
                col: 0,
                message: format!(
                    "points {} and {} ({} / {}) are the same scenario",
                    other.index + 1,
                    index + 1,
                    other
                        .values
                        .iter()
                        .map(|(f, v)| format!("{f}={v}"))
                        .collect::<Vec<_>>()
                        .join(", "),
                    sets.join(", ")
                ),
            });
        }
        let mut text = format!(
            "// Point {} of the sweep {} (base {}), written by `grainspread sweep`.\n",
            index + 1,
            fname,
            file.base.display()
        );
        for f in &fixed {
            text.push_str(&format!("// set:  {f}\n"));
        }
        for v in &sets {
            text.push_str(&format!("// axis: {v}\n"));
        }
        text.push_str(&s.to_ron());
        text.push('\n');
        points.push(Point {
            index,
            name,
            values,
            scenario: s,
            text,
        });
    }
    Ok(Plan {
        file,
        base: base_set,
        points,
    })
}

/// The scenario defaults as JSON (None if the defaults cannot be had, then all fields hash).
fn defaults_tree() -> Option<Value> {
    let s: Scenario = ron::from_str("(name: \"\", duration_periods: 1.0)").ok()?;
    serde_json::to_value(s).ok()
}

/// 12 hex digits of FNV-1a 64 over `path=value` lines (sorted) of the fields of `s` that differ
/// from `defaults`, the name left out.
pub fn content_hash(s: &Scenario, defaults: &Option<Value>) -> String {
    let mut s = s.clone();
    s.name = String::new();
    let tree = serde_json::to_value(&s).unwrap_or_default();
    let mut lines = Vec::new();
    diff(&tree, defaults.as_ref(), "", &mut lines);
    lines.sort();
    format!("{:016x}", fnv1a64(lines.join("\n").as_bytes()))[..12].to_string()
}

fn diff(v: &Value, d: Option<&Value>, path: &str, out: &mut Vec<String>) {
    match (v, d) {
        (Value::Object(m), Some(Value::Object(dm))) => {
            for (k, x) in m {
                diff(x, dm.get(k), &format!("{path}.{k}"), out);
            }
        }
        (_, Some(d)) if d == v => {}
        _ => out.push(format!("{path}={v}")),
    }
}

/// A small scanner of RON text: the sweep file's own structure, each value kept as written.
struct Scanner<'a> {
    s: &'a [u8],
    text: &'a str,
    i: usize,
    file: String,
}

impl<'a> Scanner<'a> {
    fn new(text: &'a str, path: &Path) -> Scanner<'a> {
        Scanner {
            s: text.as_bytes(),
            text,
            i: 0,
            file: path.display().to_string(),
        }
    }

    /// (line, column), 1-based, of byte `i`.
    fn line_col(&self, i: usize) -> (usize, usize) {
        let before = &self.text[..i.min(self.text.len())];
        let line = before.matches('\n').count() + 1;
        let col = before.len() - before.rfind('\n').map_or(0, |k| k + 1) + 1;
        (line, col)
    }

    fn pos(&mut self) -> (usize, usize) {
        self.ws();
        self.line_col(self.i)
    }

    fn error_at(&self, (line, col): (usize, usize), message: String) -> SweepError {
        SweepError {
            file: self.file.clone(),
            line,
            col,
            message,
        }
    }

    fn at(&self, w: &Written, message: String) -> SweepError {
        self.error_at((w.line, w.col), message)
    }

    /// Skips white space and `//` and `/* */` comments.
    fn ws(&mut self) {
        loop {
            while self.i < self.s.len() && self.s[self.i].is_ascii_whitespace() {
                self.i += 1;
            }
            if self.s[self.i..].starts_with(b"//") {
                while self.i < self.s.len() && self.s[self.i] != b'\n' {
                    self.i += 1;
                }
            } else if self.s[self.i..].starts_with(b"/*") {
                match self.text[self.i + 2..].find("*/") {
                    Some(k) => self.i += k + 4,
                    None => self.i = self.s.len(),
                }
            } else {
                return;
            }
        }
    }

    fn eat(&mut self, c: u8) -> bool {
        self.ws();
        if self.s.get(self.i) == Some(&c) {
            self.i += 1;
            true
        } else {
            false
        }
    }

    fn expect(&mut self, c: u8, message: &str) -> Result<(), SweepError> {
        if self.eat(c) {
            Ok(())
        } else {
            let found = self.text[self.i..].chars().next();
            let at = self.line_col(self.i);
            Err(self.error_at(
                at,
                match found {
                    Some(f) => format!("{message} (found `{f}`)"),
                    None => format!("{message} (the file ends here)"),
                },
            ))
        }
    }

    fn end(&mut self) -> Result<(), SweepError> {
        self.ws();
        if self.i < self.s.len() {
            let at = self.line_col(self.i);
            return Err(self.error_at(at, "unexpected text after the sweep's `)`".into()));
        }
        Ok(())
    }

    /// A field name: an identifier (dots allowed) or a quoted string.
    fn key(&mut self) -> Result<Written, SweepError> {
        self.ws();
        let (line, col) = self.line_col(self.i);
        if self.s.get(self.i) == Some(&b'"') {
            let end = self.string_end(self.i)?;
            let text = self.text[self.i + 1..end - 1].to_string();
            self.i = end;
            return Ok(Written { text, line, col });
        }
        let start = self.i;
        while self.i < self.s.len()
            && (self.s[self.i].is_ascii_alphanumeric() || b"_.".contains(&self.s[self.i]))
        {
            self.i += 1;
        }
        if start == self.i {
            return Err(self.error_at((line, col), "expected a field name".into()));
        }
        Ok(Written {
            text: self.text[start..self.i].to_string(),
            line,
            col,
        })
    }

    /// The end (one past the closing quote) of the string starting at `i`.
    fn string_end(&self, i: usize) -> Result<usize, SweepError> {
        let mut k = i + 1;
        while k < self.s.len() {
            match self.s[k] {
                b'\\' => k += 2,
                b'"' => return Ok(k + 1),
                _ => k += 1,
            }
        }
        Err(self.error_at(self.line_col(i), "the string has no closing `\"`".into()))
    }

    /// One value, as written: up to the next `,` or closing bracket at its own depth.
    fn value(&mut self) -> Result<Written, SweepError> {
        self.ws();
        let start = self.i;
        let (line, col) = self.line_col(start);
        let mut depth: Vec<u8> = Vec::new();
        while self.i < self.s.len() {
            let c = self.s[self.i];
            match c {
                b'"' => {
                    self.i = self.string_end(self.i)?;
                    continue;
                }
                b'/' if self.s[self.i..].starts_with(b"//")
                    || self.s[self.i..].starts_with(b"/*") =>
                {
                    if depth.is_empty() {
                        break;
                    }
                    self.ws();
                    continue;
                }
                b'(' | b'[' | b'{' => depth.push(c),
                b')' | b']' | b'}' => {
                    let open = match c {
                        b')' => b'(',
                        b']' => b'[',
                        _ => b'{',
                    };
                    match depth.pop() {
                        None => break,
                        Some(o) if o == open => {}
                        Some(_) => {
                            let at = self.line_col(self.i);
                            return Err(self.error_at(at, format!("unbalanced `{}`", c as char)));
                        }
                    }
                }
                b',' if depth.is_empty() => break,
                _ => {}
            }
            self.i += 1;
        }
        if !depth.is_empty() {
            return Err(self.error_at((line, col), "this value is not closed".into()));
        }
        let text = self.text[start..self.i].trim().to_string();
        if text.is_empty() {
            return Err(self.error_at((line, col), "expected a value".into()));
        }
        Ok(Written { text, line, col })
    }

    fn string_value(&mut self, field: &str) -> Result<Written, SweepError> {
        let v = self.value()?;
        match serde_json::from_str::<String>(&v.text)
            .ok()
            .or_else(|| ron::from_str::<String>(&v.text).ok())
        {
            Some(text) => Ok(Written { text, ..v }),
            None => Err(self.at(
                &v,
                format!("field `{field}`: value `{}` is not a quoted string", v.text),
            )),
        }
    }

    /// A map `{ key: value, ... }`, each value read by `f`.
    fn map<T>(
        &mut self,
        mut f: impl FnMut(&mut Self, &Written) -> Result<T, SweepError>,
    ) -> Result<Vec<(Written, T)>, SweepError> {
        self.expect(b'{', "expected a map `{ \"field.path\": ..., ... }`")?;
        let mut out = Vec::new();
        loop {
            if self.eat(b'}') {
                break;
            }
            let k = self.key()?;
            self.expect(b':', &format!("expected `:` after `{}`", k.text))?;
            let v = f(self, &k)?;
            out.push((k, v));
            if !self.eat(b',') {
                self.expect(b'}', "expected `,` or `}`")?;
                break;
            }
        }
        Ok(out)
    }
}
