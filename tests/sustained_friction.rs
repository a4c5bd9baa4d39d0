//! Sustained (resting-contact) friction with the default hook: a sphere and a small rigid
//! cluster on an inclined flat plate, and a grain on a plate accelerating sideways, start to
//! slide at Coulomb's threshold.
//!
//! Coulomb's thresholds: a body that cannot roll (the cluster, a grain with rotation locked)
//! slides when tan(theta) (or a / g) exceeds mu_p. A free sphere rolls instead; its contact
//! point slips only when the friction rolling needs, 2/7 of the driving force, exceeds
//! mu_p N: tan(theta) or a / g > 7/2 mu_p.

mod common;
use grainspread::dynamics::scene::Scene;
use grainspread::dynamics::ColliderKind;
use grainspread::geometry::Sphere;
use grainspread::pipeline::simulation::Simulation;
use grainspread::scenario::Scenario;
use rapier3d::prelude::*;

fn flat(extra: &[(&str, &str)]) -> Scenario {
    let mut r = vec![("plate: Bumpy(lambda: 1.0)", "plate: Smooth")];
    r.extend_from_slice(extra);
    common::scenario(&r)
}

const TIME: f64 = 3.0;

/// A 1 d sphere resting on the plate under gravity tilted by `theta` degrees (an incline):
/// returns (velocity along the slope, contact-point slip velocity) after TIME.
fn sphere_on_incline(theta: f64) -> (f64, f64) {
    let s = flat(&[]);
    let g = grav(theta);
    let grain = Sphere {
        centre: [0.0, s.domain.ly / 2.0, 0.5],
        radius: 0.5,
    };
    let mut sim = Simulation::from_scene(&s, Scene::with_grains(&s, &[grain]));
    for _ in 0..(TIME / s.solver.dt).round() as usize {
        sim.raw_step(g, None);
    }
    let b = &sim.scene.world.bodies[sim.scene.grains[0].body];
    let (v, w) = (b.linvel(), b.angvel());
    (v.x as f64, (v.x - 0.5 * w.y) as f64)
}

fn grav(theta_deg: f64) -> Vector {
    let t = theta_deg.to_radians();
    Vector::new(t.sin() as Real, 0.0, -t.cos() as Real)
}

/// A rigid 2 x 2 cluster of touching 1 d spheres (one body, four ball colliders) resting on
/// the tilted plate: its velocity along the slope after TIME.
fn cluster_on_incline(theta: f64) -> f64 {
    let s = flat(&[]);
    let mut sim = Simulation::from_scene(&s, Scene::with_grains(&s, &[]));
    let w = &mut sim.scene.world;
    let y = (s.domain.ly / 2.0) as Real;
    let body = w.bodies.insert(
        RigidBodyBuilder::dynamic()
            .translation(Vector::new(0.0, y, 0.5))
            .can_sleep(false)
            .build(),
    );
    for (dx, dy) in [(-0.5, -0.5), (0.5, -0.5), (-0.5, 0.5), (0.5, 0.5)] {
        let c = ColliderBuilder::ball(0.5)
            .density(s.grains.density as Real)
            .translation(Vector::new(dx, dy, 0.0))
            .user_data(ColliderKind::Grain as u128)
            .active_hooks(ActiveHooks::MODIFY_SOLVER_CONTACTS)
            .build();
        w.colliders.insert_with_parent(c, body, &mut w.bodies);
    }
    let g = grav(theta);
    for _ in 0..(TIME / s.solver.dt).round() as usize {
        sim.raw_step(g, None);
    }
    sim.scene.world.bodies[body].linvel().x as f64
}

#[test]
fn cluster_starts_sliding_at_the_coulomb_angle() {
    let mu = flat(&[]).contacts.grain_plate.mu_p;
    let coulomb = mu.atan().to_degrees(); // 26.57 degrees
    let below = cluster_on_incline(coulomb - 2.0);
    assert!(below.abs() < 1e-3, "{:.2} deg: v = {below}", coulomb - 2.0);
    // Above, it slides with a = g (sin - mu cos): the mu_p it feels, within 5 %, so the
    // threshold angle atan(mu) is within 0.7 degrees.
    let theta = coulomb + 2.0;
    let t = theta.to_radians();
    let above = cluster_on_incline(theta);
    let mu_eff = (t.sin() - above / TIME) / t.cos();
    assert!(
        above > 0.0 && (mu_eff / mu - 1.0).abs() < 0.05,
        "{theta:.2} deg: v = {above}, kinetic mu {mu_eff}"
    );
}

#[test]
fn sphere_rolls_below_and_slips_above_its_coulomb_angle() {
    let mu = flat(&[]).contacts.grain_plate.mu_p;
    let slip_angle = (3.5 * mu).atan().to_degrees(); // 60.26 degrees
    let theta = slip_angle - 2.0;
    let (v, slip) = sphere_on_incline(theta);
    // Rolling without slipping: a = 5/7 g sin(theta).
    let expect = 5.0 / 7.0 * theta.to_radians().sin() * TIME;
    assert!(
        (v / expect - 1.0).abs() < 0.02,
        "{theta:.2} deg: v = {v}, rolling {expect}"
    );
    assert!(slip.abs() < 0.01, "{theta:.2} deg: slip {slip}");
    let theta = slip_angle + 2.0;
    let t = theta.to_radians();
    let (_, slip) = sphere_on_incline(theta);
    // Sliding: the contact point accelerates at g (sin - 7/2 mu cos).
    let expect = (t.sin() - 3.5 * mu * t.cos()) * TIME;
    assert!(
        (slip / expect - 1.0).abs() < 0.15,
        "{theta:.2} deg: slip {slip}, Coulomb {expect}"
    );
}

/// A 1 d grain resting on the kinematic plate, which accelerates sideways at `a` (x = a t^2 / 2)
/// from rest: the grain's velocity relative to the plate after TIME.
fn dragged(a_over_g: f64, roll: bool) -> f64 {
    let s = flat(&[("method: BodyForce", "method: KinematicPlate")]);
    let grain = Sphere {
        centre: [0.0, s.domain.ly / 2.0, 0.5],
        radius: 0.5,
    };
    let mut sim = Simulation::from_scene(&s, Scene::with_grains(&s, &[grain]));
    let body = sim.scene.grains[0].body;
    if !roll {
        sim.scene.world.bodies[body].lock_rotations(true, true);
    }
    let dt = s.solver.dt;
    let n = (TIME / dt).round() as usize;
    for k in 1..=n {
        let t = k as f64 * dt;
        sim.raw_step(Vector::new(0.0, 0.0, -1.0), Some(0.5 * a_over_g * t * t));
    }
    sim.scene.world.bodies[body].linvel().x as f64 - a_over_g * TIME
}

#[test]
fn grain_is_dragged_until_the_plate_acceleration_exceeds_mu_p_g() {
    let mu = flat(&[]).contacts.grain_plate.mu_p;
    // A grain that cannot roll: threshold mu_p g.
    let below = dragged(0.95 * mu, false);
    assert!(below.abs() < 0.01, "a = 0.95 mu g: lag {below}");
    let above = dragged(1.05 * mu, false);
    let expect = -(0.05 * mu) * TIME; // lags at (a - mu g) t
    assert!(
        (above / expect - 1.0).abs() < 0.2,
        "a = 1.05 mu g: lag {above}, Coulomb {expect}"
    );
    // A free sphere rolls (its centre follows at 2/7 of the plate's acceleration, lagging by
    // 5/7 a t), slipping only above 7/2 mu_p g.
    let a = 0.95 * 3.5 * mu;
    let lag = dragged(a, true);
    assert!(
        (lag / (-5.0 / 7.0 * a * TIME) - 1.0).abs() < 0.02,
        "a = 0.95 (7/2) mu g: lag {lag}"
    );
    let a = 1.05 * 3.5 * mu;
    let lag = dragged(a, true);
    // Slipping: the centre accelerates at mu_p g, lagging by (a - mu_p g) t, between the
    // rolling lag (5/7 a t) and it.
    let sliding = (mu - a) * TIME;
    assert!(
        (lag / sliding - 1.0).abs() < 0.01,
        "a = 1.05 (7/2) mu g: lag {lag}, sliding {sliding}"
    );
}
