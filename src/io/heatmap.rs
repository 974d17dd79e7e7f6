//! False-colour heat maps of per-pixel statistics (the `aov` command): each
//! value mapped through viridis over the finite [min, max] of the map, and
//! under the map a legend — the colour bar, ticks at both ends, min and max
//! under them and a label between. The colour map is `colorous`'s viridis
//! (d3's, after matplotlib); the text is drawn by plotters in the embedded
//! font ([`crate::io::font`]).

use crate::io::atomic::write_atomic_with;
use crate::io::encode::png_to;
use crate::io::error::{encode_err, OutputError};
use crate::io::font;
use image::{Rgb, RgbImage};
use plotters::prelude::*;
use std::path::Path;

/// Colour of non-finite values in a heat map.
pub const HEATMAP_NONFINITE: [u8; 3] = [255, 0, 255];
const LEGEND_BG: [u8; 3] = [24, 24, 24];
const LEGEND_FG: [u8; 3] = [255, 255, 255];

/// Viridis (perceptually uniform, dark purple → blue → green → yellow,
/// lightness increasing) at `t` in [0, 1] (clamped; NaN as 0), 8-bit sRGB.
pub fn viridis(t: f32) -> [u8; 3] {
    let t = if t.is_nan() { 0.0 } else { t.clamp(0.0, 1.0) };
    let c = colorous::VIRIDIS.eval_continuous(t as f64);
    [c.r, c.g, c.b]
}

/// A heat-map legend number: 4 significant digits, trailing zeros dropped,
/// scientific notation outside [1e-3, 1e5).
pub fn legend_number(v: f32) -> String {
    if v == 0.0 {
        return "0".into();
    }
    if !v.is_finite() {
        return String::new();
    }
    let a = v.abs() as f64;
    if (1e-3..1e5).contains(&a) {
        let decimals = (3 - a.log10().floor() as i32).max(0) as usize;
        let s = format!("{:.*}", decimals, v);
        if s.contains('.') {
            s.trim_end_matches('0').trim_end_matches('.').to_string()
        } else {
            s
        }
    } else {
        let s = format!("{:.3e}", v);
        match s.split_once('e') {
            Some((m, e)) => {
                let m = if m.contains('.') { m.trim_end_matches('0').trim_end_matches('.') } else { m };
                format!("{m}e{e}")
            }
            None => s,
        }
    }
}

/// The layout of a heat map's legend, in pixels, for a map `width` wide.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct HeatmapLayout {
    /// Canvas size; the map sits at the top, centred when the canvas is
    /// wider than the map (a narrow map still gets a readable legend).
    pub width: u32,
    pub height: u32,
    /// Left edge of the map.
    pub map_x: u32,
    /// The colour bar: left, top, width, height.
    pub bar: (u32, u32, u32, u32),
    /// Top of the tick-label text line.
    pub text_y: u32,
    /// The text's size in pixels (the font's em height).
    pub text_px: u32,
    /// 1, or 2 for maps at least 400 pixels wide: every length above scales with it.
    pub scale: u32,
}

/// The legend layout for a `width` x `height` map.
pub fn heatmap_layout(width: u32, height: u32) -> HeatmapLayout {
    let scale = if width >= 400 { 2 } else { 1 };
    let canvas_w = width.max(120 * scale);
    let pad = 3 * scale;
    let bar_h = 8 * scale;
    let tick_h = 2 * scale;
    let text_px = 11 * scale;
    let bar_y = height + pad;
    let text_y = bar_y + bar_h + tick_h + scale;
    let canvas_h = text_y + text_px + pad;
    HeatmapLayout {
        width: canvas_w,
        height: canvas_h,
        map_x: (canvas_w - width) / 2,
        bar: (pad, bar_y, canvas_w - 2 * pad, bar_h),
        text_y,
        text_px,
        scale,
    }
}

/// Finite minimum and maximum of `values` (`(0, 0)` when none is finite).
pub fn finite_range(values: &[f32]) -> (f32, f32) {
    let mut lo = f32::INFINITY;
    let mut hi = f32::NEG_INFINITY;
    for &v in values.iter().filter(|v| v.is_finite()) {
        if v < lo {
            lo = v;
        }
        if v > hi {
            hi = v;
        }
    }
    if lo > hi {
        (0.0, 0.0)
    } else {
        (lo, hi)
    }
}

fn fill_rect(img: &mut RgbImage, x0: u32, y0: u32, w: u32, h: u32, c: [u8; 3]) {
    for y in y0..(y0 + h).min(img.height()) {
        for x in x0..(x0 + w).min(img.width()) {
            img.put_pixel(x, y, Rgb(c));
        }
    }
}

/// The heat map of `values` (`width`·`height` of them, row 0 at the top) as
/// an RGB raster of [`heatmap_layout`]'s size: each value mapped by
/// [`viridis`] over the finite [min, max] (a constant map is drawn at
/// mid-scale; non-finite values in [`HEATMAP_NONFINITE`]), and below it a
/// legend: the colour bar with ticks at both ends, the min and max printed
/// under them and `label` in the middle (when it fits). Panics when
/// `values.len() != width·height`.
pub fn heatmap_image(values: &[f32], width: u32, height: u32, label: &str) -> RgbImage {
    assert_eq!(values.len(), width as usize * height as usize, "heat map needs width·height values");
    let lay = heatmap_layout(width, height);
    let mut img = RgbImage::from_pixel(lay.width, lay.height, Rgb(LEGEND_BG));
    let (lo, hi) = finite_range(values);
    let span = hi as f64 - lo as f64;
    let norm = |v: f32| -> f32 {
        if span > 0.0 {
            ((v as f64 - lo as f64) / span) as f32
        } else {
            0.5
        }
    };
    for y in 0..height {
        for x in 0..width {
            let v = values[(y * width + x) as usize];
            let c = if v.is_finite() { viridis(norm(v)) } else { HEATMAP_NONFINITE };
            img.put_pixel(lay.map_x + x, y, Rgb(c));
        }
    }
    // Colour bar and its end ticks.
    let (bx, by, bw, bh) = lay.bar;
    for i in 0..bw {
        let t = if bw > 1 { i as f32 / (bw - 1) as f32 } else { 0.0 };
        fill_rect(&mut img, bx + i, by, 1, bh, viridis(t));
    }
    let s = lay.scale;
    fill_rect(&mut img, bx, by + bh, s, 2 * s, LEGEND_FG);
    fill_rect(&mut img, bx + bw - s, by + bh, s, 2 * s, LEGEND_FG);
    draw_labels(&mut img, &lay, &legend_number(lo), &legend_number(hi), label);
    img
}

/// The min under the bar's left end, the max under its right end, and
/// `label` centred between them when it fits.
fn draw_labels(img: &mut RgbImage, lay: &HeatmapLayout, lo: &str, hi: &str, label: &str) {
    font::ensure_registered();
    let (w, h) = (img.width(), img.height());
    let root = BitMapBackend::with_buffer(img, (w, h)).into_drawing_area();
    let fg = RGBColor(LEGEND_FG[0], LEGEND_FG[1], LEGEND_FG[2]);
    let style = TextStyle::from((font::FAMILY, lay.text_px as f64).into_font()).color(&fg);
    let width_of = |t: &str| -> u32 {
        if t.is_empty() {
            0
        } else {
            root.estimate_text_size(t, &style).map(|(w, _)| w).unwrap_or(0)
        }
    };
    let (bx, _, bw, _) = lay.bar;
    let s = lay.scale;
    let y = lay.text_y as i32;
    let (lo_w, hi_w) = (width_of(lo), width_of(hi));
    let hi_x = (bx + bw).saturating_sub(hi_w).max(bx + lo_w + 2 * s);
    let lw = width_of(label);
    let free_from = bx + lo_w + 4 * s;
    let free_to = hi_x.saturating_sub(4 * s);
    let mut texts = vec![(lo, bx), (hi, hi_x)];
    if lw > 0 && free_to > free_from && lw <= free_to - free_from {
        let centre = lay.width.saturating_sub(lw) / 2;
        texts.push((label, centre.clamp(free_from, free_to - lw)));
    }
    for (t, x) in texts.into_iter().filter(|(t, _)| !t.is_empty()) {
        // Text that does not fit the canvas is cut, not an error.
        let _ = root.draw(&Text::new(t, (x as i32, y), style.clone()));
    }
    let _ = root.present();
}

/// Writes the heat map of `values` ([`heatmap_image`]) as a PNG to `path`
/// through [`write_atomic_with`]. Errors when `values.len()` is not
/// `width·height` or the map is empty.
pub fn write_heatmap(values: &[f32], width: u32, height: u32, path: &Path, label: &str) -> Result<(), OutputError> {
    if width == 0 || height == 0 {
        return Err(encode_err(path, format!("empty heat map ({width}x{height})")));
    }
    if values.len() != width as usize * height as usize {
        return Err(encode_err(
            path,
            format!(
                "heat map has {} values, expected {width}x{height} = {}",
                values.len(),
                width as usize * height as usize
            ),
        ));
    }
    let img = heatmap_image(values, width, height, label);
    write_atomic_with(path, |w| png_to(img.as_raw(), img.width(), img.height(), path, w))
}
