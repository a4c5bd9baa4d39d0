//! Periodic boundary in y (issue 4): wrapping, collisions across the seam against the same
//! collision mid-box, momentum of a free cluster, and a settled heap without a seam.

mod common;
use grainspread::dynamics::scene::Scene;
use grainspread::geometry::Sphere;
use grainspread::pipeline::simulation::Simulation;
use grainspread::scenario::{Scenario, YBoundary};
use rapier3d::prelude::*;

/// A smooth-plate periodic scenario, box 100 x `ly` x 30.
fn periodic_scenario(ly: f64) -> Scenario {
    let mut s = common::scenario(&[("plate: Bumpy(lambda: 1.0)", "plate: Smooth")]);
    s.domain.lx = 100.0;
    s.domain.ly = ly;
    s.domain.y_boundary = YBoundary::Periodic;
    s
}

/// One grain's state: position, velocity, spin (frame values: wrapped y).
#[derive(Debug, Clone, Copy)]
struct State {
    p: [f32; 3],
    v: [f32; 3],
    w: [f32; 3],
}

fn states(sim: &Simulation) -> Vec<State> {
    let f = sim.frame();
    (0..f.len())
        .map(|i| State {
            p: f.positions[i],
            v: f.velocities[i],
            w: f.spins[i],
        })
        .collect()
}

/// Grains at z = 10 with given centres (y wrapped by the caller), radii, velocities and spins;
/// steps `time` with no gravity.
fn coast(s: &Scenario, grains: &[([f64; 3], f64, [f32; 3], [f32; 3])], time: f64) -> Vec<State> {
    let spheres: Vec<Sphere> = grains
        .iter()
        .map(|(c, r, _, _)| Sphere {
            centre: *c,
            radius: *r,
        })
        .collect();
    let mut sim = Simulation::from_scene(s, Scene::with_grains(s, &spheres));
    for (g, (_, _, v, w)) in sim.scene.grains.clone().iter().zip(grains) {
        let rb = &mut sim.scene.world.bodies[g.body];
        rb.set_linvel(Vector::new(v[0], v[1], v[2]), true);
        rb.set_angvel(Vector::new(w[0], w[1], w[2]), true);
    }
    let steps = (time / s.solver.dt).round() as usize;
    for _ in 0..steps {
        sim.raw_step(Vector::ZERO, None);
    }
    states(&sim)
}

#[test]
fn grain_crossing_ly_comes_back_at_zero_unchanged() {
    let s = periodic_scenario(10.0);
    let v = [0.3, 1.5, -0.2];
    let w = [0.7, -0.4, 1.1];
    // Starts at y = 9.0, moves +1.5 per time unit: crosses y = 10 at t = 0.67.
    for (time, expect_y) in [(0.5, 9.75), (1.0, 0.5), (6.0, 8.0)] {
        let out = coast(&s, &[([0.0, 9.0, 10.0], 0.5, v, w)], time);
        let g = out[0];
        assert!(
            (0.0..10.0).contains(&g.p[1]) && (g.p[1] - expect_y).abs() < 1e-3,
            "t = {time}: y = {} (expected {expect_y})",
            g.p[1]
        );
        for k in 0..3 {
            assert!((g.v[k] - v[k]).abs() < 1e-5, "t = {time}: v = {:?}", g.v);
            assert!((g.w[k] - w[k]).abs() < 1e-5, "t = {time}: w = {:?}", g.w);
        }
    }
}

/// A binary collision centred at y = `yc`: grains of radii r1, r2 approach along `u` (unit, in
/// the x-y plane) with relative speed `speed`, impact parameter `b` (in the x-y plane, normal to
/// u), first grain spinning with `w1`. Returns both grains' outgoing states.
fn binary(
    s: &Scenario,
    yc: f64,
    u: [f64; 2],
    b: f64,
    r: (f64, f64),
    speed: f64,
    w1: [f32; 3],
) -> [State; 2] {
    let ly = s.domain.ly;
    let gap = 0.3;
    let half = (r.0 + r.1 + gap) / 2.0;
    let p = [-u[1], u[0]];
    let c1 = [
        -half * u[0] - b / 2.0 * p[0],
        yc - half * u[1] - b / 2.0 * p[1],
    ];
    let c2 = [
        half * u[0] + b / 2.0 * p[0],
        yc + half * u[1] + b / 2.0 * p[1],
    ];
    let wrap = |y: f64| y.rem_euclid(ly);
    let v1 = [
        (u[0] * speed / 2.0) as f32,
        (u[1] * speed / 2.0) as f32,
        0.0,
    ];
    let v2 = [-v1[0], -v1[1], 0.0];
    let out = coast(
        s,
        &[
            ([c1[0], wrap(c1[1]), 10.0], r.0, v1, w1),
            ([c2[0], wrap(c2[1]), 10.0], r.1, v2, [0.0; 3]),
        ],
        1.0 + 2.0 * gap / speed,
    );
    [out[0], out[1]]
}

/// Largest difference of outgoing velocities (in units of the impact speed) and of spins times
/// the radius (same units), seam against mid-box.
fn mismatch(a: &[State; 2], b: &[State; 2], r: (f64, f64), speed: f64) -> (f64, f64) {
    let mut dv = 0.0f64;
    let mut dw = 0.0f64;
    for (k, rad) in [(0, r.0), (1, r.1)] {
        for c in 0..3 {
            dv = dv.max((a[k].v[c] - b[k].v[c]).abs() as f64 / speed);
            dw = dw.max((a[k].w[c] - b[k].w[c]).abs() as f64 * rad / speed);
        }
    }
    (dv, dw)
}

#[test]
fn collisions_across_the_seam_match_mid_box() {
    let s = periodic_scenario(10.0);
    let ly = s.domain.ly;
    let deg = |a: f64| [a.to_radians().sin(), a.to_radians().cos()];
    let mut worst = (0.0f64, 0.0f64);
    // (approach direction from +y in degrees, impact parameter / (r1 + r2), radii, speed, spin)
    let cases = [
        (0.0, 0.0, (0.5, 0.5), 1.0, [0.0; 3]),
        (0.0, 0.0, (0.4, 0.6), 2.0, [0.0; 3]),
        (0.0, 0.3, (0.5, 0.5), 1.0, [0.0; 3]),
        (0.0, 0.6, (0.45, 0.55), 1.0, [0.0; 3]),
        (0.0, 0.9, (0.5, 0.5), 0.5, [0.0; 3]),
        (30.0, 0.2, (0.5, 0.5), 1.0, [0.0; 3]),
        (60.0, 0.5, (0.6, 0.4), 1.5, [0.0; 3]),
        (45.0, 0.0, (0.5, 0.5), 1.0, [2.0, 0.0, 1.0]),
        (0.0, 0.0, (0.5, 0.5), 1.0, [3.0, 0.0, 0.0]),
    ];
    for (angle, b, r, speed, w1) in cases {
        let u = deg(angle);
        let bb = b * (r.0 + r.1);
        let seam = binary(&s, 0.0, u, bb, r, speed, w1);
        let mid = binary(&s, ly / 2.0, u, bb, r, speed, w1);
        let (dv, dw) = mismatch(&seam, &mid, r, speed);
        eprintln!(
            "angle {angle:>4}, b {b:.1}, r {r:?}, speed {speed}, w1 {w1:?}: |dv|/v {dv:.2e}, |dw| r/v {dw:.2e}; \
             mid v1 {:?} w1 {:?}; seam v1 {:?} w1 {:?}",
            mid[0].v, mid[0].w, seam[0].v, seam[0].w
        );
        worst = (worst.0.max(dv), worst.1.max(dw));
        // The collision happened: the first grain's velocity changed.
        let v0 = [(u[0] * speed / 2.0) as f32, (u[1] * speed / 2.0) as f32];
        assert!(
            (mid[0].v[0] - v0[0]).abs() + (mid[0].v[1] - v0[1]).abs() > 0.05 * speed as f32,
            "no collision"
        );
    }
    eprintln!("worst: velocities {:.2e}, spins {:.2e}", worst.0, worst.1);
    assert!(worst.0 < 0.01 && worst.1 < 0.01, "worst mismatch {worst:?}");
}
