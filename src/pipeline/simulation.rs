//! One simulation: the rapier scene, the drive and the hooks, stepped in time.

use super::frame::Frame;
use crate::dynamics::contact_hooks::ContactHooks;
use crate::dynamics::drive::Drive;
use crate::dynamics::scene::Scene;
use crate::scenario::{ContactLaw, Derived, DriveMethod, Scenario};
use rapier3d::prelude::*;
use std::fmt;

/// A run that cannot go on: the physics left the allowed region.
#[derive(Debug, Clone, PartialEq)]
pub enum SimError {
    /// A grain's centre went below the plate.
    Leaked {
        grain: usize,
        t: f64,
        position: [f32; 3],
    },
    /// A grain reached the end of the box in x.
    Escaped {
        grain: usize,
        t: f64,
        position: [f32; 3],
        half_lx: f64,
    },
    /// A grain's state stopped being a number.
    NotFinite { grain: usize, t: f64 },
}

impl fmt::Display for SimError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            SimError::Leaked { grain, t, position: p } => write!(
                f,
                "grain {grain} leaked below the plate at t = {t:.3}: centre ({:.3}, {:.3}, {:.3}); \
                 try a smaller solver.dt or more solver.substeps",
                p[0], p[1], p[2]
            ),
            SimError::Escaped { grain, t, position: p, half_lx } => write!(
                f,
                "grain {grain} reached the box end |x| = {half_lx} at t = {t:.3}: centre ({:.3}, {:.3}, {:.3}); \
                 make box.lx larger or the run shorter",
                p[0], p[1], p[2]
            ),
            SimError::NotFinite { grain, t } => {
                write!(f, "grain {grain} has a non-finite state at t = {t:.3}: the integration blew up")
            }
        }
    }
}

impl std::error::Error for SimError {}

/// A scenario's rapier scene, stepped through settling and the driven run.
pub struct Simulation {
    pub scenario: Scenario,
    pub derived: Derived,
    pub scene: Scene,
    pub hooks: ContactHooks,
    pub drive: Drive,
    /// Time since the drive started, t, in sqrt(d/g) (negative while settling is not tracked).
    pub t: f64,
    /// Driven steps taken.
    pub steps: u64,
    /// Whether the drive is on (false while settling).
    pub driven: bool,
}

/// How the settling went.
#[derive(Debug, Clone, serde::Serialize)]
pub struct SettleReport {
    /// Simulated settling time, in sqrt(d/g).
    pub time: f64,
    pub steps: u64,
    /// Kinetic energy per grain at the end, in m g d.
    pub ke_per_grain: f64,
    /// Whether the threshold was reached (else max_time ended it).
    pub converged: bool,
}

impl Simulation {
    pub fn new(scenario: &Scenario) -> Simulation {
        Simulation::from_scene(scenario, Scene::build(scenario))
    }

    pub fn from_scene(scenario: &Scenario, scene: Scene) -> Simulation {
        Simulation {
            scenario: scenario.clone(),
            derived: Derived::of(scenario),
            hooks: ContactHooks::new(&scenario.contacts),
            drive: Drive::of(scenario),
            scene,
            t: 0.0,
            steps: 0,
            driven: false,
        }
    }

    pub fn n_grains(&self) -> usize {
        self.scene.grains.len()
    }

    /// Lets the heap settle under gravity with the plate at rest, until the kinetic energy per
    /// grain is below `settle.ke_threshold` (checked every 0.5 time units, after at least 2) or
    /// `settle.max_time` has passed. `tick` is called with the elapsed settling time.
    pub fn settle(&mut self, tick: impl FnMut(f64, f64)) -> Result<SettleReport, SimError> {
        let e = self.scenario.settle.restitution;
        let settling = ContactHooks {
            grain_grain: ContactLaw {
                e_n: e,
                ..self.hooks.grain_grain
            },
            grain_plate: ContactLaw {
                e_n: e,
                ..self.hooks.grain_plate
            },
            grain_wall: ContactLaw {
                e_n: e,
                ..self.hooks.grain_wall
            },
        };
        let run_hooks = std::mem::replace(&mut self.hooks, settling);
        let report = self.settle_inner(tick);
        self.hooks = run_hooks;
        report
    }

    fn settle_inner(&mut self, mut tick: impl FnMut(f64, f64)) -> Result<SettleReport, SimError> {
        let dt = self.scenario.solver.dt;
        let check_every = ((0.5 / dt).round() as u64).max(1);
        let (threshold, max_time) = (
            self.scenario.settle.ke_threshold,
            self.scenario.settle.max_time,
        );
        let mut steps = 0u64;
        let mut ke = self.frame().kinetic_energy_per_grain();
        loop {
            let time = steps as f64 * dt;
            if time >= max_time {
                return Ok(SettleReport {
                    time,
                    steps,
                    ke_per_grain: ke,
                    converged: false,
                });
            }
            self.raw_step(Vector::new(0.0, 0.0, -1.0), None);
            steps += 1;
            if steps % check_every == 0 {
                self.check(steps as f64 * dt)?;
                ke = self.frame().kinetic_energy_per_grain();
                tick(steps as f64 * dt, ke);
                if steps as f64 * dt >= 2.0 && ke < threshold {
                    return Ok(SettleReport {
                        time: steps as f64 * dt,
                        steps,
                        ke_per_grain: ke,
                        converged: true,
                    });
                }
            }
        }
    }

    /// Starts the drive at t = 0: grains at rest in the lab get the plate frame's velocity -a w
    /// when the drive is a body force.
    pub fn start_drive(&mut self) {
        self.driven = true;
        self.t = 0.0;
        if self.drive.method == DriveMethod::BodyForce {
            let v0 = self.drive.velocity(0.0) as Real;
            for g in &self.scene.grains {
                let rb = &mut self.scene.world.bodies[g.body];
                let v = rb.linvel();
                rb.set_linvel(Vector::new(v.x - v0, v.y, v.z), true);
            }
        }
    }

    /// One driven step of dt.
    pub fn step(&mut self) -> Result<(), SimError> {
        let dt = self.scenario.solver.dt;
        let (gravity, plate_to) = match self.drive.method {
            // Mid-step value of the inertial force of the plate frame.
            DriveMethod::BodyForce => (
                Vector::new(self.drive.frame_force(self.t + dt / 2.0) as Real, 0.0, -1.0),
                None,
            ),
            DriveMethod::KinematicPlate => (
                Vector::new(0.0, 0.0, -1.0),
                Some(self.drive.position(self.t + dt)),
            ),
        };
        self.raw_step(gravity, plate_to);
        self.steps += 1;
        self.t = self.steps as f64 * dt;
        self.check(self.t)
    }

    /// One step of dt with the given body force per unit mass (gravity), and the kinematic plate
    /// (if any) moved to `plate_x`. Does not advance the drive time: for settling and tests.
    pub fn raw_step(&mut self, gravity: Vector, plate_x: Option<f64>) {
        if let (Some(x), Some(h)) = (plate_x, self.scene.plate_body) {
            self.scene.world.bodies[h]
                .set_next_kinematic_translation(Vector::new(x as Real, 0.0, 0.0));
        }
        let w = &mut self.scene.world;
        if let Some(p) = &mut self.scene.periodic {
            p.prepare(w, &self.scene.grains);
        }
        w.gravity = gravity;
        if self.scenario.solver.hooks {
            w.step_with_events(&self.hooks, &());
        } else {
            w.step();
        }
        if let Some(p) = &mut self.scene.periodic {
            p.merge(w, &self.scene.grains);
        }
    }

    /// Refuses grains below the plate, at the box ends, or not finite.
    pub fn check(&self, t: f64) -> Result<(), SimError> {
        let half_lx = self.scenario.domain.lx / 2.0;
        let (off, _) = self.lab_offset();
        for (i, g) in self.scene.grains.iter().enumerate() {
            let p = self.scene.world.bodies[g.body].translation();
            let pos = [p.x, p.y, p.z];
            if !(p.is_finite() && self.scene.world.bodies[g.body].linvel().is_finite()) {
                return Err(SimError::NotFinite { grain: i, t });
            }
            if (p.z as f64) < self.scene.leak_height {
                return Err(SimError::Leaked {
                    grain: i,
                    t,
                    position: pos,
                });
            }
            if (p.x as f64 + off).abs() >= half_lx {
                return Err(SimError::Escaped {
                    grain: i,
                    t,
                    position: pos,
                    half_lx,
                });
            }
        }
        Ok(())
    }

    /// Offsets (x, v_x) from simulated to lab values now.
    fn lab_offset(&self) -> (f64, f64) {
        if self.driven {
            self.drive.to_lab(self.t)
        } else {
            (0.0, 0.0)
        }
    }

    /// Plate position in the lab now, in d.
    pub fn plate_x(&self) -> f64 {
        if self.driven {
            self.drive.position(self.t)
        } else {
            0.0
        }
    }

    /// Total momentum of the grains in the lab frame (m sqrt(g d)) and their total mass (m).
    pub fn lab_momentum(&self) -> ([f64; 3], f64) {
        let (_, dv) = self.lab_offset();
        let (mut p, mut m) = ([0.0f64; 3], 0.0f64);
        for g in &self.scene.grains {
            let v = self.scene.world.bodies[g.body].linvel();
            let gm = g.mass as f64;
            p[0] += gm * (v.x as f64 + dv);
            p[1] += gm * v.y as f64;
            p[2] += gm * v.z as f64;
            m += gm;
        }
        (p, m)
    }

    /// All grains now, lab frame.
    pub fn frame(&self) -> Frame {
        let (dx, dv) = self.lab_offset();
        let n = self.n_grains();
        let mut f = Frame {
            t: self.t,
            plate_x: self.plate_x(),
            positions: Vec::with_capacity(n),
            radii: Vec::with_capacity(n),
            velocities: Vec::with_capacity(n),
            spins: Vec::with_capacity(n),
            masses: Vec::with_capacity(n),
        };
        let periodic = self.scene.periodic.as_ref();
        for g in &self.scene.grains {
            let rb = &self.scene.world.bodies[g.body];
            let (p, v, w) = (rb.translation(), rb.linvel(), rb.angvel());
            // Periodic y: positions wrapped into [0, ly).
            let y = periodic.map_or(p.y, |per| per.wrap(p.y));
            f.positions.push([(p.x as f64 + dx) as f32, y, p.z]);
            f.velocities.push([(v.x as f64 + dv) as f32, v.y, v.z]);
            f.spins.push([w.x, w.y, w.z]);
            f.radii.push(g.radius);
            // The logged mass formula (not rapier's f32 mass), so a log analyses identically.
            f.masses.push(crate::geometry::grain_mass(
                self.scenario.grains.density,
                g.radius,
            ));
        }
        f
    }
}
