//! The model's two elementary functions, `exp` and `pow` (WHITTED.md §5:
//! Beer–Lambert absorption and the Phong lobe), written once and called by
//! both engines at every width (through [`crate::math::lanes::Real::exp`] and
//! [`crate::math::lanes::Real::pow`]).
//!
//! Why not std's `f32::exp` / `f32::powf`: they call the platform's libm,
//! whose last bits differ between C libraries and CPUs, while the image must
//! be the same bits on every supported build. These are plain IEEE `f64`
//! arithmetic (`+ − × ÷`, `floor`, exponent bits; no FMA, no lookup table),
//! which every target rounds identically, rounded once to `f32` at the end.
//! The 8-lane forms ([`pow8`], [`exp8`], behind `Real` for `F8`) run the
//! same operations in the same order on two `f64x4` halves and apply the
//! special cases as selects, so each lane has the scalar call's bits
//! (tests/fmath.rs compares them lane by lane).
//!
//! Accuracy: the `f64` intermediate carries a relative error below about
//! 1e-15, far under half an `f32` ulp (6e-8), so the result is the
//! correctly rounded one except within 1e-15 of a rounding boundary, and
//! always within 1 ulp of it (tests/fmath.rs checks it against `f64`
//! references: `exp` on every `f32` in [−104, 0], `pow` on every `f32` in
//! (0, 1] for seven exponents and on 10⁶ random pairs).
//!
//! - `2^y`: `y = n + f`, `n = ⌊y + ½⌋`, `|f| ≤ ½` (`f = y − n` is exact);
//!   `2^f = e^(f·ln 2)` by its Taylor polynomial of degree 12 (truncation
//!   below 2e-16 for `|f·ln 2| ≤ 0.347`; coefficients `1/k!` rounded to
//!   `f64`, Horner's rule), scaled by `2^n` through the exponent bits.
//! - `log₂ x`: `x = m·2^e` with `m ∈ (√½, √2]`, `s = (m − 1)/(m + 1)`,
//!   `ln m = 2s·Σ_{k=0..9} s^{2k}/(2k + 1)` (`s² ≤ 0.0295`: truncation below 1e-17).
//! - `exp(x) = 2^(x·log₂e)`, `pow(x, a) = 2^(a·log₂ x)`.

use std::f64::consts::{LN_2, LOG2_E, SQRT_2};
// `wide`'s own types, not `math::lanes` (which calls this module): the
// selects are `blend`, the comparisons the ordered `cmp_*`, as `Real` has them.
use wide::{f32x8 as F8, f64x4, u64x4, CmpEq, CmpGt, CmpLt};

/// Lanes of `F8` (`math::lanes::LANES`, derived here from the type).
const LANES: usize = std::mem::size_of::<F8>() / std::mem::size_of::<f32>();

/// `1/k!` for `k = 0..=12`, each rounded once to `f64` (constant
/// evaluation, the same on every target).
const INV_FACTORIAL: [f64; 13] = {
    let mut c = [1.0f64; 13];
    let mut k = 1;
    while k < 13 {
        c[k] = c[k - 1] / k as f64;
        k += 1;
    }
    c
};

/// `1/(2k + 1)` for `k = 0..=9`, each rounded once to `f64`.
const INV_ODD: [f64; 10] = {
    let mut c = [1.0f64; 10];
    let mut k = 1;
    while k < 10 {
        c[k] = 1.0 / (2 * k + 1) as f64;
        k += 1;
    }
    c
};

/// `2^y` for `|y| ≤ 1000` (in double precision; see the module docs).
#[inline]
fn exp2_f64(y: f64) -> f64 {
    let n = (y + 0.5).floor();
    let r = (y - n) * LN_2;
    // e^r = Σ r^k/k!, k = 0..12, by Horner's rule on the coefficients 1/k!
    // (multiplications only: a division per term was the cost of the
    // Phong lobe, PERF.md §13).
    let mut q = INV_FACTORIAL[12];
    for k in (0..12).rev() {
        q = q * r + INV_FACTORIAL[k];
    }
    // n ∈ [−1000, 1000]: 2^n is a normal f64, built from its exponent bits.
    q * f64::from_bits(((n as i64 + 1023) as u64) << 52)
}

/// `log₂ x` for a positive, finite, normal `f64` (every `f32` above 0 is one).
#[inline]
fn log2_f64(x: f64) -> f64 {
    let bits = x.to_bits();
    let mut e = ((bits >> 52) & 0x7ff) as i64 - 1023;
    let mut m = f64::from_bits((bits & ((1u64 << 52) - 1)) | (1023u64 << 52));
    if m > SQRT_2 {
        m *= 0.5;
        e += 1;
    }
    let s = (m - 1.0) / (m + 1.0);
    let s2 = s * s;
    let mut sum = INV_ODD[9];
    for k in (0..9).rev() {
        sum = sum * s2 + INV_ODD[k];
    }
    e as f64 + 2.0 * s * sum * LOG2_E
}

/// `e^x`, within 1 ulp of the correctly rounded value (see the module docs).
#[inline]
pub fn exp(x: f32) -> f32 {
    if x.is_nan() {
        return x;
    }
    if x > 89.0 {
        // e^88.73 already exceeds f32::MAX.
        return f32::INFINITY;
    }
    if x < -104.0 {
        // Below e^−103.97, half the smallest subnormal.
        return 0.0;
    }
    exp2_f64(x as f64 * LOG2_E) as f32
}

/// `x^a`, within 1 ulp of the correctly rounded value for `x > 0` (see the
/// module docs). The edge cases follow IEEE 754's `pow` where the model can
/// meet them: `x^0 = 1` and `1^a = 1` (even for NaN), NaN in gives NaN,
/// `0^a` is `0` for `a > 0` and `∞` for `a < 0`; a negative base gives NaN
/// (the model raises only `x ∈ (0, 1]`).
#[inline]
pub fn pow(x: f32, a: f32) -> f32 {
    if a == 0.0 || x == 1.0 {
        return 1.0;
    }
    if x.is_nan() || a.is_nan() || x < 0.0 {
        return f32::NAN;
    }
    if x == 0.0 {
        return if a > 0.0 { 0.0 } else { f32::INFINITY };
    }
    let l = if x.is_infinite() { f64::INFINITY } else { log2_f64(x as f64) };
    let y = a as f64 * l;
    if y > 1000.0 {
        f32::INFINITY
    } else if y < -1000.0 {
        0.0
    } else {
        exp2_f64(y) as f32
    }
}

/// `2^52`: added to a small non-negative integer-valued `f64`, it leaves
/// the integer in the low mantissa bits (and back), exactly.
const TWO_52: f64 = 4_503_599_627_370_496.0;

/// [`exp2_f64`] in four lanes: the same IEEE operations in the same order
/// per lane (`floor` is exact; `2^n` from the exponent bits, with the
/// integer `n + 1023` taken from the mantissa of `n + 1023 + 2^52`), so
/// each lane's bits are the scalar one's.
#[inline(always)]
fn exp2_f64x4(y: f64x4) -> f64x4 {
    let n = (y + 0.5).floor();
    let r = (y - n) * LN_2;
    let mut q = f64x4::splat(INV_FACTORIAL[12]);
    for k in (0..12).rev() {
        q = q * r + INV_FACTORIAL[k];
    }
    let biased: u64x4 = bytemuck::cast(n + (1023.0 + TWO_52));
    q * bytemuck::cast::<u64x4, f64x4>(biased << 52)
}

/// [`log2_f64`] in four lanes (the same operations per lane; the exponent
/// field becomes an `f64` through the mantissa of `2^52 + E`, exactly).
#[inline(always)]
fn log2_f64x4(x: f64x4) -> f64x4 {
    let bits: u64x4 = bytemuck::cast(x);
    let field = (bits >> 52) & u64x4::splat(0x7ff);
    let e = bytemuck::cast::<u64x4, f64x4>(field | u64x4::splat(TWO_52.to_bits())) - (TWO_52 + 1023.0);
    let m: f64x4 = bytemuck::cast((bits & u64x4::splat((1u64 << 52) - 1)) | u64x4::splat(1023u64 << 52));
    let big = m.cmp_gt(f64x4::splat(SQRT_2));
    let m = big.blend(m * 0.5, m);
    let e = big.blend(e + 1.0, e);
    let s = (m - 1.0) / (m + 1.0);
    let s2 = s * s;
    let mut sum = f64x4::splat(INV_ODD[9]);
    for k in (0..9).rev() {
        sum = sum * s2 + INV_ODD[k];
    }
    e + f64x4::splat(2.0) * s * sum * LOG2_E
}

/// The eight lanes of `x` widened to `f64`, as two halves.
#[inline(always)]
fn widen(x: F8) -> [f64x4; 2] {
    let a = x.to_array();
    [0, 4].map(|h| f64x4::from(std::array::from_fn::<f64, 4, _>(|i| a[h + i] as f64)))
}

/// Two halves rounded to `f32`, back in eight lanes.
#[inline(always)]
fn narrow(v: [f64x4; 2]) -> F8 {
    let (lo, hi) = (v[0].to_array(), v[1].to_array());
    F8::from(std::array::from_fn::<f32, LANES, _>(|i| if i < 4 { lo[i] as f32 } else { hi[i - 4] as f32 }))
}

/// [`exp`] in every lane of `x`, the same bits as the scalar call per lane
/// (the special cases by the same tests, as selects).
#[inline]
pub fn exp8(x: F8) -> F8 {
    let y = widen(x).map(|h| exp2_f64x4(h * LOG2_E));
    let r = narrow(y);
    let r = x.cmp_lt(F8::splat(-104.0)).blend(F8::ZERO, r);
    let r = x.cmp_gt(F8::splat(89.0)).blend(F8::splat(f32::INFINITY), r);
    x.cmp_eq(x).blend(r, x)
}

/// [`pow`] in every lane (`x^a` lane by lane), the same bits as the scalar
/// call per lane: the main path in `f64` lanes, then the special cases of
/// [`pow`] as selects, the ones it tests first applied last.
#[inline]
pub fn pow8(x: F8, a: F8) -> F8 {
    let (xw, aw) = (widen(x), widen(a));
    let y: [f64x4; 2] = std::array::from_fn(|h| {
        let inf = xw[h].cmp_eq(f64x4::splat(f64::INFINITY));
        aw[h] * inf.blend(f64x4::splat(f64::INFINITY), log2_f64x4(xw[h]))
    });
    let r = narrow(y.map(exp2_f64x4));
    let lanes = |m: [f64x4; 2]| {
        let bits = m[0].move_mask() | m[1].move_mask() << 4;
        F8::from(std::array::from_fn::<f32, LANES, _>(|i| {
            f32::from_bits(if bits & (1 << i) != 0 { u32::MAX } else { 0 })
        }))
    };
    let big = lanes(y.map(|v| v.cmp_gt(f64x4::splat(1000.0))));
    let small = lanes(y.map(|v| v.cmp_lt(f64x4::splat(-1000.0))));
    let r = small.blend(F8::ZERO, r);
    let r = big.blend(F8::splat(f32::INFINITY), r);
    let zero = x.cmp_eq(F8::ZERO);
    let r = zero.blend(a.cmp_gt(F8::ZERO).blend(F8::ZERO, F8::splat(f32::INFINITY)), r);
    let nan = !x.cmp_eq(x) | !a.cmp_eq(a) | x.cmp_lt(F8::ZERO);
    let r = nan.blend(F8::splat(f32::NAN), r);
    (a.cmp_eq(F8::ZERO) | x.cmp_eq(F8::ONE)).blend(F8::ONE, r)
}
