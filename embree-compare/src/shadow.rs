//! Shadow rays, any hit: `rtcOccluded1` per ray against wavetrace's
//! single-ray any-hit traversal of its 8-wide BVH, plain
//! (`Traverser8::occluded1`) and with the previous ray's blocker tested
//! first (`Traverser8::occluded1_cached`, what the wavefront's shadow stage
//! uses), on the same rays: from every primary hit point (offset `1e-4·S`
//! along the normal facing the eye) towards one point light beyond a corner
//! of the scene's box, `t_max` = the distance to it, in pixel order.

use crate::embree;
use std::time::Instant;
use wavetrace::geometry::{Shape, MISS};
use wavetrace::math::lanes::{F8, LANES};
use wavetrace::math::vec::V3;
use wavetrace::math::vec::{dot, length, normalize, Vec3};
use wavetrace::wavefront::traverse::{RayBlock, TraversalCounters, Traverser8};
use wavetrace::Scene;

/// A shadow ray: origin, unit direction, `t_max`.
pub type ShadowRay = (Vec3, Vec3, f32);

/// Up to eight rays as a block (missing lanes repeat the first ray).
fn block_of(rays: &[ShadowRay]) -> RayBlock {
    let at = |l: usize| rays.get(l).unwrap_or(&rays[0]);
    let col = |f: fn(&ShadowRay) -> Vec3| {
        let c: [Vec3; LANES] = std::array::from_fn(|l| f(at(l)));
        V3::new(F8::from(c.map(|v| v.x)), F8::from(c.map(|v| v.y)), F8::from(c.map(|v| v.z)))
    };
    RayBlock::new(col(|r| r.0), col(|r| r.1))
}

/// The shadow rays of the primary hits `(o, d, t, prim)`.
pub fn shadow_rays(scene: &Scene, hits: impl Iterator<Item = (Vec3, Vec3, f32, u32)>) -> Vec<ShadowRay> {
    let b = scene.bounds;
    let light = b.max + (b.max - b.min).scale(0.25);
    let eps = 1e-4 * scene.scene_scale;
    hits.map(|(o, d, t, prim)| {
        let Shape::Triangle(tri) = &scene.prims[prim as usize] else { unreachable!("triangles only") };
        let n = if dot(tri.ng, d) > 0.0 { tri.ng.neg() } else { tri.ng };
        let x = o + d.scale(t) + n.scale(eps);
        let v = light - x;
        (x, normalize(v), length(v))
    })
    .collect()
}

/// Mrays/s (median of `runs` timed runs, each at least `min_run_s`) of
/// Embree `rtcOccluded1`, wavetrace `occluded1`, wavetrace
/// `occluded1_cached`; the blocked fraction; the rays where Embree and
/// wavetrace differ (different triangle tests: a ray through a shared edge
/// may be blocked in one and not the other), and where wavetrace's two
/// answers differ (they must not).
pub fn measure(
    rays: &[ShadowRay],
    es: &embree::Scene,
    w8: &Traverser8,
    runs: usize,
    min_run_s: f64,
) -> ([f64; 3], f64, usize, usize) {
    let mut out = [vec![false; rays.len()], vec![false; rays.len()], vec![false; rays.len()]];
    let mut stack = w8.wide_stack();
    let mut ctr = TraversalCounters::default();
    let mut go = |e: usize, out: &mut [Vec<bool>; 3]| {
        let t0 = Instant::now();
        match e {
            0 => {
                let mut ctx = embree::RTCIntersectContext::new(embree::RTC_INTERSECT_CONTEXT_FLAG_INCOHERENT);
                for (r, b) in rays.iter().zip(out[0].iter_mut()) {
                    let mut ray = embree::RTCRay {
                        org_x: r.0.x,
                        org_y: r.0.y,
                        org_z: r.0.z,
                        tnear: 0.0,
                        dir_x: r.1.x,
                        dir_y: r.1.y,
                        dir_z: r.1.z,
                        time: 0.0,
                        tfar: r.2,
                        mask: u32::MAX,
                        id: 0,
                        flags: 0,
                    };
                    es.occluded1(&mut ctx, &mut ray);
                    *b = ray.tfar == f32::NEG_INFINITY;
                }
            }
            1 => {
                for (r, b) in rays.iter().zip(out[1].iter_mut()) {
                    *b = w8.occluded1(r.0, r.1, r.2, &mut stack, &mut ctr);
                }
            }
            _ => {
                // Set up eight at a time, as the wavefront engine does.
                let mut last = MISS;
                for (rs, bs) in rays.chunks(LANES).zip(out[2].chunks_mut(LANES)) {
                    let block = block_of(rs);
                    for (l, (r, b)) in rs.iter().zip(bs).enumerate() {
                        *b = w8.occluded1_cached_lane(&block, l, r.2, &mut last, &mut stack, &mut ctr);
                    }
                }
            }
        }
        t0.elapsed().as_secs_f64()
    };
    let mut reps = [1usize; 3];
    for (e, r) in reps.iter_mut().enumerate() {
        let t = go(e, &mut out);
        *r = ((min_run_s / t.max(1e-9)).ceil() as usize).clamp(1, 10_000);
    }
    let mut times: [Vec<f64>; 3] = Default::default();
    for _ in 0..runs {
        for e in 0..3 {
            let t: f64 = (0..reps[e]).map(|_| go(e, &mut out)).sum();
            times[e].push(t / reps[e] as f64);
        }
    }
    let median = |mut v: Vec<f64>| {
        v.sort_by(f64::total_cmp);
        v[v.len() / 2]
    };
    let mrays = std::array::from_fn(|e| rays.len() as f64 / median(times[e].clone()).max(1e-12) / 1e6);
    let blocked = out[1].iter().filter(|&&b| b).count() as f64 / rays.len().max(1) as f64;
    let embree_differs = (0..rays.len()).filter(|&i| out[0][i] != out[1][i]).count();
    let wavetrace_differs = (0..rays.len()).filter(|&i| out[1][i] != out[2][i]).count();
    (mrays, blocked, embree_differs, wavetrace_differs)
}
