//! The levers of `bench-scale --levers`: the settings of the driven run whose cost and error
//! are measured at the study's scale against the dt 0.01 reference (`settings_bench` runs them).

use crate::scenario::Scenario;

/// The levers measured at scale by `bench-scale --levers`, each changing the base scenario's
/// driven run (the settled heap is the same): the time step, and at the larger step the
/// hook's pairs, substeps and a noise floor (that setting again from the heap with velocities
/// perturbed by 1e-4 sqrt(g d): the run is chaotic, nothing agrees better than this).
pub fn levers() -> Vec<super::settings_bench::Setting> {
    use super::settings_bench::Setting;
    use crate::scenario::HookPairs;
    let plain = |name, what, apply: fn(&mut Scenario)| Setting {
        name,
        what,
        apply,
        perturbed: false,
        own_heap: false,
        against: None,
    };
    // A lever and its noise floor: the same setting from the perturbed heap, against the lever.
    let with_floor = |name, floor, what, apply: fn(&mut Scenario)| {
        [
            plain(name, what, apply),
            Setting {
                against: Some(name),
                perturbed: true,
                ..plain(
                    floor,
                    "the setting above again from the heap with velocities perturbed by 1e-4 sqrt(g d); errors against that setting",
                    apply,
                )
            },
        ]
    };
    let mut v = vec![
        plain(
            "reference (dt 0.01)",
            "the base scenario's solver (dt 0.01, 4 substeps, prediction 0.02 d, Full hook on all pairs)",
            |s| {
                s.solver.dt = 0.01;
                s.solver.prediction_distance = 0.02;
            },
        ),
        plain(
            "dt 0.02, prediction 0.05",
            "solver.dt = 0.02, solver.prediction_distance = 0.05 d",
            |s| {
                s.solver.dt = 0.02;
                s.solver.prediction_distance = 0.05;
            },
        ),
    ];
    v.extend(with_floor(
        "dt 0.04, prediction 0.1",
        "noise floor (dt 0.04, prediction 0.1)",
        "solver.dt = 0.04, solver.prediction_distance = 0.1 d (speculative contacts from 0.1 d: a pair closing at 2 a w is caught a step ahead)",
        |s| {
            s.solver.dt = 0.04;
            s.solver.prediction_distance = 0.1;
        },
    ));
    v.push(plain(
        "dt 0.04, soft CCD 0.15",
        "solver.dt = 0.04, solver.soft_ccd = 0.15 d (rapier's soft CCD: speculative contacts from max(0.02, dt |v_rel|) d, for moving pairs only)",
        |s| {
            s.solver.dt = 0.04;
            s.solver.soft_ccd = 0.15;
        },
    ));
    v.extend(with_floor(
        "dt 0.02, soft CCD 0.05",
        "noise floor (dt 0.02, soft CCD 0.05)",
        "solver.dt = 0.02, solver.soft_ccd = 0.05 d, prediction 0.02 d (speculative contacts from max(0.02, dt |v_rel|) d: only moving pairs get more)",
        |s| {
            s.solver.dt = 0.02;
            s.solver.prediction_distance = 0.02;
            s.solver.soft_ccd = 0.05;
        },
    ));
    v.extend(with_floor(
        "dt 0.03, 6 substeps, soft CCD 0.1",
        "noise floor (dt 0.03, 6 substeps, soft CCD 0.1)",
        "solver.dt = 0.03, solver.substeps = 6, solver.soft_ccd = 0.1 d, prediction 0.02 d",
        |s| {
            s.solver.dt = 0.03;
            s.solver.substeps = 6;
            s.solver.prediction_distance = 0.02;
            s.solver.soft_ccd = 0.1;
        },
    ));
    v.extend(with_floor(
        "dt 0.04, 8 substeps, soft CCD 0.1, zeta 2",
        "noise floor (dt 0.04, 8 substeps, soft CCD 0.1, zeta 2)",
        "solver.dt = 0.04, solver.substeps = 8, solver.soft_ccd = 0.1 d, solver.contact_damping = 2, prediction 0.02 d",
        |s| {
            s.solver.dt = 0.04;
            s.solver.substeps = 8;
            s.solver.prediction_distance = 0.02;
            s.solver.soft_ccd = 0.1;
            s.solver.contact_damping = 2.0;
        },
    ));
    v.extend(with_floor(
        "dt 0.03, 6 substeps, soft CCD 0.1, zeta 2",
        "noise floor (dt 0.03, 6 substeps, soft CCD 0.1, zeta 2)",
        "solver.dt = 0.03, solver.substeps = 6, solver.soft_ccd = 0.1 d, solver.contact_damping = 2, prediction 0.02 d",
        |s| {
            s.solver.dt = 0.03;
            s.solver.substeps = 6;
            s.solver.prediction_distance = 0.02;
            s.solver.soft_ccd = 0.1;
            s.solver.contact_damping = 2.0;
        },
    ));
    v.push(plain(
        "dt 0.04, prediction 0.1, hook on plate pairs",
        "as dt 0.04, prediction 0.1, with solver.hook_pairs = Plate: grain/grain pairs by collider coefficients (no e_t, rapier's friction), recycled",
        |s| {
            s.solver.dt = 0.04;
            s.solver.prediction_distance = 0.1;
            s.solver.hook_pairs = HookPairs::Plate;
        },
    ));
    v
}
