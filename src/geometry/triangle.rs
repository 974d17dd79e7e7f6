use super::{in_range, safe_normalize, Aabb, Hit};
use crate::lanes::Real;
use crate::vec::{cross, dot, Vec3, V3};

/// A triangle `v0, v0 + e1, v0 + e2`, optionally with vertex normals
/// (a smooth triangle).
#[derive(Clone, Debug)]
pub struct Triangle {
    pub v0: Vec3,
    pub e1: Vec3,
    pub e2: Vec3,
    /// Unit geometric normal `normalize(e1 × e2)`.
    pub ng: Vec3,
    /// Unit vertex normals, for smooth shading.
    pub normals: Option<[Vec3; 3]>,
}

impl Triangle {
    pub fn new(a: Vec3, b: Vec3, c: Vec3, normals: Option<[Vec3; 3]>) -> Self {
        let e1 = b - a;
        let e2 = c - a;
        let normals = normals.map(|n| [safe_normalize(n[0]), safe_normalize(n[1]), safe_normalize(n[2])]);
        Triangle { v0: a, e1, e2, ng: safe_normalize(cross(e1, e2)), normals }
    }

    /// Möller–Trumbore: `P = D × e2`, `det = e1·P`, `S = O − v0`,
    /// `u = (S·P)/det`, `Q = S × e1`, `v = (D·Q)/det`, `t = (e2·Q)/det`;
    /// a hit when `u ≥ 0, v ≥ 0, u + v ≤ 1`. A ray in the triangle's plane
    /// has `det = 0`; the resulting ∞/NaN fail the tests.
    #[inline(always)]
    pub fn intersect<T: Real>(&self, o: V3<T>, d: V3<T>, t_max: T) -> Hit<T> {
        intersect_triangle_lanes(V3::splat(self.v0), V3::splat(self.e1), V3::splat(self.e2), o, d, t_max)
    }

    /// `normalize((1 − u − v)·n0 + u·n1 + v·n2)`, or `Ng` without vertex normals.
    pub fn shading_normal(&self, u: f32, v: f32) -> Vec3 {
        match &self.normals {
            None => self.ng,
            Some(n) => {
                let w = 1.0 - u - v;
                let s = n[0].scale(w) + n[1].scale(u) + n[2].scale(v);
                let l = crate::vec::length(s);
                if l > 0.0 && l.is_finite() {
                    V3::new(s.x / l, s.y / l, s.z / l)
                } else {
                    self.ng
                }
            }
        }
    }

    pub fn vertices(&self) -> [Vec3; 3] {
        [self.v0, self.v0 + self.e1, self.v0 + self.e2]
    }

    pub fn bounds(&self) -> Aabb {
        let mut b = Aabb::EMPTY;
        for p in self.vertices() {
            b.grow(p);
        }
        b
    }
}

/// [`Triangle::intersect`] with a triangle per lane: the same operations in
/// the same order, so lane `i` of one ray against eight triangles has exactly
/// the bits of the scalar test of that ray and triangle `i`.
#[inline(always)]
pub fn intersect_triangle_lanes<T: Real>(v0: V3<T>, e1: V3<T>, e2: V3<T>, o: V3<T>, d: V3<T>, t_max: T) -> Hit<T> {
    /* determinant */
    let p = cross(d, e2);
    let det = dot(e1, p);
    let inv = T::one() / det;
    /* barycentric tests */
    let s = o - v0;
    let u = dot(s, p) * inv;
    let q = cross(s, e1);
    let v = dot(d, q) * inv;
    /* depth test */
    let t = dot(e2, q) * inv;
    let inside = u.ge(T::zero()) & v.ge(T::zero()) & (u + v).le(T::one());
    Hit { mask: inside & in_range(t, t_max), t, u, v }
}
