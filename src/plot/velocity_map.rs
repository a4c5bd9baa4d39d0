//! The velocity map of the half droplet: mean |v| as colour, (v_x, v_z) as arrows.

use super::{boxed, save_both};
use crate::analysis::velocity_field::VelocityField;
use plotters::coord::Shift;
use plotters::prelude::*;
use std::error::Error;
use std::io;
use std::path::{Path, PathBuf};

/// Draws `field` as `<stem>.svg` / `<stem>.png`.
pub fn save(
    field: &VelocityField,
    title: &str,
    dir: &Path,
    stem: &str,
) -> io::Result<Vec<PathBuf>> {
    save_both(
        dir,
        stem,
        |r| draw(field, title, r),
        |r| draw(field, title, r),
    )
}

fn draw<DB: DrawingBackend>(
    f: &VelocityField,
    title: &str,
    root: &DrawingArea<DB, Shift>,
) -> Result<(), Box<dyn Error + Send + Sync>>
where
    DB::ErrorType: 'static,
{
    root.fill(&WHITE).map_err(boxed)?;
    let nodes = f.nodes();
    let vmax = nodes.iter().map(|n| n.speed).fold(1e-12, f64::max);
    let x1 = (f.nx as f64 - 1.0) * f.step;
    let z1 = f.z0 + (f.nz as f64 - 1.0) * f.step;
    let (area, bar) = root.split_horizontally(SIZE_W - 110);
    let mut chart = ChartBuilder::on(&area)
        .caption(title, ("sans-serif", 22))
        .margin(12)
        .x_label_area_size(44)
        .y_label_area_size(60)
        .build_cartesian_2d(0.0..x1, f.z0..z1)
        .map_err(boxed)?;
    chart
        .configure_mesh()
        .disable_mesh()
        .x_desc("x - centre (d)")
        .y_desc("z (d)")
        .label_style(("sans-serif", 15))
        .axis_desc_style(("sans-serif", 18))
        .draw()
        .map_err(boxed)?;
    let h = f.step / 2.0;
    chart
        .draw_series(nodes.iter().map(|n| {
            let c = ViridisRGB::get_color_normalized(n.speed, 0.0, vmax);
            Rectangle::new([(n.x - h, n.z - h), (n.x + h, n.z + h)], c.filled())
        }))
        .map_err(boxed)?;
    // Arrows every 2.5 d, the longest 2.5 d long.
    let every = (2.5 / f.step).round().max(1.0) as usize;
    let vmax_xz = nodes.iter().map(|n| n.vx.hypot(n.vz)).fold(1e-12, f64::max);
    let scale = 2.5 / vmax_xz;
    for n in &nodes {
        let (i, k) = (
            (n.x / f.step).round() as usize,
            ((n.z - f.z0) / f.step).round() as usize,
        );
        if i % every != 0 || k % every != 0 {
            continue;
        }
        let tip = (n.x + scale * n.vx, n.z + scale * n.vz);
        chart
            .draw_series(std::iter::once(PathElement::new(
                vec![(n.x, n.z), tip],
                WHITE.stroke_width(2),
            )))
            .map_err(boxed)?;
        chart
            .draw_series(std::iter::once(Circle::new(tip, 2, WHITE.filled())))
            .map_err(boxed)?;
    }
    // Colour bar.
    let mut cb = ChartBuilder::on(&bar)
        .margin_top(50)
        .margin_bottom(56)
        .margin_right(8)
        .y_label_area_size(60)
        .caption("|v| (sqrt(g d))", ("sans-serif", 14))
        .build_cartesian_2d(0.0..1.0, 0.0..vmax)
        .map_err(boxed)?;
    cb.configure_mesh()
        .disable_mesh()
        .disable_x_axis()
        .label_style(("sans-serif", 13))
        .draw()
        .map_err(boxed)?;
    let steps = 64;
    cb.draw_series((0..steps).map(|s| {
        let (a, b) = (
            vmax * s as f64 / steps as f64,
            vmax * (s + 1) as f64 / steps as f64,
        );
        Rectangle::new(
            [(0.0, a), (1.0, b)],
            ViridisRGB::get_color_normalized(a, 0.0, vmax).filled(),
        )
    }))
    .map_err(boxed)?;
    Ok(())
}

const SIZE_W: u32 = super::SIZE.0;
