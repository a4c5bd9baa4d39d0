//! Reading a sweep file: its structure by the scanner, each value kept as written.

use super::scanner::Scanner;
use super::types::{Axis, Combine, SweepError, SweepFile, Written};
use std::path::Path;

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
