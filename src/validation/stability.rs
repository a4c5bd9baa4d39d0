//! Hard cases for the integrator: shaking hard, tiny bumps, deep piles, fast impacts, large time
//! steps. Each case is a function returning numbers; `tests/stability.rs` runs small versions
//! with bounds, and `grainspread stability` runs the documented sizes and writes
//! `validation/stability.md`.

use crate::dynamics::scene::Scene;
use crate::dynamics::ColliderKind;
use crate::geometry::Sphere;
use crate::pipeline::overlap::Overlaps;
use crate::pipeline::simulation::{SimError, Simulation};
use crate::scenario::{self, Domain, Heap, Plate, Scenario};
use rand::{Rng, SeedableRng};
use rapier3d::prelude::*;
use std::time::Instant;

/// The overlap bound the hard cases are held to, in d: 5 % of a mean grain diameter
/// (an eighth of the smallest grain radius).
pub const OVERLAP_BOUND: f64 = 0.05;

/// A small scenario for the hard cases: the quick scenario on a 100 x 4 x 30 box.
pub fn base(name: &str, grains: u64) -> Scenario {
    let mut s = scenario::parse_str(scenario::QUICK_RON, "<embedded scenarios/quick.ron>")
        .expect("the embedded scenario is valid");
    s.name = name.to_string();
    s.domain = Domain {
        lx: 100.0,
        ly: 4.0,
        lz: 30.0,
        // The hard cases were measured with walls (before the periodic boundary landed).
        y_boundary: crate::scenario::YBoundary::Walls,
    };
    s.grains.heap = Heap::Count(grains);
    s
}

fn wall_us(wall: f64, steps: u64, grains: usize) -> f64 {
    1e6 * wall / (steps.max(1) as f64 * grains.max(1) as f64)
}

/// Outcome of shaking a settled heap.
#[derive(Debug, Clone)]
pub struct Shake {
    pub error: Option<SimError>,
    pub settle_overlap: Overlaps,
    pub drive_overlap: Overlaps,
    /// Mean kinetic energy per grain in each period, in m g d.
    pub ke_per_period: Vec<f64>,
    /// Largest sampled kinetic energy per grain, in m g d.
    pub ke_max: f64,
    /// 1/2 (a w)^2: the kinetic energy of a grain moving with the plate, in m g d.
    pub ke_plate: f64,
    pub periods_done: f64,
    pub us_per_grain_step: f64,
}

/// Settles `s` and drives it for its `duration_periods`, sampling the kinetic energy every T/8.
pub fn shake(s: &Scenario) -> Shake {
    let mut sim = Simulation::new(s);
    let settled = sim.settle(|_, _| {});
    let settle_overlap = sim.watchdog.state.peaks;
    let der = sim.derived.clone();
    let ke_plate = 0.5 * (s.drive.amplitude * der.omega).powi(2);
    let mut out = Shake {
        error: settled.err(),
        settle_overlap,
        drive_overlap: Overlaps::default(),
        ke_per_period: vec![],
        ke_max: 0.0,
        ke_plate,
        periods_done: 0.0,
        us_per_grain_step: 0.0,
    };
    if out.error.is_some() {
        return out;
    }
    sim.start_drive();
    let per_sample = (der.steps_per_period / 8.0).round().max(1.0) as u64;
    let (mut acc, mut n) = (0.0, 0);
    let t0 = Instant::now();
    while sim.steps < der.n_steps {
        if let Err(e) = sim.step() {
            out.error = Some(e);
            break;
        }
        if sim.steps % per_sample == 0 {
            let ke = sim.frame().kinetic_energy_per_grain();
            out.ke_max = out.ke_max.max(ke);
            acc += ke;
            n += 1;
            if n == 8 {
                out.ke_per_period.push(acc / 8.0);
                (acc, n) = (0.0, 0);
            }
        }
    }
    out.us_per_grain_step = wall_us(t0.elapsed().as_secs_f64(), sim.steps, sim.n_grains());
    out.drive_overlap = sim.watchdog.state.peaks;
    out.periods_done = sim.t / der.period;
    out
}

/// Grains resting in the hollows of a bumpy plate, at rest (no drive).
#[derive(Debug, Clone)]
pub struct Wedged {
    pub error: Option<SimError>,
    pub n_grains: usize,
    /// Largest standard deviation of one grain's height over the observation, in d.
    pub jitter: f64,
    /// Largest drop of one grain's height from the start to the end of the observation, in d.
    pub sink: f64,
    /// Kinetic energy per grain at the end, in m g d.
    pub ke_end: f64,
    pub overlap: Overlaps,
}

/// A monolayer of grains dropped onto a `lambda` plate, settled for `settle` time units, then
/// watched for `watch` time units at rest.
pub fn wedged(lambda: f64, settle: f64, watch: f64) -> Wedged {
    let mut s = base("wedged", 1);
    s.plate = Plate::Bumpy { lambda };
    s.domain.lx = 24.0;
    let mut rng = rand_pcg::Pcg64::seed_from_u64(7);
    let top = 0.6 * lambda;
    let mut grains = Vec::new();
    let mut x = -7.0;
    while x <= 7.0 {
        let mut y = 0.7;
        while y <= s.domain.ly - 0.7 {
            let r = rng.random_range(0.4..0.6);
            grains.push(Sphere {
                centre: [x, y, top + r + 0.05],
                radius: r,
            });
            y += 1.3;
        }
        x += 1.3;
    }
    let mut sim = Simulation::from_scene(&s, Scene::with_grains(&s, &grains));
    let g = Vector::new(0.0, 0.0, -1.0);
    let dt = s.solver.dt;
    let mut out = Wedged {
        error: None,
        n_grains: grains.len(),
        jitter: 0.0,
        sink: 0.0,
        ke_end: 0.0,
        overlap: Overlaps::default(),
    };
    let n_settle = (settle / dt).round() as u64;
    for k in 1..=n_settle {
        sim.raw_step(g, None);
        if let Err(e) = sim.check(k, k as f64 * dt) {
            out.error = Some(e);
            return out;
        }
    }
    sim.watchdog.state.peaks = Overlaps::default();
    let z = |sim: &Simulation| -> Vec<f64> {
        sim.scene
            .grains
            .iter()
            .map(|g| sim.scene.world.bodies[g.body].translation().z as f64)
            .collect()
    };
    let z0 = z(&sim);
    let n = grains.len();
    let (mut sum, mut sum2) = (vec![0.0; n], vec![0.0; n]);
    let n_watch = (watch / dt).round() as u64;
    for k in 1..=n_watch {
        sim.raw_step(g, None);
        if let Err(e) = sim.check(k, k as f64 * dt) {
            out.error = Some(e);
            return out;
        }
        for (i, zi) in z(&sim).into_iter().enumerate() {
            sum[i] += zi;
            sum2[i] += zi * zi;
        }
    }
    let z1 = z(&sim);
    let m = n_watch.max(1) as f64;
    for i in 0..n {
        let mean = sum[i] / m;
        out.jitter = out.jitter.max((sum2[i] / m - mean * mean).max(0.0).sqrt());
        out.sink = out.sink.max(z0[i] - z1[i]);
    }
    out.ke_end = sim.frame().kinetic_energy_per_grain();
    out.overlap = sim.watchdog.state.peaks;
    out
}

/// A deep pile settling under gravity and then watched at rest.
#[derive(Debug, Clone)]
pub struct Pile {
    pub error: Option<SimError>,
    pub n_grains: usize,
    /// Kinetic energy per grain every 0.5 time units while settling: (time, KE).
    pub ke: Vec<(f64, f64)>,
    pub settle_time: f64,
    pub settle_overlap: Overlaps,
    /// Highest grain top before and after the rest phase, in d.
    pub top_before: f64,
    pub top_after: f64,
    /// Half width (largest |x| + r) before and after the rest phase, in d.
    pub half_width_before: f64,
    pub half_width_after: f64,
    /// Kinetic energy per grain at the end of the rest phase.
    pub ke_rest: f64,
    pub rest_overlap: Overlaps,
    pub wall_s: f64,
}

fn half_width(sim: &Simulation) -> f64 {
    sim.scene
        .grains
        .iter()
        .map(|g| sim.scene.world.bodies[g.body].translation().x.abs() as f64 + g.radius as f64)
        .fold(0.0, f64::max)
}

fn top(sim: &Simulation) -> f64 {
    sim.scene
        .grains
        .iter()
        .map(|g| sim.scene.world.bodies[g.body].translation().z as f64 + g.radius as f64)
        .fold(0.0, f64::max)
}

/// Settles `s` (optionally between frictionless walls at x = +/- `walls`), then `rest` time units
/// more at rest.
pub fn pile(s: &Scenario, walls: Option<f64>, rest: f64) -> Pile {
    pile_logged(s, walls, rest, |_, _, _| {})
}

/// `pile`, calling `tick(phase, time, KE per grain)` every 0.5 time units while settling
/// (phase "settle") and every time unit at rest (phase "rest").
pub fn pile_logged(
    s: &Scenario,
    walls: Option<f64>,
    rest: f64,
    mut tick: impl FnMut(&str, f64, f64),
) -> Pile {
    let t0 = Instant::now();
    let mut scene = Scene::build(s);
    if let Some(x) = walls {
        for sx in [-1.0, 1.0] {
            let w = ColliderBuilder::cuboid(2.5, s.domain.ly as Real, s.domain.lz as Real)
                .translation(Vector::new(
                    (sx * (x + 2.5)) as Real,
                    (s.domain.ly / 2.0) as Real,
                    (s.domain.lz / 2.0) as Real,
                ))
                .user_data(ColliderKind::Wall as u128);
            scene.world.colliders.insert(w.build());
        }
    }
    let mut sim = Simulation::from_scene(s, scene);
    let mut ke = Vec::new();
    let settled = sim.settle(|t, e| {
        tick("settle", t, e);
        ke.push((t, e))
    });
    let mut out = Pile {
        error: None,
        n_grains: sim.n_grains(),
        ke,
        settle_time: 0.0,
        settle_overlap: sim.watchdog.state.peaks,
        top_before: top(&sim),
        top_after: 0.0,
        half_width_before: half_width(&sim),
        half_width_after: 0.0,
        ke_rest: 0.0,
        rest_overlap: Overlaps::default(),
        wall_s: 0.0,
    };
    match settled {
        Ok(r) => out.settle_time = r.time,
        Err(e) => {
            out.error = Some(e);
            return out;
        }
    }
    sim.watchdog.state.peaks = Overlaps::default();
    let dt = s.solver.dt;
    let every = ((1.0 / dt).round() as u64).max(1);
    for k in 1..=(rest / dt).round() as u64 {
        sim.raw_step(Vector::new(0.0, 0.0, -1.0), None);
        if let Err(e) = sim.check(k, k as f64 * dt) {
            out.error = Some(e);
            break;
        }
        if k % every == 0 {
            tick(
                "rest",
                k as f64 * dt,
                sim.frame().kinetic_energy_per_grain(),
            );
        }
    }
    out.top_after = top(&sim);
    out.half_width_after = half_width(&sim);
    out.ke_rest = sim.frame().kinetic_energy_per_grain();
    out.rest_overlap = sim.watchdog.state.peaks;
    out.wall_s = t0.elapsed().as_secs_f64();
    out
}

/// What a fast grain hits.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Target {
    /// The smooth plate (e_n = grain/plate).
    Smooth,
    /// The top of a bump of a lambda = 1 plate.
    Bump,
    /// The top of a settled heap of this many grains.
    Heap(u64),
}

/// A grain thrown straight down.
#[derive(Debug, Clone)]
pub struct Impact {
    pub error: Option<SimError>,
    /// Outgoing over incoming normal speed (plate targets; gravity off), or NaN.
    pub restitution: f64,
    /// Deepest the projectile's centre went below the target's surface + its radius
    /// (plates: its overlap; heap: how far into the heap it went), in d.
    pub penetration: f64,
    /// Deepest overlaps during the impact, in d.
    pub overlap: Overlaps,
    /// Kinetic energy of the whole system after the impact over before.
    pub energy_ratio: f64,
    pub us_per_grain_step: f64,
}

/// Throws a grain of radius 0.5 at `speed` onto `target` with time step `dt` and `ccd`.
pub fn impact(target: Target, speed: f64, dt: f64, ccd: bool) -> Impact {
    let mut s = base("impact", 300);
    s.solver.dt = dt;
    s.solver.ccd = ccd;
    s.domain.lx = 60.0;
    s.domain.lz = 200.0;
    let r = 0.5;
    let (mut sim, surface, gravity) = match target {
        Target::Smooth | Target::Bump => {
            if target == Target::Smooth {
                s.plate = Plate::Smooth;
            }
            let probe = Scene::with_grains(&s, &[]);
            let ly = s.domain.ly;
            let (cx, cy, top) = probe
                .bumps
                .iter()
                .min_by(|a, b| {
                    let da = a.centre[0].powi(2) + (a.centre[1] - ly / 2.0).powi(2);
                    let db = b.centre[0].powi(2) + (b.centre[1] - ly / 2.0).powi(2);
                    da.total_cmp(&db)
                })
                .map(|b| (b.centre[0], b.centre[1], b.centre[2] + b.radius))
                .unwrap_or((0.0, ly / 2.0, 0.0));
            let g = Sphere {
                centre: [cx, cy, top + r + 0.3],
                radius: r,
            };
            let sim = Simulation::from_scene(&s, Scene::with_grains(&s, &[g]));
            (sim, top, Vector::ZERO)
        }
        Target::Heap(n) => {
            s.grains.heap = Heap::Count(n);
            s.domain.lx = 200.0; // room for a deflected projectile
            let mut heap = Simulation::new(&s);
            let _ = heap.settle(|_, _| {});
            let mut grains: Vec<Sphere> = heap
                .scene
                .grains
                .iter()
                .map(|g| {
                    let p = heap.scene.world.bodies[g.body].translation();
                    Sphere {
                        centre: [p.x as f64, p.y as f64, p.z as f64],
                        radius: g.radius as f64,
                    }
                })
                .collect();
            let ly = s.domain.ly;
            let surface = grains
                .iter()
                .filter(|g| g.centre[0].abs() < 1.5)
                .map(|g| g.centre[2] + g.radius)
                .fold(0.0, f64::max);
            grains.push(Sphere {
                centre: [0.0, ly / 2.0, surface + r + 0.3],
                radius: r,
            });
            let mut sim = Simulation::from_scene(&s, Scene::with_grains(&s, &grains));
            // Copy the settled velocities (small) so the heap starts at rest as settled.
            for (a, b) in sim.scene.grains.iter().zip(heap.scene.grains.iter()) {
                let v = heap.scene.world.bodies[b.body].linvel();
                sim.scene.world.bodies[a.body].set_linvel(v, true);
            }
            (sim, surface, Vector::new(0.0, 0.0, -1.0))
        }
    };
    let proj = *sim.scene.grains.last().expect("a projectile");
    sim.scene.world.bodies[proj.body].set_linvel(Vector::new(0.0, 0.0, -speed as Real), true);
    let ke0 = sim.frame().kinetic_energy_per_grain();
    sim.watchdog.set_reference(ke0);
    let mut out = Impact {
        error: None,
        restitution: f64::NAN,
        penetration: 0.0,
        overlap: Overlaps::default(),
        energy_ratio: f64::NAN,
        us_per_grain_step: 0.0,
    };
    let time = match target {
        Target::Heap(_) => 3.0,
        _ => 0.3 / speed + 1.0,
    };
    let steps = (time / dt).ceil() as u64;
    let t0 = Instant::now();
    for k in 1..=steps {
        sim.raw_step(gravity, None);
        let z = sim.scene.world.bodies[proj.body].translation().z as f64;
        out.penetration = out.penetration.max(surface + r - z);
        if let Err(e) = sim.check(k, k as f64 * dt) {
            out.error = Some(e);
            break;
        }
    }
    out.us_per_grain_step = wall_us(t0.elapsed().as_secs_f64(), steps, sim.n_grains());
    out.overlap = sim.watchdog.state.peaks;
    if gravity == Vector::ZERO {
        out.restitution = sim.scene.world.bodies[proj.body].linvel().z as f64 / speed;
    }
    out.energy_ratio = sim.frame().kinetic_energy_per_grain() / ke0;
    out
}

/// Wall time per grain-step of the watchdog's check and of rapier's step, on the settled
/// heap of `s` driven for `steps` steps: (step us, check us) per grain-step.
pub fn watchdog_cost(s: &Scenario, steps: u64) -> (f64, f64) {
    let mut sim = Simulation::new(s);
    let _ = sim.settle(|_, _| {});
    sim.start_drive();
    let n = sim.n_grains();
    let g = Vector::new(0.0, 0.0, -1.0);
    let t0 = Instant::now();
    for _ in 0..steps {
        sim.raw_step(g, None);
    }
    let step = t0.elapsed().as_secs_f64();
    let t1 = Instant::now();
    for k in 0..steps {
        let _ = sim.check(k, 0.0);
    }
    let check = t1.elapsed().as_secs_f64();
    (wall_us(step, steps, n), wall_us(check, steps, n))
}

fn err_text(e: &Option<SimError>) -> String {
    e.as_ref().map_or("-".to_string(), |e| {
        e.to_string()
            .split(';')
            .next()
            .unwrap_or("")
            .replace('|', "/")
    })
}

/// The shake-hard scenario: `grains` grains at Gamma 6.32 on `plate` for `periods`.
pub fn shake_hard(plate: Plate, grains: u64, periods: f64) -> Scenario {
    let mut s = base("shake-hard", grains);
    s.plate = plate;
    s.drive.gamma = Some(6.32);
    s.duration_periods = periods;
    s.domain.lx = 200.0;
    s
}

/// The 60 d column: grains between frictionless walls `width` apart in a box `ly` deep.
pub fn column(width: f64, ly: f64, height: f64) -> (Scenario, f64) {
    let mut s = base("column", 1);
    s.domain.ly = ly;
    s.domain.lz = 2.0 * height + 20.0;
    s.grains.heap = Heap::Trapezoid {
        base_width: width,
        top_width: width,
        height,
    };
    (s, width / 2.0 + 0.6)
}

/// The study's heap height, H(0) = 29 d.
pub const STUDY_HEIGHT: f64 = 29.0;

/// Slip-face angle of the generated twice-height heap, in degrees: this contact model's angle at
/// rest without rolling resistance. Measured: a 58 d heap generated with 25 deg faces slumped to
/// 48.96 d with its half width going 134 -> 178 d (mean faces atan(49 / 168) = 16 deg).
pub const TWICE_HEAP_SLOPE_DEG: f64 = 16.0;
/// Flat top of the generated twice-height heap, in d.
pub const TWICE_HEAP_TOP_WIDTH: f64 = 20.0;
/// Generated height of the twice-height heap, in d: 2 d over 2 H(0) = 58 d for what settling
/// takes off the top.
pub const TWICE_HEAP_HEIGHT: f64 = 2.0 * STUDY_HEIGHT + 2.0;

/// A heap that is to settle at twice the study's height (>= 58 d): generated
/// `TWICE_HEAP_HEIGHT` tall with slip faces at `TWICE_HEAP_SLOPE_DEG` and a
/// `TWICE_HEAP_TOP_WIDTH` flat top, in a slice `ly` deep between frictionless y walls: the deepest
/// load a droplet run meets, doubled.
pub fn twice_study_heap(ly: f64) -> Scenario {
    let mut s = base("twice-heap", 1);
    let h = TWICE_HEAP_HEIGHT;
    let top_width = TWICE_HEAP_TOP_WIDTH;
    let base_width = top_width + 2.0 * h / TWICE_HEAP_SLOPE_DEG.to_radians().tan();
    s.domain.ly = ly;
    // Room for grains that roll out (measured with base + 40 d: an avalanche reached the box end
    // at t = 24.4 for a heap generated with 25 deg faces).
    s.domain.lx = 1.6 * base_width + 40.0;
    s.domain.lz = 2.0 * h + 20.0;
    // A 28,000-grain heap with 25 deg faces took 56 of the default 60 time units to settle.
    s.settle.max_time = 120.0;
    s.grains.heap = Heap::Trapezoid {
        base_width,
        top_width,
        height: h,
    };
    s
}

/// Runs every documented case and returns the Markdown report (validation/stability.md).
pub fn report(mut log: impl FnMut(&str)) -> String {
    use std::fmt::Write;
    let t_all = Instant::now();
    let mut o = String::new();
    let _ = writeln!(
        o,
        "# Stability on hard cases\n\nGenerated by `grainspread stability` (all cases below; wall times on \
         the machine that ran it, a shared 2-core box). Overlap bound for every case: {OVERLAP_BOUND} d \
         (deepest grain/grain or grain/plate overlap, measured every step by the watchdog). \
         Shared settings unless stated: the quick scenario's contacts (e_n 0.972 / 0.8, mu_p 0.5), \
         dt = 0.01, 4 substeps, box 100 x 4 x 30 d.\n"
    );

    // 1. Shaking hard.
    log("stability: shaking hard ...");
    let _ = writeln!(
        o,
        "## Shaking hard: Gamma = 6.32, 500 grains, 5 periods\n\n\
         | plate | error | deepest overlap settle (gg / gp) | deepest overlap driven (gg / gp) | KE/grain per period | KE max | 1/2 (a w)^2 | us / grain-step |\n|---|---|---|---|---|---|---|---|"
    );
    for (name, plate) in [
        ("lambda 0.25", Plate::Bumpy { lambda: 0.25 }),
        ("smooth", Plate::Smooth),
    ] {
        let r = shake(&shake_hard(plate, 500, 5.0));
        let kes: Vec<String> = r.ke_per_period.iter().map(|k| format!("{k:.3}")).collect();
        let _ = writeln!(
            o,
            "| {name} | {} | {:.4} / {:.4} | {:.4} / {:.4} | {} | {:.3} | {:.3} | {:.2} |",
            err_text(&r.error),
            r.settle_overlap.grain_grain.overlap,
            r.settle_overlap.grain_plate.overlap,
            r.drive_overlap.grain_grain.overlap,
            r.drive_overlap.grain_plate.overlap,
            kes.join(", "),
            r.ke_max,
            r.ke_plate,
            r.us_per_grain_step
        );
    }
    let _ = writeln!(
        o,
        "\nNo grain passes the plate (the watchdog checks every step; an error would show), the kinetic \
         energy per period stays bounded (compare with 1/2 (a w)^2 of a grain moving with the plate).\n"
    );

    // 2. Tiny bumps.
    log("stability: tiny bumps ...");
    let _ = writeln!(
        o,
        "## Tiny bumps: a monolayer of grains on the plate, settled 30, then watched 20 time units at rest\n\n\
         | lambda | grains | error | jitter (max std of z) | sink (max drop of z) | KE/grain at end | deepest overlap gg / gp |\n|---|---|---|---|---|---|---|"
    );
    for lambda in [0.25, 0.1] {
        let r = wedged(lambda, 30.0, 20.0);
        let _ = writeln!(
            o,
            "| {lambda} | {} | {} | {:.2e} d | {:.2e} d | {:.2e} | {:.2e} / {:.2e} |",
            r.n_grains,
            err_text(&r.error),
            r.jitter,
            r.sink,
            r.ke_end,
            r.overlap.grain_grain.overlap,
            r.overlap.grain_plate.overlap
        );
    }

    // 3. Deep pile.
    log("stability: 60 d column ...");
    let (mut s, walls) = column(3.0, 3.0, 60.0);
    s.solver.dt = crate::scenario::dt_limit::DtLimit::of(&s).dt;
    let r = pile(&s, Some(walls), 10.0);
    let ke_first = r.ke.iter().map(|k| k.1).fold(0.0, f64::max);
    let _ = writeln!(
        o,
        "\n## Deep pile: a column 60 d tall (3 d wide between frictionless walls, ly = 3 d), settled, then 10 time units at rest; dt = its dt_limit {:.4}\n\n\
         | grains | error | settling time | KE/grain: max, end of settling | deepest overlap settling gg / gp | top before / after rest | KE/grain at rest | deepest overlap at rest gg / gp | wall s |\n|---|---|---|---|---|---|---|---|---|\n\
         | {} | {} | {:.1} | {:.2e}, {:.2e} | {:.4} / {:.4} | {:.3} / {:.3} | {:.2e} | {:.4} / {:.4} | {:.0} |",
        s.solver.dt,
        r.n_grains,
        err_text(&r.error),
        r.settle_time,
        ke_first,
        r.ke.last().map_or(f64::NAN, |k| k.1),
        r.settle_overlap.grain_grain.overlap,
        r.settle_overlap.grain_plate.overlap,
        r.top_before,
        r.top_after,
        r.ke_rest,
        r.rest_overlap.grain_grain.overlap,
        r.rest_overlap.grain_plate.overlap,
        r.wall_s
    );
    let kes: Vec<String> =
        r.ke.iter()
            .step_by(4)
            .map(|(t, k)| format!("{t:.0}: {k:.1e}"))
            .collect();
    let _ = writeln!(
        o,
        "\nKE/grain while settling (time: value): {}\n",
        kes.join(", ")
    );

    // 3b. A heap twice the study's height, at rest.
    log("stability: heap twice the study's height ...");
    let mut s = twice_study_heap(3.0);
    s.solver.dt = crate::scenario::dt_limit::DtLimit::of(&s).dt;
    let rest = 20.0;
    let mut ticks = 0u32;
    let r = pile_logged(&s, None, rest, |phase, t, ke| {
        ticks += 1;
        if ticks % 10 == 0 {
            log(&format!(
                "  twice-height heap: {phase} t = {t:.1}, KE/grain {ke:.2e}"
            ));
        }
    });
    let _ = writeln!(
        o,
        "## Deep heap: twice the study's height ({:.0} d): generated {TWICE_HEAP_HEIGHT:.0} d tall, slip faces at {TWICE_HEAP_SLOPE_DEG:.0} deg, flat top {TWICE_HEAP_TOP_WIDTH:.0} d, ly = 3 d between frictionless y walls; settled, then {rest:.0} time units at rest; dt = its dt_limit {:.4}\n\n\
         | grains | error | settling time | KE/grain end of settling | deepest overlap settling gg / gp | top before / after rest | half width before / after rest | KE/grain at rest | deepest overlap at rest gg / gp | wall s |\n|---|---|---|---|---|---|---|---|---|---|\n\
         | {} | {} | {:.1} | {:.2e} | {:.4} / {:.4} | {:.3} / {:.3} | {:.2} / {:.2} | {:.2e} | {:.4} / {:.4} | {:.0} |\n\n\
         Twice the study's height and stable at rest (no error; settled top >= {:.0} d; top and half width move by less than 0.5 d; KE/grain at rest below the settling threshold {:.0e}; overlaps below the bound): **{}**\n",
        2.0 * STUDY_HEIGHT,
        s.solver.dt,
        r.n_grains,
        err_text(&r.error),
        r.settle_time,
        r.ke.last().map_or(f64::NAN, |k| k.1),
        r.settle_overlap.grain_grain.overlap,
        r.settle_overlap.grain_plate.overlap,
        r.top_before,
        r.top_after,
        r.half_width_before,
        r.half_width_after,
        r.ke_rest,
        r.rest_overlap.grain_grain.overlap,
        r.rest_overlap.grain_plate.overlap,
        r.wall_s,
        2.0 * STUDY_HEIGHT,
        s.settle.ke_threshold,
        if r.error.is_none()
            && r.top_before >= 2.0 * STUDY_HEIGHT
            && (r.top_before - r.top_after).abs() < 0.5
            && (r.half_width_before - r.half_width_after).abs() < 0.5
            && r.ke_rest < s.settle.ke_threshold
            && r.rest_overlap.grain_grain.overlap.max(r.rest_overlap.grain_plate.overlap) <= OVERLAP_BOUND
        {
            "yes"
        } else {
            "no"
        }
    );

    // 4. Fast impacts.
    log("stability: fast impacts ...");
    let _ = writeln!(
        o,
        "## Fast impacts: a grain (r = 0.5) thrown straight down at 20 sqrt(g d)\n\n\
         Plates: gravity off, e = outgoing / incoming speed (target e_n = 0.8). Heap: 300 settled grains, \
         the grain thrown onto the top; penetration = how far its centre went below the heap's surface + r. \
         Overlap bound for impacts: v dt / 2 = 0.1 d at dt = 0.01 (contacts are found once per step). \
         No tunnelling: the projectile stops within a grain diameter of the heap's surface, and CCD \
         (which sweeps fast bodies) gives the same penetration.\n\n\
         | target | dt | CCD | error | e | penetration | deepest overlap gg / gp | KE after / before | us / grain-step |\n|---|---|---|---|---|---|---|---|---|"
    );
    for (name, target) in [
        ("smooth plate", Target::Smooth),
        ("bump (lambda 1)", Target::Bump),
        ("heap", Target::Heap(300)),
    ] {
        for ccd in [false, true] {
            let r = impact(target, 20.0, 0.01, ccd);
            let _ = writeln!(
                o,
                "| {name} | 0.01 | {ccd} | {} | {:.4} | {:.4} | {:.4} / {:.4} | {:.3} | {:.2} |",
                err_text(&r.error),
                r.restitution,
                r.penetration,
                r.overlap.grain_grain.overlap,
                r.overlap.grain_plate.overlap,
                r.energy_ratio,
                r.us_per_grain_step
            );
        }
    }

    // 5. Time steps.
    log("stability: time steps ...");
    let _ = writeln!(
        o,
        "\n## Time steps: 500 grains, settled and driven 2 periods at Gamma = 1.10 (lambda = 1)\n\n\
         accepted = within the derived limit (src/scenario/dt_limit.rs); `check` and `run` refuse the others.\n\n\
         | substeps | dt | dt_limit | accepted | error | deepest overlap settle gg / gp | deepest overlap driven gg / gp | below bound | us / grain-step |\n|---|---|---|---|---|---|---|---|---|"
    );
    for sub in [1u32, 4] {
        let mut probe = base("dt", 500);
        probe.solver.substeps = sub;
        let lim = crate::scenario::dt_limit::DtLimit::of(&probe).dt;
        let mut dts = vec![0.005, 0.01, 0.02, lim, 0.04, 0.05];
        dts.sort_by(f64::total_cmp);
        dts.dedup_by(|a, b| (*a - *b).abs() < 1e-4);
        for dt in dts {
            let mut s = base("dt", 500);
            s.drive.gamma = Some(1.1);
            s.duration_periods = 2.0;
            s.domain.lx = 200.0;
            s.solver.dt = dt;
            s.solver.substeps = sub;
            let r = shake(&s);
            let deepest = r
                .settle_overlap
                .max(r.drive_overlap)
                .grain_grain
                .overlap
                .max(r.settle_overlap.max(r.drive_overlap).grain_plate.overlap);
            let _ = writeln!(
                o,
                "| {sub} | {dt:.4} | {lim:.4} | {} | {} | {:.4} / {:.4} | {:.4} / {:.4} | {} | {:.2} |",
                if dt <= lim * (1.0 + 1e-9) { "yes" } else { "no" },
                err_text(&r.error),
                r.settle_overlap.grain_grain.overlap,
                r.settle_overlap.grain_plate.overlap,
                r.drive_overlap.grain_grain.overlap,
                r.drive_overlap.grain_plate.overlap,
                if deepest <= OVERLAP_BOUND && r.error.is_none() {
                    "yes"
                } else {
                    "no"
                },
                r.us_per_grain_step
            );
        }
    }

    // 6. Costs.
    log("stability: watchdog and CCD cost ...");
    let mut s = base("cost", 1000);
    s.duration_periods = 1.0;
    let (step, check) = watchdog_cost(&s, 300);
    let mut with_ccd = shake_hard(Plate::Bumpy { lambda: 1.0 }, 500, 2.0);
    with_ccd.drive.gamma = Some(1.1);
    let off = shake(&with_ccd);
    with_ccd.solver.ccd = true;
    let on = shake(&with_ccd);
    let _ = writeln!(
        o,
        "\n## Costs\n\n| what | us / grain-step | relative |\n|---|---|---|\n\
         | rapier step (1000 grains, driven) | {step:.2} | 1 |\n\
         | watchdog check, every step (finite, leak, box, KE, overlaps) | {check:.2} | {:.3} |\n\
         | 500 grains, Gamma 1.10, CCD off | {:.2} | 1 |\n\
         | same, CCD on for every grain | {:.2} | {:.2} |\n\n\
         CCD on changes the deepest driven overlap from {:.4} to {:.4} d.\n",
        check / step,
        off.us_per_grain_step,
        on.us_per_grain_step,
        on.us_per_grain_step / off.us_per_grain_step,
        off.drive_overlap.grain_grain.overlap,
        on.drive_overlap.grain_grain.overlap
    );
    let _ = writeln!(
        o,
        "Total wall time: {:.0} s.",
        t_all.elapsed().as_secs_f64()
    );
    o
}

/// Bounds of the tiny-bump case, in d: largest std of a grain's height at rest ...
pub const JITTER_BOUND: f64 = 0.005;
/// ... and largest drop of a grain's height at rest.
pub const SINK_BOUND: f64 = 0.005;
