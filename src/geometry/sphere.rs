use super::slab::{clip, pad, ClipBox, Corners};
use super::{in_range, safe_normalize, Aabb, Candidate, Ray};
use crate::math::lanes::Real;
use crate::math::vec::{dot, Vec3, V3};

/// A sphere `|X − C|² = r²`.
#[derive(Clone, Debug)]
pub struct Sphere {
    pub center: Vec3,
    pub radius: f32,
    pub radius2: f32,
    /// The padded box, inside which every hit lies.
    pub clip: Aabb,
}

impl Sphere {
    /// `radius` must be positive and finite (the loaders check).
    pub fn new(center: Vec3, radius: f32) -> Self {
        let mut s = Sphere { center, radius, radius2: radius * radius, clip: Aabb::EMPTY };
        s.clip = pad(s.bounds());
        s
    }

    /// With `f = O − C`, `a = D·D`, `b = f·D`, `c = f·f − r²`: the
    /// discriminant is computed as `Δ = a·(r² − |f − (b/a)·D|²)`, which keeps
    /// its precision for origins far from the sphere (the textbook `b² − a·c`
    /// cancels catastrophically there and accepts rays that miss), and the
    /// roots as `q = −(b + sign(b)·√Δ)`, `t = c/q` and `t = q/a` (Ray Tracing
    /// Gems, ch. 7); the nearer positive one is the hit, if it lies within
    /// the ray's interval through the sphere's padded box.
    #[inline(always)]
    pub fn intersect<T: Real>(&self, ray: &Ray<T>, t_max: T) -> Candidate<T> {
        let b = Corners(V3::splat(self.clip.min), V3::splat(self.clip.max));
        intersect_sphere_lanes(V3::splat(self.center), T::splat(self.radius2), b, ray, t_max)
    }

    /// Outward unit normal `(P − C)/r`.
    pub fn normal(&self, p: Vec3) -> Vec3 {
        safe_normalize(p - self.center)
    }

    pub fn bounds(&self) -> Aabb {
        let r = V3::new(self.radius, self.radius, self.radius);
        Aabb { min: self.center - r, max: self.center + r }
    }
}

/// [`Sphere::intersect`] with a sphere per lane: the same operations in the
/// same order, so lane `i` of one ray against eight spheres has exactly the
/// bits of the scalar test of that ray and sphere `i`.
#[inline(always)]
pub fn intersect_sphere_lanes<T: Real>(
    center: V3<T>,
    radius2: T,
    clip_box: impl ClipBox<T>,
    ray: &Ray<T>,
    t_max: T,
) -> Candidate<T> {
    let (o, d) = (ray.o, ray.d);
    /* quadratic */
    let f = o - center;
    let a = dot(d, d);
    let b = dot(f, d);
    let r2 = radius2;
    let c = dot(f, f) - r2;
    let p = f - d.scale(b / a);
    let disc = a * (r2 - dot(p, p));
    let real = disc.ge(T::zero());
    if T::WIDTH > 1 && !T::mask_any(real) {
        // No lane has real roots: the roots' divisions and the clip are
        // skipped (wide tests only: the scalar one runs straight through).
        // A miss reports t = 0 either way, so every lane keeps the scalar bits.
        return Candidate { mask: real, t: T::zero(), u: T::zero(), v: T::zero() };
    }
    let s = disc.sqrt();
    let q = T::select(b.lt(T::zero()), s - b, (b + s).neg());
    let ta = c / q;
    let tb = q / a;
    /* nearer positive root */
    let t0 = ta.min_cs(tb);
    let t1 = tb.max_cs(ta);
    let t = T::select(t0.gt(T::zero()), t0, t1);
    let mask = clip(real & in_range(t, t_max), clip_box, o, ray.inv, t);
    Candidate { mask, t: T::select(mask, t, T::zero()), u: T::zero(), v: T::zero() }
}
