//! Per image: the wavefront engine renders exactly the reference's image,
//! bit for bit (`to_bits` of every channel), with the same ray counts.

mod common;

use common::randscene::random_scene;
use std::collections::BTreeSet;
use wavetrace::frame::stats::RayKind;
use wavetrace::geometry::Kind;
use wavetrace::geometry::Ray;
use wavetrace::render::Traversal;
use wavetrace::{render, Engine, RenderOptions, Scene};

/// Render with both engines and demand identical bits and counts; on failure
/// write a diff image and name the first differing pixel.
fn assert_identical(scene: &Scene, opts: &RenderOptions, label: &str) {
    common::assert_engines_agree(scene, opts, label);
}

#[derive(Default, Debug)]
struct Coverage {
    tir: u64,
    refraction_depth3: u64,
    ties: u64,
    camera_in_glass: u64,
    kinds: BTreeSet<Kind>,
}

/// What a scene exercises, found independently of both engines' render
/// paths: ray trees of the reference at a grid of pixels, and a brute-force
/// scan for exact ties among primary hits.
fn survey(scene: &Scene, opts: &RenderOptions, cov: &mut Coverage) {
    let f = scene.camera.from;
    for (i, p) in scene.prims.iter().enumerate() {
        if let wavetrace::geometry::Shape::Sphere(s) = p {
            let d = f - s.center;
            if scene.material_of(i as u32).is_dielectric() && wavetrace::math::vec::dot(d, d) < s.radius2 {
                cov.camera_in_glass += 1;
            }
        }
    }
    let cam = wavetrace::transport::camera::PrimaryRays::new(scene.camera.frame(), opts.width, opts.height, 1, 0);
    for y in (0..opts.height).step_by(3) {
        for x in (0..opts.width).step_by(3) {
            let (tree, _) = wavetrace::reference::ray_tree(scene, opts, x, y, None);
            for (i, n) in tree.nodes.iter().enumerate() {
                if n.kind == RayKind::Shadow {
                    continue;
                }
                if let Some(p) = n.prim {
                    cov.kinds.insert(scene.prims[p as usize].kind());
                    let m = scene.material_of(p);
                    let has_refr =
                        tree.nodes.iter().any(|c| c.parent == Some(i as u32) && c.kind == RayKind::Refraction);
                    if m.is_dielectric() && n.depth < opts.max_depth && !has_refr {
                        cov.tir += 1;
                    }
                }
                if n.kind == RayKind::Refraction && n.depth >= 3 {
                    cov.refraction_depth3 += 1;
                }
            }
            let (o, d) = cam.ray(x, y, 0);
            let ts: Vec<f32> = scene
                .prims
                .iter()
                .filter_map(|p| {
                    let h = p.intersect(&Ray::<f32>::new(o, d), f32::INFINITY);
                    h.mask.then_some(h.t)
                })
                .collect();
            if let Some(min) = ts.iter().copied().reduce(|a, b| if b < a { b } else { a }) {
                if ts.iter().filter(|&&t| t == min).count() > 1 {
                    cov.ties += 1;
                }
            }
        }
    }
}

#[test]
fn random_scenes_wavefront_equals_reference_at_every_thread_count_and_spp() {
    let mut cov = Coverage::default();
    for seed in 0..200u64 {
        let scene = random_scene(seed, 32, 24);
        let mut opts = RenderOptions::for_scene(&scene);
        opts.max_depth = 2 + (seed % 5) as u32;
        survey(&scene, &opts, &mut cov);
        for spp in [1, 4] {
            opts.spp = spp;
            opts.seed = seed;
            for threads in [1, 2, 3] {
                opts.threads = threads;
                opts.tile = [32, 8, 5][threads - 1];
                // Packets, single rays through the 8-wide BVH, packets in unsorted queues.
                opts.traversal = [Traversal::Packet, Traversal::Ray, Traversal::Packet][threads - 1];
                opts.reorder = threads != 3;
                let label = format!("random seed {seed} spp {spp} threads {threads} {:?}", opts.traversal);
                assert_identical(&scene, &opts, &label);
            }
        }
    }
    eprintln!("coverage: {cov:?}");
    assert!(cov.tir > 0, "no total internal reflection occurred");
    assert!(cov.refraction_depth3 > 0, "no refraction at depth >= 3");
    assert!(cov.ties > 0, "no exact-t tie occurred");
    assert!(cov.camera_in_glass > 0, "no camera inside glass");
    for k in Kind::ALL {
        assert!(cov.kinds.contains(&k), "no hit on a {}", k.name());
    }
}

/// The long sweep, outside the normal suite: 2000 more seeds at 64×48, spp 1
/// and 2, 2 threads. Run with
/// `cargo test --release --test equivalence -- --ignored` (a few minutes).
#[test]
#[ignore = "long sweep; run with --ignored"]
fn random_scenes_long_sweep_wavefront_equals_reference() {
    for seed in 1000..3000u64 {
        let scene = random_scene(seed, 64, 48);
        let mut opts = RenderOptions::for_scene(&scene);
        opts.max_depth = 1 + (seed % 7) as u32;
        opts.threads = 2;
        for spp in [1, 2] {
            opts.spp = spp;
            opts.seed = seed;
            opts.traversal = if spp == 1 { Traversal::Packet } else { Traversal::Ray };
            assert_identical(&scene, &opts, &format!("long sweep seed {seed} spp {spp} {:?}", opts.traversal));
        }
    }
}

// ------------------------------------------------------- targeted scenes
//
// A second generator, aimed at what random scenes almost never produce: the
// camera exactly in (as far as f32 allows) or within 1e-5·S of the plane of
// a grid of triangles or polygons, and rays along the generator lines of
// cones. Each scene is rendered by both engines in every traversal mode and
// by the reference with brute force, and all must agree bit for bit.

use common::randscene::{random_material, Rng};
use wavetrace::geometry::{Cone, Polygon, Shape, Sphere, Triangle};
use wavetrace::math::vec::{cross, normalize, V3};
use wavetrace::render::Accel;
use wavetrace::scene::{Light, SceneBuilder};

#[derive(Default, Debug)]
struct TargetedCoverage {
    camera_in_plane: u32,
    camera_near_plane: u32,
    camera_on_generator: u32,
    grazing_primary_hits: u32,
}

/// Scene `seed` of the targeted generator, and what it aims at.
fn targeted_scene(seed: u64, cov: &mut TargetedCoverage) -> Scene {
    let mut r = Rng::new(seed ^ 0x7A46E7);
    let mut b = SceneBuilder::new(format!("targeted-{seed}"));
    b.width = 9;
    b.height = 7;
    b.ambient = r.v3(0.0, 0.2);
    for _ in 0..1 + r.below(2) {
        b.lights.push(Light { position: r.v3(-8.0, 8.0), color: r.color(), falloff: wavetrace::scene::Falloff::None });
    }
    let mats: Vec<u32> = (0..4).map(|_| b.material(random_material(&mut r))).collect();
    let mat = |r: &mut Rng| mats[r.below(mats.len() as u32) as usize];
    let kind = seed % 3;
    let (from, at);
    if kind < 2 {
        // A grid of quads in a plane: axis-aligned (so the camera can sit in
        // it exactly) or tilted (within rounding).
        let axis_aligned = r.below(2) == 0;
        let (n, t, bt) = if axis_aligned {
            (V3::new(0.0, 1.0, 0.0), V3::new(1.0, 0.0, 0.0), V3::new(0.0, 0.0, 1.0))
        } else {
            let n = r.unit();
            let t = normalize(cross(n, r.unit()));
            (n, t, cross(n, t))
        };
        let c = if axis_aligned { V3::new(0.0, r.range(-2.0, 2.0).round(), 0.0) } else { r.v3(-2.0, 2.0) };
        let cells = 3 + r.below(4) as i32;
        let size = r.range(0.5, 1.5);
        let at_grid = |i: i32, j: i32| c + t.scale(i as f32 * size) + bt.scale(j as f32 * size);
        for i in -cells..cells {
            for j in -cells..cells {
                let (p00, p10, p01, p11) = (at_grid(i, j), at_grid(i + 1, j), at_grid(i, j + 1), at_grid(i + 1, j + 1));
                let m = mat(&mut r);
                if kind == 0 {
                    b.push(Shape::Triangle(Triangle::new(p00, p10, p11, None)), m);
                    b.push(Shape::Triangle(Triangle::new(p00, p11, p01, None)), m);
                } else {
                    b.push(Shape::Polygon(Polygon::new(vec![p00, p10, p11, p01])), m);
                }
            }
        }
        let s = 2.0 * cells as f32 * size * std::f32::consts::SQRT_2;
        let off = match r.below(3) {
            0 => {
                cov.camera_in_plane += 1;
                0.0
            }
            _ => {
                cov.camera_near_plane += 1;
                (if r.below(2) == 0 { -1.0 } else { 1.0 }) * 1e-5 * s * r.range(0.01, 1.0)
            }
        };
        from = c + t.scale(r.range(-3.0, 3.0) * s) + bt.scale(r.range(-3.0, 3.0) * s) + n.scale(off);
        at = c
            + t.scale(r.range(-0.3, 0.3) * s)
            + bt.scale(r.range(-0.3, 0.3) * s)
            + n.scale(if r.below(2) == 0 { 0.0 } else { r.range(-0.2, 0.2) });
    } else {
        // Cones, the camera on the extension of a generator line of the first.
        let mut first = None;
        for _ in 0..1 + r.below(4) {
            let base = r.v3(-2.0, 2.0);
            let axis = if r.below(2) == 0 { V3::new(0.0, 1.0, 0.0) } else { r.unit() };
            let r0 = if r.below(2) == 0 { 0.0 } else { r.range(0.2, 1.0) };
            let cone = Cone::new(base, r0, base + axis.scale(r.range(0.5, 2.5)), r.range(0.2, 1.0));
            first.get_or_insert(cone.clone());
            let m = mat(&mut r);
            b.push(Shape::Cone(cone), m);
        }
        let cone = first.expect("a cone");
        let u = normalize(cross(cone.axis, r.unit()));
        let g0 = cone.base + u.scale(cone.r0);
        let g1 = cone.apex + u.scale(cone.r1);
        let g = normalize(g1 - g0);
        from = g0 - g.scale(r.range(3.0, 10.0));
        at = if r.below(2) == 0 { g1 } else { cone.mid };
        cov.camera_on_generator += 1;
    }
    for _ in 0..2 {
        let m = mat(&mut r);
        b.push(Shape::Sphere(Sphere::new(r.v3(-6.0, 6.0), r.range(0.2, 1.5))), m);
    }
    b.camera.from = from;
    b.camera.at = at;
    b.camera.up = r.unit();
    b.camera.fov_deg = r.range(10.0, 60.0);
    b.build()
}

#[test]
fn targeted_scenes_camera_in_planes_and_on_cone_generators_every_mode_identical() {
    let mut cov = TargetedCoverage::default();
    for seed in 0..540u64 {
        let scene = targeted_scene(seed, &mut cov);
        let mut opts = RenderOptions::for_scene(&scene);
        opts.max_depth = 3;
        opts.threads = 1 + (seed % 2) as usize;
        opts.tile = 4;
        // Grazing primary hits on the grid, found by the reference's rays.
        let cam = wavetrace::transport::camera::PrimaryRays::new(scene.camera.frame(), opts.width, opts.height, 1, 0);
        let tr = wavetrace::reference::Traverser::new(&scene);
        for y in 0..opts.height {
            for x in 0..opts.width {
                let (o, d) = cam.ray(x, y, 0);
                let h = tr.intersect1(o, d, f32::INFINITY);
                if let Some(prim) = h.hit() {
                    let sp = scene.prims[prim as usize].surface_at(o, d, h.t, h.u, h.v);
                    cov.grazing_primary_hits += (wavetrace::math::vec::dot(sp.ng, d).abs() < 1e-2) as u32;
                }
            }
        }
        let reference = render(&scene, &opts, Engine::Recursive);
        for traversal in [Traversal::Auto, Traversal::Packet, Traversal::Ray, Traversal::Packet64] {
            opts.traversal = traversal;
            assert_identical(&scene, &opts, &format!("targeted seed {seed} {traversal:?}"));
        }
        opts.accel = Accel::None;
        let brute = render(&scene, &opts, Engine::Recursive);
        assert!(
            brute.image.diff_pixels(&reference.image).is_empty() && brute.counts == reference.counts,
            "targeted seed {seed}: the BVH's image differs from brute force's"
        );
        assert_identical(&scene, &opts, &format!("targeted seed {seed} brute force"));
    }
    eprintln!("targeted coverage: {cov:?}");
    assert!(cov.camera_in_plane >= 100, "{cov:?}");
    assert!(cov.camera_near_plane >= 100, "{cov:?}");
    assert!(cov.camera_on_generator >= 100, "{cov:?}");
    assert!(cov.grazing_primary_hits >= 100, "{cov:?}");
}

/// The orders a wavefront queue can be put in before traversal (ray queues
/// grouped by octant, the default; sorted by octant and Morton code,
/// `--sort-rays`; left as shaded, `--no-reorder`) change no bit and no ray
/// count, on scenes large enough for the engine to reorder at all.
#[test]
fn every_queue_order_gives_the_reference_image() {
    for path in ["data/spd/balls_s2.nff", "data/spd/gears_s2.nff"] {
        let scene = common::load_scene(path);
        let mut opts = RenderOptions::for_scene(&scene);
        (opts.width, opts.height, opts.max_depth) = (64, 64, 5);
        let reference = render(&scene, &opts, Engine::Recursive);
        for (reorder, sort_rays) in [(true, false), (true, true), (false, false)] {
            (opts.reorder, opts.sort_rays) = (reorder, sort_rays);
            let r = render(&scene, &opts, Engine::Wavefront);
            let label = format!("{path} reorder {reorder} sort_rays {sort_rays}");
            common::assert_same_image(&reference.image, &r.image, &label);
            assert_eq!(reference.counts, r.counts, "{label}");
        }
    }
}
