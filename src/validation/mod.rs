//! The validation studies: the tiers of study scenarios against the reference (`validate`), the
//! hard cases (`stability`), contact fidelity against the analytic reference (`contact_fidelity`),
//! and the peer tier (our run of the peer's heap against the peer's own run, `validate --tier peer`).
//! Shared by the tiers: `reference` (the study's findings), `checks` (one check, a run's checks and
//! their table), `across` (the checks across runs), `width_rules` (the exponents by three width rules, a diagnostic).

pub mod across;
pub mod checks;
pub mod compare;
pub mod contact_fidelity;
pub mod dt_rule;
pub mod peer;
pub mod peer_cases;
pub mod reference;
pub mod stability;
pub mod validate;
pub mod width_rules;
