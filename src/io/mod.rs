//! Files that carry grains in and out of grainspread: prepared heaps (our format), LAMMPS data
//! files (import and export) and LAMMPS text dumps (export), frames read back from an MCAP log,
//! and the CSV series of a run's analysis read back.

pub mod atomic_file;
pub mod checkpoint_file;
pub mod export;
pub mod heap_file;
pub mod lammps_data;
pub mod lammps_dump;
pub mod lammps_run;
pub mod mcap_check;
pub mod mcap_frames;
pub mod mcap_reader;
pub mod series_csv;
pub mod text_file;
