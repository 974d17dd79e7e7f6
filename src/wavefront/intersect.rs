//! Stage 2, intersect: the closest hit of every ray of a queue, by one of
//! three kernels ([`Kernel`]); and the large-packet form of the shadow
//! stage's any-hit query.

use super::packet64::{Traverser64, GROUPS};
use super::queues::{active, HitQueue, OcclusionQueue, RayQueue, ShadowQueue};
use super::traverse::{RayBlock, Traverser8, WideEntry};
use super::KernelStats;
use crate::frame::options::Traversal;
use crate::geometry::Ray;
use crate::geometry::{RayHit1, RayHit8, MISS};
use crate::math::lanes::{hmax, hmin, mask_lane, F8, I8, LANES};
use crate::math::vec::V3;

/// How a queue's rays are traversed. The answers are the same bit for bit.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Kernel {
    /// 8-ray packets over the binary BVH ([`Traverser8::intersect8`]).
    Packet8,
    /// One ray at a time over the 8-wide BVH ([`Traverser8::intersect1`]).
    Ray1,
    /// Up to 64-ray packets over the 8-wide BVH ([`Traverser64::intersect64`]).
    Packet64,
    /// Per 8-ray block: the blocks whose rays are [`coherent`] gathered,
    /// up to [`GROUPS`] at a time in queue order, into packets over the
    /// 8-wide BVH ([`Traverser64::intersect64`]); the others ray by ray over
    /// the 8-wide BVH (the switch of Benthin et al. 2012, decided per block).
    /// A block of shadow rays must also have [`near_origins`] ([`shadow_packet`]).
    Switch,
}

impl Kernel {
    /// The name the statistics report.
    pub fn name(self) -> &'static str {
        match self {
            Kernel::Packet8 => "packet",
            Kernel::Ray1 => "ray",
            Kernel::Packet64 => "packet64",
            Kernel::Switch => "switch",
        }
    }
}

/// Closest hit of each ray in `rays`, written to `hits` by index.
pub fn intersect(
    tr: &Traverser8,
    tr64: &Traverser64,
    rays: &RayQueue,
    hits: &mut HitQueue,
    stats: &mut KernelStats,
    kernel: Kernel,
) {
    hits.resize(rays.len);
    match kernel {
        Kernel::Ray1 => {
            let mut stack = tr.wide_stack();
            for b in 0..rays.blocks() {
                single_block(tr, rays, b, &RayBlock::new(rays.o.load8(b), rays.d.load8(b)), hits, &mut stack, stats);
            }
        }
        Kernel::Packet8 => packets(tr, rays, hits, stats),
        Kernel::Switch => grouped(tr, tr64, rays, hits, stats, true),
        Kernel::Packet64 => grouped(tr, tr64, rays, hits, stats, false),
    }
    stats.calls += 1;
    stats.rays += rays.len as u64;
    stats.blocks += rays.blocks() as u64;
}

/// The closest hits of lane block `b` of `rays` (set up as `block`) ray by
/// ray over the 8-wide BVH. Padding lanes past the queue's end get a miss,
/// as the packet kernels' inactive lanes do.
#[inline(always)]
fn single_block(
    tr: &Traverser8,
    rays: &RayQueue,
    b: usize,
    block: &RayBlock,
    hits: &mut HitQueue,
    stack: &mut Vec<WideEntry>,
    stats: &mut KernelStats,
) {
    for l in 0..LANES {
        let i = b * LANES + l;
        let h = if i < rays.len {
            tr.intersect1_lane(block, l, f32::INFINITY, stack, &mut stats.work)
        } else {
            RayHit1::miss(f32::INFINITY)
        };
        hits.set(i, h);
    }
}

/// The shadow rays of lane block `b` of `q` (set up as `block`) ray by ray
/// over the 8-wide BVH, each first tested against the primitive that
/// blocked the previous single ray to the same light
/// ([`Traverser8::occluded1_cached_lane`]); `run` is that light and its
/// blocker, carried from block to block.
#[allow(clippy::too_many_arguments)]
#[inline(always)]
pub fn single_shadow_block(
    tr: &Traverser8,
    q: &ShadowQueue,
    b: usize,
    block: &RayBlock,
    run: &mut (u32, i32),
    occ: &mut OcclusionQueue,
    stack: &mut Vec<WideEntry>,
    stats: &mut KernelStats,
) {
    let (light, last) = run;
    for i in b * LANES..((b + 1) * LANES).min(q.len) {
        if q.light.get(i) != *light {
            (*light, *last) = (q.light.get(i), MISS);
        }
        let (l, t_max) = (i % LANES, q.t_max.get(i));
        let blocked = tr.occluded1_cached_lane(block, l, t_max, last, stack, &mut stats.work);
        occ.blocked.set(i, blocked as u32);
    }
}

/// Largest extent, on any axis, of the unit directions of a block that
/// [`coherent`] still sends as a packet. Measured on the SPD scenes
/// (PERF.md §13): reflections off flat facets (gears_s4) stay well inside
/// it and are fastest as packets; off curved spheres (balls_s4) they spread
/// past it and are fastest ray by ray.
pub const PACKET_SPREAD: f32 = 0.6;

/// Whether the active lanes (`act`) of the unit directions `d` are
/// coherent enough for a packet: on each axis their signs are alike and
/// their components lie within [`PACKET_SPREAD`] of each other. A packet
/// whose rays part ways soon keeps only a lane or two busy per node.
#[inline(always)]
pub fn coherent(d: &V3<F8>, act: F8) -> bool {
    let a = act.move_mask();
    [d.x, d.y, d.z].iter().all(|c| {
        let neg = c.move_mask() & a;
        (neg == 0 || neg == a) && extent(*c, act) <= PACKET_SPREAD
    })
}

/// Whether the active lanes (`act`) of the origins `o` lie within `limit`
/// of each other on every axis (the shadow switch's second test).
#[inline(always)]
pub fn near_origins(o: &V3<F8>, act: F8, limit: f32) -> bool {
    [o.x, o.y, o.z].iter().all(|c| extent(*c, act) <= limit)
}

/// `max − min` of the active lanes (`act`) of `c`.
#[inline(always)]
fn extent(c: F8, act: F8) -> f32 {
    hmax(act.blend(c, F8::splat(f32::NEG_INFINITY))) - hmin(act.blend(c, F8::splat(f32::INFINITY)))
}

/// Whether the switch sends a block of shadow rays (origins `o`,
/// directions `d`, active lanes `act`) as part of a 64-ray packet: its
/// directions are [`coherent`] and its origins [`near_origins`] within
/// [`Traverser8::packet_origin_spread`].
#[inline(always)]
pub fn shadow_packet(tr: &Traverser8, o: &V3<F8>, d: &V3<F8>, act: F8) -> bool {
    coherent(d, act) && near_origins(o, act, tr.packet_origin_spread())
}

/// Eight rays per traversal: packets.
fn packets(tr: &Traverser8, rays: &RayQueue, hits: &mut HitQueue, stats: &mut KernelStats) {
    for b in 0..rays.blocks() {
        let act = active(rays.len, b);
        let h = tr.intersect8(rays.o.load8(b), rays.d.load8(b), F8::splat(f32::INFINITY), act, &mut stats.work);
        hits.t.store8(b, h.t);
        hits.u.store8(b, h.u);
        hits.v.store8(b, h.v);
        hits.prim.store8(b, h.prim);
    }
}

/// Closest hits in packets of up to [`GROUPS`] lane blocks over the 8-wide
/// BVH, gathered in queue order: every block ([`Kernel::Packet64`]), or with
/// `switch` only the [`coherent`] ones, the others ray by ray over the
/// 8-wide BVH ([`Kernel::Switch`]).
fn grouped(
    tr: &Traverser8,
    tr64: &Traverser64,
    rays: &RayQueue,
    hits: &mut HitQueue,
    stats: &mut KernelStats,
    switch: bool,
) {
    let mut stack = tr.wide_stack();
    let zero = Ray::new(V3::new(F8::ZERO, F8::ZERO, F8::ZERO), V3::new(F8::ONE, F8::ONE, F8::ONE));
    let mut r = [zero; GROUPS];
    let mut act = [F8::ZERO; GROUPS];
    let mut at = [0usize; GROUPS];
    let t_max = [F8::splat(f32::INFINITY); GROUPS];
    let miss = RayHit8 { t: F8::ZERO, u: F8::ZERO, v: F8::ZERO, prim: I8::splat(MISS) };
    let mut best = [miss; GROUPS];
    let mut n = 0;
    let blocks = rays.blocks();
    for b in 0..=blocks {
        if b < blocks {
            let (a, d) = (active(rays.len, b), rays.d.load8(b));
            if switch && !coherent(&d, a) {
                stats.switched_blocks += 1;
                single_block(tr, rays, b, &RayBlock::new(rays.o.load8(b), d), hits, &mut stack, stats);
                continue;
            }
            (r[n], act[n], at[n]) = (Ray::new(rays.o.load8(b), d), a, b);
            n += 1;
        }
        if n == GROUPS || (b == blocks && n > 0) {
            tr64.intersect64(&r[..n], &t_max[..n], &act[..n], &mut best[..n], &mut stats.work);
            for (h, &b) in best[..n].iter().zip(&at[..n]) {
                hits.t.store8(b, h.t);
                hits.u.store8(b, h.u);
                hits.v.store8(b, h.v);
                hits.prim.store8(b, h.prim);
            }
            n = 0;
        }
    }
}

/// The shadow stage's any-hit query in packets of up to [`GROUPS`] lane
/// blocks over the 8-wide BVH, gathered in queue order, as `grouped`
/// gathers closest-hit queries (with `switch`, ray by ray the blocks whose
/// directions are not [`coherent`] or whose origins are not [`near_origins`]:
/// on balls_s4 and rings_s7 that test saved 17% and 12% of a frame's
/// instructions, PERF.md §15; those rays test the blocker of the previous
/// single ray to their light first, as [`Traverser8::occluded1_cached`]
/// does; each packet tests first the primitive that blocked every lane of
/// the packet before it, [`Traverser64::occluded64_cached`]): `occ.blocked[i]`
/// is 1 where ray `i` is blocked below its `tmax`.
pub fn occluded_grouped(
    tr: &Traverser8,
    tr64: &Traverser64,
    q: &ShadowQueue,
    occ: &mut OcclusionQueue,
    stats: &mut KernelStats,
    switch: bool,
) {
    let mut stack = tr.wide_stack();
    let zero = Ray::new(V3::new(F8::ZERO, F8::ZERO, F8::ZERO), V3::new(F8::ONE, F8::ONE, F8::ONE));
    let mut r = [zero; GROUPS];
    let mut act = [F8::ZERO; GROUPS];
    let mut t_max = [F8::ZERO; GROUPS];
    let mut at = [0usize; GROUPS];
    let mut blocked = [F8::ZERO; GROUPS];
    let mut n = 0;
    let mut run = (u32::MAX, MISS);
    // The last blocker of a packet, tested first by the next (any light's:
    // the queue holds one light's rays together).
    let mut last = u32::MAX;
    let blocks = q.blocks();
    for b in 0..=blocks {
        if b < blocks {
            let (a, d) = (active(q.len, b), q.d.load8(b));
            if switch && !shadow_packet(tr, &q.o.load8(b), &d, a) {
                stats.switched_blocks += 1;
                let block = RayBlock::new(q.o.load8(b), d);
                single_shadow_block(tr, q, b, &block, &mut run, occ, &mut stack, stats);
                continue;
            }
            (r[n], act[n], t_max[n], at[n]) = (Ray::new(q.o.load8(b), d), a, q.t_max.load8(b), b);
            n += 1;
        }
        if n == GROUPS || (b == blocks && n > 0) {
            tr64.occluded64_cached(&r[..n], &t_max[..n], &act[..n], &mut blocked[..n], &mut last, &mut stats.work);
            for (m, &b) in blocked[..n].iter().zip(&at[..n]) {
                for lane in 0..LANES {
                    let i = b * LANES + lane;
                    if i < q.len {
                        occ.blocked.set(i, mask_lane(*m, lane) as u32);
                    }
                }
            }
            n = 0;
        }
    }
}

/// The kernel of each kind of queue, as `--traversal` picks them.
#[derive(Clone, Copy, Debug)]
pub struct Kernels {
    pub primary: Kernel,
    pub secondary: Kernel,
    /// Shadow rays of primary hits: coherent, like their eye rays.
    pub primary_shadow: Kernel,
    /// Shadow rays of reflection and refraction hits.
    pub secondary_shadow: Kernel,
}

impl Kernels {
    /// `Auto`: large packets for primary rays and their shadow rays (as
    /// coherent as their eye rays), and for secondary and shadow rays of
    /// secondary hits large packets of the blocks whose rays are coherent
    /// and single rays for the others ([`Kernel::Switch`]), or single rays
    /// throughout where `secondary_by_ray` (large trees).
    pub fn new(traversal: Traversal, secondary_by_ray: bool) -> Self {
        let all = |k| Kernels { primary: k, secondary: k, primary_shadow: k, secondary_shadow: k };
        match traversal {
            Traversal::Packet => all(Kernel::Packet8),
            Traversal::Ray => all(Kernel::Ray1),
            Traversal::Packet64 => all(Kernel::Packet64),
            Traversal::Auto => {
                let secondary = if secondary_by_ray { Kernel::Ray1 } else { Kernel::Switch };
                Kernels {
                    primary: Kernel::Packet64,
                    secondary,
                    primary_shadow: Kernel::Packet64,
                    secondary_shadow: secondary,
                }
            }
        }
    }
}
