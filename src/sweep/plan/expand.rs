//! A parsed sweep expanded into its points: every change checked against the base scenario, and
//! each point named by the hash of what it simulates.

use super::parse::count;
use super::types::{Combine, Plan, Point, SweepError, SweepFile, Written};
use crate::io::heap_file::fnv1a64;
use crate::scenario::{self, overrides, Scenario};
use serde_json::Value;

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
    // The start file is checked per point below, after the sets (one may name another start).
    let (base, base_text) = scenario::parse_file(&file.base).map_err(|e| SweepError {
        file: fname.clone(),
        line: 0,
        col: 0,
        message: format!("field `base`: {e}"),
    })?;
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
        let start_missing = if s.start == base.start {
            scenario::check_start_file(&base, &base_text, &file.base.display().to_string())
                .map_err(|e| format!("field `base`: {e}"))
        } else {
            scenario::check_start_file(&s, "", "")
                .map_err(|e| format!("point {} ({}): {}", index + 1, sets.join(", "), e.message))
        };
        if let Err(message) = start_missing {
            return Err(SweepError {
                file: fname.clone(),
                line: 0,
                col: 0,
                message,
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
