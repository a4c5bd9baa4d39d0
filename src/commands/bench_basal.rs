//! `grainspread bench-basal`: the isolating plate test against the peer (see
//! `bench::basal`): runs, table, figures and the peer's shipped summaries.

use super::{load_with, write_table};
use crate::bench::basal::{self, Plan, Run};
use std::path::PathBuf;
use std::process::ExitCode;

/// The command's arguments.
#[derive(Debug, Clone, clap::Args)]
pub struct BasalArgs {
    /// The model and solver of our side (RON).
    #[arg(default_value = "scenarios/basal.ron")]
    pub scenario: PathBuf,
    /// Change a field of the scenario, as in the file: --set solver.impact_speed=0.05 (repeat).
    #[arg(long = "set", value_name = "FIELD.PATH=VALUE")]
    pub set: Vec<String>,
    /// Nominal layer counts (repeat; default 1, 3, 10).
    #[arg(long = "layers", value_name = "N")]
    pub layers: Vec<u32>,
    /// Gamma of the cases (repeat; default 0.62, 1.10, 2.47).
    #[arg(long = "gamma", value_name = "GAMMA")]
    pub gammas: Vec<f64>,
    /// Seeds of the initial velocities (repeat; default 1, 2).
    #[arg(long = "seed", value_name = "SEED")]
    pub seeds: Vec<u64>,
    /// Width of the layer in x, in d.
    #[arg(long, default_value_t = 32.0)]
    pub length: f64,
    /// Plate beyond each end of the layer, in d.
    #[arg(long, default_value_t = 4.0)]
    pub margin: f64,
    /// Half-width of the measured central part, in d.
    #[arg(long, default_value_t = 8.0)]
    pub centre: f64,
    /// Periods discarded before the measurement.
    #[arg(long, default_value_t = 2.0)]
    pub transient: f64,
    /// Periods measured.
    #[arg(long, default_value_t = 5.0)]
    pub measured: f64,
    /// Run the peer (LAMMPS: `lmp` and `mpirun` on PATH) and write its summaries to
    /// --peer-summaries; without it the peer's side is read from there.
    #[arg(long)]
    pub lammps: bool,
    /// The folder of the peer's `in.common` and `params.in`.
    #[arg(long, default_value = "validation/peer/lammps")]
    pub peer: PathBuf,
    /// MPI ranks of the peer.
    #[arg(long, default_value_t = 2)]
    pub ranks: usize,
    /// Where the table goes (figures, JSON and the peer's summaries beside it).
    #[arg(long, default_value = "validation/peer/basal/basal.md")]
    pub table: PathBuf,
    /// The peer's summaries: written with --lammps, compared with otherwise.
    #[arg(long, default_value = "validation/peer/basal/basal_peer.json")]
    pub peer_summaries: PathBuf,
}

/// Runs the command; `out` holds the working files (`<out>/basal-work/`).
pub fn bench_basal_cmd(a: BasalArgs, out: &std::path::Path) -> ExitCode {
    let (s, _) = match load_with(&a.scenario, &a.set) {
        Ok(v) => v,
        Err(code) => return code,
    };
    let gammas = if a.gammas.is_empty() {
        vec![0.62, 1.10, 2.47]
    } else {
        a.gammas.clone()
    };
    if let Some(g) = gammas.iter().find(|g| !(**g > 0.0 && g.is_finite())) {
        eprintln!("error: --gamma {g}: must be > 0");
        return ExitCode::from(2);
    }
    for (name, v) in [("--transient", a.transient), ("--measured", a.measured)] {
        if !(v.is_finite() && v >= 0.0) || (name == "--measured" && v < 1.0) {
            eprintln!("error: {name} {v}: periods must be >= 0 (--measured >= 1)");
            return ExitCode::from(2);
        }
    }
    if a.ranks == 0 {
        eprintln!("error: --ranks 0: at least 1");
        return ExitCode::from(2);
    }
    let plan = Plan {
        layers: if a.layers.is_empty() {
            vec![1, 3, 10]
        } else {
            a.layers.clone()
        },
        gammas,
        seeds: if a.seeds.is_empty() {
            vec![1, 2]
        } else {
            a.seeds.clone()
        },
        length: a.length,
        margin: a.margin,
        transient: a.transient,
        measured: a.measured,
        x_half: a.centre,
        lammps: a.lammps,
        peer_inputs: a.peer.clone(),
        ranks: a.ranks,
        work: out.join("basal-work"),
    };
    // Every layer count fits before anything runs.
    for &l in &plan.layers {
        if let Err(e) = basal::layer_box(&s, &plan, l) {
            eprintln!("error: {}: {e}", a.scenario.display());
            return ExitCode::from(2);
        }
    }
    let dir = a
        .table
        .parent()
        .filter(|d| !d.as_os_str().is_empty())
        .map_or_else(|| PathBuf::from("."), |d| d.to_path_buf());
    // Without the peer, its shipped side must exist before anything runs.
    let shipped = if plan.lammps {
        Vec::new()
    } else {
        match basal::shipped_peer(&a.peer_summaries) {
            Ok(r) => r,
            Err(e) => {
                eprintln!("error: {e}");
                return ExitCode::from(2);
            }
        }
    };
    let t0 = std::time::Instant::now();
    let mut runs = match basal::run_all(&s, &plan, |m| eprintln!("{m}")) {
        Ok(r) => r,
        Err(e) => {
            eprintln!("error: {e}");
            // A missing peer or a data file LAMMPS rejects is bad input.
            return ExitCode::from(2);
        }
    };
    if plan.lammps {
        let peer: Vec<&Run> = runs.iter().filter(|r| r.code == "peer").collect();
        let json = serde_json::to_string_pretty(&peer).unwrap_or_default();
        let p = &a.peer_summaries;
        if let Err(e) = p
            .parent()
            .filter(|d| !d.as_os_str().is_empty())
            .map_or(Ok(()), std::fs::create_dir_all)
            .and_then(|_| crate::io::atomic_file::AtomicFile::write_all(p, json.as_bytes()))
        {
            eprintln!("error: cannot write {}: {e}", p.display());
            return ExitCode::from(1);
        }
    } else {
        runs.extend(shipped.into_iter().filter(|p| {
            plan.layers.contains(&p.layers)
                && plan.seeds.contains(&p.seed)
                && plan.gammas.iter().any(|g| (g - p.gamma).abs() < 1e-9)
        }));
    }
    let rows = basal::report::rows(&runs);
    let command = std::env::args()
        .map(|a| if a.contains(' ') { format!("'{a}'") } else { a })
        .collect::<Vec<_>>()
        .join(" ")
        .replace('\n', " ");
    let setup = format!(
        "Each case: a layer {} d wide, Ly {} (periodic), on the lambda plate of the scenario `{}`{}, \
         plate reaching {} d beyond each end, frictionless x walls (moving with the plate) half a diameter \
         beyond them; the grains start on a lattice at rest (random velocity \
         +-{} sqrt(g d), the seed), fall when the drive starts, {} periods are discarded and {} measured. \
         Grain quantities over the central |x| < {} d; the bottom layer is the grains whose centre is \
         below {:.2} d (plate spheres' centres at 0); the plate's force is on all grains (window 0.01). \
         The peer: LAMMPS `pair_style granular` with the repository's `validation/peer/lammps/params.in`, \
         dt 1e-4, {} MPI ranks. Wall time of the whole command: {:.0} s.",
        plan.length,
        s.domain.ly,
        a.scenario.display(),
        if a.set.is_empty() { String::new() } else { format!(" with {}", a.set.join(", ")) },
        plan.margin,
        basal::layer::KICK,
        plan.transient,
        plan.measured,
        plan.x_half,
        basal::measure(&s, &plan, 1.0).z_bottom,
        plan.ranks,
        t0.elapsed().as_secs_f64()
    );
    let md = basal::report::markdown(&runs, &rows, &command, &setup);
    print!("{md}");
    let code = write_table(&a.table, &md);
    if code != ExitCode::SUCCESS {
        return code;
    }
    let stem = a
        .table
        .file_stem()
        .map_or("basal".into(), |s| s.to_string_lossy().to_string());
    let json = serde_json::json!({ "runs": runs, "rows": rows });
    if let Err(e) = crate::io::atomic_file::AtomicFile::write_all(
        &dir.join(format!("{stem}.json")),
        serde_json::to_string_pretty(&json)
            .unwrap_or_default()
            .as_bytes(),
    ) {
        eprintln!(
            "error: cannot write the JSON beside {}: {e}",
            a.table.display()
        );
        return ExitCode::from(1);
    }
    match basal::report::plots(&runs, &dir, &stem) {
        Ok(files) => eprintln!("wrote {} figures in {}", files.len(), dir.display()),
        Err(e) => {
            eprintln!("error: the figures: {e}");
            return ExitCode::from(1);
        }
    }
    let counted = rows.iter().filter(|r| r.pass.is_some()).count();
    let passed = rows.iter().filter(|r| r.pass == Some(true)).count();
    eprintln!("bench-basal: {passed} of {counted} compared quantities within tolerance");
    ExitCode::SUCCESS
}
