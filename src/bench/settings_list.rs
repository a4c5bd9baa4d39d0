//! The settings of `grainspread bench-settings` (`settings_bench` runs them): one change at a
//! time around the reference scenario, each with what it changes.

use crate::scenario::{DriveMethod, HookMode, Scenario, YBoundary};

/// One setting of the sweep: a name, what it changes, and the change.
pub struct Setting {
    pub name: &'static str,
    pub what: &'static str,
    pub apply: fn(&mut Scenario),
    /// Start from the perturbed heap (the noise floor).
    pub perturbed: bool,
    /// Settle its own heap under its own settings (a heap settled in a periodic box does not
    /// fit between walls: grains at the seam would overlap them).
    pub own_heap: bool,
    /// The setting its errors are measured against (by name; None: the first, the reference).
    /// A noise floor of a cheaper setting is measured against that setting.
    pub against: Option<&'static str>,
}

/// The one-at-a-time settings around the reference (the base scenario as written).
pub fn settings() -> Vec<Setting> {
    fn none(_: &mut Scenario) {}
    vec![
        Setting {
            name: "reference",
            what: "the base scenario: the most accurate setting",
            apply: none,
            perturbed: false,
            own_heap: false,
            against: None,
        },
        Setting {
            name: "noise floor",
            what: "the reference from the heap with velocities perturbed by 1e-4 sqrt(g d)",
            apply: none,
            perturbed: true,
            own_heap: false,
            against: None,
        },
        Setting {
            name: "dt 1e-2",
            what: "solver.dt = 0.01",
            apply: |s| s.solver.dt = 0.01,
            perturbed: false,
            own_heap: false,
            against: None,
        },
        Setting {
            name: "dt 2e-2",
            what: "solver.dt = 0.02",
            apply: |s| s.solver.dt = 0.02,
            perturbed: false,
            own_heap: false,
            against: None,
        },
        Setting {
            name: "substeps 4",
            what: "solver.substeps = 4",
            apply: |s| s.solver.substeps = 4,
            perturbed: false,
            own_heap: false,
            against: None,
        },
        Setting {
            name: "substeps 2",
            what: "solver.substeps = 2",
            apply: |s| s.solver.substeps = 2,
            perturbed: false,
            own_heap: false,
            against: None,
        },
        Setting {
            name: "hook Restitution",
            what: "solver.hook_mode = Restitution (e_n and mu_p only)",
            apply: |s| s.solver.hook_mode = HookMode::Restitution,
            perturbed: false,
            own_heap: false,
            against: None,
        },
        Setting {
            name: "no hook",
            what: "solver.hooks = false (rapier's e_n = 0, mu = 0.5: wrong physics, cost only)",
            apply: |s| s.solver.hooks = false,
            perturbed: false,
            own_heap: false,
            against: None,
        },
        Setting {
            name: "body force",
            what: "drive.method = BodyForce (fixed plate, inertial force)",
            apply: |s| s.drive.method = DriveMethod::BodyForce,
            perturbed: false,
            own_heap: false,
            against: None,
        },
        Setting {
            name: "walls",
            what: "box.y_boundary = Walls (frictionless walls instead of periodic y); its heap is settled between the walls (same grains and lattice), so its error includes that of another heap",
            apply: |s| s.domain.y_boundary = YBoundary::Walls,
            perturbed: false,
            own_heap: true,
            against: None,
        },
        Setting {
            name: "default",
            what: "the project's defaults together: dt 1e-2, 4 substeps, Full, BodyForce, Periodic",
            apply: |s| {
                s.solver.dt = 0.01;
                s.solver.substeps = 4;
                s.solver.hooks = true;
                s.solver.hook_mode = HookMode::Full;
                s.drive.method = DriveMethod::BodyForce;
                s.domain.y_boundary = YBoundary::Periodic;
            },
            perturbed: false,
            own_heap: false,
            against: None,
        },
    ]
}
