//! Helpers shared by the integration tests.
#![allow(dead_code)]

use grainspread::scenario::{parse_str, Scenario};

/// The embedded quick scenario with RON overrides applied by text substitution.
pub fn quick_with(replacements: &[(&str, &str)]) -> String {
    let mut text = grainspread::scenario::QUICK_RON.to_string();
    for (from, to) in replacements {
        assert!(text.contains(from), "quick.ron has no `{from}`");
        text = text.replacen(from, to, 1);
    }
    text
}

pub fn scenario(replacements: &[(&str, &str)]) -> Scenario {
    parse_str(&quick_with(replacements), "test.ron").expect("valid test scenario")
}

/// A small, short scenario for end-to-end tests.
pub fn small(name: &str, grains: u64, periods: f64) -> Scenario {
    let count = format!("heap: Count({grains})");
    let dur = format!("duration_periods: {periods}");
    let nm = format!("name: \"{name}\"");
    scenario(&[
        ("name: \"quick\"", &nm),
        ("heap: Count(3000)", &count),
        (
            "box: (lx: 300.0, ly: 10.0, lz: 30.0)",
            "box: (lx: 100.0, ly: 4.0, lz: 30.0)",
        ),
        ("duration_periods: 20.0", &dur),
        (
            "output: (frame_every_eighths: 1, scene_every_frames: 10)",
            "output: (frame_every_eighths: 2, scene_every_frames: 2)",
        ),
    ])
}

pub fn temp_dir(name: &str) -> std::path::PathBuf {
    let d = std::env::temp_dir().join(format!("grainspread-test-{name}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    d
}
