//! Parse NFF; when it loads, render 8×8 with both engines (the wavefront
//! engine in packets and in single rays) and require bit-identical images,
//! equal ray counts and finite pixels.
//!
//! The whole input is the NFF text (so SPD files are seeds as they are);
//! its last byte also picks `max_depth = 1 + last % 6`.
#![no_main]

use libfuzzer_sys::fuzz_target;
use std::path::Path;
use wavetrace::render::Traversal;
use wavetrace::scene::nff;
use wavetrace::{render, Engine, RenderOptions};

fuzz_target!(|data: &[u8]| {
    let Some(&last) = data.last() else { return };
    let text = String::from_utf8_lossy(data);
    let Ok(scene) = nff::parse(&text, Path::new("fuzz.nff")) else { return };
    let mut opts = RenderOptions::for_scene(&scene);
    opts.width = 8;
    opts.height = 8;
    opts.threads = 1;
    opts.max_depth = 1 + (last % 6) as u32;
    let r = render(&scene, &opts, Engine::Recursive);
    // Packets, and single rays through the 8-wide BVH.
    for traversal in [Traversal::Packet, Traversal::Ray] {
        opts.traversal = traversal;
        let w = render(&scene, &opts, Engine::Wavefront);
        assert_eq!(r.counts, w.counts, "ray counts differ ({traversal:?})");
        assert!(r.image.bits_equal(&w.image), "images differ ({traversal:?}) at {:?}", r.image.diff_pixels(&w.image));
        assert_eq!(w.image.first_non_finite(), None, "non-finite pixel (wavefront, {traversal:?})");
    }
    assert_eq!(r.image.first_non_finite(), None, "non-finite pixel (recursive)");
});
