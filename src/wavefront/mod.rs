//! The wavefront engine: no recursion. A tile's rays live in
//! structure-of-arrays queues ([`queues`]); each wave runs the stages once
//! over a whole queue:
//!
//! ```text
//! generate → intersect → shade ─┬─ misses, ambient ──────────────→ film
//!                               ├─ shadow queues → shadow (any hit) → film
//!                               └─ reflection + refraction queues → next wave
//! ```
//!
//! until the queues are empty or the depth cap is reached.
//!
//! **Bounded memory.** A ray tree grows as 2^depth, so a whole depth of a
//! tile need not fit in memory. Waves are therefore chunks of at most
//! `C` rays ([`WAVE_CAPACITY`], or `RenderOptions::wave_capacity`), taken
//! depth first: `levels[d]` holds the spawned, untraced rays of depth `d`,
//! and the next chunk always comes from the deepest non-empty level (eye
//! rays are generated `C` at a time once every level is empty). A level is
//! refilled only when every deeper one is empty, so it holds at most one
//! chunk's children: `C` reflection and `C` refraction rays. A worker thus
//! holds at most `(2·(max_depth − 1) + 4)·C` rays, whatever the depth,
//! samples and branching; the shade stage hands its shadow queues (one per
//! light) over every `8C / lights` rays, which bounds the shadow rays by
//! `max(8C, lights)`.
//! Every queue is reserved once at these bounds ([`QueueBounds`]), which the
//! CLI's memory estimate sums. At depth 5 a 32 × 32 tile's levels fit one
//! chunk each: the waves are those of an unbounded engine.
//!
//! Why its image is bit for bit the reference's: every value a ray carries is
//! computed by the same shared formula from the same inputs (the camera, the
//! per-primitive tests evaluated 8-wide over [`crate::math::lanes::Real`], the
//! shading formulas, `T_child = T ⊙ w`); the closest hit is the same whatever
//! the visiting order thanks to the tie rule of WHITTED.md §3; and the film
//! sums deposits as integers (§7), so the order in which waves deliver them
//! cannot change a bit. The engine imports nothing of [`crate::reference`].

pub mod generate;
pub mod intersect;
pub mod packet64;
pub mod profile;
pub mod queues;
pub mod reorder;
pub mod shade;
pub mod shadow;
pub mod traverse;

use crate::frame::film::{Image, PixelSum};
use crate::frame::options::{Crop, RenderOptions, Traversal};
use crate::frame::stats::{RayCounts, RayKind};
use crate::math::vec::Vec3;
use crate::scene::Scene;
use crate::transport::camera::PrimaryRays;
use crate::transport::raytree::{RayTree, TreeNode};
use profile::Stage;
use queues::{HitQueue, OcclusionQueue, RayQueue, ShadowQueue};
use rayon::prelude::*;
use serde::Serialize;
use std::mem::MaybeUninit;
use std::time::Instant;
use traverse::Traverser8;

/// A pixel of the image before its tile writes it.
type Unwritten = MaybeUninit<[f32; 3]>;

/// A rectangle of the full frame rendered as one unit.
#[derive(Clone, Copy, Debug)]
pub struct Tile {
    pub x0: u32,
    pub y0: u32,
    pub w: u32,
    pub h: u32,
}

/// Calls of a kernel and the rays it saw (for mean rays per call and lane occupancy).
#[derive(Clone, Copy, Debug, Default, Serialize)]
pub struct KernelStats {
    pub calls: u64,
    pub rays: u64,
    /// Lane blocks processed (`rays / (blocks · LANES)` is the lane occupancy).
    pub blocks: u64,
    /// Nodes visited and primitives tested, per packet.
    pub work: traverse::TraversalCounters,
    /// Lane blocks that [`intersect::Kernel::Switch`] found incoherent and
    /// traced ray by ray.
    pub switched_blocks: u64,
}

impl KernelStats {
    fn add(&mut self, o: &KernelStats) {
        self.calls += o.calls;
        self.rays += o.rays;
        self.blocks += o.blocks;
        self.switched_blocks += o.switched_blocks;
        self.work.add(&o.work);
    }
}

/// What the wavefront engine measures besides the ray counts.
#[derive(Clone, Debug, Default, Serialize)]
pub struct WaveStats {
    /// Closest-hit kernel on primary rays.
    pub primary: KernelStats,
    /// Closest-hit kernel on reflection rays.
    pub reflection: KernelStats,
    /// Closest-hit kernel on refraction rays.
    pub refraction: KernelStats,
    /// Any-hit kernel on shadow rays.
    pub shadow: KernelStats,
    pub waves: u64,
    pub tiles: u64,
    /// Peak bytes held by one worker's queues.
    pub queue_bytes: u64,
    /// Seconds per stage, summed over tiles and threads.
    pub stages: profile::StageSeconds,
    /// Rays traced per ray-tree depth (index 0 = depth 1), shadow rays at their hit's depth.
    pub rays_per_depth: Vec<u64>,
    /// Primary rays were traced one at a time (else in packets).
    pub primary_by_ray: bool,
    /// The kernel that traced primary rays ([`intersect::Kernel::name`]: `packet`, `ray` or `packet64`).
    pub primary_kernel: &'static str,
    /// The kernel that traced reflection and refraction rays.
    pub secondary_kernel: &'static str,
    /// Secondary and shadow rays were traced one at a time (else in packets).
    pub secondary_by_ray: bool,
}

impl WaveStats {
    fn add(&mut self, o: &WaveStats) {
        self.primary.add(&o.primary);
        self.reflection.add(&o.reflection);
        self.refraction.add(&o.refraction);
        self.shadow.add(&o.shadow);
        self.waves += o.waves;
        self.tiles += o.tiles;
        self.queue_bytes = self.queue_bytes.max(o.queue_bytes);
        self.stages.add(&o.stages);
        if self.rays_per_depth.len() < o.rays_per_depth.len() {
            self.rays_per_depth.resize(o.rays_per_depth.len(), 0);
        }
        for (a, b) in self.rays_per_depth.iter_mut().zip(&o.rays_per_depth) {
            *a += b;
        }
    }
}

/// A ray tree being recorded, with each node's throughput after absorption
/// (which its shadow rays carry).
pub struct Recorder {
    pub tree: RayTree,
    pub hit_weight: Vec<Vec3>,
}

impl Recorder {
    pub fn push(&mut self, n: TreeNode, hit_weight: Vec3) -> u32 {
        self.hit_weight.push(hit_weight);
        self.tree.push(n)
    }
}

pub type TreeLog = Option<Recorder>;

/// A ray as the engine traced it, in queue order (for benchmarks that time
/// traversal alone on real rays, per ray kind).
#[derive(Clone, Copy, Debug)]
pub struct CapturedRay {
    pub kind: RayKind,
    pub o: Vec3,
    pub d: Vec3,
    /// `∞` for closest-hit rays, `dℓ − ε` for shadow rays.
    pub t_max: f32,
}

/// Rays per wave chunk by default (see the module docs): at depth 5 a
/// 32 × 32 tile's waves stay whole (1,024 eye rays, at most a few thousand
/// secondary rays of one depth), and a worker holds at most two such chunks
/// of each depth in flight.
pub const WAVE_CAPACITY: usize = 4096;

/// Shadow rays per shadow stage: the shade stage hands its shadow queue to
/// the shadow stage whenever the next ray's lights could push it past this
/// (eight lights' worth of a full chunk, so that every SPD scene's waves stay whole).
const SHADOW_CAPACITY: usize = 8 * WAVE_CAPACITY;

/// Rays waiting to be traced at one ray-tree depth.
#[derive(Default)]
struct Level {
    reflection: RayQueue,
    refraction: RayQueue,
}

impl Level {
    fn is_empty(&self) -> bool {
        self.reflection.is_empty() && self.refraction.is_empty()
    }
}

/// One worker's queues and film, reused from tile to tile.
struct Workspace {
    clock: profile::Clock,
    /// Every traced ray, when capturing ([`capture_rays`]).
    capture: Option<Vec<CapturedRay>>,
    /// The chunk being traced: eye rays, or one depth's reflection and refraction rays.
    primary: RayQueue,
    reflection: RayQueue,
    refraction: RayQueue,
    /// `levels[d]`: the rays of depth `d` spawned and not yet traced.
    levels: Vec<Level>,
    hits: HitQueue,
    /// One shadow queue per light: the shade stage appends each shadow ray
    /// to its light's, so a light's rays come together, in shading order,
    /// with no regrouping pass.
    shadow: Vec<ShadowQueue>,
    occlusion: OcclusionQueue,
    scratch_rays: RayQueue,
    /// Indices of a chunk taken from a level (to copy it out).
    take: Vec<u32>,
    reorder: reorder::Reorder,
    film: Vec<PixelSum>,
    stats: WaveStats,
    /// The bounds its queues were reserved at.
    reserved: Option<QueueBounds>,
}

impl Workspace {
    fn new(clock: profile::Clock) -> Self {
        Workspace {
            clock,
            capture: None,
            primary: Default::default(),
            reflection: Default::default(),
            refraction: Default::default(),
            levels: Vec::new(),
            hits: Default::default(),
            shadow: Vec::new(),
            occlusion: Default::default(),
            scratch_rays: Default::default(),
            take: Vec::new(),
            reorder: Default::default(),
            film: Vec::new(),
            stats: WaveStats::default(),
            reserved: None,
        }
    }

    /// Bytes the queues, the reordering buffers and the tile film hold.
    fn memory_bytes(&self) -> u64 {
        let levels: usize = self.levels.iter().map(|l| l.reflection.memory_bytes() + l.refraction.memory_bytes()).sum();
        (levels
            + std::mem::size_of::<Level>() * self.levels.capacity()
            + self.primary.memory_bytes()
            + self.reflection.memory_bytes()
            + self.refraction.memory_bytes()
            + self.scratch_rays.memory_bytes()
            + self.hits.memory_bytes()
            + self.shadow.iter().map(|q| q.memory_bytes()).sum::<usize>()
            + self.occlusion.memory_bytes()
            + self.take.capacity() * 4
            + self.reorder.memory_bytes()
            + self.film.capacity() * std::mem::size_of::<PixelSum>()) as u64
    }

    /// Reserve every queue at its bound (once: later calls find the room there).
    fn reserve(&mut self, b: &QueueBounds) {
        if self.reserved == Some(*b) {
            return;
        }
        self.reserved = Some(*b);
        // Levels 0 to max_depth + 1 (the children of the deepest wave, always empty).
        self.levels.reserve_exact((b.levels + 3).saturating_sub(self.levels.len()));
        for q in [&mut self.primary, &mut self.reflection, &mut self.refraction, &mut self.scratch_rays] {
            q.reserve(b.rays);
        }
        self.hits.reserve(b.rays);
        self.shadow.resize_with(b.lights.max(1), ShadowQueue::default);
        for q in &mut self.shadow {
            q.reserve(b.shadows_per_light);
        }
        self.occlusion.reserve(b.shadows_per_light);
        self.take.reserve_exact(b.rays.saturating_sub(self.take.len()));
        self.reorder.reserve(b.rays);
        self.film.reserve_exact(b.tile_pixels.saturating_sub(self.film.len()));
    }

    /// Write the room of every queue reserved at `b` once, so that the
    /// first tile finds its pages mapped (the queues stay empty): without
    /// it a worker's first tile took 0.45–0.7 ms against ~35 µs for the
    /// others, faulting them in (PERF.md §23, §24).
    fn touch(&mut self, b: &QueueBounds) {
        for q in [&mut self.primary, &mut self.reflection, &mut self.refraction, &mut self.scratch_rays] {
            q.resize(b.rays);
            q.clear();
        }
        self.hits.resize(b.rays);
        self.hits.clear();
        for q in &mut self.shadow {
            q.resize(b.shadows_per_light);
            q.clear();
        }
        self.occlusion.resize(b.shadows_per_light);
        self.occlusion.clear();
        self.take.resize(self.take.capacity(), 0);
        self.take.clear();
        self.reorder.touch();
        self.film.resize(self.film.capacity(), PixelSum::default());
        self.film.clear();
    }

    /// Render one tile. Leaves the tile's exact sums in `self.film`.
    ///
    /// Depth first over chunks: a chunk of at most `ctx.capacity` eye rays,
    /// then everything it spawns ([`Self::drain`]), then the next chunk.
    fn render_tile(&mut self, ctx: &Ctx, tile: &Tile, counts: &mut RayCounts, tree: &mut TreeLog) {
        self.reserve(&ctx.bounds);
        self.film.clear();
        self.film.resize((tile.w * tile.h) as usize, PixelSum::default());
        self.clock.tile = self.stats.tiles;
        let mut cursor = generate::Cursor::default();
        loop {
            let (primary, cap) = (&mut self.primary, ctx.bounds.capacity);
            let more = self
                .clock
                .run(Stage::Generate, || generate::generate(&ctx.cam, tile, ctx.spp, &mut cursor, cap, primary));
            if !more {
                break;
            }
            counts.primary += self.primary.len as u64;
            self.wave(ctx, RayKind::Primary, counts, tree);
            self.drain(ctx, counts, tree);
        }
        self.stats.tiles += 1;
        self.stats.queue_bytes = self.stats.queue_bytes.max(self.memory_bytes());
    }

    /// Trace every spawned ray, deepest level first, a chunk of at most
    /// `ctx.capacity` rays of one depth per step. A level is refilled only
    /// once every deeper one is empty, so it never holds more than one
    /// chunk's children: at most `ctx.capacity` reflection and as many
    /// refraction rays. When a level's rays fit one chunk (the usual case)
    /// its queues become the wave whole, as one reflection and one
    /// refraction wave.
    fn drain(&mut self, ctx: &Ctx, counts: &mut RayCounts, tree: &mut TreeLog) {
        while let Some(d) = self.levels.iter().rposition(|l| !l.is_empty()) {
            let lv = &mut self.levels[d];
            let cap = ctx.bounds.capacity;
            take(&mut lv.reflection, &mut self.reflection, cap, &mut self.take);
            take(&mut lv.refraction, &mut self.refraction, cap - self.reflection.len, &mut self.take);
            counts.reflection += self.reflection.len as u64;
            counts.refraction += self.refraction.len as u64;
            self.clock.run(Stage::Reorder, || {
                if ctx.sort_rays {
                    self.reorder.rays(&mut self.reflection, &mut self.scratch_rays, &ctx.scene.bounds);
                    self.reorder.rays(&mut self.refraction, &mut self.scratch_rays, &ctx.scene.bounds);
                } else if ctx.reorder {
                    self.reorder.octants(&mut self.reflection, &mut self.scratch_rays);
                    self.reorder.octants(&mut self.refraction, &mut self.scratch_rays);
                }
            });
            self.wave(ctx, RayKind::Reflection, counts, tree);
            self.wave(ctx, RayKind::Refraction, counts, tree);
        }
    }

    /// intersect → shade → shadow for the queue of `kind`; the rays it
    /// spawns go to the next depth's level.
    fn wave(&mut self, ctx: &Ctx, kind: RayKind, counts: &mut RayCounts, tree: &mut TreeLog) {
        let rays = match kind {
            RayKind::Primary => &self.primary,
            RayKind::Reflection => &self.reflection,
            RayKind::Refraction => &self.refraction,
            RayKind::Shadow => unreachable!(),
        };
        if rays.is_empty() {
            return;
        }
        self.stats.waves += 1;
        let depth = rays.depth.get(0);
        let n = rays.len;
        count_depth(&mut self.stats, depth, n);

        capture(&mut self.capture, kind, rays);

        let (kstats, stage) = match kind {
            RayKind::Primary => (&mut self.stats.primary, Stage::IntersectPrimary),
            RayKind::Reflection => (&mut self.stats.reflection, Stage::IntersectReflection),
            _ => (&mut self.stats.refraction, Stage::IntersectRefraction),
        };
        let kernel = if kind == RayKind::Primary { ctx.primary_kernel } else { ctx.secondary_kernel };
        let hits = &mut self.hits;
        self.clock.run(stage, || intersect::intersect(&ctx.tr, &ctx.tr64, rays, hits, kstats, kernel));

        // All rays of a wave have one depth; their children go one level down.
        let child = depth as usize + 1;
        grow_levels(&mut self.levels, child, ctx);
        // Shade in runs of rays whose shadow rays fit one shadow stage.
        let lights = ctx.scene.lights.len();
        let run = ctx.bounds.shade_run(lights);
        for start in (0..n).step_by(run) {
            let end = n.min(start + run);
            self.shadow.iter_mut().for_each(ShadowQueue::clear);
            let lv = &mut self.levels[child];
            let mut out = shade::ShadeOut {
                film: &mut self.film,
                shadow: &mut self.shadow,
                reflection: &mut lv.reflection,
                refraction: &mut lv.refraction,
            };
            let hits = &self.hits;
            self.clock.run(Stage::Shade, || {
                shade::shade(ctx.scene, ctx.max_depth, kind, rays, start..end, hits, &mut out, counts, tree)
            });

            let cast: usize = self.shadow.iter().map(|q| q.len).sum();
            counts.shadow += cast as u64;
            count_depth(&mut self.stats, depth, cast);
            let shadow_kernel = ctx.shadow_kernel(kind);
            // One shadow stage (one kernel call in the statistics), light by
            // light (the order a stable grouping by light gave).
            self.stats.shadow.calls += 1;
            for q in self.shadow.iter().filter(|q| !q.is_empty()) {
                capture_shadows(&mut self.capture, q);
                self.clock.run(Stage::Shadow, || {
                    let (occ, film, stats) = (&mut self.occlusion, &mut self.film, &mut self.stats.shadow);
                    shadow::shadow(&ctx.tr, q, occ, film, stats, tree, &ctx.tr64, shadow_kernel)
                });
            }
        }
    }
}

/// Make room for the rays spawned at depth `child` (levels up to it exist;
/// depths 2 to `max_depth` hold rays, so only those reserve memory).
fn grow_levels(levels: &mut Vec<Level>, child: usize, ctx: &Ctx) {
    while levels.len() <= child {
        let mut lv = Level::default();
        if (2..=ctx.max_depth as usize).contains(&levels.len()) {
            lv.reflection.reserve(ctx.bounds.rays);
            lv.refraction.reserve(ctx.bounds.rays);
        }
        levels.push(lv);
    }
}

/// Record a wave's rays, when capturing ([`capture_rays`]).
fn capture(capture: &mut Option<Vec<CapturedRay>>, kind: RayKind, rays: &RayQueue) {
    if let Some(c) = capture.as_mut() {
        c.extend((0..rays.len).map(|i| CapturedRay { kind, o: rays.o.get(i), d: rays.d.get(i), t_max: f32::INFINITY }));
    }
}

/// Record a shadow stage's rays, when capturing.
fn capture_shadows(capture: &mut Option<Vec<CapturedRay>>, q: &ShadowQueue) {
    if let Some(c) = capture.as_mut() {
        c.extend((0..q.len).map(|i| {
            let s = q.get(i);
            CapturedRay { kind: RayKind::Shadow, o: s.o, d: s.d, t_max: s.t_max }
        }));
    }
}

static WORKSPACES_MADE: std::sync::atomic::AtomicU64 = std::sync::atomic::AtomicU64::new(0);

/// How many worker workspaces renders have allocated so far in this process
/// (each holds a worker's queues; a render on warm threads with the same
/// queue bounds allocates none).
pub fn workspaces_made() -> u64 {
    WORKSPACES_MADE.load(std::sync::atomic::Ordering::Relaxed)
}

thread_local! {
    /// Each worker thread's workspace, kept between renders (see [`PooledWorkspace`]).
    static WORKSPACE: std::cell::RefCell<Option<Workspace>> = const { std::cell::RefCell::new(None) };
}

/// A worker's [`Workspace`], taken from its thread and given back when
/// dropped: rayon's `map_init` makes a fresh state for every job it splits
/// off, and a fresh workspace would fault in new pages for every queue (the
/// kernel's page clearing was 7% of a frame's profile). Reused, its queues
/// keep the memory they reserved; the bounds stay those of [`QueueBounds`].
struct PooledWorkspace(Option<Workspace>);

impl PooledWorkspace {
    /// This thread's workspace if it was reserved at `bounds` (so that it
    /// holds exactly what a fresh one would), else a new one.
    fn take(clock: profile::Clock, bounds: &QueueBounds) -> Self {
        let ws = match WORKSPACE.with(|w| w.borrow_mut().take()).filter(|ws| ws.reserved == Some(*bounds)) {
            Some(mut ws) => {
                ws.clock = clock;
                ws.capture = None;
                ws.stats = WaveStats::default();
                ws
            }
            None => {
                WORKSPACES_MADE.fetch_add(1, std::sync::atomic::Ordering::Relaxed);
                Workspace::new(clock)
            }
        };
        PooledWorkspace(Some(ws))
    }
}

impl std::ops::Deref for PooledWorkspace {
    type Target = Workspace;
    fn deref(&self) -> &Workspace {
        self.0.as_ref().expect("a pooled workspace is present until dropped")
    }
}

impl std::ops::DerefMut for PooledWorkspace {
    fn deref_mut(&mut self) -> &mut Workspace {
        self.0.as_mut().expect("a pooled workspace is present until dropped")
    }
}

impl Drop for PooledWorkspace {
    fn drop(&mut self) {
        if let Some(ws) = self.0.take() {
            // `try_with`: during thread teardown the slot may be gone; then the workspace is freed.
            let _ = WORKSPACE.try_with(|w| *w.borrow_mut() = Some(ws));
        }
    }
}

/// Make the calling thread's workspace ready for renders of `opts` on
/// `scene`: reserved at the render's queue bounds, every queue's room
/// written once. [`crate::render::render`] runs it on every pool thread
/// before its clock starts (reported as `seconds.prepare`), as the thread
/// pool itself is started before it; a thread whose workspace is ready
/// already does nothing. A render on a thread without it does the same
/// work in its first tile.
pub fn prepare_worker(scene: &Scene, opts: &RenderOptions) {
    let bounds = QueueBounds::new(opts, scene.lights.len());
    let mut ws = PooledWorkspace::take(profile::Clock::new(Instant::now(), false), &bounds);
    if ws.reserved != Some(bounds) {
        ws.reserve(&bounds);
        ws.touch(&bounds);
    }
}

/// Move at most `max` rays of `src` into `dst` (which it replaces): all of
/// them by swapping the queues (no copy), else the last `max` by copying.
fn take(src: &mut RayQueue, dst: &mut RayQueue, max: usize, idx: &mut Vec<u32>) {
    if src.len <= max {
        std::mem::swap(src, dst);
        src.clear();
    } else {
        let first = src.len - max;
        idx.clear();
        idx.extend(first as u32..src.len as u32);
        dst.gather_from(src, idx);
        src.resize(first);
    }
}

fn count_depth(stats: &mut WaveStats, depth: u32, n: usize) {
    let d = depth.max(1) as usize - 1;
    if stats.rays_per_depth.len() <= d {
        stats.rays_per_depth.resize(d + 1, 0);
    }
    stats.rays_per_depth[d] += n as u64;
}

/// Below this many BVH nodes, queues are not reordered (the sort would cost
/// more than the coherence it buys).
const REORDER_MIN_NODES: usize = 64;

/// From this many binary BVH nodes on, [`Traversal::Auto`] traces secondary
/// and shadow rays one at a time through the 8-wide BVH: their packets keep
/// fewer lanes busy the deeper the tree, while a single ray's cost per level
/// stays one 8-wide box test (PERF.md, "Packets or single rays").
pub const BY_RAY_MIN_NODES: usize = 16384;

/// The sizes a worker's queues are reserved at, once, from the options and
/// the number of lights: no queue ever grows past them.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct QueueBounds {
    /// Rays per wave chunk (`opts.wave_capacity`, or [`WAVE_CAPACITY`]).
    pub capacity: usize,
    /// Shadow rays per shadow stage.
    pub shadow_capacity: usize,
    /// Most rays one ray queue holds: a chunk, or a tile's whole depth level
    /// when that is smaller (at most `tile²·spp·2^(d−2)` of each kind at depth `d`).
    pub rays: usize,
    /// Lights, and the most shadow rays of one light per shadow stage.
    pub lights: usize,
    pub shadows_per_light: usize,
    /// Depths with queues of their own (2 to `max_depth`).
    pub levels: usize,
    /// Pixels of a tile.
    pub tile_pixels: usize,
}

impl QueueBounds {
    pub fn new(opts: &RenderOptions, lights: usize) -> Self {
        let capacity = if opts.wave_capacity == 0 { WAVE_CAPACITY } else { opts.wave_capacity };
        let shadow_capacity = capacity.saturating_mul(SHADOW_CAPACITY / WAVE_CAPACITY);
        let depth = opts.max_depth.max(1);
        // A tile is at most `opts.tile` square, and no larger than the window.
        let win = opts.window();
        let tile = opts.tile.max(1) as usize;
        let (ww, wh) = (win.x1.saturating_sub(win.x0) as usize, win.y1.saturating_sub(win.y0) as usize);
        let tile_pixels = tile.min(ww).max(1) * tile.min(wh).max(1);
        let tile_rays = tile_pixels.saturating_mul(opts.spp.max(1) as usize);
        let widest = match depth.saturating_sub(2) {
            k if k < usize::BITS - 1 => tile_rays.saturating_mul(1 << k),
            _ => usize::MAX,
        };
        let rays = capacity.min(widest);
        let b = QueueBounds {
            capacity,
            shadow_capacity,
            rays,
            lights,
            shadows_per_light: 0,
            levels: depth.saturating_sub(1) as usize,
            tile_pixels,
        };
        QueueBounds { shadows_per_light: rays.min(b.shade_run(lights)), ..b }
    }

    /// Rays shaded per shadow stage: as many as keep the shadow queue
    /// within `shadow_capacity`, at least one.
    fn shade_run(&self, lights: usize) -> usize {
        (self.shadow_capacity / lights.max(1)).max(1)
    }

    /// Bytes one worker holds at most for its queues, reordering buffers and
    /// tile film: what [`WaveStats::queue_bytes`] measures.
    pub fn worker_bytes(&self) -> u64 {
        let round = |n: usize| n.div_ceil(crate::math::lanes::LANES) as u64 * crate::math::lanes::LANES as u64;
        let (rays, per_light) = (round(self.rays), round(self.shadows_per_light));
        // A ray is 15 four-byte columns, a hit 4, a shadow ray 13, an occlusion
        // result 1; four working ray queues (the chunk's three kinds and the
        // reorder scratch) and two per level; a shadow queue per light (each
        // rounded up to whole lane blocks) and one occlusion queue.
        let ray_queues = (4 + 2 * self.levels as u64).saturating_mul(rays * 60);
        let hits = rays * 16;
        let lights = self.lights.max(1) as u64;
        let shadow_queues = lights
            .saturating_mul(per_light * 52 + std::mem::size_of::<ShadowQueue>() as u64)
            .saturating_add(per_light * 4);
        // The indices of a chunk taken from a level; the reorder's keys (two
        // buffers of 8-byte pairs) and order.
        let index = self.rays as u64 * (4 + 16) + self.rays as u64 * 4;
        let levels = (self.levels as u64 + 3) * std::mem::size_of::<Level>() as u64;
        let film = self.tile_pixels as u64 * std::mem::size_of::<PixelSum>() as u64;
        ray_queues.saturating_add(hits + shadow_queues + index + levels + film)
    }
}

/// What every tile of one render shares.
struct Ctx<'a> {
    scene: &'a Scene,
    tr: Traverser8<'a>,
    tr64: packet64::Traverser64<'a>,
    cam: PrimaryRays,
    spp: u32,
    max_depth: u32,
    /// Sort the queues traversed in packets (single rays need no coherence).
    reorder: bool,
    /// Sort reflection and refraction queues too (`RenderOptions::sort_rays`).
    sort_rays: bool,
    primary_by_ray: bool,
    /// Secondary and shadow queues one ray at a time.
    secondary_by_ray: bool,
    /// The kernels of primary, secondary and shadow queues.
    primary_kernel: intersect::Kernel,
    secondary_kernel: intersect::Kernel,
    /// Shadow rays of primary hits (coherent), and of secondary hits.
    primary_shadow_kernel: intersect::Kernel,
    secondary_shadow_kernel: intersect::Kernel,
    /// Chunk sizes, and the sizes every queue is reserved at.
    bounds: QueueBounds,
}

impl<'a> Ctx<'a> {
    fn new(scene: &'a Scene, opts: &RenderOptions) -> Self {
        let nodes = scene.accel(opts.accel).nodes.len();
        let secondary_by_ray = match opts.traversal {
            Traversal::Auto => nodes >= BY_RAY_MIN_NODES,
            Traversal::Packet => false,
            Traversal::Ray => true,
            Traversal::Packet64 => false,
        };
        let kernels = intersect::Kernels::new(opts.traversal, secondary_by_ray);
        // Sorting pays only for packets, and only where there is a
        // hierarchy to be coherent in (only secondary and shadow queues are sorted).
        let reorder = opts.reorder && nodes >= REORDER_MIN_NODES && !secondary_by_ray;
        Ctx {
            scene,
            tr: Traverser8::with_accel(scene, opts.accel),
            tr64: packet64::Traverser64::with_accel(scene, opts.accel),
            cam: PrimaryRays::new(scene.camera.frame(), opts.width, opts.height, opts.spp, opts.seed),
            spp: opts.spp.max(1),
            max_depth: opts.max_depth.max(1),
            reorder,
            sort_rays: reorder && opts.sort_rays,
            primary_by_ray: opts.traversal == Traversal::Ray,
            secondary_by_ray,
            primary_kernel: kernels.primary,
            secondary_kernel: kernels.secondary,
            primary_shadow_kernel: kernels.primary_shadow,
            secondary_shadow_kernel: kernels.secondary_shadow,
            bounds: QueueBounds::new(opts, scene.lights.len()),
        }
    }
}

impl Ctx<'_> {
    /// The kernel of the shadow rays spawned by a wave of `kind`.
    fn shadow_kernel(&self, kind: RayKind) -> intersect::Kernel {
        if kind == RayKind::Primary {
            self.primary_shadow_kernel
        } else {
            self.secondary_shadow_kernel
        }
    }
}

/// Render the window of `opts`: rayon over tiles, each worker with its own queues.
pub fn render(scene: &Scene, opts: &RenderOptions) -> (Image, RayCounts) {
    let (img, counts, _, _) = render_with_stats(scene, opts);
    (img, counts)
}

/// [`render`], also returning the engine's own statistics and, when
/// `opts.trace` is set, the timeline of every stage of every tile.
pub fn render_with_stats(
    scene: &Scene,
    opts: &RenderOptions,
) -> (Image, RayCounts, WaveStats, Vec<profile::TraceEvent>) {
    let ctx = Ctx::new(scene, opts);
    let epoch = Instant::now();
    let win: Crop = opts.window();
    let (w, h) = (win.x1 - win.x0, win.y1 - win.y0);
    let ts = opts.tile.max(1);
    if w == 0 || h == 0 {
        return (Image::new(w, h), RayCounts::default(), WaveStats::default(), Vec::new());
    }
    // The image is not zeroed first: every tile writes each of its pixels
    // once (a cancelled tile writes zeros), and the tiles partition the
    // image. Zeroing 3 MB (a 513² frame) that the tiles overwrite took
    // 0.1–0.5 ms per frame before any tile could start.
    let n = w as usize * h as usize;
    let mut pixels: Vec<[f32; 3]> = Vec::with_capacity(n);
    // One task per tile, not per band of tiles: a small or uneven frame (a
    // band holding most of the work, a last band of one row) would leave a
    // thread idle; rayon's work stealing balances tiles. Each tile gets its
    // rows of the image as disjoint slices.
    let cols = w.div_ceil(ts) as usize;
    let mut tiles: Vec<(Tile, Vec<&mut [Unwritten]>)> = Vec::with_capacity(cols * h.div_ceil(ts) as usize);
    for (y, row) in pixels.spare_capacity_mut()[..n].chunks_mut(w as usize).enumerate() {
        let (ty, y) = (y / ts as usize, y as u32);
        for (tx, piece) in row.chunks_mut(ts as usize).enumerate() {
            if y % ts == 0 {
                let (x0, y0) = (tx as u32 * ts, y);
                let tile = Tile { x0: win.x0 + x0, y0: win.y0 + y0, w: ts.min(w - x0), h: ts.min(h - y0) };
                tiles.push((tile, Vec::with_capacity(tile.h as usize)));
            }
            tiles[ty * cols + tx].1.push(piece);
        }
    }
    let (counts, stats, events) = tiles
        .into_par_iter()
        .enumerate()
        // One tile per job: rayon would otherwise hand a thread a run of
        // tiles to fold in sequence, which no idle thread can take from, and
        // on a frame whose costly tiles are bunched (mount_s6) one thread
        // finished at 53 ms while the other ran until 130 ms.
        .with_max_len(1)
        .map_init(
            || PooledWorkspace::take(profile::Clock::new(epoch, opts.trace), &ctx.bounds),
            |ws, (i, (tile, mut rows))| {
                let ws: &mut Workspace = ws;
                let mut counts = RayCounts::default();
                if opts.is_cancelled() {
                    for row in rows.iter_mut() {
                        row.fill(MaybeUninit::new([0.0; 3]));
                    }
                    return (counts, WaveStats::default(), Vec::new());
                }
                // Counting from `i` makes the trace's tile label the tile's
                // index in the frame (row-major); the count is taken back below.
                ws.stats = WaveStats { tiles: i as u64, ..WaveStats::default() };
                ws.clock.seconds = Default::default();
                ws.render_tile(&ctx, &tile, &mut counts, &mut None);
                ws.stats.tiles -= i as u64;
                let film = &ws.film;
                // The tile film has the tile's `h` rows of `w` sums, and
                // `rows` its `h` pieces of the image of `w` pixels each: every
                // pixel is written (checked, since the image is not zeroed).
                assert!(film.len() == (tile.w * tile.h) as usize && rows.iter().all(|r| r.len() == tile.w as usize));
                // `spp` in a local: read through `ctx`, it was loaded again
                // for every pixel (the image writes might alias it), and so
                // were its power-of-two test and the scale made from it.
                let spp = ctx.spp;
                ws.clock.run(Stage::Film, || {
                    for (row, film) in rows.iter_mut().zip(film.chunks_exact(tile.w as usize)) {
                        for (px, sum) in row.iter_mut().zip(film) {
                            px.write(sum.resolve(spp).to_array());
                        }
                    }
                });
                opts.report_progress((tile.w * tile.h) as u64, counts.total());
                ws.stats.stages = ws.clock.seconds;
                let events = ws.clock.events.as_mut().map(std::mem::take).unwrap_or_default();
                (counts, ws.stats.clone(), events)
            },
        )
        .reduce(
            || (RayCounts::default(), WaveStats::default(), Vec::new()),
            |(mut c, mut s, mut e), (c2, s2, e2)| {
                c += c2;
                s.add(&s2);
                e.extend(e2);
                (c, s, e)
            },
        );
    // SAFETY: the first `n` elements are initialized: the tiles' pieces
    // partition them (rows of `w` cut into tile columns, each row's pieces
    // given to the tiles of its band), and each tile wrote every pixel of
    // its pieces, rendered or (cancelled) zero; a panic in a tile would
    // have unwound past this point with the length still 0.
    unsafe { pixels.set_len(n) };
    let image = Image { width: w, height: h, pixels };
    let stats = WaveStats {
        primary_by_ray: ctx.primary_by_ray,
        secondary_by_ray: ctx.secondary_by_ray,
        primary_kernel: ctx.primary_kernel.name(),
        secondary_kernel: ctx.secondary_kernel.name(),
        ..stats
    };
    (image, counts, stats, events)
}

/// Render the window of `opts` on the calling thread and return every ray
/// traced, in the order the queues held them (after reordering), tile by
/// tile. For traversal benchmarks on real rays; the image is discarded.
pub fn capture_rays(scene: &Scene, opts: &RenderOptions) -> Vec<CapturedRay> {
    let ctx = Ctx::new(scene, opts);
    let win = opts.window();
    let ts = opts.tile.max(1);
    let mut ws = Workspace::new(profile::Clock::new(Instant::now(), false));
    ws.capture = Some(Vec::new());
    let mut counts = RayCounts::default();
    for y0 in (win.y0..win.y1).step_by(ts as usize) {
        for x0 in (win.x0..win.x1).step_by(ts as usize) {
            let tile = Tile { x0, y0, w: ts.min(win.x1 - x0), h: ts.min(win.y1 - y0) };
            ws.render_tile(&ctx, &tile, &mut counts, &mut None);
        }
    }
    ws.capture.take().unwrap_or_default()
}

/// The ray tree of one sample of one full-frame pixel, recorded by the wavefront engine.
pub fn ray_tree(scene: &Scene, opts: &RenderOptions, x: u32, y: u32, sample: Option<u32>) -> (RayTree, Vec3) {
    // The camera keeps opts.spp: sample k's offset depends on it.
    let ctx = Ctx::new(scene, opts);
    let mut ws = Workspace::new(profile::Clock::new(Instant::now(), false));
    let mut counts = RayCounts::default();
    let mut log: TreeLog = Some(Recorder { tree: RayTree::default(), hit_weight: Vec::new() });
    ws.reserve(&ctx.bounds);
    // A one-pixel tile holding only the requested sample.
    ws.film.clear();
    ws.film.resize(1, PixelSum::default());
    let (ro, rd) = ctx.cam.ray(x, y, sample.unwrap_or(0));
    ws.primary.clear();
    ws.primary.push(queues::RayItem::eye(ro, rd, 0));
    ws.wave(&ctx, RayKind::Primary, &mut counts, &mut log);
    ws.drain(&ctx, &mut counts, &mut log);
    let v = ws.film[0].resolve(1);
    (log.map(|l| l.tree).unwrap_or_default(), v)
}
