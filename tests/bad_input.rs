//! Bad input gets one clear error (file, line, field, value), exit code 2 and no partial output;
//! existing outputs are replaced only with --force; time steps beyond the derived limit are refused.

mod common;
use common::quick_with;
use grainspread::io::mcap_check::{open_mcap, McapError};
use grainspread::scenario::parse_str;
use std::path::Path;
use std::process::{Command, Output};

fn bin(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_grainspread"))
        .args(args)
        .output()
        .unwrap()
}

fn stderr(o: &Output) -> String {
    String::from_utf8_lossy(&o.stderr).to_string()
}

fn tiny(dir: &Path) -> std::path::PathBuf {
    let s = common::small("tiny", 40, 0.25);
    let p = dir.join("tiny.ron");
    std::fs::write(&p, s.to_ron()).unwrap();
    p
}

fn partials(dir: &Path) -> Vec<String> {
    std::fs::read_dir(dir)
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().to_string())
        .filter(|n| n.ends_with(".partial"))
        .collect()
}

#[test]
fn every_out_of_range_parameter_is_named_with_its_value_and_line() {
    let cases: &[(&str, &str, &str)] = &[
        ("name: \"quick\"", "name: \"a/b\"", "name"),
        ("density: 1.909859", "density: 0.0", "grains.density"),
        (
            "diameter_max: 1.2",
            "diameter_max: 0.5",
            "grains.diameter_max",
        ),
        (
            "    box: (lx: 300.0, ly: 10.0,",
            "    box: (lx: 300.0, ly: -1.0,",
            "box.ly",
        ),
        ("ly: 10.0, lz: 30.0),", "ly: 10.0, lz: -1.0),", "box.lz"),
        ("heap: Count(3000)", "heap: Count(0)", "grains.heap.Count"),
        ("amplitude: 1.0", "amplitude: -1.0", "drive.amplitude"),
        ("gamma: 1.10,", "gamma: 1e9,", "drive.gamma"),
        ("gamma: 1.10,", "omega: -2.0,", "drive.omega"),
        ("e_t: 0.35", "e_t: 2.0", "contacts.grain_plate.e_t"),
        (
            "mu_p: 0.5),\n    ),",
            "mu_p: 0.5),\n        rolling: (grain_grain: 0.1, grain_plate: -0.1),\n    ),",
            "contacts.rolling.grain_plate",
        ),
        (
            "mu_p: 0.5),\n    ),",
            "mu_p: 0.5),\n        rolling: (grain_grain: 1.5),\n    ),",
            "contacts.rolling.grain_grain",
        ),
        (
            "contact_stiffness: 2.0",
            "contact_stiffness: 0.0",
            "solver.contact_stiffness",
        ),
        (
            "contact_stiffness: 2.0",
            "contact_stiffness: 2.0, contact_damping: -1.0",
            "solver.contact_damping",
        ),
        (
            "contact_stiffness: 2.0",
            "contact_stiffness: 2.0, pgs_iterations: 0",
            "solver.pgs_iterations",
        ),
        (
            "allowed_overlap: 0.001",
            "allowed_overlap: 0.5",
            "solver.allowed_overlap",
        ),
        ("substeps: 4", "substeps: 65", "solver.substeps"),
        ("dt: 0.01", "dt: 0.06", "solver.dt"),
        (
            "ke_threshold: 1e-4",
            "ke_threshold: -1.0",
            "settle.ke_threshold",
        ),
        ("max_time: 60.0", "max_time: -1.0", "settle.max_time"),
        (
            "packing_fraction: 0.6",
            "packing_fraction: 0.9",
            "settle.packing_fraction",
        ),
        (
            "duration_periods: 20.0",
            "duration_periods: inf",
            "duration_periods",
        ),
        (
            "frame_every_eighths: 1",
            "frame_every_eighths: 0",
            "output.frame_every_eighths",
        ),
        (
            "scene_every_frames: 10",
            "scene_every_frames: 0",
            "output.scene_every_frames",
        ),
        (
            "scene_every_frames: 10)",
            "scene_every_frames: 10, grains_every_frames: 0)",
            "output.grains_every_frames",
        ),
        (
            "scene_every_frames: 10)",
            "scene_every_frames: 10, flush_every_samples: 0)",
            "output.flush_every_samples",
        ),
    ];
    for (from, to, field) in cases {
        let e = parse_str(&quick_with(&[(from, to)]), "bad.ron").expect_err(to);
        assert_eq!(&e.field, field, "{to}: {e}");
        assert!(e.line > 0, "{to}: no line: {e}");
        assert!(e.to_string().starts_with("bad.ron:"), "{e}");
    }
}

#[test]
fn malformed_ron_and_missing_fields_name_the_place() {
    // Missing closing parenthesis.
    let text = quick_with(&[(
        "box: (lx: 300.0, ly: 10.0, lz: 30.0)",
        "box: (lx: 300.0, ly: 10.0, lz: 30.0",
    )]);
    let e = parse_str(&text, "bad.ron").unwrap_err();
    assert!(e.line > 0, "{e}");
    // A required field left out.
    let e = parse_str(&quick_with(&[("duration_periods: 20.0,", "")]), "bad.ron").unwrap_err();
    assert!(e.message.contains("duration_periods"), "{e}");
    // Wrong type in a nested enum.
    let e = parse_str(
        &quick_with(&[("plate: Bumpy(lambda: 1.0)", "plate: Bumpy(lambda: \"big\")")]),
        "bad.ron",
    )
    .unwrap_err();
    assert!(e.field.contains("lambda") && e.line > 0, "{e}");
    // An unknown variant.
    let e = parse_str(
        &quick_with(&[("plate: Bumpy(lambda: 1.0)", "plate: Wavy")]),
        "bad.ron",
    )
    .unwrap_err();
    assert!(e.message.contains("Wavy") && e.field == "plate", "{e}");
}

#[test]
fn a_start_file_that_does_not_exist_is_refused_at_its_line() {
    let dir = common::temp_dir("nostart");
    for (start, kind) in [
        (
            "HeapFile(\"nope.heap.json\")",
            "heap file \"nope.heap.json\"",
        ),
        (
            "LammpsData(\"nope.data\")",
            "LAMMPS data file \"nope.data\"",
        ),
    ] {
        let text = quick_with(&[("start: Generated", &format!("start: {start}"))]);
        let line = text.lines().position(|l| l.contains(start)).unwrap() + 1;
        let p = dir.join("start.ron");
        std::fs::write(&p, &text).unwrap();
        let out = dir.join("out");
        for cmd in ["run", "check"] {
            let o = bin(&[cmd, p.to_str().unwrap(), "--out", out.to_str().unwrap()]);
            assert_eq!(o.status.code(), Some(2), "{cmd}: {}", stderr(&o));
            let e = stderr(&o);
            assert!(
                e.contains(&format!("start.ron:{line}:"))
                    && e.contains("field `start`")
                    && e.contains(kind)
                    && e.contains("does not exist"),
                "{cmd}: {e}"
            );
        }
        assert!(!out.exists(), "nothing is written");
    }
}

/// `--set start=...` replaces the file's start before the start file is checked: a scenario whose
/// start path is relative to another folder runs from anywhere with an absolute override, and a
/// missing file named by the override is refused naming the override.
#[test]
fn a_start_set_on_the_command_line_replaces_the_file_s_before_it_is_checked() {
    let dir = common::temp_dir("setstart");
    let text = quick_with(&[("start: Generated", "start: HeapFile(\"nope.heap.json\")")]);
    let p = dir.join("start.ron");
    std::fs::write(&p, &text).unwrap();
    let data = concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/validation/peer/quarter/settled-quarter.data.gz"
    );
    let good = format!("start=LammpsData(\"{data}\")");
    let o = bin(&["check", p.to_str().unwrap(), "--set", &good]);
    assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
    assert!(String::from_utf8_lossy(&o.stdout).contains(data));
    let bad = "start=HeapFile(\"gone.heap.json\")";
    let o = bin(&["check", p.to_str().unwrap(), "--set", bad]);
    assert_eq!(o.status.code(), Some(2), "{}", stderr(&o));
    let e = stderr(&o);
    assert!(
        e.contains(&format!("--set {bad}"))
            && e.contains("field `start`")
            && e.contains("\"gone.heap.json\" does not exist")
            && !e.contains("default value"),
        "{e}"
    );
}

#[test]
fn a_time_step_beyond_the_derived_limit_is_refused_naming_the_limit() {
    let s = parse_str(grainspread::scenario::QUICK_RON, "q").unwrap();
    let lim = grainspread::scenario::dt_limit::DtLimit::of(&s);
    assert!(lim.dt > 0.01 && lim.dt < 0.05, "{lim:?}");
    let over = format!("dt: {:.4}", lim.dt * 1.2);
    let e = parse_str(&quick_with(&[("dt: 0.01", &over)]), "bad.ron").unwrap_err();
    assert_eq!(e.field, "solver.dt", "{e}");
    assert!(e.to_string().contains(&format!("{:.4}", lim.dt)), "{e}");
    // At the limit: accepted. Fewer substeps lower it.
    let at = format!("dt: {}", lim.dt);
    parse_str(&quick_with(&[("dt: 0.01", &at)]), "ok.ron").unwrap();
    let e = parse_str(
        &quick_with(&[("dt: 0.01", &at), ("substeps: 4", "substeps: 1")]),
        "b.ron",
    )
    .unwrap_err();
    assert_eq!(e.field, "solver.dt", "{e}");
    // The CLI: exit 2, the limit in the message.
    let dir = common::temp_dir("dtlimit");
    let p = dir.join("bad.ron");
    std::fs::write(&p, quick_with(&[("dt: 0.01", &over)])).unwrap();
    for cmd in ["check", "run"] {
        let o = bin(&[cmd, p.to_str().unwrap(), "--out", dir.to_str().unwrap()]);
        assert_eq!(o.status.code(), Some(2), "{cmd}");
        assert!(stderr(&o).contains("stable time step"), "{}", stderr(&o));
    }
    assert!(!dir.join("quick.mcap").exists());
}

#[test]
fn settling_and_the_driven_run_have_their_own_time_step_limits() {
    // With settle.dt the driven run's solver.dt is limited by the drive alone (2 a w), the
    // settling step by the fall from the lattice's top.
    let settle = "restitution: 0.0, dt: 0.01)";
    let with = |dt: &str, settle_dt: &str| {
        quick_with(&[
            ("dt: 0.01", dt),
            ("restitution: 0.0)", &settle.replace("0.01", settle_dt)),
        ])
    };
    let s = parse_str(&with("dt: 0.01", "0.01"), "q").unwrap();
    assert_eq!(grainspread::scenario::settling::dt(&s), 0.01);
    let lim = grainspread::scenario::dt_limit::DtLimit::of(&s);
    let drive = 0.13 * 0.8 / (2.0 * 1.10f64.sqrt());
    assert!((lim.dt - drive).abs() < 1e-9, "{lim:?}");
    let fall = lim.settle_dt.unwrap();
    assert!(fall < lim.dt, "{lim:?}");
    // solver.dt above the shared limit but below the drive's: accepted now.
    let dt = format!("dt: {:.4}", 0.95 * lim.dt);
    assert!(parse_str(&quick_with(&[("dt: 0.01", &dt)]), "shared.ron").is_err());
    parse_str(&with(&dt, "0.01"), "ok.ron").unwrap();
    // Above the drive's limit: refused, naming it.
    let e = parse_str(
        &with(&format!("dt: {:.5}", 1.005 * lim.dt), "0.01"),
        "bad.ron",
    )
    .unwrap_err();
    assert_eq!(e.field, "solver.dt", "{e}");
    assert!(e.to_string().contains(&format!("{:.4}", lim.dt)), "{e}");
    // A settling step beyond the fall's limit: refused, naming settle.dt, its value and line.
    let over = format!("{:.4}", 1.2 * fall);
    let e = parse_str(&with("dt: 0.01", &over), "bad.ron").unwrap_err();
    assert_eq!(e.field, "settle.dt", "{e}");
    assert!(e.to_string().contains(&over), "{e}");
    assert!(e.line > 0, "{e}");
    // A run from a heap file does not settle: only the drive's limit applies.
    let heap_start = quick_with(&[
        ("dt: 0.01", &dt),
        ("start: Generated", "start: HeapFile(\"Cargo.toml\")"),
    ]);
    parse_str(&heap_start, "heap.ron").unwrap();
}

#[test]
fn existing_outputs_are_kept_unless_forced() {
    let dir = common::temp_dir("force");
    let scen = tiny(&dir);
    let out = dir.join("out");
    let args = [
        "run",
        scen.to_str().unwrap(),
        "--out",
        out.to_str().unwrap(),
        "--quiet",
    ];
    assert_eq!(bin(&args).status.code(), Some(0));
    let mcap = out.join("tiny.mcap");
    std::fs::write(&mcap, b"the user's file").unwrap();
    let o = bin(&args);
    assert_eq!(o.status.code(), Some(2));
    assert!(
        stderr(&o).contains("tiny.mcap exists") && stderr(&o).contains("--force"),
        "{}",
        stderr(&o)
    );
    assert_eq!(std::fs::read(&mcap).unwrap(), b"the user's file");
    let mut forced = args.to_vec();
    forced.push("--force");
    assert_eq!(bin(&forced).status.code(), Some(0));
    assert!(open_mcap(&mcap).is_ok(), "replaced by a complete log");
    assert!(partials(&out).is_empty());
    // The analysis folder is an output too: with every file gone but it, the run is refused.
    for f in ["tiny.mcap", "tiny.timeseries.csv", "tiny.summary.json"] {
        std::fs::remove_file(out.join(f)).unwrap();
    }
    let o = bin(&args);
    assert_eq!(o.status.code(), Some(2));
    assert!(
        stderr(&o).contains("tiny.analysis exists") && stderr(&o).contains("--force"),
        "{}",
        stderr(&o)
    );
    assert_eq!(bin(&forced).status.code(), Some(0));
}

#[test]
fn an_output_folder_that_cannot_be_written_is_exit_2_with_no_partial_file() {
    let dir = common::temp_dir("unwritable");
    let scen = tiny(&dir);
    // --out names a regular file: the folder cannot be created.
    let blocker = dir.join("blocker");
    std::fs::write(&blocker, b"x").unwrap();
    let o = bin(&[
        "run",
        scen.to_str().unwrap(),
        "--out",
        blocker.to_str().unwrap(),
        "--quiet",
    ]);
    assert_eq!(o.status.code(), Some(2));
    assert!(
        stderr(&o).contains("blocker") && stderr(&o).contains("cannot write"),
        "{}",
        stderr(&o)
    );
    // A read-only folder (skipped when running as root, who may write anywhere).
    let ro = dir.join("ro");
    std::fs::create_dir_all(&ro).unwrap();
    let mut perm = std::fs::metadata(&ro).unwrap().permissions();
    std::os::unix::fs::PermissionsExt::set_mode(&mut perm, 0o555);
    std::fs::set_permissions(&ro, perm).unwrap();
    if std::fs::write(ro.join("probe"), b"").is_err() {
        let o = bin(&[
            "run",
            scen.to_str().unwrap(),
            "--out",
            ro.to_str().unwrap(),
            "--quiet",
        ]);
        assert_eq!(o.status.code(), Some(2), "{}", stderr(&o));
        assert!(partials(&ro).is_empty());
    }
    assert!(partials(&dir).is_empty());
}

#[test]
fn open_mcap_tells_missing_foreign_and_truncated_files_apart() {
    let dir = common::temp_dir("openmcap");
    let e = open_mcap(&dir.join("none.mcap")).err().unwrap();
    assert!(
        matches!(e, McapError::Io { .. }) && e.to_string().contains("none.mcap"),
        "{e}"
    );
    let csv = dir.join("x.mcap");
    std::fs::write(&csv, "t,H,W\n0,1,2\n").unwrap();
    let e = open_mcap(&csv).err().unwrap();
    assert!(matches!(e, McapError::NotMcap { .. }), "{e}");
    assert!(e.to_string().contains("not an MCAP file"), "{e}");
    // A real log, then cut in half.
    let scen = tiny(&dir);
    let out = dir.join("out");
    let o = bin(&[
        "run",
        scen.to_str().unwrap(),
        "--out",
        out.to_str().unwrap(),
        "--quiet",
    ]);
    assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
    let full = open_mcap(&out.join("tiny.mcap")).unwrap();
    let n = full.messages().count() as u64;
    assert!(n > 0 && full.summary.stats.as_ref().unwrap().message_count == n);
    let cut = dir.join("cut.mcap");
    std::fs::write(&cut, &full.bytes[..full.bytes.len() / 2]).unwrap();
    match open_mcap(&cut).err().unwrap() {
        e @ McapError::Truncated { .. } => {
            let m = e.to_string();
            assert!(
                m.contains("truncated") && m.contains("grainspread recover"),
                "{m}"
            );
        }
        e => panic!("{e}"),
    }
    // The CLI's reader of logs (recover) refuses a non-MCAP file with exit 2.
    let o = bin(&["recover", csv.to_str().unwrap()]);
    assert_eq!(o.status.code(), Some(2));
    assert!(stderr(&o).contains("not an MCAP file"), "{}", stderr(&o));
    let o = bin(&["recover", dir.join("none.mcap").to_str().unwrap()]);
    assert_eq!(o.status.code(), Some(2));
    // `analyze` and `export` refuse the truncated log (exit 2, naming it and the way to recover)
    // and write nothing.
    for cmd in ["analyze", "export"] {
        let dest = dir.join(format!("{cmd}-out"));
        let o = bin(&[cmd, cut.to_str().unwrap(), "--out", dest.to_str().unwrap()]);
        assert_eq!(o.status.code(), Some(2), "{cmd}: {}", stderr(&o));
        let e = stderr(&o);
        assert!(
            e.contains("cut.mcap") && e.contains("truncated") && e.contains("grainspread recover"),
            "{cmd}: {e}"
        );
        let written = std::fs::read_dir(&dest).map_or(0, |d| d.count());
        assert_eq!(written, 0, "{cmd} wrote into {}", dest.display());
        let o = bin(&[cmd, csv.to_str().unwrap(), "--out", dest.to_str().unwrap()]);
        assert_eq!(o.status.code(), Some(2), "{cmd}: {}", stderr(&o));
    }
}

#[test]
fn bench_scale_refuses_bad_sizes_and_a_missing_peer() {
    let dir = common::temp_dir("benchscale");
    let table = dir.join("scale.md");
    let t = table.to_str().unwrap();
    let o = bin(&["bench-scale", "--grains", "0", "--table", t]);
    assert_eq!(o.status.code(), Some(2), "{}", stderr(&o));
    assert!(stderr(&o).contains("--grains 0"), "{}", stderr(&o));
    // Ten million grains of the study's shape are wider than the 900 d box.
    let o = bin(&["bench-scale", "--grains", "10000000", "--table", t]);
    assert_eq!(o.status.code(), Some(2), "{}", stderr(&o));
    assert!(stderr(&o).contains("grains.heap.Count"), "{}", stderr(&o));
    let o = bin(&["bench-scale", "--levers", "--grains", "0", "--table", t]);
    assert_eq!(o.status.code(), Some(2), "{}", stderr(&o));
    // --lammps without `lmp` on PATH: refused before anything runs.
    let o = Command::new(env!("CARGO_BIN_EXE_grainspread"))
        .args(["bench-scale", "--lammps", "--grains", "200", "--table", t])
        .env("PATH", dir.to_str().unwrap())
        .output()
        .unwrap();
    assert_eq!(o.status.code(), Some(2), "{}", stderr(&o));
    assert!(
        stderr(&o).contains("`lmp` is not on PATH"),
        "{}",
        stderr(&o)
    );
    assert!(!table.exists(), "nothing is written");
}

#[test]
fn bench_contacts_refuses_a_bad_grid_and_a_bad_override() {
    let dir = common::temp_dir("benchcontacts");
    let table = dir.join("fidelity.md");
    let t = table.to_str().unwrap();
    let o = bin(&["bench-contacts", "--dt", "0", "--table", t]);
    assert_eq!(o.status.code(), Some(2), "{}", stderr(&o));
    assert!(stderr(&o).contains("--dt 0"), "{}", stderr(&o));
    let o = bin(&[
        "bench-contacts",
        "--dt",
        "0.04",
        "--substeps",
        "0",
        "--table",
        t,
    ]);
    assert_eq!(o.status.code(), Some(2), "{}", stderr(&o));
    assert!(stderr(&o).contains("--substeps"), "{}", stderr(&o));
    let o = bin(&[
        "bench-contacts",
        "--set",
        "solver.contact_damping=-1",
        "--table",
        t,
    ]);
    assert_eq!(o.status.code(), Some(2), "{}", stderr(&o));
    assert!(
        stderr(&o).contains("solver.contact_damping"),
        "{}",
        stderr(&o)
    );
    assert!(!table.exists(), "nothing is written");
}

#[test]
fn a_pouring_lattice_taller_than_the_box_is_refused_naming_box_lz() {
    // The study's 47,000 grains pour from a lattice about 93 d tall: lz 30 cannot hold it.
    let dir = common::temp_dir("pour-lz");
    let text = std::fs::read_to_string(concat!(env!("CARGO_MANIFEST_DIR"), "/scenarios/study.ron"))
        .unwrap()
        .replace("lz: 100.0", "lz: 30.0");
    let sc = dir.join("study-lz30.ron");
    std::fs::write(&sc, &text).unwrap();
    let heap = dir.join("h.heap.json");
    for args in [
        vec![
            "prepare",
            sc.to_str().unwrap(),
            "--out",
            heap.to_str().unwrap(),
        ],
        vec!["check", sc.to_str().unwrap()],
    ] {
        let o = bin(&args);
        assert_eq!(o.status.code(), Some(2), "{args:?}: {}", stderr(&o));
        let e = stderr(&o);
        assert!(
            e.contains("study-lz30.ron:")
                && e.contains("field `box.lz`: value 30")
                && e.contains("allowed: [96, inf)"),
            "{e}"
        );
    }
    assert!(
        std::fs::read_dir(&dir).unwrap().count() == 1,
        "nothing written"
    );
}
