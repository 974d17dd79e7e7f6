use super::{in_range, Candidate, Ray};
use crate::math::lanes::Real;
use crate::math::vec::{dot, Vec3, V3};

/// The infinite plane `N·X = d`, `N` unit length.
#[derive(Clone, Debug)]
pub struct Plane {
    pub normal: Vec3,
    pub d: f32,
}

impl Plane {
    /// `t = (d − N·O)/(N·D)`; a ray parallel to the plane gives ±∞ or NaN,
    /// which the range test rejects.
    #[inline(always)]
    pub fn intersect<T: Real>(&self, ray: &Ray<T>, t_max: T) -> Candidate<T> {
        let (o, d) = (ray.o, ray.d);
        let n = V3::splat(self.normal);
        let t = (T::splat(self.d) - dot(n, o)) / dot(n, d);
        Candidate { mask: in_range(t, t_max), t, u: T::zero(), v: T::zero() }
    }
}
