//! Primary rays (WHITTED.md §1), shared by both engines.
//!
//! `px = (2(x+sx)/W − 1)·h·a`, `py = (1 − 2(y+sy)/H)·h`,
//! `D = normalize((w + px·u) + py·v)`, origin `from`. Sample offsets `(sx, sy)`
//! are `(½, ½)` at one sample per pixel; otherwise they come from a
//! counter-based hash of (seed, pixel, sample), identical for every engine,
//! thread count, tile and crop.

use crate::math::lanes::Real;
use crate::math::vec::{normalize, Vec3, V3};
use crate::scene::CameraFrame;

pub use crate::math::rng::mix64;

/// The sample offset `(sx, sy) ∈ [0,1)²` of sample `k` of pixel `(x, y)`;
/// pixel coordinates are those of the full frame, never of a crop.
#[inline]
pub fn sample_offset(seed: u64, x: u32, y: u32, k: u32, spp: u32) -> (f32, f32) {
    if spp <= 1 {
        return (0.5, 0.5);
    }
    let key = mix64(seed ^ mix64(((y as u64) << 32 | x as u64) ^ mix64(k as u64)));
    let to_unit = |bits: u64| (bits >> 40) as f32 * (1.0 / (1u64 << 24) as f32);
    (to_unit(key), to_unit(mix64(key)))
}

/// Frame geometry for primary rays at the rendered resolution.
#[derive(Clone, Copy, Debug)]
pub struct PrimaryRays {
    pub frame: CameraFrame,
    pub width: f32,
    pub height: f32,
    pub aspect: f32,
    pub seed: u64,
    pub spp: u32,
}

impl PrimaryRays {
    pub fn new(frame: CameraFrame, width: u32, height: u32, spp: u32, seed: u64) -> Self {
        PrimaryRays {
            frame,
            width: width as f32,
            height: height as f32,
            aspect: width as f32 / height as f32,
            seed,
            spp,
        }
    }

    /// Origin and unit direction of sample `k` of full-frame pixel `(x, y)`.
    #[inline]
    pub fn ray(&self, x: u32, y: u32, k: u32) -> (Vec3, Vec3) {
        let (sx, sy) = sample_offset(self.seed, x, y, k, self.spp);
        (self.frame.origin, self.direction(x as f32 + sx, y as f32 + sy))
    }

    /// The direction of [`Self::ray`] at the sample position `(x + sx,
    /// y + sy)`, at any lane width: the wavefront engine makes eight eye
    /// rays at once with the reference's operations.
    #[inline(always)]
    pub fn direction<T: Real>(&self, xs: T, ys: T) -> V3<T> {
        let f = &self.frame;
        let (one, two, h) = (T::one(), T::splat(2.0), T::splat(f.h));
        let px = (two * xs / T::splat(self.width) - one) * h * T::splat(self.aspect);
        let py = (one - two * ys / T::splat(self.height)) * h;
        normalize(V3::splat(f.w) + V3::splat(f.u).scale(px) + V3::splat(f.v).scale(py))
    }
}
