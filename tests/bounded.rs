//! Memory without bound (issue 11, item 1), in process: the wavefront
//! engine traces its waves in chunks of at most `wave_capacity` rays, depth
//! first; a tiny capacity gives the bits and ray counts of whole waves, and
//! the queues never hold more than the estimate `--max-memory` checks. (The
//! peak-RSS tests of child processes are in `tests/bounded_rss.rs`.)

mod common;

use std::path::Path;
use wavetrace::scene::Light;
use wavetrace::wavefront::QueueBounds;
use wavetrace::{render, Engine, RenderOptions, Scene};

fn load(name: &str) -> Scene {
    common::load_scene(format!("tests/deep/{name}"))
}

/// Random scenes, with 9 to 12 lights so that a small wave capacity also
/// splits the shade stage into several shadow stages.
fn many_light_scene(seed: u64) -> Scene {
    let mut s = common::randscene::random_scene(seed, 24, 18);
    let base = s.lights.clone();
    let mut k = 0;
    while s.lights.len() < 9 + seed as usize % 4 {
        let l = base[k % base.len()].clone();
        let shift = wavetrace::math::vec::V3::new(0.5 * k as f32, 0.25, -0.5);
        s.lights.push(Light { position: l.position + shift, ..l });
        k += 1;
    }
    s
}

/// Chunked waves (a tiny capacity, forced through `wave_capacity`) give
/// the bits and ray counts of whole waves, and of the reference.
#[test]
fn chunked_waves_give_the_same_bits_and_counts() {
    let mut cases: Vec<(String, Scene, RenderOptions)> = Vec::new();
    let s = load("nested.toml");
    let mut o = RenderOptions::for_scene(&s);
    (o.width, o.height, o.max_depth) = (16, 12, 12);
    cases.push(("nested depth 12".into(), s, o));
    let s = load("hot.toml");
    let mut o = RenderOptions::for_scene(&s);
    (o.max_depth, o.spp) = (9, 3);
    cases.push(("hot spp 3".into(), s, o));
    for seed in 0..6 {
        let s = many_light_scene(seed);
        let mut o = RenderOptions::for_scene(&s);
        o.max_depth = 6;
        cases.push((format!("random {seed}, {} lights", s.lights.len()), s, o));
    }
    for (label, scene, o) in &cases {
        let whole = render(scene, o, Engine::Wavefront);
        let reference = render(scene, o, Engine::Recursive);
        assert!(whole.image.bits_equal(&reference.image), "{label}: wavefront differs from the reference");
        assert_eq!(whole.counts, reference.counts, "{label}");
        for (cap, threads, tile) in [(1, 1, 32), (3, 2, 32), (8, 1, 5), (29, 2, 7), (200, 1, 32)] {
            let oc = RenderOptions { wave_capacity: cap, threads, tile, ..o.clone() };
            let r = render(scene, &oc, Engine::Wavefront);
            let l = format!("{label}, capacity {cap}, {threads} threads, tile {tile}");
            assert!(r.image.bits_equal(&whole.image), "{l}: {} pixels differ", r.image.diff_pixels(&whole.image).len());
            assert_eq!(r.counts, whole.counts, "{l}");
            let (wc, ww) = (r.wave.as_ref().unwrap(), whole.wave.as_ref().unwrap());
            if cap < 8 {
                assert!(wc.waves > ww.waves, "{l}: no more waves ({} vs {}): nothing was chunked", wc.waves, ww.waves);
            }
            if cap == 3 && scene.lights.len() > 8 {
                // 9 lights or more: 24 shadow rays per stage hold fewer than 3 rays' worth.
                assert!(wc.shadow.calls > wc.waves, "{l}: the shade stage was never split");
            }
        }
    }
}

/// The estimate that `--max-memory` checks counts the queues as the engine
/// reserves them: what a render holds never exceeds it, and at depth 24 it
/// is a few MiB per worker, not 2^24 rays.
#[test]
fn queue_memory_stays_within_the_estimate() {
    let nested = load("nested.toml");
    let many = many_light_scene(3);
    for (scene, depth, cap) in [(&nested, 24, 0), (&nested, 16, 100), (&nested, 5, 0), (&many, 6, 0), (&many, 6, 2)] {
        let mut o = RenderOptions::for_scene(scene);
        (o.max_depth, o.wave_capacity, o.threads) = (depth, cap, 1);
        let r = render(scene, &o, Engine::Wavefront);
        let held = r.wave.unwrap().queue_bytes;
        let bound = QueueBounds::new(&o, scene.lights.len()).worker_bytes();
        assert!(
            held <= bound,
            "depth {depth}, capacity {cap}: the queues held {held} bytes, the estimate says {bound}"
        );
        assert!(held * 4 >= bound, "depth {depth}, capacity {cap}: the estimate {bound} is far above the {held} held");
        if depth == 24 {
            assert!(bound < 24 << 20, "depth 24: {bound} bytes per worker");
        }
    }
}

/// `--max-memory` checks an estimate that grows with the depth's bounded
/// queues (about 12 MiB for one worker at depth 24, beside the program's own
/// 16 MiB and the encoder's buffers), not with 2^depth.
#[test]
fn max_memory_checks_the_bounded_queues() {
    let scene = Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/deep/nested.toml");
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("n.pfm");
    let run = |mib: &str| {
        std::process::Command::new(env!("CARGO_BIN_EXE_wavetrace"))
            .args(["render", scene.to_str().unwrap(), "--max-depth", "24", "--threads", "1", "--quiet"])
            .args(["--max-memory", mib, "-o", out.to_str().unwrap()])
            .output()
            .unwrap()
    };
    let refused = run("8");
    let err = String::from_utf8_lossy(&refused.stderr);
    assert_eq!(refused.status.code(), Some(2), "{err}");
    let mib: u64 = err
        .split("needs about ")
        .nth(1)
        .and_then(|r| r.split(' ').next())
        .and_then(|n| n.parse().ok())
        .unwrap_or_else(|| panic!("no estimate in: {err}"));
    assert!((16..64).contains(&mib) && err.contains("--max-depth"), "{err}");
    assert!(!out.exists());
    let accepted = run("64");
    assert!(accepted.status.success(), "{}", String::from_utf8_lossy(&accepted.stderr));
    assert!(out.is_file());
}
