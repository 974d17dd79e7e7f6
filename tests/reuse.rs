//! Fixed costs: a render on the kept thread pool reuses each worker's queues
//! (no fresh allocation, hence no fresh pages, per frame or per tile).
//! One test in its own binary, so no other render runs beside it.

use wavetrace::render::{render, Engine, RenderOptions};
use wavetrace::scene::Scene;
use wavetrace::wavefront::workspaces_made;

#[test]
fn workers_allocate_their_queues_once() {
    let path = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("data/spd/balls_s1.nff");
    let scene = Scene::load(&path).expect("balls_s1 loads");
    // Tile 8 on 64 × 64: eight bands, many more jobs than threads.
    let opts = RenderOptions { threads: 1, tile: 8, ..RenderOptions::at_size(64, 64) };
    let first = render(&scene, &opts, Engine::Wavefront);
    let made = workspaces_made();
    assert_eq!(made, 1, "one worker, one workspace for all its bands");
    for _ in 0..3 {
        let again = render(&scene, &opts, Engine::Wavefront);
        assert_eq!(again.image.pixels, first.image.pixels);
    }
    assert_eq!(workspaces_made(), made, "later frames reuse the workspace");
    // Other queue bounds (a larger tile) get a workspace of their own.
    render(&scene, &RenderOptions { tile: 16, ..opts.clone() }, Engine::Wavefront);
    assert_eq!(workspaces_made(), made + 1);

    // Two workers: at most one workspace each, however many frames and bands.
    let two = RenderOptions { threads: 2, ..opts };
    let before = workspaces_made();
    for _ in 0..5 {
        assert_eq!(render(&scene, &two, Engine::Wavefront).image.pixels, first.image.pixels);
    }
    let n = workspaces_made() - before;
    assert!((1..=2).contains(&n), "two workers made {n} workspaces over five frames");
}
