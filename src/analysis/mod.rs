//! Measurements on frames, as the study defines them.

pub mod profile;
