//! The watchdog of every run: after every step it checks that each grain's state is finite, that
//! no grain went below the plate or out of the box, that the kinetic energy did not jump by orders
//! of magnitude, and that no contact overlaps deeply; it tracks the deepest grain/grain and
//! grain/plate overlaps. A failed check stops the run with a `SimError` naming the step, the
//! time, the grain and the quantity.

use crate::analysis::overlap::{OverlapMeter, Overlaps, PlateShape};
use crate::dynamics::scene::Scene;
use crate::geometry::Sphere;
use crate::scenario::{Derived, Plate, Scenario};
use std::fmt;

/// The mean kinetic energy per grain may grow at most this factor within one window
/// (T/8 while driven, 0.5 time units while settling) over max(its value at the window's start,
/// the run's energy scale) ...
pub const KE_JUMP: f64 = 100.0;
/// ... and one grain's kinetic energy at most this factor over the same reference.
pub const GRAIN_KE_JUMP: f64 = 1.0e4;
/// A contact overlapping deeper than this fraction of the smallest grain radius stops the run:
/// the grains are about to pass through each other (or through the plate).
pub const DEEP_OVERLAP: f64 = 0.5;

/// A run that cannot go on: the physics left the allowed region. Every variant names the step
/// (driven steps, or settling steps while `settling`), the time t (settling time while settling)
/// and the grain (its index in the scene).
#[derive(Debug, Clone, PartialEq)]
pub enum SimError {
    /// A grain's centre went below the plate.
    Leaked {
        step: u64,
        t: f64,
        settling: bool,
        grain: usize,
        position: [f32; 3],
    },
    /// A grain reached the end of the box in x.
    Escaped {
        step: u64,
        t: f64,
        settling: bool,
        grain: usize,
        position: [f32; 3],
        half_lx: f64,
    },
    /// A grain left the box in y (beyond the walls) or z (above box.lz).
    OutOfBox {
        step: u64,
        t: f64,
        settling: bool,
        grain: usize,
        position: [f32; 3],
        /// "y" or "z".
        quantity: &'static str,
        /// The bound it crossed, in d.
        limit: f64,
    },
    /// A grain's state stopped being a number.
    NotFinite {
        step: u64,
        t: f64,
        settling: bool,
        grain: usize,
        /// "position", "velocity" or "angular velocity".
        quantity: &'static str,
    },
    /// The kinetic energy jumped by orders of magnitude.
    EnergyJump {
        step: u64,
        t: f64,
        settling: bool,
        /// The grain with the most kinetic energy.
        grain: usize,
        /// Mean kinetic energy per grain now, in m g d.
        ke_per_grain: f64,
        /// That grain's kinetic energy, in m g d.
        grain_ke: f64,
        /// The reference it is compared with, in m g d.
        reference: f64,
    },
    /// Two grains, or a grain and the plate, overlap deeper than DEEP_OVERLAP r_min.
    DeepOverlap {
        step: u64,
        t: f64,
        settling: bool,
        grain: usize,
        /// The other grain (None: the plate).
        other: Option<usize>,
        /// Overlap, in d.
        overlap: f64,
        limit: f64,
    },
}

fn when(f: &mut fmt::Formatter<'_>, step: u64, t: f64, settling: bool) -> fmt::Result {
    if settling {
        write!(f, "while settling, step {step} (settling time {t:.3}): ")
    } else {
        write!(f, "step {step}, t = {t:.3}: ")
    }
}

impl fmt::Display for SimError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        let hint = "try a smaller solver.dt or more solver.substeps";
        match self {
            SimError::Leaked {
                step,
                t,
                settling,
                grain,
                position: p,
            } => {
                when(f, *step, *t, *settling)?;
                write!(
                    f,
                    "grain {grain} leaked below the plate: z = {:.3} (centre ({:.3}, {:.3}, {:.3})); {hint}",
                    p[2], p[0], p[1], p[2]
                )
            }
            SimError::Escaped {
                step,
                t,
                settling,
                grain,
                position: p,
                half_lx,
            } => {
                when(f, *step, *t, *settling)?;
                write!(
                    f,
                    "grain {grain} reached the box end |x| = {half_lx}: x = {:.3} (centre ({:.3}, {:.3}, {:.3})); \
                     make box.lx larger or the run shorter",
                    p[0], p[0], p[1], p[2]
                )
            }
            SimError::OutOfBox {
                step,
                t,
                settling,
                grain,
                position: p,
                quantity,
                limit,
            } => {
                when(f, *step, *t, *settling)?;
                let i = if *quantity == "y" { 1 } else { 2 };
                write!(
                    f,
                    "grain {grain} left the box: {quantity} = {:.3} beyond {limit:.3} (centre ({:.3}, {:.3}, {:.3})); ",
                    p[i], p[0], p[1], p[2]
                )?;
                if *quantity == "z" {
                    write!(
                        f,
                        "make box.lz larger if grains may fly that high, else {hint}"
                    )
                } else {
                    write!(f, "{hint}")
                }
            }
            SimError::NotFinite {
                step,
                t,
                settling,
                grain,
                quantity,
            } => {
                when(f, *step, *t, *settling)?;
                write!(
                    f,
                    "grain {grain}: {quantity} is not finite: the integration blew up; {hint}"
                )
            }
            SimError::EnergyJump {
                step,
                t,
                settling,
                grain,
                ke_per_grain,
                grain_ke,
                reference,
            } => {
                when(f, *step, *t, *settling)?;
                write!(
                    f,
                    "kinetic energy jumped: KE per grain {ke_per_grain:.3e}, grain {grain} KE {grain_ke:.3e}, \
                     against a reference of {reference:.3e} (allowed: x{KE_JUMP} per grain on average, \
                     x{GRAIN_KE_JUMP} for one grain); {hint}"
                )
            }
            SimError::DeepOverlap {
                step,
                t,
                settling,
                grain,
                other,
                overlap,
                limit,
            } => {
                when(f, *step, *t, *settling)?;
                match other {
                    Some(j) => write!(f, "grains {grain} and {j} overlap by {overlap:.4} d")?,
                    None => write!(f, "grain {grain} overlaps the plate by {overlap:.4} d")?,
                }
                write!(f, " (limit {limit:.4} d = {DEEP_OVERLAP} r_min); {hint}")
            }
        }
    }
}

impl std::error::Error for SimError {}

/// One grain's state as the watchdog reads it.
#[derive(Debug, Clone, Copy)]
pub struct GrainState {
    /// Centre in the plate frame, in d.
    pub centre: [f32; 3],
    /// Lab-frame x offset to add to `centre[0]`.
    pub lab_x: f64,
    /// Lab-frame velocity, in sqrt(g d).
    pub velocity: [f32; 3],
    pub spin: [f32; 3],
    pub radius: f32,
    pub mass: f32,
}

/// The watchdog's running state (peaks, energy reference and window), for checkpoints.
#[derive(Debug, Clone, serde::Serialize, serde::Deserialize)]
pub struct WatchdogState {
    /// Deepest overlaps since the last `reset`.
    pub peaks: Overlaps,
    /// Energy scale of the run: 1/2 (a w)^2 (driven) + g d_max, in m g d.
    e_scale: f64,
    /// Kinetic energy per grain at the start of the current window, in m g d.
    ke_ref: f64,
    /// Steps per energy window, and steps into the current one.
    window: u64,
    since: u64,
    settling: bool,
}

/// Checks every step and keeps the deepest overlaps.
#[derive(Debug, Clone)]
pub struct Watchdog {
    meter: OverlapMeter,
    /// What changes from step to step (the peaks, the energy reference): a checkpoint's share.
    pub state: WatchdogState,
    leak_height: f64,
    half_lx: f64,
    ly: f64,
    lz: f64,
    d_max: f64,
    /// Deepest overlap allowed, in d.
    pub overlap_limit: f64,
    /// Periodic y: pairs across the seam are measured through images at y + L_y.
    periodic: bool,
    centres: Vec<[f64; 3]>,
    radii: Vec<f64>,
    /// The grain each entry of `centres` is (images after the grains).
    owner: Vec<usize>,
}

impl Watchdog {
    pub fn new(s: &Scenario, scene: &Scene) -> Watchdog {
        let der = Derived::of(s);
        let slab_top = match s.plate {
            Plate::Smooth => 0.0,
            Plate::Bumpy { lambda } => -0.4 * lambda,
        };
        let periodic = s.domain.y_boundary == crate::scenario::YBoundary::Periodic;
        let mut bumps = scene.bumps.clone();
        if periodic {
            // Images of the bumps within reach of the seam on either side (grain centres are
            // in [-h, L_y + h), their images up to L_y + d_max + 2 h).
            let ly = s.domain.ly;
            let reach = s.grains.diameter_max + 1.0;
            let images: Vec<_> = scene
                .bumps
                .iter()
                .flat_map(|b| {
                    let [x, y, z] = b.centre;
                    let up = (y < reach).then_some(y + ly);
                    let down = (y > ly - reach).then_some(y - ly);
                    [up, down].into_iter().flatten().map(move |yi| Sphere {
                        centre: [x, yi, z],
                        radius: b.radius,
                    })
                })
                .collect();
            bumps.extend(images);
        }
        let plate = PlateShape { bumps, slab_top };
        let r_min = s.grains.diameter_min / 2.0;
        let mut w = Watchdog {
            meter: OverlapMeter::new(plate, der.r_max),
            state: WatchdogState {
                peaks: Overlaps::default(),
                e_scale: 0.0,
                ke_ref: 0.0,
                window: 1,
                since: 0,
                settling: true,
            },
            leak_height: scene.leak_height,
            half_lx: s.domain.lx / 2.0,
            ly: s.domain.ly,
            lz: s.domain.lz,
            d_max: s.grains.diameter_max,
            overlap_limit: DEEP_OVERLAP * r_min,
            periodic,
            centres: Vec::new(),
            radii: Vec::new(),
            owner: Vec::new(),
        };
        w.reset(s, false);
        w
    }

    /// Starts a phase: settling (drive off) or the driven run. Clears the overlap peaks.
    pub fn reset(&mut self, s: &Scenario, driven: bool) {
        let der = Derived::of(s);
        let v_plate = if driven {
            s.drive.amplitude * der.omega
        } else {
            0.0
        };
        self.state.e_scale = 0.5 * v_plate * v_plate + s.grains.diameter_max;
        self.state.window = if driven {
            (der.period / 8.0 / s.solver.dt).round().max(1.0) as u64
        } else {
            (0.5 / crate::scenario::settling::dt(s)).round().max(1.0) as u64
        };
        self.state.since = 0;
        self.state.ke_ref = 0.0;
        self.state.settling = !driven;
        self.state.peaks = Overlaps::default();
    }

    /// What a checkpoint keeps of the watchdog (the rest is rebuilt from the scenario).
    pub fn state(&self) -> WatchdogState {
        self.state.clone()
    }

    /// Goes on from a checkpoint's state.
    pub fn restore(&mut self, s: &WatchdogState) {
        self.state = s.clone();
    }

    /// Takes `ke_per_grain` (the state now, e.g. after velocities were set by hand) as the
    /// kinetic energy reference of the current window.
    pub fn set_reference(&mut self, ke_per_grain: f64) {
        self.state.ke_ref = ke_per_grain;
        self.state.since = 0;
    }

    /// Checks the state after a step.
    pub fn check(&mut self, grains: &[GrainState], step: u64, t: f64) -> Result<(), SimError> {
        let settling = self.state.settling;
        let mut ke_sum = 0.0;
        let mut ke_max = (0.0f64, 0usize);
        self.centres.clear();
        self.radii.clear();
        self.owner.clear();
        for (i, g) in grains.iter().enumerate() {
            let p = g.centre;
            let grain = i;
            let nf = |quantity| SimError::NotFinite {
                step,
                t,
                settling,
                grain,
                quantity,
            };
            if !p.iter().all(|c| c.is_finite()) {
                return Err(nf("position"));
            }
            if !g.velocity.iter().all(|c| c.is_finite()) {
                return Err(nf("velocity"));
            }
            if !g.spin.iter().all(|c| c.is_finite()) {
                return Err(nf("angular velocity"));
            }
            if (p[2] as f64) < self.leak_height {
                return Err(SimError::Leaked {
                    step,
                    t,
                    settling,
                    grain,
                    position: p,
                });
            }
            if (p[0] as f64 + g.lab_x).abs() >= self.half_lx {
                return Err(SimError::Escaped {
                    step,
                    t,
                    settling,
                    grain,
                    position: [(p[0] as f64 + g.lab_x) as f32, p[1], p[2]],
                    half_lx: self.half_lx,
                });
            }
            let (ylo, yhi) = (-self.d_max, self.ly + self.d_max);
            let out = |quantity, limit| SimError::OutOfBox {
                step,
                t,
                settling,
                grain,
                position: p,
                quantity,
                limit,
            };
            if (p[1] as f64) < ylo {
                return Err(out("y", ylo));
            }
            if (p[1] as f64) > yhi {
                return Err(out("y", yhi));
            }
            if (p[2] as f64) > self.lz {
                return Err(out("z", self.lz));
            }
            let (m, r) = (g.mass as f64, g.radius as f64);
            let v2: f64 = g.velocity.iter().map(|&c| (c as f64).powi(2)).sum();
            let w2: f64 = g.spin.iter().map(|&c| (c as f64).powi(2)).sum();
            let ke = 0.5 * m * v2 + 0.2 * m * r * r * w2;
            ke_sum += ke;
            if ke > ke_max.0 {
                ke_max = (ke, i);
            }
            self.centres.push([p[0] as f64, p[1] as f64, p[2] as f64]);
            self.radii.push(r);
            self.owner.push(i);
        }
        if self.periodic {
            // Centres are in [-h, L_y + h) (see dynamics::periodic): an image at y + L_y of
            // every grain within d_max (+ margin) of y = 0 meets its neighbours across the seam.
            let reach = self.d_max + 0.5;
            for i in 0..grains.len() {
                let c = self.centres[i];
                if c[1] < reach {
                    self.centres.push([c[0], c[1] + self.ly, c[2]]);
                    self.radii.push(self.radii[i]);
                    self.owner.push(i);
                }
            }
        }
        let n = grains.len().max(1) as f64;
        let ke = ke_sum / n;
        let reference = self.state.ke_ref.max(self.state.e_scale);
        if ke > KE_JUMP * reference || ke_max.0 > GRAIN_KE_JUMP * reference {
            return Err(SimError::EnergyJump {
                step,
                t,
                settling,
                grain: ke_max.1,
                ke_per_grain: ke,
                grain_ke: ke_max.0,
                reference,
            });
        }
        self.state.since += 1;
        if self.state.since >= self.state.window {
            self.state.since = 0;
            self.state.ke_ref = ke;
        }
        let mut o = self.meter.measure(&self.centres, &self.radii);
        for p in [&mut o.grain_grain, &mut o.grain_plate] {
            p.grain = self.owner.get(p.grain).copied().unwrap_or(p.grain);
            p.other = p.other.map(|j| self.owner.get(j).copied().unwrap_or(j));
        }
        self.state.peaks = self.state.peaks.max(o);
        for p in [o.grain_grain, o.grain_plate] {
            if p.overlap > self.overlap_limit {
                return Err(SimError::DeepOverlap {
                    step,
                    t,
                    settling,
                    grain: p.grain,
                    other: p.other,
                    overlap: p.overlap,
                    limit: self.overlap_limit,
                });
            }
        }
        Ok(())
    }
}
