//! Charts for PERF.md and the benchmarks, drawn by the `plotters` crate: a
//! [`LineChart`] (series of (x, y) points, either axis linear or
//! logarithmic) and a [`BarChart`] (grouped bars, one group per category),
//! each as SVG text ([`Chart::svg`]), as an RGB raster ([`Chart::png`]) or
//! written to a `.svg` or `.png` file by extension ([`Chart::write`],
//! through the atomic writer: a failed write leaves no partial file).
//!
//! SVG text names the font family (the viewer draws it; plotters measures
//! it with the embedded font for the layout); raster text is drawn in the
//! embedded font ([`crate::io::font`]). Points with a non-finite coordinate
//! (and, on a log axis, one `≤ 0`) are left out and break the line.

use crate::io::atomic::{write_atomic_with, write_bytes_atomic};
use crate::io::encode::png_to;
use crate::io::error::{encode_err, OutputError};
use crate::io::font;
use image::RgbImage;
use plotters::coord::ranged1d::{AsRangedCoord, ValueFormatter};
use plotters::coord::{CoordTranslate, Shift};
use plotters::prelude::*;
use std::path::Path;

/// The smallest canvas a chart is drawn on, in pixels.
pub const MIN_SIZE: (u32, u32) = (64, 48);

/// One named line of a [`LineChart`], or one named set of bars of a
/// [`BarChart`] (`points[i].1` is the bar of category `i`; `.0` is unused).
#[derive(Clone, Debug, PartialEq)]
pub struct Series {
    pub name: String,
    pub points: Vec<(f64, f64)>,
}

impl Series {
    pub fn new(name: impl Into<String>, points: Vec<(f64, f64)>) -> Self {
        Series { name: name.into(), points }
    }
}

/// One axis: its label and whether it is logarithmic (base 10).
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Axis {
    pub label: String,
    pub log: bool,
}

impl Axis {
    pub fn linear(label: impl Into<String>) -> Self {
        Axis { label: label.into(), log: false }
    }
    pub fn log(label: impl Into<String>) -> Self {
        Axis { label: label.into(), log: true }
    }
}

/// A line chart: each series a coloured line with round markers, a legend
/// naming the series (those with an empty name are left out).
#[derive(Clone, Debug, PartialEq)]
pub struct LineChart {
    pub title: String,
    pub x: Axis,
    pub y: Axis,
    pub series: Vec<Series>,
    /// Canvas width and height in pixels (SVG user units).
    pub size: (u32, u32),
}

/// A bar chart: one group of bars per category, one bar per series in each
/// group, the y axis linear from 0 (or from the lowest value, if negative).
#[derive(Clone, Debug, PartialEq)]
pub struct BarChart {
    pub title: String,
    pub y_label: String,
    pub categories: Vec<String>,
    pub series: Vec<Series>,
    pub size: (u32, u32),
}

/// The colour of series `i`.
pub fn series_color(i: usize) -> RGBColor {
    let c = Palette99::pick(i).to_rgba();
    RGBColor(c.0, c.1, c.2)
}

/// `[lo, hi]` covering the finite `values` (positive ones only for a log
/// axis, extended to whole decades), with a margin on a linear axis; a
/// default range when there are none.
pub fn axis_range(values: impl Iterator<Item = f64>, log: bool) -> (f64, f64) {
    let (mut lo, mut hi) = (f64::INFINITY, f64::NEG_INFINITY);
    for v in values.filter(|v| v.is_finite() && (!log || *v > 0.0)) {
        lo = lo.min(v);
        hi = hi.max(v);
    }
    if lo > hi {
        return if log { (1.0, 10.0) } else { (0.0, 1.0) };
    }
    if log {
        let (a, b) = (lo.log10().floor(), hi.log10().ceil());
        (10f64.powf(a), 10f64.powf(if b > a { b } else { a + 1.0 }))
    } else if hi > lo {
        let m = (hi - lo) * 0.05;
        (lo - m, hi + m)
    } else {
        (lo - 0.5f64.max(lo.abs() * 0.1), hi + 0.5f64.max(hi.abs() * 0.1))
    }
}

fn check_size(size: (u32, u32)) -> Result<(), String> {
    if size.0 < MIN_SIZE.0 || size.1 < MIN_SIZE.1 {
        return Err(format!(
            "chart of {}x{} pixels is too small (at least {}x{})",
            size.0, size.1, MIN_SIZE.0, MIN_SIZE.1
        ));
    }
    Ok(())
}

/// The runs of consecutive plottable points of `s` (the pieces its line is drawn in).
fn runs(s: &Series, log_x: bool, log_y: bool) -> Vec<Vec<(f64, f64)>> {
    let ok = |v: f64, log: bool| v.is_finite() && (!log || v > 0.0);
    let mut out: Vec<Vec<(f64, f64)>> = vec![Vec::new()];
    for &(x, y) in &s.points {
        if ok(x, log_x) && ok(y, log_y) {
            out.last_mut().expect("never empty").push((x, y));
        } else if !out.last().expect("never empty").is_empty() {
            out.push(Vec::new());
        }
    }
    out.retain(|r| !r.is_empty());
    out
}

/// A tick label: at most 4 significant digits, no trailing zeros
/// (`1000`, `0.25`, `1.5e-5`), as the heat maps' legends print numbers.
pub fn tick_label(v: &f64) -> String {
    crate::io::heatmap::legend_number(*v as f32)
}

type DrawResult = Result<(), String>;

/// What [`LineChart`] and [`BarChart`] share: drawing on any plotters
/// backend, and from that SVG text, a raster and a file.
pub trait Chart {
    /// Canvas width and height in pixels.
    fn size(&self) -> (u32, u32);

    /// Draws the whole chart on `root`.
    fn draw<DB: DrawingBackend>(&self, root: &DrawingArea<DB, Shift>) -> DrawResult
    where
        DB::ErrorType: 'static;

    /// The chart as SVG text.
    fn svg(&self) -> Result<String, String> {
        svg_of(self.size(), |root| self.draw(root))
    }

    /// The chart as an RGB raster of [`Chart::size`].
    fn png(&self) -> Result<RgbImage, String> {
        raster_of(self.size(), |root| self.draw(root))
    }

    /// Writes the chart to `path`: SVG for `.svg`, PNG for `.png`.
    fn write(&self, path: &Path) -> Result<(), OutputError> {
        write_chart(path, || self.svg(), || self.png())
    }
}

/// The legend of the series that have a name, in a framed white box at `pos`.
fn draw_legend<'a, DB, CT>(chart: &mut ChartContext<'a, DB, CT>, pos: SeriesLabelPosition) -> DrawResult
where
    DB: DrawingBackend + 'a,
    DB::ErrorType: 'static,
    CT: CoordTranslate,
{
    chart
        .configure_series_labels()
        .position(pos)
        .background_style(WHITE.mix(0.85))
        .border_style(BLACK)
        .label_font((font::FAMILY, 12))
        .draw()
        .map_err(err)
}

/// The chart frame both kinds share: the title on top, margins, and room
/// for the axes' labels.
fn framed<'a, 'b, DB: DrawingBackend>(root: &'a DrawingArea<DB, Shift>, title: &'b str) -> ChartBuilder<'a, 'b, DB> {
    let mut b = ChartBuilder::on(root);
    b.caption(title, (font::FAMILY, 16)).margin(10).margin_right(24).x_label_area_size(40).y_label_area_size(56);
    b
}

fn err<E: std::fmt::Display>(e: E) -> String {
    e.to_string()
}

impl Chart for LineChart {
    fn size(&self) -> (u32, u32) {
        self.size
    }

    fn draw<DB: DrawingBackend>(&self, root: &DrawingArea<DB, Shift>) -> DrawResult
    where
        DB::ErrorType: 'static,
    {
        let all = || self.series.iter().flat_map(|s| s.points.iter());
        let xr = axis_range(all().map(|p| p.0), self.x.log);
        let yr = axis_range(all().map(|p| p.1), self.y.log);
        match (self.x.log, self.y.log) {
            (false, false) => self.draw_in(root, xr.0..xr.1, yr.0..yr.1),
            (true, false) => self.draw_in(root, (xr.0..xr.1).log_scale(), yr.0..yr.1),
            (false, true) => self.draw_in(root, xr.0..xr.1, (yr.0..yr.1).log_scale()),
            (true, true) => self.draw_in(root, (xr.0..xr.1).log_scale(), (yr.0..yr.1).log_scale()),
        }
    }
}

impl LineChart {
    fn draw_in<DB, X, Y>(&self, root: &DrawingArea<DB, Shift>, x: X, y: Y) -> DrawResult
    where
        DB: DrawingBackend,
        DB::ErrorType: 'static,
        X: AsRangedCoord<Value = f64>,
        Y: AsRangedCoord<Value = f64>,
        X::CoordDescType: ValueFormatter<f64>,
        Y::CoordDescType: ValueFormatter<f64>,
    {
        root.fill(&WHITE).map_err(err)?;
        let mut chart = framed(root, &self.title).build_cartesian_2d(x, y).map_err(err)?;
        chart
            .configure_mesh()
            .x_desc(&self.x.label)
            .y_desc(&self.y.label)
            .x_label_formatter(&tick_label)
            .y_label_formatter(&tick_label)
            .label_style((font::FAMILY, 12))
            .draw()
            .map_err(err)?;
        for (i, s) in self.series.iter().enumerate() {
            let c = series_color(i);
            let pieces = runs(s, self.x.log, self.y.log);
            for (k, piece) in pieces.iter().enumerate() {
                let line = chart.draw_series(LineSeries::new(piece.iter().copied(), c.stroke_width(2))).map_err(err)?;
                if k == 0 && !s.name.is_empty() {
                    line.label(&s.name)
                        .legend(move |(x, y)| PathElement::new([(x, y), (x + 20, y)], c.stroke_width(2)));
                }
                chart.draw_series(piece.iter().map(|&p| Circle::new(p, 3, c.filled()))).map_err(err)?;
            }
        }
        if self.series.iter().any(|s| !s.name.is_empty() && !runs(s, self.x.log, self.y.log).is_empty()) {
            draw_legend(&mut chart, SeriesLabelPosition::UpperLeft)?;
        }
        root.present().map_err(err)
    }
}

impl Chart for BarChart {
    fn size(&self) -> (u32, u32) {
        self.size
    }

    fn draw<DB: DrawingBackend>(&self, root: &DrawingArea<DB, Shift>) -> DrawResult
    where
        DB::ErrorType: 'static,
    {
        let n = self.categories.len().max(1);
        let k = self.series.len().max(1);
        let values = self.series.iter().flat_map(|s| s.points.iter().map(|p| p.1));
        let (lo, hi) = axis_range(values.chain([0.0]), false);
        let lo = if lo > 0.0 { 0.0 } else { lo };
        root.fill(&WHITE).map_err(err)?;
        let cats = &self.categories;
        let cat_label = |x: &f64| -> String {
            let i = x.floor();
            // Labels sit at the middle of each group (x = i + 0.5).
            if (x - i - 0.5).abs() < 1e-9 && i >= 0.0 {
                cats.get(i as usize).cloned().unwrap_or_default()
            } else {
                String::new()
            }
        };
        let mut chart = framed(root, &self.title).build_cartesian_2d(0.0..n as f64, lo..hi).map_err(err)?;
        chart
            .configure_mesh()
            .disable_x_mesh()
            .x_labels(2 * n + 1)
            .x_label_formatter(&cat_label)
            .y_label_formatter(&tick_label)
            .y_desc(&self.y_label)
            .label_style((font::FAMILY, 12))
            .draw()
            .map_err(err)?;
        let width = 0.8 / k as f64;
        for (j, s) in self.series.iter().enumerate() {
            let c = series_color(j);
            let bars = s.points.iter().take(n).enumerate().filter(|(_, p)| p.1.is_finite()).map(|(i, p)| {
                let x0 = i as f64 + 0.1 + j as f64 * width;
                Rectangle::new([(x0, 0.0), (x0 + width, p.1)], c.filled())
            });
            let drawn = chart.draw_series(bars).map_err(err)?;
            if !s.name.is_empty() {
                drawn.label(&s.name).legend(move |(x, y)| Rectangle::new([(x, y - 5), (x + 10, y + 5)], c.filled()));
            }
        }
        if self.series.iter().any(|s| !s.name.is_empty()) {
            draw_legend(&mut chart, SeriesLabelPosition::UpperRight)?;
        }
        root.present().map_err(err)
    }
}

fn svg_of(
    size: (u32, u32),
    draw: impl FnOnce(&DrawingArea<SVGBackend, Shift>) -> DrawResult,
) -> Result<String, String> {
    check_size(size)?;
    font::ensure_registered(); // plotters lays SVG text out with the font's metrics
    let mut text = String::new();
    {
        let root = SVGBackend::with_string(&mut text, size).into_drawing_area();
        draw(&root)?;
    }
    Ok(text)
}

fn raster_of(
    size: (u32, u32),
    draw: impl FnOnce(&DrawingArea<BitMapBackend, Shift>) -> DrawResult,
) -> Result<RgbImage, String> {
    check_size(size)?;
    font::ensure_registered();
    let mut img = RgbImage::new(size.0, size.1);
    {
        let root = BitMapBackend::with_buffer(&mut img, size).into_drawing_area();
        draw(&root)?;
    }
    Ok(img)
}

fn write_chart(
    path: &Path,
    svg: impl FnOnce() -> Result<String, String>,
    png: impl FnOnce() -> Result<RgbImage, String>,
) -> Result<(), OutputError> {
    let ext = path.extension().and_then(|e| e.to_str()).unwrap_or("").to_ascii_lowercase();
    match ext.as_str() {
        "svg" => {
            let text = svg().map_err(|m| encode_err(path, m))?;
            write_bytes_atomic(path, text.as_bytes())
        }
        "png" => {
            let img = png().map_err(|m| encode_err(path, m))?;
            write_atomic_with(path, |w| png_to(img.as_raw(), img.width(), img.height(), path, w))
        }
        _ => Err(encode_err(path, format!("unknown chart format {:?} (use a .svg or .png file name)", ext))),
    }
}
