//! Stage 3, shade: turn a queue of hits into film deposits and the next
//! queues. Misses add `T ⊙ sky(D)`; hits add `T ⊙ (A ⊙ kd)` and append one
//! shadow ray per light that passes WHITTED.md §5's tests (carrying the
//! contribution it would add), a reflection ray with weight `T ⊙ (kr + kt·F)`
//! and a refraction ray with weight `T ⊙ kt·(1 − F)`.
//!
//! By [`crate::transport::shading::scatter`], the function the reference calls at each
//! hit: here its result is queued, there it is recursed on. Hits are shaded
//! eight at a time (a `Group`): each lane's surface point and material are
//! looked up per ray (a primitive's `surface_at` and the material table are
//! per primitive kind and per material), then orientation, Fresnel, light
//! sampling, Phong lobes and child rays run over `f32x8`, and each lane's
//! results are queued. A lane computes exactly the one-lane formula, so the
//! bits are those of the reference. A recorded ray tree is shaded ray by ray
//! (its nodes are numbered in visiting order).

use super::queues::{HitQueue, RayItem, RayQueue, ShadowItem, ShadowQueue, NO_PARENT};
use super::TreeLog;
use crate::frame::film::{deposit8, PixelSum};
use crate::frame::stats::{RayCounts, RayKind};
use crate::geometry::MISS;
use crate::math::lanes::{mask_first, F8, LANES};
use crate::math::optics::FresnelModel;
use crate::math::vec::{Vec3, Vec3x8, V3};
use crate::scene::{Background, Material, Scene};
use crate::transport::raytree::TreeNode;
use crate::transport::shading::{self, HitPoint, Surface};

/// Where shading writes: the film, and the queues of the next stages.
pub struct ShadeOut<'q> {
    pub film: &'q mut [PixelSum],
    /// One shadow queue per light.
    pub shadow: &'q mut [ShadowQueue],
    pub reflection: &'q mut RayQueue,
    pub refraction: &'q mut RayQueue,
}

/// Shade the rays `range` of `rays` (of one `kind`) at their hits in `hits`:
/// misses here; hits eight at a time (in a `Group`), or one at a time with
/// their ray-tree nodes when a tree is recorded.
#[allow(clippy::too_many_arguments)]
pub fn shade(
    scene: &Scene,
    max_depth: u32,
    kind: RayKind,
    rays: &RayQueue,
    range: std::ops::Range<usize>,
    hits: &HitQueue,
    out: &mut ShadeOut,
    counts: &mut RayCounts,
    tree: &mut TreeLog,
) {
    // One group per Fresnel model (`Schlick`, `Exact`).
    let mut groups: [Group; 2] = Default::default();
    let mut sky = Deposits::default();
    let end = range.end;
    // A constant sky: a whole block of misses deposits `T ⊙ sky` at once.
    let constant_sky = match (&scene.background, tree.is_none()) {
        (Background::Constant(c), true) => Some(V3::splat(*c)),
        _ => None,
    };
    let mut next = range.start;
    for i in range {
        if i < next {
            continue;
        }
        if let Some(c) = constant_sky {
            let b = i / LANES;
            if i % LANES == 0 && i + LANES <= end && hits.prim.blocks()[b].0 == [MISS; LANES] {
                deposit8(out.film, &rays.pixel.blocks()[b].0, (1 << LANES) - 1, rays.weight.load8(b).hadamard(c));
                next = i + LANES;
                continue;
            }
        }
        // A whole block of hits of one Fresnel model: shaded as a group
        // made straight from the queues' lane blocks.
        if tree.is_none() && i % LANES == 0 && i + LANES <= end {
            let b = i / LANES;
            if let Some(mut g) = block_group(scene, max_depth, rays, hits, b) {
                if kind == RayKind::Primary {
                    counts.primary_hits += LANES as u64;
                }
                if i + LANES + PREFETCH <= end {
                    for &p in &hits.prim.blocks()[b + 1].0 {
                        prefetch(scene, p);
                    }
                }
                flush(scene, &mut g, out);
                next = i + LANES;
                continue;
            }
        }
        // The primitive a later hit needs, fetched into cache ahead of time:
        // hits come in queue order, and each reads its primitive's record.
        if i + PREFETCH < end {
            prefetch(scene, hits.prim.get(i + PREFETCH));
        }
        let ray = rays.get(i);
        let hit = hits.get(i);
        /* miss: the sky */
        let Some(prim) = hit.hit() else {
            let c = ray.weight.hadamard(scene.background.eval(ray.d));
            match tree.as_mut() {
                Some(log) => {
                    out.film[ray.pixel as usize].deposit(c);
                    log.push(node(kind, &ray, None, f32::INFINITY, c), ray.weight);
                }
                None => sky.push(out.film, ray.pixel, c),
            }
            continue;
        };
        if kind == RayKind::Primary {
            counts.primary_hits += 1;
        }
        /* the surface */
        let at = HitPoint::at(scene, prim, ray.o, ray.d, (hit.t, hit.u, hit.v), ray.weight, ray.sigma);
        let spawn = ray.depth < max_depth;
        match tree.as_mut() {
            Some(log) => {
                let surface = Surface::at(scene.material_of(prim), at.p);
                shade1(scene, kind, &ray, prim, &at, &surface, spawn, out, log)
            }
            None => {
                // The group keeps the material's index, and the material's
                // values join the lanes when the group is shaded.
                let mi = scene.prim_material[prim as usize];
                let material = &scene.materials[mi as usize];
                let (model, kd) = (material.fresnel, material.kd_at(at.p));
                // One arm per group, so that each arm's lane stores go to
                // fixed places (indexing `groups` by the model made the
                // compiler select every store's address, ~4 instructions each).
                let g = match model {
                    FresnelModel::Schlick => {
                        groups[0].push(&at, mi, kd, &ray, spawn);
                        &mut groups[0]
                    }
                    FresnelModel::Exact => {
                        groups[1].push(&at, mi, kd, &ray, spawn);
                        &mut groups[1]
                    }
                };
                if g.n == LANES {
                    flush(scene, g, out);
                }
            }
        }
    }
    for g in groups.iter_mut() {
        if g.n > 0 {
            flush(scene, g, out);
        }
    }
    sky.flush(out.film);
}

/// Film deposits waiting to be made eight at a time ([`deposit8`]; the
/// film's sums do not depend on the order of deposits).
#[derive(Default)]
struct Deposits {
    n: usize,
    pixel: [u32; LANES],
    c: Lanes3,
}

impl Deposits {
    #[inline(always)]
    fn push(&mut self, film: &mut [PixelSum], pixel: u32, c: Vec3) {
        let l = self.n % LANES;
        (self.pixel[l], self.n) = (pixel, l + 1);
        self.c.set(l, c);
        if self.n == LANES {
            self.flush(film);
        }
    }
    #[inline(always)]
    fn flush(&mut self, film: &mut [PixelSum]) {
        deposit8(film, &self.pixel, (1 << self.n) - 1, self.c.load());
        self.n = 0;
    }
}

/// One hit by [`shading::scatter`] at `f32`, recording its ray-tree nodes
/// (the tree numbers nodes in visiting order, so a recorded tree is shaded
/// ray by ray).
#[allow(clippy::too_many_arguments)]
fn shade1(
    scene: &Scene,
    kind: RayKind,
    ray: &RayItem,
    prim: u32,
    at: &HitPoint<f32>,
    surface: &Surface<f32>,
    spawn: bool,
    out: &mut ShadeOut,
    log: &mut super::Recorder,
) {
    let sc = shading::scatter(at, surface, scene.ambient, spawn);
    /* ambient */
    out.film[ray.pixel as usize].deposit(sc.ambient);
    let me = log.push(node(kind, ray, Some(prim), at.t, sc.ambient), sc.weight);
    /* shadow rays */
    if sc.lit() {
        for (li, light) in scene.lights.iter().enumerate() {
            let s = sc.shadow_ray(light);
            if s.mask {
                let (o, d, t_max, contribution) = (s.o, s.d, s.t_max, s.contribution);
                let pixel = ray.pixel;
                out.shadow[li].push(ShadowItem { o, d, t_max, contribution, pixel, parent: me, light: li as u32 });
            }
        }
    }
    /* reflection, refraction */
    for (child, q) in [(sc.reflection, &mut *out.reflection), (sc.refraction, &mut *out.refraction)] {
        if child.mask {
            let (o, d, weight, sigma) = (child.o, child.d, child.weight, child.sigma);
            q.push(RayItem { o, d, weight, sigma, pixel: ray.pixel, depth: ray.depth + 1, parent: me });
        }
    }
}

fn node(kind: RayKind, ray: &RayItem, prim: Option<u32>, t: f32, c: Vec3) -> TreeNode {
    TreeNode {
        parent: (ray.parent != NO_PARENT).then_some(ray.parent),
        kind,
        depth: ray.depth,
        light: None,
        prim,
        t,
        weight: ray.weight,
        contribution: c,
    }
}

/// Eight lanes of a vector field, filled lane by lane.
#[derive(Clone, Copy, Default)]
struct Lanes3 {
    x: [f32; LANES],
    y: [f32; LANES],
    z: [f32; LANES],
}

impl Lanes3 {
    #[inline(always)]
    fn set(&mut self, l: usize, v: Vec3) {
        (self.x[l], self.y[l], self.z[l]) = (v.x, v.y, v.z);
    }
    #[inline(always)]
    fn load(&self) -> Vec3x8 {
        V3::new(F8::from(self.x), F8::from(self.y), F8::from(self.z))
    }
}

/// Hits waiting to be shaded together: up to eight, all of one Fresnel
/// model, stored lane by lane as they come. Lanes past `n` hold stale
/// values of earlier hits (or zeros); their masks are cleared.
#[derive(Default)]
struct Group {
    n: usize,
    p: Lanes3,
    ng: Lanes3,
    ns: Lanes3,
    d: Lanes3,
    weight: Lanes3,
    sigma: Lanes3,
    t: [f32; LANES],
    eps: [f32; LANES],
    /// The material's `kd` at the hit (a checker's colour there).
    kd: Lanes3,
    /// Index of the material, in `Scene::materials`.
    material: [u32; LANES],
    /// Mask lanes: within the depth cap.
    spawn: [f32; LANES],
    pixel: [u32; LANES],
    depth: [u32; LANES],
}

impl Group {
    #[inline(always)]
    fn push(&mut self, h: &HitPoint<f32>, material: u32, kd: Vec3, ray: &RayItem, spawn: bool) {
        // A group is flushed when full, so `n < LANES`; `% LANES` lets the
        // compiler drop the bounds check of each lane store.
        debug_assert!(self.n < LANES);
        let l = self.n % LANES;
        self.p.set(l, h.p);
        self.ng.set(l, h.ng);
        self.ns.set(l, h.ns);
        self.d.set(l, h.d);
        self.weight.set(l, h.weight);
        self.sigma.set(l, h.sigma);
        (self.t[l], self.eps[l]) = (h.t, h.eps);
        self.kd.set(l, kd);
        self.material[l] = material;
        self.spawn[l] = f32::from_bits(if spawn { u32::MAX } else { 0 });
        (self.pixel[l], self.depth[l]) = (ray.pixel, ray.depth);
        self.n = l + 1;
    }
}

/// Lane block `b` of `rays` as a full [`Group`], when all eight are hits
/// of materials of one Fresnel model (else `None`, and the block is shaded
/// hit by hit). Each lane holds what [`Group::push`] would store for its
/// hit, bit for bit: the surface point, normals and `ε` of its
/// [`HitPoint::at`], and `kd`, lane by lane; the ray's direction,
/// throughput, medium, pixel and depth, and the hit's `t`, as the queues'
/// blocks hold them (one copy of each block instead of eight lane loads
/// and stores).
#[inline(always)]
fn block_group(scene: &Scene, max_depth: u32, rays: &RayQueue, hits: &HitQueue, b: usize) -> Option<Group> {
    let prims = hits.prim.blocks()[b].0;
    if prims.contains(&MISS) {
        return None;
    }
    let material = prims.map(|p| scene.prim_material[p as usize]);
    let model = scene.materials[material[0] as usize].fresnel;
    if material.iter().any(|&m| scene.materials[m as usize].fresnel != model) {
        return None;
    }
    let lanes =
        |c: &super::queues::V3Column| Lanes3 { x: c.x.blocks()[b].0, y: c.y.blocks()[b].0, z: c.z.blocks()[b].0 };
    let (o, d) = (lanes(&rays.o), lanes(&rays.d));
    let (t, u, v) = (hits.t.blocks()[b].0, hits.u.blocks()[b].0, hits.v.blocks()[b].0);
    let depth = rays.depth.blocks()[b].0;
    let mut g = Group {
        n: LANES,
        d,
        weight: lanes(&rays.weight),
        sigma: lanes(&rays.sigma),
        t,
        material,
        spawn: depth.map(|k| f32::from_bits(if k < max_depth { u32::MAX } else { 0 })),
        pixel: rays.pixel.blocks()[b].0,
        depth,
        ..Group::default()
    };
    for l in 0..LANES {
        let at = |v: &Lanes3| Vec3::new(v.x[l], v.y[l], v.z[l]);
        let (weight, sigma) = (at(&g.weight), at(&g.sigma));
        let h = HitPoint::at(scene, prims[l] as u32, at(&o), at(&d), (t[l], u[l], v[l]), weight, sigma);
        g.p.set(l, h.p);
        g.ng.set(l, h.ng);
        g.ns.set(l, h.ns);
        g.eps[l] = h.eps;
        g.kd.set(l, scene.materials[material[l] as usize].kd_at(h.p));
    }
    Some(g)
}

/// Shade the group's hits in one [`shading::scatter`] call and queue what it sends on.
fn flush(scene: &Scene, g: &mut Group, out: &mut ShadeOut) {
    let n = g.n;
    g.n = 0;
    let live = mask_first(n);
    let spawn = live & F8::from(g.spawn);
    let hit = HitPoint {
        p: g.p.load(),
        ng: g.ng.load(),
        ns: g.ns.load(),
        d: g.d.load(),
        t: F8::from(g.t),
        weight: g.weight.load(),
        sigma: g.sigma.load(),
        eps: F8::from(g.eps),
    };
    let surface = surface8(&scene.materials, &g.material, n, g.kd.load(), live);
    let sc = shading::scatter::<F8>(&hit, &surface, scene.ambient, spawn);

    deposit8(out.film, &g.pixel, (1 << n) - 1, sc.ambient);
    if sc.lit() {
        for (li, light) in scene.lights.iter().enumerate() {
            let s = sc.shadow_ray(light);
            if !s.mask.any() {
                continue;
            }
            let bits = s.mask.move_mask() as u32;
            let (parent, light) = ([NO_PARENT; LANES], [li as u32; LANES]);
            out.shadow[li].append8(bits, s.o, s.d, s.t_max.to_array(), s.contribution, g.pixel, parent, light);
        }
    }
    for (child, q) in [(sc.reflection, &mut *out.reflection), (sc.refraction, &mut *out.refraction)] {
        if !child.mask.any() {
            continue;
        }
        let bits = child.mask.move_mask() as u32;
        let depth = g.depth.map(|k| k + 1);
        q.append8(bits, child.o, child.d, child.weight, child.sigma, g.pixel, depth, [NO_PARENT; LANES]);
    }
}

/// The lanes' surfaces as [`Surface::of`] gives each (`kd` already looked
/// up at the hits), the masks within `live`: in one call when the group's
/// `n` hits share one material (the common case), else lane by lane.
#[inline(always)]
fn surface8(materials: &[Material], index: &[u32; LANES], n: usize, kd: Vec3x8, live: F8) -> Surface<F8> {
    let mut s = if index[..n].iter().all(|&m| m == index[0]) {
        Surface::of(&materials[index[0] as usize], kd)
    } else {
        let s: [Surface<f32>; LANES] = std::array::from_fn(|l| Surface::of(&materials[index[l] as usize], Vec3::ZERO));
        let v3 = |f: fn(&Surface<f32>) -> Vec3| {
            let mut v = Lanes3::default();
            for (l, s) in s.iter().enumerate() {
                v.set(l, f(s));
            }
            v.load()
        };
        let flag = |f: fn(&Surface<f32>) -> bool| {
            F8::from(s.each_ref().map(|s| f32::from_bits(if f(s) { u32::MAX } else { 0 })))
        };
        Surface {
            kd,
            ks: v3(|s| s.ks),
            shininess: F8::from(s.each_ref().map(|s| s.shininess)),
            kr: v3(|s| s.kr),
            kt: v3(|s| s.kt),
            ior: F8::from(s.each_ref().map(|s| s.ior)),
            sigma: v3(|s| s.sigma),
            fresnel: s[0].fresnel,
            dielectric: flag(|s| s.dielectric),
            glossy: flag(|s| s.glossy),
            lit: flag(|s| s.lit),
        }
    };
    (s.dielectric, s.glossy, s.lit) = (s.dielectric & live, s.glossy & live, s.lit & live);
    s
}

/// How many hits ahead [`shade`] fetches a primitive's record.
const PREFETCH: usize = 8;

/// Ask the CPU to bring primitive `prim`'s record into cache (a hint that
/// changes no value; nothing on targets without the instruction).
#[inline(always)]
fn prefetch(scene: &Scene, prim: i32) {
    #[cfg(target_arch = "x86_64")]
    if let Some(p) = usize::try_from(prim).ok().and_then(|i| scene.prims.get(i)) {
        // SAFETY: a prefetch reads nothing and cannot fault; SSE is part of x86-64.
        unsafe { std::arch::x86_64::_mm_prefetch::<{ std::arch::x86_64::_MM_HINT_T0 }>(p as *const _ as *const i8) }
    }
    #[cfg(not(target_arch = "x86_64"))]
    let _ = (scene, prim);
}
