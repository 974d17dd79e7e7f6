//! The wavefront engine's traversal of the scene's BVH, in two forms.
//!
//! - Packets (the binary tree): Wald-style 8-ray packet traversal with an
//!   active mask. Eight rays descend together; a node is visited when any
//!   active lane enters its box no later than that lane's best `t`; at a leaf
//!   each primitive is tested against all eight rays at once; a subtree that
//!   at most [`HYBRID_LANES`] lanes enter is finished ray by ray.
//! - Single rays (the 8-wide tree, [`crate::accel::wide`]): one ray is
//!   tested against a node's eight child boxes, and against a leaf's spheres
//!   or triangles, eight at a time. This suits incoherent rays in large
//!   trees, where packets keep few lanes busy (see [`crate::options::Traversal`]).
//!
//! The tie rule of WHITTED.md §3 is applied per ray, and the box test only
//! ever skips boxes entered strictly beyond the best `t`, so each form's
//! answer equals the reference's traversal and brute force, bit for bit.

use crate::accel::bvh::{slab, slab_planes, Bvh, STACK};
use crate::accel::wide::{meta_count, WideNode, SLOT_SPHERES, SLOT_TRIANGLES, SLOT_USED, WIDTH};
use crate::geometry::{closer, intersect_sphere_lanes, intersect_triangle_lanes, Hit, Ray};
use crate::lanes::{Real, F8, I8, LANES};
use crate::scene::Scene;
use crate::vec::{Vec3, Vec3x8, V3};

/// Closest hits of eight rays: `prim = −1` (as u32: `u32::MAX`) on a miss.
#[derive(Clone, Copy, Debug)]
pub struct Hit8 {
    pub t: F8,
    pub u: F8,
    pub v: F8,
    pub prim: I8,
}

/// Work counters of the traversal kernels (for profiling).
#[derive(Clone, Copy, Debug, Default, serde::Serialize)]
pub struct TraversalCounters {
    /// Node visits (box tests of a packet).
    pub nodes: u64,
    /// Primitive tests of a packet (each one is eight ray tests).
    pub prims: u64,
    /// Sum over node visits of the lanes that entered the node (lane occupancy
    /// of traversal = `active_lanes / (LANES · nodes)`).
    pub active_lanes: u64,
    /// Node visits of rays traversed one at a time: binary nodes in hybrid
    /// packet traversal, wide nodes in [`Traverser8::closest_by_ray`].
    pub single_nodes: u64,
    /// Primitive tests of rays traversed one at a time (one ray each).
    pub single_prims: u64,
}

impl TraversalCounters {
    pub fn add(&mut self, o: &TraversalCounters) {
        self.nodes += o.nodes;
        self.prims += o.prims;
        self.active_lanes += o.active_lanes;
        self.single_nodes += o.single_nodes;
        self.single_prims += o.single_prims;
    }
}

/// The closest hit of one ray: `prim = −1` on a miss.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Hit1 {
    pub t: f32,
    pub u: f32,
    pub v: f32,
    pub prim: i32,
}

/// An entry of the wide traversal stack: a child reference (`child`, `meta`
/// as in [`WideNode`]) and the distance at which the ray enters its box.
pub type WideEntry = (u32, u32, f32);

/// One ray splat over the lanes, as the wide traversal tests it against
/// eight boxes or eight leaf primitives at a time.
struct WideRay {
    /// The ray in every lane.
    r: Ray<F8>,
    /// The ray runs towards −axis, so the boxes' `max` planes are its near ones.
    neg: [bool; 3],
    t_max: F8,
}

impl WideRay {
    #[inline(always)]
    fn new(ray: &Ray<f32>, t_max: f32) -> Self {
        let inv = ray.inv;
        let neg = [inv.x < 0.0, inv.y < 0.0, inv.z < 0.0];
        WideRay { r: ray.splat8(), neg, t_max: F8::splat(t_max) }
    }
}

/// A packet with this many lanes or fewer entering an interior node finishes
/// that subtree ray by ray.
pub const HYBRID_LANES: u32 = 2;

pub struct Traverser8<'a> {
    scene: &'a Scene,
    bvh: &'a Bvh,
}

impl<'a> Traverser8<'a> {
    pub fn new(scene: &'a Scene) -> Self {
        Traverser8 { scene, bvh: scene.bvh() }
    }

    /// Traverse the structure `accel` selects (the BVH, or brute force).
    pub fn with_accel(scene: &'a Scene, accel: crate::options::Accel) -> Self {
        Traverser8 { scene, bvh: scene.accel(accel) }
    }

    /// Test primitive `i` against the packet and keep, per active lane, the
    /// closer hit (`t < t_best`, or `t == t_best` with a lower index).
    #[inline(always)]
    fn test8(&self, i: u32, ray: &Ray<F8>, t_max: F8, active: F8, best: &mut Hit8) {
        let h = self.scene.prims[i as usize].intersect(ray, t_max);
        let id = I8::splat(i as i32);
        let take = h.mask & active & closer::<F8>(h.t, id, best.t, best.prim);
        if take.any() {
            best.t = F8::select(take, h.t, best.t);
            best.u = F8::select(take, h.u, best.u);
            best.v = F8::select(take, h.v, best.v);
            best.prim = bytemuck::cast::<F8, I8>(take).blend(id, best.prim);
        }
    }

    /// Closest hit per active lane, `0 < t < t_max`.
    #[inline(always)]
    pub fn closest8(&self, o: Vec3x8, d: Vec3x8, t_max: F8, active: F8, out: &mut TraversalCounters) -> Hit8 {
        let mut q = Closest8 { best: Hit8 { t: t_max, u: F8::ZERO, v: F8::ZERO, prim: I8::splat(-1) }, t_max, active };
        let ray = Ray::new(o, d);
        self.packet(&mut q, &ray, out);
        q.best
    }

    /// Per active lane: is anything hit at `0 < t < t_max`? Lanes drop out
    /// of the packet as soon as they are blocked.
    #[inline(always)]
    pub fn occluded8(&self, o: Vec3x8, d: Vec3x8, t_max: F8, active: F8, out: &mut TraversalCounters) -> F8 {
        let mut q = Occluded8 { blocked: F8::ZERO, live: active, t_max };
        let ray = Ray::new(o, d);
        self.packet(&mut q, &ray, out);
        q.blocked
    }

    /// The one packet traversal of the binary tree, for either query: the
    /// unbounded primitives first, then a stack from the root; a node is
    /// visited when a live lane enters its box no later than that lane's
    /// limit; a subtree that at most [`HYBRID_LANES`] lanes enter is finished
    /// ray by ray; at a leaf each primitive is tested against the entering
    /// lanes; the query says the order of children and when to stop.
    #[inline(always)]
    fn packet<Q: PacketQuery>(&self, q: &mut Q, ray: &Ray<F8>, out: &mut TraversalCounters) {
        // Counted in a local copy so the hot loop keeps it in registers.
        let mut ctr = TraversalCounters::default();
        self.packet_counted(q, ray, &mut ctr);
        out.add(&ctr);
    }

    #[inline(always)]
    fn packet_counted<Q: PacketQuery>(&self, q: &mut Q, ray: &Ray<F8>, ctr: &mut TraversalCounters) {
        for &i in &self.bvh.unbounded {
            q.test(self, i, ray, q.live());
            ctr.prims += 1;
            if q.done() {
                return;
            }
        }
        if self.bvh.nodes.is_empty() {
            return;
        }
        let (o, inv) = (ray.o, ray.inv);
        let mut stack = [0u32; STACK];
        let mut sp = 1;
        while sp > 0 {
            sp -= 1;
            let node = &self.bvh.nodes[stack[sp] as usize];
            ctr.nodes += 1;
            let (hit, _) = slab::<F8>(node.min, node.max, o, inv, q.t_limit());
            let hit = hit & q.live();
            let bits = hit.move_mask();
            ctr.active_lanes += bits.count_ones() as u64;
            if bits == 0 {
                continue;
            }
            if !node.is_leaf() && bits.count_ones() <= HYBRID_LANES {
                ctr.single_nodes += q.finish_by_ray(self, stack[sp], bits, ray);
                if q.done() {
                    return;
                }
                continue;
            }
            if node.is_leaf() {
                let f = node.first as usize;
                let n = node.count() as usize;
                for &i in &self.bvh.prim_ids[f..f + n] {
                    q.test(self, i, ray, hit);
                }
                ctr.prims += n as u64;
                if q.done() {
                    return;
                }
            } else {
                let (mut near, mut far) = (node.first, node.first + 1);
                if Q::ORDERED {
                    // Near child first, by the direction sign of the packet's first entering lane.
                    let lane = bits.trailing_zeros() as usize;
                    let dir = match node.axis() {
                        0 => ray.d.x,
                        1 => ray.d.y,
                        _ => ray.d.z,
                    };
                    if dir.to_array()[lane] < 0.0 {
                        (near, far) = (far, near);
                    }
                }
                stack[sp] = far;
                stack[sp + 1] = near;
                sp += 2;
            }
        }
    }

    /// Hybrid traversal: when few lanes of a packet enter a subtree, finish
    /// the subtree one ray at a time (as Embree's hybrid mode does), with the
    /// same box test, primitive tests and tie rule at `f32`, for either
    /// query; returns the nodes visited.
    #[inline(never)]
    fn finish_by_ray<Q: LaneQuery>(&self, root: u32, bits: i32, ray: &Ray<F8>, q: &mut Q) -> u64 {
        let mut visits = 0u64;
        let mut m = bits;
        while m != 0 {
            let l = m.trailing_zeros() as usize;
            m &= m - 1;
            let rl = ray.lane(l);
            let mut stack = [0u32; STACK];
            stack[0] = root;
            let mut sp = 1;
            'ray: while sp > 0 {
                sp -= 1;
                let node = &self.bvh.nodes[stack[sp] as usize];
                visits += 1;
                if !slab::<f32>(node.min, node.max, rl.o, rl.inv, q.limit(l)).0 {
                    continue;
                }
                if node.is_leaf() {
                    let f = node.first as usize;
                    for &i in &self.bvh.prim_ids[f..f + node.count() as usize] {
                        if q.test(self, l, i, &rl) {
                            break 'ray;
                        }
                    }
                } else {
                    let (mut near, mut far) = (node.first, node.first + 1);
                    let neg = match node.axis() {
                        0 => rl.d.x < 0.0,
                        1 => rl.d.y < 0.0,
                        _ => rl.d.z < 0.0,
                    };
                    if Q::ORDERED && neg {
                        (near, far) = (far, near);
                    }
                    stack[sp] = far;
                    stack[sp + 1] = near;
                    sp += 2;
                }
            }
        }
        visits
    }

    /// A traversal stack for [`Self::closest_by_ray`] and
    /// [`Self::occluded_by_ray`], allocated once per queue.
    pub fn wide_stack(&self) -> Vec<WideEntry> {
        Vec::with_capacity(self.bvh.wide.stack_size())
    }

    /// The slots of a wide node that one ray enters no later than `t_best`,
    /// as a bit mask, and the entry distance per slot.
    #[inline(always)]
    fn enter_children(node: &WideNode, ray: &WideRay, t_best: f32) -> (u32, [f32; WIDTH]) {
        let plane = |a: usize, near: bool| F8::from(if ray.neg[a] == near { node.max[a] } else { node.min[a] });
        let near = V3::new(plane(0, true), plane(1, true), plane(2, true));
        let far = V3::new(plane(0, false), plane(1, false), plane(2, false));
        let (hit, enter) = slab_planes::<F8>(near, far, ray.r.o, ray.r.inv, F8::splat(t_best));
        // `meta` has its sign bit set in used slots, so as a float mask it
        // keeps exactly those lanes (the boxes of unused slots are not trusted).
        let used: F8 = bytemuck::cast(node.meta);
        ((hit & used).move_mask() as u32, enter.to_array())
    }

    /// One ray against all the spheres, or all the triangles, of the leaf at
    /// `first` in one 8-wide kernel call (lanes past the leaf's count are
    /// padding); `None` for a leaf of other primitives.
    #[inline(always)]
    fn leaf8(&self, meta: u32, first: u32, ray: &WideRay) -> Option<Hit<F8>> {
        let lanes = &self.bvh.wide.lanes;
        let k = first as usize;
        if meta & SLOT_SPHERES != 0 {
            let (c, r2) = lanes.spheres8(k);
            let (near, far) = lanes.clip8(k, ray.neg);
            Some(intersect_sphere_lanes::<F8>(c, r2, near, far, &ray.r, ray.t_max))
        } else if meta & SLOT_TRIANGLES != 0 {
            let (a, b, c) = lanes.triangles8(k);
            let (near, far) = lanes.clip8(k, ray.neg);
            Some(intersect_triangle_lanes::<F8>(a, b, c, near, far, &ray.r, ray.t_max))
        } else {
            None
        }
    }

    /// One ray's closest hit with `0 < t < t_max`, through the 8-wide BVH:
    /// each visit tests the ray against up to eight child boxes at once and
    /// pushes the entered ones farthest first, so the nearest is visited
    /// next; an entry is skipped when the ray enters it strictly beyond the
    /// best `t` (WHITTED.md §3); ties go to the lower primitive index.
    #[inline]
    pub fn closest_by_ray(
        &self,
        o: Vec3,
        d: Vec3,
        t_max: f32,
        stack: &mut Vec<WideEntry>,
        ctr: &mut TraversalCounters,
    ) -> Hit1 {
        let mut best = Hit1 { t: t_max, u: 0.0, v: 0.0, prim: -1 };
        let r1 = Ray::new(o, d);
        let test = |i: u32, best: &mut Hit1| {
            let h = self.scene.prims[i as usize].intersect(&r1, t_max);
            if h.mask && closer(h.t, i as i32, best.t, best.prim) {
                *best = Hit1 { t: h.t, u: h.u, v: h.v, prim: i as i32 };
            }
        };
        for &i in &self.bvh.unbounded {
            test(i, &mut best);
        }
        ctr.single_prims += self.bvh.unbounded.len() as u64;
        let wide = &self.bvh.wide.nodes;
        if wide.is_empty() {
            return best;
        }
        let ray = WideRay::new(&r1, t_max);
        stack.clear();
        let mut next = Some((0, SLOT_USED, f32::NEG_INFINITY));
        // `next`: the nearest child just entered, visited without a round trip through the stack.
        while let Some((child, meta, t_enter)) = next.take().or_else(|| stack.pop()) {
            if t_enter > best.t {
                continue;
            }
            let leaf = meta_count(meta);
            if leaf > 0 {
                ctr.single_prims += leaf as u64;
                let ids = &self.bvh.prim_ids[child as usize..(child + leaf) as usize];
                let Some(h) = self.leaf8(meta, child, &ray) else {
                    ids.iter().for_each(|&i| test(i, &mut best));
                    continue;
                };
                // One ray against the leaf's primitives in one 8-wide test; each
                // hit lane then goes through the scalar tie rule in leaf order.
                let mut bits = h.mask.move_mask() as u32 & ((1 << leaf) - 1);
                let (t, u, v) = (h.t.to_array(), h.u.to_array(), h.v.to_array());
                while bits != 0 {
                    let l = bits.trailing_zeros() as usize;
                    bits &= bits - 1;
                    let i = ids[l];
                    if closer(t[l], i as i32, best.t, best.prim) {
                        best = Hit1 { t: t[l], u: u[l], v: v[l], prim: i as i32 };
                    }
                }
                continue;
            }
            let node = &wide[child as usize];
            ctr.single_nodes += 1;
            let (mut bits, enter) = Self::enter_children(node, &ray, best.t);
            // Collect the entered slots, then insertion-sort them farthest first.
            let mut k = [(0u32, 0u32, 0.0f32); WIDTH];
            let mut m = 0;
            while bits != 0 {
                let s = bits.trailing_zeros() as usize;
                bits &= bits - 1;
                let e = (node.child[s], node.meta[s], enter[s]);
                let mut j = m;
                while j > 0 && k[j - 1].2 < e.2 {
                    k[j] = k[j - 1];
                    j -= 1;
                }
                k[j] = e;
                m += 1;
            }
            if m > 0 {
                for &e in &k[..m - 1] {
                    stack.push(e);
                }
                next = Some(k[m - 1]);
            }
        }
        best
    }

    /// One ray: is anything hit at `0 < t < t_max`? The any-hit form of
    /// [`Self::closest_by_ray`]: no ordering, the first blocker ends it.
    #[inline]
    pub fn occluded_by_ray(
        &self,
        o: Vec3,
        d: Vec3,
        t_max: f32,
        stack: &mut Vec<WideEntry>,
        ctr: &mut TraversalCounters,
    ) -> bool {
        let r1 = Ray::new(o, d);
        let hits = |i: u32| self.scene.prims[i as usize].intersect(&r1, t_max).mask;
        for &i in &self.bvh.unbounded {
            ctr.single_prims += 1;
            if hits(i) {
                return true;
            }
        }
        let wide = &self.bvh.wide.nodes;
        if wide.is_empty() {
            return false;
        }
        let ray = WideRay::new(&r1, t_max);
        // Only interior children go on the stack: an entered leaf is tested at
        // once, and the last interior child entered is visited next directly.
        stack.clear();
        let mut next = Some(0u32);
        while let Some(child) = next.take().or_else(|| stack.pop().map(|e| e.0)) {
            let node = &wide[child as usize];
            ctr.single_nodes += 1;
            let (mut bits, _) = Self::enter_children(node, &ray, t_max);
            while bits != 0 {
                let s = bits.trailing_zeros() as usize;
                bits &= bits - 1;
                let (first, leaf) = (node.child[s], node.leaf_count(s));
                if leaf == 0 {
                    if let Some(n) = next.replace(first) {
                        stack.push((n, SLOT_USED, 0.0));
                    }
                    continue;
                }
                ctr.single_prims += leaf as u64;
                if let Some(h) = self.leaf8(node.meta[s], first, &ray) {
                    if h.mask.move_mask() as u32 & ((1u32 << leaf) - 1) != 0 {
                        return true;
                    }
                } else if self.bvh.prim_ids[first as usize..(first + leaf) as usize].iter().any(|&i| hits(i)) {
                    return true;
                }
            }
        }
        false
    }

    /// One ray's closest hit below `t_max` through the 8-wide kernel (lane 0),
    /// for the ray tree's display of a shadow ray's nearest blocker.
    pub fn closest1(&self, o: crate::vec::Vec3, d: crate::vec::Vec3, t_max: f32) -> Option<(u32, f32)> {
        let mut ctr = TraversalCounters::default();
        let h =
            self.closest8(Vec3x8::splat(o), Vec3x8::splat(d), F8::splat(t_max), crate::lanes::mask_first(1), &mut ctr);
        let p = h.prim.to_array()[0];
        (p >= 0).then(|| (p as u32, h.t.to_array()[0]))
    }
}

/// What the packet traversal ([`Traverser8::closest8`], [`Traverser8::occluded8`]) looks for.
trait PacketQuery {
    /// Visit children near first (closest hit) or in tree order (any hit).
    const ORDERED: bool;
    /// The lanes still searching.
    fn live(&self) -> F8;
    /// Per lane, the farthest entry of a box that can still matter.
    fn t_limit(&self) -> F8;
    /// Test primitive `i` against the lanes `lanes`.
    fn test(&mut self, tr: &Traverser8, i: u32, ray: &Ray<F8>, lanes: F8);
    /// Finish the subtree at `root` one ray at a time for the lanes in
    /// `bits`; returns the nodes visited.
    fn finish_by_ray(&mut self, tr: &Traverser8, root: u32, bits: i32, ray: &Ray<F8>) -> u64;
    /// Nothing is left to find (called after each unbounded primitive, leaf
    /// and finished subtree; it may update which lanes are live).
    fn done(&mut self) -> bool;
}

/// The closest hit per active lane.
struct Closest8 {
    best: Hit8,
    t_max: F8,
    active: F8,
}

impl PacketQuery for Closest8 {
    const ORDERED: bool = true;
    #[inline(always)]
    fn live(&self) -> F8 {
        self.active
    }
    #[inline(always)]
    fn t_limit(&self) -> F8 {
        self.best.t
    }
    #[inline(always)]
    fn test(&mut self, tr: &Traverser8, i: u32, ray: &Ray<F8>, lanes: F8) {
        tr.test8(i, ray, self.t_max, lanes, &mut self.best);
    }
    #[inline(always)]
    fn finish_by_ray(&mut self, tr: &Traverser8, root: u32, bits: i32, ray: &Ray<F8>) -> u64 {
        let b = &self.best;
        let mut q = ClosestLanes {
            t: b.t.to_array(),
            u: b.u.to_array(),
            v: b.v.to_array(),
            prim: b.prim.to_array(),
            t_max: self.t_max.to_array(),
        };
        let n = tr.finish_by_ray(root, bits, ray, &mut q);
        self.best = Hit8 { t: F8::from(q.t), u: F8::from(q.u), v: F8::from(q.v), prim: I8::from(q.prim) };
        n
    }
    #[inline(always)]
    fn done(&mut self) -> bool {
        false
    }
}

/// Any hit per active lane; blocked lanes stop searching.
struct Occluded8 {
    blocked: F8,
    live: F8,
    t_max: F8,
}

impl PacketQuery for Occluded8 {
    const ORDERED: bool = false;
    #[inline(always)]
    fn live(&self) -> F8 {
        self.live
    }
    #[inline(always)]
    fn t_limit(&self) -> F8 {
        self.t_max
    }
    #[inline(always)]
    fn test(&mut self, tr: &Traverser8, i: u32, ray: &Ray<F8>, lanes: F8) {
        let h = tr.scene.prims[i as usize].intersect(ray, self.t_max);
        self.blocked |= h.mask & lanes;
    }
    #[inline(always)]
    fn finish_by_ray(&mut self, tr: &Traverser8, root: u32, bits: i32, ray: &Ray<F8>) -> u64 {
        let mut q = OccludedLanes { blocked: [0.0; LANES], t_max: self.t_max.to_array() };
        let n = tr.finish_by_ray(root, bits, ray, &mut q);
        self.blocked |= F8::from(q.blocked);
        n
    }
    #[inline(always)]
    fn done(&mut self) -> bool {
        self.live &= !self.blocked;
        self.live.none()
    }
}

/// What the hybrid traversal ([`Traverser8::finish_by_ray`]) looks for, lane by lane.
trait LaneQuery {
    /// Visit children near first (closest hit) or in tree order (any hit).
    const ORDERED: bool;
    /// Lane `l`'s farthest box entry that can still matter.
    fn limit(&self, l: usize) -> f32;
    /// Test primitive `i` against lane `l`'s ray; `true` when the lane is done.
    fn test(&mut self, tr: &Traverser8, l: usize, i: u32, ray: &Ray<f32>) -> bool;
}

/// Closest hits per lane, as arrays.
struct ClosestLanes {
    t: [f32; LANES],
    u: [f32; LANES],
    v: [f32; LANES],
    prim: [i32; LANES],
    t_max: [f32; LANES],
}

impl LaneQuery for ClosestLanes {
    const ORDERED: bool = true;
    #[inline(always)]
    fn limit(&self, l: usize) -> f32 {
        self.t[l]
    }
    #[inline(always)]
    fn test(&mut self, tr: &Traverser8, l: usize, i: u32, ray: &Ray<f32>) -> bool {
        let h = tr.scene.prims[i as usize].intersect(ray, self.t_max[l]);
        if h.mask && closer(h.t, i as i32, self.t[l], self.prim[l]) {
            (self.t[l], self.u[l], self.v[l], self.prim[l]) = (h.t, h.u, h.v, i as i32);
        }
        false
    }
}

/// Blocked lanes, as a mask's bits.
struct OccludedLanes {
    blocked: [f32; LANES],
    t_max: [f32; LANES],
}

impl LaneQuery for OccludedLanes {
    const ORDERED: bool = false;
    #[inline(always)]
    fn limit(&self, l: usize) -> f32 {
        self.t_max[l]
    }
    #[inline(always)]
    fn test(&mut self, tr: &Traverser8, l: usize, i: u32, ray: &Ray<f32>) -> bool {
        let hit = tr.scene.prims[i as usize].intersect(ray, self.t_max[l]).mask;
        if hit {
            self.blocked[l] = f32::from_bits(u32::MAX);
        }
        hit
    }
}
