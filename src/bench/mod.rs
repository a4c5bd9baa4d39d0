//! The benchmark programs (`grainspread bench`, `bench-*`): each runs the step loop of
//! `pipeline` under variants of one scenario (plate, contacts, periodic y, settings, analysis,
//! scale, the peer) and writes the cost and outcome side by side as generated tables.

pub mod analysis_bench;
pub mod basal;
pub mod contact_bench;
pub mod peer_bench;
pub mod periodic_bench;
pub mod plate_bench;
pub mod scale_bench;
pub mod scale_levers;
pub mod settings_bench;
pub mod settings_list;
