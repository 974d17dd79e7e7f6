//! The project's one pseudo-random source: SplitMix64 (Steele, Lea and Flood
//! 2014). [`mix64`] hashes a counter (the camera's sample offsets);
//! [`SplitMix64`] steps a state (the `gen` command's scene layouts); [`Rng`]
//! hashes a stepped counter into f32 values and vectors (the tests' random
//! scenes and rays, the benches). All give the same numbers on every machine.

use crate::math::vec::{dot, normalize, Vec3, V3};

const GOLDEN: u64 = 0x9E37_79B9_7F4A_7C15;

/// SplitMix64's output function: a good 64-bit mix of its input.
#[inline]
fn finalize(mut z: u64) -> u64 {
    z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
    z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
    z ^ (z >> 31)
}

/// One SplitMix64 step from state `z`: `finalize(z + golden)`, a hash of a counter.
#[inline]
pub fn mix64(z: u64) -> u64 {
    finalize(z.wrapping_add(GOLDEN))
}

/// A SplitMix64 generator.
pub struct SplitMix64(pub u64);

impl SplitMix64 {
    pub fn next_u64(&mut self) -> u64 {
        self.0 = self.0.wrapping_add(GOLDEN);
        finalize(self.0)
    }
    /// Uniform in [0, 1), 53 bits.
    pub fn unit(&mut self) -> f64 {
        (self.next_u64() >> 11) as f64 * (1.0 / (1u64 << 53) as f64)
    }
    /// Uniform in [lo, hi).
    pub fn range(&mut self, lo: f64, hi: f64) -> f64 {
        lo + (hi - lo) * self.unit()
    }
    /// Uniform in 0..n (n > 0), by 128-bit multiply (no modulo bias worth
    /// caring about here).
    pub fn below(&mut self, n: u64) -> u64 {
        ((self.next_u64() as u128 * n as u128) >> 64) as u64
    }
}

/// A counter-based generator of f32 values and vectors for tests, benches
/// and fuzzing: the `k`-th draw is `mix64(mix64(seed ^ 0x5EED) + k)`.
pub struct Rng(u64);

impl Rng {
    pub fn new(seed: u64) -> Self {
        Rng(mix64(seed ^ 0x5EED))
    }
    pub fn next_u64(&mut self) -> u64 {
        self.0 = self.0.wrapping_add(1);
        mix64(self.0)
    }
    /// Uniform in `[0, 1)`, 24 bits.
    pub fn f(&mut self) -> f32 {
        (self.next_u64() >> 40) as f32 / (1u64 << 24) as f32
    }
    /// Uniform in `[a, b)`.
    pub fn range(&mut self, a: f32, b: f32) -> f32 {
        a + (b - a) * self.f()
    }
    /// In `0..n` (n > 0), by modulo.
    pub fn below(&mut self, n: u32) -> u32 {
        (self.next_u64() % n as u64) as u32
    }
    /// Each coordinate uniform in `[a, b)`.
    pub fn v3(&mut self, a: f32, b: f32) -> Vec3 {
        V3::new(self.range(a, b), self.range(a, b), self.range(a, b))
    }
    /// A uniformly distributed unit vector (rejection sampling in the cube).
    pub fn unit(&mut self) -> Vec3 {
        loop {
            let v = self.v3(-1.0, 1.0);
            let l = dot(v, v);
            if l > 1e-4 && l <= 1.0 {
                return normalize(v);
            }
        }
    }
    /// A colour with each channel in `[0.05, 1)`.
    pub fn color(&mut self) -> Vec3 {
        self.v3(0.05, 1.0)
    }
}
