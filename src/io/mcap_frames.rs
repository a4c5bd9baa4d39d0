//! Frames read back from a grainspread MCAP log (`/grains` point clouds, `/plate` poses,
//! the plate spheres of the first `/scene`, and the scenario from the `scenario` metadata).

use super::mcap_reader::{GRAINS_TOPIC, PLATE_TOPIC, SCENE_TOPIC};
use crate::geometry::Sphere;
use foxglove::messages::{PointCloud, PoseInFrame, SceneUpdate};
use foxglove::Decode;
use std::collections::BTreeMap;

/// One `/grains` frame: time and per-grain (x, y, z, radius, vx, vy, vz), lab frame.
#[derive(Debug, Clone, PartialEq)]
pub struct LogFrame {
    /// Log time, in ns (= t in sqrt(d/g) x 1e9).
    pub log_time: u64,
    pub points: Vec<[f32; 7]>,
}

/// What `grainspread export` needs from a log.
#[derive(Debug, Clone)]
pub struct Log {
    /// The resolved scenario (metadata `scenario`, key `scenario_ron`).
    pub scenario_ron: String,
    pub frames: Vec<LogFrame>,
    /// Plate position x_p by log time, in d.
    pub plate_x: BTreeMap<u64, f64>,
    /// Plate spheres in the plate frame (from the first `/scene`), empty if none was logged.
    pub bumps: Vec<Sphere>,
}

/// Reads a log's bytes; errors say what is missing or malformed.
pub fn read(bytes: &[u8]) -> Result<Log, String> {
    let stream = mcap::MessageStream::new(bytes).map_err(|e| format!("not an MCAP file: {e}"))?;
    let mut frames = Vec::new();
    let mut plate_x = BTreeMap::new();
    let mut scene: Option<(u64, SceneUpdate)> = None;
    for msg in stream {
        let msg = msg.map_err(|e| format!("corrupt MCAP message: {e}"))?;
        match msg.channel.topic.as_str() {
            GRAINS_TOPIC => {
                let pc = PointCloud::decode(&msg.data[..])
                    .map_err(|e| format!("{GRAINS_TOPIC}: not a foxglove.PointCloud: {e}"))?;
                // Fields found by name: x, y, z, radius, vx, vy, vz (f32), whatever else is there.
                let mut offs = [0usize; 7];
                for (k, name) in ["x", "y", "z", "radius", "vx", "vy", "vz"]
                    .iter()
                    .enumerate()
                {
                    offs[k] = pc
                        .fields
                        .iter()
                        .find(|f| f.name == *name)
                        .map(|f| f.offset as usize)
                        .ok_or(format!("{GRAINS_TOPIC}: no field `{name}`"))?;
                }
                let stride = pc.point_stride as usize;
                if stride < 4 || offs.iter().any(|&o| o + 4 > stride) {
                    return Err(format!("{GRAINS_TOPIC}: point stride {stride} too small"));
                }
                let points = pc
                    .data
                    .chunks_exact(stride)
                    .map(|c| {
                        let mut p = [0f32; 7];
                        for (k, v) in p.iter_mut().enumerate() {
                            let o = offs[k];
                            *v = f32::from_le_bytes([c[o], c[o + 1], c[o + 2], c[o + 3]]);
                        }
                        p
                    })
                    .collect();
                frames.push(LogFrame {
                    log_time: msg.log_time,
                    points,
                });
            }
            PLATE_TOPIC => {
                let p = PoseInFrame::decode(&msg.data[..])
                    .map_err(|e| format!("{PLATE_TOPIC}: not a foxglove.PoseInFrame: {e}"))?;
                let x = p.pose.and_then(|p| p.position).map_or(0.0, |v| v.x);
                plate_x.insert(msg.log_time, x);
            }
            SCENE_TOPIC if scene.is_none() => {
                let s = SceneUpdate::decode(&msg.data[..])
                    .map_err(|e| format!("{SCENE_TOPIC}: not a foxglove.SceneUpdate: {e}"))?;
                scene = Some((msg.log_time, s));
            }
            _ => {}
        }
    }
    let bumps = scene.map_or_else(Vec::new, |(t, s)| {
        crate::io::mcap_reader::plate_spheres(&s, plate_x.get(&t).copied().unwrap_or(0.0))
    });
    let scenario_ron = crate::io::mcap_reader::scenario_ron_of(bytes)
        .ok_or("no `scenario` metadata with `scenario_ron`: not a grainspread log")?;
    Ok(Log {
        scenario_ron,
        frames,
        plate_x,
        bumps,
    })
}
