//! A heap for another plate from a prepared one (`prepare --reseat-from HEAP`): the prepared
//! heap's grains, at rest, shifted as one body in z so that they sit as low as they can on the
//! scenario's plate without a grain overlapping it, then the protocol's last stage (`final`,
//! the relaxation on the plate) on that plate. The four stages before it (pour, shake, relax,
//! open) are the prepared heap's, carried into the new heap's report; its `protocol` says where
//! the grains came from.

use super::protocol::protocol;
use super::report::{PrepError, PrepOptions, Reseated, StageReport, STAGES};
use super::walls::walled;
use super::KeSample;
use crate::dynamics::scene::Scene;
use crate::geometry::plate::bumps;
use crate::geometry::plate_floor::PlateFloor;
use crate::geometry::Sphere;
use crate::io::heap_file::{HeapError, HeapFile};
use crate::pipeline::simulation::Simulation;
use crate::scenario::Scenario;

/// Gap kept between the lowest grain and the new plate, in d.
const CLEARANCE: f64 = 1e-3;

/// The shift in z, in d, that puts `grains` as low as they go on `floor` without a grain
/// overlapping it: the largest (lowest centre - z) over the grains, plus [`CLEARANCE`].
pub fn shift_onto(grains: &[Sphere], floor: &PlateFloor) -> f64 {
    grains
        .iter()
        .map(|g| -floor.gap(g))
        .fold(f64::NEG_INFINITY, f64::max)
        + CLEARANCE
}

/// Checks that `heap` (file `path`) can be put onto the plate of `s`: the same box (lx, ly) and
/// grain count; only the plate may differ.
pub fn check_reseatable(heap: &HeapFile, s: &Scenario, path: &str) -> Result<(), HeapError> {
    let mut on_its_plate = s.clone();
    on_its_plate.plate = heap.plate.clone();
    heap.check_matches(&on_its_plate, path)
}

/// The heap of `s` made from the prepared `heap` (file `path`, checked by
/// [`check_reseatable`]): its grains at rest, shifted onto the plate of `s`, then the final
/// relaxation. Returns the new heap (its report with the carried stages) and the KE log of the
/// relaxation.
pub fn reseat(
    s: &Scenario,
    heap: &HeapFile,
    path: &str,
    opts: &PrepOptions,
) -> Result<(HeapFile, Vec<KeSample>), PrepError> {
    let walled = walled(s);
    let floor = PlateFloor::of(s, &bumps(s));
    let mut grains = heap.spheres();
    let shift = shift_onto(&grains, &floor);
    for g in &mut grains {
        g.centre[2] += shift;
    }
    let sim = Simulation::from_scene(&walled, Scene::with_grains(&walled, &grains));
    let r = &heap.report;
    let carried: Vec<StageReport> = r["stages"]
        .as_array()
        .map(|a| {
            a.iter()
                .filter_map(|v| serde_json::from_value::<StageReport>(v.clone()).ok())
                .filter(|st| st.name != "final")
                .collect()
        })
        .unwrap_or_default();
    // The stages before `final`, as the prepared heap reported them (zero where it did not).
    let stages: Vec<StageReport> = STAGES[..4]
        .iter()
        .map(|&name| {
            carried
                .iter()
                .find(|st| st.name == name)
                .cloned()
                .unwrap_or(StageReport {
                    name,
                    time: 0.0,
                    steps: 0,
                    ke_end: f64::NAN,
                    converged: false,
                    wall_s: 0.0,
                })
        })
        .collect();
    let f = |k: &str| r[k].as_f64().unwrap_or(f64::NAN);
    let st = super::protocol::PrepLoop {
        wall_x: f("walls_removed_at"),
        walls: None,
        t: 0.0,
        log: Vec::new(),
        stages,
        k: 0,
        below_since: None,
        removed_at: Some(f("walls_removed_at")),
        gap: f("wall_gap"),
        lattice_top: f("lattice_top"),
        wall_before: 0.0,
        stage_wall_before: 0.0,
        reseated: Some(Reseated {
            from: path.to_string(),
            from_protocol: heap.protocol.clone(),
            from_plate: format!("{:?}", heap.plate),
            shift,
        }),
    };
    protocol(s, sim, st, opts)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_shift_puts_the_lowest_grain_on_the_plate() {
        let floor = PlateFloor::new(&[], 0.0, 0.6);
        let grains = [
            Sphere {
                centre: [0.0, 0.0, 0.9],
                radius: 0.5,
            },
            Sphere {
                centre: [1.0, 0.0, 0.7],
                radius: 0.6,
            },
        ];
        // The second grain is 0.1 d above the flat plate: everything comes down 0.1 d less
        // the clearance.
        assert!((shift_onto(&grains, &floor) - (-0.1 + CLEARANCE)).abs() < 1e-12);
        let bump = Sphere {
            centre: [1.0, 0.0, 0.0],
            radius: 0.5,
        };
        // A bump under the second grain: it overlaps by 0.4 d, everything goes up 0.4 d.
        let bumpy = PlateFloor::new(&[bump], -0.4, 0.6);
        assert!((shift_onto(&grains, &bumpy) - (0.4 + CLEARANCE)).abs() < 1e-12);
    }
}
