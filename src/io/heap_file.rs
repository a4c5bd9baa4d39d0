//! Heap files (`*.heap.json`): a prepared heap that runs start from.
//!
//! Format (JSON, one object; version 1):
//! - `format`: `"grainspread-heap"`, `version`: 1
//! - `name`: the scenario's name; `preparation_hash`: 16 hex digits, FNV-1a 64 of everything
//!   that shapes the heap (see [`preparation_hash`]); `protocol`: `"study"` or the list of
//!   parameters that differ from the study's (a faster preset is named as such)
//! - `scenario_ron`: the resolved scenario that made the heap
//! - `box`: `{lx, ly, lz}` in d; `plate`: `"Smooth"` or `{"Bumpy": {"lambda": ..}}`
//! - `bumps`: the plate's spheres, `[x, y, z, radius]` in d, plate frame (the heap settled on
//!   exactly these; a run from this heap uses them)
//! - `grains`: one `[x, y, z, radius, vx, vy, vz, wx, wy, wz]` per grain: centre in d, radius in
//!   d, velocity in sqrt(g d), spin in sqrt(g/d), f32 values written exactly (shortest round-trip)
//! - `report`: what the preparation measured (stages, W, H, packing fraction, slopes, wall time)

use crate::geometry::Sphere;
use crate::scenario::{Domain, Plate, Scenario};
use serde::{Deserialize, Serialize};
use std::path::Path;

pub const FORMAT: &str = "grainspread-heap";
pub const VERSION: u32 = 1;

/// A prepared heap.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct HeapFile {
    pub format: String,
    pub version: u32,
    pub name: String,
    pub preparation_hash: String,
    pub protocol: String,
    pub scenario_ron: String,
    #[serde(rename = "box")]
    pub domain: Domain,
    pub plate: Plate,
    pub bumps: Vec<[f64; 4]>,
    pub grains: Vec<[f32; 10]>,
    #[serde(default)]
    pub report: serde_json::Value,
}

/// Why a heap cannot be used.
#[derive(Debug, thiserror::Error)]
pub enum HeapError {
    #[error("{path}: cannot read the heap file: {error}")]
    Read { path: String, error: std::io::Error },
    #[error("{path}:{line}:{column}: not a grainspread heap file: {message}")]
    Parse {
        path: String,
        line: usize,
        column: usize,
        message: String,
    },
    #[error("{path}: field `{field}`: {message}")]
    Invalid {
        path: String,
        field: String,
        message: String,
    },
    #[error("{path}: the heap does not match this run: {what}")]
    Mismatch { path: String, what: String },
}

impl HeapFile {
    /// Grain spheres (centre, radius) of the heap.
    pub fn spheres(&self) -> Vec<Sphere> {
        self.grains
            .iter()
            .map(|g| Sphere {
                centre: [g[0] as f64, g[1] as f64, g[2] as f64],
                radius: g[3] as f64,
            })
            .collect()
    }

    /// The plate's spheres.
    pub fn bump_spheres(&self) -> Vec<Sphere> {
        self.bumps
            .iter()
            .map(|b| Sphere {
                centre: [b[0], b[1], b[2]],
                radius: b[3],
            })
            .collect()
    }

    pub fn to_json(&self) -> String {
        serde_json::to_string(self).expect("a heap always serialises")
    }

    /// Parses heap text; `path` names it in errors. Checks format, version and every number.
    pub fn parse(text: &str, path: &str) -> Result<HeapFile, HeapError> {
        let h: HeapFile = serde_json::from_str(text).map_err(|e| HeapError::Parse {
            path: path.to_string(),
            line: e.line(),
            column: e.column(),
            message: e.to_string(),
        })?;
        let invalid = |field: String, message: String| HeapError::Invalid {
            path: path.to_string(),
            field,
            message,
        };
        if h.format != FORMAT || h.version != VERSION {
            return Err(invalid(
                "format".into(),
                format!(
                    "{:?} version {} is not {FORMAT:?} version {VERSION}",
                    h.format, h.version
                ),
            ));
        }
        for (i, g) in h.grains.iter().enumerate() {
            if g.iter().any(|v| !v.is_finite()) || g[3] <= 0.0 {
                return Err(invalid(
                    format!("grains[{i}]"),
                    format!("{g:?}: every value must be finite and the radius > 0"),
                ));
            }
        }
        for (i, b) in h.bumps.iter().enumerate() {
            if b.iter().any(|v| !v.is_finite()) || b[3] <= 0.0 {
                return Err(invalid(
                    format!("bumps[{i}]"),
                    format!("{b:?}: every value must be finite and the radius > 0"),
                ));
            }
        }
        Ok(h)
    }

    pub fn read(path: &Path) -> Result<HeapFile, HeapError> {
        let p = path.display().to_string();
        let text = std::fs::read_to_string(path).map_err(|error| HeapError::Read {
            path: p.clone(),
            error,
        })?;
        HeapFile::parse(&text, &p)
    }

    /// Refuses a heap that was not made for a run like `s`: other plate, other box (lx, ly),
    /// other grain count.
    pub fn check_matches(&self, s: &Scenario, path: &str) -> Result<(), HeapError> {
        let mismatch = |what: String| {
            Err(HeapError::Mismatch {
                path: path.to_string(),
                what,
            })
        };
        if self.plate != s.plate {
            return mismatch(format!(
                "the heap settled on plate {:?}, the run's plate is {:?}",
                self.plate, s.plate
            ));
        }
        if self.domain.ly != s.domain.ly {
            return mismatch(format!(
                "the heap is box.ly = {} deep, the run has box.ly = {}",
                self.domain.ly, s.domain.ly
            ));
        }
        if self.domain.lx != s.domain.lx {
            return mismatch(format!(
                "the heap's plate is box.lx = {} long, the run has box.lx = {}",
                self.domain.lx, s.domain.lx
            ));
        }
        let n = scenario_grain_count(s);
        if self.grains.len() != n {
            return mismatch(format!(
                "the heap has {} grains, the run asks for {n} (grains.heap)",
                self.grains.len()
            ));
        }
        Ok(())
    }
}

/// How many grains a scenario asks for.
pub fn scenario_grain_count(s: &Scenario) -> usize {
    match s.grains.heap {
        crate::scenario::Heap::Count(n) => n as usize,
        crate::scenario::Heap::Trapezoid { .. } => crate::geometry::heap::grains(s).len(),
    }
}

/// FNV-1a, 64 bits: a hash that is the same on every machine and in every Rust version.
pub fn fnv1a64(bytes: &[u8]) -> u64 {
    let mut h: u64 = 0xcbf2_9ce4_8422_2325;
    for &b in bytes {
        h ^= b as u64;
        h = h.wrapping_mul(0x0000_0100_0000_01b3);
    }
    h
}

/// The `Solver` fields that entered every heap key from the first cached heap on (at any
/// value); every other field enters the key only when it is not at its default.
pub const ALWAYS_KEYED: [&str; 6] = [
    "dt",
    "substeps",
    "contact_stiffness",
    "allowed_overlap",
    "hooks",
    "hook_mode",
];

/// The cache key of a scenario's prepared heap: FNV-1a 64 of the JSON of everything the heap
/// depends on (heap format version, seed, grains, box, plate, drive amplitude (it sets the plate's
/// extent), contacts, solver (the settling solver, `scenario::settling`), preparation), as 16
/// hex digits. The run's name, drive frequency, duration, output, the driven run's time step and
/// the quick-settle settings do not enter: runs at other Gamma share a heap.
pub fn preparation_hash(s: &Scenario) -> String {
    format!(
        "{:016x}",
        fnv1a64(preparation_key(s).to_string().as_bytes())
    )
}

/// The fields `preparation_hash` hashes, as JSON.
pub fn preparation_key(s: &Scenario) -> serde_json::Value {
    // The preparation steps with the settling solver: the driven run's solver.dt does not enter,
    // nor the time-step rule's step.
    let solver = crate::scenario::settling::solver(s);
    // The solver fields of the first cached heaps always enter; any other enters only when it
    // differs from its default, so that a field added with a default leaves every key as it was.
    let mut solver = serde_json::to_value(&solver).unwrap_or_default();
    let base = serde_json::to_value(crate::scenario::Solver::default()).unwrap_or_default();
    if let (Some(m), Some(base)) = (solver.as_object_mut(), base.as_object()) {
        for (field, default) in base {
            if !ALWAYS_KEYED.contains(&field.as_str()) && m.get(field) == Some(default) {
                m.remove(field);
            }
        }
    }
    serde_json::json!({
        "heap_format": VERSION,
        "protocol_code": crate::scenario::preparation::PROTOCOL_CODE_VERSION,
        "seed": s.seed,
        "grains": s.grains,
        "box": s.domain,
        "plate": s.plate,
        "drive_amplitude": s.drive.amplitude,
        "contacts": s.contacts,
        "solver": solver,
        "preparation": s.preparation,
    })
}

/// Where `start: Prepared` caches the heap of `s` under an output folder.
pub fn cache_path(s: &Scenario, out_dir: &Path) -> std::path::PathBuf {
    out_dir
        .join("heaps")
        .join(format!("prep-{}.heap.json", preparation_hash(s)))
}

/// The key of a scenario's quickly settled heap: its preparation hash (grains, box, plate,
/// contacts, seed) and a hash of its `settle` section. Runs with the same key settle the same heap.
/// Only the settling step enters (`settle.dt`, else `solver.dt`), not the driven run's `solver.dt`.
pub fn settled_heap_key(s: &Scenario) -> String {
    let mut k = s.clone();
    k.settle.dt = None;
    format!(
        "{}-{:016x}",
        preparation_hash(s),
        fnv1a64(
            serde_json::to_string(&k.settle)
                .unwrap_or_default()
                .as_bytes()
        )
    )
}
