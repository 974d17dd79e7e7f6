use super::{in_range, safe_normalize, Aabb, Hit};
use crate::lanes::Real;
use crate::vec::{dot, Vec3, V3};

/// A sphere `|X − C|² = r²`.
#[derive(Clone, Debug)]
pub struct Sphere {
    pub center: Vec3,
    pub radius: f32,
    pub radius2: f32,
}

impl Sphere {
    /// `radius` must be positive and finite (the loaders check).
    pub fn new(center: Vec3, radius: f32) -> Self {
        Sphere { center, radius, radius2: radius * radius }
    }

    /// With `oc = O − C`, `a = D·D`, `b = oc·D`, `c = oc·oc − r²`,
    /// `Δ = b² − a·c`: `t = (−b ∓ √Δ)/a`, the nearer root if it is positive.
    #[inline(always)]
    pub fn intersect<T: Real>(&self, o: V3<T>, d: V3<T>, t_max: T) -> Hit<T> {
        /* quadratic */
        let oc = o - V3::splat(self.center);
        let a = dot(d, d);
        let b = dot(oc, d);
        let c = dot(oc, oc) - T::splat(self.radius2);
        let disc = b * b - a * c;
        let s = disc.sqrt();
        let t0 = (b.neg() - s) / a;
        let t1 = (b.neg() + s) / a;
        /* nearer positive root */
        let t = T::select(t0.gt(T::zero()), t0, t1);
        Hit { mask: disc.ge(T::zero()) & in_range(t, t_max), t, u: T::zero(), v: T::zero() }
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
