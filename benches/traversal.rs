//! BVH traversal, rays per second: the reference's single-ray traversal vs
//! the wavefront engine's 8-ray packets, its 64-ray packets (`packet64`)
//! and its single rays through the
//! 8-wide BVH (eight child boxes, or eight leaf primitives, per test), on
//! coherent primary rays (4 × 2 pixel packets, eight of them making the 8 × 8
//! pixel tile of a 64-ray packet) and on incoherent rays (random directions from random
//! points), closest hit and any hit, on a level-4 sphereflake (7,381 spheres)
//! and a terrain of 8192 triangles. Each group checks that both traversals
//! give the same hits before it is timed.

use criterion::{black_box, criterion_group, criterion_main, Criterion, Throughput};
use std::path::Path;
use wavetrace::geometry::{Ray, RayHit8};
use wavetrace::math::lanes::{mask_first, F8, LANES};
use wavetrace::math::rng::Rng;
use wavetrace::math::vec::{normalize, Vec3, Vec3x8, V3};
use wavetrace::reference::Traverser;
use wavetrace::scene::nff;
use wavetrace::transport::camera::PrimaryRays;
use wavetrace::wavefront::packet64::{Traverser64, GROUPS};
use wavetrace::wavefront::traverse::{TraversalCounters, Traverser8};
use wavetrace::Scene;

struct Rays {
    o: Vec<Vec3>,
    d: Vec<Vec3>,
}

fn primary(scene: &Scene, w: u32, h: u32) -> Rays {
    let cam = PrimaryRays::new(scene.camera.frame(), w, h, 1, 0);
    let (mut o, mut d) = (Vec::new(), Vec::new());
    for ty in (0..h).step_by(8) {
        for tx in (0..w).step_by(8) {
            for by in (ty..ty + 8).step_by(2) {
                for bx in (tx..tx + 8).step_by(4) {
                    for y in by..by + 2 {
                        for x in bx..bx + 4 {
                            let (ro, rd) = cam.ray(x, y, 0);
                            o.push(ro);
                            d.push(rd);
                        }
                    }
                }
            }
        }
    }
    Rays { o, d }
}

fn incoherent(scene: &Scene, n: usize) -> Rays {
    let mut r = Rng::new(9);
    let b = scene.bounds;
    let (mut o, mut d) = (Vec::new(), Vec::new());
    for _ in 0..n {
        o.push(V3::new(r.range(b.min.x, b.max.x), r.range(b.min.y, b.max.y), r.range(b.min.z, b.max.z)));
        d.push(normalize(r.v3(-1.0, 1.0)));
    }
    Rays { o, d }
}

fn pack(v: &[Vec3], b: usize) -> Vec3x8 {
    let f = |k: fn(&Vec3) -> f32| F8::from(std::array::from_fn::<f32, LANES, _>(|i| k(&v[b * LANES + i])));
    V3::new(f(|p| p.x), f(|p| p.y), f(|p| p.z))
}

fn bench_scene(c: &mut Criterion, name: &str, scene: &Scene) {
    let t1 = Traverser::new(scene);
    let t8 = Traverser8::new(scene);
    let t64 = Traverser64::with_accel(scene, wavetrace::render::Accel::Bvh);
    for (kind, rays) in [("coherent", primary(scene, 128, 128)), ("incoherent", incoherent(scene, 16384))] {
        let n = rays.o.len() / LANES * LANES;
        let o8: Vec<_> = (0..n / LANES).map(|b| pack(&rays.o, b)).collect();
        let d8: Vec<_> = (0..n / LANES).map(|b| pack(&rays.d, b)).collect();
        // Validate: the packet's lanes equal single rays.
        let mut ctr = TraversalCounters::default();
        for b in 0..n / LANES {
            let h = t8.intersect8(o8[b], d8[b], F8::splat(f32::INFINITY), mask_first(LANES), &mut ctr);
            for l in 0..LANES {
                let i = b * LANES + l;
                let r = t1.intersect1(rays.o[i], rays.d[i], f32::INFINITY);
                assert_eq!(r.to_bits(), h.lane(l).to_bits());
            }
        }
        let r8: Vec<Ray<F8>> = (0..n / LANES).map(|b| Ray::new(o8[b], d8[b])).collect();
        let all = [mask_first(LANES); GROUPS];
        let (inf, ten) = ([F8::splat(f32::INFINITY); GROUPS], [F8::splat(10.0); GROUPS]);
        let miss = RayHit8::miss(F8::ZERO);
        let mut best = [miss; GROUPS];
        let mut blocked = [F8::ZERO; GROUPS];
        for (c, rs) in r8.chunks(GROUPS).enumerate() {
            let m = rs.len();
            t64.intersect64(rs, &inf[..m], &all[..m], &mut best[..m], &mut ctr);
            t64.occluded64(rs, &ten[..m], &all[..m], &mut blocked[..m], &mut ctr);
            for g in 0..m {
                for l in 0..LANES {
                    let i = (c * GROUPS + g) * LANES + l;
                    let r = t1.intersect1(rays.o[i], rays.d[i], f32::INFINITY);
                    assert_eq!(r.to_bits(), best[g].lane(l).to_bits());
                    assert_eq!(
                        t1.occluded1(rays.o[i], rays.d[i], 10.0),
                        wavetrace::math::lanes::mask_lane(blocked[g], l)
                    );
                }
            }
        }
        let mut stack = t8.wide_stack();
        for i in 0..n {
            let w = t8.intersect1(rays.o[i], rays.d[i], f32::INFINITY, &mut stack, &mut ctr);
            let r = t1.intersect1(rays.o[i], rays.d[i], f32::INFINITY);
            assert_eq!(r.to_bits(), w.to_bits());
        }
        let mut g = c.benchmark_group(format!("traversal/{name}/{kind}"));
        g.throughput(Throughput::Elements(n as u64));
        g.bench_function("intersect1/reference", |b| {
            b.iter(|| {
                let mut s = 0i32;
                for i in 0..n {
                    s += t1.intersect1(rays.o[i], rays.d[i], f32::INFINITY).prim;
                }
                black_box(s)
            })
        });
        g.bench_function("intersect8/packet", |b| {
            b.iter(|| {
                let mut ctr = TraversalCounters::default();
                let mut s = 0i32;
                for k in 0..n / LANES {
                    s += t8
                        .intersect8(o8[k], d8[k], F8::splat(f32::INFINITY), mask_first(LANES), &mut ctr)
                        .prim
                        .to_array()[0];
                }
                black_box(s)
            })
        });
        g.bench_function("intersect64/wide", |b| {
            b.iter(|| {
                let mut ctr = TraversalCounters::default();
                let mut s = 0i32;
                let mut best = [miss; GROUPS];
                for rs in r8.chunks(GROUPS) {
                    let m = rs.len();
                    t64.intersect64(rs, &inf[..m], &all[..m], &mut best[..m], &mut ctr);
                    s += best[0].prim.to_array()[0];
                }
                black_box(s)
            })
        });
        g.bench_function("intersect1/wide", |b| {
            b.iter(|| {
                let mut ctr = TraversalCounters::default();
                let mut s = 0i32;
                for i in 0..n {
                    s += t8.intersect1(rays.o[i], rays.d[i], f32::INFINITY, &mut stack, &mut ctr).prim;
                }
                black_box(s)
            })
        });
        g.bench_function("occluded1/reference", |b| {
            b.iter(|| {
                let mut s = 0u32;
                for i in 0..n {
                    s += t1.occluded1(rays.o[i], rays.d[i], 10.0) as u32;
                }
                black_box(s)
            })
        });
        g.bench_function("occluded1/wide", |b| {
            b.iter(|| {
                let mut ctr = TraversalCounters::default();
                let mut s = 0u32;
                for i in 0..n {
                    s += t8.occluded1(rays.o[i], rays.d[i], 10.0, &mut stack, &mut ctr) as u32;
                }
                black_box(s)
            })
        });
        g.bench_function("occluded8/packet", |b| {
            b.iter(|| {
                let mut ctr = TraversalCounters::default();
                let mut s = 0i32;
                for k in 0..n / LANES {
                    s += t8.occluded8(o8[k], d8[k], F8::splat(10.0), mask_first(LANES), &mut ctr).move_mask();
                }
                black_box(s)
            })
        });
        g.bench_function("occluded64/wide", |b| {
            b.iter(|| {
                let mut ctr = TraversalCounters::default();
                let mut s = 0i32;
                let mut blocked = [F8::ZERO; GROUPS];
                for rs in r8.chunks(GROUPS) {
                    let m = rs.len();
                    t64.occluded64(rs, &ten[..m], &all[..m], &mut blocked[..m], &mut ctr);
                    s += blocked[0].move_mask();
                }
                black_box(s)
            })
        });
        g.finish();
    }
}

fn traversal(c: &mut Criterion) {
    let flake = nff::parse(&wavetrace::tools::gen::sphereflake(4), Path::new("sphereflake4.nff")).expect("sphereflake");
    bench_scene(c, "sphereflake4", &flake);
    let terrain = nff::parse(&wavetrace::tools::gen::terrain(6, 1), Path::new("terrain6.nff")).expect("terrain");
    bench_scene(c, "terrain6", &terrain);
}

criterion_group! {
    name = benches;
    config = Criterion::default().sample_size(10).warm_up_time(std::time::Duration::from_millis(300)).measurement_time(std::time::Duration::from_secs(1));
    targets = traversal
}
criterion_main!(benches);
