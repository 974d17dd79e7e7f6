//! From linear radiance to 8-bit sRGB for `.png` (WHITTED.md §8):
//! `round(255 · srgb(clamp(tonemap(exposure · L), 0, 1)))` ([`to_srgb8`]).

use crate::frame::film::Image;
use std::sync::OnceLock;

/// Optional tone map for `.png`, applied to `exposure · L` before the clamp.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
#[cfg_attr(feature = "cli", derive(clap::ValueEnum))]
pub enum ToneMap {
    /// No tone map: clamp to [0, 1].
    #[default]
    None,
    /// Reinhard: `x / (1 + x)`.
    Reinhard,
    /// Narkowicz's ACES filmic fit:
    /// `x(2.51x + 0.03) / (x(2.43x + 0.59) + 0.14)`, capped at 1.
    Aces,
}

impl ToneMap {
    /// The tone curve at `x`. Negative and NaN inputs give 0. `Reinhard` and
    /// `Aces` are monotone non-decreasing and return a value in [0, 1];
    /// `None` returns `x` (the caller clamps).
    pub fn apply(self, x: f32) -> f32 {
        if x.is_nan() || x <= 0.0 {
            return 0.0;
        }
        match self {
            ToneMap::None => x,
            ToneMap::Reinhard => {
                if x.is_infinite() {
                    1.0
                } else {
                    let x = x as f64;
                    (x / (1.0 + x)) as f32
                }
            }
            ToneMap::Aces => {
                if x.is_infinite() {
                    1.0
                } else {
                    let x = x as f64;
                    let y = (x * (2.51 * x + 0.03)) / (x * (2.43 * x + 0.59) + 0.14);
                    y.min(1.0) as f32
                }
            }
        }
    }
}

/// Options of the 8-bit `.png` conversion (HDR formats ignore them).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct PngOptions {
    /// Linear scale applied before the tone map; 1 by default.
    pub exposure: f32,
    pub tonemap: ToneMap,
}

impl Default for PngOptions {
    fn default() -> Self {
        PngOptions { exposure: 1.0, tonemap: ToneMap::None }
    }
}

/// The standard sRGB transfer curve (IEC 61966-2-1) of a linear value in
/// [0, 1]: `12.92·L` for `L ≤ 0.0031308`, else `1.055·L^(1/2.4) − 0.055`.
pub fn srgb_encode(linear: f32) -> f32 {
    let l = linear as f64;
    let v = if l <= 0.0031308 { 12.92 * l } else { 1.055 * l.powf(1.0 / 2.4) - 0.055 };
    v as f32
}

/// `round(255 · srgb(x))` for `x` in [0, 1], by the formula (a `powf` per
/// call): the definition [`srgb8_of_unit`] must reproduce.
pub fn srgb8_of_unit_by_formula(x: f32) -> u8 {
    (255.0 * srgb_encode(x) as f64).round().clamp(0.0, 255.0) as u8
}

/// `t[k − 1]` = the least f32 `x` in [0, 1] with `round(255 · srgb(x)) ≥ k`,
/// for k = 1..=255, found once by bisection over the f32 bit patterns of
/// [0, 1] (which order like the values).
fn srgb8_thresholds() -> &'static [f32; 255] {
    static T: OnceLock<[f32; 255]> = OnceLock::new();
    T.get_or_init(|| {
        let one = 1.0f32.to_bits();
        std::array::from_fn(|i| {
            let k = i as u8 + 1;
            let (mut lo, mut hi) = (0u32, one); // q(hi) ≥ k (q(1) = 255)
            while lo < hi {
                let mid = lo + (hi - lo) / 2;
                if srgb8_of_unit_by_formula(f32::from_bits(mid)) >= k {
                    hi = mid;
                } else {
                    lo = mid + 1;
                }
            }
            f32::from_bits(lo)
        })
    })
}

/// `round(255 · srgb(x))` for `x` in [0, 1], without a `powf`: the number of
/// thresholds at or below `x`. Equal to [`srgb8_of_unit_by_formula`] for every
/// such `x`, because that is monotone non-decreasing in `x` (sRGB's curve is
/// increasing; adjacent f32 inputs are 2²⁹ f64 ulps apart, far more than
/// `powf`'s rounding error can undo, and the casts and the rounding keep the
/// order), so `q(x) ≥ k` exactly when `x ≥ t[k − 1]`.
pub fn srgb8_of_unit(x: f32) -> u8 {
    let t = srgb8_thresholds();
    // Binary search in eight fixed halvings (selects, not branches): after
    // the step of size `s`, `i` thresholds are known to be ≤ x.
    let mut i = 0usize;
    for s in [128, 64, 32, 16, 8, 4, 2, 1] {
        i += if t[i + s - 1] <= x { s } else { 0 };
    }
    i as u8
}

/// One linear channel as an 8-bit sRGB value:
/// `round(255 · srgb(clamp(tonemap(exposure · c), 0, 1)))`. NaN gives 0,
/// +∞ gives 255. The last step goes through [`srgb8_of_unit`]'s table.
pub fn to_srgb8(c: f32, opts: &PngOptions) -> u8 {
    let x = opts.tonemap.apply(opts.exposure * c);
    let x = if x.is_nan() { 0.0 } else { x.clamp(0.0, 1.0) };
    srgb8_of_unit(x)
}

/// The whole image as 8-bit sRGB, row 0 at the top, 3 bytes per pixel.
pub fn to_srgb8_image(img: &Image, opts: &PngOptions) -> Vec<u8> {
    img.pixels.iter().flat_map(|p| p.map(|c| to_srgb8(c, opts))).collect()
}
