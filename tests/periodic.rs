//! Periodic boundary in y (issue 4): wrapping, collisions across the seam against the same
//! collision mid-box, momentum of a free cluster, and a settled heap without a seam.

mod common;
use grainspread::analysis::frame::Frame;
use grainspread::dynamics::scene::Scene;
use grainspread::geometry::Sphere;
use grainspread::pipeline::simulation::{SettleReport, Simulation};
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

/// A simulation of `s` with grains at the given centres and radii, moving with the given
/// velocities and spins.
fn launched(s: &Scenario, grains: &[([f64; 3], f64, [f32; 3], [f32; 3])]) -> Simulation {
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
    sim
}

/// Grains at z = 10 with given centres (y wrapped by the caller), radii, velocities and spins;
/// steps `time` with no gravity.
fn coast(s: &Scenario, grains: &[([f64; 3], f64, [f32; 3], [f32; 3])], time: f64) -> Vec<State> {
    let mut sim = launched(s, grains);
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
    // Starts at y = 9.0, moves +1.5 per time unit: crosses y = 10 at t = 0.67 and y = 1.3 (the
    // ghost band's end) at t = 1.5. The control is the same grain in mid-box (y = 4.0 + 5.0 k).
    for (time, expect_y) in [(0.5, 9.75), (1.0, 0.5), (2.0, 2.0), (6.0, 8.0)] {
        let out = coast(&s, &[([0.0, 9.0, 10.0], 0.5, v, w)], time)[0];
        let ctl = coast(&s, &[([0.0, 4.0, 10.0], 0.5, v, w)], time)[0];
        assert!(
            (0.0..10.0).contains(&out.p[1]) && (out.p[1] - expect_y).abs() < 1e-3,
            "t = {time}: y = {} (expected {expect_y})",
            out.p[1]
        );
        assert!((out.p[0] - ctl.p[0]).abs() < 1e-5 && (out.p[2] - ctl.p[2]).abs() < 1e-5);
        for k in 0..3 {
            assert!(
                (out.v[k] - ctl.v[k]).abs() < 1e-6 && (out.v[k] - v[k]).abs() < 1e-5,
                "t = {time}: v = {:?}, mid-box {:?}",
                out.v,
                ctl.v
            );
            assert!(
                (out.w[k] - ctl.w[k]).abs() < 1e-6,
                "t = {time}: w = {:?}, mid-box {:?}",
                out.w,
                ctl.w
            );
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

/// Total linear momentum and angular momentum about the y axis (through the origin), with the
/// scales they are compared to (sum of |m v| and of |m (z v_x - x v_z)| + |I w_y|).
fn momenta(sim: &Simulation) -> ([f64; 3], f64, f64, f64) {
    let f = sim.frame();
    let (mut p, mut l, mut ps, mut ls) = ([0.0f64; 3], 0.0, 0.0, 0.0);
    for i in 0..f.len() {
        let m = f.masses[i] as f64;
        let r = f.radii[i] as f64;
        let [x, _, z] = f.positions[i].map(|c| c as f64);
        let [vx, vy, vz] = f.velocities[i].map(|c| c as f64);
        let wy = f.spins[i][1] as f64;
        p[0] += m * vx;
        p[1] += m * vy;
        p[2] += m * vz;
        ps += m * (vx * vx + vy * vy + vz * vz).sqrt();
        let inertia = 0.4 * m * r * r;
        l += m * (z * vx - x * vz) + inertia * wy;
        ls += m * ((z * vx).abs() + (x * vz).abs()) + inertia * wy.abs();
    }
    (p, l, ps, ls)
}

/// Two clusters colliding (centred on y = `shift`, wrapped): max relative drift of P and L_y,
/// and the kinetic energy before and after.
fn cluster_run(shift: f64, mu: f64) -> ((f64, f64), f64, f64) {
    use rand::{Rng, SeedableRng};
    let mut s = periodic_scenario(10.0);
    s.contacts.grain_grain.mu_p = mu;
    let mut rng = rand_pcg::Pcg64::seed_from_u64(7);
    // Two 3 x 3 x 2 clusters, one below the seam moving +y, one above it moving -y, random
    // sizes, jitter and spins: they meet across y = 0.
    let mut grains = Vec::new();
    for (yc, vy) in [(8.2 + shift, 0.8f32), (1.8 + shift, -0.8f32)] {
        let yc: f64 = yc;
        for i in 0..3 {
            for k in 0..3 {
                for j in 0..2 {
                    let c = [
                        i as f64 * 1.35 + rng.random_range(-0.05..0.05),
                        (yc + j as f64 * 1.35 + rng.random_range(-0.05..0.05)).rem_euclid(10.0),
                        10.0 + k as f64 * 1.35 + rng.random_range(-0.05..0.05),
                    ];
                    let r = rng.random_range(0.4..0.6);
                    let v = [rng.random_range(-0.2..0.2), vy, rng.random_range(-0.2..0.2)];
                    let w = [0, 1, 2].map(|_| rng.random_range(-1.0..1.0f32));
                    grains.push((c, r, v, w));
                }
            }
        }
    }
    let mut sim = launched(&s, &grains);
    let (p0, l0, ps, ls) = momenta(&sim);
    let ke0 = sim.frame().kinetic_energy_per_grain();
    let mut worst = (0.0f64, 0.0f64);
    for _ in 0..400 {
        sim.raw_step(Vector::ZERO, None);
        let (p, l, _, _) = momenta(&sim);
        let dp = (0..3).map(|k| (p[k] - p0[k]).abs()).fold(0.0, f64::max) / ps;
        worst = (worst.0.max(dp), worst.1.max((l - l0).abs() / ls));
    }
    let ke1 = sim.frame().kinetic_energy_per_grain();
    (worst, ke0, ke1)
}

/// The bar is 1e-5 relative on both. Linear momentum meets it. Angular momentum about y
/// does not even in mid-box, where rapier alone drifts ~1e-4 (measured below, both runs
/// printed; lever arms frozen at each step's contact update): there the seam may add little:
/// |dL_y| at most 1.5 x the same collision's drift in mid-box.
#[test]
fn free_cluster_across_the_seam_conserves_momentum() {
    for mu in [0.0, 0.5] {
        let (worst, ke0, ke1) = cluster_run(0.0, mu);
        let (ctl, _, _) = cluster_run(5.0, mu);
        eprintln!(
            "cluster (mu_p {mu}) across the seam: max |dP|/sum|mv| = {:.2e}, max |dL_y|/scale = {:.2e}; \
             KE {ke0:.3} -> {ke1:.3}; same collision mid-box: {:.2e}, {:.2e}",
            worst.0, worst.1, ctl.0, ctl.1
        );
        // The clusters did collide across the seam (energy was dissipated).
        assert!(ke1 < 0.97 * ke0, "no collision: KE {ke0} -> {ke1}");
        assert!(worst.0 < 1e-5, "linear momentum drift {}", worst.0);
        assert!(
            worst.1 < 1.5 * ctl.1.max(1e-5),
            "L_y drift {} against mid-box {}",
            worst.1,
            ctl.1
        );
    }
}

/// Volume fraction of the slab |y - yc| < half (periodic) inside the window |x| < xw,
/// z0 < z < z1, from plane cuts every 0.05 d (disk areas of spheres centred in the window).
fn slab_fraction(
    f: &grainspread::analysis::frame::Frame,
    ly: f64,
    yc: f64,
    half: f64,
    xw: f64,
    z: (f64, f64),
) -> f64 {
    let n = (2.0 * half / 0.05).round() as usize;
    let mut total = 0.0;
    for k in 0..n {
        let y = yc - half + (k as f64 + 0.5) * 0.05;
        let mut area = 0.0;
        for i in 0..f.len() {
            let [px, py, pz] = f.positions[i].map(|c| c as f64);
            if px.abs() >= xw || pz <= z.0 || pz >= z.1 {
                continue;
            }
            let dy = (py - y + ly / 2.0).rem_euclid(ly) - ly / 2.0;
            let r = f.radii[i] as f64;
            if dy.abs() < r {
                area += std::f64::consts::PI * (r * r - dy * dy);
            }
        }
        total += area / (2.0 * xw * (z.1 - z.0));
    }
    total / n as f64
}

/// Overlaps of touching pairs with both centres in the window: (pair midpoint y, overlap, crosses
/// the seam).
fn overlaps(
    f: &grainspread::analysis::frame::Frame,
    ly: f64,
    xw: f64,
    z: (f64, f64),
) -> Vec<(f64, f64, bool)> {
    let mut out = Vec::new();
    let inside = |p: [f64; 3]| p[0].abs() < xw && p[2] > z.0 && p[2] < z.1;
    for i in 0..f.len() {
        let pi = f.positions[i].map(|c| c as f64);
        if !inside(pi) {
            continue;
        }
        for j in i + 1..f.len() {
            let pj = f.positions[j].map(|c| c as f64);
            if (pi[0] - pj[0]).abs() > 1.3 || (pi[2] - pj[2]).abs() > 1.3 {
                continue;
            }
            let raw = pj[1] - pi[1];
            let dy = (raw + ly / 2.0).rem_euclid(ly) - ly / 2.0;
            let d = ((pi[0] - pj[0]).powi(2) + dy * dy + (pi[2] - pj[2]).powi(2)).sqrt();
            let delta = (f.radii[i] + f.radii[j]) as f64 - d;
            if delta > 0.0 {
                let ym = (pi[1] + dy / 2.0).rem_euclid(ly);
                out.push((ym, delta, (raw - dy).abs() > 1e-6));
            }
        }
    }
    out
}

/// The 1500-grain heap settled in a periodic box 80 d long (with seed `seed`, else the
/// scenario's) and what the seam tests measure on it: the simulation, its settling report, the frame, L_y, the
/// core's half width and height range, and the packing fractions of five slabs 2 d wide, the
/// first centred on the seam y = 0.
type Slabs = (
    Simulation,
    SettleReport,
    Frame,
    f64,
    f64,
    (f64, f64),
    Vec<f64>,
);

fn settled_slabs(seed: Option<u64>) -> Slabs {
    let mut s = common::scenario(&[("heap: Count(3000)", "heap: Count(1500)")]);
    s.domain.lx = 80.0;
    s.domain.y_boundary = YBoundary::Periodic;
    s.settle.max_time = 25.0;
    if let Some(seed) = seed {
        s.seed = seed;
    }
    let ly = s.domain.ly;
    let mut sim = Simulation::new(&s);
    let rep = sim.settle(|_, _| {}).expect("settles");
    let f = sim.frame();
    let xw = sim.derived.heap_top_width / 2.0;
    let zr = (
        sim.derived.plate_top + 0.6,
        sim.derived.plate_top + 0.6 + 0.6 * sim.derived.heap_height,
    );
    let phis: Vec<f64> = (0..5)
        .map(|k| slab_fraction(&f, ly, 2.0 * k as f64, 1.0, xw, zr))
        .collect();
    (sim, rep, f, ly, xw, zr, phis)
}

#[test]
fn settled_heap_has_no_seam() {
    let (sim, rep, f, ly, xw, zr, phis) = settled_slabs(None);
    let ov = overlaps(&f, ly, xw, zr);
    let slab_of = |y: f64| (((y + 1.0) / 2.0).floor() as usize) % 5;
    let mut mean_ov = [0.0f64; 5];
    let mut count = [0usize; 5];
    for &(y, d, _) in &ov {
        let k = slab_of(y);
        mean_ov[k] += d;
        count[k] += 1;
    }
    for k in 0..5 {
        mean_ov[k] /= count[k].max(1) as f64;
    }
    let stats = |v: &[f64]| {
        let m = v.iter().sum::<f64>() / v.len() as f64;
        let sd = (v.iter().map(|x| (x - m).powi(2)).sum::<f64>() / (v.len() - 1) as f64).sqrt();
        (m, sd)
    };
    let (phi_b, phi_sd) = stats(&phis[1..]);
    let (ov_b, ov_sd) = stats(&mean_ov[1..]);
    let bulk_max = ov
        .iter()
        .filter(|o| slab_of(o.0) != 0)
        .map(|o| o.1)
        .fold(0.0, f64::max);
    let seam_max = ov.iter().filter(|o| o.2).map(|o| o.1).fold(0.0, f64::max);
    let n_cross = ov.iter().filter(|o| o.2).count();
    eprintln!(
        "settled heap ({} grains, settle {:.1} t, KE {:.1e}, {} ghosts): slab packing fractions {:?}; \
         seam {:.4} against bulk {:.4} +- {:.4} (sd of 4 slabs); mean overlap per contact {:?} (seam {:.2e}, bulk {:.2e} +- {:.2e}); \\
         max overlap across the seam {:.2e} ({} pairs), bulk max {:.2e}",
        sim.n_grains(), rep.time, rep.ke_per_grain, sim.scene.periodic.as_ref().unwrap().n_ghosts(),
        phis.iter().map(|p| (p * 1e4).round() / 1e4).collect::<Vec<_>>(),
        phis[0], phi_b, phi_sd, mean_ov.map(|o| (o * 1e6).round() / 1e6), mean_ov[0], ov_b, ov_sd,
        seam_max, n_cross, bulk_max
    );
    assert!(n_cross > 20, "too few contacts across the seam: {n_cross}");
    assert!(
        (phis[0] - phi_b).abs() < 3.0 * phi_sd.max(1e-3),
        "packing fraction seam"
    );
    assert!(
        (mean_ov[0] - ov_b).abs() < 3.0 * ov_sd.max(1e-5),
        "mean overlap seam"
    );
    assert!(
        seam_max <= bulk_max,
        "overlap across the seam {seam_max} > bulk max {bulk_max}"
    );
}

/// Grain/plate collisions of a grain whose centre is inside the seam band (split into a primary
/// and a ghost) against the same collision mid-box: e_n, outgoing contact-point tangential
/// velocity and spin within 1 % (of the impact speed for v_t and r w), at every arrival phase.
#[test]
fn plate_collisions_in_the_seam_band_match_mid_box() {
    use grainspread::validation::contact_fidelity::{
        rapier_at_place, Case, PairKind, Place, Setting, LEADS, MID_BOX,
    };
    let base =
        grainspread::scenario::parse_str(grainspread::scenario::QUICK_RON, "quick.ron").unwrap();
    assert_eq!(base.domain.y_boundary, YBoundary::Periodic);
    let setting = Setting {
        dt: base.solver.dt,
        substeps: base.solver.substeps,
        mode: base.solver.hooks.then_some(base.solver.hook_mode),
    };
    let mut worst = (0.0f64, String::new());
    for (partner, ys) in [
        (PairKind::Flat, vec![0.05, 0.7, 1.3]),
        (PairKind::Bump { lambda: 1.0 }, vec![0.3, 1.4]),
        (PairKind::Bump { lambda: 0.5 }, vec![0.3]),
    ] {
        for y in ys {
            for (speed, ratio) in [(0.2, 0.0), (0.2, 0.5), (1.0, 0.5), (1.0, 1.5), (1.0, 3.0)] {
                let case = Case {
                    d_a: 1.0,
                    partner,
                    v_n: speed / (1.0f64 + ratio * ratio).sqrt(),
                    ratio,
                };
                for lead in LEADS {
                    let mid = rapier_at_place(&base, &case, &setting, lead, MID_BOX, |_| {});
                    let place = Place { ly: MID_BOX.ly, y };
                    let seam = rapier_at_place(&base, &case, &setting, lead, place, |_| {});
                    let r = case.d_a / 2.0;
                    let err = [
                        (seam.e_n - mid.e_n).abs(),
                        (seam.v_t - mid.v_t).abs() / speed,
                        (seam.spin_a - mid.spin_a).abs() * r / speed,
                    ];
                    let e = err.iter().cloned().fold(0.0, f64::max);
                    let what = format!(
                        "{} y {y} |v| {speed} ratio {ratio} lead {lead}: mid e_n {:.4} v_t {:.4} w {:.4}; seam e_n {:.4} v_t {:.4} w {:.4}",
                        case.pair_label(), mid.e_n, mid.v_t, mid.spin_a, seam.e_n, seam.v_t, seam.spin_a
                    );
                    if e > 0.01 {
                        eprintln!("MISS {what}");
                    }
                    if e > worst.0 {
                        worst = (e, what);
                    }
                }
            }
        }
    }
    eprintln!("worst {:.2e}: {}", worst.0, worst.1);
    assert!(worst.0 < 0.01, "worst {:.2e}: {}", worst.0, worst.1);
}

/// The watchdog measures overlaps across the seam (through images at y + L_y): two grains 0.3 d
/// apart across y = 0 are a deep overlap of 0.7 d, as the same pair mid-box.
#[test]
fn watchdog_sees_overlaps_across_the_seam() {
    use grainspread::pipeline::simulation::SimError;
    let s = periodic_scenario(10.0);
    for (y0, y1) in [(0.1, 9.8), (5.1, 4.8)] {
        let g = [y0, y1].map(|y| Sphere {
            centre: [0.0, y, 3.0],
            radius: 0.5,
        });
        let mut sim = Simulation::from_scene(&s, Scene::with_grains(&s, &g));
        match sim.check(0, 0.0).expect_err("deep overlap") {
            SimError::DeepOverlap {
                grain,
                other,
                overlap,
                ..
            } => {
                let mut pair = [grain, other.expect("grain/grain")];
                pair.sort();
                assert_eq!(pair, [0, 1]);
                assert!((overlap - 0.7).abs() < 1e-5, "y {y0}, {y1}: {overlap}");
            }
            other => panic!("{other:?}"),
        }
    }
}

/// The seam slab's packing fraction against the bulk over independent heaps (seeds 1 to 6),
/// since one heap's 4 bulk slabs cannot resolve a small seam effect. Not in CI (~3 min):
/// `cargo test --release --test periodic -- --ignored --nocapture seam_density`. Asserts that
/// the mean difference seam - bulk is within 3 standard errors of zero.
#[test]
#[ignore]
fn seam_density_over_seeds() {
    let mut diffs = Vec::new();
    for seed in 1..=6u64 {
        let phis = settled_slabs(Some(seed)).6;
        let bulk = phis[1..].iter().sum::<f64>() / 4.0;
        let rank = 1 + phis[1..].iter().filter(|&&p| p > phis[0]).count();
        eprintln!(
            "seed {seed}: slabs {:?}, seam - bulk {:+.4}, seam rank {rank} of 5",
            phis.iter()
                .map(|p| (p * 1e4).round() / 1e4)
                .collect::<Vec<_>>(),
            phis[0] - bulk
        );
        diffs.push(phis[0] - bulk);
    }
    let n = diffs.len() as f64;
    let mean = diffs.iter().sum::<f64>() / n;
    let sd = (diffs.iter().map(|d| (d - mean).powi(2)).sum::<f64>() / (n - 1.0)).sqrt();
    let se = sd / n.sqrt();
    eprintln!("seam - bulk over {n} heaps: {mean:+.4} +- {se:.4} (standard error; sd {sd:.4})");
    assert!(
        mean.abs() < 3.0 * se.max(1e-3),
        "seam excess {mean} +- {se}"
    );
}
