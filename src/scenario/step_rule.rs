//! The time-step rule (`solver.dt_rule: true`): the driven run's dt, substeps, soft CCD and
//! contact damping taken from the steps measured against dt 0.01 over 40 periods, one row per
//! Gamma measured (`scenarios/rules/dt_rule.ron`, written by `grainspread dt-rule` from the evidence in
//! `validation/speed/dt_rule/`; docs/speed.md). Rows were measured on the study's heap (29 d
//! high, lambda 1); the rule is read by Gamma alone.
//!
//! At a measured Gamma the rule takes its row; between two, the more cautious of the two rows
//! (the smaller dt, then the more substeps); outside the measured range it finds no step and the
//! scenario is refused (exit 2), saying so. A scenario that sets any of the four fields itself
//! keeps its own step: the rule fills the step only where the scenario leaves it at the default.
//! It is applied when a scenario is read (`parse_str`) and again after `--set` overrides.

use super::{Scenario, Solver};
use serde::{Deserialize, Serialize};

/// The rule as embedded in the binary.
pub const RULE_RON: &str = include_str!("../../scenarios/rules/dt_rule.ron");

/// The step at one measured Gamma.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct StepRow {
    /// Gamma = a w^2 / g of the measurement.
    pub gamma: f64,
    /// Time step, in sqrt(d/g).
    pub dt: f64,
    pub substeps: u32,
    /// Soft CCD distance, in d (`solver.soft_ccd`).
    pub soft_ccd: f64,
    /// Damping ratio zeta of the soft contact (`solver.contact_damping`).
    pub contact_damping: f64,
}

impl StepRow {
    /// The default solver's step (dt 0.01, 4 substeps, no soft CCD, zeta 10) at `gamma`: the
    /// rule's row where no larger step was accepted.
    pub fn default_at(gamma: f64) -> StepRow {
        StepRow::of(&Solver::default(), gamma)
    }

    /// Sets the step's four fields (dt, substeps, soft CCD, contact damping) on `solver`.
    pub fn set_on(&self, solver: &mut Solver) {
        solver.dt = self.dt;
        solver.substeps = self.substeps;
        solver.soft_ccd = self.soft_ccd;
        solver.contact_damping = self.contact_damping;
    }

    fn of(s: &Solver, gamma: f64) -> StepRow {
        StepRow {
            gamma,
            dt: s.dt,
            substeps: s.substeps,
            soft_ccd: s.soft_ccd,
            contact_damping: s.contact_damping,
        }
    }

    fn same_step(&self, o: &StepRow) -> bool {
        self.dt == o.dt
            && self.substeps == o.substeps
            && self.soft_ccd == o.soft_ccd
            && self.contact_damping == o.contact_damping
    }

    /// "dt 0.03 / 6 substeps, soft CCD 0.1, contact damping 2".
    pub fn label(&self) -> String {
        format!(
            "dt {} / {} substeps, soft CCD {}, contact damping {}",
            self.dt, self.substeps, self.soft_ccd, self.contact_damping
        )
    }
}

/// The rule: its rows by Gamma.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct StepRule {
    pub rows: Vec<StepRow>,
}

impl StepRule {
    /// The embedded rule (`scenarios/rules/dt_rule.ron`; a test parses it).
    pub fn embedded() -> StepRule {
        Self::parse(RULE_RON).expect("scenarios/rules/dt_rule.ron parses (tests/dt_rule.rs)")
    }

    pub fn parse(text: &str) -> Result<StepRule, String> {
        let mut r: StepRule = ron::from_str(text).map_err(|e| e.to_string())?;
        r.rows.sort_by(|a, b| a.gamma.total_cmp(&b.gamma));
        Ok(r)
    }

    /// The file `grainspread dt-rule` writes (a comment, then the rows).
    pub fn to_ron(&self) -> String {
        let mut t = String::from(
            "// The time-step rule (`solver.dt_rule: true`): per Gamma measured, the fastest step\n\
             // accepted against dt 0.01 over 40 periods, else the default. Written by\n\
             // `grainspread dt-rule` from validation/speed/dt_rule/ (its rule.md gives the evidence);\n\
             // not edited by hand: a test holds it equal to what the evidence gives.\n(\n    rows: [\n",
        );
        for r in &self.rows {
            t.push_str(&format!(
                "        (gamma: {:?}, dt: {:?}, substeps: {}, soft_ccd: {:?}, contact_damping: {:?}),\n",
                r.gamma, r.dt, r.substeps, r.soft_ccd, r.contact_damping
            ));
        }
        t.push_str("    ],\n)\n");
        t
    }

    /// The step at `gamma`, or why there is none.
    pub fn step_at(&self, gamma: f64) -> Result<StepRow, String> {
        let near = |a: f64| (a - gamma).abs() <= 1e-9 * gamma.abs().max(1.0);
        if let Some(r) = self.rows.iter().find(|r| near(r.gamma)) {
            return Ok(StepRow { gamma, ..*r });
        }
        let below = self.rows.iter().rev().find(|r| r.gamma < gamma);
        let above = self.rows.iter().find(|r| r.gamma > gamma);
        match (below, above) {
            (Some(a), Some(b)) => {
                let cautious = if (a.dt, std::cmp::Reverse(a.substeps))
                    <= (b.dt, std::cmp::Reverse(b.substeps))
                {
                    a
                } else {
                    b
                };
                Ok(StepRow { gamma, ..*cautious })
            }
            _ => Err(format!(
                "no step measured for Gamma {gamma}: the rule covers Gamma {} (scenarios/rules/dt_rule.ron); \
                 set solver.dt and solver.substeps by hand (dt_rule: false), or measure a step there \
                 (scripts/dt-rule.sh --gamma {gamma} --candidate DT/SUB)",
                self.covered()
            )),
        }
    }

    fn covered(&self) -> String {
        match (self.rows.first(), self.rows.last()) {
            (Some(a), Some(b)) if a.gamma != b.gamma => format!("{} to {}", a.gamma, b.gamma),
            (Some(a), _) => format!("{} only", a.gamma),
            _ => "nowhere (no rows)".into(),
        }
    }
}

/// With `solver.dt_rule` and the four step fields (dt, substeps, soft_ccd, contact_damping) at
/// the default's values, sets them from the embedded rule at the drive's Gamma. A scenario that
/// sets any of them keeps its own step (set by hand: the rule is not applied; [`applies`] tells).
/// Err (field, message) when the rule has no step at that Gamma.
pub fn resolve(s: &mut Scenario) -> Result<(), (String, String)> {
    resolve_with(s, &StepRule::embedded())
}

/// The drive's Gamma = a w^2 / g, given or from w (None when neither is set: refused later).
fn gamma_of(a: f64, gamma: Option<f64>, omega: Option<f64>) -> Option<f64> {
    gamma.or(omega.map(|w| a * w * w)).filter(|g| g.is_finite())
}

/// Whether [`resolve`] takes the rule's step for `s` (dt_rule set, no step field set by hand).
pub fn applies(s: &Scenario) -> bool {
    s.solver.dt_rule && StepRow::of(&s.solver, 0.0).same_step(&StepRow::default_at(0.0))
}

/// Whether resolved `s` runs at the rule's step: `dt_rule` set and the four step fields at the
/// embedded rule's row at its Gamma (the time before t = 0 then steps at the default's step:
/// `settling`).
pub fn took_rule(s: &Scenario) -> bool {
    if !s.solver.dt_rule {
        return false;
    }
    let d = &s.drive;
    let Some(gamma) = gamma_of(d.amplitude, d.gamma, d.omega) else {
        return false;
    };
    StepRule::embedded()
        .step_at(gamma)
        .is_ok_and(|row| row.same_step(&StepRow::of(&s.solver, gamma)))
}

/// For a resolved scenario with `dt_rule` set: which step it runs at and why (None without
/// `dt_rule`), e.g. "the rule's step at Gamma 2.47: dt 0.03 / 6 substeps, ...".
pub fn describe(s: &Scenario) -> Option<String> {
    if !s.solver.dt_rule {
        return None;
    }
    let d = &s.drive;
    let gamma = gamma_of(d.amplitude, d.gamma, d.omega)?;
    let own = StepRow::of(&s.solver, gamma);
    Some(if took_rule(s) {
        format!(
            "the rule's step at Gamma {gamma} (scenarios/rules/dt_rule.ron): {}",
            own.label()
        )
    } else {
        format!(
            "set by hand, {} (solver.dt_rule is set, but the scenario sets its step itself)",
            own.label()
        )
    })
}

/// [`resolve`] with a given rule.
pub fn resolve_with(s: &mut Scenario, rule: &StepRule) -> Result<(), (String, String)> {
    let d = &s.drive;
    let Some(gamma) = gamma_of(d.amplitude, d.gamma, d.omega) else {
        return Ok(());
    };
    if !applies(s) {
        return Ok(());
    }
    let row = rule
        .step_at(gamma)
        .map_err(|m| ("solver.dt_rule".to_string(), m))?;
    row.set_on(&mut s.solver);
    Ok(())
}

/// Undoes [`resolve`] in a scenario's serialized tree: where `dt_rule` is set and the four
/// fields hold the rule's step at the tree's Gamma, they go back to the default's, so that
/// overrides applied to the tree (another Gamma) are resolved anew. A step set by hand stays.
pub fn unresolve(tree: &mut serde_json::Value) {
    unresolve_with(tree, &StepRule::embedded())
}

/// [`unresolve`] with a given rule.
pub fn unresolve_with(tree: &mut serde_json::Value, rule: &StepRule) {
    let drive = |k: &str| {
        tree.pointer(&format!("/drive/{k}"))
            .and_then(|v| v.as_f64())
    };
    let a = drive("amplitude").unwrap_or(1.0);
    let Some(gamma) = gamma_of(a, drive("gamma"), drive("omega")) else {
        return;
    };
    let Some(solver) = tree.get_mut("solver").and_then(|v| v.as_object_mut()) else {
        return;
    };
    if solver.get("dt_rule").and_then(|v| v.as_bool()) != Some(true) {
        return;
    }
    let Ok(row) = rule.step_at(gamma) else {
        return;
    };
    let f = |k: &str| solver.get(k).and_then(|v| v.as_f64());
    let own = (f("dt"), f("substeps"), f("soft_ccd"), f("contact_damping"));
    if own
        != (
            Some(row.dt),
            Some(row.substeps as f64),
            Some(row.soft_ccd),
            Some(row.contact_damping),
        )
    {
        return;
    }
    let d = Solver::default();
    solver.insert("dt".into(), d.dt.into());
    solver.insert("substeps".into(), d.substeps.into());
    solver.insert("soft_ccd".into(), d.soft_ccd.into());
    solver.insert("contact_damping".into(), d.contact_damping.into());
}
