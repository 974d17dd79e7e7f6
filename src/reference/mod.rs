//! The scalar recursive reference engine: the lecture's `Trace()` and
//! `DirectIllumination()` made real, one ray at a time, in plain `f32`.
//!
//! It shares with the wavefront engine only the scene, the per-primitive
//! formulas ([`crate::geometry`]), the optics and local shading formulas
//! ([`crate::math::optics`], [`crate::transport::shading`]), the camera and the film; it
//! imports nothing of [`crate::wavefront`]. It passes the throughput `T`
//! down its recursion and deposits every contribution into the exact film
//! (WHITTED.md §7), which is why the wavefront engine can match it bit for bit.

mod traverse;

use crate::frame::film::{Image, PixelSum};
use crate::frame::options::RenderOptions;
use crate::frame::stats::{RayCounts, RayKind};
use crate::math::vec::Vec3;
use crate::scene::Scene;
use crate::transport::camera::PrimaryRays;
use crate::transport::raytree::{RayTree, TreeNode};
use crate::transport::shading::{self, HitPoint, Scatter, Surface};
use rayon::prelude::*;
pub use traverse::Traverser;

/// A ray of the tree: origin, unit direction, throughput, medium, depth.
#[derive(Clone, Copy, Debug)]
pub struct Ray {
    pub o: Vec3,
    pub d: Vec3,
    /// Throughput `T` (WHITTED.md §7).
    pub weight: Vec3,
    /// Absorption `σ` of the medium the ray travels in.
    pub sigma: Vec3,
    pub depth: u32,
    pub kind: RayKind,
}

/// One render's state: the scene, the depth cap and the traversal.
pub struct Tracer<'a> {
    pub scene: &'a Scene,
    pub max_depth: u32,
    pub accel: Traverser<'a>,
}

/// Per-pixel scratch: the pixel's film sum, the ray counts, an optional ray tree.
pub struct PathState<'t> {
    pub sum: PixelSum,
    pub counts: RayCounts,
    pub tree: Option<&'t mut RayTree>,
    /// The deepest ray traced so far (eye ray = 1).
    pub deepest: u32,
}

impl PathState<'_> {
    fn record(&mut self, node: TreeNode) -> Option<u32> {
        self.tree.as_mut().map(|t| t.push(node))
    }
}

impl<'a> Tracer<'a> {
    pub fn new(scene: &'a Scene, opts: &RenderOptions) -> Self {
        Tracer { scene, max_depth: opts.max_depth.max(1), accel: Traverser::with_accel(scene, opts.accel) }
    }

    /// `Trace(ray)`: closest hit; sky on a miss; otherwise ambient, direct
    /// illumination, and recursion into the reflected and refracted rays.
    pub fn trace(&self, ray: Ray, st: &mut PathState, parent: Option<u32>) {
        match ray.kind {
            RayKind::Primary => st.counts.primary += 1,
            RayKind::Reflection => st.counts.reflection += 1,
            RayKind::Refraction => st.counts.refraction += 1,
            RayKind::Shadow => unreachable!("shadow rays go through occluded1"),
        }
        st.deepest = st.deepest.max(ray.depth);
        let scene = self.scene;
        let hit = self.accel.intersect1(ray.o, ray.d, f32::INFINITY);
        let Some(prim) = hit.hit() else {
            let c = ray.weight.hadamard(scene.background.eval(ray.d));
            st.sum.deposit(c);
            st.record(node(&ray, parent, None, f32::INFINITY, c));
            return;
        };
        if ray.kind == RayKind::Primary {
            st.counts.primary_hits += 1;
        }
        let at = HitPoint::at(scene, prim, ray.o, ray.d, (hit.t, hit.u, hit.v), ray.weight, ray.sigma);
        let surface = Surface::at(scene.material_of(prim), at.p);
        let sc = shading::scatter(&at, &surface, scene.ambient, ray.depth < self.max_depth);

        // L = A ⊙ kd …
        st.sum.deposit(sc.ambient);
        let me = st.record(node(&ray, parent, Some(prim), hit.t, sc.ambient));
        // … + Σ lights …
        self.direct_illumination(&sc, ray.depth, st, me);
        // … + (kr + kt·F) ⊙ L(reflected) + kt·(1 − F) ⊙ L(refracted)
        for (child, kind) in [(sc.reflection, RayKind::Reflection), (sc.refraction, RayKind::Refraction)] {
            if child.mask {
                let (o, d, weight, sigma) = (child.o, child.d, child.weight, child.sigma);
                self.trace(Ray { o, d, weight, sigma, depth: ray.depth + 1, kind }, st, me);
            }
        }
    }

    /// `DirectIllumination()`: one shadow ray per light with `N·L > 0`, for
    /// surfaces with a diffuse or glossy part; each unblocked light deposits
    /// `T ⊙ Eℓ ⊙ (kd·(N·L) + ks·phong)`.
    fn direct_illumination(&self, sc: &Scatter<f32>, depth: u32, st: &mut PathState, parent: Option<u32>) {
        if !sc.lit() {
            return;
        }
        for (li, light) in self.scene.lights.iter().enumerate() {
            let s = sc.shadow_ray(light);
            if !s.mask {
                continue;
            }
            st.counts.shadow += 1;
            let blocked = self.accel.occluded1(s.o, s.d, s.t_max);
            let c = if blocked {
                Vec3::ZERO
            } else {
                st.sum.deposit(s.contribution);
                s.contribution
            };
            // The ray tree shows the nearest blocker, the same in every engine.
            let blocker = (st.tree.is_some() && blocked)
                .then(|| self.accel.intersect1(s.o, s.d, s.t_max))
                .and_then(|h| Some((h.hit()?, h.t)));
            st.record(TreeNode {
                parent,
                kind: RayKind::Shadow,
                depth,
                light: Some(li as u32),
                prim: blocker.map(|b| b.0),
                t: blocker.map_or(s.t_max, |b| b.1),
                weight: sc.weight,
                contribution: c,
            });
        }
    }
}

fn node(ray: &Ray, parent: Option<u32>, prim: Option<u32>, t: f32, c: Vec3) -> TreeNode {
    TreeNode { parent, kind: ray.kind, depth: ray.depth, light: None, prim, t, weight: ray.weight, contribution: c }
}

/// Trace every sample of one full-frame pixel, depositing into `st`'s exact film.
pub fn trace_pixel(tracer: &Tracer, cam: &PrimaryRays, x: u32, y: u32, spp: u32, st: &mut PathState) {
    for k in 0..spp {
        let (o, d) = cam.ray(x, y, k);
        let ray = Ray { o, d, weight: Vec3::ONE, sigma: Vec3::ZERO, depth: 1, kind: RayKind::Primary };
        tracer.trace(ray, st, None);
    }
}

/// Render the window of `opts` row by row (rows spread over rayon's threads).
pub fn render(scene: &Scene, opts: &RenderOptions) -> (Image, RayCounts) {
    let win = opts.window();
    let tracer = Tracer::new(scene, opts);
    let cam = PrimaryRays::new(scene.camera.frame(), opts.width, opts.height, opts.spp, opts.seed);
    let (w, h) = (win.x1 - win.x0, win.y1 - win.y0);
    let mut image = Image::new(w, h);
    let counts = image
        .pixels
        .par_chunks_mut(w.max(1) as usize)
        .enumerate()
        .map(|(row, out)| {
            let mut counts = RayCounts::default();
            if opts.is_cancelled() {
                return counts;
            }
            let y = win.y0 + row as u32;
            for (i, px) in out.iter_mut().enumerate() {
                let mut st =
                    PathState { sum: PixelSum::default(), counts: RayCounts::default(), tree: None, deepest: 0 };
                trace_pixel(&tracer, &cam, win.x0 + i as u32, y, opts.spp, &mut st);
                *px = st.sum.resolve(opts.spp).to_array();
                counts += st.counts;
            }
            opts.report_progress(w as u64, counts.total());
            counts
        })
        .reduce(RayCounts::default, |mut a, b| {
            a += b;
            a
        });
    (image, counts)
}

/// The ray tree of one pixel (all its samples) from the reference.
pub fn ray_tree(scene: &Scene, opts: &RenderOptions, x: u32, y: u32, sample: Option<u32>) -> (RayTree, Vec3) {
    let tracer = Tracer::new(scene, opts);
    let cam = PrimaryRays::new(scene.camera.frame(), opts.width, opts.height, opts.spp, opts.seed);
    let mut tree = RayTree::default();
    let mut st =
        PathState { sum: PixelSum::default(), counts: RayCounts::default(), tree: Some(&mut tree), deepest: 0 };
    let (o, d) = cam.ray(x, y, sample.unwrap_or(0));
    let ray = Ray { o, d, weight: Vec3::ONE, sigma: Vec3::ZERO, depth: 1, kind: RayKind::Primary };
    tracer.trace(ray, &mut st, None);
    let v = st.sum.resolve(1);
    (tree, v)
}

/// The size of one sample's ray tree without storing it: its rays (the
/// tree's nodes, shadow rays included) and its deepest ray (eye ray = 1).
/// Memory stays one ray path, whatever the depth.
pub fn tree_size(scene: &Scene, opts: &RenderOptions, x: u32, y: u32, sample: u32) -> (u64, u32) {
    let tracer = Tracer::new(scene, opts);
    let cam = PrimaryRays::new(scene.camera.frame(), opts.width, opts.height, opts.spp, opts.seed);
    let mut st = PathState { sum: PixelSum::default(), counts: RayCounts::default(), tree: None, deepest: 0 };
    let (o, d) = cam.ray(x, y, sample);
    let ray = Ray { o, d, weight: Vec3::ONE, sigma: Vec3::ZERO, depth: 1, kind: RayKind::Primary };
    tracer.trace(ray, &mut st, None);
    (st.counts.total(), st.deepest)
}
