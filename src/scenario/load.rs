//! Reading a scenario file: RON parsing with errors that name file, line, column and field.

use super::Scenario;
use std::fmt;
use std::path::Path;

/// A scenario that cannot be used. The CLI prints it and exits with code 2.
#[derive(Debug, Clone, PartialEq)]
pub struct ScenarioError {
    /// The file (or `<embedded>`) the scenario came from.
    pub file: String,
    /// 1-based line of the offending text; 0 when the field was not in the file (a default).
    pub line: usize,
    /// 1-based column.
    pub col: usize,
    /// Dotted path of the field, e.g. `contacts.grain_plate.e_n`.
    pub field: String,
    /// What is wrong, with the allowed range where there is one.
    pub message: String,
}

impl fmt::Display for ScenarioError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        if self.line > 0 {
            write!(f, "{}:{}:{}: ", self.file, self.line, self.col)?;
        } else if self.field.is_empty() {
            write!(f, "{}: ", self.file)?;
        } else {
            write!(f, "{}: (default value) ", self.file)?;
        }
        if self.field.is_empty() {
            write!(f, "{}", self.message)
        } else {
            write!(f, "field `{}`: {}", self.field, self.message)
        }
    }
}

impl std::error::Error for ScenarioError {}

/// Reads, parses and validates a scenario file, and checks that a `start` file it names exists.
pub fn load_file(path: &Path) -> Result<(Scenario, String), ScenarioError> {
    let (scenario, text) = parse_file(path)?;
    check_start_file(&scenario, &text, &path.display().to_string())?;
    Ok((scenario, text))
}

/// Reads, parses and validates a scenario file, but leaves its `start` file unchecked: for
/// callers that apply `--set` overrides first (one may name another start), then call
/// [`check_start_file`].
pub fn parse_file(path: &Path) -> Result<(Scenario, String), ScenarioError> {
    let file = path.display().to_string();
    let text = std::fs::read_to_string(path).map_err(|e| ScenarioError {
        file: file.clone(),
        line: 0,
        col: 0,
        field: String::new(),
        message: format!("cannot read the scenario: {e}"),
    })?;
    let scenario = parse_str(&text, &file)?;
    Ok((scenario, text))
}

/// A `start` that names a file (heap or LAMMPS data) must name one that exists: refused before
/// anything runs, at the `start` line of `text` (the scenario's source; `file` names it: the
/// scenario file, or the `--set start=...` that put the start there).
pub fn check_start_file(s: &Scenario, text: &str, file: &str) -> Result<(), ScenarioError> {
    use super::Start;
    let (kind, path) = match &s.start {
        Start::HeapFile(p) => ("heap file", p),
        Start::LammpsData(p) => ("LAMMPS data file", p),
        _ => return Ok(()),
    };
    if Path::new(path).is_file() {
        return Ok(());
    }
    let (line, col) = locate(text, "start").unwrap_or((0, 0));
    let cwd = std::env::current_dir()
        .map(|d| d.display().to_string())
        .unwrap_or_default();
    let message = format!(
        "the {kind} \"{path}\" does not exist (paths are relative to the working directory {cwd})"
    );
    // Not in `text` (an override's): the field goes in the message, as `overrides` names it.
    let (field, message) = if line > 0 {
        ("start".to_string(), message)
    } else {
        (String::new(), format!("field `start`: {message}"))
    };
    Err(ScenarioError {
        file: file.to_string(),
        line,
        col,
        field,
        message,
    })
}

/// Parses and validates scenario text; `file` names it in errors.
pub fn parse_str(text: &str, file: &str) -> Result<Scenario, ScenarioError> {
    let options =
        ron::Options::default().with_default_extension(ron::extensions::Extensions::IMPLICIT_SOME);
    let mut de = ron::Deserializer::from_str_with_options(text, &options)
        .map_err(|e| spanned(file, "", e))?;
    let mut scenario: Scenario = match serde_path_to_error::deserialize(&mut de) {
        Ok(s) => s,
        Err(e) => {
            let field = clean_path(&e.path().to_string());
            let inner = e.into_inner();
            return Err(spanned(file, &field, de.span_error(inner)));
        }
    };
    de.end().map_err(|e| spanned(file, "", de.span_error(e)))?;
    super::step_rule::resolve(&mut scenario).map_err(|(field, message)| {
        refused(text, file, super::validate::Invalid { field, message })
    })?;
    super::validate::validate(&scenario).map_err(|v| refused(text, file, v))?;
    Ok(scenario)
}

/// A refused value as the error naming the file, the field's line and column.
fn refused(text: &str, file: &str, v: super::validate::Invalid) -> ScenarioError {
    let (line, col) = locate(text, &v.field).unwrap_or((0, 0));
    ScenarioError {
        file: file.to_string(),
        line,
        col,
        field: v.field,
        message: v.message,
    }
}

/// What `prepare` checks beyond `parse_str` (the pouring lattice fits under `box.lz`; `start:
/// Prepared` scenarios get it from `parse_str` already), as the same error.
pub fn check_for_preparation(s: &Scenario, text: &str, file: &str) -> Result<(), ScenarioError> {
    super::validate::pour_fits_the_box(s).map_err(|v| refused(text, file, v))
}

fn spanned(file: &str, path: &str, e: ron::error::SpannedError) -> ScenarioError {
    // For an unknown field the path stops at its parent; ron knows the field's name.
    let field = match &e.code {
        ron::Error::NoSuchStructField { found: field, .. } if !path.ends_with(field.as_str()) => {
            if path.is_empty() {
                field.clone()
            } else {
                format!("{path}.{field}")
            }
        }
        _ => path.to_string(),
    };
    ScenarioError {
        file: file.to_string(),
        line: e.span.start.line,
        col: e.span.start.col,
        field,
        message: e.code.to_string(),
    }
}

/// serde_path_to_error writes `?` for the root and `grains.heap.Trapezoid.height` style paths.
fn clean_path(p: &str) -> String {
    if p == "." || p == "?" {
        String::new()
    } else {
        p.to_string()
    }
}

/// Finds where a dotted field path is written in RON text: the position of its value.
/// Each segment is searched after the previous one, skipping comments.
pub(crate) fn locate(text: &str, path: &str) -> Option<(usize, usize)> {
    let stripped = strip_comments(text);
    let mut from = 0usize;
    let mut at = None;
    for seg in path.split('.').filter(|s| !s.is_empty()) {
        let key = if seg == "domain" { "box" } else { seg };
        let mut found = None;
        let mut search = from;
        while let Some(rel) = stripped[search..].find(key) {
            let start = search + rel;
            let end = start + key.len();
            let before_ok = start == 0 || !is_ident(stripped.as_bytes()[start - 1]);
            let rest = stripped[end..].trim_start();
            let after_ok = rest.starts_with(':') || rest.starts_with('(');
            if before_ok
                && after_ok
                && (end >= stripped.len() || !is_ident(stripped.as_bytes()[end]))
            {
                found = Some(start);
                break;
            }
            search = end;
        }
        let start = found?;
        from = start + key.len();
        at = Some(start);
    }
    let pos = at?;
    let line = text[..pos].matches('\n').count() + 1;
    let col = pos - text[..pos].rfind('\n').map(|i| i + 1).unwrap_or(0) + 1;
    Some((line, col))
}

fn is_ident(b: u8) -> bool {
    b.is_ascii_alphanumeric() || b == b'_'
}

/// Replaces `//` comments with spaces, byte for byte, so offsets stay valid.
fn strip_comments(text: &str) -> String {
    let mut out = Vec::with_capacity(text.len());
    for line in text.split_inclusive('\n') {
        let bytes = line.as_bytes();
        let cut = line.find("//").unwrap_or(bytes.len());
        out.extend_from_slice(&bytes[..cut]);
        out.extend(
            bytes[cut..]
                .iter()
                .map(|&b| if b == b'\n' { b'\n' } else { b' ' }),
        );
    }
    String::from_utf8(out).expect("ASCII spaces replace whole comments")
}
