//! The optics of WHITTED.md §5, each formula written once over [`Real`], so
//! the reference and the wavefront engine evaluate it in the same order
//! (through [`crate::transport::shading::scatter`]: the reference at `f32`, the
//! wavefront shade stage at either width).

use crate::math::lanes::Real;
use crate::math::vec::{dot, V3};

/// Mirror reflection `R = D − 2·dot(D, N)·N`. `N` must be unit length;
/// the angle to `N` is preserved.
#[inline(always)]
pub fn reflect<T: Real>(d: V3<T>, n: V3<T>) -> V3<T> {
    let k = T::splat(2.0) * dot(d, n);
    d - n.scale(k)
}

/// Refraction by Snell's law with `e = n1/n2`, `c1 = −dot(D, N)`,
/// `k = 1 − e²(1 − c1²)`; `T = e·D + (e·c1 − √k)·N`.
/// `N` faces the incident side (`dot(D, N) ≤ 0`). Returns `(T, k)`; where
/// `k < 0` (total internal reflection) `T` is NaN and must not be used.
#[inline(always)]
pub fn refract<T: Real>(d: V3<T>, n: V3<T>, e: T) -> (V3<T>, T) {
    let c1 = dot(d, n).neg();
    let k = refract_discriminant(c1, e);
    (refract_from(d, n, e, c1, k), k)
}

/// `T = e·D + (e·c1 − √k)·N` from an already computed `c1` and `k`: the one
/// written form of the transmitted direction (the engines' shared
/// `shading::refracted_direction` normalizes it).
#[inline(always)]
pub fn refract_from<T: Real>(d: V3<T>, n: V3<T>, e: T, c1: T, k: T) -> V3<T> {
    d.scale(e) + n.scale(e * c1 - k.sqrt())
}

/// `k = 1 − e²(1 − c1²)`, the discriminant of [`refract`]; `k < 0` is TIR.
#[inline(always)]
pub fn refract_discriminant<T: Real>(c1: T, e: T) -> T {
    T::one() - e * e * (T::one() - c1 * c1)
}

/// Schlick's approximation: `R0 = ((n1 − n2)/(n1 + n2))²`,
/// `F = R0 + (1 − R0)(1 − c)^5`, with `c = c1` when `n1 ≤ n2`, else `c = √k`
/// (the cosine on the thinner side). `F = 1` on TIR (`k < 0`).
#[inline(always)]
pub fn fresnel_schlick<T: Real>(n1: T, n2: T, c1: T, k: T) -> T {
    let r = (n1 - n2) / (n1 + n2);
    let r0 = r * r;
    let c = T::select(n1.le(n2), c1, k.max_cs(T::zero()).sqrt());
    let x = T::one() - c;
    let x2 = x * x;
    let f = r0 + (T::one() - r0) * (x2 * x2 * x);
    T::select(k.lt(T::zero()), T::one(), f)
}

/// The exact unpolarized Fresnel reflectance `F = (Rs + Rp)/2` with
/// `Rs = ((n1·ci − n2·ct)/(n1·ci + n2·ct))²`,
/// `Rp = ((n1·ct − n2·ci)/(n1·ct + n2·ci))²`, `ci = c1`, `ct = √k`.
/// `F = 1` on TIR (`k < 0`). Returns `(F, Rs, Rp)`.
#[inline(always)]
pub fn fresnel_exact_parts<T: Real>(n1: T, n2: T, c1: T, k: T) -> (T, T, T) {
    let ct = k.max_cs(T::zero()).sqrt();
    let ci = c1;
    let s = (n1 * ci - n2 * ct) / (n1 * ci + n2 * ct);
    let p = (n1 * ct - n2 * ci) / (n1 * ct + n2 * ci);
    let rs = s * s;
    let rp = p * p;
    let f = (rs + rp) * T::splat(0.5);
    let tir = k.lt(T::zero());
    (T::select(tir, T::one(), f), T::select(tir, T::one(), rs), T::select(tir, T::one(), rp))
}

/// Exact unpolarized Fresnel reflectance; see [`fresnel_exact_parts`].
#[inline(always)]
pub fn fresnel_exact<T: Real>(n1: T, n2: T, c1: T, k: T) -> T {
    fresnel_exact_parts(n1, n2, c1, k).0
}

/// Which Fresnel model a dielectric uses.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default, serde::Serialize, serde::Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum FresnelModel {
    #[default]
    Schlick,
    Exact,
}

/// Fresnel reflectance by the chosen model.
#[inline(always)]
pub fn fresnel<T: Real>(model: FresnelModel, n1: T, n2: T, c1: T, k: T) -> T {
    match model {
        FresnelModel::Schlick => fresnel_schlick(n1, n2, c1, k),
        FresnelModel::Exact => fresnel_exact(n1, n2, c1, k),
    }
}

/// Phong's lobe: `0` when `x ≤ 0`, else `x^α` by [`Real::pow`] (the
/// model's own `pow`, [`crate::math::fmath::pow`], in every lane).
/// `x = R·V` of unit vectors is at most 1; rounding can put it a hair above,
/// where a huge `α` would give `∞`, so `x` is clamped to 1 first (no effect
/// on any `x` in range).
#[inline(always)]
pub fn phong<T: Real>(x: T, alpha: T) -> T {
    phong_where(x, alpha, T::mask_splat(true))
}

/// [`phong`] in the lanes of `m`, `0` in the others, whose `pow` is not
/// computed (the 8-wide shade stage asks only for its glossy lanes).
#[inline(always)]
pub fn phong_where<T: Real>(x: T, alpha: T, m: T::Mask) -> T {
    let on = !x.le(T::zero()) & m;
    if !T::mask_any(on) {
        return T::zero();
    }
    let x = T::select(x.gt(T::one()), T::one(), x);
    x.pow_where(alpha, on)
}
