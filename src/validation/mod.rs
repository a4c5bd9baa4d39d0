//! The validation studies: the tiers of study scenarios against the reference (`validate`), the
//! hard cases (`stability`), contact fidelity against the analytic reference (`contact_fidelity`),
//! and the peer tier (our run of the peer's heap against the peer's own run, `validate --tier peer`).

pub mod contact_fidelity;
pub mod peer;
pub mod stability;
pub mod validate;
