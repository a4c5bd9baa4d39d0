//! The preparation's kinetic-energy log: `<heap>.ke.csv` and its plot `<heap>.ke.svg` / `.png`.

use crate::io::atomic_file::AtomicFile;
use plotters::prelude::*;
use serde::Serialize;
use std::io;
use std::path::{Path, PathBuf};

use crate::plot::register_font;

/// The CSV text: `t,stage,ke_per_grain,wall_x` (wall_x empty once the walls are gone).
pub fn csv(log: &[KeSample]) -> String {
    let mut s = String::from("t,stage,ke_per_grain,wall_x\n");
    for k in log {
        let wall = if k.wall_x.is_finite() {
            format!("{}", k.wall_x)
        } else {
            String::new()
        };
        s.push_str(&format!(
            "{},{},{:e},{}\n",
            k.t, k.stage, k.ke_per_grain, wall
        ));
    }
    s
}

const STAGES: [(&str, RGBColor); 5] = [
    ("pour", RGBColor(90, 90, 90)),
    ("shake", RGBColor(200, 60, 40)),
    ("relax", RGBColor(40, 110, 200)),
    ("open", RGBColor(230, 150, 20)),
    ("final", RGBColor(30, 150, 60)),
];

fn draw<DB: DrawingBackend>(
    root: DrawingArea<DB, plotters::coord::Shift>,
    log: &[KeSample],
    threshold: f64,
    title: &str,
) -> Result<(), String>
where
    DB::ErrorType: 'static,
{
    root.fill(&WHITE).map_err(|e| e.to_string())?;
    let t_max = log.last().map_or(1.0, |k| k.t).max(1e-6);
    let pos: Vec<f64> = log
        .iter()
        .map(|k| k.ke_per_grain)
        .filter(|&v| v > 0.0 && v.is_finite())
        .collect();
    let lo = pos.iter().cloned().fold(threshold, f64::min) / 3.0;
    let hi = pos.iter().cloned().fold(threshold, f64::max) * 3.0;
    let mut chart = ChartBuilder::on(&root)
        .caption(title, ("sans-serif", 18))
        .margin(12)
        .x_label_area_size(40)
        .y_label_area_size(70)
        .build_cartesian_2d(0.0..t_max, (lo..hi).log_scale())
        .map_err(|e| e.to_string())?;
    chart
        .configure_mesh()
        .x_desc("preparation time t (sqrt(d/g))")
        .y_desc("kinetic energy per grain (m g d)")
        .y_label_formatter(&|v| format!("{v:.0e}"))
        .draw()
        .map_err(|e| e.to_string())?;
    for (name, color) in STAGES {
        let pts: Vec<(f64, f64)> = log
            .iter()
            .filter(|k| k.stage == name && k.ke_per_grain > 0.0)
            .map(|k| (k.t, k.ke_per_grain))
            .collect();
        if pts.is_empty() {
            continue;
        }
        chart
            .draw_series(LineSeries::new(pts, color.stroke_width(2)))
            .map_err(|e| e.to_string())?
            .label(name)
            .legend(move |(x, y)| PathElement::new(vec![(x, y), (x + 18, y)], color));
    }
    chart
        .draw_series(LineSeries::new(
            vec![(0.0, threshold), (t_max, threshold)],
            BLACK.stroke_width(1),
        ))
        .map_err(|e| e.to_string())?
        .label("ke_threshold")
        .legend(|(x, y)| PathElement::new(vec![(x, y), (x + 18, y)], BLACK));
    chart
        .configure_series_labels()
        .background_style(WHITE.mix(0.8))
        .border_style(BLACK)
        .draw()
        .map_err(|e| e.to_string())?;
    root.present().map_err(|e| e.to_string())
}

/// The heap file's name without `.heap.json` (or `.json`).
fn stem(heap_path: &Path) -> String {
    let name = heap_path
        .file_name()
        .map(|n| n.to_string_lossy().to_string())
        .unwrap_or_default();
    name.strip_suffix(".heap.json")
        .or_else(|| name.strip_suffix(".json"))
        .unwrap_or(&name)
        .to_string()
}

/// The files [`write`] makes for `heap_path`: `<stem>.ke.csv`, `.ke.svg`, `.ke.png`.
pub fn paths(heap_path: &Path) -> [PathBuf; 3] {
    let dir = heap_path.parent().unwrap_or(Path::new("."));
    let stem = stem(heap_path);
    ["csv", "svg", "png"].map(|e| dir.join(format!("{stem}.ke.{e}")))
}

/// Writes `<stem>.ke.csv`, `<stem>.ke.svg` and `<stem>.ke.png` next to `heap_path`
/// (the heap file's name without `.heap.json`). Returns the files written.
pub fn write(
    heap_path: &Path,
    log: &[KeSample],
    threshold: f64,
    title: &str,
) -> io::Result<Vec<PathBuf>> {
    let [csv_path, svg_path, png_path] = paths(heap_path);
    let dir = heap_path.parent().unwrap_or(Path::new("."));
    let stem = stem(heap_path);
    let mut files = vec![AtomicFile::write_all(&csv_path, csv(log).as_bytes())?];
    // Text layout needs the font in both backends.
    register_font();
    let mut svg = String::new();
    draw(
        SVGBackend::with_string(&mut svg, (900, 500)).into_drawing_area(),
        log,
        threshold,
        title,
    )
    .map_err(io::Error::other)?;
    files.push(AtomicFile::write_all(&svg_path, svg.as_bytes())?);
    // The bitmap backend picks the encoder from the extension: write `*.partial.png`, then rename.
    let tmp = dir.join(format!("{stem}.ke.partial.png"));
    draw(
        BitMapBackend::new(&tmp, (900, 500)).into_drawing_area(),
        log,
        threshold,
        title,
    )
    .map_err(io::Error::other)?;
    std::fs::rename(&tmp, &png_path)?;
    files.push(png_path);
    Ok(files)
}

/// One sample of the kinetic-energy log.
#[derive(Debug, Clone, Serialize)]
pub struct KeSample {
    /// Preparation time since the pour began, in sqrt(d/g).
    pub t: f64,
    pub stage: &'static str,
    /// Kinetic energy per grain (translation + rotation, box frame), in m g d.
    pub ke_per_grain: f64,
    /// Position of the right wall's face, in d (NaN once removed).
    pub wall_x: f64,
}
