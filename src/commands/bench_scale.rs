//! `grainspread bench-scale`: the driven run's cost at the study's sizes (and the peer's), or
//! with `--levers` speed against error of the levers on the largest heap.

use super::bench::print_sweep;
use super::{load, load_with};
use crate::scenario::{self, Scenario};
use std::path::{Path, PathBuf};
use std::process::ExitCode;

/// `grainspread bench-scale`: the sizes, or the levers with `--levers`, inside a pool of
/// `--threads` threads when given.
#[allow(clippy::too_many_arguments)]
pub fn bench_scale_or_levers(
    scenario: PathBuf,
    grains: Vec<u64>,
    periods: Option<f64>,
    cache: Option<PathBuf>,
    lammps: bool,
    peer: PathBuf,
    levers: bool,
    threads: Option<usize>,
    table: PathBuf,
    set: Vec<String>,
    lever: Vec<String>,
) -> ExitCode {
    if threads == Some(0) {
        eprintln!("error: --threads 0: at least one thread");
        return ExitCode::from(2);
    }
    let bench = move || {
        if levers {
            bench_levers_cmd(
                &scenario,
                &set,
                &lever,
                grains,
                periods,
                cache,
                &levers_table(table),
            )
        } else {
            bench_scale_cmd(
                &scenario, &set, grains, periods, cache, lammps, &peer, &table,
            )
        }
    };
    match threads {
        // The whole benchmark inside a pool of n threads (rapier uses the caller's pool).
        Some(n) => match rayon::ThreadPoolBuilder::new().num_threads(n).build() {
            Ok(pool) => pool.install(bench),
            Err(e) => {
                eprintln!("error: --threads {n}: {e}");
                ExitCode::from(1)
            }
        },
        None => bench(),
    }
}

/// `grainspread bench-scale`: see the command's help.
#[allow(clippy::too_many_arguments)]
pub fn bench_scale_cmd(
    scenario: &Path,
    set: &[String],
    grains: Vec<u64>,
    periods: Option<f64>,
    cache: Option<PathBuf>,
    lammps: bool,
    peer: &Path,
    table: &Path,
) -> ExitCode {
    use crate::bench::scale_bench;
    let mut base = match load_with(scenario, set) {
        Ok((s, _)) => s,
        Err(code) => return code,
    };
    // The heaps are settled with the base as written; --set changes the driven runs only.
    let settled_with = match load(scenario) {
        Ok((s, _)) => s,
        Err(code) => return code,
    };
    if let Some(p) = periods {
        if !(p > 0.0 && p.is_finite()) {
            eprintln!("error: --periods {p}: must be a number > 0");
            return ExitCode::from(2);
        }
        base.duration_periods = p;
    }
    let sizes = if grains.is_empty() {
        scale_bench::DEFAULT_SIZES.to_vec()
    } else {
        grains
    };
    for &n in &sizes {
        if let Err(code) = sized_scenario(&base, n, scenario) {
            return code;
        }
    }
    let peer_setup = if lammps {
        match crate::bench::peer_bench::Peer::find(peer) {
            Ok(p) => Some(p),
            Err(e) => {
                eprintln!("error: --lammps: {e}");
                return ExitCode::from(2);
            }
        }
    } else {
        None
    };
    let cache = cache.unwrap_or_else(default_scale_cache);
    let wall0 = std::time::Instant::now();
    let mut rows = Vec::new();
    for &n in &sizes {
        match scale_bench::measure(&base, &settled_with, n, &cache, |m| eprintln!("{m}")) {
            Ok(r) => rows.push(r),
            Err(e) => {
                eprintln!("error: {e}");
                return ExitCode::from(1);
            }
        }
    }
    let mut peer_md = String::new();
    let mut peer_json = serde_json::Value::Null;
    if let Some(p) = peer_setup {
        match p.compare(&base, &rows, &cache, |m| eprintln!("{m}")) {
            Ok((md, json)) => {
                peer_md = md;
                peer_json = json;
            }
            Err(e) => {
                eprintln!("error: the peer comparison failed: {e}");
                return ExitCode::from(1);
            }
        }
    }
    let wall = wall0.elapsed().as_secs_f64();
    let mut command = "grainspread bench-scale".to_string();
    for &n in &sizes {
        if !scale_bench::DEFAULT_SIZES.contains(&n) || sizes.len() < 3 {
            command.push_str(&format!(" --grains {n}"));
        }
    }
    if let Some(p) = periods {
        command.push_str(&format!(" --periods {p}"));
    }
    if lammps {
        command.push_str(" --lammps");
    }
    for f in set {
        command.push_str(&format!(" --set {f}"));
    }
    let md = scale_bench::render(&base, &rows, &peer_md, wall, &command);
    let json = serde_json::json!({
        "base": scenario.display().to_string(), "command": command, "wall_s": wall,
        "rows": rows, "peer": peer_json,
    });
    print!("{md}");
    match scale_bench::write_outputs(table, &md, &json, &rows) {
        Ok(files) => {
            for f in files {
                println!("wrote {}", f.display());
            }
            ExitCode::SUCCESS
        }
        Err(e) => {
            eprintln!("error: {e}");
            ExitCode::from(1)
        }
    }
}

/// Where bench-scale caches its settled heaps by default: $HOME/grainspread-runs/scale-heaps.
pub fn default_scale_cache() -> PathBuf {
    std::env::var_os("HOME")
        .map(PathBuf::from)
        .unwrap_or_else(std::env::temp_dir)
        .join("grainspread-runs")
        .join("scale-heaps")
}

/// `grainspread bench-scale --levers`: the levers on one heap (the largest --grains, default
/// 47,000), each for --periods periods (default 10) from the same settled heap.
pub fn bench_levers_cmd(
    scenario: &Path,
    set: &[String],
    only: &[String],
    grains: Vec<u64>,
    periods: Option<f64>,
    cache: Option<PathBuf>,
    table: &Path,
) -> ExitCode {
    use crate::bench::{scale_bench, settings_bench};
    let mut base = match load_with(scenario, set) {
        Ok((s, _)) => s,
        Err(code) => return code,
    };
    let p = periods.unwrap_or(10.0);
    if !(p > 0.0 && p.is_finite()) {
        eprintln!("error: --periods {p}: must be a number > 0");
        return ExitCode::from(2);
    }
    base.duration_periods = p;
    let n = grains.iter().copied().max().unwrap_or(47_000);
    let s = match sized_scenario(&base, n, scenario) {
        Ok(s) => s,
        Err(code) => return code,
    };
    let mut levers = crate::bench::scale_levers::levers();
    if !only.is_empty() {
        for o in only {
            if !levers.iter().any(|l| l.name == o) {
                let names: Vec<&str> = levers.iter().map(|l| l.name).collect();
                eprintln!("error: --lever {o:?}: no such lever; the levers: {names:?}");
                return ExitCode::from(2);
            }
        }
        // The reference (first) always runs, and so does the setting a chosen noise floor is
        // measured against: the errors are measured against them.
        let against: Vec<&str> = levers
            .iter()
            .filter(|l| only.iter().any(|o| o == l.name))
            .filter_map(|l| l.against)
            .collect();
        let mut k = 0;
        levers.retain(|l| {
            k += 1;
            k == 1 || only.iter().any(|o| o == l.name) || against.contains(&l.name)
        });
    }
    for l in &levers {
        let mut t = s.clone();
        (l.apply)(&mut t);
        t.start = crate::scenario::Start::HeapFile(String::new());
        if let Err((field, message)) = scenario::check_ranges(&t) {
            eprintln!("error: lever {}: {field}: {message}", l.name);
            return ExitCode::from(2);
        }
    }
    let wall0 = std::time::Instant::now();
    let cache = cache.unwrap_or_else(default_scale_cache);
    // The heap is settled with the base as written; --set changes the driven runs only.
    let settled_with = match load(scenario).and_then(|(b, _)| sized_scenario(&b, n, scenario)) {
        Ok(b) => b,
        Err(code) => return code,
    };
    let heap =
        match scale_bench::cached_settled_heap(&settled_with, &cache, &mut |m| eprintln!("{m}")) {
            Ok((h, _, _)) => h,
            Err(e) => {
                eprintln!("error: {e}");
                return ExitCode::from(1);
            }
        };
    let what = format!("Speed against error of the levers at scale ({n} grains)");
    print_sweep(settings_bench::sweep(
        &s,
        &heap,
        &levers,
        table,
        &what,
        wall0,
        |m| eprintln!("{m}"),
    ))
}

/// The levers' table: validation/speed/scale_levers.md unless --table names another.
pub fn levers_table(table: PathBuf) -> PathBuf {
    if table == Path::new("validation/speed/scale.md") {
        PathBuf::from("validation/speed/scale_levers.md")
    } else {
        table
    }
}

/// bench-scale's base scenario with `n` grains, or exit code 2 with the reason (`--grains 0`, a
/// heap that does not fit the box, ...).
pub fn sized_scenario(base: &Scenario, n: u64, file: &Path) -> Result<Scenario, ExitCode> {
    use crate::bench::scale_bench;
    if n == 0 {
        eprintln!("error: --grains 0: a heap needs at least one grain");
        return Err(ExitCode::from(2));
    }
    let s = scale_bench::sized(base, n);
    if let Err((field, message)) = scenario::check_ranges(&s) {
        eprintln!(
            "error: --grains {n} with {}: {field}: {message}",
            file.display()
        );
        return Err(ExitCode::from(2));
    }
    Ok(s)
}
