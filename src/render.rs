//! The engine dispatch: render a scene with either engine. It sits above
//! both engines; the options they share live in [`crate::options`]
//! (re-exported here).

use crate::film::Image;
pub use crate::options::{Accel, Control, Crop, Engine, RenderOptions, Traversal};
use crate::scene::Scene;
use crate::stats::RayCounts;

/// An image and what it took.
#[derive(Clone, Debug)]
pub struct RenderResult {
    pub image: Image,
    pub counts: RayCounts,
    /// Render time, excluding the BVH build.
    pub seconds: f64,
    /// BVH build time (0 when an earlier render of the scene built it).
    pub build_seconds: f64,
    /// The wavefront engine's kernel statistics.
    pub wave: Option<crate::wavefront::WaveStats>,
    /// The wavefront engine's stage timeline, when `opts.trace` was set.
    pub trace: Vec<crate::wavefront::profile::TraceEvent>,
}

/// Render with the chosen engine on a rayon pool of `opts.threads` threads.
pub fn render(scene: &Scene, opts: &RenderOptions, engine: Engine) -> RenderResult {
    let pool = rayon::ThreadPoolBuilder::new().num_threads(opts.threads).build().expect("thread pool");
    let build_start = std::time::Instant::now();
    let built = scene.bvh.get().is_none();
    pool.install(|| scene.accel(opts.accel));
    let build_seconds = if built && opts.accel == Accel::Bvh { build_start.elapsed().as_secs_f64() } else { 0.0 };
    let start = std::time::Instant::now();
    let (image, counts, wave, trace) = pool.install(|| match engine {
        Engine::Recursive => {
            let (i, c) = crate::reference::render(scene, opts);
            (i, c, None, Vec::new())
        }
        Engine::Wavefront => {
            let (i, c, w, t) = crate::wavefront::render_with_stats(scene, opts);
            (i, c, Some(w), t)
        }
    });
    RenderResult { image, counts, seconds: start.elapsed().as_secs_f64(), build_seconds, wave, trace }
}
