//! HDR latitude–longitude environment maps, read from `.exr` or `.hdr`.
//! Row 0 is the zenith, the last row the nadir; the centre column looks along
//! the dome's forward axis (−z with y up). Negative texels (DWA ringing) are
//! clamped to 0; non-finite ones are refused.

use crate::math::vec::{Vec3, V3};
use std::path::Path;

#[derive(Clone, Debug)]
pub struct EnvMap {
    pub width: usize,
    pub height: usize,
    pub texels: Vec<Vec3>,
}

impl EnvMap {
    /// Load a map; the error is one line naming the problem (the caller adds the file).
    pub fn load(path: &Path) -> Result<EnvMap, String> {
        EnvMap::load_within(path, u64::MAX)
    }

    /// [`EnvMap::load`], refusing from the file's header, before decoding, a
    /// map whose decoding would take more than `max_bytes`: a small
    /// compressed file can declare a huge image.
    pub fn load_within(path: &Path, max_bytes: u64) -> Result<EnvMap, String> {
        let ext = path.extension().and_then(|e| e.to_str()).unwrap_or("").to_ascii_lowercase();
        if !path.is_file() {
            return Err(format!("environment map '{}' not found", path.display()));
        }
        let (width, height) = match ext.as_str() {
            "exr" => exr_size(path)?,
            "hdr" => image::image_dimensions(path)
                .map(|(w, h)| (w as usize, h as usize))
                .map_err(|e| format!("cannot read environment map '{}': {e}", path.display()))?,
            _ => return Err(format!("environment map '{}' must be .exr or .hdr", path.display())),
        };
        let need = decode_bytes(&ext, width, height);
        if need > max_bytes {
            return Err(format!(
                "environment map '{}' declares {width}x{height} texels, which take {} MiB to decode, more than the {} MiB allowed (--max-memory, or the available memory)",
                path.display(),
                need >> 20,
                max_bytes >> 20
            ));
        }
        let (width, height, mut texels) = match ext.as_str() {
            "exr" => read_exr(path)?,
            _ => read_hdr(path)?,
        };
        if width == 0 || height == 0 {
            return Err(format!("environment map '{}' is empty", path.display()));
        }
        for t in texels.iter_mut() {
            if !t.is_finite() {
                return Err(format!("environment map '{}' holds a non-finite texel", path.display()));
            }
            *t = V3::new(t.x.max_cs0(), t.y.max_cs0(), t.z.max_cs0());
        }
        Ok(EnvMap { width, height, texels })
    }

    /// Nearest texel in direction `(x, y, z)` of the dome's frame (`y` up),
    /// unit length: `φ = atan2(x, −z) + rotation`, `θ = acos(y)`,
    /// column `⌊(φ/2π + ½)·W⌋ mod W`, row `⌊θ/π·H⌋`.
    pub fn lookup(&self, x: f32, y: f32, z: f32, rotation_deg: f32) -> Vec3 {
        let phi = x.atan2(-z) + rotation_deg.to_radians();
        let yc = y.clamp(-1.0, 1.0);
        let theta = yc.acos();
        let u = phi / std::f32::consts::TAU + 0.5;
        let u = u - u.floor();
        let col = ((u * self.width as f32) as usize).min(self.width - 1);
        let row = ((theta / std::f32::consts::PI * self.height as f32) as usize).min(self.height - 1);
        self.texels[row * self.width + col]
    }
}

trait Clamp0 {
    fn max_cs0(self) -> f32;
}
impl Clamp0 for f32 {
    /// `x > 0 ? x : 0`, so −0 and negatives both become +0.
    fn max_cs0(self) -> f32 {
        if self > 0.0 {
            self
        } else {
            0.0
        }
    }
}

type Texels = (usize, usize, Vec<Vec3>);

/// Peak bytes that decoding a `width` x `height` map takes: the texels
/// (12 bytes each), and for `.hdr` the decoder's own f32 image beside them.
pub fn decode_bytes(ext: &str, width: usize, height: usize) -> u64 {
    let per_texel: u64 = if ext == "hdr" { 24 } else { 12 };
    (width as u64).saturating_mul(height as u64).saturating_mul(per_texel)
}

/// The largest layer an EXR file declares, from its header alone.
fn exr_size(path: &Path) -> Result<(usize, usize), String> {
    let meta = exr::meta::MetaData::read_from_file(path, false)
        .map_err(|e| format!("cannot read environment map '{}': {e}", path.display()))?;
    let size = meta.headers.iter().map(|h| h.layer_size).max_by_key(|s| s.width() as u64 * s.height() as u64);
    size.map(|s| (s.width(), s.height())).ok_or_else(|| format!("environment map '{}' has no layer", path.display()))
}

fn read_exr(path: &Path) -> Result<Texels, String> {
    use exr::prelude::*;
    let image = read_first_rgba_layer_from_file(
        path,
        |resolution, _| {
            (resolution.width(), resolution.height(), vec![Vec3::ZERO; resolution.width() * resolution.height()])
        },
        |(w, _h, px): &mut (usize, usize, Vec<Vec3>), pos, (r, g, b, _a): (f32, f32, f32, f32)| {
            px[pos.y() * *w + pos.x()] = V3::new(r, g, b);
        },
    )
    .map_err(|e| format!("cannot read environment map '{}': {e}", path.display()))?;
    let (w, h, px) = image.layer_data.channel_data.pixels;
    Ok((w, h, px))
}

fn read_hdr(path: &Path) -> Result<Texels, String> {
    let img = image::open(path).map_err(|e| format!("cannot read environment map '{}': {e}", path.display()))?;
    let rgb = img.into_rgb32f();
    let (w, h) = (rgb.width() as usize, rgb.height() as usize);
    let px = rgb.pixels().map(|p| V3::new(p[0], p[1], p[2])).collect();
    Ok((w, h, px))
}
