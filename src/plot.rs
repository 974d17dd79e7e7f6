//! A tiny line-plot maker for PERF.md: series of (x, y) points drawn as
//! coloured lines with markers over gridlines, axes with tick labels, a
//! legend, optionally a logarithmic x axis with decade ticks — rendered
//! into an [`Rgb8Image`] with the 5x7 font of the heat maps and written as a
//! PNG through [`output::write_bytes_atomic`].
//!
//! The layout is computed first ([`plot_layout`]) and exposes the mapping
//! from data to pixels ([`PlotLayout::x_to_px`], [`PlotLayout::y_to_px`]),
//! so tests can check where a value lands. Points with a non-finite
//! coordinate (and, on a log axis, `x ≤ 0`) are skipped and break the line.

use crate::output::{self, legend_number, OutputError, Rgb8Image};
use std::path::Path;

/// One named line of the plot.
#[derive(Clone, Debug, PartialEq)]
pub struct Series {
    pub name: String,
    /// Points in drawing order (a line joins consecutive drawable points).
    pub points: Vec<(f64, f64)>,
}

impl Series {
    pub fn new(name: impl Into<String>, points: Vec<(f64, f64)>) -> Self {
        Series { name: name.into(), points }
    }
}

/// Series colours (Tableau 10), cycled.
pub const PALETTE: [[u8; 3]; 10] = [
    [31, 119, 180],
    [255, 127, 14],
    [44, 160, 44],
    [214, 39, 40],
    [148, 103, 189],
    [140, 86, 75],
    [227, 119, 194],
    [127, 127, 127],
    [188, 189, 34],
    [23, 190, 207],
];

const BG: [u8; 3] = [255, 255, 255];
const FG: [u8; 3] = [34, 34, 34];
const AXIS: [u8; 3] = [64, 64, 64];
const GRID: [u8; 3] = [218, 218, 218];
const GRID_MINOR: [u8; 3] = [238, 238, 238];

// ---------------------------------------------------------------------------
// Axes
// ---------------------------------------------------------------------------

/// One axis: the shown range `[lo, hi]` (for a log axis, whole decades, both
/// positive) and its major tick values.
#[derive(Clone, Debug, PartialEq)]
pub struct Axis {
    pub lo: f64,
    pub hi: f64,
    pub log: bool,
    /// Major ticks (gridlines and labels), ascending, within `[lo, hi]`.
    pub ticks: Vec<f64>,
    /// Minor ticks (lighter gridlines, no labels): 2·10ᵏ … 9·10ᵏ on a log
    /// axis; none on a linear one.
    pub minor: Vec<f64>,
}

/// `1`, `2` or `5` times a power of ten, at least `raw`; as (mantissa, exponent).
fn nice_step(raw: f64) -> (i64, i32) {
    let raw = if raw > 0.0 && raw.is_finite() { raw } else { 1.0 };
    let e = raw.log10().floor() as i32;
    let base = 10f64.powi(e);
    for m in [1i64, 2, 5] {
        if m as f64 * base >= raw * (1.0 - 1e-9) {
            return (m, e);
        }
    }
    (1, e + 1)
}

/// `k · m · 10ᵉ`, rounded once (so 3 · 0.1 is 0.3, not 0.30000000000000004).
fn decimal(k: i64, m: i64, e: i32) -> f64 {
    let n = (k * m) as f64;
    if e >= 0 {
        n * 10f64.powi(e)
    } else {
        n / 10f64.powi(-e)
    }
}

impl Axis {
    /// A linear axis over `[min, max]` widened to whole "nice" steps
    /// (1, 2 or 5 · 10ᵏ) with about `target` ticks. An empty or degenerate
    /// range is widened around its value (`[0, 1]` when there is none).
    pub fn linear(min: f64, max: f64, target: u32) -> Axis {
        let (mut min, mut max) = if min.is_finite() && max.is_finite() && min <= max { (min, max) } else { (0.0, 1.0) };
        if max == min {
            let pad = if min == 0.0 { 1.0 } else { min.abs() * 0.5 };
            min -= pad;
            max += pad;
            if min < 0.0 && max - pad * 2.0 >= 0.0 {
                // A constant positive value: keep the axis from going negative.
                min = 0.0;
            }
        }
        let (m, e) = nice_step((max - min) / target.max(1) as f64);
        let step = decimal(1, m, e);
        let k0 = (min / step * (1.0 + 1e-12)).floor() as i64;
        let k0 = if decimal(k0 + 1, m, e) <= min { k0 + 1 } else { k0 };
        let k1 = (max / step * (1.0 - 1e-12)).ceil() as i64;
        let k1 = if decimal(k1 - 1, m, e) >= max { k1 - 1 } else { k1 };
        let k1 = k1.max(k0 + 1);
        let ticks: Vec<f64> = (k0..=k1).map(|k| decimal(k, m, e)).collect();
        Axis { lo: ticks[0], hi: *ticks.last().unwrap(), log: false, ticks, minor: Vec::new() }
    }

    /// A base-10 log axis over the whole decades around `[min, max]`
    /// (`min > 0`); ticks at every decade, minor ticks between.
    pub fn log10(min: f64, max: f64) -> Axis {
        let (min, max) = if min > 0.0 && max >= min && max.is_finite() { (min, max) } else { (1.0, 10.0) };
        let k0 = min.log10().floor() as i32;
        let mut k1 = max.log10().ceil() as i32;
        // log10 may round up on an exact power; step back when the decade below covers max.
        if k1 > k0 && 10f64.powi(k1 - 1) >= max {
            k1 -= 1;
        }
        let k1 = k1.max(k0 + 1);
        let ticks: Vec<f64> = (k0..=k1).map(|k| decimal(1, 1, k)).collect();
        let minor = (k0..k1).flat_map(|k| (2..10).map(move |j| decimal(j, 1, k))).collect();
        Axis { lo: ticks[0], hi: *ticks.last().unwrap(), log: true, ticks, minor }
    }

    /// Where `v` lies along the axis: 0 at `lo`, 1 at `hi` (outside for
    /// values outside; NaN for `v ≤ 0` on a log axis).
    pub fn fraction(&self, v: f64) -> f64 {
        if self.log {
            if v <= 0.0 {
                return f64::NAN;
            }
            (v.log10() - self.lo.log10()) / (self.hi.log10() - self.lo.log10())
        } else {
            (v - self.lo) / (self.hi - self.lo)
        }
    }

    /// Whether `v` can be placed on this axis.
    pub fn accepts(&self, v: f64) -> bool {
        v.is_finite() && (!self.log || v > 0.0)
    }
}

/// A tick label: 4 significant digits, scientific outside [1e-3, 1e5)
/// ([`output::legend_number`]).
pub fn tick_label(v: f64) -> String {
    legend_number(v as f32)
}

// ---------------------------------------------------------------------------
// Layout
// ---------------------------------------------------------------------------

/// Where everything goes, in pixels of a `width` x `height` canvas.
#[derive(Clone, Debug, PartialEq)]
pub struct PlotLayout {
    pub width: u32,
    pub height: u32,
    /// Font scale (glyphs are 5·scale x 7·scale, 6·scale apart).
    pub scale: u32,
    /// The plot area, inclusive pixel bounds: data at `x.lo` lands on column
    /// `left`, `x.hi` on `right`, `y.hi` on row `top`, `y.lo` on `bottom`.
    pub left: u32,
    pub top: u32,
    pub right: u32,
    pub bottom: u32,
    pub x: Axis,
    pub y: Axis,
    /// Legend entries: index of the series and the top-left of its entry.
    pub legend: Vec<(usize, u32, u32)>,
}

impl PlotLayout {
    /// The column (fractional) of data value `x`.
    pub fn x_to_px(&self, x: f64) -> f64 {
        self.left as f64 + self.x.fraction(x) * (self.right as f64 - self.left as f64)
    }
    /// The row (fractional) of data value `y`; larger `y` is higher up.
    pub fn y_to_px(&self, y: f64) -> f64 {
        self.bottom as f64 - self.y.fraction(y) * (self.bottom as f64 - self.top as f64)
    }
}

const LEGEND_SAMPLE: u32 = 18; // line sample length in font units (· scale)

/// The layout of [`line_plot`] for these arguments.
pub fn plot_layout(
    series: &[Series],
    x_label: &str,
    y_label: &str,
    log_x: bool,
    width: u32,
    height: u32,
) -> PlotLayout {
    let s = if width >= 800 && height >= 500 { 2 } else { 1 };
    let pad = 6 * s;
    let text_h = 7 * s;

    // Data ranges.
    let (mut x0, mut x1, mut y0, mut y1) = (f64::INFINITY, f64::NEG_INFINITY, f64::INFINITY, f64::NEG_INFINITY);
    for p in series.iter().flat_map(|se| se.points.iter()) {
        let (x, y) = *p;
        if !x.is_finite() || !y.is_finite() || (log_x && x <= 0.0) {
            continue;
        }
        x0 = x0.min(x);
        x1 = x1.max(x);
        y0 = y0.min(y);
        y1 = y1.max(y);
    }
    let x_axis = if log_x { Axis::log10(x0, x1) } else { Axis::linear(x0, x1, 6) };
    let y_axis = Axis::linear(y0, y1, 5);

    // Legend: entries left to right, wrapping.
    let mut legend = Vec::new();
    let entry_w = |name: &str| (LEGEND_SAMPLE + 4) * s + text_width(&name.to_uppercase(), s);
    let (mut lx, mut ly) = (pad, pad);
    let line_h = text_h + 5 * s;
    let mut rows = 0;
    for (i, se) in series.iter().enumerate() {
        if se.name.is_empty() {
            continue;
        }
        let w = entry_w(&se.name);
        if rows == 0 {
            rows = 1;
        } else if lx + w > width.saturating_sub(pad) && lx > pad {
            lx = pad;
            ly += line_h;
            rows += 1;
        }
        legend.push((i, lx, ly));
        lx += w + 12 * s;
    }
    let legend_h = rows * line_h;

    // Margins.
    let y_labels_w = y_axis.ticks.iter().map(|&v| text_width(&tick_label(v), s)).max().unwrap_or(0);
    let y_title_w = if text_width(y_label, s) > 0 { text_h + 5 * s } else { 0 };
    let left = pad + y_title_w + y_labels_w + 3 * s + 3 * s;
    let last_x_w = x_axis.ticks.last().map(|&v| text_width(&tick_label(v), s)).unwrap_or(0);
    let right_margin = pad.max(last_x_w / 2 + 2 * s);
    let top = pad + legend_h + text_h / 2 + 2 * s;
    let x_title_h = if text_width(x_label, s) > 0 { text_h + 5 * s } else { 0 };
    let bottom_margin = 3 * s + 3 * s + text_h + x_title_h + pad;

    let right = width.saturating_sub(right_margin + 1).max(left + 1);
    let bottom = height.saturating_sub(bottom_margin + 1).max(top + 1);
    PlotLayout { width, height, scale: s, left, top, right, bottom, x: x_axis, y: y_axis, legend }
}

// ---------------------------------------------------------------------------
// Drawing
// ---------------------------------------------------------------------------

struct Canvas {
    img: Rgb8Image,
}

impl Canvas {
    fn put(&mut self, x: i64, y: i64, c: [u8; 3]) {
        if x >= 0 && y >= 0 && (x as u64) < self.img.width as u64 && (y as u64) < self.img.height as u64 {
            let i = (y as usize * self.img.width as usize + x as usize) * 3;
            self.img.data[i..i + 3].copy_from_slice(&c);
        }
    }
    fn rect(&mut self, x: i64, y: i64, w: i64, h: i64, c: [u8; 3]) {
        for yy in y..y + h {
            for xx in x..x + w {
                self.put(xx, yy, c);
            }
        }
    }
    /// `text` in the 5x7 font, top-left at (x, y); rotated a quarter turn
    /// counter-clockwise (reading upwards, (x, y) then the top-left of the
    /// turned text's box) when `vertical`.
    fn text(&mut self, x: i64, y: i64, text: &str, s: u32, c: [u8; 3], vertical: bool) {
        let s = s as i64;
        let tw = text_width(text, s as u32) as i64;
        let mut cx = 0i64;
        for ch in text.chars() {
            let Some(g) = glyph(ch) else { continue };
            for (row, bits) in g.iter().enumerate() {
                for col in 0..5i64 {
                    if bits & (0x10 >> col) != 0 {
                        let hx = cx + col * s;
                        let hy = row as i64 * s;
                        if vertical {
                            // (hx, hy) → (hy, tw − 1 − hx), block by block.
                            self.rect(x + hy, y + tw - hx - s, s, s, c);
                        } else {
                            self.rect(x + hx, y + hy, s, s, c);
                        }
                    }
                }
            }
            cx += 6 * s;
        }
    }
}

/// A line of thickness `s` from (x0, y0) to (x1, y1), only inside `clip`
/// (left, top, right, bottom, inclusive).
fn line(cv: &mut Canvas, (x0, y0): (f64, f64), (x1, y1): (f64, f64), s: u32, c: [u8; 3], clip: (i64, i64, i64, i64)) {
    let n = (x1 - x0).abs().max((y1 - y0).abs()).ceil().clamp(1.0, 1e6) as i64;
    let off = (s as i64 - 1) / 2;
    for i in 0..=n {
        let t = i as f64 / n as f64;
        let x = (x0 + (x1 - x0) * t).round() as i64 - off;
        let y = (y0 + (y1 - y0) * t).round() as i64 - off;
        for yy in y..y + s as i64 {
            for xx in x..x + s as i64 {
                if xx >= clip.0 && xx <= clip.2 && yy >= clip.1 && yy <= clip.3 {
                    cv.put(xx, yy, c);
                }
            }
        }
    }
}

/// Marker `shape` (cycled per series: square, circle, triangle, diamond,
/// cross) of radius `r` centred at (cx, cy).
fn marker(cv: &mut Canvas, cx: f64, cy: f64, r: i64, shape: usize, c: [u8; 3]) {
    let (cx, cy) = (cx.round() as i64, cy.round() as i64);
    for dy in -r..=r {
        for dx in -r..=r {
            let on = match shape % 5 {
                0 => true,
                1 => dx * dx + dy * dy <= r * r + r / 2,
                2 => 2 * dx.abs() <= dy + r, // apex up
                3 => dx.abs() + dy.abs() <= r,
                _ => (dx - dy).abs() <= r / 3 || (dx + dy).abs() <= r / 3,
            };
            if on {
                cv.put(cx + dx, cy + dy, c);
            }
        }
    }
}

/// The plot of `series` (one [`PALETTE`] colour and marker shape each, in
/// order), `width` x `height` pixels: light gridlines at the major ticks
/// (and the decades' 2…9 on a log x axis), the axes' box with outward ticks
/// and their labels, `x_label` under the x axis, `y_label` turned along the
/// y axis, and a legend above the plot (series with an empty name are left
/// out of it). Lower-case letters other than `e` are drawn as capitals.
pub fn line_plot(series: &[Series], x_label: &str, y_label: &str, log_x: bool, width: u32, height: u32) -> Rgb8Image {
    let lay = plot_layout(series, x_label, y_label, log_x, width, height);
    let data = BG.iter().copied().cycle().take(width as usize * height as usize * 3).collect();
    let mut cv = Canvas { img: Rgb8Image { width, height, data } };
    let s = lay.scale;
    let si = s as i64;
    let (l, t, r, b) = (lay.left as i64, lay.top as i64, lay.right as i64, lay.bottom as i64);
    let clip = (l, t, r, b);

    // Gridlines: minor first, then major.
    for &v in &lay.x.minor {
        let px = lay.x_to_px(v).round() as i64;
        cv.rect(px, t, 1, b - t + 1, GRID_MINOR);
    }
    for &v in &lay.x.ticks {
        let px = lay.x_to_px(v).round() as i64;
        cv.rect(px, t, 1, b - t + 1, GRID);
    }
    for &v in &lay.y.ticks {
        let py = lay.y_to_px(v).round() as i64;
        cv.rect(l, py, r - l + 1, 1, GRID);
    }

    // The axes' box, under the data.
    cv.rect(l, t, r - l + 1, si, AXIS);
    cv.rect(l, b - si + 1, r - l + 1, si, AXIS);
    cv.rect(l, t, si, b - t + 1, AXIS);
    cv.rect(r - si + 1, t, si, b - t + 1, AXIS);

    // Series: lines, then markers on top.
    for (i, se) in series.iter().enumerate() {
        let c = PALETTE[i % PALETTE.len()];
        let mut prev: Option<(f64, f64)> = None;
        for &(x, y) in &se.points {
            if !lay.x.accepts(x) || !y.is_finite() {
                prev = None;
                continue;
            }
            let p = (lay.x_to_px(x), lay.y_to_px(y));
            if let Some(q) = prev {
                line(&mut cv, q, p, s, c, clip);
            }
            prev = Some(p);
        }
    }
    for (i, se) in series.iter().enumerate() {
        let c = PALETTE[i % PALETTE.len()];
        for &(x, y) in se.points.iter().filter(|p| lay.x.accepts(p.0) && p.1.is_finite()) {
            marker(&mut cv, lay.x_to_px(x), lay.y_to_px(y), 3 * si, i, c);
        }
    }

    // Ticks and tick labels.
    let text_h = 7 * si;
    let label_y = b + 1 + 3 * si + 3 * si;
    let mut last_right = i64::MIN;
    for &v in &lay.x.ticks {
        let px = lay.x_to_px(v).round() as i64;
        cv.rect(px - (si - 1) / 2, b + 1, si, 3 * si, AXIS);
        let lab = tick_label(v);
        let w = text_width(&lab, s) as i64;
        let x = (px - w / 2).max(0);
        if x > last_right + 3 * si {
            cv.text(x, label_y, &lab, s, FG, false);
            last_right = x + w;
        }
    }
    let mut last_top = i64::MAX;
    for &v in &lay.y.ticks {
        let py = lay.y_to_px(v).round() as i64;
        cv.rect(l - 3 * si, py - (si - 1) / 2, 3 * si, si, AXIS);
        let lab = tick_label(v);
        let w = text_width(&lab, s) as i64;
        let y = py - text_h / 2;
        if y + text_h + 2 * si < last_top {
            cv.text(l - 3 * si - 3 * si - w, y, &lab, s, FG, false);
            last_top = y;
        }
    }

    // Axis titles.
    let xl = x_label.to_uppercase();
    let xw = text_width(&xl, s) as i64;
    if xw > 0 {
        let x = ((l + r) / 2 - xw / 2).max(0);
        cv.text(x, label_y + text_h + 5 * si, &xl, s, FG, false);
    }
    let yl = y_label.to_uppercase();
    let yw = text_width(&yl, s) as i64;
    if yw > 0 {
        let y = ((t + b) / 2 - yw / 2).max(0);
        cv.text(6 * si, y, &yl, s, FG, true);
    }

    // Legend.
    for &(i, x, y) in &lay.legend {
        let c = PALETTE[i % PALETTE.len()];
        let (x, y) = (x as i64, y as i64);
        let mid = y + text_h / 2;
        let full = (0, 0, i64::MAX, i64::MAX);
        line(&mut cv, (x as f64, mid as f64), ((x + LEGEND_SAMPLE as i64 * si) as f64, mid as f64), s, c, full);
        marker(&mut cv, (x + LEGEND_SAMPLE as i64 * si / 2) as f64, mid as f64, 3 * si, i, c);
        cv.text(x + (LEGEND_SAMPLE as i64 + 4) * si, y, &series[i].name.to_uppercase(), s, FG, false);
    }
    cv.img
}

/// Writes [`line_plot`] as a PNG to `path` through
/// [`output::write_bytes_atomic`] (a failed write leaves no partial file).
/// Errors, naming the file, for a canvas under 64 x 48 pixels.
pub fn write_plot(
    series: &[Series],
    x_label: &str,
    y_label: &str,
    log_x: bool,
    width: u32,
    height: u32,
    path: &Path,
) -> Result<(), OutputError> {
    if width < 64 || height < 48 {
        return Err(OutputError::Encode {
            path: path.to_path_buf(),
            message: format!("plot of {width}x{height} pixels is too small (at least 64x48)"),
        });
    }
    let img = line_plot(series, x_label, y_label, log_x, width, height);
    output::write_bytes_atomic(path, &encode_rgb8_png(&img, path)?)
}

/// The PNG bytes of an 8-bit RGB raster; `path` only names the file in errors.
pub fn encode_rgb8_png(img: &Rgb8Image, path: &Path) -> Result<Vec<u8>, OutputError> {
    use image::ImageEncoder;
    let mut out = Vec::new();
    image::codecs::png::PngEncoder::new(&mut out)
        .write_image(&img.data, img.width, img.height, image::ExtendedColorType::Rgb8)
        .map_err(|e| OutputError::Encode { path: path.to_path_buf(), message: format!("PNG encoding failed: {e}") })?;
    Ok(out)
}

// ---------------------------------------------------------------------------
// Font
// ---------------------------------------------------------------------------

/// Width in pixels of `text` drawn at `scale` (characters without a glyph
/// take none).
pub fn text_width(text: &str, scale: u32) -> u32 {
    let n = text.chars().filter(|&c| glyph(c).is_some()).count() as u32;
    if n == 0 {
        0
    } else {
        n * 6 * scale - scale
    }
}

use crate::output::glyph;
