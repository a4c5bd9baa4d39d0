//! Single-collision cases replayed in rapier (with the scenario's hooks) and in the soft-sphere
//! reference ([`crate::contact_reference`]), outcome against outcome. Shared by the
//! contact-fidelity tests and `grainspread bench contacts`.
//!
//! Every case: grain a (diameter `d_a`) meets its partner with relative normal approach speed
//! v_n (along -z, the contact normal n0 = +z from partner to a) and relative tangential speed
//! ratio * v_n (along +x), no spin, no gravity. Outcomes are measured in that impact frame:
//! e_n = (outgoing relative normal velocity) / v_n and the outgoing relative contact-point
//! tangential velocity along x (-e_t ratio v_n when the contact sticks).

use crate::contact_reference::{self, Ball, Partner, SoftLaw};
use crate::dynamics::scene::Scene;
use crate::geometry::{plate, Sphere};
use crate::pipeline::simulation::Simulation;
use crate::scenario::{ContactLaw, HookMode, Plate, Scenario};
use ::nalgebra::Vector3;
use rapier3d::prelude::*;

/// The study's normal stiffness k_n (grain/grain and grain/base), in m g / d.
pub const STUDY_K_N: f64 = 2e5;

/// Who grain a collides with.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum PairKind {
    /// A free grain of diameter `d_b`.
    Grain { d_b: f64 },
    /// The smooth plate.
    Flat,
    /// The bump nearest the box centre of a bumpy plate of this lambda.
    Bump { lambda: f64 },
}

/// One collision.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Case {
    /// Diameter of grain a, in d.
    pub d_a: f64,
    pub partner: PairKind,
    /// Normal approach speed, in sqrt(g d).
    pub v_n: f64,
    /// Tangential / normal relative speed at impact.
    pub ratio: f64,
}

impl Case {
    /// A short label: "g1.0/g1.0", "g1.0/flat", "g1.0/bump0.25".
    pub fn pair_label(&self) -> String {
        match self.partner {
            PairKind::Grain { d_b } => format!("g{:.1}/g{:.1}", self.d_a, d_b),
            PairKind::Flat => format!("g{:.1}/flat", self.d_a),
            PairKind::Bump { lambda } => format!("g{:.1}/bump{lambda}", self.d_a),
        }
    }
}

/// The outcome of one collision, impact frame.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Outcome {
    /// Normal restitution achieved, v_n(out) / v_n(in).
    pub e_n: f64,
    /// Outgoing relative contact-point tangential velocity along x, in sqrt(g d).
    pub v_t: f64,
    /// Outgoing spin of grain a about y, in sqrt(g/d).
    pub spin_a: f64,
}

/// The solver settings a case runs under.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Setting {
    pub dt: f64,
    pub substeps: u32,
    /// None: hooks off (rapier's defaults).
    pub mode: Option<HookMode>,
}

impl Setting {
    /// A scenario with these settings applied.
    pub fn apply(&self, s: &mut Scenario) {
        s.solver.dt = self.dt;
        s.solver.substeps = self.substeps;
        s.solver.hooks = self.mode.is_some();
        if let Some(m) = self.mode {
            s.solver.hook_mode = m;
        }
    }

    pub fn mode_label(&self) -> &'static str {
        match self.mode {
            None => "none",
            Some(HookMode::Restitution) => "restitution",
            Some(HookMode::Full) => "full",
        }
    }
}

/// The pair kinds of the issue: equal and polydisperse (0.8 d / 1.2 d) grain pairs, a grain on
/// the flat plate and on a bump of each lambda.
pub fn pair_kinds() -> Vec<(f64, PairKind)> {
    vec![
        (1.0, PairKind::Grain { d_b: 1.0 }),
        (0.8, PairKind::Grain { d_b: 1.2 }),
        (1.0, PairKind::Flat),
        (1.2, PairKind::Flat),
        (1.0, PairKind::Bump { lambda: 0.25 }),
        (1.0, PairKind::Bump { lambda: 0.5 }),
        (1.0, PairKind::Bump { lambda: 1.0 }),
    ]
}

/// Every pair kind at every impact speed |v| (relative speed, in sqrt(g d)) and
/// tangential/normal ratio given: v_n = |v| / sqrt(1 + ratio^2).
pub fn cases(speeds: &[f64], ratios: &[f64]) -> Vec<Case> {
    let mut out = Vec::new();
    for (d_a, partner) in pair_kinds() {
        for &speed in speeds {
            for &ratio in ratios {
                out.push(Case {
                    d_a,
                    partner,
                    v_n: speed / (1.0 + ratio * ratio).sqrt(),
                    ratio,
                });
            }
        }
    }
    out
}

/// Where a case runs: the box's y extent and the y of the collision (the bump nearest it).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Place {
    /// `box.ly`, in d.
    pub ly: f64,
    /// y of the collision, in d.
    pub y: f64,
}

/// The default place: ly = 8 d, collision at y = 4 d, outside the periodic seam band
/// (|y| < d_max + 0.3 d is split in two bodies, see dynamics::periodic): one collision mid-box.
pub const MID_BOX: Place = Place { ly: 8.0, y: 4.0 };

/// The scenario the cases run in: `base` with a small box (20 d x 8 d) and the case's plate.
fn case_scenario(base: &Scenario, case: &Case, setting: &Setting) -> Scenario {
    case_scenario_at(base, case, setting, MID_BOX)
}

fn case_scenario_at(base: &Scenario, case: &Case, setting: &Setting, place: Place) -> Scenario {
    let mut s = base.clone();
    s.domain.lx = 20.0;
    s.domain.ly = place.ly;
    s.plate = match case.partner {
        PairKind::Bump { lambda } => Plate::Bumpy { lambda },
        _ => Plate::Smooth,
    };
    setting.apply(&mut s);
    s
}

fn law(s: &Scenario, case: &Case) -> ContactLaw {
    match case.partner {
        PairKind::Grain { .. } => s.contacts.grain_grain,
        _ => s.contacts.grain_plate,
    }
}

/// Where the partner touches a: (partner centre, partner radius) with a's centre at `a`, normal
/// +z. For the flat plate the radius is 0 and the "centre" is the contact point.
fn geometry(s: &Scenario, case: &Case, y: f64) -> ([f64; 3], [f64; 3], f64) {
    let r_a = case.d_a / 2.0;
    match case.partner {
        PairKind::Grain { d_b } => {
            let r_b = d_b / 2.0;
            ([0.0, y, 10.0], [0.0, y, 10.0 - r_a - r_b], r_b)
        }
        PairKind::Flat => ([0.0, y, r_a], [0.0, y, 0.0], 0.0),
        PairKind::Bump { .. } => {
            let b = plate::bumps(s)
                .into_iter()
                .min_by(|p, q| {
                    let dp = p.centre[0].powi(2) + (p.centre[1] - y).powi(2);
                    let dq = q.centre[0].powi(2) + (q.centre[1] - y).powi(2);
                    dp.total_cmp(&dq)
                })
                .expect("a bumpy plate has bumps");
            let [x, yb, z] = b.centre;
            ([x, yb, z + b.radius + r_a], b.centre, b.radius)
        }
    }
}

/// Initial velocities of a and (for a grain partner) b: relative velocity (ratio v_n, 0, -v_n),
/// split by masses so the centre of mass is at rest.
fn velocities(case: &Case) -> ([f64; 3], [f64; 3]) {
    let rel = [case.ratio * case.v_n, 0.0, -case.v_n];
    match case.partner {
        PairKind::Grain { d_b } => {
            let (ma, mb) = (case.d_a.powi(3), d_b.powi(3));
            let fa = mb / (ma + mb);
            let fb = -ma / (ma + mb);
            (rel.map(|v| v * fa), rel.map(|v| v * fb))
        }
        _ => (rel, [0.0; 3]),
    }
}

/// The soft-sphere reference outcome of a case under the scenario's e_n, e_t, mu_p and the
/// study's k_n.
pub fn reference(base: &Scenario, case: &Case) -> Outcome {
    let s = case_scenario(
        base,
        case,
        &Setting {
            dt: base.solver.dt,
            substeps: base.solver.substeps,
            mode: None,
        },
    );
    let l = law(&s, case);
    let soft = SoftLaw {
        k_n: STUDY_K_N,
        e_n: l.e_n,
        e_t: l.e_t,
        mu_p: l.mu_p,
    };
    let rho = s.grains.density;
    let ball = |r: f64, c: [f64; 3], v: [f64; 3]| Ball {
        radius: r,
        mass: rho * 4.0 / 3.0 * std::f64::consts::PI * r.powi(3),
        pos: Vector3::from(c),
        vel: Vector3::from(v),
        spin: Vector3::zeros(),
    };
    let (ca, cb, r_b) = geometry(&s, case, MID_BOX.y);
    let (va, vb) = velocities(case);
    let r_a = case.d_a / 2.0;
    let a = ball(r_a, ca, va);
    let b = match case.partner {
        PairKind::Grain { .. } => Partner::Grain(ball(r_b, cb, vb)),
        PairKind::Flat => Partner::Flat,
        PairKind::Bump { .. } => Partner::Bump {
            radius: r_b,
            pos: Vector3::from(cb),
        },
    };
    // The flat plate of the reference is z = 0: shift the case there.
    let (a, b) = match b {
        Partner::Flat => (
            Ball {
                pos: Vector3::new(0.0, 0.0, r_a),
                ..a
            },
            b,
        ),
        _ => (a, b),
    };
    let out = contact_reference::collide(a, b, &soft, 4000);
    let (vb, wb) = match out.b {
        Partner::Grain(g) => (g.vel, g.spin),
        _ => (Vector3::zeros(), Vector3::zeros()),
    };
    let z = Vector3::z();
    let v = (out.a.vel + out.a.spin.cross(&(-r_a * z))) - (vb + wb.cross(&(r_b * z)));
    Outcome {
        e_n: v.z / case.v_n,
        v_t: v.x,
        spin_a: out.a.spin.y,
    }
}

/// Arrival phases replayed by [`rapier_worst`]: the pair starts this many steps before contact
/// (a rigid solver's outcome depends on where in a step the contact is reached).
pub const LEADS: [f64; 4] = [1.05, 1.3, 1.55, 1.8];

/// The same case in rapier under `setting`, with `base`'s contact laws, starting 1.5 steps
/// before contact.
pub fn rapier(base: &Scenario, case: &Case, setting: &Setting) -> Outcome {
    rapier_at(base, case, setting, 1.5, |_| {})
}

/// The case at every arrival phase of [`LEADS`]: the outcome whose tangential velocity is
/// farthest from `reference`'s (ties: the first).
pub fn rapier_worst(
    base: &Scenario,
    case: &Case,
    setting: &Setting,
    reference: &Outcome,
) -> Outcome {
    LEADS
        .iter()
        .map(|&l| rapier_at(base, case, setting, l, |_| {}))
        .fold(None::<Outcome>, |worst, o| match worst {
            Some(w) if (w.v_t - reference.v_t).abs() >= (o.v_t - reference.v_t).abs() => Some(w),
            _ => Some(o),
        })
        .expect("LEADS is not empty")
}

/// The case in rapier, starting `lead_steps` steps before contact on the straight line into
/// it; `tweak` may change the simulation (e.g. its hooks) before the first step.
pub fn rapier_at(
    base: &Scenario,
    case: &Case,
    setting: &Setting,
    lead_steps: f64,
    tweak: impl FnOnce(&mut Simulation),
) -> Outcome {
    rapier_at_place(base, case, setting, lead_steps, MID_BOX, tweak)
}

/// [`rapier_at`] at another place in the box (e.g. inside the periodic seam band). Positions
/// are wrapped into [0, ly) (a collision at y < 0 runs at y + ly).
pub fn rapier_at_place(
    base: &Scenario,
    case: &Case,
    setting: &Setting,
    lead_steps: f64,
    place: Place,
    tweak: impl FnOnce(&mut Simulation),
) -> Outcome {
    let s = case_scenario_at(base, case, setting, place);
    let (ca, cb, r_b) = geometry(&s, case, place.y);
    let (va, vb) = velocities(case);
    let r_a = case.d_a / 2.0;
    let lead = lead_steps * s.solver.dt;
    let back = |c: [f64; 3], v: [f64; 3]| {
        let mut p = [0, 1, 2].map(|i| c[i] - v[i] * lead);
        p[1] = p[1].rem_euclid(place.ly);
        p
    };
    let mut grains = vec![Sphere {
        centre: back(ca, va),
        radius: r_a,
    }];
    if let PairKind::Grain { .. } = case.partner {
        grains.push(Sphere {
            centre: back(cb, vb),
            radius: r_b,
        });
    }
    let mut sim = Simulation::from_scene(&s, Scene::with_grains(&s, &grains));
    tweak(&mut sim);
    let vec = |v: [f64; 3]| Vector::new(v[0] as Real, v[1] as Real, v[2] as Real);
    let bodies: Vec<_> = sim.scene.grains.iter().map(|g| g.body).collect();
    sim.scene.world.bodies[bodies[0]].set_linvel(vec(va), true);
    if bodies.len() > 1 {
        sim.scene.world.bodies[bodies[1]].set_linvel(vec(vb), true);
    }
    // Contact within 2 steps; then a few steps apart (the pair separates at >= e_n v_n).
    for _ in 0..6 {
        sim.raw_step(Vector::ZERO, None);
    }
    let state = |h: RigidBodyHandle| {
        let b = &sim.scene.world.bodies[h];
        let (v, w) = (b.linvel(), b.angvel());
        (
            Vector3::new(v.x as f64, v.y as f64, v.z as f64),
            Vector3::new(w.x as f64, w.y as f64, w.z as f64),
        )
    };
    let (va, wa) = state(bodies[0]);
    let (vb, wb) = if bodies.len() > 1 {
        state(bodies[1])
    } else {
        (Vector3::zeros(), Vector3::zeros())
    };
    let z = Vector3::z();
    let v = (va + wa.cross(&(-r_a * z))) - (vb + wb.cross(&(r_b * z)));
    Outcome {
        e_n: v.z / case.v_n,
        v_t: v.x,
        spin_a: wa.y,
    }
}

/// The tangential bar of the issue: max(0.05 sqrt(g d), 10 % of the reference).
pub fn v_t_tolerance(reference: f64) -> f64 {
    (0.05f64).max(0.1 * reference.abs())
}
