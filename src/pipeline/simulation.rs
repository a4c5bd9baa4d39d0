//! One simulation: the rapier scene, the drive and the hooks, stepped in time.

use super::step_times::{since, StepTimes};
use super::watchdog::{GrainState, Watchdog};
use crate::analysis::frame::Frame;
use crate::dynamics::contact_hooks::ContactHooks;
use crate::dynamics::drive::Drive;
use crate::dynamics::rolling_resistance::RollingResistance;
use crate::dynamics::scene::Scene;
pub use crate::output::summary::SettleReport;
use crate::scenario::{ContactLaw, Derived, DriveMethod, HookPairs, Scenario};
use rapier3d::prelude::*;

pub use super::watchdog::SimError;

/// A scenario's rapier scene, stepped through settling and the driven run.
pub struct Simulation {
    pub scenario: Scenario,
    pub derived: Derived,
    pub scene: Scene,
    pub hooks: ContactHooks,
    /// Rolling resistance (`contacts.rolling`), None when off.
    pub rolling: Option<RollingResistance>,
    pub drive: Drive,
    /// Time since the drive started, t, in sqrt(d/g) (negative while settling is not tracked).
    pub t: f64,
    /// Driven steps taken.
    pub steps: u64,
    /// Whether the drive is on (false while settling).
    pub driven: bool,
    /// Checks every step; holds the deepest overlaps of the current phase.
    pub watchdog: Watchdog,
    /// Where the steps' wall time went (accumulated; `bench-scale` reads and resets it).
    pub times: StepTimes,
    states: Vec<GrainState>,
}

/// A simulation's state as a checkpoint holds it (see `pipeline::checkpoint`): the scene (rapier's
/// whole world, contacts and their impulses included; the grains; the periodic ghosts), the drive
/// time and step count, and the watchdog. Hooks, drive and rolling resistance are rebuilt from
/// the scenario. Written by reference ([`SimStateRef`]), read back owned; the fields in the same
/// order.
#[derive(serde::Serialize)]
pub struct SimStateRef<'a> {
    scene: &'a Scene,
    t: f64,
    steps: u64,
    driven: bool,
    watchdog: super::watchdog::WatchdogState,
}

/// See [`SimStateRef`].
#[derive(serde::Deserialize)]
pub struct SimState {
    scene: Scene,
    t: f64,
    steps: u64,
    driven: bool,
    watchdog: super::watchdog::WatchdogState,
}

impl Simulation {
    pub fn new(scenario: &Scenario) -> Simulation {
        Simulation::from_scene(scenario, Scene::build(scenario))
    }

    pub fn from_scene(scenario: &Scenario, scene: Scene) -> Simulation {
        Simulation {
            watchdog: Watchdog::new(scenario, &scene),
            times: StepTimes::default(),
            states: Vec::new(),
            scenario: scenario.clone(),
            derived: Derived::of(scenario),
            hooks: ContactHooks {
                full_grain_grain: scenario.solver.hook_pairs == HookPairs::All,
                impact_speed: scenario.solver.impact_speed,
                plate_impact_speed: scenario.solver.plate_impact_speed,
                restitution_at_impact: scenario.solver.restitution_at_impact,
                ..ContactHooks::new(&scenario.contacts)
                    .with_mode(scenario.solver.hook_mode)
                    .with_dt(scenario.solver.dt)
            },
            rolling: RollingResistance::of(&scenario.contacts.rolling),
            drive: Drive::of(scenario),
            scene,
            t: 0.0,
            steps: 0,
            driven: false,
        }
    }

    /// The state to checkpoint (see [`SimStateRef`]).
    pub fn state(&self) -> SimStateRef<'_> {
        SimStateRef {
            scene: &self.scene,
            t: self.t,
            steps: self.steps,
            driven: self.driven,
            watchdog: self.watchdog.state(),
        }
    }

    /// The simulation of `scenario` going on from a checkpoint's state.
    pub fn from_state(scenario: &Scenario, state: SimState) -> Simulation {
        let mut sim = Simulation::from_scene(scenario, state.scene);
        sim.t = state.t;
        sim.steps = state.steps;
        sim.driven = state.driven;
        sim.watchdog.restore(&state.watchdog);
        sim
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
            ..self.hooks.clone()
        };
        let dt = crate::scenario::settling::dt(&self.scenario);
        let settling = settling.with_dt(dt);
        // Unhooked grain/grain pairs take e_n from the colliders: the settling value meanwhile.
        self.set_grain_restitution(e);
        let run_hooks = std::mem::replace(&mut self.hooks, settling);
        let run_dt = self.scene.world.integration_parameters.dt;
        self.scene.world.integration_parameters.dt = dt as Real;
        let report = self.settle_inner(tick);
        self.scene.world.integration_parameters.dt = run_dt;
        self.hooks = run_hooks;
        self.set_grain_restitution(self.hooks.grain_grain.e_n);
        report
    }

    /// With `hook_pairs: Plate`, sets every grain collider's restitution (the e_n of unhooked
    /// grain/grain pairs); nothing otherwise.
    fn set_grain_restitution(&mut self, e_n: f64) {
        if self.scenario.solver.hook_pairs != HookPairs::Plate {
            return;
        }
        let w = &mut self.scene.world;
        let handles: Vec<_> = w.colliders.iter().map(|(h, _)| h).collect();
        for h in handles {
            let c = &mut w.colliders[h];
            let kind = crate::dynamics::ColliderKind::from_user_data(c.user_data);
            if kind == crate::dynamics::ColliderKind::Grain && c.restitution() != e_n as Real {
                c.set_restitution(e_n as Real);
            }
        }
    }

    fn settle_inner(&mut self, mut tick: impl FnMut(f64, f64)) -> Result<SettleReport, SimError> {
        let dt = crate::scenario::settling::dt(&self.scenario);
        let check_every = ((0.5 / dt).round() as u64).max(1);
        let (threshold, max_time) = (
            self.scenario.settle.ke_threshold,
            self.scenario.settle.max_time,
        );
        let mut steps = 0u64;
        let mut ke = self.frame().kinetic_energy_per_grain();
        self.watchdog.reset(&self.scenario, false);
        self.watchdog.set_reference(ke);
        loop {
            let time = steps as f64 * dt;
            if time >= max_time {
                return Ok(SettleReport {
                    time,
                    steps,
                    ke_per_grain: ke,
                    converged: false,
                    max_overlap: self.watchdog.state.peaks,
                });
            }
            self.raw_step(Vector::new(0.0, 0.0, -1.0), None);
            steps += 1;
            self.check(steps, steps as f64 * dt)?;
            if steps % check_every == 0 {
                ke = self.frame().kinetic_energy_per_grain();
                tick(steps as f64 * dt, ke);
                if steps as f64 * dt >= 2.0 && ke < threshold {
                    return Ok(SettleReport {
                        time: steps as f64 * dt,
                        steps,
                        ke_per_grain: ke,
                        converged: true,
                        max_overlap: self.watchdog.state.peaks,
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
        self.watchdog.reset(&self.scenario, true);
        if self.drive.method == DriveMethod::BodyForce {
            let v0 = self.drive.velocity(0.0) as Real;
            for g in &self.scene.grains {
                let rb = &mut self.scene.world.bodies[g.body];
                let v = rb.linvel();
                rb.set_linvel(Vector::new(v.x - v0, v.y, v.z), true);
            }
        }
        let ke = self.frame().kinetic_energy_per_grain();
        self.watchdog.set_reference(ke);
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
        // A relay's rebuilt contacts (`ContactHooks::contacts_rebuilt`) are stepped now.
        self.hooks.contacts_rebuilt = false;
        self.steps += 1;
        self.t = self.steps as f64 * dt;
        self.check(self.steps, self.t)
    }

    /// One step of dt with the given body force per unit mass (gravity), and the kinematic plate
    /// (if any) moved to `plate_x`. Does not advance the drive time: for settling and tests.
    pub fn raw_step(&mut self, gravity: Vector, plate_x: Option<f64>) {
        if let (Some(x), Some(h)) = (plate_x, self.scene.plate_body) {
            self.scene.world.bodies[h]
                .set_next_kinematic_translation(Vector::new(x as Real, 0.0, 0.0));
        }
        let w = &mut self.scene.world;
        let t0 = std::time::Instant::now();
        if let Some(p) = &mut self.scene.periodic {
            p.prepare(w, &self.scene.grains);
        }
        let t1 = std::time::Instant::now();
        self.times.periodic += (t1 - t0).as_secs_f64();
        w.gravity = gravity;
        self.hooks.body_force = gravity;
        if let Some(r) = &mut self.rolling {
            r.apply(w);
        }
        self.times.rolling += since(t1);
        if self.scenario.solver.hooks {
            w.step_with_events(&self.hooks, &());
        } else {
            w.step();
        }
        self.times.add_rapier(&w.physics_pipeline.counters);
        let t2 = std::time::Instant::now();
        if let Some(p) = &mut self.scene.periodic {
            p.merge(w, &self.scene.grains);
        }
        self.times.periodic += since(t2);
        self.times.steps += 1;
    }

    /// The watchdog's checks on the state now (see `watchdog`): step and t name it in errors.
    pub fn check(&mut self, step: u64, t: f64) -> Result<(), SimError> {
        let t0 = std::time::Instant::now();
        let result = self.check_inner(step, t);
        self.times.watchdog += since(t0);
        result
    }

    fn check_inner(&mut self, step: u64, t: f64) -> Result<(), SimError> {
        let (dx, dv) = self.lab_offset();
        // Kinematic plate: positions are lab-frame; the watchdog wants the plate frame.
        let plate_dx = match self.scene.plate_body {
            Some(h) => self.scene.world.bodies[h].translation().x as f64,
            None => 0.0,
        };
        self.states.clear();
        for g in &self.scene.grains {
            let rb = &self.scene.world.bodies[g.body];
            let (p, v, w) = (rb.translation(), rb.linvel(), rb.angvel());
            self.states.push(GrainState {
                centre: [(p.x as f64 - plate_dx) as f32, p.y, p.z],
                lab_x: dx + plate_dx,
                velocity: [(v.x as f64 + dv) as f32, v.y, v.z],
                spin: [w.x, w.y, w.z],
                radius: g.radius,
                mass: g.mass,
            });
        }
        self.watchdog.check(&self.states, step, t)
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
        self.lab_momenta(&[]).0
    }

    /// Which grains have their centre above the height `z_cut` (in d, plate frame) now.
    pub fn grains_above(&self, z_cut: f64) -> Vec<bool> {
        let bodies = &self.scene.world.bodies;
        self.scene
            .grains
            .iter()
            .map(|g| bodies[g.body].translation().z as f64 > z_cut)
            .collect()
    }

    /// In one pass: lab-frame momentum and mass of all grains, and of the grains with `mask[i]`
    /// (grains past the mask's end are left out of the second).
    pub fn lab_momenta(&self, mask: &[bool]) -> (([f64; 3], f64), ([f64; 3], f64)) {
        let (_, dv) = self.lab_offset();
        let (mut p, mut m) = ([0.0f64; 3], 0.0f64);
        let (mut q, mut n) = ([0.0f64; 3], 0.0f64);
        for (i, g) in self.scene.grains.iter().enumerate() {
            let v = self.scene.world.bodies[g.body].linvel();
            let gm = g.mass as f64;
            let gp = [gm * (v.x as f64 + dv), gm * v.y as f64, gm * v.z as f64];
            for k in 0..3 {
                p[k] += gp[k];
            }
            m += gm;
            if mask.get(i).copied().unwrap_or(false) {
                for k in 0..3 {
                    q[k] += gp[k];
                }
                n += gm;
            }
        }
        ((p, m), (q, n))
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

/// The profile grid of a simulation (see `ProfileGrid::for_plate`).
pub fn profile_grid(sim: &Simulation) -> crate::analysis::profile::ProfileGrid {
    crate::analysis::profile::ProfileGrid::for_plate(
        &sim.scenario,
        sim.derived.r_max,
        &sim.scene.bumps,
    )
}
