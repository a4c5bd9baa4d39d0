//! `<name>.timeseries.csv`: t, t/T, H, W, kinetic energy per grain, plate position, per sample.

use super::atomic_file::AtomicFile;
use super::{Output, RunInfo, Sample};
use std::fs::File;
use std::io::{self, BufWriter, Write};
use std::path::PathBuf;

pub struct TimeseriesCsv {
    path: PathBuf,
    period: f64,
    file: Option<(AtomicFile, BufWriter<File>)>,
}

impl TimeseriesCsv {
    pub fn new(path: PathBuf) -> TimeseriesCsv {
        TimeseriesCsv {
            path,
            period: 1.0,
            file: None,
        }
    }
}

impl Output for TimeseriesCsv {
    fn setup(&mut self, info: &RunInfo) -> io::Result<()> {
        self.period = info.derived.period;
        let (a, f) = AtomicFile::create(&self.path)?;
        let mut w = BufWriter::new(f);
        writeln!(w, "t,t_over_T,H,W,ke_per_grain,plate_x")?;
        self.file = Some((a, w));
        Ok(())
    }

    fn write(&mut self, s: &Sample) -> io::Result<()> {
        if let Some((_, w)) = self.file.as_mut() {
            let t = s.frame.t;
            writeln!(
                w,
                "{t:.6},{:.6},{:.6},{:.6},{:.8e},{:.6}",
                t / self.period,
                s.profile.height,
                s.profile.width,
                s.ke_per_grain,
                s.frame.plate_x
            )?;
        }
        Ok(())
    }

    fn finish(&mut self) -> io::Result<Vec<PathBuf>> {
        match self.file.take() {
            Some((a, w)) => {
                w.into_inner().map_err(|e| e.into_error())?.sync_all()?;
                Ok(vec![a.commit()?])
            }
            None => Ok(vec![]),
        }
    }
}
