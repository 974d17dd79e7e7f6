//! The exact film of WHITTED.md §7, shared by both engines.
//!
//! Every deposit (a channel value `c`) is turned into a fixed-point integer,
//! `round(c · 2^32)` (round half away from zero), clamped to ±2^94, and added
//! to an `i128`. Integer addition is associative, so the sum — and the pixel
//! — does not depend on the order in which deposits arrive: the recursive
//! reference adds them depth-first, the wavefront engine wave by wave, and
//! both get the same bits. 32 fractional bits resolve 2.3e-10.
//!
//! The sum can still leave the `i128` range: 2^33 deposits of 2^94 make
//! 2^127 (a deep ray tree under a very bright light, times many samples).
//! So each channel adds with wrapping and counts its wraps in a carry:
//! `sum + carry·2^128` is the exact integer sum, in every order (wrapping
//! addition is associative too, and the pair is fixed by the exact sum). A
//! channel whose carry is not 0 is saturated: it resolves to ±∞, which
//! `--check-finite` reports like any non-finite pixel. Otherwise a pixel's
//! value is the sum divided by `spp`, rounded once (to nearest, ties to
//! even) to f32 by [`fixed_to_f32`].

use crate::math::lanes::{Real, F8, LANES};
use crate::math::vec::{Vec3, V3};

/// Fractional bits of the fixed-point film.
pub const FRAC_BITS: u32 = 32;
const SCALE: f64 = (1u64 << FRAC_BITS) as f64;
/// Deposits are clamped to ±2^94 in fixed-point units (2^62 in radiance), so
/// that one deposit always fits; fewer than 2^33 of them fit an i128
/// (2^33 · 2^94 = 2^127 is one more than `i128::MAX`), and more are caught
/// by [`PixelSum`]'s carry.
const LIMIT: f64 = 19_807_040_628_566_084_398_385_987_584.0;

/// One channel value as a fixed-point integer: `round(c · 2^32)`, clamped;
/// NaN becomes 0 (the finite checks report NaN separately).
#[inline(always)]
pub fn to_fixed(c: f32) -> i128 {
    // f32 → f64 is exact and so is the power-of-two scale; one rounding.
    let x = (c as f64 * SCALE).round();
    // NaN stays NaN (and becomes 0 below), as `clamp` keeps it.
    let x = x.clamp(-LIMIT, LIMIT);
    // Most deposits fit an i64; its conversion is one instruction, i128's a libcall.
    if x.abs() < 9.2e18 {
        x as i64 as i128
    } else {
        x as i128
    }
}

/// Below this magnitude a channel value `c` has `|c·2^32| < 2^51`:
/// [`to_fixed8`] converts it exactly.
const SMALL: f32 = 524_288.0; // 2^19

/// [`to_fixed`] of eight values, each below [`SMALL`] in magnitude (so the
/// clamp does nothing and the result fits an `i64`): per lane
/// `round(c·2^32)`, half away from zero, the same integers. With AVX2 four
/// lanes at a time in `f64`: `t = trunc(x)`, `x − t` (exact), one added
/// away from zero where `|x − t| ≥ 1/2`; then `r + 1.5·2^52` holds the
/// integer `r` in its low mantissa bits (`|r| < 2^51`). Elsewhere lane by
/// lane by [`to_fixed`].
#[inline(always)]
fn to_fixed8(c: F8) -> [i64; LANES] {
    #[cfg(target_feature = "avx2")]
    {
        use core::arch::x86_64::*;
        let v: __m256 = bytemuck::cast(c);
        // SAFETY: the crate is built with AVX2 here; register operations only.
        unsafe {
            let half = |h: __m128| -> __m256i {
                let x = _mm256_mul_pd(_mm256_cvtps_pd(h), _mm256_set1_pd(SCALE));
                let t = _mm256_round_pd::<{ _MM_FROUND_TO_ZERO | _MM_FROUND_NO_EXC }>(x);
                let sign = _mm256_set1_pd(-0.0);
                let frac = _mm256_andnot_pd(sign, _mm256_sub_pd(x, t));
                let up = _mm256_cmp_pd::<_CMP_GE_OQ>(frac, _mm256_set1_pd(0.5));
                let away = _mm256_or_pd(_mm256_and_pd(x, sign), _mm256_set1_pd(1.0));
                let r = _mm256_add_pd(t, _mm256_and_pd(up, away));
                let magic = _mm256_set1_pd(6_755_399_441_055_744.0); // 1.5·2^52
                _mm256_sub_epi64(_mm256_castpd_si256(_mm256_add_pd(r, magic)), _mm256_castpd_si256(magic))
            };
            let (lo, hi) = (half(_mm256_castps256_ps128(v)), half(_mm256_extractf128_ps::<1>(v)));
            let (lo, hi): ([i64; 4], [i64; 4]) = (bytemuck::cast(lo), bytemuck::cast(hi));
            [lo[0], lo[1], lo[2], lo[3], hi[0], hi[1], hi[2], hi[3]]
        }
    }
    #[cfg(not(target_feature = "avx2"))]
    {
        c.to_array().map(|x| to_fixed(x) as i64)
    }
}

/// `film[pixel[l]].deposit(c_l)` for each lane `l` set in `lanes`, in lane
/// order: the same sums, carries and flags bit for bit. When every such
/// channel is below 2^19 in magnitude (finite, so no flag to raise) the
/// conversions run eight at a time (with AVX2); otherwise each lane
/// deposits alone.
#[inline(always)]
pub fn deposit8(film: &mut [PixelSum], pixel: &[u32; LANES], lanes: u32, c: V3<F8>) {
    let lanes = lanes & ((1 << LANES) - 1);
    let small = F8::splat(SMALL);
    let ok = c.x.abs().lt(small) & c.y.abs().lt(small) & c.z.abs().lt(small);
    if ok.move_mask() as u32 & lanes != lanes {
        let (x, y, z) = (c.x.to_array(), c.y.to_array(), c.z.to_array());
        let mut bits = lanes;
        while bits != 0 {
            let l = bits.trailing_zeros() as usize;
            bits &= bits - 1;
            film[pixel[l] as usize].deposit(V3::new(x[l], y[l], z[l]));
        }
        return;
    }
    let (fx, fy, fz) = (to_fixed8(c.x), to_fixed8(c.y), to_fixed8(c.z));
    let mut bits = lanes;
    while bits != 0 {
        let l = bits.trailing_zeros() as usize;
        bits &= bits - 1;
        let s = &mut film[pixel[l] as usize];
        add_exact(&mut s.r, &mut s.carry[0], fx[l] as i128);
        add_exact(&mut s.g, &mut s.carry[1], fy[l] as i128);
        add_exact(&mut s.b, &mut s.carry[2], fz[l] as i128);
    }
}

/// `n / (spp · 2^32)` correctly rounded to f32 (round to nearest, ties to even).
///
/// With `a = |n|` shifted left by `s` bits, `q = ⌊a·2^s / spp⌋` is brought to
/// between 2^25 and 2^53 (extra low bits fold into a sticky bit); then
/// `x = 2q + sticky` is exact in f64 and has the same f32 rounding as the
/// true quotient, because the true value lies strictly between `2q` and
/// `2q + 2` exactly when the sticky bit is set and `q ≥ 2^24`. Scaling by a
/// power of two is exact, so the final `as f32` is the one rounding.
#[inline(always)]
pub fn fixed_to_f32(n: i128, spp: u32) -> f32 {
    let spp = spp.max(1);
    if spp.is_power_of_two() && n.unsigned_abs() < (1u128 << 53) {
        // |n| < 2^53 is exact in f64 and so is the power-of-two scale
        // 2^-(32 + log2 spp): the conversion to f32 is the one rounding
        // (and 0 stays +0).
        let scale = f64::from_bits(((1023 - FRAC_BITS as i32 - spp.trailing_zeros() as i32) as u64) << 52);
        return (n as i64 as f64 * scale) as f32; // via i64: one instruction, not a libcall
    }
    fixed_to_f32_divided(n, spp)
}

/// [`fixed_to_f32`] for the rest: a large sum, or `spp` not a power of two
/// (out of line, so that the common case inlines small).
#[inline(never)]
fn fixed_to_f32_divided(n: i128, spp: u32) -> f32 {
    if n == 0 {
        return 0.0;
    }
    let a = n.unsigned_abs();
    let d = spp as u128;
    let a_bits = 128 - a.leading_zeros() as i32;
    let d_bits = 128 - d.leading_zeros() as i32;
    // Shift so that the quotient has at least 26 bits (and at most 28 + a few).
    let s = (26 + d_bits - a_bits).max(0);
    let num = a << s; // a_bits + s ≤ max(a_bits, 26 + 17) < 128
    let (mut q, r) = if d.is_power_of_two() {
        // spp = 1, 2, 4, …: a shift, and the shifted-out bits are the sticky bit.
        let k = d.trailing_zeros();
        (num >> k, num & (d - 1) != 0)
    } else if num <= u64::MAX as u128 {
        let (nu, du) = (num as u64, d as u64);
        ((nu / du) as u128, !nu.is_multiple_of(du))
    } else {
        (num / d, !num.is_multiple_of(d))
    };
    let mut sticky = r;
    let mut e = -(s + FRAC_BITS as i32);
    let q_bits = 128 - q.leading_zeros() as i32;
    if q_bits > 52 {
        let k = q_bits - 52;
        sticky |= q & ((1u128 << k) - 1) != 0;
        q >>= k;
        e += k;
    }
    let x = (2 * q as u64 + sticky as u64) as f64;
    // 2^(e−1) built from its bits (e stays far inside the normal range).
    let scale = f64::from_bits(((1023 + e - 1) as u64) << 52);
    let v = (x * scale) as f32;
    if n < 0 {
        -v
    } else {
        v
    }
}

/// The running exact sum of one pixel's deposits: per channel, the exact
/// integer is `r + carry[0]·2^128` (and so on), see the module docs.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct PixelSum {
    pub r: i128,
    pub g: i128,
    pub b: i128,
    /// Wraps of `r`, `g`, `b` past the `i128` range (+1 upward, −1 downward).
    /// Each takes at least 2^33 deposits, so an `i32` cannot overflow.
    pub carry: [i32; 3],
    /// Some deposit held NaN or ±∞: the pixel resolves to NaN, so that
    /// `--check-finite` reports it instead of the film hiding it.
    pub non_finite: bool,
}

/// `*sum += x` with wrapping, counting a wrap in `carry`: the exact value
/// `sum + carry·2^128` grows by exactly `x`.
#[inline(always)]
fn add_exact(sum: &mut i128, carry: &mut i32, x: i128) {
    let (v, wrapped) = sum.overflowing_add(x);
    *sum = v;
    if wrapped {
        // Only a positive `x` wraps upward, a negative one downward.
        *carry += if x > 0 { 1 } else { -1 };
    }
}

impl PixelSum {
    /// Add one contribution `c` (already the product `T ⊙ …`).
    #[inline(always)]
    pub fn deposit(&mut self, c: Vec3) {
        self.non_finite |= !c.is_finite();
        add_exact(&mut self.r, &mut self.carry[0], to_fixed(c.x));
        add_exact(&mut self.g, &mut self.carry[1], to_fixed(c.y));
        add_exact(&mut self.b, &mut self.carry[2], to_fixed(c.z));
    }
    #[inline(always)]
    pub fn add(&mut self, o: &PixelSum) {
        add_exact(&mut self.r, &mut self.carry[0], o.r);
        add_exact(&mut self.g, &mut self.carry[1], o.g);
        add_exact(&mut self.b, &mut self.carry[2], o.b);
        for k in 0..3 {
            self.carry[k] += o.carry[k];
        }
        self.non_finite |= o.non_finite;
    }
    /// Some channel's exact sum left the `i128` range.
    pub fn saturated(&self) -> bool {
        self.carry != [0; 3]
    }
    /// The pixel value: the sum over `spp` samples divided by `spp`; NaN if a
    /// deposit was not finite; ±∞ in a saturated channel.
    #[inline(always)]
    pub fn resolve(&self, spp: u32) -> Vec3 {
        let spp = spp.max(1);
        // The common case, tested for the whole pixel at once: finite
        // deposits, no wrap, every sum strictly within ±2^53, `spp` a power of
        // two. Then each channel is `fixed_to_f32`'s first case: the sum is
        // exact in f64, the scale 2^-(32 + log2 spp) exact, one rounding.
        // A sum lies strictly within ±2^53 when it fits an i64 (its high
        // word is its low word's sign) and its low word plus 2^53 − 1 is
        // below 2^54 − 1 as an unsigned integer. Each test gives a word that
        // is zero when it passes; the OR of all of them is tested once,
        // without a branch per channel.
        let outside = |n: i128| {
            let (lo, hi) = (n as i64, (n >> 64) as i64);
            (hi ^ (lo >> 63)) as u64 | ((lo as u64).wrapping_add((1 << 53) - 1) >= (1 << 54) - 1) as u64
        };
        let flags = (self.carry[0] | self.carry[1] | self.carry[2]) as u32 as u64 | self.non_finite as u64;
        if spp.is_power_of_two() && (flags | outside(self.r) | outside(self.g) | outside(self.b)) == 0 {
            let scale = f64::from_bits(((1023 - FRAC_BITS as i32 - spp.trailing_zeros() as i32) as u64) << 52);
            let channel = |n: i128| (n as i64 as f64 * scale) as f32;
            return V3::new(channel(self.r), channel(self.g), channel(self.b));
        }
        self.resolve_rest(spp)
    }

    /// [`Self::resolve`] for the rest (out of line).
    #[inline(never)]
    fn resolve_rest(&self, spp: u32) -> Vec3 {
        if self.non_finite {
            return V3::new(f32::NAN, f32::NAN, f32::NAN);
        }
        let channel = |sum: i128, carry: i32| match carry.signum() {
            1 => f32::INFINITY,
            -1 => f32::NEG_INFINITY,
            _ => fixed_to_f32(sum, spp),
        };
        V3::new(channel(self.r, self.carry[0]), channel(self.g, self.carry[1]), channel(self.b, self.carry[2]))
    }
}

/// A finished linear-RGB f32 image, row 0 at the top.
#[derive(Clone, Debug, PartialEq)]
pub struct Image {
    pub width: u32,
    pub height: u32,
    pub pixels: Vec<[f32; 3]>,
}

impl Image {
    pub fn new(width: u32, height: u32) -> Self {
        Image { width, height, pixels: vec![[0.0; 3]; width as usize * height as usize] }
    }
    #[inline]
    pub fn get(&self, x: u32, y: u32) -> [f32; 3] {
        self.pixels[(y * self.width + x) as usize]
    }
    #[inline]
    pub fn set(&mut self, x: u32, y: u32, c: Vec3) {
        self.pixels[(y * self.width + x) as usize] = c.to_array();
    }
    /// Bitwise equality of every channel (`to_bits`, so −0 ≠ +0 and NaN = NaN).
    pub fn bits_equal(&self, o: &Image) -> bool {
        self.width == o.width
            && self.height == o.height
            && self.pixels.iter().zip(&o.pixels).all(|(a, b)| a.iter().zip(b).all(|(x, y)| x.to_bits() == y.to_bits()))
    }
    /// Pixels whose bits differ, as `(x, y)`, in scan order.
    pub fn diff_pixels(&self, o: &Image) -> Vec<(u32, u32)> {
        let mut v = Vec::new();
        for y in 0..self.height.min(o.height) {
            for x in 0..self.width.min(o.width) {
                let (a, b) = (self.get(x, y), o.get(x, y));
                if a.iter().zip(&b).any(|(p, q)| p.to_bits() != q.to_bits()) {
                    v.push((x, y));
                }
            }
        }
        v
    }
    /// First pixel holding NaN or ±∞, if any.
    pub fn first_non_finite(&self) -> Option<(u32, u32, [f32; 3])> {
        self.pixels
            .iter()
            .position(|p| p.iter().any(|c| !c.is_finite()))
            .map(|i| ((i as u32) % self.width, (i as u32) / self.width, self.pixels[i]))
    }
}
