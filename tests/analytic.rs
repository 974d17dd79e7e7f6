//! Images whose pixels can be computed by hand from WHITTED.md: a diffuse
//! sphere under one inverse-square light, mirrors under a constant sky,
//! the depth cap, a glass sphere around the camera, Beer–Lambert absorption.
//! Every image is rendered by both engines, which must agree bit for bit.

mod common;

use wavetrace::frame::film::Image;
use wavetrace::frame::stats::RayCounts;
use wavetrace::geometry::{Plane, Shape, Sphere};
use wavetrace::math::optics::FresnelModel;
use wavetrace::math::vec::{Vec3, V3};
use wavetrace::scene::{Background, Camera, Falloff, Light, Material, Scene, SceneBuilder};
use wavetrace::RenderOptions;

const RES: u32 = 33;
const MID: u32 = RES / 2;

fn opts(scene: &Scene, max_depth: u32) -> RenderOptions {
    let mut o = RenderOptions::for_scene(scene);
    o.width = RES;
    o.height = RES;
    o.spp = 1;
    o.max_depth = max_depth;
    o.threads = 1;
    o
}

/// Render with both engines, demand identical bits and ray counts, return
/// the (common) image and counts.
fn render_both(scene: &Scene, o: &RenderOptions) -> (Image, RayCounts) {
    let r = common::assert_engines_agree(scene, o, &scene.name);
    (r.image, r.counts)
}

/// Distance in units in the last place of `want` (an f64 value rounded to f32).
fn ulps(got: f32, want: f64) -> f64 {
    let w = want as f32;
    let ulp = (f32::from_bits(w.abs().to_bits() + 1) - w.abs()) as f64;
    (got as f64 - want).abs() / ulp
}

fn bits(p: [f32; 3]) -> [u32; 3] {
    p.map(f32::to_bits)
}

fn diffuse(kd: Vec3) -> Material {
    Material { kd, ..Material::default() }
}

fn mirror(kr: Vec3) -> Material {
    Material { kd: Vec3::ZERO, kr, ..Material::default() }
}

fn glass(sigma: Vec3) -> Material {
    Material { kd: Vec3::ZERO, kt: Vec3::ONE, ior: 1.5, sigma, fresnel: FresnelModel::Schlick, ..Material::default() }
}

/// Camera on +z looking at the origin; the centre pixel of an odd
/// resolution has `px = py = 0`, so its ray is exactly `(0, 0, −1)`.
fn camera_on_z(z: f32) -> Camera {
    Camera { from: V3::new(0.0, 0.0, z), at: Vec3::ZERO, up: V3::new(0.0, 1.0, 0.0), fov_deg: 45.0 }
}

fn sphere_scene(
    name: &str,
    m: Material,
    radius: f32,
    cam: Camera,
    lights: Vec<Light>,
    sky: Vec3,
    ambient: Vec3,
) -> Scene {
    let mut b = SceneBuilder::new(name);
    b.width = RES;
    b.height = RES;
    b.camera = cam;
    b.lights = lights;
    b.ambient = ambient;
    b.background = Background::Constant(sky);
    let mi = b.material(m);
    b.push(Shape::Sphere(Sphere::new(Vec3::ZERO, radius)), mi);
    b.build()
}

// ---------------------------------------------------------------- diffuse

#[test]
fn diffuse_sphere_centre_pixel_equals_kd_e_cos_theta() {
    let kd = V3::new(0.8, 0.5, 0.25);
    // Camera at z = 5, unit sphere at the origin: the centre ray (0, 0, −1)
    // has oc = (0, 0, 5), b = −5, c = 24, Δ = 1, t = 4: I = (0, 0, 1) exactly,
    // N = (0, 0, 1).
    // Light (3, 4, 6): L = (3, 4, 5)/√50, cosθ = 5/√50, d² = 50.
    // Light (0, 0, 11): L = (0, 0, 1), cosθ = 1, d² = 100.
    // Light (0, 6, 1): L = (0, 1, 0), cosθ = 0: unlit (and no shadow ray).
    let cases: [(Vec3, Vec3, f64, f64); 3] = [
        (V3::new(3.0, 4.0, 6.0), V3::new(50.0, 100.0, 25.0), 50.0, 5.0 / 50f64.sqrt()),
        (V3::new(0.0, 0.0, 11.0), V3::new(100.0, 30.0, 7.0), 100.0, 1.0),
        (V3::new(0.0, 6.0, 1.0), V3::new(10.0, 10.0, 10.0), 25.0, 0.0),
    ];
    for (pos, col, d2, cos) in cases {
        let light = Light { position: pos, color: col, falloff: Falloff::InverseSquare };
        let s = sphere_scene("diffuse", diffuse(kd), 1.0, camera_on_z(5.0), vec![light], Vec3::ZERO, Vec3::ZERO);
        let (img, counts) = render_both(&s, &opts(&s, 5));
        let p = img.get(MID, MID);
        let want = [
            kd.x as f64 * col.x as f64 / d2 * cos,
            kd.y as f64 * col.y as f64 / d2 * cos,
            kd.z as f64 * col.z as f64 / d2 * cos,
        ];
        for c in 0..3 {
            if want[c] == 0.0 {
                assert_eq!(p[c].to_bits(), 0, "light {pos:?}: channel {c} must be exactly 0, got {}", p[c]);
            } else {
                let u = ulps(p[c], want[c]);
                assert!(u <= 4.0, "light {pos:?}: channel {c}: {} vs kd·E·cosθ = {} ({u:.1} ulps)", p[c], want[c]);
            }
        }
        // Corners miss the sphere: black background, exactly 0.
        assert_eq!(bits(img.get(0, 0)), [0; 3]);
        assert_eq!(counts.primary, (RES * RES) as u64);
        assert_eq!(counts.reflection + counts.refraction, 0, "a diffuse sphere spawns no secondary rays");
        assert!(counts.primary_hits > 0 && counts.shadow <= counts.primary_hits);
    }
}

#[test]
fn diffuse_sphere_light_without_falloff_and_ambient_add_exactly() {
    // E = colour (no fall-off) and A ⊙ kd: pixel = A·kd + kd·E·cosθ.
    let kd = V3::new(0.5, 0.25, 1.0);
    let a = V3::new(0.125, 0.25, 0.0625);
    let light = Light { position: V3::new(0.0, 0.0, 11.0), color: V3::new(0.5, 1.0, 0.75), falloff: Falloff::None };
    let s = sphere_scene("ambient", diffuse(kd), 1.0, camera_on_z(5.0), vec![light], Vec3::ZERO, a);
    let (img, _) = render_both(&s, &opts(&s, 5));
    let p = img.get(MID, MID);
    // cosθ = 1 exactly, all values dyadic: the sum is exact.
    assert_eq!(p, [0.125 * 0.5 + 0.5 * 0.5, 0.25 * 0.25 + 0.25 * 1.0, 0.0625 * 1.0 + 1.0 * 0.75]);
}

// ---------------------------------------------------------------- mirrors

const KR: Vec3 = V3::new(0.9, 0.55, 0.3);
const SKY: Vec3 = V3::new(0.3, 0.6, 0.95);

fn kr_sky() -> [f32; 3] {
    [KR.x * SKY.x, KR.y * SKY.y, KR.z * SKY.z]
}

/// Whether the primary ray of pixel (x, y) meets the sphere, in f64, and
/// how safely (|Δ| relative to r²).
fn primary_meets_sphere(s: &Scene, x: u32, y: u32, radius: f64) -> (bool, f64) {
    let cam = wavetrace::transport::camera::PrimaryRays::new(s.camera.frame(), RES, RES, 1, 0);
    let (o, d) = cam.ray(x, y, 0);
    let (o, d) = ([o.x as f64, o.y as f64, o.z as f64], [d.x as f64, d.y as f64, d.z as f64]);
    let a = d[0] * d[0] + d[1] * d[1] + d[2] * d[2];
    let b = o[0] * d[0] + o[1] * d[1] + o[2] * d[2];
    let c = o[0] * o[0] + o[1] * o[1] + o[2] * o[2] - radius * radius;
    let disc = b * b - a * c;
    (disc > 0.0, disc.abs() / (radius * radius))
}

#[test]
fn mirror_sphere_constant_sky_returns_kr_times_sky_exactly() {
    let s = sphere_scene("mirror sphere", mirror(KR), 1.5, camera_on_z(5.0), vec![], SKY, Vec3::ZERO);
    let (img, counts) = render_both(&s, &opts(&s, 5));
    let (mut on, mut off) = (0, 0);
    for y in 0..RES {
        for x in 0..RES {
            let (hit, margin) = primary_meets_sphere(&s, x, y, 1.5);
            if margin < 1e-3 {
                continue; // the silhouette: f32 and f64 may disagree
            }
            let p = img.get(x, y);
            if hit {
                // Convex mirror: every reflected ray escapes; T = kr, deposit kr ⊙ sky.
                assert_eq!(bits(p), bits(kr_sky()), "({x}, {y}) on the mirror: {p:?}");
                on += 1;
            } else {
                assert_eq!(bits(p), bits(SKY.to_array()), "({x}, {y}) sky: {p:?}");
                off += 1;
            }
        }
    }
    assert!(on > 100 && off > 100, "{on} mirror and {off} sky pixels");
    assert_eq!(counts.shadow, 0, "a pure mirror casts no shadow rays");
    assert_eq!(counts.reflection, counts.primary_hits, "one reflection per mirror hit, none of which hits again");
}

fn mirror_floor(max_light: bool, ambient: Vec3) -> Scene {
    let mut b = SceneBuilder::new("mirror floor");
    b.width = RES;
    b.height = RES;
    b.camera =
        Camera { from: V3::new(0.0, 1.0, 5.0), at: V3::new(0.0, -1.0, 0.0), up: V3::new(0.0, 1.0, 0.0), fov_deg: 60.0 };
    b.background = Background::Constant(SKY);
    b.ambient = ambient;
    if max_light {
        b.lights.push(Light {
            position: V3::new(0.0, 5.0, 0.0),
            color: V3::new(10.0, 10.0, 10.0),
            falloff: Falloff::InverseSquare,
        });
    }
    let m = b.material(mirror(KR));
    b.push(Shape::Plane(Plane { normal: V3::new(0.0, 1.0, 0.0), d: -1.0 }), m);
    b.build()
}

#[test]
fn mirror_plane_constant_sky_returns_kr_times_sky_exactly() {
    // A light is present, but a pure mirror neither casts shadow rays nor reflects it.
    let s = mirror_floor(true, Vec3::ZERO);
    let (img, counts) = render_both(&s, &opts(&s, 5));
    let cam = wavetrace::transport::camera::PrimaryRays::new(s.camera.frame(), RES, RES, 1, 0);
    let (mut on, mut off) = (0, 0);
    for y in 0..RES {
        for x in 0..RES {
            let (_, d) = cam.ray(x, y, 0);
            let p = img.get(x, y);
            if d.y < -1e-3 {
                assert_eq!(bits(p), bits(kr_sky()), "({x}, {y}) on the mirror floor: {p:?}");
                on += 1;
            } else if d.y > 1e-3 {
                assert_eq!(bits(p), bits(SKY.to_array()), "({x}, {y}) sky: {p:?}");
                off += 1;
            }
        }
    }
    assert!(on > 100 && off > 50, "{on} floor and {off} sky pixels");
    assert_eq!(counts.shadow, 0);
}

#[test]
fn max_depth_1_mirrors_exactly_black() {
    // With max_depth 1 no reflection ray is spawned: a mirror pixel holds only
    // A ⊙ kd = A ⊙ 0 = 0, exactly, even with a non-zero ambient.
    let amb = V3::new(0.3, 0.2, 0.1);
    let floor = mirror_floor(true, amb);
    let sph = sphere_scene("mirror sphere depth 1", mirror(KR), 1.5, camera_on_z(5.0), vec![], SKY, amb);
    for s in [floor, sph] {
        let (img, counts) = render_both(&s, &opts(&s, 1));
        assert_eq!(counts.reflection + counts.refraction + counts.shadow, 0, "{}: depth 1 spawns nothing", s.name);
        let mut black = 0;
        for y in 0..RES {
            for x in 0..RES {
                let p = img.get(x, y);
                if bits(p) == [0; 3] {
                    black += 1;
                } else {
                    assert_eq!(bits(p), bits(SKY.to_array()), "{} ({x}, {y}): neither black nor sky: {p:?}", s.name);
                }
            }
        }
        assert!(black > 100, "{}: {black} black pixels", s.name);
        assert_eq!(black as u64, counts.primary_hits, "{}: every hit pixel is black", s.name);
    }
    // And depth 2 lights them again.
    let s = mirror_floor(false, amb);
    let (img, _) = render_both(&s, &opts(&s, 2));
    assert_eq!(bits(img.get(MID, RES - 1)), bits(kr_sky()));
}

// ---------------------------------------------------------------- glass

#[test]
fn glass_sphere_camera_at_centre_transmits_one_minus_f_to_the_fourth() {
    // Every ray from the centre meets the sphere at normal incidence,
    // leaving glass: F = R0 = 0.04 (c = √k = 1 to f32 precision). Each hit
    // sends (1 − F) out to the sky and F back across the sphere; with
    // max_depth 5 the escapes at depths 2..5 sum to (1 − F)(1 + F + F² + F³)
    // = 1 − F⁴ of the sky.
    let sky = V3::new(0.5, 0.25, 1.0);
    let cam = Camera { from: Vec3::ZERO, at: V3::new(0.0, 0.0, -1.0), up: V3::new(0.0, 1.0, 0.0), fov_deg: 60.0 };
    let s = sphere_scene("glass around camera", glass(Vec3::ZERO), 2.0, cam, vec![], sky, Vec3::ZERO);
    let (img, counts) = render_both(&s, &opts(&s, 5));
    let f = 0.04f64;
    let t = 1.0 - f.powi(4);
    for y in 0..RES {
        for x in 0..RES {
            let p = img.get(x, y);
            for (c, s) in [sky.x, sky.y, sky.z].iter().enumerate() {
                let want = *s as f64 * t;
                let rel = (p[c] as f64 - want).abs() / want;
                assert!(rel < 1e-6, "({x}, {y}) channel {c}: {} vs sky·(1 − F⁴) = {want} (rel {rel:e})", p[c]);
            }
        }
    }
    let n = (RES * RES) as u64;
    assert_eq!(counts.primary, n);
    assert_eq!(counts.primary_hits, n);
    assert_eq!(counts.refraction, 4 * n, "one escaping refraction per depth 2..5");
    assert_eq!(counts.reflection, 4 * n, "one internal reflection per depth 2..5");
    assert_eq!(counts.shadow, 0);
}

#[test]
fn glass_sphere_camera_off_centre_conserves_energy_and_engines_agree() {
    // Off centre, some rays meet the wall beyond the critical angle (TIR);
    // with kt = 1, kr = 0 the weights of each event sum to 1, so no pixel
    // exceeds the sky, and rays still inside at max_depth lose the rest.
    let sky = V3::new(0.5, 0.25, 1.0);
    let cam =
        Camera { from: V3::new(1.5, 0.3, 0.0), at: V3::new(1.5, 0.3, -1.0), up: V3::new(0.0, 1.0, 0.0), fov_deg: 90.0 };
    let s = sphere_scene("glass off centre", glass(Vec3::ZERO), 2.0, cam, vec![], sky, Vec3::ZERO);
    let (img, counts) = render_both(&s, &opts(&s, 5));
    let mut darker = 0;
    for p in &img.pixels {
        for (c, s) in [sky.x, sky.y, sky.z].iter().enumerate() {
            assert!(p[c] >= 0.0 && p[c] as f64 <= *s as f64 * (1.0 + 1e-6), "{p:?} exceeds the sky");
        }
        if (p[2] as f64) < sky.z as f64 * 0.9 {
            darker += 1;
        }
    }
    assert!(darker > 0, "total internal reflection traps some light");
    assert!(counts.reflection > counts.refraction, "TIR: reflections without refractions");
}

// ---------------------------------------------------------------- absorption

/// Centre pixel of a glass sphere of radius `r` (camera at z = 5) with
/// absorption `sigma`, max_depth 3: the eye ray enters at (0, 0, r) at
/// normal incidence (F = R0 = 0.04, reflection F·sky escapes), the
/// refraction ray (weight 1 − F) crosses the sphere along −z and is
/// attenuated by exp(−σ·t) with t = 2r − ε (it starts ε inside, §6:
/// ε = 1e-5·(S + r), S = 2√3·r), leaves (weight 1 − F) to the sky.
fn absorption_expected(r: f64, sigma: f64, sky: f64) -> f64 {
    let f = 0.04;
    let eps = 1e-5 * (2.0 * 3f64.sqrt() * r + r);
    let t = 2.0 * r - eps;
    f * sky + (1.0 - f) * (-sigma * t).exp() * (1.0 - f) * sky
}

#[test]
fn absorption_darkens_as_exp_minus_sigma_t() {
    let sky = V3::new(1.0, 0.5, 0.25);
    let sigmas = [V3::new(0.0, 0.0, 0.0), V3::new(0.1, 0.05, 0.3), V3::new(2.0, 0.5, 1.0)];
    for r in [1.0f32, 2.0, 0.5] {
        let mut prev: Option<[f32; 3]> = None;
        for sg in sigmas {
            let s = sphere_scene("absorbing glass", glass(sg), r, camera_on_z(5.0), vec![], sky, Vec3::ZERO);
            let (img, counts) = render_both(&s, &opts(&s, 3));
            let p = img.get(MID, MID);
            for c in 0..3 {
                let (sig, sk) = ([sg.x, sg.y, sg.z][c] as f64, [sky.x, sky.y, sky.z][c] as f64);
                let want = absorption_expected(r as f64, sig, sk);
                let rel = (p[c] as f64 - want).abs() / want;
                assert!(
                    rel < 2e-6,
                    "r {r} σ {sig} channel {c}: {} vs F·sky + (1−F)²·exp(−σt)·sky = {want} (rel {rel:e})",
                    p[c]
                );
                // The absorbed part is measurably exp(−σ·t), not exp(−σ·2r).
                if sig * r as f64 >= 1.0 {
                    let wrong = 0.04 * sk + 0.96 * 0.96 * (-sig * 2.0 * r as f64).exp() * sk;
                    assert!((p[c] as f64 - wrong).abs() > (p[c] as f64 - want).abs());
                }
            }
            if let Some(q) = prev {
                for c in 0..3 {
                    assert!(p[c] < q[c], "r {r} channel {c}: more absorption must be darker ({} vs {})", p[c], q[c]);
                }
            }
            prev = Some(p);
            assert!(counts.refraction > 0);
        }
    }
    // Twice the radius: the transmitted part falls by exp(−σ·Δt).
    let sg = V3::new(0.3, 0.3, 0.3);
    let part = |r: f32| {
        let s = sphere_scene("absorbing glass", glass(sg), r, camera_on_z(5.0), vec![], sky, Vec3::ZERO);
        let (img, _) = render_both(&s, &opts(&s, 3));
        img.get(MID, MID)[0] as f64 - 0.04 * sky.x as f64
    };
    let (a, b) = (part(1.0), part(2.0));
    let eps = |r: f64| 1e-5 * (2.0 * 3f64.sqrt() * r + r);
    let want = (-0.3 * ((4.0 - eps(2.0)) - (2.0 - eps(1.0)))).exp();
    assert!((b / a - want).abs() < 1e-5, "ratio {} vs exp(−σΔt) = {want}", b / a);
}

#[test]
fn absorption_camera_inside_eye_ray_is_not_attenuated() {
    // §5: the eye ray carries σ = 0 (air), even from inside the glass: its
    // hit is not attenuated. Camera at the centre, max_depth 2: the pixel is
    // (1 − F)·sky from the escaping refraction, whatever σ is.
    let sky = V3::new(0.5, 0.25, 1.0);
    let cam = Camera { from: Vec3::ZERO, at: V3::new(0.0, 0.0, -1.0), up: V3::new(0.0, 1.0, 0.0), fov_deg: 60.0 };
    let clear = sphere_scene("clear", glass(Vec3::ZERO), 2.0, cam.clone(), vec![], sky, Vec3::ZERO);
    let murky = sphere_scene("murky", glass(V3::new(5.0, 5.0, 5.0)), 2.0, cam, vec![], sky, Vec3::ZERO);
    let (a, _) = render_both(&clear, &opts(&clear, 2));
    let (b, _) = render_both(&murky, &opts(&murky, 2));
    assert!(a.bits_equal(&b), "σ must not touch the eye ray or the air beyond");
    let p = a.get(MID, MID);
    assert!((p[0] as f64 - 0.96 * 0.5).abs() < 1e-6, "{p:?}");
}
