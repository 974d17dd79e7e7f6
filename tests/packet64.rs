//! Per ray: the large packets (`wavefront::packet64`) return exactly the
//! reference's answer, `(primitive, t, u, v)` bit for bit for closest hits
//! and the same blocked / unblocked for any hits, on coherent packets (an
//! 8 × 8 pixel block of the camera: one origin, inactive lanes elsewhere),
//! shadow-like packets (points towards one light), incoherent ones (random
//! origins and directions), packets with
//! zero and −0 direction components, and partly active ones; and per image,
//! `--traversal packet64` renders every scene of `scenes/` and the SPD set
//! bit for bit as the reference does, with the same ray counts.

mod common;

use common::randscene::{random_scene, Rng};
use wavetrace::geometry::Ray;
use wavetrace::geometry::RayHit8;
use wavetrace::math::lanes::{mask_lane, F8, I8, LANES};
use wavetrace::math::vec::{normalize, Vec3, V3};
use wavetrace::reference::Traverser;
use wavetrace::render::{Engine, RenderOptions, Traversal};
use wavetrace::transport::camera::PrimaryRays;
use wavetrace::wavefront::packet64::{Traverser64, GROUPS, PACKET};
use wavetrace::wavefront::traverse::TraversalCounters;
use wavetrace::Scene;

/// A ray to test: origin, direction, `t_max`, active.
type TestRay = (Vec3, Vec3, f32, bool);

fn root() -> std::path::PathBuf {
    std::path::PathBuf::from(env!("CARGO_MANIFEST_DIR"))
}

fn comp(v: Vec3, a: usize) -> f32 {
    v.to_array()[a]
}

/// Check up to 64 rays (scalar `o`, `d`, `t_max`, `active`) against the reference.
fn check(scene: &Scene, rays: &[TestRay], what: &str) -> usize {
    let tr = Traverser::new(scene);
    let t64 = Traverser64::with_accel(scene, wavetrace::render::Accel::Bvh);
    let n = rays.len().div_ceil(LANES);
    assert!(n <= GROUPS);
    let mut r = Vec::new();
    let (mut t_max, mut act) = (Vec::new(), Vec::new());
    for g in 0..n {
        let lane =
            |k: usize| rays.get(g * LANES + k).copied().unwrap_or((Vec3::ZERO, V3::new(0.0, 0.0, 1.0), 1.0, false));
        let f = |sel: &dyn Fn(&TestRay) -> f32| F8::from(std::array::from_fn::<f32, LANES, _>(|k| sel(&lane(k))));
        let o = V3::new(f(&|x| comp(x.0, 0)), f(&|x| comp(x.0, 1)), f(&|x| comp(x.0, 2)));
        let d = V3::new(f(&|x| comp(x.1, 0)), f(&|x| comp(x.1, 1)), f(&|x| comp(x.1, 2)));
        r.push(Ray::new(o, d));
        t_max.push(f(&|x| x.2));
        act.push(f(&|x| if x.3 { f32::from_bits(u32::MAX) } else { 0.0 }));
    }
    let mut ctr = TraversalCounters::default();
    // Not a miss: a stale record that intersect64 must overwrite.
    let miss = RayHit8 { t: F8::ZERO, u: F8::ZERO, v: F8::ZERO, prim: I8::splat(0) };
    let mut best = vec![miss; n];
    t64.intersect64(&r, &t_max, &act, &mut best, &mut ctr);
    let mut blocked = vec![F8::ZERO; n];
    t64.occluded64(&r, &t_max, &act, &mut blocked, &mut ctr);
    // The cached form, whatever primitive it tests first: none, a blocker of
    // one of these rays, an arbitrary one, one out of range.
    let nearest: Vec<Option<u32>> =
        rays.iter().map(|&(o, d, tm, a)| if a { tr.intersect1(o, d, tm).hit() } else { None }).collect();
    let count = scene.prims.len() as u32;
    let arbitrary = (rays.len() as u32 * 7919) % count.max(1);
    for first in [u32::MAX, nearest.iter().flatten().copied().next().unwrap_or(0), arbitrary, count] {
        let mut cached = vec![F8::ZERO; n];
        let mut last = first;
        t64.occluded64_cached(&r, &t_max, &act, &mut cached, &mut last, &mut ctr);
        for (i, &(o, d, tm, a)) in rays.iter().enumerate() {
            let (g, k) = (i / LANES, i % LANES);
            if a {
                assert_eq!(
                    mask_lane(cached[g], k),
                    tr.occluded1(o, d, tm),
                    "{what}: ray {i} o={o:?} d={d:?} t_max={tm}: any hit, first testing {first}, differs"
                );
            }
        }
        // What it keeps for the next packet is none, or a primitive that blocks one of these rays.
        if last != u32::MAX {
            let prim = &scene.prims[last as usize];
            let blocks = |&(o, d, tm, a): &TestRay| a && prim.intersect::<f32>(&Ray::new(o, d), tm).mask;
            assert!(rays.iter().any(blocks), "{what}: kept {last}, which blocks none of the packet's rays");
        }
    }
    let mut hits = 0;
    for (i, &(o, d, tm, a)) in rays.iter().enumerate() {
        if !a {
            continue;
        }
        let (g, k) = (i / LANES, i % LANES);
        let want = tr.intersect1(o, d, tm);
        let b = &best[g];
        let got_prim = b.prim.to_array()[k];
        let (t, u, v) = (b.t.to_array()[k], b.u.to_array()[k], b.v.to_array()[k]);
        match want.hit().map(|_| want) {
            None => {
                assert_eq!(got_prim, -1, "{what}: ray {i} o={o:?} d={d:?}: reference misses, packet64 hits {got_prim}")
            }
            Some(h) => {
                hits += 1;
                assert!(
                    got_prim == h.prim
                        && t.to_bits() == h.t.to_bits()
                        && u.to_bits() == h.u.to_bits()
                        && v.to_bits() == h.v.to_bits(),
                    "{what}: ray {i} o={o:?} d={d:?}: reference {h:?}, packet64 prim {got_prim} t {t} u {u} v {v}"
                )
            }
        }
        assert_eq!(
            mask_lane(blocked[g], k),
            tr.occluded1(o, d, tm),
            "{what}: ray {i} o={o:?} d={d:?} t_max={tm}: any hit differs"
        );
    }
    hits
}

fn scenes() -> Vec<(String, Scene)> {
    let mut v = Vec::new();
    for name in ["teapot_s12", "gears_s4", "mount_s6", "balls_s3", "tetra_s6"] {
        let p = root().join(format!("data/spd/{name}.nff"));
        v.push((name.to_string(), Scene::load(&p).expect("spd scene")));
    }
    for name in ["dragon.toml", "cornell.toml", "whitted1980.toml"] {
        v.push((name.to_string(), Scene::load(&root().join("scenes").join(name)).expect("scene")));
    }
    for seed in 0..6 {
        v.push((format!("random {seed}"), random_scene(seed, 64, 48)));
    }
    v
}

#[test]
fn packet64_matches_the_reference_ray_for_ray() {
    let mut rng = Rng::new(64);
    let mut total_hits = 0;
    let mut total = 0;
    for (name, scene) in scenes() {
        let (w, h) = (96u32, 72u32);
        let cam = PrimaryRays::new(scene.camera.frame(), w, h, 1, 0);
        let lights: Vec<Vec3> = scene.lights.iter().map(|l| l.position).collect();
        let s = scene.scene_scale;
        let tr = Traverser::new(&scene);
        // Coherent: 8 x 8 pixel blocks; shadow-like: their hits towards a light.
        for by in (0..h).step_by(8) {
            for bx in (0..w).step_by(8) {
                let mut prim = Vec::new();
                let mut shadow = Vec::new();
                for y in by..by + 8 {
                    for x in bx..bx + 8 {
                        let (o, d) = cam.ray(x, y, 0);
                        let active = rng.f() < 0.95;
                        // Inactive lanes elsewhere: the eye rays' shared
                        // origin is that of the active ones only.
                        let o_lane = if active { o } else { o + V3::new(1.0, -2.0, 3.0).scale(s) };
                        prim.push((o_lane, d, f32::INFINITY, active));
                        if let (Some(hit), Some(&l)) = (
                            tr.intersect1(o, d, f32::INFINITY).hit().map(|_| tr.intersect1(o, d, f32::INFINITY)),
                            lights.first(),
                        ) {
                            let p = o + d.scale(hit.t);
                            let v = l - p;
                            let dist = (v.x * v.x + v.y * v.y + v.z * v.z).sqrt();
                            let dl = normalize(v);
                            shadow.push((p + dl.scale(1e-4 * s), dl, dist * (1.0 - 1e-4), true));
                        }
                    }
                }
                total_hits += check(&scene, &prim, &format!("{name} primary block {bx},{by}"));
                total += prim.len();
                for c in shadow.chunks(PACKET) {
                    check(&scene, c, &format!("{name} shadow block {bx},{by}"));
                    total += c.len();
                }
            }
        }
        // Incoherent packets, and ones with zero / -0 direction components.
        let b = (0..scene.prims.len()).filter_map(|i| scene.prims[i].bounds()).reduce(|a, b| a.union(&b));
        let Some(b) = b else { continue };
        for p in 0..40 {
            let n = 1 + rng.below(PACKET as u32) as usize;
            let mut rays = Vec::new();
            let o0 = V3::new(rng.range(b.min.x, b.max.x), rng.range(b.min.y, b.max.y), rng.range(b.min.z, b.max.z));
            let d0 = rng.unit();
            for _ in 0..n {
                let (o, mut d) = if p % 2 == 0 {
                    (
                        V3::new(rng.range(b.min.x, b.max.x), rng.range(b.min.y, b.max.y), rng.range(b.min.z, b.max.z)),
                        rng.unit(),
                    )
                } else {
                    (o0, normalize(d0 + rng.unit().scale(0.05)))
                };
                if p % 4 == 1 {
                    let a = rng.below(3) as usize;
                    let z = if rng.f() < 0.5 { 0.0 } else { -0.0 };
                    let mut c = d.to_array();
                    c[a] = z;
                    d = normalize(V3::new(c[0], c[1], c[2]));
                }
                let tm = if rng.f() < 0.5 { f32::INFINITY } else { rng.range(0.0, 2.0) * s };
                rays.push((o, d, tm, rng.f() < 0.9));
            }
            check(&scene, &rays, &format!("{name} random packet {p}"));
            total += n;
        }
    }
    eprintln!("{total} rays, {total_hits} primary hits");
    assert!(total_hits > 10_000, "the coherent packets hit too little to test anything: {total_hits}");
}

#[test]
fn packet64_images_are_the_reference_images() {
    for (name, scene) in scenes() {
        let mut opts = RenderOptions::at_size(67, 45);
        opts.threads = 2;
        opts.tile = 16;
        let reference = wavetrace::render(&scene, &opts, Engine::Recursive);
        for traversal in [Traversal::Packet64, Traversal::Auto] {
            opts.traversal = traversal;
            let got = wavetrace::render(&scene, &opts, Engine::Wavefront);
            assert!(got.image.diff_pixels(&reference.image).is_empty(), "{name} {traversal:?}: image differs");
            assert_eq!(got.counts, reference.counts, "{name} {traversal:?}: ray counts differ");
        }
    }
}
