//! Values that follow from a scenario: drive frequency, period, step counts, heap size.

use super::{Heap, Plate, Scenario};
use serde::Serialize;
use std::f64::consts::PI;

/// The study's heap proportions (base 220 d, top 74 d, height 29 d), used by `Heap::Count`.
const STUDY_BASE: f64 = 220.0;
const STUDY_TOP: f64 = 74.0;
const STUDY_HEIGHT: f64 = 29.0;

/// Derived quantities, printed by `grainspread check`.
#[derive(Debug, Clone, Serialize, PartialEq)]
pub struct Derived {
    /// Angular frequency w, in sqrt(g/d).
    pub omega: f64,
    /// Reduced acceleration Gamma = a w^2 / g.
    pub gamma: f64,
    /// Period T = 2 pi / w, in sqrt(d/g).
    pub period: f64,
    /// Inertial number I = a w / sqrt(g d).
    pub inertial_number: f64,
    /// Driven steps in the run.
    pub n_steps: u64,
    /// Steps per period (T / dt).
    pub steps_per_period: f64,
    /// Mean grain volume, pi/6 <d^3>, in d^3.
    pub mean_grain_volume: f64,
    /// Largest grain radius r_max (profile cells are 2 r_max wide).
    pub r_max: f64,
    /// Target heap (after settling): base width, top width and height, in d.
    pub heap_base_width: f64,
    pub heap_top_width: f64,
    pub heap_height: f64,
    /// Height of the generated (unsettled, vertically stretched) lattice, in d.
    pub heap_lattice_height: f64,
    /// Plate surface height: top of the largest bump (bumpy) or 0 (smooth), in d.
    pub plate_top: f64,
    /// Bump lattice steps in x and y, in d (bumpy plate only; y step divides ly).
    pub plate_step_x: f64,
    pub plate_step_y: f64,
}

/// Nearest-neighbour distance of the generation lattice, in units of d_max.
pub(crate) const LATTICE_GAP: f64 = 1.02;

impl Derived {
    pub fn of(s: &Scenario) -> Derived {
        let a = s.drive.amplitude;
        let (omega, gamma) = match (s.drive.gamma, s.drive.omega) {
            (Some(g), _) => ((g / a.max(1e-300)).sqrt(), g),
            (None, Some(w)) => (w, a * w * w),
            (None, None) => (f64::NAN, f64::NAN),
        };
        let period = 2.0 * PI / omega;
        let steps_total = s.duration_periods * period / s.solver.dt;
        let (dmin, dmax) = (s.grains.diameter_min, s.grains.diameter_max);
        let mean_grain_volume = PI / 6.0 * mean_cube(dmin, dmax);
        let phi = s.settle.packing_fraction;
        let (base, top, height) = match s.grains.heap {
            Heap::Count(n) => {
                let area = n as f64 * mean_grain_volume / (phi * s.domain.ly);
                let shape = STUDY_HEIGHT / STUDY_BASE * (1.0 + STUDY_TOP / STUDY_BASE) / 2.0;
                let b = (area / shape).sqrt();
                (b, b * STUDY_TOP / STUDY_BASE, b * STUDY_HEIGHT / STUDY_BASE)
            }
            Heap::Trapezoid {
                base_width,
                top_width,
                height,
            } => (base_width, top_width, height),
        };
        let (plate_top, sx, sy) = match s.plate {
            Plate::Smooth => (0.0, 0.0, 0.0),
            Plate::Bumpy { lambda } => {
                let sx = 1.1 * lambda;
                let ny = (s.domain.ly / sx).round().max(1.0);
                (0.6 * lambda, sx, s.domain.ly / ny)
            }
        };
        Derived {
            omega,
            gamma,
            period,
            inertial_number: a * omega,
            n_steps: steps_total.ceil().max(0.0) as u64,
            steps_per_period: period / s.solver.dt,
            mean_grain_volume,
            r_max: dmax / 2.0,
            heap_base_width: base,
            heap_top_width: top,
            heap_height: height,
            heap_lattice_height: height * lattice_stretch(s),
            plate_top,
            plate_step_x: sx,
            plate_step_y: sy,
        }
    }
}

/// The y planes of the generation lattice: (first y, step, count). Between walls: from
/// r_max + 0.01 d_max in steps of the fcc half cell, as many as fit; periodic y: an even number
/// of planes (the fcc parity must close across the seam) tiling ly, step >= the half cell.
pub(crate) fn lattice_y_planes(s: &Scenario) -> (f64, f64, i64) {
    let dmax = s.grains.diameter_max;
    let half_cell = LATTICE_GAP * dmax / 2f64.sqrt();
    let ly = s.domain.ly;
    match s.domain.y_boundary {
        super::YBoundary::Walls => {
            let y0 = dmax / 2.0 + 0.01 * dmax;
            let n = ((ly - 2.0 * y0) / half_cell).floor().max(0.0) as i64 + 1;
            (y0, half_cell, n)
        }
        super::YBoundary::Periodic => {
            let n = (((ly / half_cell).floor() as i64) / 2 * 2).max(2);
            let step = ly / n as f64;
            (step / 2.0, step, n)
        }
    }
}

/// <d^3> for diameters uniform in [dmin, dmax].
pub(crate) fn mean_cube(dmin: f64, dmax: f64) -> f64 {
    if dmax > dmin {
        (dmax.powi(4) - dmin.powi(4)) / (4.0 * (dmax - dmin))
    } else {
        dmin.powi(3)
    }
}

/// Vertical stretch of the generation lattice so that the settled heap has the target height:
/// the target packing fraction over the lattice's (>= 1). The lattice is fcc with nearest
/// neighbours LATTICE_GAP d_max apart, cut to the y planes that fit between the walls.
pub(crate) fn lattice_stretch(s: &Scenario) -> f64 {
    let (dmin, dmax) = (s.grains.diameter_min, s.grains.diameter_max);
    let half_cell = LATTICE_GAP * dmax / 2f64.sqrt();
    let planes = lattice_y_planes(s).2 as f64;
    // each y plane holds a square lattice of step 2 half_cell rotated 45 degrees: 1 / (2 h^2)
    let density = planes / s.domain.ly / (2.0 * half_cell * half_cell);
    let lattice_phi = density * PI / 6.0 * mean_cube(dmin, dmax);
    (s.settle.packing_fraction / lattice_phi).max(1.0)
}

/// fcc sites (nearest neighbours LATTICE_GAP d_max apart) inside the stretched trapezoid,
/// its widths and height multiplied by `scale`.
pub fn lattice_sites(s: &Scenario, der: &Derived, scale: f64) -> Vec<[f64; 3]> {
    let dmax = s.grains.diameter_max;
    let r = dmax / 2.0;
    let half_cell = LATTICE_GAP * dmax / 2f64.sqrt(); // a/2 of the conventional fcc cube
    let stretch = lattice_stretch(s);
    let (base, top, height) = (
        der.heap_base_width * scale,
        der.heap_top_width * scale,
        der.heap_height * scale,
    );
    let z0 = der.plate_top + r + 0.05 * dmax;
    let (y0, step_y, ny) = lattice_y_planes(s);
    let nz = (height * stretch / half_cell).floor() as i64 + 1;
    let nx = (base / 2.0 / half_cell).ceil() as i64;
    let mut out = Vec::new();
    for k in 0..nz {
        let h = k as f64 * half_cell / stretch; // height this layer will have once settled
        if h > height {
            continue;
        }
        let half_width = base / 2.0 - (base - top) / 2.0 * h / height;
        for j in 0..ny {
            for i in -nx..=nx {
                if (i + j + k).rem_euclid(2) != 0 {
                    continue;
                }
                let x = i as f64 * half_cell;
                if x.abs() > half_width {
                    continue;
                }
                out.push([x, y0 + j as f64 * step_y, z0 + h * stretch]);
            }
        }
    }
    out
}
