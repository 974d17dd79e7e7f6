use super::slab::{clip, pad, ClipBox, Corners};
use super::{in_range, safe_normalize, Aabb, Candidate, Ray};
use crate::math::lanes::Real;
use crate::math::vec::{cross, Vec3, V3};

/// A triangle `a, b, c`, optionally with vertex normals (a smooth triangle).
#[derive(Clone, Debug)]
pub struct Triangle {
    /// The vertices as given: the watertight test uses them as they are, so
    /// two triangles that share an edge compute exactly opposite edge functions.
    pub v: [Vec3; 3],
    /// Unit geometric normal `normalize((b − a) × (c − a))`.
    pub ng: Vec3,
    /// Unit vertex normals, for smooth shading.
    pub normals: Option<[Vec3; 3]>,
    /// The padded box of the vertices, inside which every hit lies.
    pub clip: Aabb,
}

impl Triangle {
    pub fn new(a: Vec3, b: Vec3, c: Vec3, normals: Option<[Vec3; 3]>) -> Self {
        let normals = normals.map(|n| [safe_normalize(n[0]), safe_normalize(n[1]), safe_normalize(n[2])]);
        let mut t = Triangle { v: [a, b, c], ng: safe_normalize(cross(b - a, c - a)), normals, clip: Aabb::EMPTY };
        t.clip = pad(t.bounds());
        t
    }

    /// The watertight test of [`intersect_triangle_lanes`] (as
    /// [`intersect_triangle_rays`]: one triangle), clipped to the triangle's padded box.
    #[inline(always)]
    pub fn intersect<T: Real>(&self, ray: &Ray<T>, t_max: T) -> Candidate<T> {
        let clip_box = Corners(V3::splat(self.clip.min), V3::splat(self.clip.max));
        let [a, b, c] = self.v;
        intersect_triangle_rays(V3::splat(a), V3::splat(b), V3::splat(c), clip_box, ray, t_max)
    }

    /// `normalize((1 − u − v)·n0 + u·n1 + v·n2)`, or `Ng` without vertex normals.
    pub fn shading_normal(&self, u: f32, v: f32) -> Vec3 {
        match &self.normals {
            None => self.ng,
            Some(n) => {
                let w = 1.0 - u - v;
                let s = n[0].scale(w) + n[1].scale(u) + n[2].scale(v);
                let l = crate::math::vec::length(s);
                if l > 0.0 && l.is_finite() {
                    V3::new(s.x / l, s.y / l, s.z / l)
                } else {
                    self.ng
                }
            }
        }
    }

    /// The edges `(b − a, c − a)`.
    pub fn edges(&self) -> (Vec3, Vec3) {
        (self.v[1] - self.v[0], self.v[2] - self.v[0])
    }

    pub fn vertices(&self) -> [Vec3; 3] {
        self.v
    }

    pub fn bounds(&self) -> Aabb {
        let mut b = Aabb::EMPTY;
        for p in self.v {
            b.grow(p);
        }
        b
    }
}

/// The watertight ray–triangle test of Woop, Benthin and Wald (2013), with
/// a triangle or a ray per lane (the same operations in the same order, so
/// lane `i` is bit for bit the scalar test of its ray and triangle).
///
/// With `A = a − O` (likewise `B`, `C`) and the ray's shear ([`Ray`]), each
/// vertex is projected as `A_x = A_kx − Sx·A_kz`, `A_y = A_ky − Sy·A_kz`;
/// the edge functions are `U = C_x·B_y − C_y·B_x`, `V = A_x·C_y − A_y·C_x`,
/// `W = B_x·A_y − B_y·A_x`, and the ray passes inside when they have no two
/// opposite signs. Then `det = U + V + W`, `T = U·Sz·A_kz + V·Sz·B_kz +
/// W·Sz·C_kz`, `t = T/det`, and the barycentrics of `b` and `c` are
/// `u = V/det`, `v = W/det`.
///
/// Why it is watertight: an edge function depends only on its two vertices
/// and the ray, and the edge shared by two triangles gives exactly opposite
/// values (a product commutes exactly and `fl(p − q) = −fl(q − p)`). Each
/// rounded 2-D determinant has the exact sign of the determinant of the
/// projected coordinates or is 0 (rounding is monotonic), and 0 counts as
/// inside, so a ray through a shared edge or vertex of a closed mesh hits at
/// least one triangle. A ray in the triangle's plane has `det = 0` (or a
/// `t` the box clip bounds): `det = 0` is a miss.
///
/// Accepted: inside, `det ≠ 0`, `0 < t < t_max`, and `t` within the ray's
/// interval through the triangle's padded box (planes `near`, `far`).
///
/// This form, for one ray against a triangle per lane, computes every
/// lane; [`intersect_triangle_rays`] is the same test for rays against one
/// triangle.
#[inline(always)]
pub fn intersect_triangle_lanes<T: Real>(
    a: V3<T>,
    b: V3<T>,
    c: V3<T>,
    clip_box: impl ClipBox<T>,
    ray: &Ray<T>,
    t_max: T,
) -> Candidate<T> {
    intersect_triangle_lanes_from(a - ray.o, b - ray.o, c - ray.o, clip_box, ray, t_max)
}

/// [`intersect_triangle_lanes`] for rays (or one ray, `T = f32`) against one
/// triangle: when no lane passes inside the edges, it answers a miss in
/// every lane (`t = u = v = 0`) before the division and the box clip, and
/// a lane outside the edges gets the same zeros when its block goes on, so
/// that every lane is the scalar call's bits. Coherent rays mostly agree
/// on a triangle, so the branch is taken or not for all of them; with a
/// different triangle per lane it is taken less often and mispredicted,
/// which is why the other form has none. The two forms differ only in the
/// values of missing lanes, which no consumer reads (a candidate is taken
/// under its mask).
#[inline(always)]
pub fn intersect_triangle_rays<T: Real>(
    a: V3<T>,
    b: V3<T>,
    c: V3<T>,
    clip_box: impl ClipBox<T>,
    ray: &Ray<T>,
    t_max: T,
) -> Candidate<T> {
    intersect_triangle_rays_from(a - ray.o, b - ray.o, c - ray.o, clip_box, ray, t_max)
}

/// [`intersect_triangle_rays`] given the vertices already relative to the
/// rays' origin, `a − O`, `b − O`, `c − O` (each rounded as the test
/// rounds it): for rays that share one origin, bit for bit, so the
/// subtraction is done once for all of them.
#[inline(always)]
pub fn intersect_triangle_rays_from<T: Real>(
    pa: V3<T>,
    pb: V3<T>,
    pc: V3<T>,
    clip_box: impl ClipBox<T>,
    ray: &Ray<T>,
    t_max: T,
) -> Candidate<T> {
    triangle_lanes::<T, true>(pa, pb, pc, clip_box, ray, t_max)
}

/// [`intersect_triangle_lanes`] given the vertices relative to the origin,
/// as [`intersect_triangle_rays_from`].
#[inline(always)]
pub fn intersect_triangle_lanes_from<T: Real>(
    pa: V3<T>,
    pb: V3<T>,
    pc: V3<T>,
    clip_box: impl ClipBox<T>,
    ray: &Ray<T>,
    t_max: T,
) -> Candidate<T> {
    triangle_lanes::<T, false>(pa, pb, pc, clip_box, ray, t_max)
}

/// The one formula of both forms, from the vertices relative to the
/// origin on; `EARLY_MISS` adds the all-outside exit.
#[inline(always)]
fn triangle_lanes<T: Real, const EARLY_MISS: bool>(
    pa: V3<T>,
    pb: V3<T>,
    pc: V3<T>,
    clip_box: impl ClipBox<T>,
    ray: &Ray<T>,
    t_max: T,
) -> Candidate<T> {
    /* sheared and projected */
    let (az, bz, cz) = (ray.kz(pa), ray.kz(pb), ray.kz(pc));
    let ax = ray.kx(pa) - ray.sx * az;
    let ay = ray.ky(pa) - ray.sy * az;
    let bx = ray.kx(pb) - ray.sx * bz;
    let by = ray.ky(pb) - ray.sy * bz;
    let cx = ray.kx(pc) - ray.sx * cz;
    let cy = ray.ky(pc) - ray.sy * cz;
    /* edge functions */
    let u = cx * by - cy * bx;
    let v = ax * cy - ay * cx;
    let w = bx * ay - by * ax;
    let zero = T::zero();
    let neg = u.lt(zero) | v.lt(zero) | w.lt(zero);
    let pos = u.gt(zero) | v.gt(zero) | w.gt(zero);
    let outside = neg & pos;
    if EARLY_MISS && !T::mask_any(!outside) {
        return Candidate { mask: outside & !outside, t: zero, u: zero, v: zero };
    }
    /* distance and barycentrics */
    let det = u + v + w;
    let tn = u * (ray.sz * az) + v * (ray.sz * bz) + w * (ray.sz * cz);
    let inv_det = T::one() / det;
    let t = tn * inv_det;
    let inside = !outside & !det.eq(zero);
    let mask = clip(inside & in_range(t, t_max), clip_box, ray.o, ray.inv, t);
    let (u, v) = (v * inv_det, w * inv_det);
    if EARLY_MISS {
        // A lane outside the edges gets the early miss's zeros in a block
        // that goes on too, so each lane is still the one-lane call's bits.
        let keep = !outside;
        return Candidate {
            mask,
            t: T::select(keep, t, zero),
            u: T::select(keep, u, zero),
            v: T::select(keep, v, zero),
        };
    }
    Candidate { mask, t, u, v }
}
