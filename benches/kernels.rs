//! Kernel throughput, scalar vs 8-wide, in rays per second: each primitive's
//! intersection formula on 4096 random rays, one lane at a time (`f32`) and
//! eight at a time (`f32x8`). Every group first checks that the two agree bit
//! for bit, then times them.

use criterion::{black_box, criterion_group, criterion_main, Criterion, Throughput};
use wavetrace::geometry::Ray;
use wavetrace::geometry::{Cone, Plane, Polygon, Shape, Sphere, Triangle};
use wavetrace::math::lanes::{F8, LANES};
use wavetrace::math::rng::Rng;
use wavetrace::math::vec::{normalize, Vec3, Vec3x8, V3};

const N: usize = 4096;

struct Rays {
    o: Vec<Vec3>,
    d: Vec<Vec3>,
    o8: Vec<Vec3x8>,
    d8: Vec<Vec3x8>,
}

fn rays(seed: u64) -> Rays {
    let mut r = Rng::new(seed);
    let mut o = Vec::new();
    let mut d = Vec::new();
    for _ in 0..N {
        let org = V3::new(r.range(-1.0, 1.0), r.range(-1.0, 1.0), 6.0);
        let target = V3::new(r.range(-1.5, 1.5), r.range(-1.5, 1.5), 0.0);
        o.push(org);
        d.push(normalize(target - org));
    }
    let pack = |v: &[Vec3]| {
        v.chunks(LANES)
            .map(|c| {
                let f = |k: fn(&Vec3) -> f32| F8::from(std::array::from_fn::<f32, LANES, _>(|i| k(&c[i])));
                V3::new(f(|p| p.x), f(|p| p.y), f(|p| p.z))
            })
            .collect()
    };
    Rays { o8: pack(&o), d8: pack(&d), o, d }
}

fn shapes() -> Vec<(&'static str, Shape)> {
    let star: Vec<Vec3> = (0..16)
        .map(|i| {
            let a = i as f32 / 16.0 * std::f32::consts::TAU;
            let r = if i % 2 == 0 { 1.2 } else { 0.5 };
            V3::new(a.cos() * r, a.sin() * r, 0.0)
        })
        .collect();
    vec![
        ("sphere", Shape::Sphere(Sphere::new(V3::new(0.0, 0.0, 0.0), 1.0))),
        ("plane", Shape::Plane(Plane { normal: V3::new(0.0, 0.0, 1.0), d: 0.0 })),
        (
            "triangle",
            Shape::Triangle(Triangle::new(
                V3::new(-1.0, -1.0, 0.0),
                V3::new(1.0, -1.0, 0.0),
                V3::new(0.0, 1.0, 0.0),
                None,
            )),
        ),
        ("polygon16", Shape::Polygon(Polygon::new(star))),
        ("cone", Shape::Cone(Cone::new(V3::new(0.0, -1.0, 0.0), 0.8, V3::new(0.0, 1.0, 0.0), 0.2))),
    ]
}

fn check(shape: &Shape, r: &Rays) {
    for (b, (o8, d8)) in r.o8.iter().zip(&r.d8).enumerate() {
        let h8 = shape.intersect(&Ray::<F8>::new(*o8, *d8), F8::splat(f32::INFINITY));
        for l in 0..LANES {
            let i = b * LANES + l;
            let h = shape.intersect(&Ray::<f32>::new(r.o[i], r.d[i]), f32::INFINITY);
            let m8 = h8.mask.to_array()[l].to_bits() != 0;
            assert_eq!(h.mask, m8, "mask of ray {i}");
            if h.mask {
                assert_eq!(h.t.to_bits(), h8.t.to_array()[l].to_bits(), "t of ray {i}");
            }
        }
    }
}

fn kernels(c: &mut Criterion) {
    let r = rays(1);
    for (name, shape) in shapes() {
        check(&shape, &r);
        let mut g = c.benchmark_group(format!("kernel/{name}"));
        g.throughput(Throughput::Elements(N as u64));
        g.bench_function("scalar", |b| {
            b.iter(|| {
                let mut hits = 0u32;
                for i in 0..N {
                    let h = black_box(&shape).intersect(&Ray::<f32>::new(r.o[i], r.d[i]), f32::INFINITY);
                    hits += h.mask as u32;
                }
                black_box(hits)
            })
        });
        g.bench_function("x8", |b| {
            b.iter(|| {
                let mut hits = 0i32;
                for (o8, d8) in r.o8.iter().zip(&r.d8) {
                    let h = black_box(&shape).intersect(&Ray::<F8>::new(*o8, *d8), F8::splat(f32::INFINITY));
                    hits += h.mask.move_mask().count_ones() as i32;
                }
                black_box(hits)
            })
        });
        g.finish();
    }
}

criterion_group! {
    name = benches;
    config = Criterion::default().sample_size(20).warm_up_time(std::time::Duration::from_millis(300)).measurement_time(std::time::Duration::from_secs(1));
    targets = kernels
}
criterion_main!(benches);
