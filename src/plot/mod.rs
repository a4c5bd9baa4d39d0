//! Figures as SVG and PNG (plotters), one figure per file pair `<stem>.svg` / `<stem>.png`.
//!
//! Text is drawn with the embedded DejaVu Sans (`assets/DejaVuSans.ttf`, licence beside it), so
//! no system font library is needed. Files are written under a temporary name and renamed.

use plotters::coord::ranged1d::{AsRangedCoord, ValueFormatter};
use plotters::coord::Shift;
use plotters::prelude::*;
use std::error::Error;
use std::io;
use std::path::{Path, PathBuf};
use std::sync::Once;

pub mod velocity_map;

static FONT: &[u8] = include_bytes!("../../assets/DejaVuSans.ttf");
static REGISTER: Once = Once::new();

/// Registers the embedded font as "sans-serif" (once per process).
pub fn register_font() {
    REGISTER.call_once(|| {
        let _ = plotters::style::register_font("sans-serif", FontStyle::Normal, FONT);
    });
}

/// Picture size in pixels (SVG and PNG).
pub const SIZE: (u32, u32) = (1200, 640);

/// How a series is drawn.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Mark {
    Line,
    Dashed,
    /// A thin dotted line: bounds and bands beside a series drawn in full.
    Dotted,
    Points,
}

/// One named series of (x, y) points.
#[derive(Debug, Clone)]
pub struct Series {
    pub name: String,
    pub points: Vec<(f64, f64)>,
    pub mark: Mark,
    /// Colour index into the palette (series of one family share it).
    pub colour: usize,
}

impl Series {
    pub fn new(
        name: impl Into<String>,
        points: Vec<(f64, f64)>,
        mark: Mark,
        colour: usize,
    ) -> Self {
        Series {
            name: name.into(),
            points,
            mark,
            colour,
        }
    }
}

/// A rectangle in pixels of a drawing area: x from .0.0 to .1.0, y from .0.1 to .1.1.
pub type Rect = ((i32, i32), (i32, i32));

/// Where a figure's parts landed, in pixels of its drawing area: the plotting area, the legend's
/// box (None without named series: the legend sits beside the plotting area, never on it) and
/// every data point drawn.
#[derive(Debug, Clone, Default)]
pub struct Drawn {
    pub plot: Rect,
    pub legend: Option<Rect>,
    pub points: Vec<(i32, i32)>,
}

impl Drawn {
    /// The data points that fall inside the legend's box (none, by construction).
    pub fn points_in_legend(&self) -> usize {
        let Some(((x0, y0), (x1, y1))) = self.legend else {
            return 0;
        };
        self.points
            .iter()
            .filter(|(x, y)| (x0..=x1).contains(x) && (y0..=y1).contains(y))
            .count()
    }
}

fn rect_of(r: (std::ops::Range<i32>, std::ops::Range<i32>)) -> Rect {
    ((r.0.start, r.1.start), (r.0.end, r.1.end))
}

/// A 2D figure: axes with labels (and units), optional log scales, several series.
#[derive(Debug, Clone, Default)]
pub struct Figure {
    pub title: String,
    pub x_label: String,
    pub y_label: String,
    pub log_x: bool,
    pub log_y: bool,
    pub series: Vec<Series>,
}

/// The palette: colour `i` of a figure.
pub fn colour(i: usize) -> RGBColor {
    const P: [RGBColor; 10] = [
        RGBColor(31, 119, 180),
        RGBColor(255, 127, 14),
        RGBColor(44, 160, 44),
        RGBColor(214, 39, 40),
        RGBColor(148, 103, 189),
        RGBColor(140, 86, 75),
        RGBColor(227, 119, 194),
        RGBColor(127, 127, 127),
        RGBColor(188, 189, 34),
        RGBColor(23, 190, 207),
    ];
    P[i % P.len()]
}

fn boxed(e: impl Error + Send + Sync + 'static) -> Box<dyn Error + Send + Sync> {
    Box::new(e)
}

/// Writes `<stem>.svg` and `<stem>.png` in `dir` with `draw`; returns both paths.
pub fn save_both(
    dir: &Path,
    stem: &str,
    draw_svg: impl Fn(&DrawingArea<SVGBackend, Shift>) -> Result<(), Box<dyn Error + Send + Sync>>,
    draw_png: impl Fn(&DrawingArea<BitMapBackend, Shift>) -> Result<(), Box<dyn Error + Send + Sync>>,
) -> io::Result<Vec<PathBuf>> {
    register_font();
    std::fs::create_dir_all(dir)?;
    let svg = dir.join(format!("{stem}.svg"));
    let png = dir.join(format!("{stem}.png"));
    let mut text = String::new();
    {
        let root = SVGBackend::with_string(&mut text, SIZE).into_drawing_area();
        draw_svg(&root).map_err(io::Error::other)?;
        root.present().map_err(io::Error::other)?;
    }
    crate::io::atomic_file::AtomicFile::write_all(&svg, text.as_bytes())?;
    // The image encoder picks the format from the extension: keep `.png` on the temporary name.
    let tmp = dir.join(format!(".{stem}.partial.png"));
    {
        let root = BitMapBackend::new(&tmp, SIZE).into_drawing_area();
        draw_png(&root).map_err(io::Error::other)?;
        root.present().map_err(io::Error::other)?;
    }
    std::fs::rename(&tmp, &png)?;
    Ok(vec![svg, png])
}

impl Figure {
    /// Draws the figure as `<stem>.svg` and `<stem>.png` in `dir`.
    pub fn save(&self, dir: &Path, stem: &str) -> io::Result<Vec<PathBuf>> {
        save_both(dir, stem, |r| self.draw(r), |r| self.draw(r))
    }

    fn bounds(&self) -> Option<((f64, f64), (f64, f64))> {
        let ok = |v: f64, log: bool| v.is_finite() && (!log || v > 0.0);
        let pts = self
            .series
            .iter()
            .flat_map(|s| s.points.iter())
            .filter(|p| ok(p.0, self.log_x) && ok(p.1, self.log_y));
        let mut b: Option<((f64, f64), (f64, f64))> = None;
        for &(x, y) in pts {
            b = Some(match b {
                None => ((x, x), (y, y)),
                Some(((x0, x1), (y0, y1))) => ((x0.min(x), x1.max(x)), (y0.min(y), y1.max(y))),
            });
        }
        let pad = |(a, b): (f64, f64), log: bool| {
            if log {
                let (a, b) = if a == b { (a / 2.0, b * 2.0) } else { (a, b) };
                (a / 1.2, b * 1.2)
            } else {
                let w = if b > a { b - a } else { a.abs().max(1.0) };
                (a - 0.05 * w, b + 0.05 * w)
            }
        };
        b.map(|(x, y)| (pad(x, self.log_x), pad(y, self.log_y)))
    }

    /// Draws on any plotters backend.
    pub fn draw<DB: DrawingBackend>(
        &self,
        root: &DrawingArea<DB, Shift>,
    ) -> Result<(), Box<dyn Error + Send + Sync>>
    where
        DB::ErrorType: 'static,
    {
        self.draw_layout(root).map(|_| ())
    }

    /// The figure as SVG text, and where its parts landed (for tests of the layout).
    pub fn render_svg(&self) -> Result<(String, Drawn), Box<dyn Error + Send + Sync>> {
        register_font();
        let mut text = String::new();
        let drawn = {
            let root = SVGBackend::with_string(&mut text, SIZE).into_drawing_area();
            let d = self.draw_layout(&root)?;
            root.present().map_err(boxed)?;
            d
        };
        Ok((text, drawn))
    }

    /// Draws on any plotters backend and says where the parts landed.
    pub fn draw_layout<DB: DrawingBackend>(
        &self,
        root: &DrawingArea<DB, Shift>,
    ) -> Result<Drawn, Box<dyn Error + Send + Sync>>
    where
        DB::ErrorType: 'static,
    {
        root.fill(&WHITE).map_err(boxed)?;
        let Some(((x0, x1), (y0, y1))) = self.bounds() else {
            root.titled(&format!("{} (no data)", self.title), ("sans-serif", 24))
                .map_err(boxed)?;
            return Ok(Drawn::default());
        };
        match (self.log_x, self.log_y) {
            (false, false) => self.draw_in(root, x0..x1, y0..y1),
            (true, false) => self.draw_in(root, (x0..x1).log_scale(), y0..y1),
            (false, true) => self.draw_in(root, x0..x1, (y0..y1).log_scale()),
            (true, true) => self.draw_in(root, (x0..x1).log_scale(), (y0..y1).log_scale()),
        }
    }

    fn draw_in<DB: DrawingBackend, X, Y>(
        &self,
        root: &DrawingArea<DB, Shift>,
        x: X,
        y: Y,
    ) -> Result<Drawn, Box<dyn Error + Send + Sync>>
    where
        DB::ErrorType: 'static,
        X: AsRangedCoord<Value = f64>,
        Y: AsRangedCoord<Value = f64>,
        X::CoordDescType: ValueFormatter<f64>,
        Y::CoordDescType: ValueFormatter<f64>,
    {
        // The legend goes in a column right of the plotting area, as wide as its longest label.
        let named: Vec<&Series> = self.series.iter().filter(|s| !s.name.is_empty()).collect();
        let font: TextStyle = ("sans-serif", 15).into_text_style(root);
        let width = root.dim_in_pixel().0 as i32;
        let legend_w = named
            .iter()
            .map(|s| {
                root.estimate_text_size(&s.name, &font)
                    .map_or(0, |t| t.0 as i32)
            })
            .max()
            .map(|w| (w + 56).min(width * 2 / 5));
        let (plot_area, legend_area) = match legend_w {
            Some(w) => {
                let (a, b) = root.split_horizontally(width - w);
                (a, Some(b))
            }
            None => (root.clone(), None),
        };
        let mut chart = ChartBuilder::on(&plot_area)
            .caption(&self.title, ("sans-serif", 24))
            .margin(16)
            .x_label_area_size(48)
            .y_label_area_size(72)
            .build_cartesian_2d(x, y)
            .map_err(boxed)?;
        chart
            .configure_mesh()
            .x_desc(&self.x_label)
            .y_desc(&self.y_label)
            .label_style(("sans-serif", 15))
            .axis_desc_style(("sans-serif", 18))
            .draw()
            .map_err(boxed)?;
        let ok = |v: f64, log: bool| v.is_finite() && (!log || v > 0.0);
        let mut drawn = Drawn {
            plot: rect_of(chart.plotting_area().get_pixel_range()),
            ..Default::default()
        };
        for s in &self.series {
            let c = colour(s.colour);
            let pts: Vec<(f64, f64)> = s
                .points
                .iter()
                .copied()
                .filter(|p| ok(p.0, self.log_x) && ok(p.1, self.log_y))
                .collect();
            drawn
                .points
                .extend(pts.iter().map(|p| chart.backend_coord(p)));
            match s.mark {
                Mark::Line => chart
                    .draw_series(LineSeries::new(pts, c.stroke_width(2)))
                    .map_err(boxed)?,
                Mark::Dashed => chart
                    .draw_series(DashedLineSeries::new(pts, 8, 5, c.stroke_width(2)))
                    .map_err(boxed)?,
                Mark::Dotted => chart
                    .draw_series(DashedLineSeries::new(pts, 2, 4, c.stroke_width(1)))
                    .map_err(boxed)?,
                Mark::Points => chart
                    .draw_series(pts.into_iter().map(|p| Circle::new(p, 3, c.filled())))
                    .map_err(boxed)?,
            };
        }
        if let Some(area) = legend_area {
            // Each series' mark as drawn (a line, a dashed line or a point) and its name.
            let ((lx, ly), (rx, _)) = rect_of(area.get_pixel_range());
            let (top, row) = (drawn.plot.0 .1 + 4, 22);
            let bottom = top + row * named.len() as i32 + 4;
            let (x0, y0) = (lx + 6, top);
            let a = |p: (i32, i32)| (p.0 - lx, p.1 - ly);
            area.draw(&Rectangle::new(
                [a((x0, y0)), a((rx - 4, bottom))],
                BLACK.stroke_width(1),
            ))
            .map_err(boxed)?;
            for (k, s) in named.iter().enumerate() {
                let c = colour(s.colour);
                let y = y0 + 4 + row * k as i32 + row / 2;
                let (m0, m1) = (x0 + 8, x0 + 36);
                match s.mark {
                    Mark::Line => area
                        .draw(&PathElement::new(
                            vec![a((m0, y)), a((m1, y))],
                            c.stroke_width(3),
                        ))
                        .map_err(boxed)?,
                    Mark::Dashed => {
                        for (p, q) in [(m0, m0 + 8), (m0 + 12, m0 + 20), (m0 + 24, m1)] {
                            area.draw(&PathElement::new(
                                vec![a((p, y)), a((q, y))],
                                c.stroke_width(3),
                            ))
                            .map_err(boxed)?;
                        }
                    }
                    Mark::Dotted => {
                        for p in (m0..m1).step_by(6) {
                            area.draw(&PathElement::new(
                                vec![a((p, y)), a((p + 2, y))],
                                c.stroke_width(2),
                            ))
                            .map_err(boxed)?;
                        }
                    }
                    Mark::Points => area
                        .draw(&Circle::new(a(((m0 + m1) / 2, y)), 4, c.filled()))
                        .map_err(boxed)?,
                }
                area.draw(&Text::new(s.name.clone(), a((m1 + 8, y - 8)), font.clone()))
                    .map_err(boxed)?;
            }
            drawn.legend = Some(((x0, y0), (rx - 4, bottom)));
        }
        Ok(drawn)
    }
}
