//! Stage 2, intersect: the closest hit of every ray of a queue, eight rays
//! per kernel call.

use super::queues::{active, HitQueue, RayQueue};
use super::traverse::{Hit1, Traverser8};
use super::KernelStats;
use crate::lanes::F8;
use crate::lanes::LANES;
use crate::vec::V3;

/// Closest hit of each ray in `rays`, written to `hits` by index.
pub fn intersect(tr: &Traverser8, rays: &RayQueue, hits: &mut HitQueue, stats: &mut KernelStats, by_ray: bool) {
    hits.resize(rays.len);
    if by_ray {
        let mut stack = tr.wide_stack();
        for i in 0..rays.blocks() * LANES {
            let h = if i < rays.len {
                let o = V3::new(rays.ox.get(i), rays.oy.get(i), rays.oz.get(i));
                let d = V3::new(rays.dx.get(i), rays.dy.get(i), rays.dz.get(i));
                tr.closest_by_ray(o, d, f32::INFINITY, &mut stack, &mut stats.work)
            } else {
                Hit1 { t: f32::INFINITY, u: 0.0, v: 0.0, prim: -1 }
            };
            hits.t.set(i, h.t);
            hits.u.set(i, h.u);
            hits.v.set(i, h.v);
            hits.prim.set(i, h.prim as u32);
        }
    } else {
        packets(tr, rays, hits, stats);
    }
    stats.calls += 1;
    stats.rays += rays.len as u64;
    stats.blocks += rays.blocks() as u64;
}

/// Eight rays per traversal: packets.
fn packets(tr: &Traverser8, rays: &RayQueue, hits: &mut HitQueue, stats: &mut KernelStats) {
    for b in 0..rays.blocks() {
        let o = V3::new(rays.ox.load8(b), rays.oy.load8(b), rays.oz.load8(b));
        let d = V3::new(rays.dx.load8(b), rays.dy.load8(b), rays.dz.load8(b));
        let act = active(rays.len, b);
        let h = tr.closest8(o, d, F8::splat(f32::INFINITY), act, &mut stats.work);
        hits.t.store8(b, h.t);
        hits.u.store8(b, h.u);
        hits.v.store8(b, h.v);
        hits.prim.store8(b, h.prim);
    }
}
