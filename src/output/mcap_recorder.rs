//! `<name>.mcap`: the run's log, written with the `foxglove` crate over `mcap` (zstd chunks).
//!
//! Channels (log time = simulated time t, 1 time unit = 1 s):
//! - `/grains`  foxglove.PointCloud, every `grains_every_frames` frames: x, y, z, radius, vx, vy,
//!   vz, wx, wy, wz as f32, lab frame (w the spin, in sqrt(g/d)).
//! - `/plate`   foxglove.PoseInFrame, every sample: the plate's pose (x = a sin(w t)).
//! - `/metrics` JSON (`grainspread.Metrics`), every sample: t, t/T, H, W, kinetic energy per grain,
//!   and the plate's mean force on the grains over the interval since the previous sample.
//! - `/scene`   foxglove.SceneUpdate, every `scene_every_frames` frames: grains and plate bumps as
//!   spheres with their true radii, for 3D panels.
//!
//! The resolved scenario is stored as metadata `scenario` and as the attachment `scenario.ron`.

use super::{Output, RunInfo, Sample};
use crate::geometry::Sphere;
use crate::io::atomic_file::AtomicFile;
use foxglove::messages::{
    packed_element_field::NumericType, Color, PackedElementField, PointCloud, Pose, PoseInFrame,
    Quaternion, SceneEntity, SceneUpdate, SpherePrimitive, Timestamp, Vector3,
};
use foxglove::{
    Context, Encode, McapAttachment, McapCompression, McapWriteOptions, McapWriterHandle,
    RawChannel,
};
use serde::{Deserialize, Serialize};
use std::borrow::Cow;
use std::collections::BTreeMap;
use std::fs::File;
use std::io::{self, BufWriter};
use std::path::PathBuf;
use std::sync::Arc;

pub use crate::io::mcap_reader::{GRAINS_TOPIC, METRICS_TOPIC, PLATE_TOPIC, SCENE_TOPIC};
/// Bytes per point in `/grains`: ten f32 fields.
pub const POINT_STRIDE: u32 = 40;
/// Field names of `/grains`, in order.
pub const POINT_FIELDS: [&str; 10] = ["x", "y", "z", "radius", "vx", "vy", "vz", "wx", "wy", "wz"];

const METRICS_SCHEMA: &str = r#"{"type":"object","title":"grainspread.Metrics","properties":{
"t":{"type":"number","description":"time since the drive started, sqrt(d/g)"},
"t_over_T":{"type":"number","description":"t in periods"},
"H":{"type":"number","description":"heap height, d"},
"W":{"type":"number","description":"contact width, d"},
"ke_per_grain":{"type":"number","description":"kinetic energy per grain, m g d"},
"plate_x":{"type":"number","description":"plate position, d"},
"basal_fx":{"type":["number","null"],"description":"mean plate force on the grains in x since the last sample, m g"},
"basal_abs_fx":{"type":["number","null"],"description":"mean of its magnitude (per step), m g"},
"basal_fz":{"type":["number","null"],"description":"mean plate force in z (normal load), m g"},
"basal_duration":{"type":["number","null"],"description":"length of that interval, sqrt(d/g)"},
"above_fx":{"type":["number","null"],"description":"mean force in x on the grains above the friction cut plane (analysis.friction_cut), m g"},
"above_abs_fx":{"type":["number","null"],"description":"mean of its magnitude (per step), m g"},
"above_fz":{"type":["number","null"],"description":"mean force in z on them (their weight, on average), m g"}}}"#;

struct Open {
    /// Channels and writer hold only weak references to their context: keep it alive.
    _ctx: Arc<Context>,
    atomic: AtomicFile,
    writer: McapWriterHandle<BufWriter<File>>,
    /// The channels, in `TOPICS` order.
    channels: Vec<Arc<RawChannel>>,
}

/// The metadata record of a log begun again by a run relay.
pub const RELAY_METADATA: &str = "relay";

/// The topics, in the order of `Open::channels` (a message's topic index in a checkpoint).
const TOPICS: [&str; 4] = [GRAINS_TOPIC, PLATE_TOPIC, METRICS_TOPIC, SCENE_TOPIC];

/// What a checkpoint keeps of the log (see `Output::checkpoint`): the file up to the last flush
/// is on disk in whole chunks; the messages since are kept here, so that a resumed run writes
/// the same messages and the same chunks as one that was never stopped.
#[derive(Debug, Clone, Default, Serialize, Deserialize)]
struct Logged {
    /// Messages on disk at the last flush, and the FNV-1a 64 digest of them (topic index, log
    /// time, data).
    flushed: u64,
    flushed_digest: u64,
    /// The message counts after which the log was flushed (chunk boundaries).
    flushes: Vec<u64>,
    /// The messages since the last flush: topic index, log time (ns), encoded data.
    pending: Vec<(u8, u64, Vec<u8>)>,
    digest: u64,
    /// The log was begun again by a run relay (`pipeline::run_relay`): its messages before the
    /// pending ones stayed on the machine that wrote them. Written as the metadata `relay`.
    relayed: bool,
}

const FNV0: u64 = 0xcbf2_9ce4_8422_2325;

fn digest_of(mut h: u64, topic: u8, ns: u64, data: &[u8]) -> u64 {
    for b in [topic].iter().chain(ns.to_le_bytes().iter()).chain(data) {
        h ^= *b as u64;
        h = h.wrapping_mul(0x100_0000_01b3);
    }
    h
}

/// The MCAP observer.
pub struct McapRecorder {
    path: PathBuf,
    period: f64,
    scene_every: u64,
    flush_every: u64,
    bumps: Vec<Sphere>,
    open: Option<Open>,
    logged: Logged,
}

impl McapRecorder {
    pub fn new(path: PathBuf) -> McapRecorder {
        McapRecorder {
            path,
            period: 1.0,
            scene_every: 10,
            flush_every: 8,
            bumps: Vec::new(),
            open: None,
            logged: Logged {
                flushed_digest: FNV0,
                digest: FNV0,
                ..Default::default()
            },
        }
    }
}

fn stamp(t: f64) -> (u64, Timestamp) {
    let ns = (t.max(0.0) * 1e9).round() as u64;
    (
        ns,
        Timestamp::new((ns / 1_000_000_000) as u32, (ns % 1_000_000_000) as u32),
    )
}

fn vec3(x: f64, y: f64, z: f64) -> Option<Vector3> {
    Some(Vector3 { x, y, z })
}

fn pose(x: f64, y: f64, z: f64) -> Option<Pose> {
    Some(Pose {
        position: vec3(x, y, z),
        orientation: Some(Quaternion {
            x: 0.0,
            y: 0.0,
            z: 0.0,
            w: 1.0,
        }),
    })
}

fn sphere(x: f64, y: f64, z: f64, r: f64, color: Color) -> SpherePrimitive {
    SpherePrimitive {
        pose: pose(x, y, z),
        size: vec3(2.0 * r, 2.0 * r, 2.0 * r),
        color: Some(color),
    }
}

/// Encodes grains as the `/grains` point-cloud payload (little-endian f32, POINT_STRIDE bytes each).
pub fn point_data(
    positions: &[[f32; 3]],
    radii: &[f32],
    velocities: &[[f32; 3]],
    spins: &[[f32; 3]],
) -> Vec<u8> {
    let mut data = Vec::with_capacity(positions.len() * POINT_STRIDE as usize);
    for i in 0..positions.len() {
        let (p, v, w) = (positions[i], velocities[i], spins[i]);
        for c in [
            p[0], p[1], p[2], radii[i], v[0], v[1], v[2], w[0], w[1], w[2],
        ] {
            data.extend_from_slice(&c.to_le_bytes());
        }
    }
    data
}

impl McapRecorder {
    /// Opens `<path>.partial` and writes the log's head: metadata and attachments.
    fn open(&mut self, info: &RunInfo) -> io::Result<()> {
        self.period = info.derived.period;
        self.scene_every = info.scenario.output.scene_every_frames as u64;
        self.flush_every = info.scenario.output.flush_every_samples.max(1) as u64;
        self.bumps = info.bumps.to_vec();
        let (atomic, file) = AtomicFile::create(&self.path)?;
        let ctx = Context::new();
        let options = McapWriteOptions::new()
            .compression(Some(McapCompression::Zstd))
            .profile("");
        let writer = ctx
            .mcap_writer_with_options(options)
            .create(BufWriter::new(file))
            .map_err(io::Error::other)?;
        let grains = ctx.channel_builder(GRAINS_TOPIC).build::<PointCloud>();
        let plate = ctx.channel_builder(PLATE_TOPIC).build::<PoseInFrame>();
        let scene = ctx.channel_builder(SCENE_TOPIC).build::<SceneUpdate>();
        let metrics = ctx
            .channel_builder(METRICS_TOPIC)
            .message_encoding("json")
            .schema(foxglove::Schema::new(
                "grainspread.Metrics",
                "jsonschema",
                METRICS_SCHEMA.as_bytes().to_vec(),
            ))
            .build_raw()
            .map_err(io::Error::other)?;
        let mut meta = BTreeMap::new();
        meta.insert("name".to_string(), info.scenario.name.clone());
        meta.insert("scenario_ron".to_string(), info.resolved_ron.to_string());
        meta.insert(
            "derived_json".to_string(),
            serde_json::to_string(info.derived).unwrap_or_default(),
        );
        meta.insert("n_grains".to_string(), info.n_grains.to_string());
        meta.insert(
            "grainspread_version".to_string(),
            env!("CARGO_PKG_VERSION").to_string(),
        );
        writer
            .write_metadata("scenario", meta)
            .map_err(io::Error::other)?;
        if self.logged.relayed {
            let note = BTreeMap::from([(
                "note".to_string(),
                "this log was begun again where a run relay carried the run to another machine: \
                 its first message is where the relay was packed; the messages before it are in \
                 the log the first machine wrote"
                    .to_string(),
            )]);
            writer
                .write_metadata(RELAY_METADATA, note)
                .map_err(io::Error::other)?;
        }
        for (name, text) in [
            ("scenario.ron", info.resolved_ron),
            ("scenario.source.ron", info.source_ron),
        ] {
            writer
                .attach(&McapAttachment {
                    log_time: 0,
                    create_time: 0,
                    name: name.to_string(),
                    media_type: "text/plain".to_string(),
                    data: Cow::Borrowed(text.as_bytes()),
                })
                .map_err(io::Error::other)?;
        }
        self.open = Some(Open {
            _ctx: ctx,
            atomic,
            writer,
            channels: vec![
                grains.into_inner(),
                plate.into_inner(),
                metrics,
                scene.into_inner(),
            ],
        });
        Ok(())
    }

    /// Logs one message (topic index into `TOPICS`, log time in ns, encoded data).
    fn log(&mut self, topic: u8, ns: u64, data: Vec<u8>) {
        let Some(o) = self.open.as_ref() else {
            return;
        };
        o.channels[topic as usize]
            .log_with_meta(&data, foxglove::PartialMetadata::with_log_time(ns));
        let l = &mut self.logged;
        l.digest = digest_of(l.digest, topic, ns, &data);
        l.pending.push((topic, ns, data));
    }

    fn log_msg(&mut self, topic: u8, ns: u64, msg: &impl Encode) {
        let mut buf = Vec::with_capacity(msg.encoded_len().unwrap_or(256));
        if msg.encode(&mut buf).is_ok() {
            self.log(topic, ns, buf);
        }
    }

    /// Ends the chunk and flushes the file: a killed run keeps everything up to here.
    fn flush(&mut self) -> io::Result<()> {
        let Some(o) = self.open.as_ref() else {
            return Ok(());
        };
        o.writer.flush().map_err(io::Error::other)?;
        let l = &mut self.logged;
        l.flushed += l.pending.len() as u64;
        l.flushed_digest = l.digest;
        l.flushes.push(l.flushed);
        l.pending.clear();
        Ok(())
    }
}

/// The messages of an MCAP file's first chunks, in order (topic index, log time, data), up to
/// `n` or to where the file ends or breaks off (a killed run's partial file).
fn messages_of(bytes: &[u8], n: u64) -> Vec<(u8, u64, Vec<u8>)> {
    use mcap::records::Record;
    let mut out = Vec::new();
    let Ok(records) = mcap::read::ChunkFlattener::new_with_options(
        bytes,
        mcap::read::Options::IgnoreEndMagic.into(),
    ) else {
        return out;
    };
    let mut topics: std::collections::HashMap<u16, u8> = Default::default();
    for rec in records {
        if out.len() as u64 >= n {
            break;
        }
        match rec {
            Ok(Record::Channel(c)) => {
                if let Some(i) = TOPICS.iter().position(|t| *t == c.topic) {
                    topics.insert(c.id, i as u8);
                }
            }
            Ok(Record::Message { header, data }) => match topics.get(&header.channel_id) {
                Some(&i) => out.push((i, header.log_time, data.into_owned())),
                None => break,
            },
            Ok(_) => {}
            Err(_) => break,
        }
    }
    out
}

impl Output for McapRecorder {
    fn setup(&mut self, info: &RunInfo) -> io::Result<()> {
        self.open(info)
    }

    fn checkpoint(&mut self) -> io::Result<Vec<u8>> {
        bincode::serialize(&self.logged).map_err(io::Error::other)
    }

    fn resume(&mut self, info: &RunInfo, state: &[u8]) -> io::Result<()> {
        let want: Logged =
            bincode::deserialize(state).map_err(|e| super::bad_state("the MCAP log", e))?;
        let ours = |b: &[u8]| {
            let m = messages_of(b, want.flushed);
            m.len() as u64 == want.flushed
                && m.iter()
                    .fold(FNV0, |h, (t, ns, d)| digest_of(h, *t, *ns, d))
                    == want.flushed_digest
        };
        let (earlier, from) = match AtomicFile::resume_source(&self.path, ours)? {
            Some((bytes, from)) => (messages_of(&bytes, want.flushed), Some(from)),
            // A relay's log begins anew here (nothing of it was flushed): the head is written
            // again. A log that was moved or changed is refused (below), relayed or not.
            None if want.flushed == 0 && want.relayed => (Vec::new(), None),
            None => {
                return Err(super::changed_output(
                    &self.path,
                    &format!(
                        "does not hold the {} messages the run had logged",
                        want.flushed
                    ),
                ))
            }
        };
        self.logged = Logged {
            flushed_digest: FNV0,
            digest: FNV0,
            relayed: want.relayed,
            ..Default::default()
        };
        self.open(info)?;
        // The same messages with the same chunk boundaries as the run that was stopped.
        let mut flushes = want.flushes.iter().peekable();
        for (i, (t, ns, d)) in earlier.into_iter().enumerate() {
            self.log(t, ns, d);
            if flushes.peek().is_some_and(|&&f| f == i as u64 + 1) {
                flushes.next();
                self.flush()?;
            }
        }
        for (t, ns, d) in want.pending.iter().cloned() {
            self.log(t, ns, d);
        }
        if self.logged.digest != want.digest || self.logged.flushes != want.flushes {
            return Err(super::changed_output(
                &self.path,
                "replays to other messages than the run had logged",
            ));
        }
        if let Some(from) = from {
            from.done()?;
        }
        Ok(())
    }

    /// Only the messages since the last flush travel (they are in the share); the log begins
    /// again with them in the folder the run is carried to (metadata `relay`).
    fn carry(&self, state: &[u8]) -> io::Result<Vec<u8>> {
        let want: Logged =
            bincode::deserialize(state).map_err(|e| super::bad_state("the MCAP log", e))?;
        let digest = want
            .pending
            .iter()
            .fold(FNV0, |h, (t, ns, d)| digest_of(h, *t, *ns, d));
        let carried = Logged {
            flushed: 0,
            flushed_digest: FNV0,
            flushes: Vec::new(),
            pending: want.pending,
            digest,
            relayed: true,
        };
        bincode::serialize(&carried).map_err(io::Error::other)
    }

    fn write(&mut self, s: &Sample) -> io::Result<()> {
        if self.open.is_none() {
            return Ok(());
        }
        let f = s.frame;
        let (ns, ts) = stamp(f.t);
        if s.is_frame {
            if s.grains_logged {
                let fields = POINT_FIELDS
                    .iter()
                    .enumerate()
                    .map(|(i, n)| PackedElementField {
                        name: n.to_string(),
                        offset: 4 * i as u32,
                        r#type: NumericType::Float32 as i32,
                    })
                    .collect();
                let cloud = PointCloud {
                    timestamp: Some(ts),
                    frame_id: "lab".to_string(),
                    pose: pose(0.0, 0.0, 0.0),
                    point_stride: POINT_STRIDE,
                    fields,
                    data: point_data(&f.positions, &f.radii, &f.velocities, &f.spins).into(),
                };
                self.log_msg(0, ns, &cloud);
            }
            if s.frame_index % self.scene_every == 0 {
                let grain_color = Color {
                    r: 0.85,
                    g: 0.65,
                    b: 0.3,
                    a: 1.0,
                };
                let bump_color = Color {
                    r: 0.4,
                    g: 0.4,
                    b: 0.45,
                    a: 1.0,
                };
                let grains = SceneEntity {
                    timestamp: Some(ts),
                    frame_id: "lab".to_string(),
                    id: "grains".to_string(),
                    spheres: (0..f.len())
                        .map(|i| {
                            let p = f.positions[i];
                            sphere(
                                p[0] as f64,
                                p[1] as f64,
                                p[2] as f64,
                                f.radii[i] as f64,
                                grain_color,
                            )
                        })
                        .collect(),
                    ..Default::default()
                };
                let plate = SceneEntity {
                    timestamp: Some(ts),
                    frame_id: "lab".to_string(),
                    id: "plate".to_string(),
                    spheres: self
                        .bumps
                        .iter()
                        .map(|b| {
                            sphere(
                                b.centre[0] + f.plate_x,
                                b.centre[1],
                                b.centre[2],
                                b.radius,
                                bump_color,
                            )
                        })
                        .collect(),
                    ..Default::default()
                };
                self.log_msg(
                    3,
                    ns,
                    &SceneUpdate {
                        deletions: vec![],
                        entities: vec![grains, plate],
                    },
                );
            }
        }
        self.log_msg(
            1,
            ns,
            &PoseInFrame {
                timestamp: Some(ts),
                frame_id: "lab".to_string(),
                pose: pose(f.plate_x, 0.0, 0.0),
            },
        );
        let above = s.basal.and_then(|b| b.above);
        let metrics = serde_json::json!({
            "t": f.t, "t_over_T": f.t / self.period, "H": s.profile.height, "W": s.profile.width,
            "ke_per_grain": s.ke_per_grain, "plate_x": f.plate_x,
            "basal_fx": s.basal.map(|b| b.fx), "basal_abs_fx": s.basal.map(|b| b.abs_fx),
            "basal_fz": s.basal.map(|b| b.fz), "basal_duration": s.basal.map(|b| b.duration),
            "above_fx": above.map(|a| a.fx), "above_abs_fx": above.map(|a| a.abs_fx),
            "above_fz": above.map(|a| a.fz),
        });
        self.log(2, ns, metrics.to_string().into_bytes());
        if (s.index + 1) % self.flush_every == 0 {
            self.flush()?;
        }
        Ok(())
    }

    fn finish(&mut self) -> io::Result<Vec<PathBuf>> {
        let Some(o) = self.open.take() else {
            return Ok(vec![]);
        };
        let w = o.writer.close().map_err(io::Error::other)?;
        w.into_inner().map_err(|e| e.into_error())?.sync_all()?;
        Ok(vec![o.atomic.commit()?])
    }
}
