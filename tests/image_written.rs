//! The wavefront engine does not zero its image before the tiles write it
//! (`wavefront::render_with_stats`): every pixel must be written by its tile,
//! rendered or, when the render is cancelled, zero. Here the allocator is
//! first handed back blocks full of NaN bits of the image's size, so that a
//! pixel no tile writes reads as garbage, not as a lucky zero; then the
//! image is compared bit for bit with the reference's, over tile sizes that
//! do and do not divide the window, crops, and one and two threads.

use std::sync::atomic::Ordering;
use std::sync::Arc;
use wavetrace::frame::options::{Control, Crop};
use wavetrace::render::{render, Engine, RenderOptions};
use wavetrace::scene::Scene;

/// Allocate blocks of about the image's size filled with a NaN pattern and
/// free them all, so that the image's allocation is likely to reuse one.
fn poison_heap(pixels: usize) {
    let blocks: Vec<Vec<[f32; 3]>> =
        (0..32).map(|k| vec![[f32::from_bits(0x7fc0_dead); 3]; pixels.saturating_sub(16) + k]).collect();
    std::hint::black_box(&blocks);
}

fn scene() -> Scene {
    let path = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("data/spd/balls_s1.nff");
    Scene::load(&path).expect("balls_s1 loads")
}

#[test]
fn every_pixel_is_written_by_its_tile() {
    let scene = scene();
    let windows = [
        (47, 33, None),
        (64, 64, None),
        (61, 40, Some(Crop { x0: 5, y0: 3, x1: 50, y1: 38 })),
        (30, 30, Some(Crop { x0: 29, y0: 0, x1: 30, y1: 30 })),
    ];
    for (w, h, crop) in windows {
        for tile in [1, 7, 16, 32, 64] {
            for threads in [1, 2] {
                let opts = RenderOptions { threads, tile, crop, ..RenderOptions::at_size(w, h) };
                let win = opts.window();
                let n = ((win.x1 - win.x0) * (win.y1 - win.y0)) as usize;
                let reference = render(&scene, &opts, Engine::Recursive);
                poison_heap(n);
                let wave = render(&scene, &opts, Engine::Wavefront);
                assert_eq!(wave.image.pixels.len(), n);
                let diff = reference.image.diff_pixels(&wave.image);
                assert!(
                    diff.is_empty(),
                    "{w}x{h} crop {crop:?} tile {tile} threads {threads}: {} pixels differ, first {:?}: {:?} vs {:?}",
                    diff.len(),
                    diff[0],
                    reference.image.get(diff[0].0, diff[0].1),
                    wave.image.get(diff[0].0, diff[0].1)
                );
            }
        }
    }
}

#[test]
fn a_cancelled_render_is_all_zeros() {
    let scene = scene();
    for (tile, threads) in [(7, 1), (32, 2)] {
        let control = Arc::new(Control::default());
        control.cancel.store(true, Ordering::Relaxed);
        let opts = RenderOptions { threads, tile, control: Some(control), ..RenderOptions::at_size(45, 38) };
        // A frame of the same size first, freed: the cancelled frame's image
        // likely reuses its block, whose pixels are not zero.
        let lit = render(&scene, &RenderOptions { control: None, ..opts.clone() }, Engine::Wavefront);
        assert!(lit.image.pixels.iter().any(|p| p[0] != 0.0));
        drop(lit);
        poison_heap(45 * 38);
        let image = render(&scene, &opts, Engine::Wavefront).image;
        assert_eq!(image.pixels.len(), 45 * 38);
        let bad = image.pixels.iter().position(|p| p.iter().any(|c| c.to_bits() != 0));
        assert_eq!(bad, None, "tile {tile}, threads {threads}: a cancelled tile left a pixel unwritten or not zero");
    }
}
