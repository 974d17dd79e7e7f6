//! BVH traversal, rays per second: the reference's single-ray traversal vs
//! the wavefront engine's 8-ray packets and its single rays through the
//! 8-wide BVH (eight child boxes, or eight leaf primitives, per test), on
//! coherent primary rays (4 × 2
//! pixel packets) and on incoherent rays (random directions from random
//! points), closest hit and any hit, on a level-4 sphereflake (7,381 spheres)
//! and a terrain of 8192 triangles. Each group checks that both traversals
//! give the same hits before it is timed.

use criterion::{black_box, criterion_group, criterion_main, Criterion, Throughput};
use std::path::Path;
use wavetrace::camera::PrimaryRays;
use wavetrace::lanes::{mask_first, F8, LANES};
use wavetrace::randscene::Rng;
use wavetrace::reference::Traverser;
use wavetrace::scene::nff;
use wavetrace::vec::{normalize, Vec3, Vec3x8, V3};
use wavetrace::wavefront::traverse::{TraversalCounters, Traverser8};
use wavetrace::Scene;

struct Rays {
    o: Vec<Vec3>,
    d: Vec<Vec3>,
}

fn primary(scene: &Scene, w: u32, h: u32) -> Rays {
    let cam = PrimaryRays::new(scene.camera.frame(), w, h, 1, 0);
    let (mut o, mut d) = (Vec::new(), Vec::new());
    for by in (0..h).step_by(2) {
        for bx in (0..w).step_by(4) {
            for y in by..by + 2 {
                for x in bx..bx + 4 {
                    let (ro, rd) = cam.ray(x, y, 0);
                    o.push(ro);
                    d.push(rd);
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
    for (kind, rays) in [("coherent", primary(scene, 128, 128)), ("incoherent", incoherent(scene, 16384))] {
        let n = rays.o.len() / LANES * LANES;
        let o8: Vec<_> = (0..n / LANES).map(|b| pack(&rays.o, b)).collect();
        let d8: Vec<_> = (0..n / LANES).map(|b| pack(&rays.d, b)).collect();
        // Validate: the packet's lanes equal single rays.
        let mut ctr = TraversalCounters::default();
        for b in 0..n / LANES {
            let h = t8.closest8(o8[b], d8[b], F8::splat(f32::INFINITY), mask_first(LANES), &mut ctr);
            for l in 0..LANES {
                let i = b * LANES + l;
                let r = t1.closest_hit(rays.o[i], rays.d[i], f32::INFINITY);
                assert_eq!(r.map(|h| (h.prim as i32, h.t.to_bits())), {
                    let p = h.prim.to_array()[l];
                    (p >= 0).then(|| (p, h.t.to_array()[l].to_bits()))
                });
            }
        }
        let mut stack = t8.wide_stack();
        for i in 0..n {
            let w = t8.closest_by_ray(rays.o[i], rays.d[i], f32::INFINITY, &mut stack, &mut ctr);
            let r = t1.closest_hit(rays.o[i], rays.d[i], f32::INFINITY);
            assert_eq!(r.map(|h| (h.prim as i32, h.t.to_bits())), (w.prim >= 0).then(|| (w.prim, w.t.to_bits())));
        }
        let mut g = c.benchmark_group(format!("traversal/{name}/{kind}"));
        g.throughput(Throughput::Elements(n as u64));
        g.bench_function("closest/single-ray", |b| {
            b.iter(|| {
                let mut s = 0u32;
                for i in 0..n {
                    s += t1.closest_hit(rays.o[i], rays.d[i], f32::INFINITY).map_or(0, |h| h.prim);
                }
                black_box(s)
            })
        });
        g.bench_function("closest/packet8", |b| {
            b.iter(|| {
                let mut ctr = TraversalCounters::default();
                let mut s = 0i32;
                for k in 0..n / LANES {
                    s += t8
                        .closest8(o8[k], d8[k], F8::splat(f32::INFINITY), mask_first(LANES), &mut ctr)
                        .prim
                        .to_array()[0];
                }
                black_box(s)
            })
        });
        g.bench_function("closest/wide-single-ray", |b| {
            b.iter(|| {
                let mut ctr = TraversalCounters::default();
                let mut s = 0i32;
                for i in 0..n {
                    s += t8.closest_by_ray(rays.o[i], rays.d[i], f32::INFINITY, &mut stack, &mut ctr).prim;
                }
                black_box(s)
            })
        });
        g.bench_function("any/single-ray", |b| {
            b.iter(|| {
                let mut s = 0u32;
                for i in 0..n {
                    s += t1.any_hit(rays.o[i], rays.d[i], 10.0).is_some() as u32;
                }
                black_box(s)
            })
        });
        g.bench_function("any/wide-single-ray", |b| {
            b.iter(|| {
                let mut ctr = TraversalCounters::default();
                let mut s = 0u32;
                for i in 0..n {
                    s += t8.occluded_by_ray(rays.o[i], rays.d[i], 10.0, &mut stack, &mut ctr) as u32;
                }
                black_box(s)
            })
        });
        g.bench_function("any/packet8", |b| {
            b.iter(|| {
                let mut ctr = TraversalCounters::default();
                let mut s = 0i32;
                for k in 0..n / LANES {
                    s += t8.occluded8(o8[k], d8[k], F8::splat(10.0), mask_first(LANES), &mut ctr).move_mask();
                }
                black_box(s)
            })
        });
        g.finish();
    }
}

fn traversal(c: &mut Criterion) {
    let flake = nff::parse(&wavetrace::gen::sphereflake(4), Path::new("sphereflake4.nff")).expect("sphereflake");
    bench_scene(c, "sphereflake4", &flake);
    let terrain = nff::parse(&wavetrace::gen::terrain(6, 1), Path::new("terrain6.nff")).expect("terrain");
    bench_scene(c, "terrain6", &terrain);
}

criterion_group! {
    name = benches;
    config = Criterion::default().sample_size(10).warm_up_time(std::time::Duration::from_millis(300)).measurement_time(std::time::Duration::from_secs(1));
    targets = traversal
}
criterion_main!(benches);
