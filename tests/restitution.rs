//! Normal restitution set by the contact hook: a ball on the flat plate and on a bump gives
//! e_n = 0.8, a head-on grain/grain collision e_n = 0.972, within 1 %, over impact speeds.
//! Gravity is off during the collision so the outgoing speed is read without free-flight error.

mod common;
use grainspread::dynamics::scene::Scene;
use grainspread::geometry::Sphere;
use grainspread::pipeline::simulation::Simulation;
use grainspread::scenario::Scenario;
use rapier3d::prelude::*;

fn plate_scenario(plate: &str) -> Scenario {
    common::scenario(&[("plate: Bumpy(lambda: 1.0)", plate)])
}

/// Runs `sim` with zero gravity for `time`, returns the grains' final velocities.
fn coast(sim: &mut Simulation, time: f64) -> Vec<Vector> {
    let steps = (time / sim.scenario.solver.dt).ceil() as usize;
    for _ in 0..steps {
        sim.raw_step(Vector::ZERO, None);
    }
    sim.scene
        .grains
        .iter()
        .map(|g| sim.scene.world.bodies[g.body].linvel())
        .collect()
}

fn ball_on_plate(plate: &str, speed: f64) -> f64 {
    ball_on_plate_in(plate_scenario(plate), speed)
}

fn ball_on_plate_in(s: Scenario, speed: f64) -> f64 {
    let ly = s.domain.ly;
    let probe = Scene::with_grains(&s, &[]);
    // Above the bump nearest the box centre (or anywhere on the smooth plate).
    let (cx, cy, top) = probe
        .bumps
        .iter()
        .min_by(|a, b| {
            let da = a.centre[0].powi(2) + (a.centre[1] - ly / 2.0).powi(2);
            let db = b.centre[0].powi(2) + (b.centre[1] - ly / 2.0).powi(2);
            da.partial_cmp(&db).unwrap()
        })
        .map(|b| (b.centre[0], b.centre[1], b.centre[2] + b.radius))
        .unwrap_or((0.0, ly / 2.0, 0.0));
    let r = 0.5;
    let grain = Sphere {
        centre: [cx, cy, top + r + 0.3],
        radius: r,
    };
    let mut sim = Simulation::from_scene(&s, Scene::with_grains(&s, &[grain]));
    let body = sim.scene.grains[0].body;
    sim.scene.world.bodies[body].set_linvel(Vector::new(0.0, 0.0, -speed as Real), true);
    let v = coast(&mut sim, 0.3 / speed + 1.0);
    v[0].z as f64 / speed
}

#[test]
fn ball_on_flat_plate_bounces_with_grain_plate_e_n() {
    for speed in [0.2, 0.5, 1.0, 2.0, 5.0] {
        let e = ball_on_plate("plate: Smooth", speed);
        assert!((e - 0.8).abs() < 0.008, "speed {speed}: e_n = {e}");
    }
}

#[test]
fn ball_on_a_bump_bounces_with_grain_plate_e_n() {
    for speed in [0.2, 0.5, 1.0, 2.0, 5.0] {
        let e = ball_on_plate("plate: Bumpy(lambda: 1.0)", speed);
        assert!((e - 0.8).abs() < 0.008, "speed {speed}: e_n = {e}");
    }
}

fn head_on(r1: f64, r2: f64, speed: f64) -> f64 {
    head_on_in(plate_scenario("plate: Smooth"), r1, r2, speed)
}

fn head_on_in(s: Scenario, r1: f64, r2: f64, speed: f64) -> f64 {
    let y = s.domain.ly / 2.0;
    let grains = [
        Sphere {
            centre: [-(r1 + 0.2), y, 10.0],
            radius: r1,
        },
        Sphere {
            centre: [r2 + 0.2, y, 10.0],
            radius: r2,
        },
    ];
    let mut sim = Simulation::from_scene(&s, Scene::with_grains(&s, &grains));
    let (a, b) = (sim.scene.grains[0].body, sim.scene.grains[1].body);
    sim.scene.world.bodies[a].set_linvel(Vector::new(speed as Real / 2.0, 0.0, 0.0), true);
    sim.scene.world.bodies[b].set_linvel(Vector::new(-speed as Real / 2.0, 0.0, 0.0), true);
    let v = coast(&mut sim, 0.4 / speed + 1.0);
    (v[1].x - v[0].x) as f64 / speed
}

#[test]
fn head_on_grain_grain_collision_has_grain_grain_e_n() {
    for speed in [0.2, 0.5, 1.0, 2.0, 5.0] {
        for (r1, r2) in [(0.5, 0.5), (0.4, 0.6)] {
            let e = head_on(r1, r2, speed);
            assert!(
                (e - 0.972).abs() < 0.00972,
                "speed {speed}, radii {r1}/{r2}: e_n = {e}"
            );
        }
    }
}

#[test]
fn hook_on_plate_pairs_only_keeps_e_n_of_both_pair_kinds() {
    // `hook_pairs: Plate`: grain/grain e_n from the colliders' coefficients (rapier's own
    // restitution on new contacts), grain/plate e_n from the hook.
    let s = common::scenario(&[
        ("plate: Bumpy(lambda: 1.0)", "plate: Smooth"),
        ("hook_mode: Full,", "hook_mode: Full, hook_pairs: Plate,"),
    ]);
    assert_eq!(s.solver.hook_pairs, grainspread::scenario::HookPairs::Plate);
    for speed in [0.2, 1.0, 5.0] {
        for (r1, r2) in [(0.5, 0.5), (0.4, 0.6)] {
            let e = head_on_in(s.clone(), r1, r2, speed);
            assert!(
                (e - 0.972).abs() < 0.00972,
                "hook on plate pairs, speed {speed}, radii {r1}/{r2}: e_n = {e}"
            );
        }
    }
    for speed in [0.2, 1.0, 5.0] {
        let e = ball_on_plate_in(s.clone(), speed);
        assert!(
            (e - 0.8).abs() < 0.008,
            "hook on plate pairs, speed {speed}: grain/plate e_n = {e}"
        );
    }
}

#[test]
fn without_the_hook_rapier_does_not_bounce() {
    // The measuring stick is live: with hooks off, rapier's default restitution 0 is seen.
    let s = common::scenario(&[
        ("plate: Bumpy(lambda: 1.0)", "plate: Smooth"),
        ("hooks: true", "hooks: false"),
    ]);
    let grain = Sphere {
        centre: [0.0, s.domain.ly / 2.0, 0.8],
        radius: 0.5,
    };
    let mut sim = Simulation::from_scene(&s, Scene::with_grains(&s, &[grain]));
    let body = sim.scene.grains[0].body;
    sim.scene.world.bodies[body].set_linvel(Vector::new(0.0, 0.0, -1.0), true);
    let v = coast(&mut sim, 1.3);
    assert!(v[0].z.abs() < 0.05, "vz = {}", v[0].z);
}

use grainspread::scenario::HookMode;
use grainspread::validation::contact_fidelity::{cases, rapier_at, reference, Setting, LEADS};

#[test]
fn head_on_e_n_within_1_percent_for_every_pair_kind_and_hook_mode() {
    // Equal and 0.8 d / 1.2 d grain pairs, 1 d and 1.2 d grains on the flat plate, on bumps of
    // lambda 0.25, 0.5, 1; impact speeds 0.2 to 5 sqrt(g d), four arrival phases in a step; the
    // soft-sphere reference gives the scenario's e_n (checked in tests/contact_reference.rs).
    let s = common::scenario(&[]);
    for mode in [HookMode::Restitution, HookMode::Full] {
        let setting = Setting {
            dt: s.solver.dt,
            substeps: s.solver.substeps,
            mode: Some(mode),
        };
        for c in cases(&[0.2, 0.5, 1.0, 2.0, 5.0], &[0.0]) {
            let target = reference(&s, &c).e_n;
            for lead in LEADS {
                let e = rapier_at(&s, &c, &setting, lead, |_| {}).e_n;
                assert!(
                    (e / target - 1.0).abs() < 0.01,
                    "{mode:?} {} v_n {}: e_n {e}, reference {target}",
                    c.pair_label(),
                    c.v_n
                );
            }
        }
    }
}

/// Drops a 1 d grain from rest with its bottom `h` above the flat plate, under gravity, and
/// returns the effective restitution sqrt(h_up / h) of the first bounce (h_up: apex after it).
fn drop_restitution(h: f64) -> f64 {
    drop_restitution_in(plate_scenario("plate: Smooth"), h)
}

fn drop_restitution_in(s: Scenario, h: f64) -> f64 {
    let r = 0.5;
    let grain = Sphere {
        centre: [0.0, s.domain.ly / 2.0, r + h],
        radius: r,
    };
    let mut sim = Simulation::from_scene(&s, Scene::with_grains(&s, &[grain]));
    let body = sim.scene.grains[0].body;
    let (mut bounced, mut apex) = (false, 0.0f64);
    let steps = (4.0 * (2.0 * h).sqrt() / s.solver.dt).ceil() as usize + 20;
    for _ in 0..steps {
        sim.raw_step(Vector::new(0.0, 0.0, -1.0), None);
        let b = &sim.scene.world.bodies[body];
        if b.linvel().z > 0.0 {
            bounced = true;
        }
        if bounced {
            apex = apex.max(b.translation().z as f64 - r);
        }
    }
    (apex.max(0.0) / h).sqrt()
}

#[test]
fn slow_drops_and_resting_contacts() {
    // Rigid restitution acts on every new contact, at any speed; what differs from the
    // spring-dashpot (speed-independent e_n) at low speed is the time step under gravity:
    // rapier's target is e_n times the approach speed at the start of the impact step, so the
    // speed gained during the fraction of a step before contact bounces with e = 0 (and the
    // study's soft contact lasts 5e-3, less than a step). Measured on the flat plate (e_n 0.8,
    // dt 1e-2, 4 substeps), effective e = sqrt(apex / drop height):
    // impact 1 -> 0.791, 0.5 -> 0.782, 0.2 -> 0.754, 0.1 -> 0.707, 0.05 -> 0.615.
    for (v, lo, hi) in [(1.0, 0.784, 0.8), (0.2, 0.736, 0.8), (0.05, 0.55, 0.68)] {
        let e = drop_restitution(v * v / 2.0);
        assert!(e > lo && e <= hi, "drop at impact speed {v}: e = {e}");
    }
    // Resting contacts get no restitution: a grain placed on the plate stays there.
    assert!(drop_apex_is_tiny());
}

/// A grain resting on the plate never rises more than 1e-3 d.
fn drop_apex_is_tiny() -> bool {
    let s = plate_scenario("plate: Smooth");
    let grain = Sphere {
        centre: [0.0, s.domain.ly / 2.0, 0.5],
        radius: 0.5,
    };
    let mut sim = Simulation::from_scene(&s, Scene::with_grains(&s, &[grain]));
    let body = sim.scene.grains[0].body;
    let mut top = 0.0f64;
    for _ in 0..300 {
        sim.raw_step(Vector::new(0.0, 0.0, -1.0), None);
        top = top.max(sim.scene.world.bodies[body].translation().z as f64 - 0.5);
    }
    top < 1e-3
}

#[test]
fn restitution_at_impact_keeps_slow_drops_bouncing_with_e_n() {
    // The same drops with `solver.restitution_at_impact`: the approach speed the step's gravity
    // adds before the contact closes now bounces too. A model of the step (substeps of dt/4,
    // the contact holding the grain from closing to the step's end, the restitution of the
    // closing speed at its end) gives 0.798 / 0.789 / 0.758 at impacts 1 / 0.2 / 0.05 against
    // 0.791 / 0.754 / 0.615 without it; measured here 0.7978 / 0.7889 / 0.7577.
    let mut s = plate_scenario("plate: Smooth");
    s.solver.restitution_at_impact = true;
    for (v, lo, hi) in [(1.0, 0.795, 0.8), (0.2, 0.785, 0.795), (0.05, 0.75, 0.765)] {
        let e = drop_restitution_in(s.clone(), v * v / 2.0);
        eprintln!("restitution_at_impact: drop at {v}: e = {e:.4}");
        assert!(e > lo && e <= hi, "drop at impact speed {v}: e = {e}");
    }
}
