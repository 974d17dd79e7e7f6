//! Large packets: up to [`PACKET`] coherent rays (eight groups of
//! [`LANES`]) traced together through the 8-wide BVH
//! ([`crate::accel::wide`]), for primary rays and the shadow rays of
//! coherent packets.
//!
//! Per wide node the packet pays one conservative interval test of its
//! eight child boxes (Reshetov, Soupikov and Hurley 2005), one exact slab
//! test of its first active ray against the eight boxes, and, only for
//! children that the interval test keeps but that ray misses, a scan of the
//! packet's groups for the first one that enters (the first-active index of
//! Wald et al. 2007 and Overbeck et al. 2008, at group granularity). A child
//! is entered with that first group; groups before it stay out of the whole
//! subtree. Leaves test each entering group, eight rays against one
//! primitive, with the shared formula ([`crate::geometry::Shape::intersect`])
//! and the one tie rule ([`crate::geometry::closer`], through [`RayHit8::offer`]), after each group culls the leaf's
//! primitive boxes with its own interval bounds. When the packet loses
//! coherence the interval test stops culling and the per-group scans take
//! over; a packet whose directions have mixed signs on every axis (so no
//! axis bounds anything) goes ray by ray through the 8-wide tree instead
//! (Benthin et al. 2012). The cost degrades, never the answer.
//!
//! **Exactness.** A ray skips a subtree only when (a) its own slab test
//! ([`slab`], with its own best `t`) rejected an ancestor, or (b) the
//! interval test culled it, which implies (a) for every ray of the packet
//! ([`PacketBounds::cull`]). Both are the pruning rule of WHITTED.md §3
//! (a node is skipped only when entered strictly beyond the ray's best `t`,
//! and every primitive's hits lie inside its leaf's interval), so the
//! answer is the brute-force one, bit for bit, in any visiting order.

use super::traverse::{RayBlock, TraversalCounters, Traverser8};
use crate::accel::bvh::Bvh;
use crate::accel::wide::{meta_count, WideNode, SLOT_LANES, SLOT_SPHERES, SLOT_TRIANGLES, SLOT_USED, WIDTH};
#[cfg(doc)]
use crate::geometry::slab::node_planes;
use crate::geometry::slab::{node_limit, scale_out, slab, slab_planes, Corners, NODE_FLOOR};
use crate::geometry::{
    intersect_cone_lanes, intersect_sphere_lanes, intersect_triangle_lanes_from, intersect_triangle_rays_from,
    Candidate, ConeLanes, Ray, RayHit8,
};
use crate::math::lanes::{hmax, hmax8, hmin8, Real, F8, I8, LANES};
use crate::math::vec::V3;
use crate::scene::Scene;

/// Rays per large packet.
pub const PACKET: usize = 64;
/// Groups of [`LANES`] rays per large packet.
pub const GROUPS: usize = PACKET / LANES;

/// The packet's rays as intervals, per axis, for the conservative cull:
/// origins in `[o_lo, o_hi]`, reciprocal directions in `[inv_lo, inv_hi]`.
///
/// An axis is *usable* when every active ray has a finite origin and a
/// finite, non-zero `1/D` of one sign there (so every ray picks the same
/// near plane, and no ray's plane distance is NaN); other axes limit
/// nothing. Then per usable axis, with `x = near − o` (rounded) and
/// `t = x · inv` (rounded), rounding is monotonic in each operand, so the
/// smallest `t_near` of any ray is at a corner of the intervals:
/// `min(x_lo · inv_lo, x_lo · inv_hi)` for `inv > 0`, with
/// `x_lo = near − o_hi` (and mirrored for `inv < 0`); likewise the largest
/// `t_far`, computed with the corners moved out by
/// [`scale_out`]. The packet's entry bound `E = max L_a` is at most every
/// ray's own entry, and its exit bound `X = min U_a` at least every ray's
/// own far distance of [`node_planes`], so the test of [`node_planes`]
/// on `E` and `X` passes whenever it passes for some ray of the packet.
#[derive(Clone, Copy, Debug)]
pub struct PacketBounds {
    usable: [bool; 3],
    /// `1/D < 0` on the axis: the boxes' `max` planes are the near ones.
    neg: [bool; 3],
    /// `usable` and `neg` as lane masks' bits (all ones or zero), for the
    /// cull's selects: branches on them were mispredicted as packets of
    /// different directions alternate (15% of `intersect64`'s simulated
    /// mispredictions on tetra_s6's eye rays, `callgrind --branch-sim=yes`).
    use_bits: [u32; 3],
    neg_bits: [u32; 3],
    /// The origin that makes `near − o` smallest in `t`: `o_hi` for
    /// `inv > 0`, `o_lo` for `inv < 0`; and the one that makes `far − o`
    /// largest in `t`.
    o_enter: [f32; 3],
    o_exit: [f32; 3],
    inv_lo: [f32; 3],
    inv_hi: [f32; 3],
    /// `scale_out` of `inv_lo` and `inv_hi`, for the far planes.
    far_lo: [f32; 3],
    far_hi: [f32; 3],
}

/// The extents of some rays' origins and reciprocal directions per axis,
/// from which [`PacketBounds`] are made: a group's or a packet's, found
/// with vector operations (lane-wise over the groups, then across lanes).
#[derive(Clone, Copy, Debug)]
pub struct RayExtents {
    o_lo: [f32; 3],
    o_hi: [f32; 3],
    inv_lo: [f32; 3],
    inv_hi: [f32; 3],
    /// Every ray's origin and `1/D` are finite on the axis (no NaN, no ±∞).
    finite: [bool; 3],
}

impl RayExtents {
    /// No rays.
    #[cfg(test)]
    const EMPTY: RayExtents = RayExtents {
        o_lo: [f32::INFINITY; 3],
        o_hi: [f32::NEG_INFINITY; 3],
        inv_lo: [f32::INFINITY; 3],
        inv_hi: [f32::NEG_INFINITY; 3],
        finite: [true; 3],
    };

    /// The active lanes `act` (a float mask) of the group `r`.
    pub fn of_group(r: &Ray<F8>, act: F8) -> Self {
        Self::of_groups(std::slice::from_ref(r), std::slice::from_ref(&act))
    }

    /// The active lanes `active[g]` of all the groups `rays[g]` at once:
    /// axis by axis, the groups' values are reduced lane-wise (five
    /// accumulators, so nothing spills), then across the lanes once for
    /// all axes. A lane's `(o − o) + (1/D − 1/D)` is `+0` when both are
    /// finite and NaN otherwise (∞ − ∞ is NaN): the sum over the active
    /// lanes finds a non-finite value without a comparison per value.
    pub fn of_groups(rays: &[Ray<F8>], active: &[F8]) -> Self {
        let inf = F8::splat(f32::INFINITY);
        let (mut lo, mut hi, mut finite) = ([inf; 8], [-inf; 8], [true; 3]);
        for a in 0..3 {
            let (mut ol, mut oh, mut il, mut ih, mut bad) = (inf, -inf, inf, -inf, F8::ZERO);
            for (r, &act) in rays.iter().zip(active) {
                let (o, i) = ([r.o.x, r.o.y, r.o.z][a], [r.inv.x, r.inv.y, r.inv.z][a]);
                ol = F8::select(act, o, inf).min_cs(ol);
                oh = F8::select(act, o, -inf).max_cs(oh);
                il = F8::select(act, i, inf).min_cs(il);
                ih = F8::select(act, i, -inf).max_cs(ih);
                // `x − x` on purpose: +0 for finite `x`, NaN for ±∞ and NaN.
                #[allow(clippy::eq_op)]
                let finite_zero = (o - o) + (i - i);
                bad += F8::select(act, finite_zero, F8::ZERO);
            }
            (lo[a], hi[a], lo[3 + a], hi[3 + a]) = (ol, oh, il, ih);
            finite[a] = F8::mask_all(bad.eq(F8::ZERO));
        }
        let (l, h) = (hmin8(lo).to_array(), hmax8(hi).to_array());
        RayExtents {
            o_lo: [l[0], l[1], l[2]],
            o_hi: [h[0], h[1], h[2]],
            inv_lo: [l[3], l[4], l[5]],
            inv_hi: [h[3], h[4], h[5]],
            finite,
        }
    }

    /// The extents of both sets of rays (the definition
    /// [`Self::of_groups`] is tested against).
    #[cfg(test)]
    pub fn merge(&self, o: &Self) -> Self {
        let f = |x: [f32; 3], y: [f32; 3], g: fn(f32, f32) -> f32| std::array::from_fn(|a| g(x[a], y[a]));
        RayExtents {
            o_lo: f(self.o_lo, o.o_lo, |x, y| x.min_cs(y)),
            o_hi: f(self.o_hi, o.o_hi, |x, y| x.max_cs(y)),
            inv_lo: f(self.inv_lo, o.inv_lo, |x, y| x.min_cs(y)),
            inv_hi: f(self.inv_hi, o.inv_hi, |x, y| x.max_cs(y)),
            finite: std::array::from_fn(|a| self.finite[a] && o.finite[a]),
        }
    }

    /// The interval bounds of these rays. An axis is usable when its values
    /// are finite and `1/D` is of one sign, never zero: all above 0
    /// (`inv_lo > 0`) or all below (`inv_hi < 0`; −0 is neither), and
    /// there is a ray (`inv_lo ≤ inv_hi`).
    pub fn bounds(&self) -> PacketBounds {
        let mut b = PacketBounds {
            usable: [false; 3],
            neg: [false; 3],
            use_bits: [0; 3],
            neg_bits: [0; 3],
            o_enter: [0.0; 3],
            o_exit: [0.0; 3],
            inv_lo: self.inv_lo,
            inv_hi: self.inv_hi,
            far_lo: self.inv_lo.map(scale_out),
            far_hi: self.inv_hi.map(scale_out),
        };
        for a in 0..3 {
            let (lo, hi) = (self.inv_lo[a], self.inv_hi[a]);
            b.usable[a] = self.finite[a] && lo <= hi && (lo > 0.0 || hi < 0.0);
            b.neg[a] = hi < 0.0;
            (b.use_bits[a], b.neg_bits[a]) = ((b.usable[a] as u32).wrapping_neg(), (b.neg[a] as u32).wrapping_neg());
            (b.o_enter[a], b.o_exit[a]) =
                if b.neg[a] { (self.o_lo[a], self.o_hi[a]) } else { (self.o_hi[a], self.o_lo[a]) };
        }
        b
    }
}

impl PacketBounds {
    /// The bounds of the active lanes (`active[g]`, a float mask per group)
    /// of `rays`.
    pub fn new(rays: &[Ray<F8>], active: &[F8]) -> Self {
        RayExtents::of_groups(rays, active).bounds()
    }

    /// No axis bounds anything (every axis has mixed signs or a ray not finite there).
    pub fn unusable(&self) -> bool {
        !self.usable.iter().any(|&u| u)
    }

    /// The children of `node` that some ray of the packet may enter no later
    /// than its best `t` (`limit` is [`node_limit`] of the largest best `t`
    /// of its rays), as bits, and the packet's lower bound on the entry
    /// distance per slot. A slot whose bit is clear is rejected by every
    /// ray's own [`node_planes`] test, and so by its [`slab_planes`] test.
    #[inline(always)]
    pub fn cull(&self, node: &WideNode, limit: f32) -> (u32, F8) {
        let v = |p: &[[f32; WIDTH]; 3]| [F8::from(p[0]), F8::from(p[1]), F8::from(p[2])];
        let (hit, enter) = self.cull_boxes(v(&node.min), v(&node.max), limit);
        let used: F8 = bytemuck::cast(node.meta);
        ((hit & used).move_mask() as u32, enter)
    }

    /// [`Self::cull`] for eight boxes given by their corners, per axis:
    /// the mask of the boxes kept, and the entry bound.
    #[inline(always)]
    pub fn cull_boxes(&self, min: [F8; 3], max: [F8; 3], limit: f32) -> (F8, F8) {
        let mut enter = F8::splat(f32::NEG_INFINITY);
        let mut reach = F8::splat(limit);
        // Without branches: an axis that is not usable gives −∞ and +∞,
        // which change neither bound (the values computed for it are
        // discarded, NaN included).
        for a in 0..3 {
            let (usable, neg) =
                (F8::splat(f32::from_bits(self.use_bits[a])), F8::splat(f32::from_bits(self.neg_bits[a])));
            let (near, far) = (F8::select(neg, max[a], min[a]), F8::select(neg, min[a], max[a]));
            let (ilo, ihi) = (F8::splat(self.inv_lo[a]), F8::splat(self.inv_hi[a]));
            let (flo, fhi) = (F8::splat(self.far_lo[a]), F8::splat(self.far_hi[a]));
            let xn = near - F8::splat(self.o_enter[a]);
            let xf = far - F8::splat(self.o_exit[a]);
            let lo = (xn * ilo).min_cs(xn * ihi);
            let hi = (xf * flo).max_cs(xf * fhi);
            enter = F8::select(usable, lo, F8::splat(f32::NEG_INFINITY)).max_cs(enter);
            reach = F8::select(usable, hi, F8::splat(f32::INFINITY)).min_cs(reach);
        }
        // The test of `node_planes` on the bounds.
        let hit = (enter.le(reach) | enter.le(F8::splat(NODE_FLOOR))) & reach.gt(F8::ZERO);
        (hit, enter)
    }
}

/// An entry of the packet's traversal stack: a child (`child`, `meta` as
/// in [`WideNode`]), where its box is (`parent`'s slot `slot`; the root has
/// none), the first group that enters it, and a lower bound on any ray's
/// entry distance.
#[derive(Clone, Copy, Debug)]
struct Entry {
    child: u32,
    meta: u32,
    parent: u32,
    slot: u32,
    first: u32,
    enter: f32,
}

thread_local! {
    /// Each thread's packet traversal stack, kept between packets.
    static STACK64: std::cell::Cell<Vec<Entry>> = const { std::cell::Cell::new(Vec::new()) };
}

/// This thread's packet traversal stack, empty, given back when dropped:
/// a fresh one per packet was a `malloc` and a `free` per packet (1.7% of
/// `intersect64`'s instructions on tetra_s6's eye rays).
struct PooledStack(Vec<Entry>);

impl PooledStack {
    fn take(capacity: usize) -> Self {
        let mut v = STACK64.take();
        v.clear();
        v.reserve(capacity);
        PooledStack(v)
    }
}

impl Drop for PooledStack {
    fn drop(&mut self) {
        // `try_with`: during thread teardown the slot may be gone; then the stack is freed.
        let v = std::mem::take(&mut self.0);
        let _ = STACK64.try_with(|s| s.set(v));
    }
}

/// What a large-packet traversal looks for.
trait Query64 {
    /// Visit children near first (closest hit) or in slot order (any hit).
    const ORDERED: bool;
    /// Lanes of group `g` still searching.
    fn live(&self, g: usize) -> F8;
    /// Per lane of group `g`, the farthest box entry that can still matter.
    fn limit(&self, g: usize) -> F8;
    /// [`node_limit`] of the largest limit of any live lane: the bound on
    /// entry distances of the packet's node tests.
    fn reach(&self) -> f32;
    /// `t_max` of group `g`'s rays (the primitive tests' bound).
    fn t_max(&self, g: usize) -> F8;
    /// Take primitive `i`'s answer `h` for the lanes `lanes` of group `g`.
    fn take(&mut self, i: u32, g: usize, h: &Candidate<F8>, lanes: F8);
    /// After a leaf or an unbounded primitive: update the live lanes and
    /// bounds; `true` when nothing is left to find.
    fn settle(&mut self) -> bool;
}

/// Closest hits per group.
struct Closest64<'h> {
    best: &'h mut [RayHit8],
    t_max: &'h [F8],
    active: &'h [F8],
    /// [`node_limit`] of the largest limit of any live lane.
    reach: f32,
}

impl Query64 for Closest64<'_> {
    const ORDERED: bool = true;
    #[inline(always)]
    fn live(&self, g: usize) -> F8 {
        self.active[g]
    }
    #[inline(always)]
    fn limit(&self, g: usize) -> F8 {
        self.best[g].t
    }
    #[inline(always)]
    fn reach(&self) -> f32 {
        self.reach
    }
    #[inline(always)]
    fn t_max(&self, g: usize) -> F8 {
        self.t_max[g]
    }
    #[inline(always)]
    fn take(&mut self, i: u32, g: usize, h: &Candidate<F8>, lanes: F8) {
        // The one tie rule, through the hit record. Most tests hit no lane,
        // and then the record stays as it is without the selects (−0.9% to
        // −1.8% of `run_wavetrace64`'s instructions, PERF.md §26).
        if (h.mask & lanes).any() {
            self.best[g].offer(h, I8::splat(i as i32), lanes);
        }
    }
    #[inline(always)]
    fn settle(&mut self) -> bool {
        let mut m = F8::splat(f32::NEG_INFINITY);
        for (b, &a) in self.best.iter().zip(self.active) {
            m = F8::select(a, b.t, m).max_cs(m);
        }
        self.reach = node_limit(hmax(m));
        false
    }
}

/// Any hit per group; blocked lanes stop searching.
/// With `TRACK`, also the last blocker found (for
/// [`Traverser64::occluded64_cached`]; without, `take` stays as lean as it
/// was).
struct Occluded64<'h, const TRACK: bool> {
    blocked: &'h mut [F8],
    live: [F8; GROUPS],
    t_max: &'h [F8],
    /// [`node_limit`] of the largest limit of any live lane.
    reach: f32,
    /// The last primitive that blocked a lane (`u32::MAX`: none yet).
    blocker: u32,
}

impl<const TRACK: bool> Query64 for Occluded64<'_, TRACK> {
    const ORDERED: bool = false;
    #[inline(always)]
    fn live(&self, g: usize) -> F8 {
        self.live[g]
    }
    #[inline(always)]
    fn limit(&self, g: usize) -> F8 {
        self.t_max[g]
    }
    #[inline(always)]
    fn reach(&self) -> f32 {
        self.reach
    }
    #[inline(always)]
    fn t_max(&self, g: usize) -> F8 {
        self.t_max[g]
    }
    #[inline(always)]
    fn take(&mut self, i: u32, g: usize, h: &Candidate<F8>, lanes: F8) {
        let hit = h.mask & lanes;
        if TRACK && hit.any() {
            self.blocker = i;
        }
        self.blocked[g] |= hit;
        self.live[g] &= !hit;
    }
    #[inline(always)]
    fn settle(&mut self) -> bool {
        self.live[..self.blocked.len()].iter().all(|l| l.none())
    }
}

/// One cone against a group of rays (out of line, so the sphere and
/// triangle leaves' loop stays small).
#[inline(never)]
fn cone_splat(c: &ConeLanes<F8>, b: Corners<F8>, ray: &Ray<F8>, t_max: F8) -> Candidate<F8> {
    intersect_cone_lanes::<F8>(c, b, ray, t_max)
}

/// The interval bounds of a packet, and of each of its groups once a leaf
/// needs them (most packets reach few leaves, or leaves few groups enter).
struct Bounds {
    packet: PacketBounds,
    groups: [Option<PacketBounds>; GROUPS],
    /// The lanes the bounds are of: those active on entry.
    active: [F8; GROUPS],
    /// The origin all of them share, bit for bit, if they do (eye rays).
    origin: Option<[f32; 3]>,
}

/// The origin that every active lane (`active[g]`, a float mask per group)
/// of `rays` has, bit for bit, or `None` (different origins, or no active
/// lane). Equal bits, not equal values: `a − (+0)` and `a − (−0)` differ
/// for `a = −0`, so a shared `+0` must not stand for a `−0`.
fn common_origin(rays: &[Ray<F8>], active: &[F8]) -> Option<[f32; 3]> {
    use wide::CmpEq;
    let g0 = active.iter().position(|a| a.any())?;
    let l0 = active[g0].move_mask().trailing_zeros() as usize;
    let o = [rays[g0].o.x, rays[g0].o.y, rays[g0].o.z].map(|v| v.to_array()[l0]);
    let bits = o.map(|x| I8::splat(x.to_bits() as i32));
    let mut differ = I8::splat(0);
    for (r, &act) in rays.iter().zip(active) {
        let same = |v: F8, b: I8| bytemuck::cast::<F8, I8>(v).cmp_eq(b);
        let eq = same(r.o.x, bits[0]) & same(r.o.y, bits[1]) & same(r.o.z, bits[2]);
        differ |= !eq & bytemuck::cast::<F8, I8>(act);
    }
    (differ.move_mask() == 0).then_some(o)
}

impl Bounds {
    /// Group `g`'s bounds (of `rays[g]`'s lanes active on entry).
    #[inline(always)]
    fn group(&mut self, g: usize, rays: &[Ray<F8>]) -> &PacketBounds {
        let active = self.active[g];
        self.groups[g].get_or_insert_with(|| RayExtents::of_group(&rays[g], active).bounds())
    }
}

/// The large-packet traversal of one scene's 8-wide BVH.
pub struct Traverser64<'a> {
    scene: &'a Scene,
    bvh: &'a Bvh,
    /// Single rays over the same tree, for incoherent packets.
    single: Traverser8<'a>,
}

impl<'a> Traverser64<'a> {
    /// Traverse the structure `accel` selects (the BVH, or brute force).
    pub fn with_accel(scene: &'a Scene, accel: crate::frame::options::Accel) -> Self {
        Traverser64 { scene, bvh: scene.accel(accel), single: Traverser8::with_accel(scene, accel) }
    }

    /// A packet whose directions have mixed signs on every axis has no
    /// usable interval bounds: it goes ray by ray through the 8-wide tree
    /// instead (Benthin et al. 2012's switch to single rays; the answer is
    /// the same, by the same pruning rule).
    /// Returns `None` for such a packet, else the interval bounds of the
    /// whole packet (each group's are made when a leaf first needs them).
    fn bounds(rays: &[Ray<F8>], active: &[F8]) -> Option<Bounds> {
        let packet = RayExtents::of_groups(rays, active).bounds();
        let mut act = [F8::ZERO; GROUPS];
        act[..active.len()].copy_from_slice(active);
        (!packet.unusable()).then(|| Bounds {
            packet,
            groups: [None; GROUPS],
            active: act,
            origin: common_origin(rays, active),
        })
    }

    /// The active lanes of a group (`active`, a float mask), in order.
    fn lanes_of(active: F8) -> impl Iterator<Item = usize> {
        let bits = active.move_mask();
        (0..LANES).filter(move |l| bits & (1 << l) != 0)
    }

    /// Closest hit per active lane, `0 < t < t_max`, of up to [`GROUPS`]
    /// groups of eight rays (`rays[g]`, `t_max[g]`, `active[g]` a float
    /// mask); `best[g]` gets group `g`'s hits (`prim = −1` on a miss).
    pub fn intersect64(
        &self,
        rays: &[Ray<F8>],
        t_max: &[F8],
        active: &[F8],
        best: &mut [RayHit8],
        ctr: &mut TraversalCounters,
    ) {
        let n = rays.len();
        debug_assert!(n <= GROUPS && t_max.len() == n && active.len() == n && best.len() == n);
        for (b, &t) in best.iter_mut().zip(t_max) {
            *b = RayHit8::miss(t);
        }
        let Some(mut bounds) = Self::bounds(rays, active) else {
            let mut stack = self.single.wide_stack();
            for (g, ray) in rays.iter().enumerate() {
                let (mut t, mut u, mut v, mut p) =
                    (best[g].t.to_array(), [0.0f32; LANES], [0.0f32; LANES], best[g].prim.to_array());
                let (tm, block) = (t_max[g].to_array(), RayBlock::of_ray(*ray));
                for l in Self::lanes_of(active[g]) {
                    let h = self.single.intersect1_lane(&block, l, tm[l], &mut stack, ctr);
                    (t[l], u[l], v[l], p[l]) = (h.t, h.u, h.v, h.prim);
                }
                best[g] = RayHit8 { t: F8::from(t), u: F8::from(u), v: F8::from(v), prim: I8::from(p) };
            }
            return;
        };
        let mut q = Closest64 { best, t_max, active, reach: 0.0 };
        q.settle();
        let mut c = TraversalCounters::default();
        self.packet(&mut q, rays, &mut bounds, &mut c);
        ctr.add(&c);
    }

    /// Per active lane: is anything hit at `0 < t < t_max`? `blocked[g]`
    /// gets group `g`'s answer as a float mask.
    pub fn occluded64(
        &self,
        rays: &[Ray<F8>],
        t_max: &[F8],
        active: &[F8],
        blocked: &mut [F8],
        ctr: &mut TraversalCounters,
    ) {
        let mut none = u32::MAX;
        self.occluded64_with::<false>(rays, t_max, active, blocked, &mut none, ctr);
    }

    /// [`Self::occluded64`], testing every lane first against the primitive
    /// `*last` (unless `u32::MAX`), the one that last blocked a ray of an
    /// earlier packet, as [`Traverser8::occluded1_cached`] does for single
    /// rays: neighbouring shadow rays to one light are mostly blocked by the
    /// same primitive, and any blocker answers an any-hit query (the test is
    /// the shared formula, so a lane it blocks is one that some primitive
    /// blocks). Lanes it blocks skip the traversal; when it blocks them all,
    /// the packet traverses nothing. `*last` becomes the last blocker found
    /// when every lane ends blocked, else `u32::MAX` (a partly lit packet's
    /// blocker rarely blocks all of the next one; a packet traced ray by
    /// ray, without usable bounds, keeps none either).
    pub fn occluded64_cached(
        &self,
        rays: &[Ray<F8>],
        t_max: &[F8],
        active: &[F8],
        blocked: &mut [F8],
        last: &mut u32,
        ctr: &mut TraversalCounters,
    ) {
        self.occluded64_with::<true>(rays, t_max, active, blocked, last, ctr);
    }

    /// The body of both: with `TRACK`, the cached blocker's test first and
    /// `*last` kept up to date; without, `*last` is `u32::MAX` and stays so.
    #[inline(always)]
    fn occluded64_with<const TRACK: bool>(
        &self,
        rays: &[Ray<F8>],
        t_max: &[F8],
        active: &[F8],
        blocked: &mut [F8],
        last: &mut u32,
        ctr: &mut TraversalCounters,
    ) {
        let n = rays.len();
        debug_assert!(n <= GROUPS && t_max.len() == n && active.len() == n && blocked.len() == n);
        let mut live = [F8::ZERO; GROUPS];
        live[..n].copy_from_slice(active);
        blocked.fill(F8::ZERO);
        let mut q = Occluded64::<TRACK> { blocked, live, t_max, reach: 0.0, blocker: u32::MAX };
        if let Some(prim) = self.scene.prims.get(*last as usize) {
            for (g, ray) in rays.iter().enumerate() {
                let live = q.live(g);
                if live.any() {
                    let h = prim.intersect_fast(ray, t_max[g]);
                    q.take(*last, g, &h, live);
                    ctr.prims += 1;
                }
            }
            if q.settle() {
                return;
            }
        }
        let Some(mut bounds) = Self::bounds(rays, active) else {
            // Ray by ray; with `TRACK` each first against the blocker of
            // the ray before it (`*last` failed every lane above).
            let (mut stack, mut run) = (self.single.wide_stack(), crate::geometry::MISS);
            for (g, ray) in rays.iter().enumerate() {
                let (tm, block) = (t_max[g].to_array(), RayBlock::of_ray(*ray));
                let mut b = q.blocked[g].to_array();
                for l in Self::lanes_of(q.live[g]) {
                    let blocked = if TRACK {
                        self.single.occluded1_cached_lane(&block, l, tm[l], &mut run, &mut stack, ctr)
                    } else {
                        self.single.occluded1_lane(&block, l, tm[l], &mut stack, ctr)
                    };
                    if blocked {
                        b[l] = f32::from_bits(u32::MAX);
                    }
                }
                q.blocked[g] = F8::from(b);
            }
            *last = u32::MAX;
            return;
        };
        let t_hi = hmax(
            t_max.iter().zip(active).fold(F8::splat(f32::NEG_INFINITY), |m, (t, &a)| F8::select(a, *t, m).max_cs(m)),
        );
        q.reach = node_limit(t_hi);
        let mut c = TraversalCounters::default();
        self.packet(&mut q, rays, &mut bounds, &mut c);
        ctr.add(&c);
        // Only the blocker of a packet blocked in every lane is kept: a
        // partly lit packet's blocker rarely blocks all of the next one.
        let all = q.live[..n].iter().all(|l| l.none());
        *last = if all { q.blocker } else { u32::MAX };
    }

    /// The first group at or after `g` with a live lane (`n` if none).
    #[inline(always)]
    fn first_live<Q: Query64>(q: &Q, mut g: usize, n: usize) -> usize {
        while g < n && q.live(g).none() {
            g += 1;
        }
        g
    }

    /// Test the leaf of primitives at `first` (in `prim_ids` order; `meta`
    /// as in [`WideNode`]) against the lanes `enter[g]` of the groups in
    /// `groups`. Spheres, triangles and cones (a leaf of only these kinds,
    /// in any mix) come from the leaf's own copies in
    /// [`crate::accel::wide::LeafLanes`] (the values their
    /// [`crate::geometry::Shape`] holds, contiguous in memory, splat over
    /// the group's rays: the formula of `Sphere::intersect`,
    /// `Triangle::intersect` and `Cone::intersect`), after a cull of their eight padded boxes by
    /// the group's interval bounds (`gb.group(g, rays)`) (a primitive's hits lie inside its
    /// box, so a box every ray of the group rejects holds none of its hits);
    /// other primitives go through [`crate::geometry::Shape::intersect`].
    #[inline(always)]
    #[allow(clippy::too_many_arguments)]
    fn leaf<Q: Query64>(
        &self,
        q: &mut Q,
        first: u32,
        meta: u32,
        rays: &[Ray<F8>],
        gb: &mut Bounds,
        enter: &[F8; GROUPS],
        mut groups: u32,
    ) -> u64 {
        let mut tests = 0u64;
        let lanes = &self.bvh.wide.lanes;
        let count = meta_count(meta) as usize;
        let k0 = first as usize;
        let ids = &self.bvh.prim_ids[k0..k0 + count];
        let all = (1u32 << count) - 1;
        if meta & SLOT_LANES == 0 {
            while groups != 0 {
                let g = groups.trailing_zeros() as usize;
                groups &= groups - 1;
                for &i in ids {
                    let h = self.scene.prims[i as usize].intersect_fast(&rays[g], q.t_max(g));
                    q.take(i, g, &h, enter[g]);
                }
                tests += ids.len() as u64;
            }
            return tests;
        }
        let block = lanes.block(first);
        let row = |r: usize| F8::from(block.clip[r & 7]);
        let (bmin, bmax) = ([row(0), row(1), row(2)], [row(3), row(4), row(5)]);
        // First each group's cull of the eight boxes, then primitive by
        // primitive the groups that keep it: a primitive's values are
        // loaded and splat once per leaf, not once per group. (Each group's
        // answer is the same in any order of its tests: the tie rule.)
        let mut keep = [0u32; GROUPS];
        let mut any = 0u32;
        let origin = gb.origin;
        let mut gs = groups;
        while gs != 0 {
            let g = gs.trailing_zeros() as usize;
            gs &= gs - 1;
            let t_hi = hmax(F8::select(enter[g], q.limit(g), F8::splat(f32::NEG_INFINITY)));
            keep[g] = gb.group(g, rays).cull_boxes(bmin, bmax, node_limit(t_hi)).0.move_mask() as u32 & all;
            tests += keep[g].count_ones() as u64;
            any |= keep[g];
        }
        // Rays of one origin (eye rays): the vertices relative to it are
        // the same for every group, subtracted once per leaf, eight
        // primitives at a time (each lane's `a − O` is the bits each
        // test would compute; rows of other kinds are never read).
        let relative: Option<[[f32; LANES]; 9]> = match origin {
            Some(o) if any != 0 && meta & SLOT_TRIANGLES != 0 => {
                Some(std::array::from_fn(|r| (F8::from(block.data[r]) - F8::splat(o[r % 3])).to_array()))
            }
            _ => None,
        };
        while any != 0 {
            let j = (any.trailing_zeros() & 7) as usize;
            any &= any - 1;
            let x = |r: usize| F8::splat(block.data[r & 15][j]);
            let v = |r: usize| V3::new(x(r), x(r + 1), x(r + 2));
            let c = |r: usize| F8::splat(block.clip[r & 7][j]);
            // The planes are chosen per lane only where a hit is clipped.
            let b = Corners(V3::new(c(0), c(1), c(2)), V3::new(c(3), c(4), c(5)));
            // The groups that keep this primitive (`keep` is 0 for the
            // others): a fixed loop, where one over the set bits of
            // `groups` ended at a mispredicted branch.
            let mut gs = 0u32;
            for (g, k) in keep.iter().enumerate() {
                gs |= (k >> j & 1) << g;
            }
            // The leaf's one kind, or in a mixed leaf this primitive's. Its
            // values are splat once, before the groups' tests.
            let kind = if (meta & SLOT_LANES).is_power_of_two() { meta & SLOT_LANES } else { lanes.kind[k0 + j] };
            let id = ids[j];
            if let (SLOT_TRIANGLES, Some(rel)) = (kind, &relative) {
                let y = |r: usize| F8::splat(rel[r % 9][j]);
                let (pa, pb, pc) = (V3::new(y(0), y(1), y(2)), V3::new(y(3), y(4), y(5)), V3::new(y(6), y(7), y(8)));
                Self::triangle_groups(q, id, gs, rays, enter, b, |_| (pa, pb, pc));
            } else if kind == SLOT_TRIANGLES {
                let (p0, p1, p2) = (v(0), v(3), v(6));
                Self::triangle_groups(q, id, gs, rays, enter, b, |r| (p0 - r.o, p1 - r.o, p2 - r.o));
            } else if kind == SLOT_SPHERES {
                let (centre, r2) = (v(0), x(3));
                Self::each_group(q, id, gs, rays, enter, |ray, t_max| {
                    intersect_sphere_lanes::<F8>(centre, r2, b, ray, t_max)
                });
            } else {
                let c = ConeLanes { base: v(0), axis: v(3), mid: v(6), height: x(9), r0: x(10), slope: x(11) };
                Self::each_group(q, id, gs, rays, enter, |ray, t_max| cone_splat(&c, b, ray, t_max));
            }
        }
        tests
    }

    /// Triangle `id` against the lanes `enter[g]` of each group `g` in
    /// `gs`, its vertices relative to each group's origin given by
    /// `relative` (splat once per leaf for rays of one origin, or
    /// subtracted per group). Closest hits take the form with the early
    /// miss (eye rays mostly agree on a triangle); any-hit queries the
    /// branch-free one (shadow packets, measured slower with the branch).
    /// They differ only in missing lanes' values, which `take` ignores.
    #[inline(always)]
    #[allow(clippy::too_many_arguments)]
    fn triangle_groups<Q: Query64>(
        q: &mut Q,
        id: u32,
        gs: u32,
        rays: &[Ray<F8>],
        enter: &[F8; GROUPS],
        b: Corners<F8>,
        relative: impl Fn(&Ray<F8>) -> (V3<F8>, V3<F8>, V3<F8>),
    ) {
        Self::each_group(q, id, gs, rays, enter, |ray, t_max| {
            let (pa, pb, pc) = relative(ray);
            if Q::ORDERED {
                intersect_triangle_rays_from::<F8>(pa, pb, pc, b, ray, t_max)
            } else {
                intersect_triangle_lanes_from::<F8>(pa, pb, pc, b, ray, t_max)
            }
        });
    }

    /// Primitive `id`'s `test` against the lanes `enter[g]` of each group
    /// `g` in `gs`, each answer taken by the query.
    #[inline(always)]
    fn each_group<Q: Query64>(
        q: &mut Q,
        id: u32,
        mut gs: u32,
        rays: &[Ray<F8>],
        enter: &[F8; GROUPS],
        test: impl Fn(&Ray<F8>, F8) -> Candidate<F8>,
    ) {
        while gs != 0 {
            let g = (gs.trailing_zeros() & 7) as usize;
            gs &= gs - 1;
            let h = test(&rays[g], q.t_max(g));
            q.take(id, g, &h, enter[g]);
        }
    }

    /// The one large-packet traversal, for either query.
    #[inline(always)]
    /// `b` bounds the rays active on entry (a superset of those still live
    /// after the unbounded primitives, so its culls stay conservative).
    fn packet<Q: Query64>(&self, q: &mut Q, rays: &[Ray<F8>], b: &mut Bounds, ctr: &mut TraversalCounters) {
        let n = rays.len();
        for &i in &self.bvh.unbounded {
            for (g, ray) in rays.iter().enumerate() {
                let live = q.live(g);
                if live.any() {
                    let h = self.scene.prims[i as usize].intersect_fast(ray, q.t_max(g));
                    q.take(i, g, &h, live);
                    ctr.prims += 1;
                }
            }
            if q.settle() {
                return;
            }
        }
        let wide = &self.bvh.wide.nodes;
        let first = Self::first_live(q, 0, n);
        if wide.is_empty() || first == n {
            return;
        }
        let bounds = b.packet;
        let mut pooled = PooledStack::take(self.bvh.wide.stack_size());
        let stack = &mut pooled.0;
        let mut next = Some(Entry {
            child: 0,
            meta: SLOT_USED,
            parent: u32::MAX,
            slot: 0,
            first: first as u32,
            enter: f32::NEG_INFINITY,
        });
        while let Some(e) = next.take().or_else(|| stack.pop()) {
            if e.enter > q.reach() {
                continue;
            }
            let first = Self::first_live(q, e.first as usize, n);
            if first == n {
                continue;
            }
            let leaf = meta_count(e.meta);
            if leaf > 0 {
                let parent = &wide[e.parent as usize];
                let s = e.slot as usize;
                let (lo, hi) = (
                    [parent.min[0][s], parent.min[1][s], parent.min[2][s]],
                    [parent.max[0][s], parent.max[1][s], parent.max[2][s]],
                );
                // The lanes of each group that enter the leaf's box.
                let mut enter = [F8::ZERO; GROUPS];
                let mut groups = 0u32;
                for (g, ray) in rays.iter().enumerate().skip(first) {
                    let live = q.live(g);
                    if live.none() {
                        continue;
                    }
                    let m = slab::<F8>(lo, hi, ray.o, ray.inv, q.limit(g)).0 & live;
                    if m.any() {
                        enter[g] = m;
                        groups |= 1 << g;
                        ctr.active_lanes += m.move_mask().count_ones() as u64;
                    }
                }
                if groups != 0 {
                    ctr.prims += self.leaf(q, e.child, e.meta, rays, b, &enter, groups);
                    if q.settle() {
                        return;
                    }
                }
                continue;
            }
            let node = &wide[e.child as usize];
            ctr.nodes += 1;
            let (mut bits, enter_lo) = bounds.cull(node, q.reach());
            if bits == 0 {
                continue;
            }
            // The first live ray of the first live group, against all eight boxes.
            let rep_group = &rays[first];
            let l = q.live(first).move_mask().trailing_zeros() as usize;
            let pick = |v: F8| F8::splat(v.to_array()[l]);
            let (o, inv) = (
                V3::new(pick(rep_group.o.x), pick(rep_group.o.y), pick(rep_group.o.z)),
                V3::new(pick(rep_group.inv.x), pick(rep_group.inv.y), pick(rep_group.inv.z)),
            );
            let neg = [inv.x.to_array()[0] < 0.0, inv.y.to_array()[0] < 0.0, inv.z.to_array()[0] < 0.0];
            let plane = |a: usize, near: bool| F8::from(if neg[a] == near { node.max[a] } else { node.min[a] });
            let near = V3::new(plane(0, true), plane(1, true), plane(2, true));
            let far = V3::new(plane(0, false), plane(1, false), plane(2, false));
            let limit = F8::splat(q.limit(first).to_array()[l]);
            let (rep_hit, rep_enter) = slab_planes::<F8>(near, far, o, inv, limit);
            let rep_bits = rep_hit.move_mask() as u32;
            let (rep_enter, enter_lo) = (rep_enter.to_array(), enter_lo.to_array());
            let mut k = [(0usize, 0u32, 0.0f32); WIDTH];
            let mut m = 0;
            while bits != 0 {
                let s = bits.trailing_zeros() as usize;
                bits &= bits - 1;
                let (g, key) = if rep_bits & (1 << s) != 0 {
                    (first, rep_enter[s])
                } else {
                    // The first group at or after `first` that enters the box.
                    let (lo, hi) = (
                        [node.min[0][s], node.min[1][s], node.min[2][s]],
                        [node.max[0][s], node.max[1][s], node.max[2][s]],
                    );
                    let mut g = first;
                    while g < n {
                        let live = q.live(g);
                        if live.any() && (slab::<F8>(lo, hi, rays[g].o, rays[g].inv, q.limit(g)).0 & live).any() {
                            break;
                        }
                        g += 1;
                    }
                    if g == n {
                        continue;
                    }
                    (g, enter_lo[s])
                };
                let item = (s, g as u32, key);
                let mut j = m;
                if Q::ORDERED {
                    while j > 0 && k[j - 1].2 < item.2 {
                        k[j] = k[j - 1];
                        j -= 1;
                    }
                }
                k[j] = item;
                m += 1;
            }
            for (idx, &(s, g, _)) in k[..m].iter().enumerate() {
                let entry = Entry {
                    child: node.child[s],
                    meta: node.meta[s],
                    parent: e.child,
                    slot: s as u32,
                    first: g,
                    enter: enter_lo[s],
                };
                if idx + 1 == m {
                    next = Some(entry);
                } else {
                    stack.push(entry);
                }
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::math::rng::Rng;

    /// Values chosen to break a reduction: zeros of both signs, NaN, the
    /// infinities, subnormals, the largest floats.
    const HOSTILE: [f32; 10] =
        [0.0, -0.0, f32::NAN, f32::INFINITY, f32::NEG_INFINITY, 1.0e-45, -1.0e-45, f32::MAX, -f32::MAX, 1.0];

    /// The packet's extents found at once ([`RayExtents::of_groups`], what
    /// the traversal uses) are those of its active rays, one by one: the
    /// same finite flags, on every finite axis the same least and greatest
    /// origin and `1/D`, and the usable axes and their signs of the
    /// definition (every active ray finite there, `1/D` non-zero and of one
    /// sign); merging each group's ([`RayExtents::of_group`]) gives the
    /// same. (A non-finite axis is never used; its values then depend on
    /// where a NaN met the reduction, as do zeros' signs, which no
    /// comparison sees.)
    #[test]
    fn packet_extents_are_those_of_the_active_rays() {
        let mut rng = Rng::new(11);
        let pick = |rng: &mut Rng, hostile: bool| {
            if hostile && rng.below(4) == 0 {
                HOSTILE[rng.below(HOSTILE.len() as u32) as usize]
            } else {
                rng.range(-10.0, 10.0)
            }
        };
        for trial in 0..20_000 {
            let n = 1 + rng.below(GROUPS as u32) as usize;
            let hostile = trial % 2 == 0;
            let mut rays = Vec::new();
            let mut active = Vec::new();
            for _ in 0..n {
                let mut c = [[0.0f32; LANES]; 6];
                for lanes in c.iter_mut() {
                    for x in lanes.iter_mut() {
                        *x = pick(&mut rng, hostile);
                    }
                }
                // Same signs on an axis in most packets, so that it is usable.
                let v = |a: [f32; LANES]| F8::from(a);
                let o = V3::new(v(c[0]), v(c[1]), v(c[2]));
                let d = V3::new(v(c[3]), v(c[4]), v(c[5]));
                let d = if trial % 3 == 0 { V3::new(d.x.abs(), d.y.abs(), -d.z.abs()) } else { d };
                rays.push(Ray::new(o, d));
                let bits = rng.below(1 << LANES);
                active.push(F8::from(std::array::from_fn::<f32, LANES, _>(|l| {
                    f32::from_bits(if bits >> l & 1 == 1 { u32::MAX } else { 0 })
                })));
            }
            let merged =
                rays.iter().zip(&active).fold(RayExtents::EMPTY, |e, (r, &a)| e.merge(&RayExtents::of_group(r, a)));
            let once = RayExtents::of_groups(&rays, &active);
            assert_eq!(once.finite, merged.finite, "trial {trial}");
            // The definition, ray by ray: an axis is usable when every active
            // ray has a finite origin and a finite, non-zero 1/D there, all
            // of one sign, and there is an active ray; its near planes are
            // the boxes' max planes when that sign is negative.
            let lanes: Vec<([f32; 3], [f32; 3])> = (0..n)
                .flat_map(|g| (0..LANES).map(move |l| (g, l)))
                .filter(|&(g, l)| active[g].to_array()[l].to_bits() != 0)
                .map(|(g, l)| {
                    let (r, pick) = (&rays[g], |v: F8| v.to_array()[l]);
                    ([pick(r.o.x), pick(r.o.y), pick(r.o.z)], [pick(r.inv.x), pick(r.inv.y), pick(r.inv.z)])
                })
                .collect();
            let (b_once, b_merged) = (once.bounds(), merged.bounds());
            for a in 0..3 {
                let good = |(o, i): &([f32; 3], [f32; 3])| o[a].is_finite() && i[a].is_finite() && i[a] != 0.0;
                let all_neg = lanes.iter().all(|(_, i)| i[a] < 0.0);
                let all_pos = lanes.iter().all(|(_, i)| i[a] > 0.0);
                let usable = !lanes.is_empty() && lanes.iter().all(good) && (all_neg || all_pos);
                assert_eq!(b_once.usable[a], usable, "trial {trial} axis {a}");
                assert_eq!(b_merged.usable[a], usable, "trial {trial} axis {a}");
                if usable {
                    assert!(b_once.neg[a] == all_neg && b_merged.neg[a] == all_neg, "trial {trial} axis {a}");
                }
                // On a finite axis, the extents are those of the active rays.
                if once.finite[a] {
                    let range = |v: Vec<f32>| {
                        v.into_iter().fold((f32::INFINITY, f32::NEG_INFINITY), |(l, h), x| (l.min_cs(x), h.max_cs(x)))
                    };
                    let (ol, oh) = range(lanes.iter().map(|r| r.0[a]).collect());
                    let (il, ih) = range(lanes.iter().map(|r| r.1[a]).collect());
                    assert!(
                        (once.o_lo[a], once.o_hi[a], once.inv_lo[a], once.inv_hi[a]) == (ol, oh, il, ih),
                        "trial {trial} axis {a}: extents of the active rays"
                    );
                }
            }
            for a in (0..3).filter(|&a| merged.finite[a]) {
                let same = |x: f32, y: f32| x == y;
                assert!(
                    same(once.o_lo[a], merged.o_lo[a]) && same(once.o_hi[a], merged.o_hi[a]),
                    "trial {trial} axis {a}"
                );
                assert!(
                    same(once.inv_lo[a], merged.inv_lo[a]) && same(once.inv_hi[a], merged.inv_hi[a]),
                    "trial {trial} axis {a}"
                );
            }
        }
    }

    /// [`common_origin`] answers an origin only when every active lane has
    /// it bit for bit, whatever the inactive lanes hold: random packets of
    /// one origin with hostile values in inactive lanes, then one active
    /// lane changed (to the other zero, one ulp away, NaN), and no active lane.
    #[test]
    fn a_common_origin_is_every_active_lanes_bits() {
        let mut rng = Rng::new(12);
        let mask = |bits: u32| {
            F8::from(std::array::from_fn::<f32, LANES, _>(|l| {
                f32::from_bits(if bits >> l & 1 == 1 { u32::MAX } else { 0 })
            }))
        };
        for trial in 0..5_000 {
            let n = 1 + rng.below(GROUPS as u32) as usize;
            // Zeros of either sign are common, so the two zeros meet.
            let pick = |rng: &mut Rng| match rng.below(4) {
                0 => 0.0,
                1 => -0.0,
                _ => rng.range(-10.0, 10.0),
            };
            let o = [pick(&mut rng), pick(&mut rng), pick(&mut rng)];
            let mut lanes = vec![[[0.0f32; LANES]; 3]; n];
            let mut bits = vec![0u32; n];
            for (group, b) in lanes.iter_mut().zip(bits.iter_mut()) {
                // Whole groups inactive too, the first one included.
                *b = if rng.below(4) == 0 { 0 } else { rng.below(1 << LANES) };
                for l in 0..LANES {
                    for (axis, &x) in group.iter_mut().zip(&o) {
                        axis[l] = if *b >> l & 1 == 1 { x } else { HOSTILE[rng.below(HOSTILE.len() as u32) as usize] };
                    }
                }
            }
            let build = |lanes: &[[[f32; LANES]; 3]]| -> Vec<Ray<F8>> {
                lanes
                    .iter()
                    .map(|c| {
                        Ray::new(
                            V3::new(F8::from(c[0]), F8::from(c[1]), F8::from(c[2])),
                            V3::new(F8::ONE, F8::ONE, F8::ONE),
                        )
                    })
                    .collect()
            };
            let active: Vec<F8> = bits.iter().map(|&b| mask(b)).collect();
            let any = bits.iter().any(|&b| b != 0);
            let got = common_origin(&build(&lanes), &active);
            assert_eq!(got.map(|v| v.map(f32::to_bits)), any.then(|| o.map(f32::to_bits)), "trial {trial}");
            if !any {
                continue;
            }
            // One active lane's origin changed on one axis.
            let on: Vec<(usize, usize)> =
                (0..n).flat_map(|g| (0..LANES).map(move |l| (g, l))).filter(|&(g, l)| bits[g] >> l & 1 == 1).collect();
            let (g, l) = on[rng.below(on.len() as u32) as usize];
            let a = rng.below(3) as usize;
            let x = o[a];
            let other = match trial % 3 {
                0 if x == 0.0 => -x,
                0 | 1 => f32::from_bits(x.to_bits() ^ 1),
                _ => f32::NAN,
            };
            let mut changed = lanes.clone();
            changed[g][a][l] = other;
            // (A lone active lane is its own common origin.)
            let mut moved = o;
            moved[a] = other;
            let want = (on.len() == 1).then(|| moved.map(f32::to_bits));
            let got = common_origin(&build(&changed), &active).map(|v| v.map(f32::to_bits));
            assert_eq!(got, want, "trial {trial}: lane {l} of group {g}, axis {a}");
        }
    }
}
