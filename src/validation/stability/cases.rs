//! The hard cases with a heap: shaking hard, a grain wedged between tiny bumps, deep piles, and
//! what the watchdog's check costs.

use super::scenarios::*;
use crate::analysis::overlap::Overlaps;
use crate::dynamics::scene::Scene;
use crate::dynamics::ColliderKind;
use crate::geometry::Sphere;
use crate::pipeline::simulation::{SimError, Simulation};
use crate::scenario::{Plate, Scenario};
use rand::{Rng, SeedableRng};
use rapier3d::prelude::*;
use std::time::Instant;

pub(super) fn wall_us(wall: f64, steps: u64, grains: usize) -> f64 {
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
