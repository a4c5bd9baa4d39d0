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

/// The figures every run's analysis draws whatever its times (the velocity figures add one per
/// field time: `velocity_map_<t>T`, `velocity_profiles_<t>T`).
pub const RUN_FIGURES: [&str; 8] = [
    "profiles",
    "normalised_profiles",
    "height_width",
    "spreading_loglog",
    "w_cubed",
    "packing_fraction",
    "basal_friction",
    "kinetic_energy",
];

pub fn temp_dir(name: &str) -> std::path::PathBuf {
    let d = std::env::temp_dir().join(format!("grainspread-test-{name}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    d
}

/// The fuzz tests the LAMMPS reader and the scenario parser share, each giving its input to
/// `$check` (1000 cases each): `arbitrary_text_never_panics`, and `$mutated`, `$source` with one
/// to five character edits (`mutate`) at offsets below `$span`.
#[macro_export]
macro_rules! text_fuzz_tests {
    ($check:ident, $source:expr, $span:expr, $mutated:ident) => {
        proptest! {
            #![proptest_config(ProptestConfig { cases: 1000, ..ProptestConfig::default() })]

            #[test]
            fn arbitrary_text_never_panics(text in "\\PC{0,300}") {
                $check(&text);
            }

            #[test]
            fn $mutated(
                edits in proptest::collection::vec((0usize..$span, 0usize..4, any::<char>()), 1..6)
            ) {
                $check(&$crate::common::mutate($source, &edits));
            }
        }
    };
}

/// Character-level edits of `text` for fuzzing: (position, kind, char) with kind 0 delete,
/// 1 insert, 2 replace, 3 truncate (positions wrap around the text's length).
pub fn mutate(text: &str, edits: &[(usize, usize, char)]) -> String {
    let mut text: Vec<char> = text.chars().collect();
    for &(pos, kind, c) in edits {
        let at = pos % (text.len() + 1);
        match kind {
            0 if at < text.len() => {
                text.remove(at);
            }
            1 => text.insert(at, c),
            2 if at < text.len() => text[at] = c,
            _ => text.truncate(at),
        }
    }
    text.into_iter().collect()
}

/// Number-like tokens for fuzzing numeric fields: any f64 and i64, infinities, NaN, overflow,
/// negative zero, and a few that are not numbers at all.
pub fn fuzz_numbers() -> impl proptest::strategy::Strategy<Value = String> {
    use proptest::prelude::*;
    prop_oneof![
        any::<f64>().prop_map(|v| format!("{v:?}")),
        any::<i64>().prop_map(|v| v.to_string()),
        Just("inf".to_string()),
        Just("-inf".to_string()),
        Just("NaN".to_string()),
        Just("nan".to_string()),
        Just("1e400".to_string()),
        Just("-0.0".to_string()),
        Just("0".to_string()),
        Just("x".to_string()),
        Just("\"text\"".to_string()),
        Just("()".to_string()),
        Just(String::new()),
    ]
}

/// Writes `s` to `<dir>/<file>` and runs `grainspread run` on it with `--out dir --quiet
/// --force` (earlier outputs in `dir` are replaced): the CLI's output, exit code included.
pub fn run_cli_forced(s: &Scenario, dir: &std::path::Path, file: &str) -> std::process::Output {
    let ron = dir.join(file);
    std::fs::write(&ron, s.to_ron()).unwrap();
    std::process::Command::new(env!("CARGO_BIN_EXE_grainspread"))
        .args([
            "run",
            ron.to_str().unwrap(),
            "--out",
            dir.to_str().unwrap(),
            "--quiet",
            "--force",
        ])
        .output()
        .unwrap()
}

/// A 150-grain scenario of half a period: a couple of seconds per run (the sweeps' base).
pub const TINY: &str = r#"(
    name: "tiny",
    grains: (heap: Count(150)),
    box: (lx: 100.0, ly: 4.0, lz: 30.0),
    plate: Bumpy(lambda: 1.0),
    drive: (amplitude: 1.0, gamma: 1.10),
    duration_periods: 0.5,
    output: (frame_every_eighths: 2, scene_every_frames: 2),
)
"#;

/// `grainspread ARGS` in `dir` on one thread: exit code, stdout, stderr.
pub fn grainspread_in(dir: &std::path::Path, args: &[&str]) -> (i32, String, String) {
    let o = std::process::Command::new(env!("CARGO_BIN_EXE_grainspread"))
        .current_dir(dir)
        .args(args)
        .env("RAYON_NUM_THREADS", "1")
        .output()
        .unwrap();
    (
        o.status.code().unwrap_or(-1),
        String::from_utf8_lossy(&o.stdout).to_string(),
        String::from_utf8_lossy(&o.stderr).to_string(),
    )
}

/// A small preparation's scenario (`small`, 6 shake periods) written to `dir/<name>.ron`.
pub fn small_prep_file(dir: &std::path::Path, name: &str, grains: u64) -> std::path::PathBuf {
    small_prep_file_of(dir, &small_prep(name, grains))
}

/// The small scenario with `grains` grains and 6 shake periods (what `small_prep_file` writes).
pub fn small_prep(name: &str, grains: u64) -> Scenario {
    let mut s = small(name, grains, 1.0);
    s.preparation.shake_periods = 6.0;
    s
}

/// Writes scenario `s` to `dir/<its name>.ron` and returns the path.
pub fn small_prep_file_of(dir: &std::path::Path, s: &Scenario) -> std::path::PathBuf {
    let name = &s.name;
    let sc = dir.join(format!("{name}.ron"));
    std::fs::write(&sc, s.to_ron()).unwrap();
    sc
}

/// `grainspread prepare SCENARIO --quiet --out HEAP EXTRA...`.
pub fn prepare(
    scenario: &std::path::Path,
    heap: &std::path::Path,
    extra: &[&str],
) -> std::process::Output {
    std::process::Command::new(env!("CARGO_BIN_EXE_grainspread"))
        .args(["prepare", scenario.to_str().unwrap(), "--quiet", "--out"])
        .arg(heap)
        .args(extra)
        .output()
        .unwrap()
}

/// How far apart two relayed states are (rows of `pipeline::grain_motion::rows`, grain by
/// grain): max |dx| in d, max |dv| and max |v| in sqrt(g d), and rms dv / rms v.
pub fn state_difference(a: &[[f32; 13]], b: &[[f32; 13]]) -> (f32, f32, f32, f64) {
    let (mut dx, mut dv, mut vmax, mut dv2, mut v2) = (0.0f32, 0.0f32, 0.0f32, 0.0f64, 0.0f64);
    for (p, q) in a.iter().zip(b) {
        for k in 0..3 {
            dx = dx.max((p[k] - q[k]).abs());
            dv = dv.max((p[7 + k] - q[7 + k]).abs());
            vmax = vmax.max(p[7 + k].abs());
            dv2 += ((p[7 + k] - q[7 + k]) as f64).powi(2);
            v2 += (p[7 + k] as f64).powi(2);
        }
    }
    (dx, dv, vmax, (dv2 / v2).sqrt())
}

/// The grains of the relay at `path` (a preparation's or a run's), and its time t.
pub fn relay_states(path: &std::path::Path) -> (f64, Vec<[f32; 13]>) {
    let r = grainspread::io::checkpoint_file::read(path).unwrap();
    if r.header.kind == grainspread::pipeline::run_relay::KIND {
        grainspread::pipeline::run_relay::grain_states(&r).unwrap()
    } else {
        grainspread::pipeline::prepare::relay::grain_states(&r).unwrap()
    }
}

/// `grainspread relay ACTION FROM TO --force`, which must succeed.
pub fn relay_ok(action: &str, from: &std::path::Path, to: &std::path::Path) {
    let o = std::process::Command::new(env!("CARGO_BIN_EXE_grainspread"))
        .args(["relay", action])
        .args([from, to])
        .arg("--force")
        .output()
        .unwrap();
    assert!(
        o.status.success(),
        "{}{}",
        String::from_utf8_lossy(&o.stdout),
        String::from_utf8_lossy(&o.stderr)
    );
}

/// Relays the checkpoint `ck_a` (of `n` grains) to `ck_b` through relays in `dir`, checks the
/// round trip (the same t, every grain's pose, v and w bit for bit), takes one step from each and
/// returns how far apart they are then (`state_difference`).
pub fn relay_round_trip_and_step(
    dir: &std::path::Path,
    ck_a: &std::path::Path,
    ck_b: &std::path::Path,
    n: usize,
) -> (f32, f32, f32, f64) {
    let pack = |ck: &std::path::Path, name: &str| {
        let r = dir.join(name);
        relay_ok("pack", ck, &r);
        (r.clone(), relay_states(&r))
    };
    let (relay, packed) = pack(ck_a, "a.relay");
    relay_ok("unpack", &relay, ck_b);
    let (_, unpacked) = pack(ck_b, "b0.relay");
    assert_eq!(packed.0, unpacked.0);
    assert_eq!(packed.1.len(), n);
    assert!(packed.1 == unpacked.1, "the unpacked state differs");
    // One step on from each: only the contacts' warm start and age differ.
    for ck in [ck_a, ck_b] {
        let o = std::process::Command::new(env!("CARGO_BIN_EXE_grainspread"))
            .args([
                "resume",
                ck.to_str().unwrap(),
                "--quiet",
                "--max-steps",
                "1",
            ])
            .output()
            .unwrap();
        assert_eq!(
            o.status.code(),
            Some(75),
            "{}",
            String::from_utf8_lossy(&o.stderr)
        );
    }
    let (_, (ta, sa)) = pack(ck_a, "a1.relay");
    let (_, (tb, sb)) = pack(ck_b, "b1.relay");
    assert_eq!(ta, tb);
    assert!(ta > packed.0);
    state_difference(&sa, &sb)
}
