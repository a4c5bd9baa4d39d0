//! LAMMPS data files with `atom_style sphere` (read_data / write_data format), import and export.
//!
//! Supported: the title line; header keywords `atoms`, `atom types` (1 or 2), `xlo xhi`,
//! `ylo yhi`, `zlo zhi` (and zero counts of bonds, angles, dihedrals, impropers and their types);
//! sections `Atoms` (style comment absent or `# sphere`; columns `id type diameter density x y z`
//! with optional image flags `ix iy iz`) and `Velocities` (`id vx vy vz wx wy wz`). `#` starts a
//! comment. Type 1 atoms are grains, type 2 the fixed spheres of the plate. Anything else
//! (triclinic boxes, other atom styles, other sections) is refused with an error naming the line.
//! Units are grainspread's (LAMMPS `units lj` with d = m = g = 1).
//!
//! Files: `data` (the atoms, the file's contents and its errors), `parse` (reading a data file,
//! each refusal naming its line), `convert` (writing one, and to and from our spheres and scenes).

mod convert;
mod data;
mod parse;

pub use data::{Atom, LammpsData, LammpsError};
pub use parse::{parse, read};
