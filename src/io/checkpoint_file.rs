//! The checkpoint file: what `run` and `prepare` leave to go on from (LAMMPS' restart file).
//!
//! Layout (all integers little-endian):
//! - the magic line `GRAINSPREAD CHECKPOINT\n` (23 bytes);
//! - the format version, u32;
//! - the header's length, u64, then the header: JSON ([`Header`]: what run, which scenario,
//!   which build, how far), readable with `head -c 4096`;
//! - the payload's length, u64, then the payload: zstd-compressed bincode of the state (rapier's
//!   whole world and ours, see `pipeline::checkpoint`);
//! - the FNV-1a 64 digest of the payload, u64.
//!
//! Written at `<path>.partial` and renamed over `<path>` once complete, so the previous
//! checkpoint stays until the new one is whole. A file that is not a checkpoint, of another
//! format version, truncated or corrupted is refused with a [`CheckpointError`] naming it.

use serde::{Deserialize, Serialize};
use std::io;
use std::path::{Path, PathBuf};

/// The file's first bytes.
pub const MAGIC: &[u8] = b"GRAINSPREAD CHECKPOINT\n";
/// The format version this build reads and writes.
pub const FORMAT_VERSION: u32 = 1;
/// zstd level of the payload (fast; the state compresses about 3x).
const ZSTD_LEVEL: i32 = 1;

/// What the checkpoint is of, readable without decoding the state.
#[derive(Debug, Clone, Serialize, Deserialize, PartialEq)]
pub struct Header {
    /// `run` or `prepare`.
    pub kind: String,
    /// The scenario's name and its resolved RON (defaults filled in).
    pub scenario_name: String,
    pub scenario_ron: String,
    /// The scenario as the user wrote it (the MCAP log's attachment).
    pub source_ron: String,
    /// FNV-1a 64 of the executable that wrote it, hex (see `pipeline::checkpoint::build_id`).
    pub build_id: String,
    pub grainspread_version: String,
    /// Driven steps done and the time t reached, in sqrt(d/g), and t / T.
    pub steps: u64,
    pub t: f64,
    pub periods_done: f64,
    /// The preparation's stage and the step within it (`prepare` only).
    #[serde(default)]
    pub stage: Option<String>,
    /// Where the run's outputs are (the folder it was started with), or the heap file a
    /// preparation writes.
    pub out_dir: PathBuf,
    /// Grains in the scene.
    pub n_grains: usize,
    /// Wall seconds of the run so far, over all its chunks.
    pub wall_s: f64,
    /// The world's contacts were rebuilt (a relay's unpack, `pipeline::prepare::relay`) and
    /// have not been stepped yet: the next step takes a slowly closing contact as a lasting one
    /// (`ContactHooks::contacts_rebuilt`).
    #[serde(default)]
    pub contacts_rebuilt: bool,
}

/// Why a checkpoint cannot be read.
#[derive(Debug, thiserror::Error)]
pub enum CheckpointError {
    #[error("cannot read the checkpoint {}: {error}", path.display())]
    Io { path: PathBuf, error: io::Error },
    #[error("{} is not a grainspread checkpoint (its first bytes are not `GRAINSPREAD CHECKPOINT`)", path.display())]
    NotACheckpoint { path: PathBuf },
    #[error("{} is a checkpoint of format version {found}; this build reads version {FORMAT_VERSION}", path.display())]
    OtherFormat { path: PathBuf, found: u32 },
    #[error("{} is truncated: {what}", path.display())]
    Truncated { path: PathBuf, what: String },
    #[error("{} is corrupted: {what}", path.display())]
    Corrupted { path: PathBuf, what: String },
}

fn fnv1a64(bytes: &[u8]) -> u64 {
    let mut h: u64 = 0xcbf2_9ce4_8422_2325;
    for b in bytes {
        h ^= *b as u64;
        h = h.wrapping_mul(0x100_0000_01b3);
    }
    h
}

/// What writing a checkpoint took.
#[derive(Debug, Clone, Copy)]
pub struct Written {
    /// Size of the file, in bytes.
    pub bytes: u64,
    /// Size of the uncompressed state, in bytes.
    pub raw_bytes: u64,
    /// Wall seconds to encode, compress and write it.
    pub seconds: f64,
}

/// Writes `state` with `header` to `path` (via `<path>.partial`, synced, then renamed).
pub fn write<S: Serialize>(path: &Path, header: &Header, state: &S) -> io::Result<Written> {
    write_with_level(path, header, state, ZSTD_LEVEL)
}

/// [`write`] at zstd level `level` (1 fast, 19 small: a relay, `pipeline::prepare::relay`).
pub fn write_with_level<S: Serialize>(
    path: &Path,
    header: &Header,
    state: &S,
    level: i32,
) -> io::Result<Written> {
    let t0 = std::time::Instant::now();
    let raw = bincode::serialize(state).map_err(io::Error::other)?;
    let payload = zstd::bulk::compress(&raw, level)?;
    let bytes = layout(header, &payload)?;
    crate::io::atomic_file::AtomicFile::write_all(path, &bytes)?;
    Ok(Written {
        bytes: bytes.len() as u64,
        raw_bytes: raw.len() as u64,
        seconds: t0.elapsed().as_secs_f64(),
    })
}

/// The file's bytes: magic, version, header, payload, digest.
fn layout(header: &Header, payload: &[u8]) -> io::Result<Vec<u8>> {
    let head = serde_json::to_vec_pretty(header).map_err(io::Error::other)?;
    let mut bytes = Vec::with_capacity(payload.len() + head.len() + 64);
    bytes.extend_from_slice(MAGIC);
    bytes.extend_from_slice(&FORMAT_VERSION.to_le_bytes());
    bytes.extend_from_slice(&(head.len() as u64).to_le_bytes());
    bytes.extend_from_slice(&head);
    bytes.extend_from_slice(&(payload.len() as u64).to_le_bytes());
    bytes.extend_from_slice(payload);
    bytes.extend_from_slice(&fnv1a64(payload).to_le_bytes());
    Ok(bytes)
}

/// A checkpoint read back: its header and its still-compressed state.
pub struct Checkpoint {
    pub path: PathBuf,
    pub header: Header,
    payload: Vec<u8>,
}

impl Checkpoint {
    /// Decodes the state.
    pub fn state<S: serde::de::DeserializeOwned>(&self) -> Result<S, CheckpointError> {
        let corrupted = |what: String| CheckpointError::Corrupted {
            path: self.path.clone(),
            what,
        };
        let raw = zstd::stream::decode_all(&self.payload[..])
            .map_err(|e| corrupted(format!("its state does not decompress ({e})")))?;
        bincode::deserialize(&raw)
            .map_err(|e| corrupted(format!("its state does not decode ({e})")))
    }
}

fn take<'a>(
    bytes: &mut &'a [u8],
    n: usize,
    path: &Path,
    what: &str,
) -> Result<&'a [u8], CheckpointError> {
    if bytes.len() < n {
        return Err(CheckpointError::Truncated {
            path: path.to_path_buf(),
            what: format!("it ends inside its {what}"),
        });
    }
    let (a, b) = bytes.split_at(n);
    *bytes = b;
    Ok(a)
}

fn u64_of(b: &[u8]) -> u64 {
    u64::from_le_bytes(b.try_into().unwrap_or([0; 8]))
}

/// Reads only the header (cheap: the state is not decoded).
pub fn read(path: &Path) -> Result<Checkpoint, CheckpointError> {
    let bytes = std::fs::read(path).map_err(|error| CheckpointError::Io {
        path: path.to_path_buf(),
        error,
    })?;
    let p = path;
    let mut rest = &bytes[..];
    if !rest.starts_with(MAGIC) {
        return Err(CheckpointError::NotACheckpoint {
            path: p.to_path_buf(),
        });
    }
    take(&mut rest, MAGIC.len(), p, "magic")?;
    let version = u32::from_le_bytes(
        take(&mut rest, 4, p, "format version")?
            .try_into()
            .unwrap_or([0; 4]),
    );
    if version != FORMAT_VERSION {
        return Err(CheckpointError::OtherFormat {
            path: p.to_path_buf(),
            found: version,
        });
    }
    let n = u64_of(take(&mut rest, 8, p, "header length")?) as usize;
    let head = take(&mut rest, n, p, "header")?;
    let header: Header = serde_json::from_slice(head).map_err(|e| CheckpointError::Corrupted {
        path: p.to_path_buf(),
        what: format!("its header is not valid ({e})"),
    })?;
    let n = u64_of(take(&mut rest, 8, p, "state length")?) as usize;
    let payload = take(&mut rest, n, p, "state")?.to_vec();
    let digest = u64_of(take(&mut rest, 8, p, "digest")?);
    if digest != fnv1a64(&payload) {
        return Err(CheckpointError::Corrupted {
            path: p.to_path_buf(),
            what: "its state does not match its digest".to_string(),
        });
    }
    if !rest.is_empty() {
        return Err(CheckpointError::Corrupted {
            path: p.to_path_buf(),
            what: format!("{} bytes follow its end", rest.len()),
        });
    }
    Ok(Checkpoint {
        path: p.to_path_buf(),
        header,
        payload,
    })
}

/// Writes the checkpoint at `path` again with another header and the same state (for tools
/// and tests: e.g. what another build would have written).
pub fn rewrite_header(path: &Path, header: &Header) -> Result<(), CheckpointError> {
    let c = read(path)?;
    let io = |error: io::Error| CheckpointError::Io {
        path: path.to_path_buf(),
        error,
    };
    let bytes = layout(header, &c.payload).map_err(io)?;
    crate::io::atomic_file::AtomicFile::write_all(path, &bytes).map_err(io)?;
    Ok(())
}
