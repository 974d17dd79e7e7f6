//! Per-primitive intersection formulas (WHITTED.md §3), each written once
//! over [`Real`] so that lane `i` of the 8-wide kernel is bit for bit the
//! scalar result for ray `i`. Every kernel returns a [`Candidate`] `(mask, t, u, v)`: `mask`
//! is set where `0 < t < t_max`, and `(u, v)` are the primitive's own
//! surface parameters (barycentrics for triangles), used by [`Shape::surface_at`].

mod cone;
mod plane;
mod polygon;
mod ray;
pub mod slab;
mod sphere;
mod triangle;

pub use cone::{intersect_cone_lanes, Cone, ConeLanes};
pub use plane::Plane;
pub use polygon::{Bands, Polygon};
pub use ray::Ray;
pub use sphere::{intersect_sphere_lanes, Sphere};
pub use triangle::Triangle;
pub use triangle::{
    intersect_triangle_lanes, intersect_triangle_lanes_from, intersect_triangle_rays, intersect_triangle_rays_from,
};

use crate::math::lanes::Real;
use crate::math::vec::{Vec3, V3};

/// A primitive's candidate hit for some rays, before the tie rule: hit
/// mask, distance, surface parameters. It becomes a [`RayHit`] through
/// [`RayHit::offer`]. Every lane, hit or miss, has the bits of the scalar
/// test of its ray and primitive (`tests/lanes.rs`); the tests that skip
/// work once every lane has failed (spheres, cones) report a miss as
/// `t = u = v = 0`, so that skipping changes no lane.
#[derive(Clone, Copy, Debug)]
pub struct Candidate<T: Real> {
    pub mask: T::Mask,
    pub t: T,
    pub u: T,
    pub v: T,
}

/// The primitive index of a miss, in every lane type and every engine.
pub const MISS: i32 = -1;

/// The closest hit of one ray (`RayHit<f32>`, [`RayHit1`]) or of eight
/// ([`RayHit8`]): distance, surface parameters and primitive index, the
/// index [`MISS`] (at `t = t_max`) where nothing was hit. Every traversal of
/// both engines returns this record.
#[derive(Clone, Copy, Debug)]
pub struct RayHit<T: Real> {
    pub t: T,
    pub u: T,
    pub v: T,
    pub prim: T::Index,
}

/// The closest hit of one ray.
pub type RayHit1 = RayHit<f32>;
/// The closest hits of eight rays, one per lane.
pub type RayHit8 = RayHit<crate::math::lanes::F8>;

impl<T: Real> RayHit<T> {
    /// Nothing hit yet: `t = t_max`, index [`MISS`].
    #[inline(always)]
    pub fn miss(t_max: T) -> Self {
        RayHit { t: t_max, u: T::zero(), v: T::zero(), prim: T::index_splat(MISS) }
    }

    /// Per lane: nothing was hit.
    #[inline(always)]
    pub fn is_miss(&self) -> T::Mask {
        T::index_eq(self.prim, T::index_splat(MISS))
    }

    /// Keep primitive `prim`'s candidate `c` in the lanes `lanes` where it
    /// hits and is [`closer`]; returns those lanes.
    #[inline(always)]
    pub fn offer(&mut self, c: &Candidate<T>, prim: T::Index, lanes: T::Mask) -> T::Mask {
        let take = c.mask & lanes & closer(c.t, prim, self.t, self.prim);
        if T::mask_any(take) {
            self.t = T::select(take, c.t, self.t);
            self.u = T::select(take, c.u, self.u);
            self.v = T::select(take, c.v, self.v);
            self.prim = T::index_select(take, prim, self.prim);
        }
        take
    }
}

impl RayHit1 {
    /// The primitive hit, `None` on a miss.
    #[inline(always)]
    pub fn hit(&self) -> Option<u32> {
        (self.prim != MISS).then_some(self.prim as u32)
    }

    /// `(prim, t, u, v)` as bits, for comparing answers bit for bit.
    pub fn to_bits(&self) -> (i32, u32, u32, u32) {
        (self.prim, self.t.to_bits(), self.u.to_bits(), self.v.to_bits())
    }
}

impl RayHit8 {
    /// Lane `l` as a single-ray hit.
    #[inline(always)]
    pub fn lane(&self, l: usize) -> RayHit1 {
        self.lanes()[l]
    }

    /// Every lane as a single-ray hit.
    #[inline(always)]
    pub fn lanes(&self) -> [RayHit1; crate::math::lanes::LANES] {
        let (t, u, v, prim) = (self.t.to_array(), self.u.to_array(), self.v.to_array(), self.prim.to_array());
        std::array::from_fn(|l| RayHit { t: t[l], u: u[l], v: v[l], prim: prim[l] })
    }

    /// Eight single-ray hits as one.
    #[inline(always)]
    pub fn from_lanes(h: [RayHit1; crate::math::lanes::LANES]) -> Self {
        use crate::math::lanes::{F8, I8};
        RayHit {
            t: F8::from(h.map(|h| h.t)),
            u: F8::from(h.map(|h| h.u)),
            v: F8::from(h.map(|h| h.v)),
            prim: I8::from(h.map(|h| h.prim)),
        }
    }
}

impl<T: Real + PartialEq> PartialEq for RayHit<T> {
    fn eq(&self, o: &Self) -> bool {
        self.t == o.t && self.u == o.u && self.v == o.v && self.prim == o.prim
    }
}

/// An axis-aligned bounding box.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Aabb {
    pub min: Vec3,
    pub max: Vec3,
}

impl Aabb {
    pub const EMPTY: Aabb = Aabb {
        min: V3::new(f32::INFINITY, f32::INFINITY, f32::INFINITY),
        max: V3::new(f32::NEG_INFINITY, f32::NEG_INFINITY, f32::NEG_INFINITY),
    };
    /// All of space: the clip box of a primitive whose bounds are not finite.
    pub const EVERYTHING: Aabb = Aabb {
        min: V3::new(f32::NEG_INFINITY, f32::NEG_INFINITY, f32::NEG_INFINITY),
        max: V3::new(f32::INFINITY, f32::INFINITY, f32::INFINITY),
    };
    pub fn grow(&mut self, p: Vec3) {
        self.min = V3::new(self.min.x.min_cs(p.x), self.min.y.min_cs(p.y), self.min.z.min_cs(p.z));
        self.max = V3::new(self.max.x.max_cs(p.x), self.max.y.max_cs(p.y), self.max.z.max_cs(p.z));
    }
    /// The box grown by both corners of `o`. For a non-empty `o` that is the
    /// union; an empty `o` (min +∞, max −∞) gives all of space, so callers
    /// that may meet empty boxes skip them (the BVH builder's SAH sweep does,
    /// and joins its non-empty boxes with half the compare-and-selects).
    pub fn union(&self, o: &Aabb) -> Aabb {
        let mut b = *self;
        b.grow(o.min);
        b.grow(o.max);
        b
    }
    pub fn is_empty(&self) -> bool {
        !(self.min.x <= self.max.x && self.min.y <= self.max.y && self.min.z <= self.max.z)
    }
    pub fn diagonal(&self) -> f32 {
        if self.is_empty() {
            return 0.0;
        }
        crate::math::vec::length(self.max - self.min)
    }
    pub fn center(&self) -> Vec3 {
        (self.min + self.max).scale(0.5)
    }
    pub fn contains(&self, o: &Aabb) -> bool {
        o.min.x >= self.min.x
            && o.min.y >= self.min.y
            && o.min.z >= self.min.z
            && o.max.x <= self.max.x
            && o.max.y <= self.max.y
            && o.max.z <= self.max.z
    }
    pub fn surface_area(&self) -> f32 {
        if self.is_empty() {
            return 0.0;
        }
        let e = self.max - self.min;
        2.0 * (e.x * e.y + e.y * e.z + e.z * e.x)
    }
}

/// The kinds of primitive, for statistics and tests.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub enum Kind {
    Sphere,
    Plane,
    Triangle,
    SmoothTriangle,
    Polygon,
    Cone,
}

impl Kind {
    pub const ALL: [Kind; 6] =
        [Kind::Sphere, Kind::Plane, Kind::Triangle, Kind::SmoothTriangle, Kind::Polygon, Kind::Cone];
    pub fn name(self) -> &'static str {
        match self {
            Kind::Sphere => "sphere",
            Kind::Plane => "plane",
            Kind::Triangle => "triangle",
            Kind::SmoothTriangle => "smooth_triangle",
            Kind::Polygon => "polygon",
            Kind::Cone => "cone",
        }
    }
}

/// One primitive of the scene. Its index in [`crate::scene::Scene::prims`]
/// is its identity for the tie rule of §3.
#[derive(Clone, Debug)]
pub enum Shape {
    Sphere(Sphere),
    Plane(Plane),
    Triangle(Triangle),
    Polygon(Polygon),
    Cone(Cone),
}

/// Where a ray met a surface: the point and its normals (§3: `Ng` geometric,
/// `Ns` shading), both unit length, not yet flipped to face the ray.
#[derive(Clone, Copy, Debug)]
pub struct SurfacePoint {
    pub p: Vec3,
    pub ng: Vec3,
    pub ns: Vec3,
}

/// The hit point `I = O + t·D`, written once for every engine.
#[inline(always)]
pub fn hit_point<T: Real>(o: V3<T>, d: V3<T>, t: T) -> V3<T> {
    o + d.scale(t)
}

impl Shape {
    pub fn kind(&self) -> Kind {
        match self {
            Shape::Sphere(_) => Kind::Sphere,
            Shape::Plane(_) => Kind::Plane,
            Shape::Triangle(t) if t.normals.is_some() => Kind::SmoothTriangle,
            Shape::Triangle(_) => Kind::Triangle,
            Shape::Polygon(_) => Kind::Polygon,
            Shape::Cone(_) => Kind::Cone,
        }
    }

    /// The ray–primitive test, over any lane width. A bounded primitive
    /// accepts a hit only within the ray's interval through its own padded
    /// box ([`Shape::clip_box`], the rule of [`slab`]).
    #[inline(always)]
    pub fn intersect<T: Real>(&self, ray: &Ray<T>, t_max: T) -> Candidate<T> {
        match self {
            Shape::Sphere(s) => s.intersect(ray, t_max),
            Shape::Plane(s) => s.intersect(ray, t_max),
            Shape::Triangle(s) => s.intersect(ray, t_max),
            Shape::Polygon(s) => s.intersect(ray, t_max),
            Shape::Cone(s) => s.intersect(ray, t_max),
        }
    }

    /// [`Self::intersect`], bit for bit, by the wavefront engine's faster
    /// forms where a primitive has one ([`Polygon::intersect_banded`]).
    #[inline(always)]
    pub fn intersect_fast<T: Real>(&self, ray: &Ray<T>, t_max: T) -> Candidate<T> {
        match self {
            Shape::Polygon(s) => s.intersect_banded(ray, t_max),
            _ => self.intersect(ray, t_max),
        }
    }

    /// The padded box a bounded primitive's hits lie in (the box the BVH
    /// builds over); `None` for the unbounded plane.
    pub fn clip_box(&self) -> Option<Aabb> {
        match self {
            Shape::Sphere(s) => Some(s.clip),
            Shape::Plane(_) => None,
            Shape::Triangle(s) => Some(s.clip),
            Shape::Polygon(s) => Some(s.clip),
            Shape::Cone(s) => Some(s.clip),
        }
    }

    /// Bounds; `None` for the unbounded plane.
    pub fn bounds(&self) -> Option<Aabb> {
        match self {
            Shape::Sphere(s) => Some(s.bounds()),
            Shape::Plane(_) => None,
            Shape::Triangle(s) => Some(s.bounds()),
            Shape::Polygon(s) => Some(s.bounds()),
            Shape::Cone(s) => Some(s.bounds()),
        }
    }

    /// Point and normals where the ray `o + t·d` hit with parameters `(u, v)`.
    #[inline(always)]
    pub fn surface_at(&self, o: Vec3, d: Vec3, t: f32, u: f32, v: f32) -> SurfacePoint {
        let p = hit_point(o, d, t);
        let (ng, ns) = match self {
            Shape::Sphere(s) => {
                let n = s.normal(p);
                (n, n)
            }
            Shape::Plane(s) => (s.normal, s.normal),
            Shape::Triangle(s) => (s.ng, s.shading_normal(u, v)),
            Shape::Polygon(s) => (s.ng, s.ng),
            Shape::Cone(s) => {
                let n = s.normal(p);
                (n, n)
            }
        };
        SurfacePoint { p, ng, ns }
    }
}

/// The tie rule of docs/MODEL.md §3, the one definition every traversal
/// calls: a candidate hit `(t, prim)` replaces the best `(best_t, best_prim)`
/// when `t < best_t`, or `t == best_t` and its index is lower. So exact ties
/// have one winner whatever order primitives are tested in. (A miss is
/// index [`MISS`] at `t_max`; no accepted hit has `t = t_max`.)
#[inline(always)]
pub fn closer<T: Real>(t: T, prim: T::Index, best_t: T, best_prim: T::Index) -> T::Mask {
    t.lt(best_t) | (t.eq(best_t) & T::index_lt(prim, best_prim))
}

/// `0 < t < t_max`, the acceptance test of every kernel.
#[inline(always)]
pub(crate) fn in_range<T: Real>(t: T, t_max: T) -> T::Mask {
    t.gt(T::zero()) & t.lt(t_max)
}

/// A unit normal, or a fallback axis if the vector is degenerate (zero or
/// not finite), so no NaN normal ever reaches shading.
pub(crate) fn safe_normalize(v: Vec3) -> Vec3 {
    let l = crate::math::vec::length(v);
    if l > 0.0 && l.is_finite() {
        V3::new(v.x / l, v.y / l, v.z / l)
    } else {
        V3::new(0.0, 0.0, 1.0)
    }
}
