//! Files written under a temporary name and renamed into place only when complete, so a user's
//! earlier file is never replaced by a partial one.

use std::fs::File;
use std::io::{self, BufWriter, Write};
use std::path::{Path, PathBuf};

/// A file being written at `<path>.partial`, renamed to `<path>` by `commit`.
pub struct AtomicFile {
    tmp: PathBuf,
    path: PathBuf,
}

impl AtomicFile {
    pub fn create(path: &Path) -> io::Result<(AtomicFile, File)> {
        let mut tmp = path.as_os_str().to_owned();
        tmp.push(".partial");
        let tmp = PathBuf::from(tmp);
        let file = File::create(&tmp)?;
        Ok((
            AtomicFile {
                tmp,
                path: path.to_path_buf(),
            },
            file,
        ))
    }

    /// Moves the finished file into place.
    pub fn commit(self) -> io::Result<PathBuf> {
        std::fs::rename(&self.tmp, &self.path)?;
        Ok(self.path)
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
