//! Render options shared by the engines, and the engine dispatch.

use crate::film::Image;
use crate::scene::Scene;
use crate::stats::RayCounts;
use std::sync::atomic::{AtomicBool, AtomicU64, Ordering};
use std::sync::Arc;

/// Which engine renders.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default)]
pub enum Engine {
    #[default]
    Wavefront,
    Recursive,
}

impl Engine {
    pub fn name(self) -> &'static str {
        match self {
            Engine::Wavefront => "wavefront",
            Engine::Recursive => "recursive",
        }
    }
}

/// How rays find their hits.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default)]
pub enum Accel {
    /// The binned-SAH BVH.
    #[default]
    Bvh,
    /// Brute force over every primitive (to measure what the BVH buys).
    None,
}

/// How the wavefront engine traverses the BVH with the rays of a queue.
/// The image and ray counts are the same whichever is chosen.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default)]
pub enum Traversal {
    /// Packets for primary rays; for secondary and shadow rays packets in
    /// small trees and one ray at a time through the 8-wide BVH in large
    /// ones (from [`crate::wavefront::BY_RAY_MIN_NODES`] binary nodes on).
    #[default]
    Auto,
    /// Every queue in 8-ray packets over the binary BVH (hybrid: sparse
    /// packets finish ray by ray).
    Packet,
    /// Every queue one ray at a time, each visit testing eight child boxes.
    Ray,
}

/// A window of the full frame, in pixels, `x1`, `y1` exclusive.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Crop {
    pub x0: u32,
    pub y0: u32,
    pub x1: u32,
    pub y1: u32,
}

/// Everything that changes an image, beyond the scene.
#[derive(Clone, Debug)]
pub struct RenderOptions {
    /// Full-frame resolution.
    pub width: u32,
    pub height: u32,
    pub spp: u32,
    /// Ray tree depth cap, eye ray = 1 (WHITTED.md §2).
    pub max_depth: u32,
    /// Worker threads; 0 = all cores.
    pub threads: usize,
    pub seed: u64,
    pub crop: Option<Crop>,
    /// Wavefront tile edge in pixels (≥ 32 in normal use).
    pub tile: u32,
    /// Progress and cancellation shared with the caller (the CLI's progress
    /// bar and Ctrl-C handler); touched once per row or tile, never per ray.
    pub control: Option<Arc<Control>>,
    /// The acceleration structure both engines traverse.
    pub accel: Accel,
    /// Record a timeline of the wavefront engine's stages (Chrome trace).
    pub trace: bool,
    /// Sort secondary and shadow queues for coherent packets (wavefront).
    pub reorder: bool,
    /// Packets or single rays (wavefront).
    pub traversal: Traversal,
    /// Rays per wave chunk of the wavefront engine, 0 for
    /// [`crate::wavefront::WAVE_CAPACITY`]: it bounds the rays in flight
    /// (the image and ray counts are the same whatever it is).
    pub wave_capacity: usize,
}

/// Progress counter and cancel flag of a running render.
#[derive(Debug, Default)]
pub struct Control {
    pub pixels_done: AtomicU64,
    pub rays_done: AtomicU64,
    pub cancel: AtomicBool,
}

impl RenderOptions {
    pub fn for_scene(scene: &Scene) -> Self {
        RenderOptions {
            width: scene.width,
            height: scene.height,
            spp: 1,
            max_depth: 5,
            threads: 0,
            seed: 0,
            crop: None,
            tile: 32,
            control: None,
            accel: Accel::Bvh,
            trace: false,
            reorder: true,
            traversal: Traversal::Auto,
            wave_capacity: 0,
        }
    }
    #[inline]
    pub fn is_cancelled(&self) -> bool {
        self.control.as_ref().is_some_and(|c| c.cancel.load(Ordering::Relaxed))
    }
    #[inline]
    pub fn report_progress(&self, pixels: u64, rays: u64) {
        if let Some(c) = &self.control {
            c.pixels_done.fetch_add(pixels, Ordering::Relaxed);
            c.rays_done.fetch_add(rays, Ordering::Relaxed);
        }
    }
    /// The rendered window (the crop, or the full frame).
    pub fn window(&self) -> Crop {
        self.crop.unwrap_or(Crop { x0: 0, y0: 0, x1: self.width, y1: self.height })
    }
}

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
