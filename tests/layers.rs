//! Every import in `src/` goes down the stack: a folder (or a top-level file) uses only the
//! layers below it. The stack, bottom first, is the one README's "Layout" describes.

use std::path::{Path, PathBuf};

/// The layers, bottom first.
const STACK: &[&str] = &[
    "contact_reference",
    "scenario",
    "geometry",
    "dynamics",
    "analysis",
    "io",
    "plot",
    "output",
    "pipeline",
    "validation",
    "bench",
    "sweep",
    "commands",
    "main",
];

fn rank(layer: &str) -> Option<usize> {
    STACK.iter().position(|l| *l == layer)
}

fn files(dir: &Path, out: &mut Vec<PathBuf>) {
    for e in std::fs::read_dir(dir).unwrap() {
        let p = e.unwrap().path();
        if p.is_dir() {
            files(&p, out);
        } else if p.extension().is_some_and(|x| x == "rs") {
            out.push(p);
        }
    }
}

/// The code of a file without comments and without its `#[cfg(test)]` tail.
fn code(text: &str) -> String {
    let text = text.split("#[cfg(test)]").next().unwrap_or("");
    text.lines()
        .map(|l| l.split("//").next().unwrap_or(""))
        .collect::<Vec<_>>()
        .join("\n")
}

/// The crate-level modules a file's code names: `crate::x`, `crate::{x, y::z}`.
fn crate_paths(code: &str) -> Vec<String> {
    let mut out = Vec::new();
    let mut rest = code;
    while let Some(i) = rest.find("crate::") {
        let after = &rest[i + 7..];
        if let Some(group) = after.strip_prefix('{') {
            let mut depth = 1;
            let mut item = String::new();
            let mut at_start = true;
            for ch in group.chars() {
                match ch {
                    '{' => depth += 1,
                    '}' => depth -= 1,
                    ',' if depth == 1 => {
                        at_start = true;
                        continue;
                    }
                    _ => {}
                }
                if depth == 0 {
                    break;
                }
                if at_start && depth == 1 {
                    if ch.is_alphanumeric() || ch == '_' {
                        item.push(ch);
                        continue;
                    } else if !item.is_empty() {
                        out.push(std::mem::take(&mut item));
                        at_start = false;
                    }
                }
            }
            if !item.is_empty() {
                out.push(item);
            }
        } else {
            let name: String = after
                .chars()
                .take_while(|c| c.is_alphanumeric() || *c == '_')
                .collect();
            out.push(name);
        }
        rest = after;
    }
    out
}

#[test]
fn every_import_goes_down_the_stack() {
    let src = Path::new(env!("CARGO_MANIFEST_DIR")).join("src");
    let mut all = Vec::new();
    files(&src, &mut all);
    let mut wrong = Vec::new();
    let mut edges = 0;
    for f in &all {
        let rel = f.strip_prefix(&src).unwrap();
        let first = rel
            .components()
            .next()
            .unwrap()
            .as_os_str()
            .to_string_lossy();
        let layer = match first.trim_end_matches(".rs") {
            "lib" | "main" => "main".to_string(),
            l => l.to_string(),
        };
        let own = rank(&layer)
            .unwrap_or_else(|| panic!("{}: layer {layer} is not in STACK", rel.display()));
        let text = std::fs::read_to_string(f).unwrap();
        for target in crate_paths(&code(&text)) {
            let Some(r) = rank(&target) else { continue };
            edges += 1;
            if r > own {
                wrong.push(format!("{} ({layer}) uses crate::{target}", rel.display()));
            }
        }
    }
    assert!(
        edges > 100,
        "only {edges} crate paths found: the scan is broken"
    );
    assert!(
        wrong.is_empty(),
        "imports that go up the stack:\n{}",
        wrong.join("\n")
    );
}

#[test]
fn the_scan_finds_grouped_and_plain_paths() {
    let c = code(
        "use crate::{io::x, plot::{A, B}};\nlet a = crate::scenario::load(); // crate::bench\n",
    );
    assert_eq!(crate_paths(&c), ["io", "plot", "scenario"]);
}
