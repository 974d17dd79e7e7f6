//! Seeded random scenes for the equivalence tests and the other tests that
//! want many scenes: every primitive kind, every material kind, glass inside
//! glass, duplicated primitives (exact-t ties), cameras inside objects,
//! several lights. Test scaffolding, so it lives in the test tree
//! (`mod common;` in a test file), not in the library.

use wavetrace::geometry::{Cone, Plane, Polygon, Shape, Sphere, Triangle};
use wavetrace::math::optics::FresnelModel;
pub use wavetrace::math::rng::Rng;
use wavetrace::math::vec::{cross, normalize, Vec3, V3};
use wavetrace::scene::{
    Background, Camera, Checker, Falloff, Light, Material, ProceduralSky, Scene, SceneBuilder, UpAxis,
};

/// A random material of one of the lecture's kinds (WHITTED.md §4), plus
/// checker, absorption and exact-Fresnel variants.
pub fn random_material(r: &mut Rng) -> Material {
    let c = r.color();
    let mut m = Material { kd: Vec3::ZERO, ..Material::default() };
    match r.below(8) {
        0 => m.kd = c,
        1 => m.kr = c,
        2 => {
            m.kd = c.scale(0.5);
            m.kr = c.scale(0.5);
        }
        3 => {
            let f = r.f();
            m.kd = c.scale(1.0 - f);
            m.ks = c.scale(f);
            m.shininess = r.range(1.0, 200.0);
        }
        4 | 5 => {
            m.kt = c;
            m.ior = r.range(1.1, 2.4);
            if r.below(2) == 0 {
                m.sigma = r.v3(0.0, 0.8);
            }
            if r.below(2) == 0 {
                m.fresnel = FresnelModel::Exact;
            }
            if r.below(3) == 0 {
                m.kr = c.scale(0.1);
            }
        }
        6 => {
            m.checker = Some(Checker { a: c, b: r.color(), scale: r.range(0.3, 2.0) });
            m.kd = c;
        }
        _ => {
            // NFF-like: everything at once.
            m.kd = c.scale(0.5);
            m.ks = Vec3::ONE.scale(r.f() * 0.5);
            m.kr = m.ks;
            m.shininess = r.range(2.0, 50.0);
            if r.below(2) == 0 {
                m.kt = Vec3::ONE.scale(r.range(0.2, 0.9));
                m.ior = r.range(1.2, 1.8);
            }
        }
    }
    m
}

fn glass(r: &mut Rng) -> Material {
    Material { kd: Vec3::ZERO, kt: r.v3(0.7, 1.0), ior: r.range(1.3, 1.9), ..Material::default() }
}

/// A random scene of roughly 6–20 primitives, at `w × h` pixels.
pub fn random_scene(seed: u64, w: u32, h: u32) -> Scene {
    let mut r = Rng::new(seed);
    let mut b = SceneBuilder::new(format!("random-{seed}"));
    b.width = w;
    b.height = h;
    b.ambient = if r.below(2) == 0 { r.v3(0.0, 0.1) } else { Vec3::ZERO };
    b.background = match r.below(3) {
        0 => Background::Constant(r.color()),
        1 => Background::Sky(ProceduralSky {
            zenith: r.color(),
            horizon: r.color(),
            ground: r.color().scale(0.3),
            sun_dir: normalize(V3::new(r.range(-1.0, 1.0), r.range(0.2, 1.0), r.range(-1.0, 1.0))),
            sun_radiance: Vec3::ONE.scale(100.0),
            sun_cos: 0.99,
            up: UpAxis::Y,
        }),
        _ => Background::Constant(Vec3::ZERO),
    };
    for _ in 0..1 + r.below(4) {
        b.lights.push(Light {
            position: r.v3(-6.0, 6.0),
            color: r.color().scale(if r.below(2) == 0 { 30.0 } else { 1.0 }),
            falloff: if r.below(2) == 0 { Falloff::InverseSquare } else { Falloff::None },
        });
    }
    let mut spheres = Vec::new();
    let n = 4 + r.below(12);
    for _ in 0..n {
        let mat = random_material(&mut r);
        let mi = b.material(mat);
        let shape = match r.below(7) {
            0 | 1 => {
                let s = Sphere::new(r.v3(-3.0, 3.0), r.range(0.2, 1.5));
                spheres.push((s.center, s.radius));
                Shape::Sphere(s)
            }
            2 => {
                let n = normalize(r.v3(-1.0, 1.0));
                Shape::Plane(Plane { normal: n, d: r.range(-5.0, -2.0) })
            }
            3 => {
                let c = r.v3(-3.0, 3.0);
                let smooth = r.below(2) == 0;
                let normals = smooth
                    .then(|| [normalize(r.v3(-1.0, 1.0)), normalize(r.v3(-1.0, 1.0)), normalize(r.v3(-1.0, 1.0))]);
                Shape::Triangle(Triangle::new(c + r.v3(-2.0, 2.0), c + r.v3(-2.0, 2.0), c + r.v3(-2.0, 2.0), normals))
            }
            4 => Shape::Polygon(random_polygon(&mut r)),
            5 => {
                let base = r.v3(-3.0, 3.0);
                let apex = base + r.v3(-2.0, 2.0);
                let r0 = r.range(0.0, 1.0);
                let r1 = if r.below(3) == 0 { r0 } else { r.range(0.0, 1.0) };
                Shape::Cone(Cone::new(base, r0, apex, r1 + 0.05))
            }
            _ => {
                // Glass inside glass: a glass sphere with a smaller one inside.
                let c = r.v3(-2.0, 2.0);
                let rad = r.range(0.6, 1.5);
                let g = glass(&mut r);
                let inner = b.material(g);
                b.push(Shape::Sphere(Sphere::new(c, rad * r.range(0.3, 0.7))), inner);
                let g = glass(&mut r);
                let outer = b.material(g);
                spheres.push((c, rad));
                b.push(Shape::Sphere(Sphere::new(c, rad)), outer);
                continue;
            }
        };
        b.push(shape.clone(), mi);
        // A duplicate with another material: exact-t ties, settled by index.
        if r.below(6) == 0 {
            let m2 = random_material(&mut r);
            let m2 = b.material(m2);
            b.push(shape, m2);
        }
    }
    // Camera: usually outside looking in; sometimes inside a sphere.
    let from = if r.below(6) == 0 && !spheres.is_empty() {
        let (c, rad) = spheres[r.below(spheres.len() as u32) as usize];
        c + r.v3(-0.3, 0.3).scale(rad)
    } else {
        normalize(r.v3(-1.0, 1.0)).scale(r.range(7.0, 12.0))
    };
    b.camera = Camera { from, at: r.v3(-1.0, 1.0), up: V3::new(0.0, 1.0, 0.0), fov_deg: r.range(30.0, 90.0) };
    b.build()
}

/// A random planar polygon of 4–12 vertices, convex or star-shaped (concave).
fn random_polygon(r: &mut Rng) -> Polygon {
    let c = r.v3(-3.0, 3.0);
    let n = normalize(r.v3(-1.0, 1.0));
    let t = normalize(cross(n, V3::new(0.3, 0.5, 0.7)));
    let bt = cross(n, t);
    let k = 4 + r.below(9);
    let star = r.below(2) == 0;
    star_polygon(c, t, bt, k as usize, star, 0.4)
}

/// A polygon of `k` vertices at angles `i·2π/k` in the plane through `c`
/// spanned by `t`, `b`: radius 1.5, or, when `star`, every odd vertex at
/// `inner` (concave).
pub fn star_polygon(c: Vec3, t: Vec3, b: Vec3, k: usize, star: bool, inner: f32) -> Polygon {
    let verts = (0..k)
        .map(|i| {
            let a = i as f32 / k as f32 * std::f32::consts::TAU;
            let rad = if star && i % 2 == 1 { inner } else { 1.5 };
            c + t.scale(a.cos() * rad) + b.scale(a.sin() * rad)
        })
        .collect();
    Polygon::new(verts)
}
