//! Opening a grainspread MCAP log for reading (`analyze`, `export`), with one clear error for a
//! file that is missing, is not MCAP, or was cut short (a killed run); and `recover`, which
//! rewrites what a cut-short log holds into a complete one.

use super::atomic_file::AtomicFile;
use std::collections::HashMap;
use std::fmt;
use std::io::BufWriter;
use std::path::{Path, PathBuf};

/// The MCAP magic bytes that start and end every MCAP file.
pub const MAGIC: &[u8; 8] = b"\x89MCAP0\r\n";

/// A complete MCAP log, read into memory, with its summary section.
pub struct McapFile {
    pub path: PathBuf,
    pub bytes: Vec<u8>,
    pub summary: mcap::Summary,
}

impl McapFile {
    /// Every message, in file order.
    pub fn messages(&self) -> impl Iterator<Item = mcap::McapResult<mcap::Message<'static>>> + '_ {
        mcap::MessageStream::new(&self.bytes)
            .expect("open_mcap checked the magic")
            .into_iter()
    }
}

/// Why a log cannot be read. The CLI prints it and exits with code 2.
#[derive(Debug)]
pub enum McapError {
    /// The file cannot be read at all.
    Io {
        path: PathBuf,
        error: std::io::Error,
    },
    /// The file does not start with the MCAP magic.
    NotMcap {
        path: PathBuf,
        len: u64,
        start: Vec<u8>,
    },
    /// The file starts as MCAP but has no complete end (footer / summary): a run that was killed
    /// or a copy cut short. `messages` are readable up to byte `readable_bytes`.
    Truncated {
        path: PathBuf,
        len: u64,
        messages: u64,
        readable_bytes: u64,
        detail: String,
    },
    /// The file is complete but a record in it is damaged.
    Corrupt { path: PathBuf, detail: String },
}

impl fmt::Display for McapError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            McapError::Io { path, error } => write!(f, "{}: cannot read: {error}", path.display()),
            McapError::NotMcap { path, len, start } => write!(
                f,
                "{}: not an MCAP file ({len} bytes, starts with {start:02x?}; an MCAP file starts with \
                 the magic {MAGIC:02x?})",
                path.display()
            ),
            McapError::Truncated { path, len, messages, readable_bytes, detail } => write!(
                f,
                "{}: truncated MCAP file ({len} bytes, no complete footer: {detail}); {messages} messages \
                 are readable up to byte {readable_bytes}. Recover them into a complete file with \
                 `grainspread recover {}`",
                path.display(),
                path.display()
            ),
            McapError::Corrupt { path, detail } => {
                write!(f, "{}: damaged MCAP file: {detail}", path.display())
            }
        }
    }
}

impl std::error::Error for McapError {}

/// Reads `path` as a complete MCAP log, or says exactly what is wrong with it.
pub fn open_mcap(path: &Path) -> Result<McapFile, McapError> {
    let bytes = std::fs::read(path).map_err(|error| McapError::Io {
        path: path.to_path_buf(),
        error,
    })?;
    check_bytes(path, bytes)
}

fn check_bytes(path: &Path, bytes: Vec<u8>) -> Result<McapFile, McapError> {
    let p = path.to_path_buf();
    if !bytes.starts_with(MAGIC) {
        return Err(McapError::NotMcap {
            path: p,
            len: bytes.len() as u64,
            start: bytes.iter().take(8).copied().collect(),
        });
    }
    if !bytes.ends_with(MAGIC) || bytes.len() < 2 * MAGIC.len() + 29 {
        let (messages, readable_bytes, _) = scan(&bytes);
        return Err(McapError::Truncated {
            path: p,
            len: bytes.len() as u64,
            messages,
            readable_bytes,
            detail: "the file does not end with the MCAP magic".into(),
        });
    }
    let summary = match mcap::Summary::read(&bytes) {
        Ok(Some(s)) => s,
        Ok(None) => {
            return Err(McapError::Corrupt {
                path: p,
                detail: "no summary section (grainspread always writes one)".into(),
            })
        }
        Err(e) => {
            return Err(McapError::Corrupt {
                path: p,
                detail: format!("the summary cannot be read: {e}"),
            })
        }
    };
    // Every record must parse, to the end.
    if let Err(e) = mcap::MessageStream::new(&bytes)
        .map_err(|e| e.to_string())
        .and_then(|s| {
            s.map(|m| m.map(|_| ()))
                .collect::<Result<(), _>>()
                .map_err(|e| e.to_string())
        })
    {
        return Err(McapError::Corrupt { path: p, detail: e });
    }
    Ok(McapFile {
        path: p,
        bytes,
        summary,
    })
}

/// Messages readable from the start of a (possibly cut) file, the end of the last complete
/// record holding them, and the first error.
fn scan(bytes: &[u8]) -> (u64, u64, Option<String>) {
    let opts = mcap::read::Options::IgnoreEndMagic.into();
    let Ok(reader) = mcap::read::LinearReader::new_with_options(bytes, opts) else {
        return (0, 0, Some("no MCAP header".into()));
    };
    let (mut n, mut end) = (0u64, MAGIC.len() as u64);
    let mut pos = MAGIC.len() as u64;
    for rec in reader {
        match rec {
            Ok(r) => {
                pos += record_len(&r);
                match &r {
                    mcap::records::Record::Message { .. } => n += 1,
                    mcap::records::Record::Chunk { header, .. } => n += count_chunk(header, &r),
                    _ => {}
                }
                end = pos;
            }
            Err(e) => return (n, end, Some(e.to_string())),
        }
    }
    (n, end, None)
}

fn count_chunk(header: &mcap::records::ChunkHeader, r: &mcap::records::Record) -> u64 {
    let mcap::records::Record::Chunk { data, .. } = r else {
        return 0;
    };
    match mcap::read::ChunkReader::new(header.clone(), data) {
        Ok(c) => c
            .filter(|x| matches!(x, Ok(mcap::records::Record::Message { .. })))
            .count() as u64,
        Err(_) => 0,
    }
}

/// Serialised length of a record (opcode + length + body), for byte offsets.
fn record_len(r: &mcap::records::Record) -> u64 {
    use mcap::records::Record::*;
    let body = match r {
        Chunk { header, .. } => {
            8 + 8 + 8 + 4 + 4 + header.compression.len() as u64 + 8 + header.compressed_size
        }
        _ => 0,
    };
    9 + body
}

/// What `recover` did.
#[derive(Debug, Clone, PartialEq)]
pub struct Recovered {
    pub output: PathBuf,
    pub messages: u64,
    pub attachments: u64,
    pub metadata: u64,
    /// Why reading stopped (None: the file ended cleanly).
    pub stopped: Option<String>,
}

/// Rewrites every record readable from `input` (a complete or cut-short MCAP file, e.g. the
/// `<name>.mcap.partial` left by a killed run) into a complete MCAP file at `output`
/// (temporary file, then rename). Messages keep their channels, schemas, times and bytes.
pub fn recover(input: &Path, output: &Path) -> Result<Recovered, McapError> {
    let bytes = std::fs::read(input).map_err(|error| McapError::Io {
        path: input.to_path_buf(),
        error,
    })?;
    if !bytes.starts_with(MAGIC) {
        return Err(McapError::NotMcap {
            path: input.to_path_buf(),
            len: bytes.len() as u64,
            start: bytes.iter().take(8).copied().collect(),
        });
    }
    let io = |error: std::io::Error| McapError::Io {
        path: output.to_path_buf(),
        error,
    };
    let mc = |e: mcap::McapError| McapError::Corrupt {
        path: output.to_path_buf(),
        detail: format!("while writing: {e}"),
    };
    // Not `<output>.partial`: that may be the input itself.
    let (atomic, file) = AtomicFile::create_with_suffix(output, ".recovering").map_err(io)?;
    let mut w = mcap::WriteOptions::new()
        .compression(Some(mcap::Compression::Zstd))
        .profile("")
        .create(BufWriter::new(file))
        .map_err(mc)?;
    let opts = mcap::read::Options::IgnoreEndMagic.into();
    let reader = mcap::read::ChunkFlattener::new_with_options(&bytes, opts).map_err(|e| {
        McapError::Corrupt {
            path: input.to_path_buf(),
            detail: e.to_string(),
        }
    })?;
    let mut schemas: HashMap<u16, u16> = HashMap::new();
    let mut channels: HashMap<u16, u16> = HashMap::new();
    let mut out = Recovered {
        output: output.to_path_buf(),
        messages: 0,
        attachments: 0,
        metadata: 0,
        stopped: None,
    };
    use mcap::records::Record;
    for rec in reader {
        let rec = match rec {
            Ok(r) => r,
            Err(e) => {
                out.stopped = Some(e.to_string());
                break;
            }
        };
        match rec {
            Record::Schema { header, data } => {
                let id = w
                    .add_schema(&header.name, &header.encoding, &data)
                    .map_err(mc)?;
                schemas.insert(header.id, id);
            }
            Record::Channel(c) => {
                let schema = if c.schema_id == 0 {
                    0
                } else {
                    match schemas.get(&c.schema_id) {
                        Some(&s) => s,
                        None => continue,
                    }
                };
                let id = w
                    .add_channel(schema, &c.topic, &c.message_encoding, &c.metadata)
                    .map_err(mc)?;
                channels.insert(c.id, id);
            }
            Record::Message { header, data } => {
                if let Some(&ch) = channels.get(&header.channel_id) {
                    let h = mcap::records::MessageHeader {
                        channel_id: ch,
                        ..header
                    };
                    w.write_to_known_channel(&h, &data).map_err(mc)?;
                    out.messages += 1;
                }
            }
            Record::Attachment { header, data, .. } => {
                w.attach(&mcap::Attachment {
                    log_time: header.log_time,
                    create_time: header.create_time,
                    name: header.name,
                    media_type: header.media_type,
                    data,
                })
                .map_err(mc)?;
                out.attachments += 1;
            }
            Record::Metadata(m) => {
                w.write_metadata(&m).map_err(mc)?;
                out.metadata += 1;
            }
            Record::DataEnd(_) => break,
            _ => {}
        }
    }
    w.finish().map_err(mc)?;
    let buf = w.into_inner();
    buf.into_inner()
        .map_err(|e| io(e.into_error()))?
        .sync_all()
        .map_err(io)?;
    atomic.commit().map_err(io)?;
    Ok(out)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn not_mcap_and_truncated_and_missing_are_told_apart() {
        let dir = std::env::temp_dir().join(format!("gs-mcapcheck-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let txt = dir.join("a.mcap");
        std::fs::write(&txt, b"hello, not a log").unwrap();
        let e = open_mcap(&txt).err().unwrap();
        assert!(matches!(e, McapError::NotMcap { .. }), "{e}");
        assert!(e.to_string().contains("not an MCAP file"), "{e}");
        let cut = dir.join("b.mcap");
        std::fs::write(&cut, MAGIC).unwrap();
        let e = open_mcap(&cut).err().unwrap();
        assert!(matches!(e, McapError::Truncated { messages: 0, .. }), "{e}");
        let e = open_mcap(&dir.join("none.mcap")).err().unwrap();
        assert!(matches!(e, McapError::Io { .. }), "{e}");
        std::fs::remove_dir_all(&dir).unwrap();
    }
}
