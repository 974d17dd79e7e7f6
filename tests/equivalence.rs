//! Per image: the wavefront engine renders exactly the reference's image,
//! bit for bit (`to_bits` of every channel), with the same ray counts.

use std::collections::BTreeSet;
use wavetrace::geometry::Ray;
use wavetrace::geometry::Kind;
use wavetrace::randscene::random_scene;
use wavetrace::render::Traversal;
use wavetrace::stats::RayKind;
use wavetrace::{render, Engine, RenderOptions, Scene};

/// Render with both engines and demand identical bits and counts; on failure
/// write a diff image and name the first differing pixel.
fn assert_identical(scene: &Scene, opts: &RenderOptions, label: &str) {
    let a = render(scene, opts, Engine::Recursive);
    let b = render(scene, opts, Engine::Wavefront);
    let diffs = a.image.diff_pixels(&b.image);
    if !diffs.is_empty() {
        let (x, y) = diffs[0];
        let mut diff = wavetrace::film::Image::new(a.image.width, a.image.height);
        for &(dx, dy) in &diffs {
            diff.set(dx, dy, wavetrace::vec::Vec3::ONE);
        }
        let path = std::env::temp_dir().join(format!("wavetrace-diff-{}.pfm", label.replace(['/', ' '], "_")));
        let _ = wavetrace::output::write_image(&diff, &path, &Default::default());
        panic!(
            "{label}: {} pixels differ; first at ({x}, {y}): reference {:?} {:x?}, wavefront {:?} {:x?}; diff image {}",
            diffs.len(),
            a.image.get(x, y),
            a.image.get(x, y).map(f32::to_bits),
            b.image.get(x, y),
            b.image.get(x, y).map(f32::to_bits),
            path.display()
        );
    }
    assert_eq!(a.counts, b.counts, "{label}: ray counts differ");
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
            if scene.material_of(i as u32).is_dielectric() && wavetrace::vec::dot(d, d) < s.radius2 {
                cov.camera_in_glass += 1;
            }
        }
    }
    let cam = wavetrace::camera::PrimaryRays::new(scene.camera.frame(), opts.width, opts.height, 1, 0);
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
