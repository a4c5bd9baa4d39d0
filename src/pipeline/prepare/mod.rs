//! The study's preparation protocol (droplet-study.md, "Preparing the droplet"), as stages:
//! pour (pluviation from a randomly diluted simple cubic lattice between two walls) -> settle ->
//! shake the whole box at Gamma 4.38 -> relax -> open the walls slowly, remove them once no
//! grain touches them -> final relaxation until the kinetic energy per grain is small and steady.
//! Parameters: the scenario's `preparation` section (src/scenario/preparation.rs).
//!
//! The heap settles on the scenario's own plate; the contacts are the scenario's throughout
//! (the walls are frictionless, with grain/grain restitution). The shake is applied as the body
//! force of the box frame (plate and walls fixed, grains feel -x_box''), with the box moving as
//! x_box(t) = a (1 - cos w t), so that it starts and stops at rest.
//!
//! Files: `report` (options, errors and what a preparation reports), `walls` (the pouring lattice
//! and the walled box), `protocol` (the stages and their step loop), `heap` (a simulation's grains
//! as a heap file), `reseat` (a prepared heap's grains put onto another plate and relaxed there),
//! `measures` (the heap's shape: flat top, slip faces, core packing), `relay`
//! (a checkpoint small enough to carry to another machine in the repository).

pub mod heap;
pub mod measures;
pub mod protocol;
pub mod relay;
pub mod report;
pub mod reseat;
pub mod walls;

pub use crate::output::prep_log::KeSample;
pub use measures::{core_packing_fraction, slopes, top_width};
pub use report::{PrepError, PrepOptions, PrepReport, StageReport, STAGES};
pub use walls::pour_lattice;

pub use crate::scenario::preparation::PROTOCOL_CODE_VERSION;
