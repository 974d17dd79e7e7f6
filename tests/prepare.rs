//! A worker's queues are made ready before a render's clock starts
//! (`wavefront::prepare_worker`, which `render` runs on every pool thread
//! and reports as `seconds.prepare`): the timed frame then makes no
//! workspace of its own. One test in its own binary (the workspace count
//! is global).

use wavetrace::render::RenderOptions;
use wavetrace::scene::Scene;
use wavetrace::wavefront::{prepare_worker, render_with_stats, workspaces_made};

#[test]
fn a_prepared_worker_renders_without_making_a_workspace() {
    let path = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("data/spd/balls_s1.nff");
    let scene = Scene::load(&path).expect("balls_s1 loads");
    let opts = RenderOptions { threads: 1, tile: 8, ..RenderOptions::at_size(64, 64) };
    let pool = rayon::ThreadPoolBuilder::new().num_threads(1).build().expect("a pool");
    pool.install(|| {
        let before = workspaces_made();
        prepare_worker(&scene, &opts);
        assert_eq!(workspaces_made(), before + 1, "preparing a new thread makes its workspace");
        let (first, ..) = render_with_stats(&scene, &opts);
        assert_eq!(workspaces_made(), before + 1, "the frame uses the prepared workspace");
        // Preparing again for the same bounds does nothing.
        prepare_worker(&scene, &opts);
        let (again, ..) = render_with_stats(&scene, &opts);
        assert_eq!(workspaces_made(), before + 1);
        assert_eq!(again.pixels, first.pixels);
        // Other bounds (a larger tile) were not prepared: that frame makes its own.
        render_with_stats(&scene, &RenderOptions { tile: 16, ..opts.clone() });
        assert_eq!(workspaces_made(), before + 2);
    });
}
