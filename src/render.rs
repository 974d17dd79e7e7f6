//! The engine dispatch: render a scene with either engine. It sits above
//! both engines; the options they share live in [`crate::frame::options`]
//! (re-exported here).

use crate::frame::film::Image;
pub use crate::frame::options::{Accel, Control, Crop, Engine, OptionsError, RenderOptions, Traversal};
use crate::frame::stats::RayCounts;
use crate::scene::Scene;
use std::sync::{Arc, Mutex};

/// An image and what it took.
#[derive(Clone, Debug)]
pub struct RenderResult {
    pub image: Image,
    pub counts: RayCounts,
    /// Render time, excluding the BVH build.
    pub seconds: f64,
    /// BVH build time (0 when an earlier render of the scene built it).
    pub build_seconds: f64,
    /// Seconds the pool threads took to make their queues ready before the
    /// render's clock started ([`crate::wavefront::prepare_worker`]; 0 for
    /// the reference, and near 0 when they were ready from an earlier render).
    pub prepare_seconds: f64,
    /// The wavefront engine's kernel statistics.
    pub wave: Option<crate::wavefront::WaveStats>,
    /// The wavefront engine's stage timeline, when `opts.trace` was set.
    pub trace: Vec<crate::wavefront::profile::TraceEvent>,
}

/// The rayon pool of `threads` threads (0: rayon's default), built on first
/// use and kept: later renders start no threads, and the wavefront engine's
/// workers keep their queues from render to render (no fresh pages per frame).
pub fn thread_pool(threads: usize) -> Arc<rayon::ThreadPool> {
    static POOLS: Mutex<Vec<(usize, Arc<rayon::ThreadPool>)>> = Mutex::new(Vec::new());
    let mut pools = POOLS.lock().unwrap_or_else(|e| e.into_inner());
    if let Some((_, p)) = pools.iter().find(|(n, _)| *n == threads) {
        return p.clone();
    }
    let mut builder = rayon::ThreadPoolBuilder::new().num_threads(threads);
    // Each worker's malloc arena is grown once here, outside any frame
    // (src/memory.rs: a first tile otherwise spent 0.6–0.9 ms growing it).
    let cpus = affinity::allowed().filter(|c| threads > 1 && threads <= c.len());
    builder = builder.start_handler(move |i| {
        if let Some(cpus) = &cpus {
            affinity::pin(cpus[i]);
        }
        crate::memory::warm_thread_arena();
    });
    let p = Arc::new(builder.build().expect("thread pool"));
    pools.push((threads, p.clone()));
    p
}

/// Render with the chosen engine on a rayon pool of `opts.threads` threads,
/// after checking the options ([`RenderOptions::validate`]).
///
/// ```
/// use wavetrace::{Engine, RenderOptions, Scene};
/// let scene = Scene::load("scenes/spheres_mirror.toml".as_ref()).unwrap();
/// let mut opts = RenderOptions::for_scene(&scene);
/// opts.spp = 0;
/// assert!(wavetrace::try_render(&scene, &opts, Engine::Wavefront).is_err());
/// ```
pub fn try_render(scene: &Scene, opts: &RenderOptions, engine: Engine) -> Result<RenderResult, OptionsError> {
    opts.validate()?;
    Ok(render_checked(scene, opts, engine))
}

/// [`try_render`] for options known to be valid.
///
/// # Panics
/// When the options are not valid ([`RenderOptions::validate`]): no image
/// is rendered from options the engines cannot honour.
pub fn render(scene: &Scene, opts: &RenderOptions, engine: Engine) -> RenderResult {
    if let Err(e) = opts.validate() {
        panic!("invalid render options: {e}");
    }
    render_checked(scene, opts, engine)
}

fn render_checked(scene: &Scene, opts: &RenderOptions, engine: Engine) -> RenderResult {
    let pool = thread_pool(opts.threads);
    let build_start = std::time::Instant::now();
    let built = scene.bvh.get().is_none();
    pool.install(|| scene.accel(opts.accel));
    let build_seconds = if built && opts.accel == Accel::Bvh { build_start.elapsed().as_secs_f64() } else { 0.0 };
    // Each pool thread's queues are reserved and mapped once, outside any
    // frame (later renders with the same bounds find them ready).
    let prepare_start = std::time::Instant::now();
    if engine == Engine::Wavefront {
        pool.broadcast(|_| crate::wavefront::prepare_worker(scene, opts));
    }
    let prepare_seconds = prepare_start.elapsed().as_secs_f64();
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
    RenderResult { image, counts, seconds: start.elapsed().as_secs_f64(), build_seconds, prepare_seconds, wave, trace }
}

/// One pool worker per CPU. Unpinned, a worker woken for a frame was at
/// times put on its waker's CPU and started its first tile milliseconds
/// late (tetra_s6, a 10 ms frame on two threads: 3.7 ms in one run of six).
mod affinity {
    /// The CPUs this process may run on, in order (`None` where unknown).
    #[cfg(target_os = "linux")]
    pub fn allowed() -> Option<Vec<usize>> {
        // SAFETY: `set` is a plain bit set the call fills; 0 is this thread.
        let mut set: libc::cpu_set_t = unsafe { std::mem::zeroed() };
        let ok = unsafe { libc::sched_getaffinity(0, std::mem::size_of::<libc::cpu_set_t>(), &mut set) } == 0;
        // SAFETY: reading bits of the set filled above.
        ok.then(|| (0..libc::CPU_SETSIZE as usize).filter(|&c| unsafe { libc::CPU_ISSET(c, &set) }).collect())
    }

    /// Run the calling thread on `cpu` only (a failure leaves it unpinned).
    #[cfg(target_os = "linux")]
    pub fn pin(cpu: usize) {
        // SAFETY: as above; the set names one allowed CPU.
        unsafe {
            let mut set: libc::cpu_set_t = std::mem::zeroed();
            libc::CPU_SET(cpu, &mut set);
            libc::sched_setaffinity(0, std::mem::size_of::<libc::cpu_set_t>(), &set);
        }
    }

    #[cfg(not(target_os = "linux"))]
    pub fn allowed() -> Option<Vec<usize>> {
        None
    }

    #[cfg(not(target_os = "linux"))]
    pub fn pin(_cpu: usize) {}
}
