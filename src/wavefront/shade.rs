//! Stage 3, shade: turn a queue of hits into film deposits and the next
//! queues. Misses add `T ⊙ sky(D)`; hits add `T ⊙ (A ⊙ kd)` and append one
//! shadow ray per light that passes WHITTED.md §5's tests (carrying the
//! contribution it would add), a reflection ray with weight `T ⊙ (kr + kt·F)`
//! and a refraction ray with weight `T ⊙ kt·(1 − F)`.
//!
//! Per ray, in scalar, with the shared formulas of [`crate::shading`]: the
//! work here is a handful of dot products per ray, against the hundreds of
//! intersection tests before it, and the `powf`/`exp` calls must be scalar
//! anyway.

use super::queues::{HitQueue, RayQueue, ShadowQueue};
use super::TreeLog;
use crate::film::PixelSum;
use crate::optics::reflect;
use crate::raytree::TreeNode;
use crate::scene::Scene;
use crate::shading::{self, Dielectric};
use crate::stats::{RayCounts, RayKind};
use crate::vec::{dot, Vec3, V3};

/// Where shading writes: the film, and the queues of the next stages.
pub struct ShadeOut<'q> {
    pub film: &'q mut [PixelSum],
    pub shadow: &'q mut ShadowQueue,
    pub reflection: &'q mut RayQueue,
    pub refraction: &'q mut RayQueue,
}

/// Shade the rays `range` of `rays` (of one `kind`) at their hits in `hits`.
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
    for i in range {
        let o = V3::new(rays.ox.get(i), rays.oy.get(i), rays.oz.get(i));
        let d = V3::new(rays.dx.get(i), rays.dy.get(i), rays.dz.get(i));
        let weight_in = V3::new(rays.tr.get(i), rays.tg.get(i), rays.tb.get(i));
        let sigma = V3::new(rays.sr.get(i), rays.sg.get(i), rays.sb.get(i));
        let pixel = rays.pixel.get(i);
        let depth = rays.depth.get(i);
        let parent = rays.parent.get(i);
        let prim = hits.prim.get(i);
        let film = &mut out.film[pixel as usize];

        /* miss: the sky */
        if prim == u32::MAX {
            let c = weight_in.hadamard(scene.background.eval(d));
            film.deposit(c);
            if let Some(log) = tree.as_mut() {
                log.push(node(kind, depth, parent, None, f32::INFINITY, weight_in, c), weight_in);
            }
            continue;
        }
        if kind == RayKind::Primary {
            counts.primary_hits += 1;
        }

        /* the surface */
        let t = hits.t.get(i);
        let m = scene.material_of(prim);
        let sp = scene.prims[prim as usize].surface_at(o, d, t, hits.u.get(i), hits.v.get(i));
        let weight = shading::attenuate(weight_in, sigma, t);
        let or = shading::orient(sp.ng, sp.ns, d, m.is_dielectric());
        let kd = m.kd_at(sp.p);

        /* ambient */
        let amb = weight.hadamard(shading::ambient(scene.ambient, kd));
        film.deposit(amb);
        let me = match tree.as_mut() {
            Some(log) => log.push(node(kind, depth, parent, Some(prim), t, weight_in, amb), weight),
            None => u32::MAX,
        };

        /* shadow rays */
        let eps = scene.epsilon(sp.p);
        if m.casts_shadow_rays() {
            for (li, light) in scene.lights.iter().enumerate() {
                let (l, dist, e) = shading::light_sample(light, sp.p);
                let ndl = dot(or.n, l);
                if !(ndl > 0.0) {
                    continue;
                }
                let c = weight.hadamard(shading::light_contribution(kd, m, or.n, l, ndl, d, e));
                let so = shading::offset(sp.p, or.ng, eps, l);
                out.shadow.push(so.x, so.y, so.z, l.x, l.y, l.z, dist - eps, c.x, c.y, c.z, pixel, me, li as u32);
            }
        }

        if depth + 1 > max_depth {
            continue;
        }
        /* reflection */
        let de = m.is_dielectric().then(|| Dielectric::at(m, or.n, d, or.entering));
        let f = de.map_or(0.0, |x| x.fresnel);
        let w = shading::reflection_weight(m, f);
        if w.is_nonzero() {
            let rd = reflect(d, or.n);
            let ro = shading::offset(sp.p, or.ng, eps, rd);
            push_ray(out.reflection, ro, rd, weight.hadamard(w), sigma, pixel, depth + 1, me);
        }
        /* refraction */
        if let Some(de) = de {
            if !de.tir() {
                let w = shading::refraction_weight(m, f);
                if w.is_nonzero() {
                    let td = shading::refracted_direction(d, or.n, &de);
                    let to = shading::offset(sp.p, or.ng, eps, td);
                    let s = shading::refracted_sigma(m, or.entering);
                    push_ray(out.refraction, to, td, weight.hadamard(w), s, pixel, depth + 1, me);
                }
            }
        }
    }
}

#[allow(clippy::too_many_arguments)]
#[inline(always)]
fn push_ray(q: &mut RayQueue, o: Vec3, d: Vec3, w: Vec3, s: Vec3, pixel: u32, depth: u32, parent: u32) {
    q.push(o.x, o.y, o.z, d.x, d.y, d.z, w.x, w.y, w.z, s.x, s.y, s.z, pixel, depth, parent);
}

fn node(kind: RayKind, depth: u32, parent: u32, prim: Option<u32>, t: f32, w: Vec3, c: Vec3) -> TreeNode {
    TreeNode {
        parent: (parent != u32::MAX).then_some(parent),
        kind,
        depth,
        light: None,
        prim,
        t,
        weight: w,
        contribution: c,
    }
}
