//! `grainspread export INPUT --out DIR`: LAMMPS files from our files.
//! - an MCAP log -> one text dump per `/grains` frame, `DIR/<name>.<frame>.dump`;
//! - a heap file -> `DIR/<name>.data` (LAMMPS data, atom_style sphere, with Velocities; the
//!   LAMMPS peer's inputs read it) and `DIR/<name>.dump`;
//! - a LAMMPS data file -> `DIR/<stem>.dump`.

use super::heap_file::HeapFile;
use super::lammps_data::{self, LammpsData};
use super::lammps_dump::{frame_of, DumpAtom, DumpFrame};
use super::mcap_frames;
use crate::io::atomic_file::AtomicFile;
use crate::scenario::{parse_str, Derived};
use std::path::{Path, PathBuf};

/// Why an export failed: bad input (exit code 2) or an unwritable output (1).
#[derive(Debug, thiserror::Error)]
pub enum ExportError {
    #[error("{0}")]
    Input(String),
    #[error("cannot write {path}: {error}")]
    Write {
        path: PathBuf,
        error: std::io::Error,
    },
}

fn write(path: PathBuf, text: &str) -> Result<PathBuf, ExportError> {
    AtomicFile::write_all(&path, text.as_bytes())
        .map_err(|error| ExportError::Write { path, error })
}

/// Exports `input` into `out_dir` (created); returns the files written.
pub fn export(input: &Path, out_dir: &Path) -> Result<Vec<PathBuf>, ExportError> {
    let shown = input.display().to_string();
    let bytes = std::fs::read(input)
        .map_err(|e| ExportError::Input(format!("{shown}: cannot read: {e}")))?;
    std::fs::create_dir_all(out_dir).map_err(|error| ExportError::Write {
        path: out_dir.to_path_buf(),
        error,
    })?;
    let name = input
        .file_name()
        .map(|n| n.to_string_lossy().to_string())
        .unwrap_or_default();
    if bytes.starts_with(b"\x89MCAP") {
        // A truncated (killed run) or damaged log is refused, never half exported.
        let file = crate::io::mcap_check::open_mcap(input)
            .map_err(|e| ExportError::Input(e.to_string()))?;
        return export_mcap(&file.bytes, &shown, out_dir);
    }
    let text = String::from_utf8(bytes)
        .map_err(|_| ExportError::Input(format!("{shown}: neither an MCAP log nor a text file")))?;
    if text.trim_start().starts_with('{') {
        let heap = HeapFile::parse(&text, &shown).map_err(|e| ExportError::Input(e.to_string()))?;
        return export_heap(&heap, out_dir);
    }
    let data = lammps_data::parse(&text, &shown).map_err(|e| ExportError::Input(e.to_string()))?;
    let stem = name.strip_suffix(".data").unwrap_or(&name).to_string();
    let frame = DumpFrame {
        timestep: 0,
        // Our data files, like the peer's (`boundary m p m`), are periodic in y.
        flags: crate::io::lammps_dump::box_flags(true).into(),
        bounds: data.bounds,
        atoms: data
            .atoms
            .iter()
            .map(|a| DumpAtom {
                id: a.id,
                kind: a.kind,
                position: a.position,
                velocity: a.velocity,
                radius: a.diameter / 2.0,
            })
            .collect(),
    };
    Ok(vec![write(
        out_dir.join(format!("{stem}.dump")),
        &frame.to_text(),
    )?])
}

fn export_mcap(bytes: &[u8], shown: &str, out_dir: &Path) -> Result<Vec<PathBuf>, ExportError> {
    let log = mcap_frames::read(bytes).map_err(|e| ExportError::Input(format!("{shown}: {e}")))?;
    let s = parse_str(&log.scenario_ron, &format!("{shown} (scenario metadata)"))
        .map_err(|e| ExportError::Input(e.to_string()))?;
    let der = Derived::of(&s);
    let mut files = Vec::new();
    for (k, f) in log.frames.iter().enumerate() {
        let t = f.log_time as f64 * 1e-9;
        let positions: Vec<[f32; 3]> = f.points.iter().map(|p| [p[0], p[1], p[2]]).collect();
        let radii: Vec<f32> = f.points.iter().map(|p| p[3]).collect();
        let velocities: Vec<[f32; 3]> = f.points.iter().map(|p| [p[4], p[5], p[6]]).collect();
        let plate_x = log.plate_x.get(&f.log_time).copied().unwrap_or(0.0);
        let plate_v = s.drive.amplitude * der.omega * (der.omega * t).cos();
        let frame = frame_of(
            (t / s.solver.dt).round() as u64,
            &positions,
            &velocities,
            &radii,
            &log.bumps,
            plate_x,
            plate_v,
            &s.domain,
        );
        files.push(write(
            out_dir.join(format!("{}.{k:06}.dump", s.name)),
            &frame.to_text(),
        )?);
    }
    Ok(files)
}

fn export_heap(heap: &HeapFile, out_dir: &Path) -> Result<Vec<PathBuf>, ExportError> {
    let density = parse_str(&heap.scenario_ron, "heap scenario")
        .map(|s| s.grains.density)
        .unwrap_or(6.0 / std::f64::consts::PI);
    let grains: Vec<_> = heap
        .spheres()
        .into_iter()
        .zip(&heap.grains)
        .map(|(s, g)| {
            let e = super::lammps_dump::f32_exact;
            (
                crate::geometry::Sphere {
                    centre: s.centre.map(|c| e(c as f32)),
                    radius: e(s.radius as f32),
                },
                [e(g[4]), e(g[5]), e(g[6])],
                [e(g[7]), e(g[8]), e(g[9])],
            )
        })
        .collect();
    let d = &heap.domain;
    let z_hi = heap
        .grains
        .iter()
        .map(|g| (g[2] + g[3]) as f64 + 1.0)
        .fold(d.lz, f64::max);
    let title = format!(
        "grainspread heap {} ({} grains, preparation {}, protocol: {})",
        heap.name,
        heap.grains.len(),
        heap.preparation_hash,
        heap.protocol
    );
    let data = LammpsData::from_spheres(
        &title,
        &grains,
        &heap.bump_spheres(),
        density,
        d.lx,
        d.ly,
        z_hi,
    );
    let positions: Vec<[f32; 3]> = heap.grains.iter().map(|g| [g[0], g[1], g[2]]).collect();
    let velocities: Vec<[f32; 3]> = heap.grains.iter().map(|g| [g[4], g[5], g[6]]).collect();
    let radii: Vec<f32> = heap.grains.iter().map(|g| g[3]).collect();
    let frame = frame_of(
        0,
        &positions,
        &velocities,
        &radii,
        &heap.bump_spheres(),
        0.0,
        0.0,
        d,
    );
    Ok(vec![
        write(out_dir.join(format!("{}.data", heap.name)), &data.to_text())?,
        write(
            out_dir.join(format!("{}.dump", heap.name)),
            &frame.to_text(),
        )?,
    ])
}
