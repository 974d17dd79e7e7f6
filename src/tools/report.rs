//! What a render did and took, as structs ([`Stats`]), whose
//! serde serialization is the statistics JSON of docs/INTERFACE.md (the
//! `--stats` file and each element of `bench --json`'s `results`).
//!
//! ```
//! use wavetrace::{tools::report::Stats, Engine, RenderOptions, Scene};
//! let path = std::path::Path::new("scenes/spheres_mirror.toml");
//! let scene = Scene::load(path).unwrap();
//! let mut opts = RenderOptions::for_scene(&scene);
//! (opts.width, opts.height) = (32, 24);
//! let r = wavetrace::try_render(&scene, &opts, Engine::Wavefront).unwrap();
//! let s = Stats::new(path, Engine::Wavefront, &opts, 0.0, &r, &scene);
//! assert_eq!(s.rays.primary, 32 * 24);
//! assert_eq!(s.rays.total, r.counts.total());
//! let json = serde_json::to_value(&s).unwrap();
//! assert_eq!(json["rays"]["primary"], 768);
//! ```

use crate::frame::options::{Engine, RenderOptions};
use crate::frame::stats::RayCounts;
use crate::render::RenderResult;
use crate::scene::Scene;
use crate::wavefront::{KernelStats, WaveStats};
use serde::{Deserialize, Serialize, Serializer};
use std::path::Path;

/// What one render did and took: the statistics JSON of docs/INTERFACE.md.
/// `mrays_per_second = rays.total / seconds.render / 1e6`.
#[derive(Clone, Debug, Serialize)]
pub struct Stats {
    #[serde(serialize_with = "engine_name")]
    pub engine: Engine,
    /// The scene file as given.
    pub scene: String,
    /// The rendered window (the crop, or the full frame).
    pub width: u32,
    pub height: u32,
    pub spp: u32,
    pub max_depth: u32,
    /// Worker threads actually used (0 in the options is resolved to the pool's size).
    pub threads: usize,
    pub seconds: Seconds,
    pub rays: RayTotals,
    pub mrays_per_second: f64,
    /// The acceleration structure the render traversed.
    pub bvh: BvhSummary,
    /// The wavefront engine's kernel figures (absent for the recursive engine).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub wavefront: Option<WaveSummary>,
}

fn engine_name<S: Serializer>(e: &Engine, s: S) -> Result<S::Ok, S::Error> {
    s.serialize_str(e.name())
}

/// Wall-clock seconds of each stage of a command.
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
pub struct Seconds {
    pub load: f64,
    pub build: f64,
    pub render: f64,
    /// The workers' queues made ready before the render's clock started
    /// (`RenderResult::prepare_seconds`).
    pub prepare: f64,
}

/// [`RayCounts`] with their total.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
pub struct RayTotals {
    pub primary: u64,
    pub primary_hits: u64,
    pub shadow: u64,
    pub reflection: u64,
    pub refraction: u64,
    pub total: u64,
}

impl From<RayCounts> for RayTotals {
    fn from(c: RayCounts) -> Self {
        RayTotals {
            primary: c.primary,
            primary_hits: c.primary_hits,
            shadow: c.shadow,
            reflection: c.reflection,
            refraction: c.refraction,
            total: c.total(),
        }
    }
}

/// The binary BVH and its 8-wide collapse.
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
pub struct BvhSummary {
    pub nodes: usize,
    pub leaves: usize,
    pub depth: usize,
    /// Primitives outside the tree (planes), tested by every ray.
    pub unbounded: usize,
    pub build_seconds: f64,
    pub wide_nodes: usize,
    pub wide_depth: usize,
}

/// One traversal kernel of the wavefront engine, per call and per ray.
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
pub struct KernelSummary {
    pub kernel_calls: u64,
    pub rays: u64,
    pub mean_rays_per_call: f64,
    /// Rays over lane slots of the ray blocks processed.
    pub block_occupancy: f64,
    /// Lanes entering a node per packet node visit, over the lane width.
    pub traversal_lane_occupancy: f64,
    pub node_visits_per_ray: f64,
    pub packet_nodes_per_ray: f64,
    pub packet_prim_tests_per_ray: f64,
    pub single_ray_nodes_per_ray: f64,
    pub single_ray_prim_tests_per_ray: f64,
}

impl KernelSummary {
    pub fn new(s: &KernelStats) -> Self {
        let lanes = crate::math::lanes::LANES as f64;
        let per_ray = |n: u64| n as f64 / s.rays.max(1) as f64;
        KernelSummary {
            kernel_calls: s.calls,
            rays: s.rays,
            mean_rays_per_call: s.rays as f64 / (s.calls.max(1)) as f64,
            block_occupancy: s.rays as f64 / (s.blocks.max(1) as f64 * lanes),
            traversal_lane_occupancy: lane_occupancy(&[s]),
            node_visits_per_ray: per_ray(s.work.active_lanes),
            packet_nodes_per_ray: per_ray(s.work.nodes),
            packet_prim_tests_per_ray: per_ray(s.work.prims),
            single_ray_nodes_per_ray: per_ray(s.work.single_nodes),
            single_ray_prim_tests_per_ray: per_ray(s.work.single_prims),
        }
    }
}

/// Traversal lane occupancy of kernels together: lanes entering a node per
/// packet node visit, over the lane width.
pub fn lane_occupancy(kernels: &[&KernelStats]) -> f64 {
    let lanes: u64 = kernels.iter().map(|s| s.work.active_lanes).sum();
    let nodes: u64 = kernels.iter().map(|s| s.work.nodes).sum();
    lanes as f64 / (nodes.max(1) as f64 * crate::math::lanes::LANES as f64)
}

/// `packet` or `ray`: how each kind of queue was traversed.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize)]
pub struct TraversalModes {
    pub primary: &'static str,
    pub secondary: &'static str,
}

/// Mrays/s per ray kind, from each traversal kernel's own stage time.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct KindRates {
    pub primary: f64,
    pub reflection: f64,
    pub refraction: f64,
    pub shadow: f64,
}

/// The wavefront engine's kernel figures.
#[derive(Clone, Debug, Serialize)]
pub struct WaveSummary {
    pub primary: KernelSummary,
    pub reflection: KernelSummary,
    pub refraction: KernelSummary,
    pub shadow: KernelSummary,
    pub waves: u64,
    pub tiles: u64,
    pub queue_bytes_per_worker: u64,
    pub traversal: TraversalModes,
    /// Seconds per stage, summed over tiles and threads.
    pub stage_seconds: crate::wavefront::profile::StageSeconds,
    pub stage_seconds_total: f64,
    pub kernel_mrays_per_second: KindRates,
    /// Rays per ray-tree depth (index 0 = depth 1).
    pub rays_per_depth: Vec<u64>,
}

impl WaveSummary {
    pub fn new(w: &WaveStats) -> Self {
        let st = &w.stages;
        let per_kind = |rays: u64, secs: f64| if secs > 0.0 { rays as f64 / secs / 1e6 } else { 0.0 };
        WaveSummary {
            primary: KernelSummary::new(&w.primary),
            reflection: KernelSummary::new(&w.reflection),
            refraction: KernelSummary::new(&w.refraction),
            shadow: KernelSummary::new(&w.shadow),
            waves: w.waves,
            tiles: w.tiles,
            queue_bytes_per_worker: w.queue_bytes,
            traversal: TraversalModes { primary: w.primary_kernel, secondary: w.secondary_kernel },
            stage_seconds: *st,
            stage_seconds_total: st.total(),
            kernel_mrays_per_second: KindRates {
                primary: per_kind(w.primary.rays, st.intersect_primary),
                reflection: per_kind(w.reflection.rays, st.intersect_reflection),
                refraction: per_kind(w.refraction.rays, st.intersect_refraction),
                shadow: per_kind(w.shadow.rays, st.shadow),
            },
            rays_per_depth: w.rays_per_depth.clone(),
        }
    }
}

impl Stats {
    /// The statistics of render `r` of `scene` (loaded from `scene_path` in
    /// `load_seconds`) with options `opts` by `engine`.
    pub fn new(
        scene_path: &Path,
        engine: Engine,
        opts: &RenderOptions,
        load_seconds: f64,
        r: &RenderResult,
        scene: &Scene,
    ) -> Self {
        let threads = if opts.threads == 0 { rayon::current_num_threads() } else { opts.threads };
        let win = opts.window();
        // The structure this render traversed (no BVH is built for Accel::None).
        let bvh = scene.accel(opts.accel);
        let total = r.counts.total();
        Stats {
            engine,
            scene: scene_path.display().to_string(),
            width: win.x1 - win.x0,
            height: win.y1 - win.y0,
            spp: opts.spp,
            max_depth: opts.max_depth,
            threads,
            seconds: Seconds {
                load: load_seconds,
                build: r.build_seconds,
                render: r.seconds,
                prepare: r.prepare_seconds,
            },
            rays: r.counts.into(),
            mrays_per_second: total as f64 / r.seconds.max(1e-12) / 1e6,
            bvh: BvhSummary {
                nodes: bvh.nodes.len(),
                leaves: bvh.leaf_count(),
                depth: bvh.depth(),
                unbounded: bvh.unbounded.len(),
                build_seconds: bvh.build_seconds,
                wide_nodes: bvh.wide.nodes.len(),
                wide_depth: bvh.wide.depth,
            },
            wavefront: r.wave.as_ref().map(WaveSummary::new),
        }
    }
}
