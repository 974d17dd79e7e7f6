//! The lane abstraction: one formula, written once, evaluated either on a
//! scalar `f32` (the recursive reference, scalar fallbacks) or on eight rays
//! at a time in a [`F8`] (`wide::f32x8`, the wavefront kernels).
//!
//! Why the two widths give the same bits: every operation exposed here is a
//! correctly rounded IEEE-754 single-precision operation on both widths
//! (`+ − × ÷ √`), or an exact one (negation and `abs` flip or clear the sign
//! bit, comparisons, selects). Nothing approximate (`recip`, `rsqrt`, SIMD
//! `powf`/`exp`) and nothing fused (`mul_add`) is reachable through [`Real`];
//! `clippy.toml` bans them elsewhere. `min`/`max` are compare-and-select, so
//! NaN and ±0 choose the same operand on both widths. Comparisons are the
//! *ordered* IEEE predicates (false when either side is NaN), and "not equal"
//! is spelled `!eq` because `wide`'s `cmp_ne` is ordered while Rust's `!=` is
//! not.

use std::ops::{Add, BitAnd, BitOr, BitXor, Div, Mul, Not, Sub};
use wide::{CmpGt as _, CmpLt as _};

/// How many rays one SIMD vector holds. No bare 8 elsewhere.
pub const LANES: usize = 8;

/// [`Real::pow_where`] on eight lanes takes the 8-wide `pow` when more than
/// this many lanes want one (two `f64` halves cost about two scalar calls).
const POW8_MIN_LANES: u32 = 2;

/// Eight f32 lanes (AVX2 `__m256` on the machines this crate targets).
pub type F8 = wide::f32x8;
/// Eight i32 lanes, for primitive indices and other integers carried in lanes.
pub type I8 = wide::i32x8;

/// A real number of some lane width. See the module docs for why every
/// implementation must round exactly like the scalar one.
pub trait Real: Copy + Add<Output = Self> + Sub<Output = Self> + Mul<Output = Self> + Div<Output = Self> {
    /// Lanes per value: a kernel may skip its remaining work only when it
    /// is wide, where the scalar test's branch would cost more than it saves
    /// (the sphere's early exit: balls_s4's reference +5.8% instructions).
    const WIDTH: usize;
    /// Per-lane boolean.
    type Mask: Copy
        + std::fmt::Debug
        + BitAnd<Output = Self::Mask>
        + BitOr<Output = Self::Mask>
        + BitXor<Output = Self::Mask>
        + Not<Output = Self::Mask>;

    fn splat(v: f32) -> Self;
    /// Sign-bit flip (not `0 − x`, which would turn −0 into +0).
    fn neg(self) -> Self;
    /// Correctly rounded square root; NaN for negative input.
    fn sqrt(self) -> Self;
    fn abs(self) -> Self;
    /// `e^x` by [`crate::math::fmath::exp`] in every lane (the same bits at every width).
    fn exp(self) -> Self;
    /// `x^y` by [`crate::math::fmath::pow`] in every lane (the same bits at every width).
    fn pow(self, y: Self) -> Self;
    /// [`Real::pow`] in the lanes of `m`, `0` in the others (which are not
    /// computed: a caller that discards a lane does not pay for its pow).
    fn pow_where(self, y: Self, m: Self::Mask) -> Self;
    fn lt(self, o: Self) -> Self::Mask;
    fn le(self, o: Self) -> Self::Mask;
    fn gt(self, o: Self) -> Self::Mask;
    fn ge(self, o: Self) -> Self::Mask;
    fn eq(self, o: Self) -> Self::Mask;
    /// `m ? a : b`, per lane.
    fn select(m: Self::Mask, a: Self, b: Self) -> Self;
    fn mask_any(m: Self::Mask) -> bool;
    fn mask_all(m: Self::Mask) -> bool;
    fn mask_splat(b: bool) -> Self::Mask;
    /// The least and the greatest value of the lanes in `m` (`(+∞, −∞)`
    /// when `m` has none), by `min_cs`/`max_cs` (a NaN lane may be skipped).
    fn lane_range(self, m: Self::Mask) -> (f32, f32);

    /// A primitive index per lane (`i32`; [`crate::geometry::MISS`] is a miss), for the tie rule.
    type Index: Copy + std::fmt::Debug + PartialEq;
    fn index_splat(i: i32) -> Self::Index;
    /// `a < b`, per lane.
    fn index_lt(a: Self::Index, b: Self::Index) -> Self::Mask;
    /// `a == b`, per lane.
    fn index_eq(a: Self::Index, b: Self::Index) -> Self::Mask;
    /// `m ? a : b`, per lane.
    fn index_select(m: Self::Mask, a: Self::Index, b: Self::Index) -> Self::Index;

    /// `a < b ? a : b` — compare-and-select, identical on every width.
    #[inline(always)]
    fn min_cs(self, o: Self) -> Self {
        Self::select(self.lt(o), self, o)
    }
    /// `a > b ? a : b` — compare-and-select, identical on every width.
    #[inline(always)]
    fn max_cs(self, o: Self) -> Self {
        Self::select(self.gt(o), self, o)
    }
    #[inline(always)]
    fn zero() -> Self {
        Self::splat(0.0)
    }
    #[inline(always)]
    fn one() -> Self {
        Self::splat(1.0)
    }
}

impl Real for f32 {
    const WIDTH: usize = 1;
    type Mask = bool;
    #[inline(always)]
    fn splat(v: f32) -> Self {
        v
    }
    #[inline(always)]
    fn neg(self) -> Self {
        -self
    }
    #[inline(always)]
    fn sqrt(self) -> Self {
        f32::sqrt(self)
    }
    #[inline(always)]
    fn abs(self) -> Self {
        f32::abs(self)
    }
    #[inline(always)]
    fn exp(self) -> Self {
        crate::math::fmath::exp(self)
    }
    #[inline(always)]
    fn pow(self, y: Self) -> Self {
        crate::math::fmath::pow(self, y)
    }
    #[inline(always)]
    fn pow_where(self, y: Self, m: bool) -> Self {
        if m {
            crate::math::fmath::pow(self, y)
        } else {
            0.0
        }
    }
    #[inline(always)]
    fn lt(self, o: Self) -> bool {
        self < o
    }
    #[inline(always)]
    fn le(self, o: Self) -> bool {
        self <= o
    }
    #[inline(always)]
    fn gt(self, o: Self) -> bool {
        self > o
    }
    #[inline(always)]
    fn ge(self, o: Self) -> bool {
        self >= o
    }
    #[inline(always)]
    fn eq(self, o: Self) -> bool {
        self == o
    }
    #[inline(always)]
    fn select(m: bool, a: Self, b: Self) -> Self {
        if m {
            a
        } else {
            b
        }
    }
    #[inline(always)]
    fn mask_any(m: bool) -> bool {
        m
    }
    #[inline(always)]
    fn mask_all(m: bool) -> bool {
        m
    }
    #[inline(always)]
    fn mask_splat(b: bool) -> bool {
        b
    }
    #[inline(always)]
    fn lane_range(self, m: bool) -> (f32, f32) {
        if m {
            (self, self)
        } else {
            (f32::INFINITY, f32::NEG_INFINITY)
        }
    }
    type Index = i32;
    #[inline(always)]
    fn index_splat(i: i32) -> i32 {
        i
    }
    #[inline(always)]
    fn index_lt(a: i32, b: i32) -> bool {
        a < b
    }
    #[inline(always)]
    fn index_eq(a: i32, b: i32) -> bool {
        a == b
    }
    #[inline(always)]
    fn index_select(m: bool, a: i32, b: i32) -> i32 {
        if m {
            a
        } else {
            b
        }
    }
}

impl Real for F8 {
    const WIDTH: usize = LANES;
    type Mask = F8;
    #[inline(always)]
    fn splat(v: f32) -> Self {
        F8::splat(v)
    }
    #[inline(always)]
    fn neg(self) -> Self {
        self ^ F8::splat(-0.0)
    }
    #[inline(always)]
    fn sqrt(self) -> Self {
        F8::sqrt(self)
    }
    #[inline(always)]
    fn abs(self) -> Self {
        F8::abs(self)
    }
    #[inline(always)]
    fn exp(self) -> Self {
        crate::math::fmath::exp8(self)
    }
    #[inline(always)]
    fn pow(self, y: Self) -> Self {
        crate::math::fmath::pow8(self, y)
    }
    /// Few lanes: the scalar [`crate::math::fmath::pow`] in each; more: all
    /// eight at once by [`crate::math::fmath::pow8`] (the same bits either way).
    #[inline(always)]
    fn pow_where(self, y: Self, m: F8) -> Self {
        let bits = m.move_mask();
        if bits.count_ones() > POW8_MIN_LANES {
            return F8::select(m, crate::math::fmath::pow8(self, y), F8::ZERO);
        }
        let (x, y) = (self.to_array(), y.to_array());
        F8::from(std::array::from_fn::<f32, LANES, _>(|i| {
            if bits & (1 << i) != 0 {
                crate::math::fmath::pow(x[i], y[i])
            } else {
                0.0
            }
        }))
    }
    #[inline(always)]
    fn lt(self, o: Self) -> F8 {
        use wide::CmpLt;
        self.cmp_lt(o)
    }
    #[inline(always)]
    fn le(self, o: Self) -> F8 {
        use wide::CmpLe;
        self.cmp_le(o)
    }
    #[inline(always)]
    fn gt(self, o: Self) -> F8 {
        use wide::CmpGt;
        self.cmp_gt(o)
    }
    #[inline(always)]
    fn ge(self, o: Self) -> F8 {
        use wide::CmpGe;
        self.cmp_ge(o)
    }
    #[inline(always)]
    fn eq(self, o: Self) -> F8 {
        use wide::CmpEq;
        self.cmp_eq(o)
    }
    #[inline(always)]
    fn select(m: F8, a: Self, b: Self) -> Self {
        m.blend(a, b)
    }
    #[inline(always)]
    fn mask_any(m: F8) -> bool {
        m.any()
    }
    #[inline(always)]
    fn mask_all(m: F8) -> bool {
        m.all()
    }
    #[inline(always)]
    fn mask_splat(b: bool) -> F8 {
        F8::splat(f32::from_bits(if b { u32::MAX } else { 0 }))
    }
    #[inline(always)]
    fn lane_range(self, m: F8) -> (f32, f32) {
        let inf = F8::splat(f32::INFINITY);
        (hmin(F8::select(m, self, inf)), hmax(F8::select(m, self, -inf)))
    }
    type Index = I8;
    #[inline(always)]
    fn index_splat(i: i32) -> I8 {
        I8::splat(i)
    }
    #[inline(always)]
    fn index_lt(a: I8, b: I8) -> F8 {
        use wide::CmpLt;
        bytemuck::cast(a.cmp_lt(b))
    }
    #[inline(always)]
    fn index_eq(a: I8, b: I8) -> F8 {
        use wide::CmpEq;
        bytemuck::cast(a.cmp_eq(b))
    }
    #[inline(always)]
    fn index_select(m: F8, a: I8, b: I8) -> I8 {
        bytemuck::cast::<F8, I8>(m).blend(a, b)
    }
    /// `vminps(a, b)` is by definition `a < b ? a : b` (it returns `b` when
    /// either is NaN or both are zero), so it is exactly the
    /// compare-and-select of the scalar `min_cs`, in one instruction.
    #[cfg(target_feature = "avx")]
    #[inline(always)]
    fn min_cs(self, o: Self) -> Self {
        use core::arch::x86_64::{__m256, _mm256_min_ps};
        let (a, b): (__m256, __m256) = (bytemuck::cast(self), bytemuck::cast(o));
        // SAFETY: the crate is built with AVX (this is behind `target_feature = "avx"`).
        bytemuck::cast(unsafe { _mm256_min_ps(a, b) })
    }
    /// `vmaxps(a, b)` is `a > b ? a : b`, exactly the scalar `max_cs`.
    #[cfg(target_feature = "avx")]
    #[inline(always)]
    fn max_cs(self, o: Self) -> Self {
        use core::arch::x86_64::{__m256, _mm256_max_ps};
        let (a, b): (__m256, __m256) = (bytemuck::cast(self), bytemuck::cast(o));
        // SAFETY: as in `min_cs`.
        bytemuck::cast(unsafe { _mm256_max_ps(a, b) })
    }
}

/// Lane `i` of a mask as a bool.
#[inline(always)]
pub fn mask_lane(m: F8, i: usize) -> bool {
    m.to_array()[i].to_bits() != 0
}

/// A mask whose lane `i` is set when `i < n` (the active lanes of a padded block).
#[inline(always)]
pub fn mask_first(n: usize) -> F8 {
    let mut a = [0.0f32; LANES];
    for (i, v) in a.iter_mut().enumerate() {
        if i < n {
            *v = f32::from_bits(u32::MAX);
        }
    }
    F8::from(a)
}

/// Horizontal reductions: lane `k` of the result is the least (`hmin8`) or
/// greatest (`hmax8`) lane of `v[k]`, by `min_cs`/`max_cs`; `hmin`/`hmax`
/// reduce one vector. With AVX they run as a transpose-and-reduce of the
/// eight vectors at once (21 instructions for eight reductions); without it
/// as left folds. The two orders pick the same value, except between equal
/// operands of opposite sign (±0) and among NaNs; callers use them only for
/// conservative bounds and heuristics, where neither matters.
#[inline(always)]
pub fn hmin8(v: [F8; LANES]) -> F8 {
    #[cfg(target_feature = "avx")]
    {
        use core::arch::x86_64::_mm256_min_ps;
        // SAFETY: the crate is built with AVX (behind `target_feature = "avx"`).
        reduce8(v, |a, b| unsafe { _mm256_min_ps(a, b) })
    }
    #[cfg(not(target_feature = "avx"))]
    F8::from(v.map(|x| x.to_array().into_iter().fold(f32::INFINITY, |m, y| y.min_cs(m))))
}

/// See [`hmin8`].
#[inline(always)]
pub fn hmax8(v: [F8; LANES]) -> F8 {
    #[cfg(target_feature = "avx")]
    {
        use core::arch::x86_64::_mm256_max_ps;
        // SAFETY: as in `hmin8`.
        reduce8(v, |a, b| unsafe { _mm256_max_ps(a, b) })
    }
    #[cfg(not(target_feature = "avx"))]
    F8::from(v.map(|x| x.to_array().into_iter().fold(f32::NEG_INFINITY, |m, y| y.max_cs(m))))
}

/// The least lane of `v` (see [`hmin8`]).
#[inline(always)]
pub fn hmin(v: F8) -> f32 {
    let [a, b]: [wide::f32x4; 2] = bytemuck::cast(v);
    let m = a.cmp_lt(b).blend(a, b).to_array();
    m[0].min_cs(m[1]).min_cs(m[2].min_cs(m[3]))
}

/// The greatest lane of `v` (see [`hmin8`]).
#[inline(always)]
pub fn hmax(v: F8) -> f32 {
    let [a, b]: [wide::f32x4; 2] = bytemuck::cast(v);
    let m = a.cmp_gt(b).blend(a, b).to_array();
    m[0].max_cs(m[1]).max_cs(m[2].max_cs(m[3]))
}

/// Eight horizontal reductions by `op` (`vminps` or `vmaxps`) at once:
/// pairs of vectors are interleaved and reduced until lane `k` holds all
/// of `v[k]`'s lanes reduced.
#[cfg(target_feature = "avx")]
#[inline(always)]
fn reduce8(
    v: [F8; LANES],
    op: impl Fn(core::arch::x86_64::__m256, core::arch::x86_64::__m256) -> core::arch::x86_64::__m256,
) -> F8 {
    use core::arch::x86_64::{
        __m256, _mm256_permute2f128_ps, _mm256_shuffle_ps, _mm256_unpackhi_ps, _mm256_unpacklo_ps,
    };
    let v: [__m256; LANES] = v.map(bytemuck::cast);
    // SAFETY: the crate is built with AVX; these are register shuffles.
    unsafe {
        // [a0 b0 a1 b1 | a4 b4 a5 b5] against [a2 b2 a3 b3 | a6 b6 a7 b7]:
        // per 128-bit half, a's and b's lanes reduced in pairs.
        let pair = |a: __m256, b: __m256| op(_mm256_unpacklo_ps(a, b), _mm256_unpackhi_ps(a, b));
        let (t0, t1, t2, t3) = (pair(v[0], v[1]), pair(v[2], v[3]), pair(v[4], v[5]), pair(v[6], v[7]));
        // Lanes 0, 1 of each half with lanes 2, 3: four vectors per half, one lane each.
        let quad = |a: __m256, b: __m256| {
            op(_mm256_shuffle_ps::<0b01_00_01_00>(a, b), _mm256_shuffle_ps::<0b11_10_11_10>(a, b))
        };
        let (u0, u1) = (quad(t0, t1), quad(t2, t3));
        // The low half with the high half.
        let r = op(_mm256_permute2f128_ps::<0x20>(u0, u1), _mm256_permute2f128_ps::<0x31>(u0, u1));
        bytemuck::cast(r)
    }
}
