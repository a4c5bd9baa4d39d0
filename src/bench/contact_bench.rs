//! `grainspread bench-contacts`: the single-collision case list (every pair kind, impact speed
//! and angle) against the soft-sphere reference for a grid of solver settings and hook modes,
//! with the cost of each setting on a dense heap: a generated Markdown table and a plot of error
//! against cost. A benchmark and validation table, not a test (the CI tests check the default
//! setting: tests/contact_fidelity.rs, tests/restitution.rs).

use crate::contact_reference::{walton_v_t_out, SoftLaw};
use crate::dynamics::scene::Scene;
use crate::geometry::Sphere;
use crate::output::progress::Progress;
use crate::pipeline::simulation::Simulation;
use crate::plot::{Figure, Mark, Series};
use crate::scenario::{self, Heap, HookMode, Scenario};
use crate::validation::contact_fidelity::{
    cases, rapier_at, reference, v_t_tolerance, Case, Outcome, Setting, LEADS,
};
use std::fmt::Write as _;
use std::path::{Path, PathBuf};
use std::time::Instant;

/// What the bench runs.
#[derive(Debug, Clone)]
pub struct ContactBenchOptions {
    pub dts: Vec<f64>,
    pub substeps: Vec<u32>,
    /// Grains in the dense heap the cost is measured on.
    pub heap_grains: u64,
    /// Timed driven steps per setting on the heap.
    pub cost_steps: usize,
    /// Show a progress bar.
    pub progress: bool,
    /// The scenario the cases and the heap take their other settings from (None: the embedded
    /// quick scenario), e.g. with `--set solver.contact_damping=2` applied.
    pub base: Option<Scenario>,
    /// How the command was called (for the report's first line).
    pub command: String,
}

impl Default for ContactBenchOptions {
    fn default() -> Self {
        ContactBenchOptions {
            dts: vec![5e-3, 1e-2, 2e-2],
            substeps: vec![1, 2, 4, 8],
            heap_grains: 5000,
            cost_steps: 40,
            progress: true,
            base: None,
            command: "grainspread bench-contacts".to_string(),
        }
    }
}

/// Impact speeds |v| (relative, in sqrt(g d)) and tangential/normal ratios of the case list.
pub const SPEEDS: [f64; 5] = [0.05, 0.2, 1.0, 2.0, 5.0];
pub const RATIOS: [f64; 8] = [0.0, 0.25, 0.5, 1.0, 1.5, 2.0, 3.0, 5.0];
/// The tangential bar is checked up to this impact speed (droplet relative speeds).
pub const BAR_SPEED: f64 = 1.0;
/// mu_r of the rolling-resistance cost row.
pub const ROLLING_MU_R: f64 = 0.1;

fn modes() -> [Option<HookMode>; 3] {
    [None, Some(HookMode::Restitution), Some(HookMode::Full)]
}

/// One case's reference, rigid-limit and achieved outcome (worst arrival phase).
struct Row {
    case: Case,
    speed: f64,
    reference: Outcome,
    rigid_v_t: f64,
    got: Outcome,
}

impl Row {
    fn v_t_err(&self) -> f64 {
        (self.got.v_t - self.reference.v_t).abs()
    }
    fn tol(&self) -> f64 {
        v_t_tolerance(self.reference.v_t)
    }
    fn ok(&self) -> bool {
        self.v_t_err() <= self.tol()
    }
}

/// One setting's summary.
struct Summary {
    setting: Setting,
    e_n_err: f64,
    worst_bar: f64,
    fails_bar: usize,
    n_bar: usize,
    fails_all: usize,
    n_all: usize,
    us_per_grain_step: f64,
}

fn law(s: &Scenario, c: &Case) -> SoftLaw {
    let l = match c.partner {
        crate::validation::contact_fidelity::PairKind::Grain { .. } => s.contacts.grain_grain,
        _ => s.contacts.grain_plate,
    };
    SoftLaw {
        k_n: crate::validation::contact_fidelity::STUDY_K_N,
        e_n: l.e_n,
        e_t: l.e_t,
        mu_p: l.mu_p,
    }
}

/// The settled dense heap the cost is measured on.
fn settled_heap(base: &Scenario, grains: u64) -> (Scenario, Vec<Sphere>) {
    let mut s = base.clone();
    s.grains.heap = Heap::Count(grains);
    s.settle.max_time = s.settle.max_time.min(20.0);
    let mut sim = Simulation::new(&s);
    let _ = sim.settle(|_, _| {});
    let f = sim.frame();
    let spheres = f
        .positions
        .iter()
        .zip(&f.radii)
        .map(|(p, r)| Sphere {
            centre: [p[0] as f64, p[1] as f64, p[2] as f64],
            radius: *r as f64,
        })
        .collect();
    (s, spheres)
}

/// Wall time per grain-step of `steps` driven steps of the heap under `setting` (after 5
/// untimed steps), in microseconds.
fn cost(heap: &(Scenario, Vec<Sphere>), setting: &Setting, steps: usize) -> f64 {
    cost_with_rolling(heap, setting, 0.0, steps)
}

/// [`cost`] with rolling resistance mu_r on both pair kinds (0: off).
fn cost_with_rolling(
    heap: &(Scenario, Vec<Sphere>),
    setting: &Setting,
    mu_r: f64,
    steps: usize,
) -> f64 {
    let mut s = heap.0.clone();
    setting.apply(&mut s);
    s.contacts.rolling = crate::scenario::Rolling {
        grain_grain: mu_r,
        grain_plate: mu_r,
    };
    let mut sim = Simulation::from_scene(&s, Scene::with_grains(&s, &heap.1));
    sim.start_drive();
    for _ in 0..5 {
        let _ = sim.step();
    }
    let t0 = Instant::now();
    for _ in 0..steps {
        let _ = sim.step();
    }
    t0.elapsed().as_secs_f64() * 1e6 / (steps as f64 * heap.1.len() as f64)
}

/// Runs the bench; returns the Markdown report and writes its plot beside the table:
/// `<table's stem>.svg/.png` in the table's folder.
pub fn bench_contacts(
    opts: &ContactBenchOptions,
    table: &Path,
    mut log: impl FnMut(&str),
) -> (String, Vec<PathBuf>) {
    let base = match &opts.base {
        Some(b) => b.clone(),
        None => scenario::parse_str(scenario::QUICK_RON, "<embedded quick.ron>")
            .expect("the embedded scenario is valid"),
    };
    let default = Setting {
        dt: base.solver.dt,
        substeps: base.solver.substeps,
        mode: base.solver.hooks.then_some(base.solver.hook_mode),
    };
    let list: Vec<(f64, Case)> = SPEEDS
        .iter()
        .flat_map(|&v| cases(&[v], &RATIOS).into_iter().map(move |c| (v, c)))
        .collect();
    log(&format!(
        "bench-contacts: {} cases x {} arrival phases, reference ...",
        list.len(),
        LEADS.len()
    ));
    let refs: Vec<Outcome> = list.iter().map(|(_, c)| reference(&base, c)).collect();
    let mut settings = Vec::new();
    for &dt in &opts.dts {
        for &substeps in &opts.substeps {
            for mode in modes() {
                settings.push(Setting { dt, substeps, mode });
            }
        }
    }
    if !settings.contains(&default) {
        settings.push(default);
    }
    log(&format!(
        "bench-contacts: settling a {}-grain heap for the cost ...",
        opts.heap_grains
    ));
    let heap = settled_heap(&base, opts.heap_grains);
    let bar = Progress::new(settings.len() as u64, opts.progress);
    bar.stage("settings", settings.len() as u64);
    let mut summaries = Vec::new();
    let mut default_rows = Vec::new();
    for (k, setting) in settings.iter().enumerate() {
        bar.update(
            k as u64,
            format!(
                "dt {} x {} {}",
                setting.dt,
                setting.substeps,
                setting.mode_label()
            ),
        );
        let rows: Vec<Row> = list
            .iter()
            .zip(&refs)
            .map(|(&(speed, case), r)| {
                let got = LEADS
                    .iter()
                    .map(|&l| rapier_at(&base, &case, setting, l, |_| {}))
                    .max_by(|a, b| (a.v_t - r.v_t).abs().total_cmp(&(b.v_t - r.v_t).abs()))
                    .expect("LEADS is not empty");
                let l = law(&base, &case);
                Row {
                    case,
                    speed,
                    reference: *r,
                    rigid_v_t: walton_v_t_out(&l, case.v_n, case.ratio * case.v_n),
                    got,
                }
            })
            .collect();
        let head_on = rows
            .iter()
            .filter(|r| r.case.ratio == 0.0 && r.speed >= 0.2)
            .map(|r| (r.got.e_n / r.reference.e_n - 1.0).abs())
            .fold(0.0, f64::max);
        let in_bar: Vec<&Row> = rows.iter().filter(|r| r.speed <= BAR_SPEED).collect();
        let summary = Summary {
            setting: *setting,
            e_n_err: head_on,
            worst_bar: in_bar
                .iter()
                .map(|r| r.v_t_err() / r.tol())
                .fold(0.0, f64::max),
            fails_bar: in_bar.iter().filter(|r| !r.ok()).count(),
            n_bar: in_bar.len(),
            fails_all: rows.iter().filter(|r| !r.ok()).count(),
            n_all: rows.len(),
            us_per_grain_step: cost(&heap, setting, opts.cost_steps),
        };
        summaries.push(summary);
        if *setting == default {
            default_rows = rows;
        }
    }
    // The hook's cost at the default dt and substeps, the three modes and the default with
    // rolling resistance interleaved three times with twice the steps (the machine is shared:
    // the grid's single timings are noisy).
    bar.stage("hook cost", 12);
    let mut hook_cost = Vec::new();
    for mode in modes() {
        hook_cost.push((Setting { mode, ..default }, 0.0, Vec::with_capacity(3)));
    }
    hook_cost.push((default, ROLLING_MU_R, Vec::with_capacity(3)));
    for rep in 0..3 {
        let n = hook_cost.len();
        for (i, (setting, mu_r, times)) in hook_cost.iter_mut().enumerate() {
            bar.update((n * rep + i) as u64, setting.mode_label().to_string());
            times.push(cost_with_rolling(
                &heap,
                setting,
                *mu_r,
                2 * opts.cost_steps,
            ));
        }
    }
    bar.done();
    let mut report = report(&base, opts, &heap.1, &summaries, &default_rows, &default);
    let _ = writeln!(
        report,
        "\n## Hook cost at the default dt and substeps\n\n{} driven steps of the {}-grain heap \
         per timing, the four rows interleaved, three times; median (min - max). The last row \
         is the default hook with rolling resistance on (`contacts.rolling`, mu_r = \
         {ROLLING_MU_R} grain/grain and grain/plate; off by default).\n\n\
         | hook mode | us / grain-step | vs none |\n|---|---|---|",
        2 * opts.cost_steps,
        heap.1.len()
    );
    let median = |t: &[f64]| {
        let mut t = t.to_vec();
        t.sort_by(f64::total_cmp);
        t[t.len() / 2]
    };
    let none = median(&hook_cost[0].2);
    for (setting, mu_r, times) in &hook_cost {
        let m = median(times);
        let (lo, hi) = times
            .iter()
            .fold((f64::INFINITY, 0.0f64), |(a, b), &x| (a.min(x), b.max(x)));
        let _ = writeln!(
            report,
            "| {}{} | {m:.2} ({lo:.2} - {hi:.2}) | {:+.0} % |",
            setting.mode_label(),
            if *mu_r > 0.0 {
                format!(" + rolling resistance (mu_r {mu_r})")
            } else {
                String::new()
            },
            100.0 * (m / none - 1.0)
        );
    }
    report.push_str(&misses_by_speed(&default_rows));
    let plot_dir = table
        .parent()
        .filter(|d| !d.as_os_str().is_empty())
        .unwrap_or(Path::new("."));
    let stem = table
        .file_stem()
        .and_then(|s| s.to_str())
        .unwrap_or("contact_fidelity");
    let plot = plot(&summaries, plot_dir, stem).unwrap_or_else(|e| {
        log(&format!("bench-contacts: plot not written: {e}"));
        Vec::new()
    });
    (report, plot)
}

fn report(
    base: &Scenario,
    opts: &ContactBenchOptions,
    heap: &[Sphere],
    summaries: &[Summary],
    rows: &[Row],
    default: &Setting,
) -> String {
    let mut out = String::new();
    let _ = writeln!(
        out,
        "# Contact fidelity: rigid contacts + hooks against the soft-sphere reference\n\n\
         Generated by `{}`. Reference: the study's linear spring-dashpot \
         (k_n = 2e5, tangential spring with history, Coulomb cap, rotation) integrated for one \
         collision (`src/contact_reference.rs`). Cases: grain/grain (1 d / 1 d and 0.8 d / 1.2 d), \
         1 d and 1.2 d grains on the flat plate, 1 d grain on a bump of lambda 0.25, 0.5, 1; \
         impact speed |v| in {SPEEDS:?} sqrt(g d); tangential/normal ratio in {RATIOS:?}; no \
         gravity; each case replayed at {} arrival phases within a step, the worst kept. \
         e_n = outgoing / incoming relative normal velocity, v_t = outgoing relative \
         contact-point tangential velocity (impact frame), tolerance max(0.05 sqrt(g d), 10 % of \
         the reference).\n\n\
         Cost: wall time of {} driven steps (after 5 untimed) of a settled {}-grain heap \
         (lambda = {}, Gamma = {:.2}), this machine (2 shared cores, so +-20 % noise).\n",
        opts.command,
        LEADS.len(),
        opts.cost_steps,
        heap.len(),
        match base.plate {
            crate::scenario::Plate::Bumpy { lambda } => lambda,
            crate::scenario::Plate::Smooth => 0.0,
        },
        crate::scenario::Derived::of(base).gamma,
    );
    let _ = writeln!(out, "## Settings: error against cost\n");
    let _ = writeln!(
        out,
        "| dt | substeps | hook mode | head-on e_n max error (\\|v\\| >= 0.2) | worst v_t error / tol (\\|v\\| <= {BAR_SPEED}) | v_t misses (\\|v\\| <= {BAR_SPEED}) | v_t misses (all) | us / grain-step | us / grain / time unit |"
    );
    let _ = writeln!(out, "|---|---|---|---|---|---|---|---|---|");
    for s in summaries {
        let mark = if s.setting == *default {
            " (default)"
        } else {
            ""
        };
        let _ = writeln!(
            out,
            "| {} | {} | {}{mark} | {:.2} % | {:.2} | {}/{} | {}/{} | {:.2} | {:.0} |",
            s.setting.dt,
            s.setting.substeps,
            s.setting.mode_label(),
            100.0 * s.e_n_err,
            s.worst_bar,
            s.fails_bar,
            s.n_bar,
            s.fails_all,
            s.n_all,
            s.us_per_grain_step,
            s.us_per_grain_step / s.setting.dt
        );
    }
    let _ = writeln!(
        out,
        "\nHook modes: **none** = no hook (rapier's defaults: e_n = 0, mu = 0.5); **restitution** = \
         e_n and mu_p per pair kind; **full** = also, on new contacts, the rigid (Walton) outcome \
         of e_t and mu_p as rapier's friction target, the friction cap raised above the Coulomb \
         impulse, and the impact-time normal for sphere pairs (`src/dynamics/contact_hooks.rs`).\n"
    );
    let _ = writeln!(
        out,
        "## Every case at the default setting (dt {}, {} substeps, {})\n\n\
         `rigid v_t` is the exact rigid-sphere outcome with the same e_n, e_t, mu_p (Walton's \
         model): what an instantaneous contact can reach. Where the reference differs from it \
         (the soft contact lasts t_n ~ 5e-3, during which the normal of a curved partner turns \
         and the contact can stick after sliding), a rigid contact misses the reference.\n",
        default.dt,
        default.substeps,
        default.mode_label()
    );
    let _ = writeln!(
        out,
        "| case | \\|v\\| | v_t/v_n | e_n ref | e_n got | v_t ref | v_t rigid | v_t got | v_t error | tol | ok | spin ref | spin got |"
    );
    let _ = writeln!(out, "|---|---|---|---|---|---|---|---|---|---|---|---|---|");
    for r in rows {
        let _ = writeln!(
            out,
            "| {} | {} | {} | {:.4} | {:.4} | {:.4} | {:.4} | {:.4} | {:.4} | {:.3} | {} | {:.3} | {:.3} |",
            r.case.pair_label(),
            r.speed,
            r.case.ratio,
            r.reference.e_n,
            r.got.e_n,
            r.reference.v_t,
            r.rigid_v_t,
            r.got.v_t,
            r.v_t_err(),
            r.tol(),
            if r.ok() { "yes" } else { "**no**" },
            r.reference.spin_a,
            r.got.spin_a
        );
    }
    out
}

/// The default setting's tangential misses per impact speed, split by cause: where the exact
/// rigid-sphere answer (Walton, the best an instantaneous contact can do) itself misses the
/// reference, and where the hook misses that rigid answer.
fn misses_by_speed(rows: &[Row]) -> String {
    let mut out = String::new();
    let _ = writeln!(
        out,
        "\n## Tangential misses at the default setting, by cause\n\n\
         A miss is `rigid limit` when the exact rigid outcome (`v_t rigid`) is itself farther \
         from the reference than the tolerance: the soft contact lasts t_n ~ 5e-3 sqrt(d/g), \
         during which a curved partner's normal turns and a sliding contact can stick again, \
         and no instantaneous contact reproduces that. The rest are `hook`: the step's result \
         differs from the rigid outcome it targets.\n\n\
         | \\|v\\| | cases | misses | rigid limit | hook | max \\|v_t got - v_t rigid\\| |\n\
         |---|---|---|---|---|---|"
    );
    let mut speeds: Vec<f64> = rows.iter().map(|r| r.speed).collect();
    speeds.dedup();
    for v in speeds {
        let at: Vec<&Row> = rows.iter().filter(|r| r.speed == v).collect();
        let misses: Vec<&&Row> = at.iter().filter(|r| !r.ok()).collect();
        let rigid = misses
            .iter()
            .filter(|r| (r.rigid_v_t - r.reference.v_t).abs() > r.tol())
            .count();
        let hook_err = at
            .iter()
            .map(|r| (r.got.v_t - r.rigid_v_t).abs())
            .fold(0.0, f64::max);
        let _ = writeln!(
            out,
            "| {v} | {} | {} | {rigid} | {} | {hook_err:.4} |",
            at.len(),
            misses.len(),
            misses.len() - rigid
        );
    }
    out
}

fn plot(summaries: &[Summary], dir: &Path, stem: &str) -> std::io::Result<Vec<PathBuf>> {
    let mut series = Vec::new();
    for (i, mode) in modes().iter().enumerate() {
        let pts: Vec<(f64, f64)> = summaries
            .iter()
            .filter(|s| s.setting.mode == *mode)
            .map(|s| (s.us_per_grain_step / s.setting.dt, s.worst_bar.max(1e-3)))
            .collect();
        let name = Setting {
            dt: 0.0,
            substeps: 0,
            mode: *mode,
        }
        .mode_label();
        series.push(Series::new(format!("hooks: {name}"), pts, Mark::Points, i));
    }
    let xs: Vec<f64> = summaries
        .iter()
        .map(|s| s.us_per_grain_step / s.setting.dt)
        .collect();
    let (lo, hi) = xs
        .iter()
        .fold((f64::INFINITY, 0.0f64), |(a, b), &x| (a.min(x), b.max(x)));
    if lo.is_finite() {
        series.push(Series::new(
            "bar (error = tolerance)",
            vec![(lo, 1.0), (hi, 1.0)],
            Mark::Dashed,
            7,
        ));
    }
    Figure {
        title: format!(
            "Contact fidelity: worst tangential error (|v| <= {BAR_SPEED}) against cost"
        ),
        x_label: "cost, us per grain per time unit sqrt(d/g) (5,000-grain heap)".into(),
        y_label: "worst v_t error / tolerance".into(),
        log_x: true,
        log_y: true,
        series,
    }
    .save(dir, stem)
}
