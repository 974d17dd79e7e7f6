//! The project's one pseudo-random source: SplitMix64 (Steele, Lea and Flood
//! 2014). [`mix64`] hashes a counter (the camera's sample offsets, the test
//! scenes' generator); [`SplitMix64`] steps a state (the `gen` command's
//! scene layouts). Both give the same numbers on every machine.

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
