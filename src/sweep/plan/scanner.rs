//! A small scanner of RON text for the sweep file's own structure.

use super::types::{SweepError, Written};
use std::path::Path;

/// A small scanner of RON text: the sweep file's own structure, each value kept as written.
pub(super) struct Scanner<'a> {
    s: &'a [u8],
    text: &'a str,
    i: usize,
    file: String,
}

impl<'a> Scanner<'a> {
    pub(super) fn new(text: &'a str, path: &Path) -> Scanner<'a> {
        Scanner {
            s: text.as_bytes(),
            text,
            i: 0,
            file: path.display().to_string(),
        }
    }

    /// (line, column), 1-based, of byte `i`.
    pub(super) fn line_col(&self, i: usize) -> (usize, usize) {
        let before = &self.text[..i.min(self.text.len())];
        let line = before.matches('\n').count() + 1;
        let col = before.len() - before.rfind('\n').map_or(0, |k| k + 1) + 1;
        (line, col)
    }

    pub(super) fn pos(&mut self) -> (usize, usize) {
        self.ws();
        self.line_col(self.i)
    }

    pub(super) fn error_at(&self, (line, col): (usize, usize), message: String) -> SweepError {
        SweepError {
            file: self.file.clone(),
            line,
            col,
            message,
        }
    }

    pub(super) fn at(&self, w: &Written, message: String) -> SweepError {
        self.error_at((w.line, w.col), message)
    }

    /// Skips white space and `//` and `/* */` comments.
    pub(super) fn ws(&mut self) {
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

    pub(super) fn eat(&mut self, c: u8) -> bool {
        self.ws();
        if self.s.get(self.i) == Some(&c) {
            self.i += 1;
            true
        } else {
            false
        }
    }

    pub(super) fn expect(&mut self, c: u8, message: &str) -> Result<(), SweepError> {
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

    pub(super) fn end(&mut self) -> Result<(), SweepError> {
        self.ws();
        if self.i < self.s.len() {
            let at = self.line_col(self.i);
            return Err(self.error_at(at, "unexpected text after the sweep's `)`".into()));
        }
        Ok(())
    }

    /// A field name: an identifier (dots allowed) or a quoted string.
    pub(super) fn key(&mut self) -> Result<Written, SweepError> {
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
    pub(super) fn string_end(&self, i: usize) -> Result<usize, SweepError> {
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
    pub(super) fn value(&mut self) -> Result<Written, SweepError> {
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

    pub(super) fn string_value(&mut self, field: &str) -> Result<Written, SweepError> {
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
    pub(super) fn map<T>(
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
