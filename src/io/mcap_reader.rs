//! Reads a run's MCAP log back (`/grains`, `/metrics`, the plate spheres of the first `/scene`
//! and the scenario metadata written by `mcap_recorder`), frame by frame, in the lab frame: what
//! `grainspread analyze` feeds to the analyzer.

use crate::analysis::basal_friction::{AboveCut, BasalForce};
use crate::analysis::frame::Frame;
use crate::geometry::Sphere;
use crate::scenario::{self, Scenario};
use foxglove::messages::{PointCloud, SceneUpdate};
use foxglove::Decode;
use mcap::records::Record;
use std::collections::HashMap;
use std::fmt;
use std::path::{Path, PathBuf};

/// The log's topic names (written by `output::mcap_recorder`, read here and by the tests).
pub const GRAINS_TOPIC: &str = "/grains";
pub const PLATE_TOPIC: &str = "/plate";
pub const METRICS_TOPIC: &str = "/metrics";
pub const SCENE_TOPIC: &str = "/scene";

/// Why a log could not be read: the file and what is wrong with it.
#[derive(Debug, Clone, PartialEq)]
pub struct LogError {
    pub path: PathBuf,
    pub message: String,
}

impl fmt::Display for LogError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "{}: {}", self.path.display(), self.message)
    }
}

impl std::error::Error for LogError {}

/// A decoded `/grains` point cloud: field offsets found by name.
fn decode_cloud(pc: &PointCloud, density: f64) -> Result<Frame, String> {
    let stride = pc.point_stride as usize;
    let offset = |name: &str| {
        pc.fields
            .iter()
            .find(|f| f.name == name)
            .map(|f| f.offset as usize)
    };
    let need = |name: &str| offset(name).ok_or(format!("/grains has no field `{name}`"));
    let (x, y, z, r) = (need("x")?, need("y")?, need("z")?, need("radius")?);
    let (vx, vy, vz) = (need("vx")?, need("vy")?, need("vz")?);
    let spin = match (offset("wx"), offset("wy"), offset("wz")) {
        (Some(a), Some(b), Some(c)) => Some((a, b, c)),
        _ => None,
    };
    let largest = [x, y, z, r, vx, vy, vz].into_iter().max().unwrap_or(0);
    if stride < largest + 4 || pc.data.len() % stride.max(1) != 0 {
        return Err(format!(
            "/grains: stride {stride} does not fit its fields or its {} bytes",
            pc.data.len()
        ));
    }
    let n = pc.data.len() / stride;
    let d = &pc.data[..];
    let at = |i: usize, o: usize| {
        f32::from_le_bytes(d[i * stride + o..i * stride + o + 4].try_into().unwrap())
    };
    let mut f = Frame::default();
    for i in 0..n {
        let rad = at(i, r);
        f.positions.push([at(i, x), at(i, y), at(i, z)]);
        f.radii.push(rad);
        f.velocities.push([at(i, vx), at(i, vy), at(i, vz)]);
        f.spins
            .push(spin.map_or([0.0; 3], |(a, b, c)| [at(i, a), at(i, b), at(i, c)]));
        f.masses.push(crate::geometry::grain_mass(density, rad));
    }
    Ok(f)
}

/// The plate spheres of a `/scene` update (entity `plate`, lab frame), moved to the plate frame
/// by `-plate_x`: the bumps the run itself stood on (a heap or data-file start brings its own).
pub fn plate_spheres(scene: &SceneUpdate, plate_x: f64) -> Vec<Sphere> {
    scene
        .entities
        .iter()
        .filter(|e| e.id == "plate")
        .flat_map(|e| &e.spheres)
        .map(|sp| {
            let p = sp.pose.as_ref().and_then(|p| p.position.as_ref());
            let (x, y, z) = p.map_or((0.0, 0.0, 0.0), |v| (v.x, v.y, v.z));
            Sphere {
                centre: [x - plate_x, y, z],
                radius: sp.size.as_ref().map_or(0.0, |s| s.x / 2.0),
            }
        })
        .collect()
}

fn basal_of(m: &serde_json::Value) -> Option<BasalForce> {
    let g = |k: &str| m.get(k).and_then(|v| v.as_f64());
    Some(BasalForce {
        fx: g("basal_fx")?,
        abs_fx: g("basal_abs_fx")?,
        fz: g("basal_fz")?,
        duration: g("basal_duration")?,
        above: (|| {
            Some(AboveCut {
                fx: g("above_fx")?,
                abs_fx: g("above_abs_fx")?,
                fz: g("above_fz")?,
            })
        })(),
    })
}

/// The resolved scenario RON of a log's `scenario` metadata, found through its summary (None
/// without a summary or that metadata).
pub fn scenario_ron_of(bytes: &[u8]) -> Option<String> {
    let summary = mcap::Summary::read(bytes).ok().flatten()?;
    summary.metadata_indexes.iter().find_map(|idx| {
        mcap::read::metadata(bytes, idx)
            .ok()
            .and_then(|m| m.metadata.get("scenario_ron").cloned())
    })
}

/// The scenario a log was written with, without decoding its messages.
pub fn logged_scenario(path: &Path) -> Result<Scenario, LogError> {
    let err = |message: String| LogError {
        path: path.to_path_buf(),
        message,
    };
    let file = super::mcap_check::open_mcap(path).map_err(|e| err(e.to_string()))?;
    let text = scenario_ron_of(&file.bytes)
        .ok_or_else(|| err("no grainspread scenario metadata: not a grainspread log".into()))?;
    let what = format!("{} (scenario metadata)", path.display());
    scenario::parse_str(&text, &what).map_err(|e| err(format!("{e}")))
}

/// Reads the log at `path`: returns its scenario and calls `on_frame` for every frame with the
/// plate force since the previous frame and the plate spheres of the log's first `/scene` (plate
/// frame; empty while none was logged: the recorder logs one with the first frame). Not an MCAP
/// file, a truncated file, or a log without grainspread's scenario metadata is an error naming
/// the file.
pub fn read_log(
    path: &Path,
    mut on_frame: impl FnMut(&Scenario, Frame, Option<BasalForce>, &[Sphere]),
) -> Result<Scenario, LogError> {
    let err = |message: String| LogError {
        path: path.to_path_buf(),
        message,
    };
    // Missing, not MCAP, truncated (a killed run: `grainspread recover`) or damaged: told apart.
    let file = super::mcap_check::open_mcap(path).map_err(|e| {
        let text = e.to_string();
        let prefix = format!("{}: ", path.display());
        err(text.strip_prefix(&prefix).unwrap_or(&text).to_string())
    })?;
    let bytes = file.bytes;
    let records = mcap::read::ChunkFlattener::new(&bytes).map_err(|e| err(format!("{e}")))?;
    let mut topics: HashMap<u16, String> = HashMap::new();
    let mut scenario: Option<Scenario> = None;
    let mut cloud: Option<(u64, PointCloud)> = None;
    let mut basal: Option<BasalForce> = None;
    let mut scene: Option<(u64, SceneUpdate)> = None;
    let mut bumps: Option<Vec<Sphere>> = None;
    for rec in records {
        let rec = rec.map_err(|e| err(format!("corrupt MCAP record: {e}")))?;
        match rec {
            Record::Channel(c) => {
                topics.insert(c.id, c.topic.clone());
            }
            Record::Metadata(m) if m.name == "scenario" => {
                let text = m
                    .metadata
                    .get("scenario_ron")
                    .ok_or_else(|| err("metadata `scenario` has no `scenario_ron`".into()))?;
                let what = format!("{} (scenario metadata)", path.display());
                scenario = Some(scenario::parse_str(text, &what).map_err(|e| err(format!("{e}")))?);
            }
            Record::Message { header, data } => {
                let topic = topics.get(&header.channel_id).map(String::as_str);
                if topic == Some(GRAINS_TOPIC) {
                    let pc = PointCloud::decode(&data[..])
                        .map_err(|e| err(format!("/grains at {} ns: {e}", header.log_time)))?;
                    cloud = Some((header.log_time, pc));
                } else if topic == Some(SCENE_TOPIC) && bumps.is_none() && scene.is_none() {
                    let su = SceneUpdate::decode(&data[..])
                        .map_err(|e| err(format!("/scene at {} ns: {e}", header.log_time)))?;
                    scene = Some((header.log_time, su));
                } else if topic == Some(METRICS_TOPIC) {
                    let m: serde_json::Value = serde_json::from_slice(&data)
                        .map_err(|e| err(format!("/metrics at {} ns: {e}", header.log_time)))?;
                    basal = BasalForce::merge(basal, basal_of(&m));
                    // A sample that is a frame: its cloud was logged just before, same time.
                    if cloud.as_ref().is_some_and(|c| c.0 == header.log_time) {
                        let s = scenario.as_ref().ok_or_else(|| {
                            err("no scenario metadata before the first frame".into())
                        })?;
                        let (_, pc) = cloud.take().unwrap();
                        let mut f = decode_cloud(&pc, s.grains.density).map_err(err)?;
                        f.t = m
                            .get("t")
                            .and_then(|v| v.as_f64())
                            .unwrap_or(header.log_time as f64 * 1e-9);
                        f.plate_x = m.get("plate_x").and_then(|v| v.as_f64()).unwrap_or(0.0);
                        // The scene logged with this frame is in the lab frame at its plate_x.
                        if let Some((t, su)) = scene.take() {
                            if t == header.log_time {
                                bumps = Some(plate_spheres(&su, f.plate_x));
                            }
                        }
                        on_frame(s, f, basal.take(), bumps.as_deref().unwrap_or(&[]));
                    }
                }
            }
            _ => {}
        }
    }
    scenario.ok_or_else(|| err("no grainspread scenario metadata: not a grainspread log".into()))
}
