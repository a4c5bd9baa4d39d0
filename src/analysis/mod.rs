//! Measurements of the study, from frames: the same code runs live during a run and afterwards
//! on an MCAP log (`grainspread analyze`).

pub mod analyzer;
pub mod basal_friction;
pub mod centre_rule;
pub mod fit;
pub mod frame;
pub mod overlap;
pub mod packing;
pub mod profile;
pub mod shape;
pub mod spreading;
pub mod study_exponents;
pub mod velocity_field;
