//! Per ray: the invariants the engines' bit-identity rests on
//! (docs/MODEL.md §3), each tested on its own with targeted rays rather
//! than only through images of random scenes:
//!
//! (a) a bounded primitive accepts a hit only at a `t` inside the ray's
//!     interval through its own padded box (`slab_interval` over `pad(bounds)`);
//! (b) where the f64 solution of the same ray hits at least `m` inside the
//!     primitive (every copy of the ray moved by `m` along an axis still hits,
//!     within `m` of the same point) and meets the surface at `|cos| ≥ 1e-3`,
//!     the f32 test hits, with `|t − t64| ≤ 1e-4·(t + S) + m/|cos|`. `S` is
//!     the primitive's diagonal (the strictest choice of a scene diagonal)
//!     and `m = 1e-4·S + 2⁻²⁰·(t + |O|∞ + |C|∞)` (`C` the primitive's
//!     centre). The second terms are the problem's own conditioning: an f32
//!     test computes `vertex − O`, so it knows the ray only to a few ulps of
//!     those magnitudes whatever its formula, and a surface met at `cos`
//!     turns a sideways error `e` into `e/|cos|` along the ray. Near the
//!     origin, for `t` up to about 100·S and away from grazing, they are the
//!     `1e-4·S` and `1e-4·(t + S)` of issue 10 within a factor of two; far
//!     rays (up to 10⁵·S here) and grazing ones get what their rounding needs;
//! (c) rays through the shared edges and vertices of closed meshes, crossing
//!     the surface there, hit at least one of the triangles around them;
//! (d) brute force, the binary tree, packets and the 8-wide tree return the
//!     same `(primitive, t, u, v)`, bit for bit.
//!
//! Rays are targeted at the degenerate cases: in and near a triangle's or
//! polygon's plane, along edges and through vertices, parallel to cone
//! generators and axes, grazing, from far away. Each check runs at least
//! 10⁶ rays per primitive kind.

mod common;

use wavetrace::accel::bvh::Bvh;
use wavetrace::geometry::slab::{box_planes, pad, slab_interval};
use wavetrace::geometry::{Cone, Polygon, Ray, Shape, Sphere, Triangle};
use wavetrace::geometry::{RayHit1, MISS};
use wavetrace::math::lanes::{mask_first, F8, LANES};
use wavetrace::math::rng::Rng;
use wavetrace::math::vec::{normalize, Vec3, Vec3x8, V3};
use wavetrace::reference::Traverser;
use wavetrace::scene::{Material, Scene, SceneBuilder};
use wavetrace::wavefront::traverse::{TraversalCounters, Traverser8};

const PER_KIND: usize = 1_000_000;

// ------------------------------------------------------------------ f64 math

type D3 = [f64; 3];

fn d3(v: Vec3) -> D3 {
    [v.x as f64, v.y as f64, v.z as f64]
}
fn sub(a: D3, b: D3) -> D3 {
    [a[0] - b[0], a[1] - b[1], a[2] - b[2]]
}
fn add(a: D3, b: D3) -> D3 {
    [a[0] + b[0], a[1] + b[1], a[2] + b[2]]
}
fn mul(a: D3, s: f64) -> D3 {
    [a[0] * s, a[1] * s, a[2] * s]
}
fn dot(a: D3, b: D3) -> f64 {
    a[0] * b[0] + a[1] * b[1] + a[2] * b[2]
}
fn cross(a: D3, b: D3) -> D3 {
    [a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0]]
}
fn len(a: D3) -> f64 {
    dot(a, a).sqrt()
}
/// Distance from `p` to the segment `a b`.
fn seg_dist(p: D3, a: D3, b: D3) -> f64 {
    let ab = sub(b, a);
    let s = (dot(sub(p, a), ab) / dot(ab, ab)).clamp(0.0, 1.0);
    len(sub(p, add(a, mul(ab, s))))
}

/// The f64 answer for one ray: the nearest hit `t` and whether it is robust
/// (at least `m` inside the primitive, `|cos| ≥ 1e-3`, no other root within
/// reach), so that the f32 test must find it.
struct Exact {
    t: f64,
    robust: bool,
    /// `|cos|` at the hit and the margin `m` it was judged with.
    cos: f64,
    m: f64,
}

const COS_MIN: f64 = 1e-3;

fn exact_triangle(tri: &Triangle, o: D3, d: D3, m: f64) -> Option<Exact> {
    let [a, b, c] = tri.v.map(d3);
    let n = cross(sub(b, a), sub(c, a));
    let dn = dot(d, n);
    if dn == 0.0 {
        return None;
    }
    let t = dot(sub(a, o), n) / dn;
    let p = add(o, mul(d, t));
    // Barycentrics from sub-triangle areas (signed along n).
    let w = |x: D3, y: D3| dot(cross(sub(x, p), sub(y, p)), n) / dot(n, n);
    let (ba, bb, bc) = (w(b, c), w(c, a), w(a, b));
    if t <= 0.0 || ba < 0.0 || bb < 0.0 || bc < 0.0 {
        return None;
    }
    let inside = seg_dist(p, a, b).min(seg_dist(p, b, c)).min(seg_dist(p, c, a));
    let cos = dn.abs() / (len(d) * len(n));
    Some(Exact { t, robust: inside >= m && cos >= COS_MIN && t >= m, cos, m })
}

fn exact_sphere(s: &Sphere, o: D3, d: D3, m: f64) -> Option<Exact> {
    let c = d3(s.center);
    let r = s.radius as f64;
    let f = sub(o, c);
    let (a, b) = (dot(d, d), dot(f, d));
    let p = sub(f, mul(d, b / a));
    let disc = a * (r * r - dot(p, p));
    if disc < 0.0 {
        return None;
    }
    let q = if b < 0.0 { disc.sqrt() - b } else { -(b + disc.sqrt()) };
    let (t0, t1) = ((dot(f, f) - r * r) / q, q / a);
    let (lo, hi) = (t0.min(t1), t0.max(t1));
    let t = if lo > 0.0 {
        lo
    } else if hi > 0.0 {
        hi
    } else {
        return None;
    };
    let n = sub(add(o, mul(d, t)), c);
    let cos = dot(n, d).abs() / (len(n) * len(d));
    let clear = lo.abs() >= m && hi.abs() >= m;
    Some(Exact { t, robust: clear && cos >= COS_MIN, cos, m })
}

fn exact_cone(cn: &Cone, o: D3, d: D3, m: f64) -> Option<Exact> {
    let base = d3(cn.base);
    let ax = sub(d3(cn.apex), base);
    let h = len(ax);
    let a = mul(ax, 1.0 / h);
    let (r0, r1) = (cn.r0 as f64, cn.r1 as f64);
    let k = (r1 - r0) / h;
    let w = sub(o, base);
    let (da, wa) = (dot(d, a), dot(w, a));
    let (dr, wr) = (sub(d, mul(a, da)), sub(w, mul(a, wa)));
    let rho = r0 + k * wa;
    let qa = dot(dr, dr) - k * k * da * da;
    let qb = dot(dr, wr) - k * da * rho;
    let qc = dot(wr, wr) - rho * rho;
    let disc = qb * qb - qa * qc;
    if disc < 0.0 {
        return None;
    }
    let q = if qb < 0.0 { disc.sqrt() - qb } else { -(qb + disc.sqrt()) };
    let mut roots: Vec<f64> = [q / qa, qc / q].into_iter().filter(|t| t.is_finite()).collect();
    roots.sort_by(f64::total_cmp);
    let s_of = |t: f64| wa + t * da;
    let valid = |t: f64| t > 0.0 && (0.0..=h).contains(&s_of(t));
    let t = roots.iter().copied().find(|&t| valid(t))?;
    let s = s_of(t);
    let p = add(o, mul(d, t));
    let pr = sub(sub(p, base), mul(a, s));
    let nrm = sub(pr, mul(a, k * (r0 + k * s)));
    let cos = dot(nrm, d).abs() / (len(nrm) * len(d));
    // Every other root that comes first, or close, is clearly not a hit.
    let clear = roots.iter().all(|&u| u == t || u < -m || u > t + m || s_of(u) < -m || s_of(u) > h + m)
        && roots.iter().all(|&u| u.abs() >= m);
    Some(Exact { t, robust: clear && s >= m && s <= h - m && cos >= COS_MIN && t >= m, cos, m })
}

fn exact_polygon(pg: &Polygon, o: D3, d: D3, m: f64) -> Option<Exact> {
    let v: Vec<D3> = pg.vertices.iter().map(|&p| d3(p)).collect();
    let n = cross(sub(v[1], v[0]), sub(v[2], v[0]));
    let dn = dot(d, n);
    if dn == 0.0 {
        return None;
    }
    let t = dot(sub(v[0], o), n) / dn;
    if t <= 0.0 {
        return None;
    }
    let p = add(o, mul(d, t));
    let (u, w) = (pg.axes.0, pg.axes.1);
    let mut inside = false;
    for i in 0..v.len() {
        let (a, b) = (v[i], v[(i + 1) % v.len()]);
        if (a[w] > p[w]) != (b[w] > p[w]) {
            let x = a[u] + (p[w] - a[w]) * (b[u] - a[u]) / (b[w] - a[w]);
            if p[u] < x {
                inside = !inside;
            }
        }
    }
    if !inside {
        return None;
    }
    let edge = (0..v.len()).map(|i| seg_dist(p, v[i], v[(i + 1) % v.len()])).fold(f64::INFINITY, f64::min);
    let cos = dn.abs() / (len(d) * len(n));
    Some(Exact { t, robust: edge >= m && cos >= COS_MIN && t >= m, cos, m })
}

fn exact_at(shape: &Shape, o: D3, d: D3, m: f64) -> Option<Exact> {
    match shape {
        Shape::Triangle(t) => exact_triangle(t, o, d, m),
        Shape::Sphere(s) => exact_sphere(s, o, d, m),
        Shape::Cone(c) => exact_cone(c, o, d, m),
        Shape::Polygon(p) => exact_polygon(p, o, d, m),
        Shape::Plane(_) => None,
    }
}

/// The f64 hit of the ray, robust when it is robust by its own measure and
/// every copy of the ray moved by `m = 1e-4·S + 2⁻²⁰·(t + |O|∞ + |C|∞)`
/// along an axis hits within `m` of the same point.
fn exact(shape: &Shape, o: Vec3, d: Vec3, s: f32) -> Option<Exact> {
    let b = shape.bounds().unwrap();
    let c = d3(b.center());
    let (o, d) = (d3(o), d3(d));
    let inf = |v: D3| v.iter().fold(0.0f64, |a, x| a.max(x.abs()));
    let first = exact_at(shape, o, d, 1e-4 * s as f64)?;
    let m = 1e-4 * s as f64 + (first.t + inf(o) + inf(c)) / (1u64 << 20) as f64;
    let mut e = exact_at(shape, o, d, m)?;
    let p = add(o, mul(d, e.t));
    for k in 0..6 {
        if !e.robust {
            break;
        }
        let mut shift = [0.0; 3];
        shift[k / 2] = if k % 2 == 0 { m } else { -m };
        let o2 = add(o, shift);
        e.robust = exact_at(shape, o2, d, m).is_some_and(|h| len(sub(add(o2, mul(d, h.t)), p)) <= 4.0 * m / COS_MIN);
    }
    Some(e)
}

// ---------------------------------------------------------- targeted rays

/// `10^U(a, b)`.
fn log_uniform(r: &mut Rng, a: f32, b: f32) -> f32 {
    10f32.powf(r.range(a, b))
}

fn sign(r: &mut Rng) -> f32 {
    if r.below(2) == 0 {
        -1.0
    } else {
        1.0
    }
}

/// Where a primitive sits: near the origin, or far from it (large coordinates).
fn place(r: &mut Rng) -> (Vec3, f32) {
    let centre = match r.below(4) {
        0 => Vec3::ZERO,
        1 => r.v3(-10.0, 10.0),
        2 => r.v3(-1e3, 1e3),
        _ => r.v3(-3e4, 3e4),
    };
    (centre, log_uniform(r, -2.0, 2.0))
}

fn random_triangle(r: &mut Rng) -> Triangle {
    let (c, s) = place(r);
    let mut v = [c + r.v3(-s, s), c + r.v3(-s, s), c + r.v3(-s, s)];
    match r.below(4) {
        // Axis-aligned: all three vertices share one coordinate exactly.
        0 => {
            let a = r.below(3) as usize;
            let k = [v[0].x, v[0].y, v[0].z][a];
            for p in &mut v {
                match a {
                    0 => p.x = k,
                    1 => p.y = k,
                    _ => p.z = k,
                }
            }
        }
        // Skinny: the third vertex almost on the first edge.
        1 => v[2] = v[0] + (v[1] - v[0]).scale(r.f()) + r.v3(-s, s).scale(1e-3),
        _ => {}
    }
    Triangle::new(v[0], v[1], v[2], None)
}

fn random_polygon(r: &mut Rng) -> Polygon {
    let (c, s) = place(r);
    let n = if r.below(3) == 0 {
        [V3::new(0.0, 0.0, 1.0), V3::new(0.0, 1.0, 0.0), V3::new(1.0, 0.0, 0.0)][r.below(3) as usize]
    } else {
        r.unit()
    };
    let t = normalize(wavetrace::math::vec::cross(n, r.unit()));
    let b = wavetrace::math::vec::cross(n, t);
    let k = 4 + r.below(8) as usize;
    let star = r.below(2) == 0;
    let verts = (0..k)
        .map(|i| {
            let a = std::f32::consts::TAU * i as f32 / k as f32;
            let rad = if star && i % 2 == 1 { 0.4 * s } else { s };
            c + t.scale(rad * a.cos()) + b.scale(rad * a.sin())
        })
        .collect();
    Polygon::new(verts)
}

fn random_cone(r: &mut Rng) -> Cone {
    let (c, s) = place(r);
    let axis = if r.below(3) == 0 {
        [V3::new(0.0, 1.0, 0.0), V3::new(1.0, 0.0, 0.0), V3::new(0.0, 0.0, 1.0)][r.below(3) as usize]
    } else {
        r.unit()
    };
    let h = s * r.range(0.5, 3.0);
    let (r0, r1) = match r.below(3) {
        0 => (0.0, s * r.range(0.2, 1.0)),
        1 => (s * r.range(0.2, 1.0), s * r.range(0.2, 1.0)),
        _ => {
            let x = s * r.range(0.2, 1.0);
            (x, x)
        }
    };
    Cone::new(c, r0, c + axis.scale(h), r1)
}

fn random_sphere(r: &mut Rng) -> Sphere {
    let (c, s) = place(r);
    Sphere::new(c, s)
}

/// A ray from `o` towards `target`.
fn towards(o: Vec3, target: Vec3) -> (Vec3, Vec3) {
    (o, normalize(target - o))
}

/// A point of the primitive's surface (or of its plane) and a tangent there.
fn surface_sample(shape: &Shape, r: &mut Rng) -> (Vec3, Vec3, Vec3) {
    match shape {
        Shape::Triangle(t) => {
            let [a, b, c] = t.v;
            let (u, v) = (r.range(-0.2, 1.2), r.range(-0.2, 1.2));
            let p = a + (b - a).scale(u) + (c - a).scale(v);
            let tan = normalize((b - a).scale(r.range(-1.0, 1.0)) + (c - a).scale(r.range(-1.0, 1.0)));
            (p, tan, t.ng)
        }
        Shape::Polygon(pg) => {
            let i = r.below(pg.vertices.len() as u32) as usize;
            let c = pg.vertices.iter().fold(Vec3::ZERO, |s, &p| s + p).scale(1.0 / pg.vertices.len() as f32);
            let p = c + (pg.vertices[i] - c).scale(r.range(0.0, 1.2));
            let tan = normalize(wavetrace::math::vec::cross(pg.ng, r.unit()));
            (p, tan, pg.ng)
        }
        Shape::Sphere(s) => {
            let n = r.unit();
            let p = s.center + n.scale(s.radius);
            (p, normalize(wavetrace::math::vec::cross(n, r.unit())), n)
        }
        Shape::Cone(c) => {
            let (g0, g1) = generator(c, r);
            let p = g0 + (g1 - g0).scale(r.range(0.0, 1.0));
            let n = c.normal(p);
            (p, normalize(g1 - g0), n)
        }
        Shape::Plane(_) => unreachable!(),
    }
}

/// A generator line of the cone: its points on the base and apex rims.
fn generator(c: &Cone, r: &mut Rng) -> (Vec3, Vec3) {
    let u = normalize(wavetrace::math::vec::cross(c.axis, r.unit()));
    let v = wavetrace::math::vec::cross(c.axis, u);
    let a = r.range(0.0, std::f32::consts::TAU);
    let radial = u.scale(a.cos()) + v.scale(a.sin());
    (c.base + radial.scale(c.r0), c.apex + radial.scale(c.r1))
}

/// One targeted ray for `shape` (of size `s`), by category.
fn targeted_ray(shape: &Shape, s: f32, r: &mut Rng) -> (Vec3, Vec3) {
    let (p, tan, n) = surface_sample(shape, r);
    let far = |r: &mut Rng| log_uniform(r, -1.0, 4.0) * s;
    match r.below(8) {
        // In the surface's tangent plane (for flat primitives, in their plane).
        0 => (p - tan.scale(far(r)), tan),
        // Near it: origin and direction tilted off the plane by tiny amounts.
        1 => {
            let h = sign(r) * log_uniform(r, -7.0, -2.0) * s;
            let tilt = sign(r) * log_uniform(r, -7.0, -1.0);
            let o = p + n.scale(h) - tan.scale(far(r));
            (o, normalize(tan + n.scale(tilt)))
        }
        // Grazing: towards a surface point at |cos| from 1e-4 to 1e-1.
        2 => {
            let c = sign(r) * log_uniform(r, -4.0, -1.0);
            let d = normalize(tan + n.scale(c));
            (p - d.scale(far(r)), d)
        }
        // Along an edge or a generator line, through a vertex.
        3 => match shape {
            Shape::Triangle(t) => {
                let i = r.below(3) as usize;
                let (a, b) = (t.v[i], t.v[(i + 1) % 3]);
                let d = normalize(b - a);
                (a - d.scale(far(r)) + r.unit().scale(s * log_uniform(r, -8.0, -3.0)), d)
            }
            Shape::Polygon(pg) => {
                let i = r.below(pg.vertices.len() as u32) as usize;
                towards(pg.vertices[i] + r.unit().scale(far(r)), pg.vertices[i])
            }
            Shape::Cone(c) => {
                // Parallel to a generator, exactly (as f32 allows) or nearly,
                // crossing the cone head on from the other side.
                let (g0, g1) = generator(c, r);
                let mut d = normalize(g1 - g0);
                if r.below(2) == 0 {
                    d = normalize(d + r.unit().scale(log_uniform(r, -7.0, -2.0)));
                }
                let across = c.mid + (c.mid - (g0 + g1).scale(0.5)).scale(r.range(0.0, 1.5));
                (across - d.scale(far(r)), d)
            }
            Shape::Sphere(sp) => towards(sp.center + r.unit().scale(far(r) + sp.radius), p),
            Shape::Plane(_) => unreachable!(),
        },
        // Parallel to a cone's axis; for others, along an axis direction.
        4 => {
            let d = match shape {
                Shape::Cone(c) => c.axis.scale(sign(r)),
                _ => [V3::new(1.0, 0.0, 0.0), V3::new(0.0, 1.0, 0.0), V3::new(0.0, 0.0, 1.0)][r.below(3) as usize]
                    .scale(sign(r)),
            };
            (p - d.scale(far(r)) + r.unit().scale(s * r.range(0.0, 0.3)), d)
        }
        // From far away.
        5 => towards(p + r.unit().scale(s * log_uniform(r, 3.0, 5.0)), p + r.unit().scale(s * 0.1 * r.f())),
        // From the surface itself (secondary rays start near it).
        6 => (p + n.scale(sign(r) * s * log_uniform(r, -6.0, -3.0)), r.unit()),
        _ => towards(p + r.unit().scale(s * r.range(0.5, 5.0)), p + r.unit().scale(s * 0.3 * r.f())),
    }
}

fn kind_shape(kind: usize, r: &mut Rng) -> Shape {
    match kind {
        0 => Shape::Triangle(random_triangle(r)),
        1 => Shape::Sphere(random_sphere(r)),
        2 => Shape::Cone(random_cone(r)),
        _ => Shape::Polygon(random_polygon(r)),
    }
}

const KINDS: [&str; 4] = ["triangle", "sphere", "cone", "polygon"];

/// Runs (a) and (b) over `PER_KIND` targeted rays of one kind; returns
/// (hits, robust f64 hits checked).
fn check_primitive_kind(kind: usize, seed: u64) -> (usize, usize) {
    let mut r = Rng::new(seed);
    let (mut hits, mut robust) = (0, 0);
    let mut done = 0;
    while done < PER_KIND {
        let shape = kind_shape(kind, &mut r);
        let b = shape.bounds().expect("bounded");
        let s = b.diagonal();
        let clip = pad(b);
        for _ in 0..250 {
            done += 1;
            let (o, d) = targeted_ray(&shape, s, &mut r);
            let ray = Ray::new(o, d);
            let h = shape.intersect(&ray, f32::INFINITY);
            let what = || format!("{} {shape:?}: o={o:?} d={d:?}", KINDS[kind]);
            if h.mask {
                hits += 1;
                // (a) the hit lies in the ray's interval through the padded box.
                let (near, far) = box_planes(V3::splat(clip.min), V3::splat(clip.max), ray.inv);
                let (enter, exit) = slab_interval(near, far, o, ray.inv);
                assert!(enter <= h.t && h.t <= exit, "(a) {}: t = {} outside [{enter}, {exit}]", what(), h.t);
            }
            // (b) robust f64 hits are found, accurately.
            if let Some(e) = exact(&shape, o, d, s) {
                if e.robust {
                    robust += 1;
                    assert!(h.mask, "(b) {}: f64 hits at t = {} (robust), f32 misses", what(), e.t);
                    let err = (h.t as f64 - e.t).abs();
                    assert!(
                        err <= 1e-4 * (e.t + s as f64) + e.m / e.cos,
                        "(b) {}: f32 t = {} vs f64 t = {} (error {err:e})",
                        what(),
                        h.t,
                        e.t
                    );
                }
            }
        }
    }
    (hits, robust)
}

#[test]
fn triangle_hits_lie_in_their_box_and_match_f64() {
    let (hits, robust) = check_primitive_kind(0, 1);
    eprintln!("triangle: {hits} hits, {robust} robust f64 hits checked");
    assert!(hits > PER_KIND / 20 && robust > PER_KIND / 50, "coverage: {hits} hits, {robust} robust");
}

#[test]
fn sphere_hits_lie_in_their_box_and_match_f64() {
    let (hits, robust) = check_primitive_kind(1, 2);
    eprintln!("sphere: {hits} hits, {robust} robust f64 hits checked");
    assert!(hits > PER_KIND / 20 && robust > PER_KIND / 50, "coverage: {hits} hits, {robust} robust");
}

#[test]
fn cone_hits_lie_in_their_box_and_match_f64() {
    let (hits, robust) = check_primitive_kind(2, 3);
    eprintln!("cone: {hits} hits, {robust} robust f64 hits checked");
    assert!(hits > PER_KIND / 20 && robust > PER_KIND / 50, "coverage: {hits} hits, {robust} robust");
}

#[test]
fn polygon_hits_lie_in_their_box_and_match_f64() {
    let (hits, robust) = check_primitive_kind(3, 4);
    eprintln!("polygon: {hits} hits, {robust} robust f64 hits checked");
    assert!(hits > PER_KIND / 20 && robust > PER_KIND / 50, "coverage: {hits} hits, {robust} robust");
}

// ------------------------------------------------------------ closed meshes

/// A closed triangle mesh: shared vertices, consistent winding.
struct Mesh {
    verts: Vec<Vec3>,
    tris: Vec<[usize; 3]>,
}

/// An icosahedron subdivided `level` times onto a sphere, its vertices
/// jittered (it stays closed), scaled by `s` and moved to `c`.
fn icosphere(level: u32, c: Vec3, s: f32, jitter: f32, r: &mut Rng) -> Mesh {
    let t = (1.0 + 5f32.sqrt()) / 2.0;
    let mut verts: Vec<Vec3> = [
        (-1.0, t, 0.0),
        (1.0, t, 0.0),
        (-1.0, -t, 0.0),
        (1.0, -t, 0.0),
        (0.0, -1.0, t),
        (0.0, 1.0, t),
        (0.0, -1.0, -t),
        (0.0, 1.0, -t),
        (t, 0.0, -1.0),
        (t, 0.0, 1.0),
        (-t, 0.0, -1.0),
        (-t, 0.0, 1.0),
    ]
    .iter()
    .map(|&(x, y, z)| normalize(V3::new(x, y, z)))
    .collect();
    let mut tris: Vec<[usize; 3]> = vec![
        [0, 11, 5],
        [0, 5, 1],
        [0, 1, 7],
        [0, 7, 10],
        [0, 10, 11],
        [1, 5, 9],
        [5, 11, 4],
        [11, 10, 2],
        [10, 7, 6],
        [7, 1, 8],
        [3, 9, 4],
        [3, 4, 2],
        [3, 2, 6],
        [3, 6, 8],
        [3, 8, 9],
        [4, 9, 5],
        [2, 4, 11],
        [6, 2, 10],
        [8, 6, 7],
        [9, 8, 1],
    ];
    for _ in 0..level {
        let mut mid = std::collections::HashMap::new();
        let mut next = Vec::new();
        for [a, b, cc] in tris {
            let mut m = |i: usize, j: usize| {
                *mid.entry((i.min(j), i.max(j))).or_insert_with(|| {
                    verts.push(normalize(verts[i] + verts[j]));
                    verts.len() - 1
                })
            };
            let (ab, bc, ca) = (m(a, b), m(b, cc), m(cc, a));
            next.extend([[a, ab, ca], [b, bc, ab], [cc, ca, bc], [ab, bc, ca]]);
        }
        tris = next;
    }
    for v in &mut verts {
        *v = c + (*v + r.v3(-jitter, jitter)).scale(s);
    }
    Mesh { verts, tris }
}

/// (c): rays from outside through vertices and through points of edges
/// (interpolated in f32, so within rounding of the edge), entering the
/// surface there: every triangle around the point, and every triangle
/// touching those, faces the ray with `cos ≤ −0.05` (nearer grazing, the f32 ray's own rounding, about 2⁻²⁴ of
/// its length, may carry it off the silhouette, and a miss is then right).
/// The first hit of a ray entering a closed surface is an entry: it must
/// exist and face the ray. A crack at the point would let the ray in unseen,
/// and its first hit would be the exit on the far side. Where the origin is
/// within 100 mesh sizes, one of the triangles around the point itself must
/// report the hit.
#[test]
fn closed_meshes_have_no_holes_at_shared_edges_and_vertices() {
    let mut r = Rng::new(7);
    let (mut checked, mut by_vertex, mut local) = (0, 0, 0);
    let mut mesh_no = 0;
    while checked < PER_KIND {
        mesh_no += 1;
        let (c, s) = place(&mut r);
        // Triangles far larger than the ulps of their coordinates, so that a
        // point interpolated on an edge lies, within rounding, on that edge.
        let s = if s > 1e-2 * c.max_abs() { s } else { 1e-2 * c.max_abs() };
        let mesh = icosphere(2 + (mesh_no % 2), c, s, [0.0, 0.005, 0.02][mesh_no as usize % 3], &mut r);
        let tris: Vec<Triangle> = mesh
            .tris
            .iter()
            .map(|t| Triangle::new(mesh.verts[t[0]], mesh.verts[t[1]], mesh.verts[t[2]], None))
            .collect();
        let scene = scene_of(tris.iter().cloned().map(Shape::Triangle).collect());
        let tr = Traverser::new(&scene);
        let mut around_vertex = vec![Vec::new(); mesh.verts.len()];
        let mut around_edge = std::collections::HashMap::new();
        for (k, t) in mesh.tris.iter().enumerate() {
            for i in 0..3 {
                around_vertex[t[i]].push(k);
                let (a, b) = (t[i], t[(i + 1) % 3]);
                around_edge.entry((a.min(b), a.max(b))).or_insert_with(Vec::new).push(k);
            }
        }
        let mut edges: Vec<_> = around_edge.into_iter().collect();
        edges.sort();
        assert!(edges.iter().all(|(_, ts)| ts.len() == 2), "mesh is not closed");
        // The winding's normals point outwards everywhere: the jitter folds no triangle over.
        let outward: Vec<Vec3> = tris.iter().map(|t| t.ng).collect();
        for t in &tris {
            let centre = (t.v[0] + t.v[1] + t.v[2]).scale(1.0 / 3.0);
            assert!(wavetrace::math::vec::dot(t.ng, centre - c) > 0.0, "mesh {mesh_no} folds");
        }
        for _ in 0..20_000 {
            let (target, around): (Vec3, &[usize]) = if r.below(2) == 0 {
                let v = r.below(mesh.verts.len() as u32) as usize;
                (mesh.verts[v], &around_vertex[v])
            } else {
                let ((a, b), ts) = &edges[r.below(edges.len() as u32) as usize];
                let (pa, pb) = (mesh.verts[*a], mesh.verts[*b]);
                (pa + (pb - pa).scale(r.range(0.01, 0.99)), ts)
            };
            let dist = s * log_uniform(&mut r, 0.3, 4.0);
            let (o, d) = towards(target + r.unit().scale(dist), target);
            if wavetrace::math::vec::length(o - c) < 1.5 * s {
                continue;
            }
            // Every triangle touching those around the point faces the ray:
            // no silhouette (not even of a bump of the jitter) is near.
            let near: Vec<usize> =
                around.iter().flat_map(|&k| mesh.tris[k]).flat_map(|v| around_vertex[v].iter().copied()).collect();
            if !near.iter().all(|&k| wavetrace::math::vec::dot(outward[k], d) <= -0.05) {
                continue;
            }
            checked += 1;
            by_vertex += (around.len() > 2) as usize;
            let what = || format!("(c) mesh {mesh_no}: ray o={o:?} d={d:?} through {target:?}");
            let h = tr.intersect1(o, d, f32::INFINITY);
            assert!(h.hit().is_some(), "{}: misses the closed mesh", what());
            assert!(
                wavetrace::math::vec::dot(outward[h.prim as usize], d) < 0.0,
                "{}: the first hit (triangle {}, t = {}) is an exit: the ray got in through a crack",
                what(),
                h.prim,
                h.t
            );
            if dist <= 100.0 * s {
                local += 1;
                let ray = Ray::new(o, d);
                let hit = around.iter().any(|&k| tris[k].intersect(&ray, f32::INFINITY).mask);
                assert!(
                    hit,
                    "{}: misses all {} triangles around the point: {:?}",
                    what(),
                    around.len(),
                    around.iter().map(|&k| (tris[k].v, tris[k].intersect(&ray, f32::INFINITY))).collect::<Vec<_>>()
                );
            }
        }
    }
    eprintln!("(c): {checked} rays through edges and vertices, {by_vertex} through vertices, {local} checked locally, {mesh_no} meshes");
    assert!(
        by_vertex > PER_KIND / 4 && local > PER_KIND / 4,
        "coverage: {by_vertex} vertex rays, {local} local checks"
    );
}

// -------------------------------------------------------------- traversals

fn scene_of(shapes: Vec<Shape>) -> Scene {
    let mut b = SceneBuilder::new("targeted");
    let m = b.material(Material::default());
    for s in shapes {
        b.push(s, m);
    }
    b.build()
}

/// A grid of `n × n` quads (two triangles each, or one polygon) in the plane
/// through `c` spanned by `t` and `b`, cell size `s`.
fn grid(c: Vec3, t: Vec3, b: Vec3, n: usize, s: f32, polygons: bool) -> Vec<Shape> {
    let at =
        |i: usize, j: usize| c + t.scale((i as f32 - n as f32 / 2.0) * s) + b.scale((j as f32 - n as f32 / 2.0) * s);
    let mut out = Vec::new();
    for i in 0..n {
        for j in 0..n {
            let (p00, p10, p01, p11) = (at(i, j), at(i + 1, j), at(i, j + 1), at(i + 1, j + 1));
            if polygons {
                out.push(Shape::Polygon(Polygon::new(vec![p00, p10, p11, p01])));
            } else {
                out.push(Shape::Triangle(Triangle::new(p00, p10, p11, None)));
                out.push(Shape::Triangle(Triangle::new(p00, p11, p01, None)));
            }
        }
    }
    out
}

/// A targeted scene of one kind and rays for it: cameras in and near the
/// planes of triangle and polygon grids, rays along cone generators and
/// tangent to spheres, among a few other primitives.
fn targeted_scene(kind: usize, r: &mut Rng) -> (Scene, Vec<(Vec3, Vec3)>) {
    let axis_aligned = r.below(2) == 0;
    let (n, t, b) = if axis_aligned {
        (V3::new(0.0, 0.0, 1.0), V3::new(1.0, 0.0, 0.0), V3::new(0.0, 1.0, 0.0))
    } else {
        let n = r.unit();
        let t = normalize(wavetrace::math::vec::cross(n, r.unit()));
        (n, t, wavetrace::math::vec::cross(n, t))
    };
    let c = r.v3(-5.0, 5.0);
    let mut shapes = match kind {
        0 | 3 => grid(c, t, b, 4 + r.below(4) as usize, r.range(0.3, 2.0), kind == 3),
        1 => (0..24).map(|_| Shape::Sphere(Sphere::new(c + r.v3(-6.0, 6.0), r.range(0.1, 2.0)))).collect(),
        _ => (0..16).map(|_| Shape::Cone(random_cone_near(c, r))).collect(),
    };
    for _ in 0..4 {
        shapes.push(Shape::Sphere(Sphere::new(c + r.v3(-20.0, 20.0), r.range(0.05, 2.0))));
    }
    let scene = scene_of(shapes);
    let sdiag = scene.scene_scale;
    let mut rays = Vec::new();
    for _ in 0..256 {
        let i = r.below(scene.prims.len() as u32) as usize;
        let shape = &scene.prims[i];
        let s = shape.bounds().unwrap().diagonal();
        let (o, d) = match (kind, r.below(3)) {
            // The camera exactly in (as f32 gives) or within 1e-5·S of the grid's plane.
            (0 | 3, 0) => {
                let off = if r.below(2) == 0 { 0.0 } else { sign(r) * 1e-5 * sdiag * r.f() };
                let o = c + t.scale(r.range(-30.0, 30.0)) + b.scale(r.range(-30.0, 30.0)) + n.scale(off);
                let target = c
                    + t.scale(r.range(-4.0, 4.0))
                    + b.scale(r.range(-4.0, 4.0))
                    + n.scale(sign(r) * log_uniform(r, -7.0, 0.0));
                towards(o, target)
            }
            _ => targeted_ray(shape, s, r),
        };
        rays.push((o, d));
    }
    (scene, rays)
}

fn random_cone_near(c: Vec3, r: &mut Rng) -> Cone {
    let base = c + r.v3(-4.0, 4.0);
    let axis = if r.below(2) == 0 { V3::new(0.0, 1.0, 0.0) } else { r.unit() };
    Cone::new(
        base,
        [0.0, r.range(0.2, 1.0)][r.below(2) as usize],
        base + axis.scale(r.range(0.5, 3.0)),
        r.range(0.2, 1.0),
    )
}

fn bits(h: RayHit1) -> (i32, u32, u32, u32) {
    h.to_bits()
}

fn pack(v: &[Vec3]) -> Vec3x8 {
    let f = |k: fn(&Vec3) -> f32| F8::from(<[f32; LANES]>::try_from(v.iter().map(k).collect::<Vec<_>>()).unwrap());
    V3::new(f(|p| p.x), f(|p| p.y), f(|p| p.z))
}

/// (d) for one kind over `PER_KIND` rays; returns the hits.
fn check_traversals_kind(kind: usize, seed: u64) -> usize {
    let mut r = Rng::new(seed);
    let mut done = 0;
    let mut hits = 0;
    let mut ctr = TraversalCounters::default();
    while done < PER_KIND {
        let (scene, rays) = targeted_scene(kind, &mut r);
        let tr = Traverser::new(&scene);
        let t8 = Traverser8::new(&scene);
        let bvh: &Bvh = scene.bvh();
        let mut stack = t8.wide_stack();
        for block in rays.chunks(LANES) {
            let t_max = if r.below(4) == 0 { r.range(1.0, 50.0) } else { f32::INFINITY };
            let mut want = Vec::new();
            for &(o, d) in block {
                done += 1;
                let what = || format!("{} o={o:?} d={d:?} t_max={t_max}", KINDS[kind]);
                let brute = bits(tr.intersect1_brute(o, d, t_max));
                let blocked_brute = brute.0 != MISS;
                hits += blocked_brute as usize;
                assert_eq!(
                    bits(tr.intersect1(o, d, t_max)),
                    brute,
                    "(d) reference wide tree vs brute force: {}",
                    what()
                );
                let binary = wavetrace::tools::aov::intersect1_counted(&scene, bvh, o, d, t_max).hit;
                assert_eq!(bits(binary), brute, "(d) binary tree vs brute force: {}", what());
                let wide = bits(t8.intersect1(o, d, t_max, &mut stack, &mut ctr));
                assert_eq!(wide, brute, "(d) wavefront wide tree vs brute force: {}", what());
                assert_eq!(
                    tr.occluded1(o, d, t_max),
                    blocked_brute,
                    "(d) reference occluded1 vs brute force: {}",
                    what()
                );
                let blocked = t8.occluded1(o, d, t_max, &mut stack, &mut ctr);
                assert_eq!(blocked, blocked_brute, "(d) wavefront occluded1 vs brute force: {}", what());
                want.push(brute);
            }
            let os: Vec<Vec3> = block.iter().map(|p| p.0).collect();
            let ds: Vec<Vec3> = block.iter().map(|p| p.1).collect();
            let h8 = t8.intersect8(pack(&os), pack(&ds), F8::splat(t_max), mask_first(LANES), &mut ctr);
            let occ = t8.occluded8(pack(&os), pack(&ds), F8::splat(t_max), mask_first(LANES), &mut ctr);
            for i in 0..LANES {
                let got = bits(h8.lane(i));
                assert_eq!(got, want[i], "(d) packets vs brute force: {} o={:?} d={:?}", KINDS[kind], os[i], ds[i]);
                assert_eq!(
                    wavetrace::math::lanes::mask_lane(occ, i),
                    want[i].0 != MISS,
                    "(d) occluded8 vs brute force"
                );
            }
        }
    }
    hits
}

#[test]
fn triangle_grids_every_traversal_equals_brute_force() {
    let hits = check_traversals_kind(0, 11);
    assert!(hits > PER_KIND / 10, "only {hits} hits");
}

#[test]
fn sphere_fields_every_traversal_equals_brute_force() {
    let hits = check_traversals_kind(1, 12);
    assert!(hits > PER_KIND / 10, "only {hits} hits");
}

#[test]
fn cone_fields_every_traversal_equals_brute_force() {
    let hits = check_traversals_kind(2, 13);
    assert!(hits > PER_KIND / 10, "only {hits} hits");
}

#[test]
fn polygon_grids_every_traversal_equals_brute_force() {
    let hits = check_traversals_kind(3, 14);
    assert!(hits > PER_KIND / 10, "only {hits} hits");
}

// ------------------------------------------------- issue 10's minimal cases

fn load(name: &str) -> Scene {
    common::load_scene(format!("tests/regressions/{name}"))
}

fn primary(scene: &Scene) -> (Vec3, Vec3) {
    let cam = wavetrace::transport::camera::PrimaryRays::new(scene.camera.frame(), 1, 1, 1, 0);
    cam.ray(0, 0, 0)
}

/// A ray exactly parallel to a generator line crosses the cone head on: the
/// quadratic is linear there, and its root is the hit (t ≈ 6.7175).
#[test]
fn cone_hole_ray_parallel_to_a_generator_hits() {
    let scene = load("cone_hole.toml");
    let (o, d) = primary(&scene);
    let h = scene.prims[0].intersect(&Ray::new(o, d), f32::INFINITY);
    assert!(h.mask, "the ray along a generator misses the cone");
    assert!((h.t - 6.7175).abs() <= 1e-3, "t = {}", h.t);
}

/// The cone test's answer for a ray nearly along a generator is the true hit
/// (t ≈ 7.935), not a root outside the cone's box (t = 7.592, x = −1.13).
#[test]
fn cone_near_generator_reports_the_true_hit() {
    let scene = load("cone_near_generator.toml");
    let (o, d) = primary(&scene);
    let h = scene.prims[0].intersect(&Ray::new(o, d), f32::INFINITY);
    assert!(h.mask && (h.t - 7.935).abs() <= 2e-3, "cone: hit {} at t = {}", h.mask, h.t);
}

/// Both minimal cases: every traversal mode and brute force agree, in both engines.
#[test]
fn issue_10_minimal_cases_compare_identical_in_every_mode() {
    use wavetrace::render::{Accel, Traversal};
    use wavetrace::{render, Engine, RenderOptions};
    for name in ["in_plane_triangle.toml", "cone_near_generator.toml", "cone_hole.toml"] {
        let scene = load(name);
        let mut opts = RenderOptions::for_scene(&scene);
        opts.threads = 1;
        let reference = render(&scene, &opts, Engine::Recursive);
        for (accel, traversal) in [
            (Accel::Bvh, Traversal::Auto),
            (Accel::Bvh, Traversal::Packet),
            (Accel::Bvh, Traversal::Ray),
            (Accel::Bvh, Traversal::Packet64),
            (Accel::None, Traversal::Auto),
        ] {
            opts.accel = accel;
            opts.traversal = traversal;
            for engine in [Engine::Wavefront, Engine::Recursive] {
                let got = render(&scene, &opts, engine);
                assert!(
                    got.image.diff_pixels(&reference.image).is_empty(),
                    "{name} {accel:?} {traversal:?} {engine:?}"
                );
                assert_eq!(got.counts, reference.counts, "{name} {accel:?} {traversal:?} {engine:?}");
            }
        }
    }
    // The in-plane case: the camera ray's hit is sphere 1 at t = 50.47.
    let scene = load("in_plane_triangle.toml");
    let (o, d) = primary(&scene);
    let h = Traverser::new(&scene).intersect1(o, d, f32::INFINITY);
    assert_eq!(h.prim, 1);
    assert!((h.t - 50.47).abs() < 0.01, "t = {}", h.t);
}

/// A ray lying exactly in a triangle's (or polygon's) plane is a miss, even
/// where it passes through the primitive's interior, its edges or vertices.
#[test]
fn rays_exactly_in_the_plane_miss() {
    let mut r = Rng::new(21);
    let mut tested = 0;
    for _ in 0..2000 {
        // An axis-aligned plane z = k, where "exactly in the plane" is representable.
        let k = [0.0, 1.0, -3.5, 1e3][r.below(4) as usize];
        let p = |r: &mut Rng| V3::new(r.range(-2.0, 2.0), r.range(-2.0, 2.0), k);
        let (a, b, c) = (p(&mut r), p(&mut r), p(&mut r));
        let shapes =
            [Shape::Triangle(Triangle::new(a, b, c, None)), Shape::Polygon(Polygon::new(vec![a, b, c, p(&mut r)]))];
        for shape in &shapes {
            for _ in 0..50 {
                let o = V3::new(r.range(-5.0, 5.0), r.range(-5.0, 5.0), k);
                let target = match r.below(3) {
                    0 => a,
                    1 => a + (b - a).scale(r.f()),
                    _ => a + (b - a).scale(0.3) + (c - a).scale(0.3),
                };
                let mut d = normalize(target - o);
                d.z = 0.0;
                if d.x == 0.0 && d.y == 0.0 {
                    continue;
                }
                tested += 1;
                let h = shape.intersect(&Ray::new(o, d), f32::INFINITY);
                assert!(!h.mask, "{shape:?}: the in-plane ray o={o:?} d={d:?} hits at t = {}", h.t);
            }
        }
    }
    assert!(tested > 150_000, "{tested}");
}
