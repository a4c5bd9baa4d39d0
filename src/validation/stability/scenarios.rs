//! The hard cases' scenarios and the bounds they are held to.

use crate::scenario::{self, Domain, Heap, Plate, Scenario};

/// The overlap bound the hard cases are held to, in d: 5 % of a mean grain diameter
/// (an eighth of the smallest grain radius).
pub const OVERLAP_BOUND: f64 = 0.05;

/// A small scenario for the hard cases: the quick scenario on a 100 x 4 x 30 box.
pub fn base(name: &str, grains: u64) -> Scenario {
    let mut s = scenario::parse_str(scenario::QUICK_RON, "<embedded scenarios/quick.ron>")
        .expect("the embedded scenario is valid");
    s.name = name.to_string();
    s.domain = Domain {
        lx: 100.0,
        ly: 4.0,
        lz: 30.0,
        // The hard cases were measured with walls (before the periodic boundary landed).
        y_boundary: crate::scenario::YBoundary::Walls,
        x_walls: None,
    };
    s.grains.heap = Heap::Count(grains);
    s
}

/// The shake-hard scenario: `grains` grains at Gamma 6.32 on `plate` for `periods`.
pub fn shake_hard(plate: Plate, grains: u64, periods: f64) -> Scenario {
    let mut s = base("shake-hard", grains);
    s.plate = plate;
    s.drive.gamma = Some(6.32);
    s.duration_periods = periods;
    s.domain.lx = 200.0;
    s
}

/// The 60 d column: grains between frictionless walls `width` apart in a box `ly` deep.
pub fn column(width: f64, ly: f64, height: f64) -> (Scenario, f64) {
    let mut s = base("column", 1);
    s.domain.ly = ly;
    s.domain.lz = 2.0 * height + 20.0;
    s.grains.heap = Heap::Trapezoid {
        base_width: width,
        top_width: width,
        height,
    };
    (s, width / 2.0 + 0.6)
}

/// The study's heap height, H(0) = 29 d.
pub const STUDY_HEIGHT: f64 = 29.0;

/// Slip-face angle of the generated twice-height heap, in degrees: this contact model's angle at
/// rest without rolling resistance. Measured: a 58 d heap generated with 25 deg faces slumped to
/// 48.96 d with its half width going 134 -> 178 d (mean faces atan(49 / 168) = 16 deg).
pub const TWICE_HEAP_SLOPE_DEG: f64 = 16.0;
/// Flat top of the generated twice-height heap, in d.
pub const TWICE_HEAP_TOP_WIDTH: f64 = 20.0;
/// Generated height of the twice-height heap, in d: 2 d over 2 H(0) = 58 d for what settling
/// takes off the top.
pub const TWICE_HEAP_HEIGHT: f64 = 2.0 * STUDY_HEIGHT + 2.0;

/// A heap that is to settle at twice the study's height (>= 58 d): generated
/// `TWICE_HEAP_HEIGHT` tall with slip faces at `TWICE_HEAP_SLOPE_DEG` and a
/// `TWICE_HEAP_TOP_WIDTH` flat top, in a slice `ly` deep between frictionless y walls: the deepest
/// load a droplet run meets, doubled.
pub fn twice_study_heap(ly: f64) -> Scenario {
    let mut s = base("twice-heap", 1);
    let h = TWICE_HEAP_HEIGHT;
    let top_width = TWICE_HEAP_TOP_WIDTH;
    let base_width = top_width + 2.0 * h / TWICE_HEAP_SLOPE_DEG.to_radians().tan();
    s.domain.ly = ly;
    // Room for grains that roll out (measured with base + 40 d: an avalanche reached the box end
    // at t = 24.4 for a heap generated with 25 deg faces).
    s.domain.lx = 1.6 * base_width + 40.0;
    s.domain.lz = 2.0 * h + 20.0;
    // A 28,000-grain heap with 25 deg faces took 56 of the default 60 time units to settle.
    s.settle.max_time = 120.0;
    s.grains.heap = Heap::Trapezoid {
        base_width,
        top_width,
        height: h,
    };
    s
}

/// Bounds of the tiny-bump case, in d: largest std of a grain's height at rest ...
pub const JITTER_BOUND: f64 = 0.005;
/// ... and largest drop of a grain's height at rest.
pub const SINK_BOUND: f64 = 0.005;
