//! Validation studies that are not a tier of study scenarios: the peer tier (our run of the
//! peer's heap against the peer's own run, `validate --tier peer`).

pub mod peer;
