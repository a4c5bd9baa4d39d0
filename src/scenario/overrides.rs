//! `--set field.path=VALUE`: one-off changes to a scenario from the command line
//! (`grainspread run quick.ron --set drive.gamma=2.47 --set box.ly=5`), checked like the file:
//! an unknown field, a value of the wrong type or out of range is refused naming the field, the
//! value and the allowed range.
//!
//! The value is written as in a scenario file (RON): `2.47`, `Periodic`, `Bumpy(lambda: 0.5)`,
//! `Count(1500)`, `(grain_grain: 0.1, grain_plate: 0.1)`, `"name"`, `true`, `None`.

use super::{load::ScenarioError, Scenario};
use serde_json::{Map, Value};

/// `s` with every `--set` of `sets` applied (in order), validated.
pub fn apply(s: &Scenario, sets: &[String]) -> Result<Scenario, ScenarioError> {
    if sets.is_empty() {
        return Ok(s.clone());
    }
    let mut tree = serde_json::to_value(s).map_err(|e| refused("--set", "", e.to_string()))?;
    // The rule's step is taken again after the overrides (one may change the Gamma).
    super::step_rule::unresolve(&mut tree);
    for set in sets {
        let what = format!("--set {set}");
        let (path, text) = set.split_once('=').ok_or_else(|| {
            refused(
                &what,
                "",
                "write it as FIELD.PATH=VALUE, e.g. drive.gamma=2.47".into(),
            )
        })?;
        let path = path.trim();
        let value = ron_to_json(text.trim()).map_err(|m| {
            refused(
                &what,
                path,
                format!("value `{}` is not a RON value: {m}", text.trim()),
            )
        })?;
        set_at(&mut tree, path, value).map_err(|m| refused(&what, path, m))?;
        // Each override on its own: its type error or range is named with it.
        let mut parsed: Scenario = serde_path_to_error::deserialize(tree.clone()).map_err(|e| {
            let field = e.path().to_string();
            refused(&what, &field, e.into_inner().to_string())
        })?;
        super::step_rule::resolve(&mut parsed).map_err(|(f, m)| refused(&what, &f, m))?;
        super::validate::validate(&parsed).map_err(|v| refused(&what, &v.field, v.message))?;
    }
    let mut out: Scenario =
        serde_json::from_value(tree).map_err(|e| refused("--set", "", e.to_string()))?;
    super::step_rule::resolve(&mut out).map_err(|(f, m)| refused("--set", &f, m))?;
    Ok(out)
}

/// The scenario text as written, with the overrides recorded at its end (a log's source).
pub fn annotated_source(text: &str, sets: &[String]) -> String {
    let mut out = text.to_string();
    for s in sets {
        out.push_str(&format!("\n// --set {s}"));
    }
    out
}

fn refused(what: &str, field: &str, message: String) -> ScenarioError {
    ScenarioError {
        file: what.to_string(),
        line: 0,
        col: 0,
        field: String::new(),
        message: if field.is_empty() || field == "." {
            message
        } else {
            format!("field `{field}`: {message}")
        },
    }
}

/// Puts `value` at the dotted `path` of `tree`: every part but the last must exist; the last
/// may be new (a field left at its default), which the scenario's own parsing then judges.
fn set_at(tree: &mut Value, path: &str, value: Value) -> Result<(), String> {
    let parts: Vec<&str> = path.split('.').collect();
    if parts.iter().any(|p| p.is_empty()) {
        return Err("the field path is empty or has an empty part".into());
    }
    let mut node = tree;
    for (i, part) in parts.iter().enumerate() {
        let last = i + 1 == parts.len();
        // A unit variant or an enum with data: step into the variant's fields.
        let variant = match &*node {
            Value::Object(m) if !m.contains_key(*part) && m.len() == 1 => m
                .keys()
                .next()
                .filter(|k| k.starts_with(|c: char| c.is_ascii_uppercase()))
                .cloned(),
            _ => None,
        };
        if let Some(v) = variant {
            node = node.get_mut(&v).expect("the variant just found");
        }
        let Value::Object(m) = node else {
            return Err(format!("`{}` has no fields", parts[..i].join(".")));
        };
        if last {
            m.insert(part.to_string(), value);
            return Ok(());
        }
        node = m
            .get_mut(*part)
            .ok_or_else(|| format!("unknown field `{part}`"))?;
        if node.is_null() {
            *node = Value::Object(Map::new());
        }
    }
    Ok(())
}

/// A RON value as serde's JSON of the same Rust value (enums externally tagged).
pub fn ron_to_json(text: &str) -> Result<Value, String> {
    let mut p = Parser {
        s: text.as_bytes(),
        i: 0,
    };
    let v = p.value()?;
    p.ws();
    if p.i != p.s.len() {
        return Err(format!("unexpected `{}`", &text[p.i..]));
    }
    Ok(v)
}

struct Parser<'a> {
    s: &'a [u8],
    i: usize,
}

impl Parser<'_> {
    fn ws(&mut self) {
        while self.i < self.s.len() && self.s[self.i].is_ascii_whitespace() {
            self.i += 1;
        }
    }

    fn peek(&mut self) -> Option<u8> {
        self.ws();
        self.s.get(self.i).copied()
    }

    fn eat(&mut self, c: u8) -> bool {
        if self.peek() == Some(c) {
            self.i += 1;
            true
        } else {
            false
        }
    }

    fn ident(&mut self) -> String {
        self.ws();
        let start = self.i;
        while self.i < self.s.len()
            && (self.s[self.i].is_ascii_alphanumeric() || self.s[self.i] == b'_')
        {
            self.i += 1;
        }
        String::from_utf8_lossy(&self.s[start..self.i]).to_string()
    }

    fn value(&mut self) -> Result<Value, String> {
        match self.peek() {
            None => Err("it is empty".into()),
            Some(b'"') => self.string(),
            Some(b'[') => {
                self.i += 1;
                let items = self.items(b']')?;
                Ok(Value::Array(items))
            }
            Some(b'(') => {
                self.i += 1;
                self.group()
            }
            Some(c) if c == b'-' || c == b'+' || c == b'.' || c.is_ascii_digit() => self.number(),
            Some(c) if c.is_ascii_alphabetic() || c == b'_' => {
                let name = self.ident();
                match name.as_str() {
                    "true" => return Ok(Value::Bool(true)),
                    "false" => return Ok(Value::Bool(false)),
                    "None" => return Ok(Value::Null),
                    "inf" => return Err("inf is not a number a scenario takes".into()),
                    _ => {}
                }
                if self.eat(b'(') {
                    let inner = self.group()?;
                    if name == "Some" {
                        return Ok(inner);
                    }
                    let mut m = Map::new();
                    m.insert(name, inner);
                    Ok(Value::Object(m))
                } else {
                    Ok(Value::String(name))
                }
            }
            Some(c) => Err(format!("unexpected `{}`", c as char)),
        }
    }

    /// After `(`: fields `(a: 1, b: 2)` as an object, one value `(x)` as itself, several as an
    /// array (a tuple).
    fn group(&mut self) -> Result<Value, String> {
        let save = self.i;
        let name = self.ident();
        if !name.is_empty() && self.eat(b':') {
            let mut m = Map::new();
            let mut key = name;
            loop {
                m.insert(key, self.value()?);
                if self.eat(b')') {
                    return Ok(Value::Object(m));
                }
                if !self.eat(b',') {
                    return Err("expected `,` or `)`".into());
                }
                if self.eat(b')') {
                    return Ok(Value::Object(m));
                }
                key = self.ident();
                if key.is_empty() || !self.eat(b':') {
                    return Err("expected `field: value`".into());
                }
            }
        }
        self.i = save;
        let mut items = self.items(b')')?;
        Ok(if items.len() == 1 {
            items.remove(0)
        } else {
            Value::Array(items)
        })
    }

    fn items(&mut self, close: u8) -> Result<Vec<Value>, String> {
        let mut out = Vec::new();
        if self.eat(close) {
            return Ok(out);
        }
        loop {
            out.push(self.value()?);
            if self.eat(close) {
                return Ok(out);
            }
            if !self.eat(b',') {
                return Err(format!("expected `,` or `{}`", close as char));
            }
            if self.eat(close) {
                return Ok(out);
            }
        }
    }

    fn number(&mut self) -> Result<Value, String> {
        self.ws();
        let start = self.i;
        while self.i < self.s.len()
            && (self.s[self.i].is_ascii_digit() || b"+-.eE_".contains(&self.s[self.i]))
        {
            self.i += 1;
        }
        let t = String::from_utf8_lossy(&self.s[start..self.i]).replace('_', "");
        if let Ok(n) = t.parse::<i64>() {
            return Ok(Value::from(n));
        }
        t.parse::<f64>()
            .ok()
            .filter(|x| x.is_finite())
            .and_then(serde_json::Number::from_f64)
            .map(Value::Number)
            .ok_or_else(|| format!("`{t}` is not a number"))
    }

    fn string(&mut self) -> Result<Value, String> {
        self.i += 1;
        let mut out = String::new();
        while self.i < self.s.len() {
            let c = self.s[self.i];
            self.i += 1;
            match c {
                b'"' => return Ok(Value::String(out)),
                b'\\' if self.i < self.s.len() => {
                    out.push(self.s[self.i] as char);
                    self.i += 1;
                }
                _ => out.push(c as char),
            }
        }
        Err("the string has no closing `\"`".into())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn ron_values_become_serde_json_of_the_same_value() {
        let j = |t: &str| ron_to_json(t).unwrap().to_string();
        assert_eq!(j("2.47"), "2.47");
        assert_eq!(j("5"), "5");
        assert_eq!(j("Periodic"), "\"Periodic\"");
        assert_eq!(j("Bumpy(lambda: 0.5)"), r#"{"Bumpy":{"lambda":0.5}}"#);
        assert_eq!(j("Count(1500)"), r#"{"Count":1500}"#);
        assert_eq!(
            j("(grain_grain: 0.1, grain_plate: 0.2)"),
            r#"{"grain_grain":0.1,"grain_plate":0.2}"#
        );
        assert_eq!(j("Some(3.0)"), "3.0");
        assert_eq!(j("None"), "null");
        assert_eq!(j("\"a b\""), "\"a b\"");
        assert_eq!(j("[1, 2,]"), "[1,2]");
        assert!(ron_to_json("Bumpy(lambda 0.5)").is_err());
        assert!(ron_to_json("").is_err());
        assert!(ron_to_json("1.0 2.0").is_err());
    }
}
