//! Stage 2, intersect: the closest hit of every ray of a queue, eight rays
//! per kernel call.

use super::queues::{active, HitQueue, RayQueue};
use super::traverse::Traverser8;
use super::KernelStats;
use crate::lanes::F8;
use crate::vec::V3;

/// Closest hit of each ray in `rays`, written to `hits` by index.
pub fn intersect(tr: &Traverser8, rays: &RayQueue, hits: &mut HitQueue, stats: &mut KernelStats) {
    hits.resize(rays.len);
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
    stats.calls += 1;
    stats.rays += rays.len as u64;
    stats.blocks += rays.blocks() as u64;
}
