//! Files written under a temporary name and renamed into place only when complete, so a user's
//! earlier file is never replaced by a partial one.

use std::fs::File;
use std::io::{self, BufWriter, Write};
use std::path::{Path, PathBuf};

/// A file being written at `<path>.partial`, renamed to `<path>` by `commit`. Dropped without
/// `commit` (an error ended the writing), the partial file is removed. A killed process leaves
/// it (`grainspread recover` reads what a killed run's `.mcap.partial` holds).
pub struct AtomicFile {
    tmp: PathBuf,
    path: PathBuf,
    committed: bool,
}

impl Drop for AtomicFile {
    fn drop(&mut self) {
        if !self.committed {
            let _ = std::fs::remove_file(&self.tmp);
        }
    }
}

impl AtomicFile {
    pub fn create(path: &Path) -> io::Result<(AtomicFile, File)> {
        Self::create_with_suffix(path, ".partial")
    }

    /// As `create`, the temporary file at `<path><suffix>`.
    pub fn create_with_suffix(path: &Path, suffix: &str) -> io::Result<(AtomicFile, File)> {
        let mut tmp = path.as_os_str().to_owned();
        tmp.push(suffix);
        let tmp = PathBuf::from(tmp);
        let file = File::create(&tmp)?;
        Ok((
            AtomicFile {
                tmp,
                path: path.to_path_buf(),
                committed: false,
            },
            file,
        ))
    }

    /// Moves the finished file into place.
    pub fn commit(mut self) -> io::Result<PathBuf> {
        std::fs::rename(&self.tmp, &self.path)?;
        self.committed = true;
        Ok(self.path.clone())
    }

    /// The temporary path being written.
    pub fn partial_path(&self) -> &Path {
        &self.tmp
    }

    /// Goes on writing a file that a stopped run wrote through `AtomicFile`: the first of
    /// `<path>.resume` (a resume that was itself stopped), `<path>.partial` (a killed run) and
    /// `<path>` (a run that stopped cleanly) whose bytes `accept` takes. A `.partial` source is
    /// first moved to `<path>.resume`, so that the new `<path>.partial` can be written while
    /// nothing is lost; `ResumedFrom::done` removes it once the new file holds its content.
    /// None when no candidate is accepted (the files were moved or changed).
    pub fn resume_source(
        path: &Path,
        accept: impl Fn(&[u8]) -> bool,
    ) -> io::Result<Option<(Vec<u8>, ResumedFrom)>> {
        let Some((candidate, bytes)) = Self::find_source(path, accept) else {
            return Ok(None);
        };
        let resume = Self::with_suffix(path, ".resume");
        let moved = candidate.extension().is_some_and(|e| e == "partial");
        if moved {
            std::fs::rename(&candidate, &resume)?;
        }
        let temporary = moved || candidate == resume;
        Ok(Some((
            bytes,
            ResumedFrom {
                temporary: temporary.then_some(resume),
            },
        )))
    }

    /// `path` with `suffix` appended to its name.
    fn with_suffix(path: &Path, suffix: &str) -> PathBuf {
        let mut p = path.as_os_str().to_owned();
        p.push(suffix);
        PathBuf::from(p)
    }

    /// The first of the candidates of `resume_source` whose bytes `accept` takes, and its bytes,
    /// touching nothing (a relay reads a stopped run's files so).
    pub fn find_source(path: &Path, accept: impl Fn(&[u8]) -> bool) -> Option<(PathBuf, Vec<u8>)> {
        [
            Self::with_suffix(path, ".resume"),
            Self::with_suffix(path, ".partial"),
            path.to_path_buf(),
        ]
        .into_iter()
        .find_map(|c| std::fs::read(&c).ok().filter(|b| accept(b)).map(|b| (c, b)))
    }

    /// Writes `bytes` to `path` atomically.
    pub fn write_all(path: &Path, bytes: &[u8]) -> io::Result<PathBuf> {
        let (a, f) = AtomicFile::create(path)?;
        let mut w = BufWriter::new(f);
        w.write_all(bytes)?;
        w.into_inner().map_err(|e| e.into_error())?.sync_all()?;
        a.commit()
    }
}

/// Where a resumed file's earlier content came from (see `AtomicFile::resume_source`).
pub struct ResumedFrom {
    temporary: Option<PathBuf>,
}

impl ResumedFrom {
    /// The new partial file holds the earlier content (written and synced): drops the
    /// temporary copy.
    pub fn done(self) -> io::Result<()> {
        match self.temporary {
            Some(p) => std::fs::remove_file(p),
            None => Ok(()),
        }
    }
}
