use super::slab::{clip, pad, Corners};
use super::{in_range, safe_normalize, Aabb, Candidate, Ray};
use crate::math::lanes::Real;
use crate::math::vec::{cross, dot, Vec3, V3};

/// A planar polygon of more than three vertices, possibly concave. Its plane
/// comes from the first three vertices (NFF's rule); inside-ness is the
/// even–odd crossing test in the plane's dominant-axis projection.
#[derive(Clone, Debug)]
pub struct Polygon {
    pub vertices: Vec<Vec3>,
    /// Unnormalized plane normal `(v1 − v0) × (v2 − v0)`.
    pub n: Vec3,
    /// Unit geometric normal.
    pub ng: Vec3,
    /// The two kept axes of the projection (the one where `|n|` is largest is dropped).
    pub axes: (usize, usize),
    /// Edges in the projection: `(a_u, a_v, b_v, slope)` with
    /// `slope = (b_u − a_u)/(b_v − a_v)`, precomputed once.
    pub edges: Vec<[f32; 4]>,
    /// [`Polygon::bounds`], found once (each of its vertices costs a division).
    pub lifted: Aabb,
    /// The padded box of [`Polygon::bounds`], inside which every hit lies.
    pub clip: Aabb,
    /// The edges sorted into bands of the projection's `v` axis, for
    /// [`Polygon::intersect_banded`].
    pub bands: Bands,
}

/// The edges of a polygon by bands of `v`: band `b` lists every edge whose
/// `v` span `[min(a_v, b_v), max(a_v, b_v)]` meets it, where a value's band
/// is `⌊(v − v0)·scale⌋` clamped to the bands (monotonic in `v`). An edge is crossed at a
/// point `P` only when `P_v` lies in its span, so in `band(P_v)`'s list.
#[derive(Clone, Debug, Default)]
pub struct Bands {
    /// The least vertex `v`, and bands per unit of `v`.
    v0: f32,
    scale: f32,
    /// Bands (0: none, the polygon is tested edge by edge).
    n: usize,
    /// Band `b`'s edges are `edges[starts[b]..starts[b + 1]]`, copies of
    /// the polygon's (contiguous per band; no bands: empty).
    starts: Vec<u32>,
    edges: Vec<[f32; 4]>,
    /// Band `b`'s list holds first the edges that also meet band `b − 1`,
    /// then from `edges[fresh[b]]` on those whose span starts in band `b`
    /// (so that a walk over a run of bands takes each edge once).
    fresh: Vec<u32>,
}

impl Bands {
    /// Polygons with fewer edges are tested edge by edge.
    const MIN_EDGES: usize = 16;

    fn new(edges: &[[f32; 4]]) -> Self {
        if edges.len() < Self::MIN_EDGES {
            return Bands::default();
        }
        let (lo, hi) = edges.iter().fold((f32::INFINITY, f32::NEG_INFINITY), |(lo, hi), e| {
            (lo.min_cs(e[1]).min_cs(e[2]), hi.max_cs(e[1]).max_cs(e[2]))
        });
        let n = (edges.len() / 4).min(64);
        let scale = n as f32 / (hi - lo);
        if !(scale.is_finite() && scale > 0.0) {
            return Bands::default();
        }
        let mut b = Bands { v0: lo, scale, n, starts: Vec::new(), edges: Vec::new(), fresh: Vec::new() };
        let spans: Vec<(usize, usize)> =
            edges.iter().map(|e| (b.band(e[1].min_cs(e[2])), b.band(e[1].max_cs(e[2])))).collect();
        // Count each band's edges, then place them (edge order within a band).
        let mut starts = vec![0u32; n + 1];
        for &(first, last) in &spans {
            for c in &mut starts[first + 1..=last + 1] {
                *c += 1;
            }
        }
        for i in 0..n {
            starts[i + 1] += starts[i];
        }
        let mut next = starts.clone();
        let mut ids = vec![0u32; starts[n] as usize];
        for (k, &(first, last)) in spans.iter().enumerate() {
            for slot in &mut next[first..=last] {
                ids[*slot as usize] = k as u32;
                *slot += 1;
            }
        }
        // Within each band, the edges that continue from the band below
        // go first (a stable partition: edge order otherwise kept).
        b.fresh = vec![0; n];
        for band in 0..n {
            let list = &mut ids[starts[band] as usize..starts[band + 1] as usize];
            list.sort_by_key(|&k| spans[k as usize].0 == band);
            b.fresh[band] = starts[band] + list.iter().filter(|&&k| spans[k as usize].0 < band).count() as u32;
        }
        b.starts = starts;
        b.edges = ids.iter().map(|&k| edges[k as usize]).collect();
        b
    }

    /// Bands, 0 when the polygon has none.
    fn count(&self) -> usize {
        self.n
    }

    /// The band of `v`: `⌊(v − v0)·scale⌋` clamped to the bands (NaN and
    /// values below `v0` in band 0). Monotonic in `v`.
    #[inline(always)]
    fn band(&self, v: f32) -> usize {
        let x = (v - self.v0) * self.scale;
        // `as` saturates and truncates: monotonic, and floor for x ≥ 0.
        let b = if x >= 0.0 { x as usize } else { 0 };
        b.min(self.n - 1)
    }

    /// The edges of band `b`.
    #[inline(always)]
    fn edges(&self, b: usize) -> &[[f32; 4]] {
        &self.edges[self.starts[b] as usize..self.starts[b + 1] as usize]
    }

    /// The edges of band `b` whose span starts there (not in band `b − 1`).
    #[inline(always)]
    fn fresh_edges(&self, b: usize) -> &[[f32; 4]] {
        &self.edges[self.fresh[b] as usize..self.starts[b + 1] as usize]
    }
}

#[inline(always)]
fn comp<T: Copy>(v: V3<T>, i: usize) -> T {
    match i {
        0 => v.x,
        1 => v.y,
        _ => v.z,
    }
}

impl Polygon {
    /// At least three vertices (the loaders check).
    pub fn new(vertices: Vec<Vec3>) -> Self {
        let n = cross(vertices[1] - vertices[0], vertices[2] - vertices[0]);
        let (ax, ay, az) = (n.x.abs(), n.y.abs(), n.z.abs());
        let drop = if ax >= ay && ax >= az {
            0
        } else if ay >= az {
            1
        } else {
            2
        };
        let axes = match drop {
            0 => (1, 2),
            1 => (2, 0),
            _ => (0, 1),
        };
        let m = vertices.len();
        let edges: Vec<[f32; 4]> = (0..m)
            .map(|i| {
                let a = vertices[i];
                let b = vertices[(i + 1) % m];
                let (au, av) = (comp(a, axes.0), comp(a, axes.1));
                let (bu, bv) = (comp(b, axes.0), comp(b, axes.1));
                [au, av, bv, (bu - au) / (bv - av)]
            })
            .collect();
        let bands = Bands::new(&edges);
        let mut p =
            Polygon { ng: safe_normalize(n), n, axes, edges, vertices, lifted: Aabb::EMPTY, clip: Aabb::EMPTY, bands };
        p.lifted = p.lifted_bounds();
        p.clip = pad(p.lifted);
        p
    }

    /// Plane: `t = n·(v0 − O)/(n·D)`, `P = O + t·D`. Inside: an edge `(a, b)`
    /// is crossed when exactly one of `a_v > P_v`, `b_v > P_v` holds (half-open)
    /// and `P_u < a_u + (P_v − a_v)·slope`; odd crossings mean inside.
    /// Returns the projected hit point as `(u, v)`. A hit counts only within
    /// the ray's interval through the polygon's padded box.
    #[inline(always)]
    pub fn intersect<T: Real>(&self, ray: &Ray<T>, t_max: T) -> Candidate<T> {
        let (o, d) = (ray.o, ray.d);
        /* plane */
        let n = V3::splat(self.n);
        let t = dot(n, V3::splat(self.vertices[0]) - o) / dot(n, d);
        let b = Corners(V3::splat(self.clip.min), V3::splat(self.clip.max));
        let mut mask = clip(in_range(t, t_max), b, o, ray.inv, t);
        if !T::mask_any(mask) {
            return Candidate { mask, t, u: T::zero(), v: T::zero() };
        }
        /* even-odd crossings in the projection */
        let p = super::hit_point(o, d, t);
        let pu = comp(p, self.axes.0);
        let pv = comp(p, self.axes.1);
        let mut inside = T::mask_splat(false);
        for e in &self.edges {
            let av = T::splat(e[1]);
            let straddle = av.gt(pv) ^ T::splat(e[2]).gt(pv);
            let x = T::splat(e[0]) + (pv - av) * T::splat(e[3]);
            inside = inside ^ (straddle & pu.lt(x));
        }
        mask = mask & inside;
        Candidate { mask, t, u: pu, v: pv }
    }

    /// Is edge `e` crossed by the ray from `(pu, pv)` towards +u? (The
    /// half-open test of [`Self::intersect`]'s loop, the same operations.)
    #[inline(always)]
    fn crosses<T: Real>(e: &[f32; 4], pu: T, pv: T) -> T::Mask {
        let av = T::splat(e[1]);
        let straddle = av.gt(pv) ^ T::splat(e[2]).gt(pv);
        let x = T::splat(e[0]) + (pv - av) * T::splat(e[3]);
        straddle & pu.lt(x)
    }

    /// [`Self::intersect`], bit for bit, testing only the edges that can be
    /// crossed: the edges of the bands of [`Bands`] from the least to the
    /// greatest `P_v` of the lanes that may hit, each once (every other edge
    /// has both ends on one side of each such lane's `P_v`, so it is not
    /// crossed; the even–odd count is a XOR, whatever the order). The
    /// wavefront engine's test; the reference keeps the plain loop.
    #[inline(always)]
    pub fn intersect_banded<T: Real>(&self, ray: &Ray<T>, t_max: T) -> Candidate<T> {
        if self.bands.count() == 0 {
            return self.intersect(ray, t_max);
        }
        let (o, d) = (ray.o, ray.d);
        /* plane (as in `intersect`) */
        let n = V3::splat(self.n);
        let t = dot(n, V3::splat(self.vertices[0]) - o) / dot(n, d);
        let b = Corners(V3::splat(self.clip.min), V3::splat(self.clip.max));
        let mut mask = clip(in_range(t, t_max), b, o, ray.inv, t);
        if !T::mask_any(mask) {
            return Candidate { mask, t, u: T::zero(), v: T::zero() };
        }
        let p = super::hit_point(o, d, t);
        let pu = comp(p, self.axes.0);
        let pv = comp(p, self.axes.1);
        // The range of `P_v` over the lanes that may hit (a NaN `P_v`
        // crosses no edge, so it is left out of the range).
        let (lo, hi) = pv.lane_range(mask & pv.eq(pv));
        let mut inside = T::mask_splat(false);
        if lo <= hi {
            // Each edge listed in the bands from `lo`'s to `hi`'s, once:
            // all of the first band's, then those that start in each next.
            let (first, last) = (self.bands.band(lo), self.bands.band(hi));
            for e in self.bands.edges(first) {
                inside = inside ^ Self::crosses(e, pu, pv);
            }
            for band in first + 1..=last {
                for e in self.bands.fresh_edges(band) {
                    inside = inside ^ Self::crosses(e, pu, pv);
                }
            }
        } else {
            for e in &self.edges {
                inside = inside ^ Self::crosses(e, pu, pv);
            }
        }
        mask = mask & inside;
        Candidate { mask, t, u: pu, v: pv }
    }

    /// The vertices' box, grown by each vertex lifted along the dropped axis
    /// onto the plane: the hits lie on the plane, inside the projection, so
    /// within the lifted vertices' hull even when a vertex is off the plane
    /// (a non-planar NFF polygon), where the vertices' own box would miss them.
    pub fn bounds(&self) -> Aabb {
        self.lifted
    }

    /// [`Polygon::bounds`] computed from the vertices.
    fn lifted_bounds(&self) -> Aabb {
        let mut b = Aabb::EMPTY;
        let (u, v) = self.axes;
        let w = 3 - u - v;
        let (nu, nv, nw) = (comp(self.n, u), comp(self.n, v), comp(self.n, w));
        let v0 = self.vertices[0];
        for &p in &self.vertices {
            b.grow(p);
            if nw != 0.0 {
                let lift = comp(v0, w) - (nu * (comp(p, u) - comp(v0, u)) + nv * (comp(p, v) - comp(v0, v))) / nw;
                let mut q = [p.x, p.y, p.z];
                q[w] = lift;
                b.grow(V3::new(q[0], q[1], q[2]));
            }
        }
        b
    }
}
