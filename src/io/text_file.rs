//! Reading a text file whole, plain or gzipped (a name ending in `.gz`): the shipped references
//! and heaps are gzipped, the runs' own files are not.

use std::io::{self, Read as _};
use std::path::Path;

/// The text of `path`; a name ending in `.gz` is read through gzip.
pub fn read_text(path: &Path) -> io::Result<String> {
    if path.extension().is_some_and(|x| x == "gz") {
        let mut s = String::new();
        flate2::read::GzDecoder::new(std::fs::File::open(path)?).read_to_string(&mut s)?;
        Ok(s)
    } else {
        std::fs::read_to_string(path)
    }
}
