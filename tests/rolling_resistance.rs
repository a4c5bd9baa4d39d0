//! Rolling resistance (`contacts.rolling`, off by default; `src/dynamics/rolling_resistance.rs`):
//! a sphere rolling on the flat plate stops where the plastic rolling torque predicts, rolls on
//! without it, and a resting pile stays at rest with it.
//!
//! Prediction: a sphere (I = 2/5 m R^2) rolling without slipping under a constant resisting
//! torque mu_r R F_n, F_n = m g, turns about its contact point (I_c = 7/5 m R^2), so it
//! decelerates at a = mu_r R m g R / I_c = 5/7 mu_r g and stops after v0^2 / (2 a).

mod common;
use grainspread::dynamics::scene::Scene;
use grainspread::geometry::Sphere;
use grainspread::pipeline::simulation::Simulation;
use grainspread::scenario::Scenario;
use rapier3d::prelude::*;

const PLATE_LAW: &str = "grain_plate: (e_n: 0.8, e_t: 0.35, mu_p: 0.5),";

/// quick.ron with rolling resistance mu_r on both pair kinds (None: off, the default).
fn with_rolling(mu_r: Option<f64>, plate: &str) -> Scenario {
    let rolling = mu_r.map_or(PLATE_LAW.to_string(), |m| {
        format!("{PLATE_LAW} rolling: (grain_grain: {m}, grain_plate: {m}),")
    });
    common::scenario(&[("plate: Bumpy(lambda: 1.0)", plate), (PLATE_LAW, &rolling)])
}

const MU_R: f64 = 0.1;
const V0: f64 = 1.0;

/// A 1 d sphere on the flat plate launched rolling at V0 along x: (distance travelled, speed)
/// after `time`.
fn roll(mu_r: Option<f64>, time: f64) -> (f64, f64) {
    let s = with_rolling(mu_r, "plate: Smooth");
    let r = 0.5;
    let x0 = -0.4 * s.domain.lx;
    let grain = Sphere {
        centre: [x0, s.domain.ly / 2.0, r],
        radius: r,
    };
    let mut sim = Simulation::from_scene(&s, Scene::with_grains(&s, &[grain]));
    let body = sim.scene.grains[0].body;
    // Rest on the plate first (the contact bears its load), then launch.
    for _ in 0..20 {
        sim.raw_step(Vector::new(0.0, 0.0, -1.0), None);
    }
    let b = &mut sim.scene.world.bodies[body];
    let start = b.translation().x as f64;
    b.set_linvel(Vector::new(V0 as Real, 0.0, 0.0), true);
    // Rolling without slipping: v + w x (-R z) = 0, so w_y = v / R.
    b.set_angvel(Vector::new(0.0, (V0 / r) as Real, 0.0), true);
    for _ in 0..(time / s.solver.dt).round() as usize {
        sim.raw_step(Vector::new(0.0, 0.0, -1.0), None);
    }
    let b = &sim.scene.world.bodies[body];
    (b.translation().x as f64 - start, b.linvel().length() as f64)
}

#[test]
fn rolling_sphere_stops_where_the_plastic_rolling_torque_predicts() {
    let a = 5.0 / 7.0 * MU_R;
    let predicted = V0 * V0 / (2.0 * a); // 7.0 d
    let t_stop = V0 / a; // 14 sqrt(d/g)
    let (dist, v) = roll(Some(MU_R), 1.5 * t_stop);
    eprintln!("mu_r {MU_R}: stopped after {dist:.4} d (predicted {predicted:.4}), v {v:.2e}");
    assert!(v < 1e-3, "still moving at {v} after 1.5 t_stop");
    assert!(
        (dist / predicted - 1.0).abs() < 0.02,
        "stopping distance {dist} d, predicted {predicted} d"
    );
    // Half-way in time it has covered 3/4 of the distance (constant deceleration).
    let (half, _) = roll(Some(MU_R), 0.5 * t_stop);
    assert!(
        (half / (0.75 * predicted) - 1.0).abs() < 0.02,
        "at t_stop / 2: {half} d, constant deceleration gives {}",
        0.75 * predicted
    );
}

#[test]
fn without_rolling_resistance_the_sphere_keeps_rolling() {
    let a = 5.0 / 7.0 * MU_R;
    let t_stop = V0 / a;
    let (dist, v) = roll(None, 1.5 * t_stop);
    // Rolls on at V0: 1.5 t_stop V0 = 3 x the stopping distance with mu_r = 0.1.
    eprintln!("off: {dist:.3} d after 1.5 t_stop, v {v:.4}");
    assert!(v > 0.99 * V0, "slowed to {v}");
    assert!(dist > 0.99 * 1.5 * t_stop * V0, "{dist} d");
}

/// What a settled pile did in the steps after settling.
struct Pile {
    converged: bool,
    /// Largest displacement of a grain, in d.
    moved: f64,
    /// Kinetic energy per grain (translation and rotation) at the start and largest over the
    /// steps, in m g d.
    ke_start: f64,
    ke_max: f64,
    /// Largest grain speed over the last 100 steps, in sqrt(g d).
    v_end: f64,
}

/// A 150-grain pile on the bumpy plate (lambda = 1), settled to 1e-5 m g d per grain, then
/// `steps` more steps under gravity.
fn pile(mu_r: Option<f64>, steps: usize) -> Pile {
    let mut s = with_rolling(mu_r, "plate: Bumpy(lambda: 1.0)");
    s.grains.heap = grainspread::scenario::Heap::Count(150);
    s.domain.y_boundary = grainspread::scenario::YBoundary::Walls;
    s.domain.ly = 4.0;
    s.settle.ke_threshold = 1e-5;
    let mut sim = Simulation::new(&s);
    let report = sim.settle(|_, _| {}).expect("settles");
    let f = sim.frame();
    let (before, ke_start) = (f.positions.clone(), f.kinetic_energy_per_grain());
    let (mut ke_max, mut v_end) = (ke_start, 0.0f64);
    for k in 0..steps {
        sim.raw_step(Vector::new(0.0, 0.0, -1.0), None);
        let f = sim.frame();
        ke_max = ke_max.max(f.kinetic_energy_per_grain());
        if k + 100 >= steps {
            for v in &f.velocities {
                v_end = v_end.max((v[0] * v[0] + v[1] * v[1] + v[2] * v[2]).sqrt() as f64);
            }
        }
    }
    let after = sim.frame().positions;
    let moved = before
        .iter()
        .zip(&after)
        .map(|(p, q)| {
            let d: f32 = (0..3).map(|i| (p[i] - q[i]).powi(2)).sum();
            d.sqrt() as f64
        })
        .fold(0.0, f64::max);
    Pile {
        converged: report.converged,
        moved,
        ke_start,
        ke_max,
        v_end,
    }
}

#[test]
fn a_resting_pile_stays_at_rest_with_rolling_resistance() {
    let on = pile(Some(MU_R), 300);
    let off = pile(None, 300);
    for (name, p) in [("on", &on), ("off", &off)] {
        eprintln!(
            "rolling {name}: converged {}, max displacement {:.2e} d, KE/grain start {:.2e} max {:.2e}, \
             max speed over the last 100 steps {:.2e}",
            p.converged, p.moved, p.ke_start, p.ke_max, p.v_end
        );
    }
    assert!(
        on.converged,
        "the pile did not settle with rolling resistance"
    );
    // No grain flows or creeps, no energy is fed in (the rolling impulses only remove it).
    assert!(
        on.moved < 0.01,
        "a grain moved {} d in 3 time units",
        on.moved
    );
    assert!(on.v_end < 1e-2, "a grain still moves at {}", on.v_end);
    assert!(
        on.ke_max <= 1.5 * on.ke_start,
        "kinetic energy per grain rose from {} to {}",
        on.ke_start,
        on.ke_max
    );
}
