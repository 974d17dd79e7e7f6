//! Per image, on real scenes: every scene in `scenes/` (160×120) and the
//! small SPD files (sizes 1–2, 64×64) render bit-identically with both
//! engines, at 1, 2 and 3 threads; the same render twice gives the same bits.

mod common;

use wavetrace::render::Traversal;
use wavetrace::{render, Engine, RenderOptions, Scene};

fn check(scene: &Scene, w: u32, h: u32, label: &str) {
    let mut o = RenderOptions::for_scene(scene);
    o.width = w;
    o.height = h;
    o.threads = 1;
    let reference = render(scene, &o, Engine::Recursive);
    assert!(reference.counts.primary == (w * h) as u64);
    // A bit-identical pair of black images would prove nothing.
    let lit = reference.image.pixels.iter().filter(|p| p.iter().any(|&c| c > 0.0)).count();
    assert!(lit > 0, "{label}: the reference image is entirely black");
    // Thread counts, tile sizes and traversal modes (packets, single rays
    // through the 8-wide BVH, and the automatic choice) all give the same bits.
    for threads in [1, 2, 3] {
        o.threads = threads;
        o.tile = if threads == 3 { 17 } else { 32 };
        o.traversal = [Traversal::Packet, Traversal::Ray, Traversal::Auto][threads - 1];
        let wf = render(scene, &o, Engine::Wavefront);
        let what = format!("{label} at {threads} threads ({:?} traversal)", o.traversal);
        common::assert_same_image(&reference.image, &wf.image, &what);
        assert_eq!(reference.counts, wf.counts, "{label}: ray counts at {threads} threads");
    }
    let again = render(scene, &o, Engine::Wavefront);
    assert!(again.image.bits_equal(&reference.image), "{label}: a second render differs");
}

#[test]
fn every_scene_in_scenes_dir_is_bit_identical_in_both_engines() {
    let mut n = 0;
    for p in common::files_in("scenes", |f| f.ends_with(".toml") || f.ends_with(".nff")) {
        check(&common::load_scene(&p), 160, 120, &p.display().to_string());
        n += 1;
    }
    assert!(n >= 8, "expected the lecture's scenes, found {n}");
}

#[test]
fn small_spd_files_are_bit_identical_in_both_engines() {
    let mut n = 0;
    for p in common::files_in("data/spd", |f| f.ends_with("_s1.nff") || f.ends_with("_s2.nff")) {
        let name = p.file_name().unwrap().to_string_lossy().to_string();
        check(&common::load_scene(&p), 64, 64, &name);
        n += 1;
    }
    assert!(n >= 20, "expected sizes 1 and 2 of every SPD scene, found {n}");
}

#[test]
fn spp4_and_crops_match_between_engines_and_assemble_to_the_full_frame() {
    let scene = common::load_scene("scenes/whitted1980.toml");
    let mut o = RenderOptions::for_scene(&scene);
    o.width = 64;
    o.height = 48;
    o.spp = 4;
    o.seed = 3;
    let full = render(&scene, &o, Engine::Wavefront);
    assert!(full.image.bits_equal(&render(&scene, &o, Engine::Recursive).image));
    // Four crops of uneven sizes tile the frame.
    let mut assembled = wavetrace::frame::film::Image::new(64, 48);
    for (x0, y0, x1, y1) in [(0, 0, 37, 20), (37, 0, 64, 20), (0, 20, 11, 48), (11, 20, 64, 48)] {
        o.crop = Some(wavetrace::Crop { x0, y0, x1, y1 });
        for engine in [Engine::Wavefront, Engine::Recursive] {
            let part = render(&scene, &o, engine);
            assert_eq!((part.image.width, part.image.height), (x1 - x0, y1 - y0));
            for y in 0..part.image.height {
                for x in 0..part.image.width {
                    assembled.set(x0 + x, y0 + y, wavetrace::math::vec::Vec3::from_array(part.image.get(x, y)));
                }
            }
        }
    }
    assert!(assembled.bits_equal(&full.image), "crops do not assemble into the full frame");
}
