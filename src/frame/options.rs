//! What changes an image beyond the scene: the render options and the
//! choices among engines, acceleration structures and traversals. They live
//! in this low layer so that the engines, the scene and the dispatcher
//! ([`render`](mod@crate::render)) all import them from here, and no engine imports the
//! dispatcher.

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
    /// 64-ray packets for primary rays and their shadow rays; for secondary
    /// rays and their shadow rays, in small trees, a switch per 8-ray block
    /// (blocks of coherent directions gathered into packets of up to 64
    /// rays over the 8-wide BVH, the others one ray at a time), and in large
    /// ones (from [`crate::wavefront::BY_RAY_MIN_NODES`] binary nodes on)
    /// one ray at a time through the 8-wide BVH.
    #[default]
    Auto,
    /// Every queue in 8-ray packets over the binary BVH (hybrid: sparse
    /// packets finish ray by ray).
    Packet,
    /// Every queue one ray at a time, each visit testing eight child boxes.
    Ray,
    /// Every queue in packets of up to 64 rays over the 8-wide BVH, with a
    /// conservative interval cull per node ([`crate::wavefront::packet64`]).
    Packet64,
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
    /// Sort reflection and refraction queues by direction octant and origin
    /// Morton code (wavefront) instead of grouping them by octant only (the
    /// default: on six of the seven SPD scenes the Morton sort cost more
    /// than it saved, PERF.md §15).
    pub sort_rays: bool,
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
    /// The defaults at a `width × height` frame: one sample, depth 5, all
    /// cores, the BVH, automatic traversal. ([`crate::Scene`] gives its own
    /// resolution through `RenderOptions::for_scene`.)
    pub fn at_size(width: u32, height: u32) -> Self {
        RenderOptions {
            width,
            height,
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
            sort_rays: false,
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

/// Largest accepted image edge, in pixels.
pub const MAX_EDGE: u32 = 65_536;
/// Most samples per pixel.
pub const MAX_SPP: u32 = 1 << 16;
/// Deepest ray tree (the eye ray is depth 1).
pub const MAX_DEPTH: u32 = 64;
/// Most worker threads (0 means one per core).
pub const MAX_THREADS: usize = 1024;
/// Largest wavefront tile edge, in pixels.
pub const MAX_TILE: u32 = 4096;

/// Options that no render can honour, found by [`RenderOptions::validate`]
/// before anything is traced.
#[derive(Clone, Debug, PartialEq, Eq, thiserror::Error)]
#[error("{}{problem}", field.map(|f| format!("{f} ")).unwrap_or_default())]
pub struct OptionsError {
    /// The [`RenderOptions`] field at fault (`None` for the frame size, which is two).
    pub field: Option<&'static str>,
    /// What is wrong with it, and the accepted range.
    pub problem: String,
}

impl OptionsError {
    fn new(field: Option<&'static str>, problem: String) -> Self {
        OptionsError { field, problem }
    }
}

impl RenderOptions {
    /// Checks every option against what the engines can honour: edges 1 to
    /// [`MAX_EDGE`], spp 1 to [`MAX_SPP`], depth 1 to [`MAX_DEPTH`], threads
    /// up to [`MAX_THREADS`], tile 1 to [`MAX_TILE`], and a non-empty crop
    /// inside the frame.
    ///
    /// ```
    /// let mut o = wavetrace::RenderOptions::at_size(64, 48);
    /// assert!(o.validate().is_ok());
    /// o.spp = 0;
    /// assert_eq!(o.validate().unwrap_err().to_string(), "spp 0 is out of range: use 1 to 65536");
    /// ```
    pub fn validate(&self) -> Result<(), OptionsError> {
        let (w, h) = (self.width, self.height);
        if w == 0 || h == 0 || w > MAX_EDGE || h > MAX_EDGE {
            return Err(OptionsError::new(
                None,
                format!("image size {w}x{h} is out of range: each edge must be 1 to {MAX_EDGE}"),
            ));
        }
        if self.spp == 0 || self.spp > MAX_SPP {
            return Err(OptionsError::new(Some("spp"), format!("{} is out of range: use 1 to {MAX_SPP}", self.spp)));
        }
        if self.max_depth == 0 || self.max_depth > MAX_DEPTH {
            return Err(OptionsError::new(
                Some("max_depth"),
                format!("{} is out of range: use 1 to {MAX_DEPTH} (the eye ray is depth 1)", self.max_depth),
            ));
        }
        if self.threads > MAX_THREADS {
            return Err(OptionsError::new(
                Some("threads"),
                format!("{} is out of range: use 1 to {MAX_THREADS}, or 0 for all cores", self.threads),
            ));
        }
        if self.tile == 0 || self.tile > MAX_TILE {
            return Err(OptionsError::new(
                Some("tile"),
                format!("{} is out of range: use 1 to {MAX_TILE} (32 or more is normal)", self.tile),
            ));
        }
        if let Some(c) = self.crop {
            if c.x0 >= c.x1 || c.y0 >= c.y1 || c.x1 > w || c.y1 > h {
                return Err(OptionsError::new(
                    Some("crop"),
                    format!(
                        "{},{},{},{}: the window must be non-empty and inside the {w}x{h} frame (X1 and Y1 are exclusive)",
                        c.x0, c.y0, c.x1, c.y1
                    ),
                ));
            }
        }
        Ok(())
    }
}
