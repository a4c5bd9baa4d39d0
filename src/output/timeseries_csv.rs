//! `<name>.timeseries.csv`: t, t/T, H, W, kinetic energy per grain, plate position, per sample.

use super::{Output, RunInfo, Sample};
use crate::io::atomic_file::AtomicFile;
use serde::{Deserialize, Serialize};
use std::fs::File;
use std::io::{self, BufWriter, Write};
use std::path::PathBuf;

const HEADER: &str = "t,t_over_T,H,W,ke_per_grain,plate_x\n";

pub struct TimeseriesCsv {
    path: PathBuf,
    period: f64,
    file: Option<(AtomicFile, BufWriter<File>)>,
    /// Bytes written and their FNV-1a 64 digest (a checkpoint's check that the file is ours).
    written: Written,
}

/// What a checkpoint keeps: how much of the file was written, and its digest.
#[derive(Debug, Clone, Copy, Default, Serialize, Deserialize)]
struct Written {
    bytes: u64,
    digest: u64,
}

impl Written {
    fn new() -> Written {
        Written {
            bytes: 0,
            digest: 0xcbf2_9ce4_8422_2325,
        }
    }

    /// Whether `b` begins with the bytes this counts.
    fn begins(&self, b: &[u8]) -> bool {
        let n = self.bytes as usize;
        let mut w = Written::new();
        b.len() >= n && {
            w.add(&b[..n]);
            w.digest == self.digest
        }
    }

    fn add(&mut self, b: &[u8]) {
        for x in b {
            self.digest ^= *x as u64;
            self.digest = self.digest.wrapping_mul(0x100_0000_01b3);
        }
        self.bytes += b.len() as u64;
    }
}

impl TimeseriesCsv {
    pub fn new(path: PathBuf) -> TimeseriesCsv {
        TimeseriesCsv {
            path,
            period: 1.0,
            file: None,
            written: Written::new(),
        }
    }

    fn put(&mut self, text: &str) -> io::Result<()> {
        if let Some((_, w)) = self.file.as_mut() {
            w.write_all(text.as_bytes())?;
            self.written.add(text.as_bytes());
        }
        Ok(())
    }
}

impl Output for TimeseriesCsv {
    fn setup(&mut self, info: &RunInfo) -> io::Result<()> {
        self.period = info.derived.period;
        let (a, f) = AtomicFile::create(&self.path)?;
        self.file = Some((a, BufWriter::new(f)));
        self.written = Written::new();
        self.put(HEADER)
    }

    fn write(&mut self, s: &Sample) -> io::Result<()> {
        let t = s.frame.t;
        let line = format!(
            "{t:.6},{:.6},{:.6},{:.6},{:.8e},{:.6}\n",
            t / self.period,
            s.profile.height,
            s.profile.width,
            s.ke_per_grain,
            s.frame.plate_x
        );
        self.put(&line)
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

    fn checkpoint(&mut self) -> io::Result<Vec<u8>> {
        if let Some((_, w)) = self.file.as_mut() {
            w.flush()?;
            w.get_ref().sync_data()?;
        }
        bincode::serialize(&self.written).map_err(io::Error::other)
    }

    fn resume(&mut self, info: &RunInfo, state: &[u8]) -> io::Result<()> {
        self.period = info.derived.period;
        let want: Written =
            bincode::deserialize(state).map_err(|e| super::bad_state("the time series", e))?;
        let n = want.bytes as usize;
        let Some((bytes, from)) = AtomicFile::resume_source(&self.path, |b| want.begins(b))? else {
            return Err(super::changed_output(
                &self.path,
                &format!("does not begin with the {n} bytes the run had written"),
            ));
        };
        let (a, f) = AtomicFile::create(&self.path)?;
        let mut w = BufWriter::new(f);
        w.write_all(&bytes[..n])?;
        w.flush()?;
        w.get_ref().sync_data()?;
        from.done()?;
        self.file = Some((a, w));
        self.written = want;
        Ok(())
    }

    /// The share and the file's bytes so far (the series is a few hundred kB at most).
    fn carry(&self, state: &[u8]) -> io::Result<Vec<u8>> {
        let want: Written =
            bincode::deserialize(state).map_err(|e| super::bad_state("the time series", e))?;
        let Some((_, bytes)) = AtomicFile::find_source(&self.path, |b| want.begins(b)) else {
            return Err(super::changed_output(
                &self.path,
                &format!(
                    "does not begin with the {} bytes the run had written",
                    want.bytes
                ),
            ));
        };
        bincode::serialize(&(want, &bytes[..want.bytes as usize])).map_err(io::Error::other)
    }

    /// Writes the carried bytes as the file a stopped run leaves (`relay unpack` has checked
    /// that it may).
    fn uncarry(&self, carried: &[u8]) -> io::Result<Vec<u8>> {
        let (want, bytes): (Written, Vec<u8>) =
            bincode::deserialize(carried).map_err(|e| super::bad_state("the time series", e))?;
        AtomicFile::write_all(&self.path, &bytes)?;
        bincode::serialize(&want).map_err(io::Error::other)
    }
}
