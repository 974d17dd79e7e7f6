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
//!   trees, where packets keep few lanes busy (see [`crate::frame::options::Traversal`]).
//!
//! Names follow the crate's grammar: `intersect` (closest hit) and
//! `occluded` (any hit), with the rays per call as a suffix:
//! [`Traverser8::intersect8`] / [`Traverser8::occluded8`] for a packet,
//! [`Traverser8::intersect1`] / [`Traverser8::occluded1`] for one ray.
//! Each tree layout has one traversal function, parameterised by the query
//! (`PacketQuery` for packets over the binary tree, `RayQuery` for one
//! ray over either tree).
//!
//! The tie rule of WHITTED.md §3 is applied per ray ([`RayHit::offer`]),
//! and the box test only ever skips boxes entered strictly beyond the best
//! `t`, so each form's answer equals the reference's traversal and brute
//! force, bit for bit.

use crate::accel::bvh::{slab, Bvh, STACK};
use crate::accel::wide::{
    meta_count, ClipRows, LeafBlock, WideNode, SLOT_CONES, SLOT_LANES, SLOT_SPHERES, SLOT_TRIANGLES, SLOT_USED, WIDTH,
};
use crate::geometry::slab::{node_limit, node_planes, scale_out, scale_out8, Planes};
use crate::geometry::{
    intersect_cone_lanes, intersect_sphere_lanes, intersect_triangle_lanes, Candidate, Ray, RayHit, RayHit1, RayHit8,
    MISS,
};
use crate::math::lanes::{mask_lane, Real, F8, I8, LANES};
use crate::math::vec::{Vec3, Vec3x8, V3};
use crate::scene::Scene;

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
    /// packet traversal, wide nodes in [`Traverser8::intersect1`] and [`Traverser8::occluded1`].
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

/// An entry of the wide traversal stack: a child reference (`child`, `meta`
/// as in [`WideNode`]) and the distance at which the ray enters its box.
pub type WideEntry = (u32, u32, f32);

/// One ray splat over the lanes, as the wide traversal tests it against
/// eight boxes or eight leaf primitives at a time.
struct WideRay {
    /// The ray in every lane.
    r: Ray<F8>,
    /// Per axis, the row that holds the ray's near planes, and the far one
    /// (`max` where the ray runs towards −axis), of a node's
    /// [`WideNode::rows`] and of a leaf block's clip boxes alike (both keep
    /// `min` in rows 0–2 and `max` in rows 3–5). Chosen once per ray, so a
    /// visit loads its planes without selects.
    rows: ClipRows,
    t_max: F8,
    /// `scale_out(inv)` per axis, for the far planes of [`node_planes`].
    inv_far: V3<F8>,
}

impl WideRay {
    #[inline(always)]
    fn new(ray: &Ray<f32>, t_max: f32) -> Self {
        let inv = ray.inv;
        let neg = [inv.x < 0.0, inv.y < 0.0, inv.z < 0.0];
        WideRay {
            r: ray.splat8(),
            rows: ClipRows::new(neg),
            t_max: F8::splat(t_max),
            inv_far: V3::splat(V3::new(scale_out(inv.x), scale_out(inv.y), scale_out(inv.z))),
        }
    }

    /// Lane `l` of `b`: bit for bit `WideRay::new(&b.ray.lane(l), t_max)`.
    #[inline(always)]
    fn from_block(b: &RayBlock, l: usize, t_max: f32) -> Self {
        let l = l & (LANES - 1);
        let s = |v: &F8| F8::splat(v.as_array_ref()[l]);
        let s3 = |v: &V3<F8>| V3::new(s(&v.x), s(&v.y), s(&v.z));
        let r = &b.ray;
        WideRay {
            r: Ray {
                o: s3(&r.o),
                d: s3(&r.d),
                inv: s3(&r.inv),
                // A mask lane is all ones or all zeros: splatting its bits
                // is `mask_splat` of the lane, in one load.
                kz_x: s(&r.kz_x),
                kz_y: s(&r.kz_y),
                k: b.k[l] as u8,
                sx: s(&r.sx),
                sy: s(&r.sy),
                sz: s(&r.sz),
            },
            rows: ClipRows::of_octant(b.octant[l] as usize),
            t_max: F8::splat(t_max),
            inv_far: s3(&b.inv_far),
        }
    }
}

/// Eight rays' constants of the single-ray traversal, computed eight at a
/// time: the rays themselves ([`Ray::new`] over the lanes: one 8-wide
/// division for the reciprocals, the shear), `scale_out` of the
/// reciprocals, and the direction signs. [`Traverser8::intersect1_lane`],
/// [`Traverser8::occluded1_lane`] and [`Traverser8::occluded1_cached_lane`]
/// splat one lane from it, bit for bit what [`Traverser8::intersect1`]
/// builds from that ray alone (`tests::block_lanes_are_the_rays_alone`).
/// (One ray's own set-up was about a quarter of a single ray's instructions.)
pub struct RayBlock {
    ray: Ray<F8>,
    inv_far: V3<F8>,
    /// Per lane, its direction octant (bit `a` set where the direction is
    /// negative along axis `a`), as [`ClipRows::of_octant`] takes it.
    octant: [i32; LANES],
    /// Per lane, its shear axis `kz` (0, 1, 2 for x, y, z), as [`Ray::k`] of the ray alone.
    k: [i32; LANES],
}

impl RayBlock {
    /// The block of the rays `o + t·d`, one per lane.
    #[inline(always)]
    pub fn new(o: V3<F8>, d: V3<F8>) -> Self {
        Self::of_ray(Ray::new(o, d))
    }

    /// The block of rays already set up as `ray`.
    #[inline(always)]
    pub fn of_ray(ray: Ray<F8>) -> Self {
        let inv = ray.inv;
        // Masks as integers: −1 where set, 0 elsewhere.
        let m = |v: F8| -> I8 { bytemuck::cast(v) };
        let neg = |v: F8| m(v.lt(F8::ZERO));
        let bit = |x: I8, b: i32| x & I8::splat(b);
        let octant = bit(neg(inv.x), 1) | bit(neg(inv.y), 2) | bit(neg(inv.z), 4);
        // `kz_x` and `kz_y` exclude each other: 2 − 2·[x] − [y].
        let k = I8::splat(2) + m(ray.kz_x) + m(ray.kz_x) + m(ray.kz_y);
        RayBlock {
            inv_far: V3::new(scale_out8(inv.x), scale_out8(inv.y), scale_out8(inv.z)),
            octant: octant.to_array(),
            k: k.to_array(),
            ray,
        }
    }

    /// Lane `l` as a scalar ray, for the primitives without an 8-wide
    /// kernel, made where one is tested. (Made once per ray instead, it cost
    /// balls_s4 +3% of a 257² frame's instructions; as it is, gears_s4 pays
    /// +0.3% for its polygon leaves.)
    #[inline(always)]
    fn lane(&self, l: usize) -> Ray<f32> {
        self.ray.lane(l)
    }
}

/// A packet with this many lanes or fewer entering an interior node finishes
/// that subtree ray by ray.
pub const HYBRID_LANES: u32 = 2;

pub struct Traverser8<'a> {
    scene: &'a Scene,
    bvh: &'a Bvh,
}

/// A block of shadow rays goes as a packet only while its origins lie
/// within this many typical leaf boxes of each other ([`Traverser8::packet_origin_spread`]).
pub const PACKET_ORIGIN_LEAVES: f32 = 4.0;

impl<'a> Traverser8<'a> {
    pub fn new(scene: &'a Scene) -> Self {
        Self::with_bvh(scene, scene.bvh())
    }

    /// Traverse the structure `accel` selects (the BVH, or brute force).
    pub fn with_accel(scene: &'a Scene, accel: crate::frame::options::Accel) -> Self {
        Self::with_bvh(scene, scene.accel(accel))
    }

    /// Traverse `bvh`, a tree built over `scene`'s primitives (its own, or
    /// [`Bvh::flat`] for brute force).
    pub fn with_bvh(scene: &'a Scene, bvh: &'a Bvh) -> Self {
        Traverser8 { scene, bvh }
    }

    /// One ray's closest hit with `0 < t < t_max` through the *binary*
    /// tree, one box at a time (the unbounded primitives, then
    /// `finish1` from the root, the walk that sparse packets finish
    /// with), and the node visits and primitive tests it took: the counted
    /// query of the heat maps (`tools::aov`).
    pub fn intersect1_binary_counted(&self, o: Vec3, d: Vec3, t_max: f32) -> (RayHit1, u64, u64) {
        let ray = Ray::new(o, d);
        let mut q = Counting { query: Intersect1::new(RayHit1::miss(t_max), t_max), tests: 0 };
        for &i in &self.bvh.unbounded {
            q.test(self, i, &ray);
        }
        let nodes = if self.bvh.nodes.is_empty() { 0 } else { self.finish1(0, &ray, &mut q) };
        (q.query.best, nodes, q.tests)
    }

    /// Closest hit per active lane, `0 < t < t_max`.
    #[inline(always)]
    pub fn intersect8(&self, o: Vec3x8, d: Vec3x8, t_max: F8, active: F8, out: &mut TraversalCounters) -> RayHit8 {
        let mut q = Intersect8 { best: RayHit::miss(t_max), t_max, active };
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
    /// ray by ray ([`Self::finish1`]); at a leaf each primitive is tested
    /// against the entering lanes; the query says the order of children and
    /// when to stop.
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
                ctr.single_nodes += q.finish1(self, stack[sp], bits, ray);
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
    /// the subtree one ray at a time (as Embree's hybrid mode does), each
    /// lane in `bits` with its own query from `qs`; returns the nodes visited.
    #[inline(never)]
    fn finish1_lanes<Q: RayQuery>(&self, root: u32, bits: i32, ray: &Ray<F8>, qs: &mut [Q; LANES]) -> u64 {
        let mut visits = 0u64;
        let mut m = bits;
        while m != 0 {
            let l = m.trailing_zeros() as usize;
            m &= m - 1;
            visits += self.finish1(root, &ray.lane(l), &mut qs[l]);
        }
        visits
    }

    /// One ray through the binary subtree at `root`, with the same box test,
    /// primitive tests and tie rule at `f32` as the packet, for either
    /// query; returns the nodes visited.
    #[inline(always)]
    fn finish1<Q: RayQuery>(&self, root: u32, rl: &Ray<f32>, q: &mut Q) -> u64 {
        let mut visits = 0u64;
        let mut stack = [0u32; STACK];
        stack[0] = root;
        let mut sp = 1;
        while sp > 0 {
            sp -= 1;
            let node = &self.bvh.nodes[stack[sp] as usize];
            visits += 1;
            if !slab::<f32>(node.min, node.max, rl.o, rl.inv, q.limit()).0 {
                continue;
            }
            if node.is_leaf() {
                let f = node.first as usize;
                for &i in &self.bvh.prim_ids[f..f + node.count() as usize] {
                    if q.test(self, i, rl) {
                        return visits;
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
        visits
    }

    /// The largest extent of a block's shadow-ray origins, on any axis, that
    /// the shadow stage's switch still sends as a packet:
    /// [`PACKET_ORIGIN_LEAVES`] times [`crate::accel::wide::WideBvh::median_leaf_extent`]. Rays
    /// that converge on a light from origins spread over many leaves (the
    /// hits of reflections off curved surfaces) leave a packet's interval
    /// cull little to cull, and are faster one by one.
    pub fn packet_origin_spread(&self) -> f32 {
        PACKET_ORIGIN_LEAVES * self.bvh.wide.median_leaf_extent
    }

    /// A traversal stack for [`Self::intersect1`] and [`Self::occluded1`],
    /// allocated once per queue.
    pub fn wide_stack(&self) -> Vec<WideEntry> {
        vec![(0, 0, 0.0); self.bvh.wide.stack_size()]
    }

    /// The slots of a wide node that one ray may enter no later than its
    /// best `t` ([`node_planes`] with `limit = node_limit(t_best)`), as a
    /// bit mask, and the entry distance per slot.
    #[inline(always)]
    fn enter_children(node: &WideNode, ray: &WideRay, limit: f32) -> (u32, [f32; WIDTH]) {
        let (near, far) = ray.rows.planes(node.rows());
        let (hit, enter) = node_planes::<F8>(near, far, ray.r.o, ray.r.inv, ray.inv_far, F8::splat(limit));
        // `meta` has its sign bit set in used slots, so as a float mask it
        // keeps exactly those lanes (the boxes of unused slots are not trusted).
        let used: F8 = bytemuck::cast(node.meta);
        ((hit & used).move_mask() as u32, enter.to_array())
    }

    /// One ray against all the primitives of the leaf at `first`, one
    /// 8-wide kernel call per kind it holds (spheres, triangles, cones; in
    /// a mixed leaf each lane keeps its own kind's answer; lanes past the
    /// leaf's count are padding); `None` for a leaf of other primitives.
    #[inline(always)]
    fn leaf8(&self, meta: u32, first: u32, ray: &WideRay, limit: f32) -> Option<Candidate<F8>> {
        let kinds = meta & SLOT_LANES;
        if kinds == 0 {
            return None;
        }
        let block = self.bvh.wide.lanes.block(first);
        Some(match kinds {
            SLOT_TRIANGLES => {
                let (a, b, c) = block.triangles8();
                let (near, far) = block.clip8(&ray.rows);
                intersect_triangle_lanes::<F8>(a, b, c, Planes(near, far), &ray.r, ray.t_max)
            }
            SLOT_SPHERES => {
                let (c, r2) = block.spheres8();
                let (near, far) = block.clip8(&ray.rows);
                intersect_sphere_lanes::<F8>(c, r2, Planes(near, far), &ray.r, ray.t_max)
            }
            _ => Self::leaf8_cones_or_mixed(kinds, block, ray, limit),
        })
    }

    /// [`Self::leaf8`] for a leaf of cones, or of more than one kind (out
    /// of line: the sphere and triangle leaves stay small and hot). Its
    /// sphere and triangle arms repeat `leaf8`'s on purpose: one shared
    /// dispatch function cost rings_s7 +4% instructions (257², measured).
    ///
    /// The primitives' own boxes are tested first ([`node_planes`] with the
    /// query's `limit`, a node limit): a kind none of whose boxes the ray
    /// may enter is not tested at all. A primitive accepts a hit only inside
    /// its box ([`crate::geometry::slab::clip`]), and a box that holds a hit
    /// at or before the best `t` passes the test, so no hit that could
    /// count is skipped. (The cone kernel is dear; the triangle and sphere
    /// leaves of `leaf8` are cheaper than the test would save.)
    #[inline(never)]
    fn leaf8_cones_or_mixed(kinds: u32, block: &LeafBlock, ray: &WideRay, limit: f32) -> Candidate<F8> {
        let (near, far) = block.clip8(&ray.rows);
        let (boxes, _) = node_planes::<F8>(near, far, ray.r.o, ray.r.inv, ray.inv_far, F8::splat(limit));
        let none = Candidate { mask: F8::ZERO, t: F8::ZERO, u: F8::ZERO, v: F8::ZERO };
        if boxes.none() {
            return none;
        }
        let test = |kind: u32| match kind {
            SLOT_SPHERES => {
                let (c, r2) = block.spheres8();
                intersect_sphere_lanes::<F8>(c, r2, Planes(near, far), &ray.r, ray.t_max)
            }
            SLOT_TRIANGLES => {
                let (a, b, c) = block.triangles8();
                intersect_triangle_lanes::<F8>(a, b, c, Planes(near, far), &ray.r, ray.t_max)
            }
            _ => intersect_cone_lanes::<F8>(&block.cones8(), Planes(near, far), &ray.r, ray.t_max),
        };
        if kinds == SLOT_CONES {
            return test(SLOT_CONES);
        }
        let mut h = none;
        for kind in [SLOT_SPHERES, SLOT_TRIANGLES, SLOT_CONES] {
            if kinds & kind != 0 && (boxes & block.kind_mask(kind)).any() {
                let (c, m) = (test(kind), block.kind_mask(kind));
                h = Candidate {
                    mask: F8::select(m, c.mask, h.mask),
                    t: F8::select(m, c.t, h.t),
                    u: F8::select(m, c.u, h.u),
                    v: F8::select(m, c.v, h.v),
                };
            }
        }
        h
    }

    /// The `count` primitives of the wide leaf at `first` against one ray:
    /// eight at a time when they are all spheres, triangles or cones (in
    /// any mix), else one by one (the scalar ray from `r1`); `true` when
    /// the query is done.
    #[inline(always)]
    fn leaf1<Q: RayQuery>(
        &self,
        q: &mut Q,
        meta: u32,
        first: u32,
        count: u32,
        ray: &WideRay,
        r1: &impl Fn() -> Ray<f32>,
    ) -> bool {
        if let Some(h) = self.leaf8(meta, first, ray, q.node_limit()) {
            return q.leaf8(&h, LeafIds { all: &self.bvh.prim_ids, first, count });
        }
        let r1 = r1();
        for &i in &self.bvh.prim_ids[first as usize..(first + count) as usize] {
            if q.test(self, i, &r1) {
                return true;
            }
        }
        false
    }

    /// One ray's closest hit with `0 < t < t_max`, through the 8-wide BVH
    /// (`traverse1` with the closest-hit query).
    #[inline]
    pub fn intersect1(
        &self,
        o: Vec3,
        d: Vec3,
        t_max: f32,
        stack: &mut Vec<WideEntry>,
        ctr: &mut TraversalCounters,
    ) -> RayHit1 {
        let mut q = Intersect1::new(RayHit1::miss(t_max), t_max);
        let r1 = Ray::new(o, d);
        self.traverse1(&mut q, &WideRay::new(&r1, t_max), || r1, stack, ctr);
        q.best
    }

    /// [`Self::intersect1`] of lane `l` of `block`, bit for bit.
    #[inline(always)]
    pub fn intersect1_lane(
        &self,
        block: &RayBlock,
        l: usize,
        t_max: f32,
        stack: &mut Vec<WideEntry>,
        ctr: &mut TraversalCounters,
    ) -> RayHit1 {
        let mut q = Intersect1::new(RayHit1::miss(t_max), t_max);
        self.traverse1(&mut q, &WideRay::from_block(block, l, t_max), || block.lane(l), stack, ctr);
        q.best
    }

    /// One ray: is anything hit at `0 < t < t_max`? (`traverse1`
    /// with the any-hit query: no ordering, the first blocker ends it.)
    #[inline]
    pub fn occluded1(
        &self,
        o: Vec3,
        d: Vec3,
        t_max: f32,
        stack: &mut Vec<WideEntry>,
        ctr: &mut TraversalCounters,
    ) -> bool {
        let mut q = Occluded1::new(t_max);
        let r1 = Ray::new(o, d);
        self.traverse1(&mut q, &WideRay::new(&r1, t_max), || r1, stack, ctr);
        q.blocker != MISS
    }

    /// [`Self::occluded1`] for shadow rays that come in coherent runs to
    /// one light: `last` is the primitive that blocked the previous ray of
    /// the run ([`MISS`] if it was unblocked), tested first, since a
    /// neighbour's blocker often blocks this ray too; on return it holds
    /// this ray's blocker. Any blocker answers an any-hit query, so the
    /// answer is [`Self::occluded1`]'s.
    #[inline]
    pub fn occluded1_cached(
        &self,
        o: Vec3,
        d: Vec3,
        t_max: f32,
        last: &mut i32,
        stack: &mut Vec<WideEntry>,
        ctr: &mut TraversalCounters,
    ) -> bool {
        let r1 = Ray::new(o, d);
        self.occluded1_cached_from(&WideRay::new(&r1, t_max), || r1, t_max, last, stack, ctr)
    }

    /// [`Self::occluded1_cached`] of lane `l` of `block`.
    #[inline]
    pub fn occluded1_cached_lane(
        &self,
        block: &RayBlock,
        l: usize,
        t_max: f32,
        last: &mut i32,
        stack: &mut Vec<WideEntry>,
        ctr: &mut TraversalCounters,
    ) -> bool {
        self.occluded1_cached_from(&WideRay::from_block(block, l, t_max), || block.lane(l), t_max, last, stack, ctr)
    }

    /// [`Self::occluded1`] of lane `l` of `block`.
    #[inline]
    pub fn occluded1_lane(
        &self,
        block: &RayBlock,
        l: usize,
        t_max: f32,
        stack: &mut Vec<WideEntry>,
        ctr: &mut TraversalCounters,
    ) -> bool {
        let mut q = Occluded1::new(t_max);
        self.traverse1(&mut q, &WideRay::from_block(block, l, t_max), || block.lane(l), stack, ctr);
        q.blocker != MISS
    }

    /// The body of [`Self::occluded1_cached`]. The cached blocker is tested
    /// with the splat ray: its lanes are the one ray, so lane 0 answers
    /// as the scalar test would, bit for bit.
    #[inline(always)]
    fn occluded1_cached_from(
        &self,
        ray: &WideRay,
        r1: impl Fn() -> Ray<f32>,
        t_max: f32,
        last: &mut i32,
        stack: &mut Vec<WideEntry>,
        ctr: &mut TraversalCounters,
    ) -> bool {
        if *last != MISS {
            ctr.single_prims += 1;
            if mask_lane(self.scene.prims[*last as usize].intersect_fast(&ray.r, ray.t_max).mask, 0) {
                return true;
            }
        }
        let mut q = Occluded1::new(t_max);
        self.traverse1(&mut q, ray, r1, stack, ctr);
        *last = q.blocker;
        q.blocker != MISS
    }

    /// The one single-ray traversal of the 8-wide BVH, for either query:
    /// the unbounded primitives first, then from the root each visit tests
    /// the ray against up to eight child boxes at once. An ordered query
    /// (closest hit) pushes the entered children farthest first, leaves
    /// included, so the nearest is visited next, and skips an entry the ray
    /// enters strictly beyond the best `t` (WHITTED.md §3); an unordered one
    /// (any hit) tests entered leaves at once, in slot order, and stops at
    /// the first blocker.
    #[inline(always)]
    fn traverse1<Q: RayQuery>(
        &self,
        q: &mut Q,
        ray: &WideRay,
        r1: impl Fn() -> Ray<f32>,
        stack: &mut Vec<WideEntry>,
        ctr: &mut TraversalCounters,
    ) {
        if !self.bvh.unbounded.is_empty() {
            let r1 = r1();
            for &i in &self.bvh.unbounded {
                ctr.single_prims += 1;
                if q.test(self, i, &r1) {
                    return;
                }
            }
        }
        let wide = &self.bvh.wide.nodes;
        if wide.is_empty() {
            return;
        }
        let (nodes, prims) = self.walk1(q, wide, ray, r1, stack);
        ctr.single_nodes += nodes;
        ctr.single_prims += prims;
    }

    /// [`Self::traverse1`] from the root: the node visits and primitive
    /// tests it took.
    #[inline(always)]
    fn walk1<Q: RayQuery>(
        &self,
        q: &mut Q,
        wide: &[WideNode],
        ray: &WideRay,
        r1: impl Fn() -> Ray<f32>,
        stack: &mut Vec<WideEntry>,
    ) -> (u64, u64) {
        // Kept in memory, read through the reference: without this the
        // compiler keeps a second copy of the splat ray in spill slots, and
        // each ray pays for both stores (3.4% of single rays' instructions).
        let ray = std::hint::black_box(ray);
        // A stack of fixed size, indexed by hand: `Vec::push`'s capacity
        // checks and `extend_from_slice`'s memcpy cost ~11% of a ray's instructions.
        let size = self.bvh.wide.stack_size();
        if stack.len() < size {
            stack.resize(size, (0, 0, 0.0));
        }
        let mut sp = 0;
        // Counted in locals, which stay in registers (through `ctr`, each
        // visit stored its count).
        let (mut nodes, mut prims) = (0u64, 0u64);
        // The entry visited now; the rest wait on the stack.
        let mut cur: WideEntry = (0, SLOT_USED, f32::NEG_INFINITY);
        loop {
            let (child, meta, t_enter) = cur;
            let limit = q.node_limit();
            let visit = !(Q::ORDERED && t_enter > limit);
            let leaf = meta_count(meta);
            if visit && leaf > 0 {
                prims += leaf as u64;
                if self.leaf1(q, meta, child, leaf, ray, &r1) {
                    return (nodes, prims);
                }
            } else if visit {
                let node = &wide[child as usize];
                nodes += 1;
                let (mut bits, enter) = Self::enter_children(node, ray, limit);
                if Q::ORDERED && bits != 0 {
                    let s = (bits.trailing_zeros() & 7) as usize;
                    bits &= bits - 1;
                    let first = (node.child[s], node.meta[s], enter[s]);
                    if bits == 0 {
                        // One child entered (the common case): visit it next.
                        cur = first;
                        continue;
                    }
                    if bits & (bits - 1) == 0 {
                        // Two: the nearer next, the other on the stack (ties
                        // as the sort below orders them: the later slot
                        // next). Without the general sort's stores and
                        // reloads: -3.3% of single rays' instructions.
                        let s = (bits.trailing_zeros() & 7) as usize;
                        let second = (node.child[s], node.meta[s], enter[s]);
                        let (near, far) = if first.2 < second.2 { (first, second) } else { (second, first) };
                        stack[sp] = far;
                        sp += 1;
                        cur = near;
                        continue;
                    }
                    // Insertion-sort the entered slots onto the stack,
                    // farthest deepest, and visit the nearest next.
                    let base = sp;
                    stack[sp] = first;
                    sp += 1;
                    while bits != 0 {
                        let s = (bits.trailing_zeros() & 7) as usize;
                        bits &= bits - 1;
                        let e = (node.child[s], node.meta[s], enter[s]);
                        let mut j = sp;
                        while j > base && stack[j - 1].2 < e.2 {
                            stack[j] = stack[j - 1];
                            j -= 1;
                        }
                        stack[j] = e;
                        sp += 1;
                    }
                    sp -= 1;
                    cur = stack[sp];
                    continue;
                } else if !Q::ORDERED {
                    // Entered leaves are tested at once; the last interior
                    // child entered is visited next.
                    let mut down = None;
                    while bits != 0 {
                        let s = (bits.trailing_zeros() & 7) as usize;
                        bits &= bits - 1;
                        let (first, leaf) = (node.child[s], node.leaf_count(s));
                        if leaf == 0 {
                            if let Some(n) = down.replace((first, SLOT_USED, f32::NEG_INFINITY)) {
                                stack[sp] = n;
                                sp += 1;
                            }
                            continue;
                        }
                        prims += leaf as u64;
                        if self.leaf1(q, node.meta[s], first, leaf, ray, &r1) {
                            return (nodes, prims);
                        }
                    }
                    if let Some(n) = down {
                        cur = n;
                        continue;
                    }
                }
            }
            if sp == 0 {
                return (nodes, prims);
            }
            sp -= 1;
            cur = stack[sp];
        }
    }
}

/// What the packet traversal ([`Traverser8::intersect8`], [`Traverser8::occluded8`]) looks for.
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
    /// `bits` ([`Traverser8::finish1`]); returns the nodes visited.
    fn finish1(&mut self, tr: &Traverser8, root: u32, bits: i32, ray: &Ray<F8>) -> u64;
    /// Nothing is left to find (called after each unbounded primitive, leaf
    /// and finished subtree; it may update which lanes are live).
    fn done(&mut self) -> bool;
}

/// The closest hit per active lane.
struct Intersect8 {
    best: RayHit8,
    t_max: F8,
    active: F8,
}

impl PacketQuery for Intersect8 {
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
        let h = tr.scene.prims[i as usize].intersect_fast(ray, self.t_max);
        self.best.offer(&h, I8::splat(i as i32), lanes);
    }
    #[inline(always)]
    fn finish1(&mut self, tr: &Traverser8, root: u32, bits: i32, ray: &Ray<F8>) -> u64 {
        let (best, t_max) = (self.best.lanes(), self.t_max.to_array());
        let mut qs: [Intersect1; LANES] = std::array::from_fn(|l| Intersect1::new(best[l], t_max[l]));
        let n = tr.finish1_lanes(root, bits, ray, &mut qs);
        self.best = RayHit8::from_lanes(qs.map(|q| q.best));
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
        let h = tr.scene.prims[i as usize].intersect_fast(ray, self.t_max);
        self.blocked |= h.mask & lanes;
    }
    #[inline(always)]
    fn finish1(&mut self, tr: &Traverser8, root: u32, bits: i32, ray: &Ray<F8>) -> u64 {
        let t_max = self.t_max.to_array();
        let mut qs: [Occluded1; LANES] = std::array::from_fn(|l| Occluded1::new(t_max[l]));
        let n = tr.finish1_lanes(root, bits, ray, &mut qs);
        self.blocked |= F8::from(qs.map(|q| if q.blocker != MISS { f32::from_bits(u32::MAX) } else { 0.0 }));
        n
    }
    #[inline(always)]
    fn done(&mut self) -> bool {
        self.live &= !self.blocked;
        self.live.none()
    }
}

/// What a single-ray traversal ([`Traverser8::traverse1`] over the wide
/// tree, [`Traverser8::finish1`] over the binary one) looks for.
trait RayQuery {
    /// Visit children near first (closest hit) or in tree order (any hit).
    const ORDERED: bool;
    /// The farthest box entry that can still matter.
    fn limit(&self) -> f32;
    /// [`node_limit`] of [`Self::limit`], kept up to date by the query.
    fn node_limit(&self) -> f32;
    /// Test primitive `i` against the ray; `true` when the query is done.
    fn test(&mut self, tr: &Traverser8, i: u32, ray: &Ray<f32>) -> bool;
    /// Take the 8-wide leaf kernel's candidates `h` for the primitives
    /// `ids` (lanes past `ids.count` are padding); `true` when done.
    fn leaf8(&mut self, h: &Candidate<F8>, ids: LeafIds) -> bool;
}

/// The primitives of a wide leaf: `all[first..first + count]`, looked up
/// only for the lanes that hit (most visits of a leaf hit nothing, and then
/// no slice is made: making it, bounds checks included, on every visit
/// cost 1.0% of single rays' instructions on dragon_48k, PERF.md §26).
#[derive(Clone, Copy)]
struct LeafIds<'a> {
    all: &'a [u32],
    first: u32,
    count: u32,
}

impl LeafIds<'_> {
    /// The lanes that hold primitives, as bits.
    #[inline(always)]
    fn lanes(&self) -> u32 {
        (1u32 << self.count) - 1
    }

    /// The primitive of lane `l`.
    #[inline(always)]
    fn get(&self, l: usize) -> u32 {
        self.all[self.first as usize + l]
    }
}

/// One ray's closest hit.
#[derive(Clone, Copy)]
struct Intersect1 {
    best: RayHit1,
    t_max: f32,
    /// `node_limit(best.t)`, renewed after each primitive test or leaf.
    reach: f32,
}

impl Intersect1 {
    fn new(best: RayHit1, t_max: f32) -> Self {
        Intersect1 { best, t_max, reach: node_limit(best.t) }
    }
}

impl RayQuery for Intersect1 {
    const ORDERED: bool = true;
    #[inline(always)]
    fn limit(&self) -> f32 {
        self.best.t
    }
    #[inline(always)]
    fn node_limit(&self) -> f32 {
        self.reach
    }
    #[inline(always)]
    fn test(&mut self, tr: &Traverser8, i: u32, ray: &Ray<f32>) -> bool {
        let h = tr.scene.prims[i as usize].intersect_fast(ray, self.t_max);
        if h.mask {
            self.best.offer(&h, i as i32, true);
            self.reach = node_limit(self.best.t);
        }
        false
    }
    /// Each hit lane goes through the scalar tie rule, in leaf order.
    #[inline(always)]
    fn leaf8(&mut self, h: &Candidate<F8>, ids: LeafIds) -> bool {
        let mut bits = h.mask.move_mask() as u32 & ids.lanes();
        if bits == 0 {
            return false;
        }
        let (t, u, v) = (h.t.to_array(), h.u.to_array(), h.v.to_array());
        while bits != 0 {
            let l = bits.trailing_zeros() as usize;
            bits &= bits - 1;
            self.best.offer(&Candidate { mask: true, t: t[l], u: u[l], v: v[l] }, ids.get(l) as i32, true);
        }
        self.reach = node_limit(self.best.t);
        false
    }
}

/// A query that also counts the primitive tests it is asked for.
struct Counting<Q> {
    query: Q,
    tests: u64,
}

impl<Q: RayQuery> RayQuery for Counting<Q> {
    const ORDERED: bool = Q::ORDERED;
    #[inline(always)]
    fn limit(&self) -> f32 {
        self.query.limit()
    }
    #[inline(always)]
    fn node_limit(&self) -> f32 {
        self.query.node_limit()
    }
    #[inline(always)]
    fn test(&mut self, tr: &Traverser8, i: u32, ray: &Ray<f32>) -> bool {
        self.tests += 1;
        self.query.test(tr, i, ray)
    }
    #[inline(always)]
    fn leaf8(&mut self, h: &Candidate<F8>, ids: LeafIds) -> bool {
        self.tests += ids.count as u64;
        self.query.leaf8(h, ids)
    }
}

/// Is one ray blocked, and by which primitive (the first found)?
#[derive(Clone, Copy)]
struct Occluded1 {
    /// The blocker, [`MISS`] while none is found.
    blocker: i32,
    t_max: f32,
    /// `node_limit(t_max)`.
    reach: f32,
}

impl Occluded1 {
    fn new(t_max: f32) -> Self {
        Occluded1 { blocker: MISS, t_max, reach: node_limit(t_max) }
    }
}

impl RayQuery for Occluded1 {
    const ORDERED: bool = false;
    #[inline(always)]
    fn limit(&self) -> f32 {
        self.t_max
    }
    #[inline(always)]
    fn node_limit(&self) -> f32 {
        self.reach
    }
    #[inline(always)]
    fn test(&mut self, tr: &Traverser8, i: u32, ray: &Ray<f32>) -> bool {
        let blocked = tr.scene.prims[i as usize].intersect_fast(ray, self.t_max).mask;
        if blocked {
            self.blocker = i as i32;
        }
        blocked
    }
    #[inline(always)]
    fn leaf8(&mut self, h: &Candidate<F8>, ids: LeafIds) -> bool {
        let bits = h.mask.move_mask() as u32 & ids.lanes();
        if bits != 0 {
            self.blocker = ids.get(bits.trailing_zeros() as usize) as i32;
        }
        bits != 0
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::math::rng::Rng;

    /// Every value a single-ray traversal reads of its ray, as bits.
    fn bits(w: &WideRay) -> Vec<u32> {
        let r = &w.r;
        let mut v: Vec<F8> = vec![r.o.x, r.o.y, r.o.z, r.d.x, r.d.y, r.d.z, r.inv.x, r.inv.y, r.inv.z];
        v.extend([r.kz_x, r.kz_y, r.sx, r.sy, r.sz, w.t_max, w.inv_far.x, w.inv_far.y, w.inv_far.z]);
        let mut b: Vec<u32> = v.iter().flat_map(|x| x.to_array().map(f32::to_bits)).collect();
        b.push(r.k as u32);
        b
    }

    /// Direction components chosen to break the set-up: zeros of both
    /// signs, subnormals, ties of |D| between axes, values whose
    /// reciprocals overflow or whose `scale_out` reaches infinity.
    const HOSTILE: [f32; 14] = [
        0.0,
        -0.0,
        1.0,
        -1.0,
        f32::MIN_POSITIVE,
        -f32::MIN_POSITIVE,
        1.0e-45,
        -1.0e-45,
        3.0e-39,
        f32::MAX,
        -f32::MAX,
        1.0 / f32::MAX,
        0.5,
        -0.5,
    ];

    /// A lane of a [`RayBlock`] splats, bit for bit, the [`WideRay`] its ray
    /// makes alone, whatever the other lanes hold (the `_lane` queries rest on it).
    #[test]
    fn block_lanes_are_the_rays_alone() {
        let mut rng = Rng::new(7);
        let pick = |rng: &mut Rng| -> f32 {
            match rng.below(3) {
                0 => HOSTILE[rng.below(HOSTILE.len() as u32) as usize],
                1 => rng.range(-1.0, 1.0),
                _ => f32::from_bits(rng.next_u64() as u32 & 0x7fff_ffff) * if rng.below(2) == 0 { 1.0 } else { -1.0 },
            }
        };
        let mut checked = 0;
        for _ in 0..20_000 {
            let mut o = [[0.0f32; LANES]; 3];
            let mut d = [[0.0f32; LANES]; 3];
            for l in 0..LANES {
                for a in 0..3 {
                    o[a][l] = rng.range(-100.0, 100.0);
                    d[a][l] = pick(&mut rng);
                }
                // Ties of |D| between two or three axes.
                if rng.below(4) == 0 {
                    d[1][l] = -d[0][l];
                    if rng.below(2) == 0 {
                        d[2][l] = d[0][l];
                    }
                }
            }
            let v = |c: &[[f32; LANES]; 3]| V3::new(F8::from(c[0]), F8::from(c[1]), F8::from(c[2]));
            let block = RayBlock::new(v(&o), v(&d));
            for l in 0..LANES {
                let t_max = if l % 2 == 0 { f32::INFINITY } else { rng.range(0.0, 10.0) };
                let alone = Ray::new(V3::new(o[0][l], o[1][l], o[2][l]), V3::new(d[0][l], d[1][l], d[2][l]));
                let (a, b) = (WideRay::new(&alone, t_max), WideRay::from_block(&block, l, t_max));
                assert_eq!(bits(&a), bits(&b), "lane {l}: D = {:?}", alone.d);
                assert_eq!(a.rows, b.rows, "lane {l}: D = {:?}", alone.d);
                checked += 1;
            }
        }
        assert_eq!(checked, 160_000);
    }
}
