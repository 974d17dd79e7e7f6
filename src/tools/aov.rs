//! Arbitrary output variables (AOVs) for profiling studies: per-pixel
//! counts that say where a render spends its work, written as false-colour
//! heat maps ([`crate::io::write_heatmap`]).
//!
//! - [`AovKind::Rays`]: every ray of the pixel's ray trees, all `spp`
//!   samples, shadow rays included — the count the statistics JSON sums.
//! - [`AovKind::Depth`]: the deepest ray of the pixel's trees (eye ray = 1).
//! - [`AovKind::Nodes`]: BVH nodes visited by the pixel's primary ray
//!   (sample 0) in a closest-hit traversal.
//!
//! The ray-tree AOVs come from the reference engine
//! ([`crate::reference::tree_size`], which counts a tree's rays and depth
//! without storing it, so a pixel of 2^24 rays costs no memory), so they
//! count exactly the rays both engines trace. The node count comes from
//! [`intersect1_counted`], the wavefront engine's single-ray walk of the
//! binary tree with a counting query; its hits equal [`crate::reference::Traverser::intersect1`]'s
//! (`tests/aov.rs`).

use crate::accel::bvh::Bvh;
use crate::frame::options::RenderOptions;
use crate::geometry::RayHit1;
use crate::io::{self, OutputError};
use crate::math::vec::Vec3;
use crate::reference;
use crate::scene::Scene;
use crate::transport::camera::PrimaryRays;
use crate::wavefront::traverse::Traverser8;
use rayon::prelude::*;
use std::fmt;
use std::path::Path;
use std::str::FromStr;

/// Which per-pixel quantity an AOV holds.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum AovKind {
    /// Rays per pixel: every node of the ray trees of all samples.
    Rays,
    /// Deepest ray-tree depth over the pixel's samples (eye ray = 1).
    Depth,
    /// BVH nodes visited by the primary ray of sample 0.
    Nodes,
}

impl AovKind {
    /// Every kind, in a fixed order.
    pub const ALL: [AovKind; 3] = [AovKind::Rays, AovKind::Depth, AovKind::Nodes];

    /// The short name: `"rays"`, `"depth"`, `"nodes"` (what [`FromStr`] parses).
    pub fn name(self) -> &'static str {
        match self {
            AovKind::Rays => "rays",
            AovKind::Depth => "depth",
            AovKind::Nodes => "nodes",
        }
    }

    /// The heat map legend's label.
    pub fn label(self) -> &'static str {
        match self {
            AovKind::Rays => "rays per pixel",
            AovKind::Depth => "ray-tree depth",
            AovKind::Nodes => "BVH nodes per primary ray",
        }
    }
}

impl fmt::Display for AovKind {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.name())
    }
}

/// The error of parsing an unknown AOV name; its `Display` lists the valid ones.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct ParseAovError(pub String);

impl fmt::Display for ParseAovError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "unknown AOV {:?} (expected rays, depth or nodes)", self.0)
    }
}

impl std::error::Error for ParseAovError {}

impl FromStr for AovKind {
    type Err = ParseAovError;
    /// `rays`, `depth` or `nodes`, any case, surrounding whitespace ignored.
    fn from_str(s: &str) -> Result<Self, Self::Err> {
        let t = s.trim().to_ascii_lowercase();
        AovKind::ALL.into_iter().find(|k| k.name() == t).ok_or_else(|| ParseAovError(s.to_string()))
    }
}

/// A closest hit and what it took to find it.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Counted {
    /// The closest hit, as [`reference::Traverser::intersect1`] returns it.
    pub hit: RayHit1,
    /// BVH nodes visited: every node popped and box-tested, whether or not
    /// the ray entered it (the convention of the wavefront's counters).
    pub nodes: u32,
    /// Primitive intersection tests, the unbounded ones (planes) included.
    pub prim_tests: u32,
}

/// The closest hit with `0 < t < t_max` of the ray `o + t·d` against
/// `scene`'s primitives through `bvh` (the scene's own BVH, or
/// [`Bvh::flat`]), counting node visits and primitive tests.
///
/// The walk of the *binary* tree one box at a time that the wavefront
/// engine finishes sparse packets with
/// ([`Traverser8::intersect1_binary_counted`]; the reference walks the
/// 8-wide tree): the unbounded primitives first, then near child first (by
/// the sign of `d` on the node's split axis), a node pruned when the shared
/// slab test against the best `t` so far fails, ties by
/// [`crate::geometry::closer`]. Its hit is the same as every other traversal's.
pub fn intersect1_counted(scene: &Scene, bvh: &Bvh, o: Vec3, d: Vec3, t_max: f32) -> Counted {
    let (hit, nodes, prim_tests) = Traverser8::with_bvh(scene, bvh).intersect1_binary_counted(o, d, t_max);
    Counted { hit, nodes: nodes as u32, prim_tests: prim_tests as u32 }
}

/// The AOV of one full-frame pixel `(x, y)`.
pub fn pixel_value(scene: &Scene, opts: &RenderOptions, cam: &PrimaryRays, kind: AovKind, x: u32, y: u32) -> f32 {
    match kind {
        AovKind::Rays => (0..opts.spp).map(|k| reference::tree_size(scene, opts, x, y, k).0).sum::<u64>() as f32,
        AovKind::Depth => (0..opts.spp).map(|k| reference::tree_size(scene, opts, x, y, k).1).max().unwrap_or(0) as f32,
        AovKind::Nodes => {
            let (o, d) = cam.ray(x, y, 0);
            intersect1_counted(scene, scene.accel(opts.accel), o, d, f32::INFINITY).nodes as f32
        }
    }
}

/// The AOV `kind` over the window of `opts` ([`RenderOptions::window`]):
/// one value per pixel, row-major, the window's width by its height, rows
/// spread over rayon's threads. Builds the scene's BVH if needed.
pub fn compute(scene: &Scene, opts: &RenderOptions, kind: AovKind) -> Vec<f32> {
    let win = opts.window();
    let (w, h) = (win.x1.saturating_sub(win.x0), win.y1.saturating_sub(win.y0));
    let mut out = vec![0.0f32; w as usize * h as usize];
    if out.is_empty() {
        return out;
    }
    let _ = scene.accel(opts.accel); // build once, before the workers start
    let cam = PrimaryRays::new(scene.camera.frame(), opts.width, opts.height, opts.spp, opts.seed);
    out.par_chunks_mut(w as usize).enumerate().for_each(|(row, vals)| {
        let y = win.y0 + row as u32;
        for (i, v) in vals.iter_mut().enumerate() {
            *v = pixel_value(scene, opts, &cam, kind, win.x0 + i as u32, y);
        }
    });
    out
}

/// Writes `values` (`width`·`height`, row-major, as [`compute`] returns
/// them) as a heat-map PNG with a legend labelled by [`AovKind::label`],
/// through [`io::write_heatmap`]. The PNG is
/// [`io::heatmap_layout`]`(width, height)`'s size: the map plus the legend.
pub fn write(values: &[f32], width: u32, height: u32, kind: AovKind, path: &Path) -> Result<(), OutputError> {
    io::write_heatmap(values, width, height, path, kind.label())
}
