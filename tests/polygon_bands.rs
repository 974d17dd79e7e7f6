//! The wavefront engine's polygon test by bands of edges
//! ([`Polygon::intersect_banded`]) answers as the reference's plain edge loop
//! ([`Polygon::intersect`]) bit for bit — mask, `t`, `u`, `v` — one ray at a
//! time and eight at a time.
//!
//! The rays are aimed where a band could lose an edge: at the vertices'
//! own `v` values and a few ulps around them (where an edge's half-open
//! straddle test flips), along the edges, and, for eight lanes, at points
//! spread from within one band to across many (where the test walks the
//! run of bands between the lanes' least and greatest `v`, taking each
//! edge once). The polygons are the 144-gons of Haines' gears (72
//! inward corners) and random star polygons of 16 to 200 vertices on
//! tilted planes. `scripts/broken_builds.sh` drops each edge's last band
//! and shows both tests failing; it also counts an edge met in two bands
//! of a run twice, two ways, and the eight-lane test fails; choosing the
//! band from the lowest lane alone fails the eight-lane test (checked).

mod common;

use common::targets::{pick, ulps, unit};
use wavetrace::geometry::{Polygon, Ray, Shape};
use wavetrace::math::lanes::{Real, F8, LANES};
use wavetrace::math::rng::Rng;
use wavetrace::math::vec::{cross, normalize, Vec3, V3};

/// The polygons with enough edges to have bands: the gears' faces and
/// random stars.
fn polygons(rng: &mut Rng) -> Vec<Polygon> {
    let scene = common::load_scene("data/spd/gears_s4.nff");
    let mut out: Vec<Polygon> = scene
        .prims
        .iter()
        .filter_map(|p| match p {
            Shape::Polygon(p) if p.edges.len() >= 16 => Some(p.clone()),
            _ => None,
        })
        .take(24)
        .collect();
    assert!(out.len() >= 16, "gears_s4 has {} large polygons", out.len());
    for _ in 0..40 {
        let m = 16 + rng.below(185) as usize;
        let n = unit(rng);
        let a = normalize(cross(n, if n.x.abs() < 0.9 { V3::new(1.0, 0.0, 0.0) } else { V3::new(0.0, 1.0, 0.0) }));
        let b = cross(n, a);
        let c = V3::new(rng.range(-5.0, 5.0), rng.range(-5.0, 5.0), rng.range(-5.0, 5.0));
        let verts = (0..m)
            .map(|i| {
                let phi = std::f32::consts::TAU * i as f32 / m as f32;
                let r = if i % 2 == 0 { 1.0 } else { rng.range(0.2, 0.9) };
                c + a.scale(r * phi.cos()) + b.scale(r * phi.sin())
            })
            .collect();
        out.push(Polygon::new(verts));
    }
    out
}

/// A point on polygon `p`'s plane whose projected `v` is `v` (and `u`
/// anywhere across the polygon), as a 3-D point: the plane through vertex
/// 0 with normal `p.n`, solved for the dropped axis.
fn on_plane(p: &Polygon, u: f32, v: f32) -> Vec3 {
    let (au, av) = p.axes;
    let w = 3 - au - av;
    let n = p.n.to_array();
    let v0 = p.vertices[0].to_array();
    let mut q = [0.0f32; 3];
    q[au] = u;
    q[av] = v;
    q[w] = v0[w] - (n[au] * (u - v0[au]) + n[av] * (v - v0[av])) / n[w];
    V3::new(q[0], q[1], q[2])
}

/// `v` values worth aiming at: vertices' `v` and ulps around them, values
/// between, and the extremes.
fn target_v(rng: &mut Rng, p: &Polygon) -> f32 {
    let e = &p.edges[rng.below(p.edges.len() as u32) as usize];
    match rng.below(4) {
        0 => ulps(e[1], rng.below(7) as i32 - 3),
        1 => e[1] + (e[2] - e[1]) * rng.f(),
        2 => ulps(e[2], rng.below(3) as i32 - 1),
        _ => {
            let (lo, hi) =
                p.edges.iter().fold((f32::INFINITY, f32::NEG_INFINITY), |(l, h), e| (l.min_cs(e[1]), h.max_cs(e[1])));
            lo + (hi - lo) * rng.f()
        }
    }
}

fn target_u(rng: &mut Rng, p: &Polygon) -> f32 {
    let (lo, hi) =
        p.edges.iter().fold((f32::INFINITY, f32::NEG_INFINITY), |(l, h), e| (l.min_cs(e[0]), h.max_cs(e[0])));
    let pad = 0.1 * (hi - lo);
    (lo - pad) + (hi - lo + 2.0 * pad) * rng.f()
}

/// A ray from off the plane through the point.
fn ray_to(rng: &mut Rng, at: Vec3) -> (Vec3, Vec3) {
    let o = at + unit(rng).scale(pick(rng, &[0.5f32, 3.0, 20.0]));
    (o, normalize(at - o))
}

fn same(a: (bool, f32, f32, f32), b: (bool, f32, f32, f32)) -> bool {
    a.0 == b.0
        && (!a.0
            || (a.1.to_bits() == b.1.to_bits() && a.2.to_bits() == b.2.to_bits() && a.3.to_bits() == b.3.to_bits()))
}

#[test]
fn banded_polygon_test_equals_the_plain_loop_one_ray_at_a_time() {
    let mut rng = Rng::new(0x510e527fade682d1);
    let polys = polygons(&mut rng);
    let (mut hits, mut total) = (0u64, 0u64);
    for p in &polys {
        for _ in 0..5_000 {
            let at = on_plane(p, target_u(&mut rng, p), target_v(&mut rng, p));
            let (o, d) = ray_to(&mut rng, at);
            let ray = Ray::new(o, d);
            let a = p.intersect(&ray, f32::INFINITY);
            let b = p.intersect_banded(&ray, f32::INFINITY);
            assert!(same((a.mask, a.t, a.u, a.v), (b.mask, b.t, b.u, b.v)), "ray o = {o:?}, d = {d:?}: {a:?} vs {b:?}");
            hits += a.mask as u64;
            total += 1;
        }
    }
    // Both inside and outside must be common, or the test proves little.
    assert!(hits * 5 > total && hits * 5 < 4 * total, "{hits} hits of {total}");
}

#[test]
fn banded_polygon_test_equals_the_plain_loop_eight_at_a_time() {
    let mut rng = Rng::new(0x9b05688c2b3e6c1f);
    let polys = polygons(&mut rng);
    for p in &polys {
        for _ in 0..2_000 {
            // Eight points around one: from within a band to across many.
            let (u0, v0) = (target_u(&mut rng, p), target_v(&mut rng, p));
            let spread = pick(&mut rng, &[0.0f32, 1e-6, 1e-4, 1e-3, 1e-2, 0.1]);
            let mut o = [Vec3::ZERO; LANES];
            let mut d = [Vec3::ZERO; LANES];
            for l in 0..LANES {
                let (u, v) = if rng.below(4) == 0 {
                    (target_u(&mut rng, p), target_v(&mut rng, p))
                } else {
                    (u0 + spread * rng.range(-1.0, 1.0), v0 + spread * rng.range(-1.0, 1.0))
                };
                (o[l], d[l]) = ray_to(&mut rng, on_plane(p, u, v));
            }
            let f = |g: &dyn Fn(usize) -> f32| F8::from(std::array::from_fn::<f32, LANES, _>(g));
            let v3 = |xs: &[Vec3; LANES]| V3::new(f(&|l| xs[l].x), f(&|l| xs[l].y), f(&|l| xs[l].z));
            let ray = Ray::new(v3(&o), v3(&d));
            let t_max = F8::splat(f32::INFINITY);
            let b = p.intersect_banded(&ray, t_max);
            let (bm, bt, bu, bv) = (b.mask.move_mask(), b.t.to_array(), b.u.to_array(), b.v.to_array());
            for l in 0..LANES {
                let a = p.intersect(&Ray::new(o[l], d[l]), f32::INFINITY);
                let bl = (bm >> l & 1 == 1, bt[l], bu[l], bv[l]);
                assert!(same((a.mask, a.t, a.u, a.v), bl), "lane {l} of spread {spread}: {a:?} vs {bl:?}");
            }
        }
    }
}
