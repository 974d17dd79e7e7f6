//! The local formulas of WHITTED.md §5–§7 at one hit, shared by both engines,
//! written once over [`Real`] (one lane or eight), and [`scatter`]: what a
//! hit sends on. Each engine composes them in its own way (the reference
//! recurses on a scatter's children, the wavefront engine queues them);
//! because every value comes from the same function with the same inputs,
//! the deposits are the same bits.
//!
//! Where a formula has a branch (a glossy lobe, a dielectric, an absorbing
//! medium), it is written as a lane mask and a select, and the work behind it
//! is skipped when no lane needs it ([`Real::mask_any`]). A select returns
//! one of its inputs unchanged, so the one-lane form gives exactly the bits
//! of the branchy scalar code, and so does each lane of the eight-lane form.

use crate::math::lanes::Real;
use crate::math::optics::{fresnel, phong_where, reflect, refract_discriminant, refract_from, FresnelModel};
use crate::math::vec::{dot, normalize, Vec3, V3};
use crate::scene::{Falloff, Light, Material, Scene};

/// `v ≠ 0` in any component (a NaN component counts as non-zero), per lane.
#[inline(always)]
pub fn nonzero<T: Real>(v: V3<T>) -> T::Mask {
    let z = T::zero();
    !(v.x.eq(z) & v.y.eq(z) & v.z.eq(z))
}

/// The material's values at a hit, per lane (the checker already applied to `kd`).
#[derive(Clone, Copy, Debug)]
pub struct Surface<T: Real> {
    pub kd: V3<T>,
    pub ks: V3<T>,
    /// Phong exponent α.
    pub shininess: T,
    pub kr: V3<T>,
    pub kt: V3<T>,
    /// Index of refraction η.
    pub ior: T,
    /// Absorption inside the material.
    pub sigma: V3<T>,
    /// The Fresnel model, the same for every lane (a caller with lanes of
    /// both models shades them in two calls).
    pub fresnel: FresnelModel,
    /// `kt ≠ 0`: the surface refracts.
    pub dielectric: T::Mask,
    /// `ks ≠ 0`: the Phong lobe is evaluated.
    pub glossy: T::Mask,
    /// `kd` or `ks` non-zero (or a checker): shadow rays are cast.
    pub lit: T::Mask,
}

impl<T: Real> Surface<T> {
    /// Material `m` in every lane, with the diffuse colour `kd` per lane
    /// (the checker already applied): the one definition of a surface's
    /// values and flags.
    #[inline(always)]
    pub fn of(m: &Material, kd: V3<T>) -> Self {
        Surface {
            kd,
            ks: V3::splat(m.ks),
            shininess: T::splat(m.shininess),
            kr: V3::splat(m.kr),
            kt: V3::splat(m.kt),
            ior: T::splat(m.ior),
            sigma: V3::splat(m.sigma),
            fresnel: m.fresnel,
            dielectric: T::mask_splat(m.is_dielectric()),
            glossy: T::mask_splat(m.ks.is_nonzero()),
            lit: T::mask_splat(m.casts_shadow_rays()),
        }
    }
}

impl Surface<f32> {
    /// Material `m` at the point `p`.
    #[inline(always)]
    pub fn at(m: &Material, p: Vec3) -> Self {
        Self::of(m, m.kd_at(p))
    }
}

/// Normals at a hit, turned as §5 says.
#[derive(Clone, Copy, Debug)]
pub struct Oriented<T: Real> {
    /// Geometric normal, facing the incident side (`dot(Ng, D) ≤ 0`).
    pub ng: V3<T>,
    /// The shading normal `N` used for lighting, reflection and refraction.
    pub n: V3<T>,
    /// For a dielectric: the ray enters it (`dot(Ng, D) < 0` before flipping).
    pub entering: T::Mask,
}

/// §5 "Flip": opaque surfaces turn `Ng`, `Ns` to face the ray (when
/// `dot(Ng, D) > 0`); a dielectric is entered when `dot(Ng, D) < 0`, else
/// left, and then both are negated. `N = Ns`, unless `dot(Ns, D) > 0`, where `N = Ng`.
#[inline(always)]
pub fn orient<T: Real>(ng: V3<T>, ns: V3<T>, d: V3<T>, dielectric: T::Mask) -> Oriented<T> {
    let dn = dot(ng, d);
    let front = dn.lt(T::zero());
    let flip = (dielectric & !front) | (!dielectric & dn.gt(T::zero()));
    let entering = dielectric & front;
    let (ng, ns) = (V3::select(flip, ng.neg(), ng), V3::select(flip, ns.neg(), ns));
    let n = V3::select(dot(ns, d).gt(T::zero()), ng, ns);
    Oriented { ng, n, entering }
}

/// The direction, distance and irradiance of a light seen from `p`:
/// `v = Pℓ − p`, `d² = v·v`, `d = √d²`, `L = v/d`,
/// `E = colour·(1/d²)` (inverse square) or `colour` (no fall-off).
#[inline(always)]
pub fn light_sample<T: Real>(light: &Light, p: V3<T>) -> (V3<T>, T, V3<T>) {
    let v = V3::splat(light.position) - p;
    let d2 = dot(v, v);
    let d = d2.sqrt();
    let l = V3::new(v.x / d, v.y / d, v.z / d);
    let color = V3::splat(light.color);
    let e = match light.falloff {
        Falloff::InverseSquare => color.scale(T::one() / d2),
        Falloff::None => color,
    };
    (l, d, e)
}

/// What light ℓ adds if unblocked (before the ray's throughput):
/// `Eℓ ⊙ (kd·(N·L) + ks·phong(Rℓ·V, α))`, `Rℓ = 2(N·L)N − L`, `V = −D`.
/// Only used where `N·L > 0`.
#[inline(always)]
pub fn light_contribution<T: Real>(s: &Surface<T>, n: V3<T>, l: V3<T>, ndl: T, d: V3<T>, e: V3<T>) -> V3<T> {
    // Without a glossy part the lobe is multiplied by zero: skip its pow.
    // (kd·(N·L) + 0·phong = kd·(N·L) + 0, the same bits either way.)
    let ph = if T::mask_any(s.glossy) {
        let r = n.scale(T::splat(2.0) * ndl) - l;
        phong_where(dot(r, d.neg()), s.shininess, s.glossy)
    } else {
        T::zero()
    };
    let (kd, ks) = (s.kd, s.ks);
    let brdf = V3::new(kd.x * ndl + ks.x * ph, kd.y * ndl + ks.y * ph, kd.z * ndl + ks.z * ph);
    e.hadamard(brdf)
}

/// The ambient term `A ⊙ kd`.
#[inline(always)]
pub fn ambient<T: Real>(a: V3<T>, kd: V3<T>) -> V3<T> {
    a.hadamard(kd)
}

/// `T ⊙ exp(−σ·t)`, per channel, by [`Real::exp`]; `T` unchanged when `σ = 0`.
#[inline(always)]
pub fn attenuate<T: Real>(t_in: V3<T>, sigma: V3<T>, t: T) -> V3<T> {
    let absorbs = nonzero(sigma);
    if !T::mask_any(absorbs) {
        return t_in;
    }
    let a = V3::new(
        t_in.x * (sigma.x * t).neg().exp(),
        t_in.y * (sigma.y * t).neg().exp(),
        t_in.z * (sigma.z * t).neg().exp(),
    );
    V3::select(absorbs, a, t_in)
}

/// The origin of a secondary ray (reflection, refraction or shadow) of
/// direction `d` from the hit point `p` (WHITTED.md §6): `p + ε·n` with
/// `n = Ng` when `dot(Ng, d) ≥ 0`, else `n = −Ng`, `Ng` as [`orient`] turned it.
///
/// The ray starts on the side it travels into. With smooth normals a
/// reflected or shadow ray can head into the back of the surface; offset to
/// the incident side it would hit the same surface again at a tiny `t`.
/// `p + (−Ng)·ε` is computed as `p + Ng·(−ε)`: the same bits, one form.
#[inline(always)]
pub fn offset<T: Real>(p: V3<T>, ng: V3<T>, eps: T, d: V3<T>) -> V3<T> {
    let s = T::select(dot(ng, d).ge(T::zero()), eps, eps.neg());
    p + ng.scale(s)
}

/// The dielectric event at a hit: `e = n1/n2`, `c1 = −D·N`, `k`, `F`.
#[derive(Clone, Copy, Debug)]
pub struct Dielectric<T: Real> {
    pub e: T,
    pub c1: T,
    pub k: T,
    pub fresnel: T,
}

impl<T: Real> Dielectric<T> {
    /// `n1 = 1, n2 = η` entering, reversed leaving.
    #[inline(always)]
    pub fn at(model: FresnelModel, ior: T, n: V3<T>, d: V3<T>, entering: T::Mask) -> Self {
        let (n1, n2) = (T::select(entering, T::one(), ior), T::select(entering, ior, T::one()));
        let e = n1 / n2;
        // c1 ≤ 1 for unit D and N; rounding can push it just above, and with a
        // large e that alone makes k > 1 and F leave [0, 1]. Clamp to the
        // mathematical range (no effect on any value that is in it).
        let c1 = dot(d, n).neg();
        let c1 = T::select(c1.gt(T::one()), T::one(), c1);
        let k = refract_discriminant(c1, e);
        let f = fresnel::<T>(model, n1, n2, c1, k);
        Dielectric { e, c1, k, fresnel: f }
    }
    /// Total internal reflection: no refraction ray, `F = 1`.
    #[inline(always)]
    pub fn tir(&self) -> T::Mask {
        self.k.lt(T::zero())
    }
}

impl Dielectric<f32> {
    /// [`Dielectric::at`] for material `m`.
    #[inline]
    pub fn of(m: &Material, n: Vec3, d: Vec3, entering: bool) -> Self {
        Dielectric::at(m.fresnel, m.ior, n, d, entering)
    }
}

/// `w = kr + kt·F`, the reflection weight.
#[inline(always)]
pub fn reflection_weight<T: Real>(s: &Surface<T>, f: T) -> V3<T> {
    V3::new(s.kr.x + s.kt.x * f, s.kr.y + s.kt.y * f, s.kr.z + s.kt.z * f)
}

/// `w = kt·(1 − F)`, the refraction weight.
#[inline(always)]
pub fn refraction_weight<T: Real>(s: &Surface<T>, f: T) -> V3<T> {
    s.kt.scale(T::one() - f)
}

/// `T = e·D + (e·c1 − √k)·N` for a non-TIR dielectric event, normalized:
/// `|T| = 1` in exact arithmetic, but with a large `e` (a huge index of
/// refraction) rounding leaves it far from unit, and the next hit's `c1`
/// would leave `[0, 1]` and drive `F` outside `[0, 1]`.
#[inline(always)]
pub fn refracted_direction<T: Real>(d: V3<T>, n: V3<T>, de: &Dielectric<T>) -> V3<T> {
    normalize(refract_from(d, n, de.e, de.c1, de.k))
}

/// The medium a refraction ray travels in: the material's `σ` when entering, air when leaving.
#[inline(always)]
pub fn refracted_sigma<T: Real>(s: &Surface<T>, entering: T::Mask) -> V3<T> {
    V3::select(entering, s.sigma, V3::splat(Vec3::ZERO))
}

/// A hit as shading needs it: the point and normals from the primitive,
/// the incident ray's direction, throughput and medium, and the offset `ε`.
#[derive(Clone, Copy, Debug)]
pub struct HitPoint<T: Real> {
    pub p: V3<T>,
    /// Geometric and shading normals as the primitive reports them.
    pub ng: V3<T>,
    pub ns: V3<T>,
    /// The incident ray's direction and distance to the hit.
    pub d: V3<T>,
    pub t: T,
    /// Throughput `T` and medium `σ` of the incident ray.
    pub weight: V3<T>,
    pub sigma: V3<T>,
    /// The secondary-ray offset `ε(p)` of WHITTED.md §6.
    pub eps: T,
}

impl HitPoint<f32> {
    /// Where the ray `o + t·d` (throughput `weight`, medium `sigma`) hits
    /// primitive `prim` at `(t, u, v)`; its material there is
    /// `Surface::at(scene.material_of(prim), hit.p)`.
    #[allow(clippy::too_many_arguments)]
    #[inline(always)]
    pub fn at(
        scene: &Scene,
        prim: u32,
        o: Vec3,
        d: Vec3,
        (t, u, v): (f32, f32, f32),
        weight: Vec3,
        sigma: Vec3,
    ) -> Self {
        let sp = scene.prims[prim as usize].surface_at(o, d, t, u, v);
        let eps = scene.epsilon(sp.p);
        HitPoint { p: sp.p, ng: sp.ng, ns: sp.ns, d, t, weight, sigma, eps }
    }
}

/// A ray a hit spawns, in the lanes of `mask`.
#[derive(Clone, Copy, Debug)]
pub struct Child<T: Real> {
    pub mask: T::Mask,
    pub o: V3<T>,
    pub d: V3<T>,
    /// `T_child = T ⊙ w`.
    pub weight: V3<T>,
    /// The medium it travels in.
    pub sigma: V3<T>,
}

/// A shadow ray towards one light, in the lanes of `mask`, with what it adds if unblocked.
#[derive(Clone, Copy, Debug)]
pub struct ShadowRay<T: Real> {
    pub mask: T::Mask,
    pub o: V3<T>,
    pub d: V3<T>,
    /// Blocked by a hit with `0 < t < t_max = dℓ − ε`.
    pub t_max: T,
    /// `T ⊙ Eℓ ⊙ (kd·(N·L) + ks·phong)`.
    pub contribution: V3<T>,
}

/// What a hit sends on (WHITTED.md §5–§6): the ambient deposit, the state
/// its shadow rays are cast from ([`Scatter::shadow_ray`]), and its
/// reflection and refraction rays with their weights.
#[derive(Clone, Copy, Debug)]
pub struct Scatter<T: Real> {
    /// The throughput at the surface, `T ⊙ exp(−σ·t)`.
    pub weight: V3<T>,
    /// `T ⊙ (A ⊙ kd)`, deposited at once.
    pub ambient: V3<T>,
    /// The reflection ray, weight `T ⊙ (kr + kt·F)`.
    pub reflection: Child<T>,
    /// The refraction ray, weight `T ⊙ kt·(1 − F)` (none on total internal reflection).
    pub refraction: Child<T>,
    p: V3<T>,
    or: Oriented<T>,
    d: V3<T>,
    eps: T,
    surface: Surface<T>,
}

/// Everything a hit sends on, with children only in the lanes of `spawn`
/// (those within the depth cap): `Trace()` of WHITTED.md §5 up to its
/// recursion, for both engines.
#[inline(always)]
pub fn scatter<T: Real>(h: &HitPoint<T>, s: &Surface<T>, ambient_light: Vec3, spawn: T::Mask) -> Scatter<T> {
    let weight = attenuate(h.weight, h.sigma, h.t);
    let or = orient(h.ng, h.ns, h.d, s.dielectric);
    let amb = weight.hadamard(ambient(V3::splat(ambient_light), s.kd));
    let zero = V3::splat(Vec3::ZERO);
    let none = Child { mask: T::mask_splat(false), o: zero, d: zero, weight: zero, sigma: zero };
    let mut sc = Scatter {
        weight,
        ambient: amb,
        reflection: none,
        refraction: none,
        p: h.p,
        or,
        d: h.d,
        eps: h.eps,
        surface: *s,
    };
    if !T::mask_any(spawn) {
        return sc;
    }
    let dielectric = spawn & s.dielectric;
    let de = T::mask_any(dielectric).then(|| Dielectric::at(s.fresnel, s.ior, or.n, h.d, or.entering));
    let f = de.map_or(T::zero(), |de| T::select(dielectric, de.fresnel, T::zero()));

    let w = reflection_weight(s, f);
    let reflects = spawn & nonzero(w);
    if T::mask_any(reflects) {
        let d = reflect(h.d, or.n);
        let o = offset(h.p, or.ng, h.eps, d);
        sc.reflection = Child { mask: reflects, o, d, weight: weight.hadamard(w), sigma: h.sigma };
    }
    if let Some(de) = de {
        let w = refraction_weight(s, f);
        let refracts = dielectric & !de.tir() & nonzero(w);
        if T::mask_any(refracts) {
            let d = refracted_direction(h.d, or.n, &de);
            let o = offset(h.p, or.ng, h.eps, d);
            let sigma = refracted_sigma(s, or.entering);
            sc.refraction = Child { mask: refracts, o, d, weight: weight.hadamard(w), sigma };
        }
    }
    sc
}

impl<T: Real> Scatter<T> {
    /// `DirectIllumination()` for one light: a shadow ray where the surface
    /// is lit (`kd` or `ks` non-zero) and `N·L > 0`, carrying
    /// `T ⊙ Eℓ ⊙ (kd·(N·L) + ks·phong)`.
    #[inline(always)]
    pub fn shadow_ray(&self, light: &Light) -> ShadowRay<T> {
        let s = &self.surface;
        let (l, dist, e) = light_sample(light, self.p);
        let ndl = dot(self.or.n, l);
        let mask = s.lit & ndl.gt(T::zero());
        let zero = V3::splat(Vec3::ZERO);
        if !T::mask_any(mask) {
            return ShadowRay { mask, o: zero, d: l, t_max: T::zero(), contribution: zero };
        }
        let c = self.weight.hadamard(light_contribution(s, self.or.n, l, ndl, self.d, e));
        let o = offset(self.p, self.or.ng, self.eps, l);
        ShadowRay { mask, o, d: l, t_max: dist - self.eps, contribution: c }
    }

    /// Whether any lane casts shadow rays at all.
    #[inline(always)]
    pub fn lit(&self) -> bool {
        T::mask_any(self.surface.lit)
    }
}
