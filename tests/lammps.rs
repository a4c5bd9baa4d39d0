//! LAMMPS interop: data-file import -> export -> import keeps every value; bad files get an error
//! naming the line; a dump we write is read by an independent parser (tests/python/check_dump.py,
//! written from LAMMPS' documented dump format); a run starts from a LAMMPS data file; an MCAP
//! log exports to dumps that hold the logged values.

mod common;
use grainspread::io::lammps_data::{self, LammpsData};
use grainspread::io::lammps_dump;
use grainspread::pipeline::run::{run, RunOptions};
use grainspread::scenario::Start;
use std::path::Path;

const SMALL: &str = include_str!("data/small_pile.data");

/// The same data as LAMMPS' write_data writes it: image flags and a Velocities section.
fn with_images_and_velocities() -> String {
    let d = lammps_data::parse(SMALL, "small_pile.data").unwrap();
    let mut text = String::new();
    let mut in_atoms = false;
    for l in SMALL.lines() {
        if l.starts_with("Atoms") {
            in_atoms = true;
            text.push_str(l);
        } else if in_atoms && l.split_whitespace().count() == 7 {
            let id: i64 = l.split_whitespace().next().unwrap().parse().unwrap();
            text.push_str(&format!("{l} {} 0 {}", id % 3 - 1, -(id % 2)));
        } else {
            text.push_str(l);
        }
        text.push('\n');
    }
    text.push_str("\nVelocities\n\n");
    for a in &d.atoms {
        let k = a.id as f64;
        text.push_str(&format!(
            "{} {} {} {} {} {} {}\n",
            a.id,
            0.01 * k,
            -0.5e-3 * k,
            1.0 / 3.0,
            k * 1e-7,
            -2.5,
            0.125
        ));
    }
    text
}

fn same_content(a: &LammpsData, b: &LammpsData) {
    assert_eq!(a.title, b.title);
    assert_eq!(a.atom_types, b.atom_types);
    assert_eq!(a.bounds, b.bounds);
    assert_eq!(a.has_velocities, b.has_velocities);
    assert_eq!(a.atoms, b.atoms);
}

#[test]
fn data_import_export_import_keeps_every_value() {
    for (name, text) in [
        ("plain", SMALL.to_string()),
        ("images+velocities", with_images_and_velocities()),
    ] {
        let a = lammps_data::parse(&text, name).unwrap();
        assert_eq!(a.atoms.len(), 296, "{name}");
        assert_eq!(a.atoms.iter().filter(|x| x.kind == 1).count(), 164);
        assert_eq!(a.bounds, [[-20.0, 20.0], [0.0, 4.0], [-1.0, 30.0]]);
        let b = lammps_data::parse(&a.to_text(), "exported").unwrap();
        same_content(&a, &b);
        // and a second time: the text is a fixed point
        assert_eq!(a.to_text(), b.to_text());
    }
    let v = lammps_data::parse(&with_images_and_velocities(), "v").unwrap();
    assert!(v.has_velocities);
    let a7 = v.atoms.iter().find(|a| a.id == 7).unwrap();
    assert_eq!(a7.velocity, [0.07, -3.5e-3, 1.0 / 3.0]);
    assert_eq!(a7.omega, [7e-7, -2.5, 0.125]);
    assert_eq!(a7.image, Some([0, 0, -1]));
}

#[test]
fn bad_data_files_name_the_line() {
    let cases: Vec<(String, usize, &str)> = vec![
        (
            SMALL.replacen("Atoms # sphere", "Atoms # atomic", 1),
            10,
            "atom style `atomic`",
        ),
        (
            SMALL.replacen("2 atom types", "3 atom types", 1),
            4,
            "3 atom types",
        ),
        (
            SMALL.replacen("0 4 ylo yhi", "0 4 0.5 ylo yhi", 1),
            7,
            "expected `lo hi ylo yhi`",
        ),
        (
            SMALL.replacen("-20 20 xlo xhi", "-20 20 xlo xhi\n0 0 0 xy xz yz", 1),
            7,
            "triclinic",
        ),
        (
            SMALL.replacen("1 2 1.000000 1.909859", "1 2 abc 1.909859", 1),
            12,
            "diameter: `abc`",
        ),
        (
            SMALL.replacen("1 2 1.000000 1.909859", "1 2 -1.0 1.909859", 1),
            12,
            "must be > 0",
        ),
        (
            SMALL.replacen("1 2 1.000000 1.909859", "1 3 1.0 1.909859", 1),
            12,
            "atom type 3",
        ),
        (
            SMALL.replacen("1 2 1.000000 1.909859 -17.600000", "1 2 1.0 1.909859", 1),
            12,
            "6 columns",
        ),
        (
            SMALL.replacen("1 2 1.000000 1.909859 -17.600000", "1 2 1.0 1.9 nan", 1),
            12,
            "not finite",
        ),
        (
            SMALL.replacen("296 atoms", "297 atoms", 1),
            307,
            "ends after 296 of the 297 atoms",
        ),
        (
            SMALL.replacen("2 2 1.000000", "1 2 1.000000", 1),
            13,
            "atom id 1 appears twice",
        ),
        (
            format!("{SMALL}\nBonds\n\n1 1 1 2\n"),
            309,
            "section `Bonds` is not supported",
        ),
        (
            SMALL.replacen("296 atoms", "296 atoms\n4 bonds", 1),
            4,
            "molecular topology",
        ),
        (
            SMALL.replacen("296 atoms", "296 widgets", 1),
            3,
            "unsupported header line",
        ),
        (SMALL.replacen("296 atoms\n", "", 1), 0, "no `N atoms` line"),
        (String::new(), 0, "empty file"),
    ];
    for (text, line, want) in cases {
        let e = lammps_data::parse(&text, "bad.data").expect_err(want);
        assert_eq!(e.line, line, "{want}: {e}");
        assert!(e.to_string().contains(want), "{want}: {e}");
        assert!(
            e.to_string().starts_with(&format!("bad.data:{line}:")),
            "{e}"
        );
    }
    // Scenario mismatches name the atom's line too.
    let s = common::small("lmp", 164, 0.25);
    let wrong_density = SMALL.replacen("\n170 1 ", "\n170 1 1.0 2.5 0 1 5 #", 1);
    let d = lammps_data::parse(&wrong_density, "dens.data").unwrap();
    let line = d.atom_lines[d.atoms.iter().position(|a| a.id == 170).unwrap()];
    let e = d.to_scene_parts(&s, "dens.data").unwrap_err();
    assert_eq!(e.line, line);
    assert!(e.to_string().contains("density 2.5 differs"), "{e}");
    let mut smooth = s.clone();
    smooth.plate = grainspread::scenario::Plate::Smooth;
    let e = lammps_data::parse(SMALL, "p.data")
        .unwrap()
        .to_scene_parts(&smooth, "p.data")
        .unwrap_err();
    assert!(e.to_string().contains("plate is Smooth"), "{e}");
}

fn python_check(dump: &Path, expected: &serde_json::Value, dir: &Path) {
    let exp = dir.join("expected_dump.json");
    std::fs::write(&exp, expected.to_string()).unwrap();
    let script = concat!(env!("CARGO_MANIFEST_DIR"), "/tests/python/check_dump.py");
    match std::process::Command::new("python3")
        .args([script, dump.to_str().unwrap(), exp.to_str().unwrap()])
        .output()
    {
        Ok(o) => assert!(
            o.status.success(),
            "python dump reader: {}{}",
            String::from_utf8_lossy(&o.stderr),
            String::from_utf8_lossy(&o.stdout)
        ),
        Err(e) if std::env::var_os("CI").is_none() => eprintln!("SKIPPED: no python3: {e}"),
        Err(e) => panic!("python3 missing in CI: {e}"),
    }
}

fn expected_json(f: &lammps_dump::DumpFrame) -> serde_json::Value {
    serde_json::json!({
        "timestep": f.timestep, "flags": f.flags, "bounds": f.bounds,
        "atoms": f.atoms.iter().map(|a| serde_json::json!([
            a.id, a.kind, a.position[0], a.position[1], a.position[2],
            a.velocity[0], a.velocity[1], a.velocity[2], a.radius])).collect::<Vec<_>>(),
    })
}

#[test]
fn a_run_starts_from_a_lammps_file_and_its_mcap_exports_to_dumps_an_independent_reader_parses() {
    let dir = common::temp_dir("lammps-run");
    let data_path = dir.join("pile.data");
    std::fs::write(&data_path, with_images_and_velocities()).unwrap();
    let mut s = common::small("fromlammps", 100, 0.25);
    s.start = Start::LammpsData(data_path.display().to_string());
    s.output.lammps_dump = true;
    let opts = RunOptions::in_dir(&dir);
    let summary = run(&s, &s.to_ron(), &opts).expect("runs from the data file");
    // The file's grains and plate, not the scenario's count or generated plate.
    assert_eq!(summary.n_grains, 164);
    assert_eq!(summary.n_plate_spheres, 132);
    assert!(summary.settle.is_none(), "a file start is not re-settled");

    // `analyze` of the log measures on the file's plate, as the live run did: the same series
    // (the scenario's own generated plate is another one, so the floor would differ).
    let file = lammps_data::parse(&with_images_and_velocities(), "d").unwrap();
    let file_plate: Vec<_> = file.atoms.iter().filter(|a| a.kind == 2).collect();
    let generated = grainspread::geometry::plate::bumps(&s);
    let same_plate = generated.len() == file_plate.len()
        && generated.iter().zip(&file_plate).all(|(g, a)| {
            (0..3).all(|k| (g.centre[k] - a.position[k]).abs() < 1e-6)
                && (2.0 * g.radius - a.diameter).abs() < 1e-6
        });
    assert!(
        !same_plate,
        "the test needs a file plate other than the generated one"
    );
    let again = dir.join("from-log");
    grainspread::pipeline::analyze::analyze_log(&dir.join("fromlammps.mcap"), &again, |_| {})
        .expect("analyze the log");
    for f in ["series.csv", "profiles.csv", "analysis.json"] {
        let live = std::fs::read(dir.join("fromlammps.analysis").join(f)).unwrap();
        let replay = std::fs::read(again.join(f)).unwrap();
        assert!(
            live == replay,
            "{f} differs between the live run and `analyze`"
        );
    }

    // The run's own dump of frame 0 holds the file's positions (grains at t = 0, lab frame).
    let data = lammps_data::parse(&with_images_and_velocities(), "d").unwrap();
    let dump0 = dir.join("fromlammps.dumps/fromlammps.000000.dump");
    let f0 = &lammps_dump::parse(&std::fs::read_to_string(&dump0).unwrap()).unwrap()[0];
    let grains: Vec<_> = data.atoms.iter().filter(|a| a.kind == 1).collect();
    assert_eq!(f0.atoms.len(), 296);
    for (a, g) in f0.atoms.iter().zip(&grains) {
        for k in 0..3 {
            assert_eq!(a.position[k] as f32, g.position[k] as f32, "atom {}", g.id);
        }
        assert_eq!(a.radius as f32, (g.diameter / 2.0) as f32);
    }
    assert_eq!(f0.bounds[0], [-20.0, 20.0]);
    // y is periodic: `pp`, so that OVITO and LAMMPS wrap it (x and z shrink-wrapped).
    assert_eq!(f0.flags, "mm pp mm");
    python_check(&dump0, &expected_json(f0), &dir);

    // `grainspread export LOG.mcap --out DIR`: one dump per frame, equal to the run's own dumps.
    let out = dir.join("exported");
    let st = std::process::Command::new(env!("CARGO_BIN_EXE_grainspread"))
        .args([
            "export",
            dir.join("fromlammps.mcap").to_str().unwrap(),
            "--out",
            out.to_str().unwrap(),
        ])
        .output()
        .unwrap();
    assert!(
        st.status.success(),
        "{}",
        String::from_utf8_lossy(&st.stderr)
    );
    let mut n = 0;
    for k in 0..summary.frames {
        let a = std::fs::read_to_string(out.join(format!("fromlammps.{k:06}.dump"))).unwrap();
        let b =
            std::fs::read_to_string(dir.join(format!("fromlammps.dumps/fromlammps.{k:06}.dump")))
                .unwrap();
        let (fa, fb) = (
            &lammps_dump::parse(&a).unwrap()[0],
            &lammps_dump::parse(&b).unwrap()[0],
        );
        assert_eq!(fa.timestep, fb.timestep);
        assert_eq!(fa.atoms.len(), fb.atoms.len());
        // grains exactly; plate spheres to the f64 -> scene-sphere round trip of the MCAP
        for (x, y) in fa.atoms.iter().zip(&fb.atoms) {
            if x.kind == 1 {
                assert_eq!(x, y);
            } else {
                for c in 0..3 {
                    assert!((x.position[c] - y.position[c]).abs() < 1e-9);
                }
                assert!((x.radius - y.radius).abs() < 1e-9);
            }
        }
        n += 1;
    }
    assert_eq!(
        n, 2,
        "0.25 T with frames every 2/8 T -> frames at 0 and T/4"
    );

    // Exit code 2 and the line for a bad data file.
    let bad = dir.join("bad.data");
    std::fs::write(&bad, SMALL.replacen("Atoms # sphere", "Atoms # bond", 1)).unwrap();
    let mut sb = s.clone();
    sb.start = Start::LammpsData(bad.display().to_string());
    // the earlier run's outputs are there (issue 8: kept unless --force)
    let o = common::run_cli_forced(&sb, &dir, "bad.ron");
    assert_eq!(o.status.code(), Some(2));
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(
        err.contains("bad.data:10: atom style `bond` is not supported"),
        "{err}"
    );
}

/// LAMMPS itself (`lmp`, e.g. `apt-get install lammps`) reads our data file, and its own dump of
/// it holds our values; its `write_data` output is read back by our importer with the same
/// positions. Skipped with a message where `lmp` is not installed.
#[test]
fn lammps_itself_reads_our_data_file_and_we_read_its_write_data() {
    let dir = common::temp_dir("lammps-peer");
    let ours = lammps_data::parse(&with_images_and_velocities(), "ours").unwrap();
    std::fs::write(dir.join("ours.data"), ours.to_text()).unwrap();
    let input = "units lj\natom_style sphere\natom_modify map array\nboundary m p m\n\
                 read_data ours.data\n\
                 write_dump all custom lmp.dump id type x y z vx vy vz radius modify sort id format float %.17g\n\
                 write_data lmp.data\n";
    std::fs::write(dir.join("in.check"), input).unwrap();
    let out = match std::process::Command::new("lmp")
        .args(["-in", "in.check", "-log", "none"])
        .current_dir(&dir)
        .output()
    {
        Ok(o) => o,
        Err(e) => {
            eprintln!("SKIPPED: LAMMPS (lmp) not installed: {e}");
            return;
        }
    };
    assert!(
        out.status.success(),
        "lmp: {}",
        String::from_utf8_lossy(&out.stdout)
    );
    let dump = lammps_dump::parse(&std::fs::read_to_string(dir.join("lmp.dump")).unwrap()).unwrap();
    assert_eq!(dump[0].atoms.len(), ours.atoms.len());
    for (d, a) in dump[0].atoms.iter().zip(&ours.atoms) {
        assert_eq!((d.id, d.kind), (a.id, a.kind));
        assert_eq!(d.position, a.position, "atom {}", a.id);
        assert_eq!(d.velocity, a.velocity, "atom {}", a.id);
        assert_eq!(d.radius, a.diameter / 2.0, "atom {}", a.id);
    }
    let mut back = lammps_data::read(&dir.join("lmp.data")).unwrap();
    back.atoms.sort_by_key(|a| a.id);
    assert!(back.title.starts_with("LAMMPS data file via write_data"));
    assert_eq!(back.atoms.len(), ours.atoms.len());
    for (b, a) in back.atoms.iter().zip(&ours.atoms) {
        assert_eq!(
            (b.id, b.kind, b.position, b.diameter),
            (a.id, a.kind, a.position, a.diameter)
        );
        assert_eq!(
            (b.velocity, b.omega),
            (a.velocity, a.omega),
            "atom {}",
            a.id
        );
        // LAMMPS keeps mass, not density: the density comes back to the last bits
        assert!((b.density - a.density).abs() < 1e-12 * a.density);
    }
}
