//! The local formulas of WHITTED.md §5–§7 at one hit, shared by both engines
//! as plain functions of scalars. Each engine composes them in its own way
//! (the reference recursively, the wavefront engine stage by stage); because
//! every value comes from the same function with the same inputs, the
//! deposits are the same bits.

use crate::optics::{fresnel, refract_discriminant};
use crate::scene::{Falloff, Light, Material};
use crate::vec::{dot, Vec3, V3};

/// Normals at a hit, turned as §5 says.
#[derive(Clone, Copy, Debug)]
pub struct Oriented {
    /// Geometric normal, facing the incident side (`dot(Ng, D) ≤ 0`).
    pub ng: Vec3,
    /// The shading normal `N` used for lighting, reflection and refraction.
    pub n: Vec3,
    /// For a dielectric: the ray enters it (`dot(Ng, D) < 0` before flipping).
    pub entering: bool,
}

/// §5 "Flip": opaque surfaces turn `Ng`, `Ns` to face the ray; a dielectric
/// is entered when `dot(Ng, D) < 0`, else left, and then both are negated.
/// `N = Ns`, unless `dot(Ns, D) > 0`, where `N = Ng`.
#[inline]
pub fn orient(ng: Vec3, ns: Vec3, d: Vec3, dielectric: bool) -> Oriented {
    let dn = dot(ng, d);
    let (flip, entering) = if dielectric { (!(dn < 0.0), dn < 0.0) } else { (dn > 0.0, false) };
    let (ng, ns) = if flip { (ng.neg(), ns.neg()) } else { (ng, ns) };
    let n = if dot(ns, d) > 0.0 { ng } else { ns };
    Oriented { ng, n, entering }
}

/// The direction, distance and irradiance of a light seen from `p`:
/// `v = Pℓ − p`, `d² = v·v`, `d = √d²`, `L = v/d`,
/// `E = colour·(1/d²)` (inverse square) or `colour` (no fall-off).
#[inline]
pub fn light_sample(light: &Light, p: Vec3) -> (Vec3, f32, Vec3) {
    let v = light.position - p;
    let d2 = dot(v, v);
    let d = d2.sqrt();
    let l = V3::new(v.x / d, v.y / d, v.z / d);
    let e = match light.falloff {
        Falloff::InverseSquare => light.color.scale(1.0 / d2),
        Falloff::None => light.color,
    };
    (l, d, e)
}

/// What light ℓ adds if unblocked (before the ray's throughput):
/// `Eℓ ⊙ (kd·(N·L) + ks·phong(Rℓ·V, α))`, `Rℓ = 2(N·L)N − L`, `V = −D`.
/// Only called when `N·L > 0`.
#[inline]
pub fn light_contribution(kd: Vec3, m: &Material, n: Vec3, l: Vec3, ndl: f32, d: Vec3, e: Vec3) -> Vec3 {
    // Without a glossy part the lobe is multiplied by zero: skip its powf.
    // (kd·(N·L) + 0·phong = kd·(N·L) + 0, the same bits either way.)
    let ph = if m.ks.is_nonzero() {
        let r = n.scale(2.0 * ndl) - l;
        crate::optics::phong(dot(r, d.neg()), m.shininess)
    } else {
        0.0
    };
    let brdf = V3::new(kd.x * ndl + m.ks.x * ph, kd.y * ndl + m.ks.y * ph, kd.z * ndl + m.ks.z * ph);
    e.hadamard(brdf)
}

/// The ambient term `A ⊙ kd`.
#[inline]
pub fn ambient(a: Vec3, kd: Vec3) -> Vec3 {
    a.hadamard(kd)
}

/// `T ⊙ exp(−σ·t)`, per channel, by std's `f32::exp`; `T` unchanged when `σ = 0`.
#[inline]
pub fn attenuate(t_in: Vec3, sigma: Vec3, t: f32) -> Vec3 {
    if !sigma.is_nonzero() {
        return t_in;
    }
    V3::new(t_in.x * (-(sigma.x * t)).exp(), t_in.y * (-(sigma.y * t)).exp(), t_in.z * (-(sigma.z * t)).exp())
}

/// The origin of a secondary ray (reflection, refraction or shadow) of
/// direction `d` from the hit point `p` (WHITTED.md §6): `p + ε·n` with
/// `n = Ng` when `dot(Ng, d) ≥ 0`, else `n = −Ng`, `Ng` as [`orient`] turned it.
///
/// The ray starts on the side it travels into. With smooth normals a
/// reflected or shadow ray can head into the back of the surface; offset to
/// the incident side it would hit the same surface again at a tiny `t`.
/// `p + (−Ng)·ε` is computed as `p + Ng·(−ε)`: the same bits, one form.
#[inline]
pub fn offset(p: Vec3, ng: Vec3, eps: f32, d: Vec3) -> Vec3 {
    let s = if dot(ng, d) >= 0.0 { eps } else { -eps };
    p + ng.scale(s)
}

/// The dielectric event at a hit: `e = n1/n2`, `c1 = −D·N`, `k`, `F`.
#[derive(Clone, Copy, Debug)]
pub struct Dielectric {
    pub e: f32,
    pub c1: f32,
    pub k: f32,
    pub fresnel: f32,
}

impl Dielectric {
    /// `n1 = 1, n2 = η` entering, reversed leaving.
    #[inline]
    pub fn at(m: &Material, n: Vec3, d: Vec3, entering: bool) -> Dielectric {
        let (n1, n2) = if entering { (1.0, m.ior) } else { (m.ior, 1.0) };
        let e = n1 / n2;
        // c1 ≤ 1 for unit D and N; rounding can push it just above, and with a
        // large e that alone makes k > 1 and F leave [0, 1]. Clamp to the
        // mathematical range (no effect on any value that is in it).
        let c1 = -dot(d, n);
        let c1 = if c1 > 1.0 { 1.0 } else { c1 };
        let k = refract_discriminant(c1, e);
        let f = fresnel::<f32>(m.fresnel, n1, n2, c1, k);
        Dielectric { e, c1, k, fresnel: f }
    }
    /// Total internal reflection: no refraction ray, `F = 1`.
    #[inline]
    pub fn tir(&self) -> bool {
        self.k < 0.0
    }
}

/// `w = kr + kt·F`, the reflection weight.
#[inline]
pub fn reflection_weight(m: &Material, f: f32) -> Vec3 {
    V3::new(m.kr.x + m.kt.x * f, m.kr.y + m.kt.y * f, m.kr.z + m.kt.z * f)
}

/// `w = kt·(1 − F)`, the refraction weight.
#[inline]
pub fn refraction_weight(m: &Material, f: f32) -> Vec3 {
    m.kt.scale(1.0 - f)
}

/// `T = e·D + (e·c1 − √k)·N` for a non-TIR dielectric event, normalized:
/// `|T| = 1` in exact arithmetic, but with a large `e` (a huge index of
/// refraction) rounding leaves it far from unit, and the next hit's `c1`
/// would leave `[0, 1]` and drive `F` outside `[0, 1]`.
#[inline]
pub fn refracted_direction(d: Vec3, n: Vec3, de: &Dielectric) -> Vec3 {
    crate::vec::normalize(crate::optics::refract_from(d, n, de.e, de.c1, de.k))
}

/// The medium a refraction ray travels in: the material's `σ` when entering, air when leaving.
#[inline]
pub fn refracted_sigma(m: &Material, entering: bool) -> Vec3 {
    if entering {
        m.sigma
    } else {
        Vec3::ZERO
    }
}
