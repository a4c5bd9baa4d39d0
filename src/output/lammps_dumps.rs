//! `<name>.dumps/<name>.<frame>.dump`: every logged frame as a LAMMPS text dump (grains type 1,
//! plate spheres type 2, lab frame), for OVITO and LAMMPS tools. On with `output.lammps_dump`.

use super::{Output, RunInfo, Sample};
use crate::geometry::Sphere;
use crate::io::atomic_file::AtomicFile;
use crate::io::lammps_dump::frame_of;
use crate::scenario::Domain;
use std::io;
use std::path::PathBuf;

pub struct LammpsDumps {
    dir: PathBuf,
    name: String,
    dt: f64,
    amplitude: f64,
    omega: f64,
    domain: Domain,
    bumps: Vec<Sphere>,
    files: Vec<PathBuf>,
}

impl LammpsDumps {
    pub fn new(dir: PathBuf) -> LammpsDumps {
        LammpsDumps {
            dir,
            name: String::new(),
            dt: 1.0,
            amplitude: 0.0,
            omega: 0.0,
            domain: Domain::default(),
            bumps: Vec::new(),
            files: Vec::new(),
        }
    }
}

impl Output for LammpsDumps {
    fn setup(&mut self, info: &RunInfo) -> io::Result<()> {
        std::fs::create_dir_all(&self.dir)?;
        self.name = info.scenario.name.clone();
        self.dt = info.scenario.solver.dt;
        self.amplitude = info.scenario.drive.amplitude;
        self.omega = info.derived.omega;
        self.domain = info.scenario.domain.clone();
        self.bumps = info.bumps.to_vec();
        Ok(())
    }

    fn write(&mut self, s: &Sample) -> io::Result<()> {
        if !s.grains_logged {
            return Ok(());
        }
        let f = s.frame;
        let step = (f.t / self.dt).round() as u64;
        let plate_v = self.amplitude * self.omega * (self.omega * f.t).cos();
        let frame = frame_of(
            step,
            &f.positions,
            &f.velocities,
            &f.radii,
            &self.bumps,
            f.plate_x,
            plate_v,
            &self.domain,
        );
        let path = self
            .dir
            .join(format!("{}.{:06}.dump", self.name, s.frame_index));
        self.files
            .push(AtomicFile::write_all(&path, frame.to_text().as_bytes())?);
        Ok(())
    }

    fn checkpoint(&mut self) -> io::Result<Vec<u8>> {
        // Every dump is written whole (AtomicFile) when its frame is: nothing to flush.
        bincode::serialize(&self.files).map_err(io::Error::other)
    }

    fn resume(&mut self, info: &RunInfo, state: &[u8]) -> io::Result<()> {
        let files: Vec<PathBuf> =
            bincode::deserialize(state).map_err(|e| super::bad_state("the LAMMPS dumps", e))?;
        if let Some(missing) = files.iter().find(|f| !f.is_file()) {
            return Err(super::changed_output(missing, "is missing"));
        }
        self.setup(info)?;
        self.files = files;
        Ok(())
    }

    /// The dumps written so far stay where they are (one file a frame); the carried run writes
    /// the next ones in its own folder.
    fn carry(&self, _state: &[u8]) -> io::Result<Vec<u8>> {
        bincode::serialize(&Vec::<PathBuf>::new()).map_err(io::Error::other)
    }

    fn finish(&mut self) -> io::Result<Vec<PathBuf>> {
        Ok(if self.files.is_empty() {
            vec![]
        } else {
            vec![self.dir.clone()]
        })
    }
}
