//! The watchdog stops a run within one step of a non-finite state, an energy jump, a grain out
//! of the box or a deep overlap, naming step, time, grain and quantity; the deepest overlaps are
//! reported in the summary.

mod common;
use grainspread::dynamics::scene::Scene;
use grainspread::geometry::Sphere;
use grainspread::pipeline::simulation::{SimError, Simulation};
use rapier3d::prelude::*;

fn grains_on_plate(n: usize) -> Vec<Sphere> {
    (0..n)
        .map(|i| Sphere {
            centre: [i as f64 * 1.5 - 3.0, 2.0, 1.2],
            radius: 0.5,
        })
        .collect()
}

fn driven(grains: &[Sphere]) -> Simulation {
    let s = common::small("watch", 10, 1.0);
    let mut sim = Simulation::from_scene(&s, Scene::with_grains(&s, grains));
    sim.start_drive();
    sim
}

#[test]
fn a_non_finite_velocity_is_named_with_step_and_grain() {
    let mut sim = driven(&grains_on_plate(4));
    sim.step().unwrap();
    let b = sim.scene.grains[2].body;
    sim.scene.world.bodies[b].set_linvel(Vector::new(f32::NAN, 0.0, 0.0), true);
    let e = sim.check(sim.steps, sim.t).expect_err("NaN must be caught");
    assert!(
        matches!(
            e,
            SimError::NotFinite {
                grain: 2,
                step: 1,
                quantity: "velocity",
                ..
            }
        ),
        "{e:?}"
    );
    let m = e.to_string();
    assert!(
        m.contains("step 1") && m.contains("grain 2") && m.contains("velocity"),
        "{m}"
    );
}

#[test]
fn an_energy_jump_by_orders_of_magnitude_stops_the_run() {
    let mut sim = driven(&grains_on_plate(4));
    for _ in 0..3 {
        sim.step().unwrap();
    }
    // 1/2 v^2 = 5e5 per grain, against an energy scale of about 1.7 (Gamma 1.1, d_max 1.2).
    let b = sim.scene.grains[1].body;
    sim.scene.world.bodies[b].set_linvel(Vector::new(1000.0, 0.0, 0.0), true);
    let e = sim.step().expect_err("a jump must be caught");
    match e {
        SimError::EnergyJump {
            grain,
            step,
            grain_ke,
            reference,
            ..
        } => {
            assert_eq!((grain, step), (1, 4));
            assert!(grain_ke > 1e4 * reference, "{grain_ke} {reference}");
        }
        other => panic!("{other:?}"),
    }
}

#[test]
fn a_grain_above_the_box_is_out_of_the_box() {
    let mut g = grains_on_plate(3);
    g[1].centre[2] = 31.0; // box.lz = 30
    let mut sim = driven(&g);
    let e = sim.step().expect_err("out of the box");
    assert!(
        matches!(
            e,
            SimError::OutOfBox {
                grain: 1,
                quantity: "z",
                ..
            }
        ),
        "{e:?}"
    );
    assert!(e.to_string().contains("box.lz"), "{e}");
}

#[test]
fn overlapping_grains_are_a_deep_overlap() {
    // Two grains of radius 0.5 with centres 0.3 d apart: overlap 0.7 d > 0.5 r_min = 0.2 d.
    let g = vec![
        Sphere {
            centre: [0.0, 2.0, 3.0],
            radius: 0.5,
        },
        Sphere {
            centre: [0.3, 2.0, 3.0],
            radius: 0.5,
        },
    ];
    let mut sim = driven(&g);
    let e = sim.check(0, 0.0).expect_err("deep overlap");
    match e {
        SimError::DeepOverlap {
            grain,
            other,
            overlap,
            ..
        } => {
            assert_eq!((grain, other), (0, Some(1)));
            assert!((overlap - 0.7).abs() < 1e-6, "{overlap}");
        }
        other => panic!("{other:?}"),
    }
}

#[test]
fn deepest_overlaps_are_tracked_and_reported() {
    let s = common::small("overlaps", 150, 1.0);
    let dir = common::temp_dir("overlaps");
    let opts = grainspread::pipeline::run::RunOptions::in_dir(&dir);
    let summary = grainspread::pipeline::run::run(&s, &s.to_ron(), &opts).unwrap();
    let o = summary.max_overlap;
    // Grains press on each other and on the plate: some overlap, far below the 0.05 d bound.
    assert!(
        o.grain_grain.overlap > 0.0 && o.grain_grain.overlap < 0.05,
        "{o:?}"
    );
    assert!(
        o.grain_plate.overlap > 0.0 && o.grain_plate.overlap < 0.05,
        "{o:?}"
    );
    assert!(
        summary
            .settle
            .as_ref()
            .unwrap()
            .max_overlap
            .grain_grain
            .overlap
            > 0.0
    );
    let json: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(dir.join("overlaps.summary.json")).unwrap())
            .unwrap();
    assert!(
        json["max_overlap"]["grain_grain"]["overlap"]
            .as_f64()
            .unwrap()
            > 0.0
    );
    assert!(summary.to_string().contains("deepest grain/grain"));
}
