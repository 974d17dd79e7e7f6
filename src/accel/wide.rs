//! An 8-wide BVH, collapsed from the binary [`Bvh`]: each node holds the
//! boxes of up to eight children side by side (structure of arrays), so one
//! ray tests all eight with a single 8-wide [`slab_planes`](super::bvh::slab_planes). Incoherent rays, which
//! keep only a lane or two of a packet busy, traverse this tree one at a time
//! with full vectors instead (the layout Embree uses for single rays).
//!
//! The collapse keeps the binary tree's leaves unchanged (the same ranges of
//! [`Bvh::prim_ids`]) and only removes interior levels: of every way to do
//! that with at most eight children per node, it takes the one whose wide
//! nodes have the least total surface area (the `Plan`, a dynamic
//! programme over binary nodes and slot budgets). So every primitive stays
//! in exactly one leaf and every box is a binary node's box, and the pruning
//! rule of WHITTED.md §3 makes any traversal order of it find the
//! brute-force answer.

use super::bvh::{Bvh, Node};
use crate::geometry::{ConeLanes, Shape};
use crate::math::lanes::{Real, F8, LANES};
use crate::math::vec::V3;
use bytemuck::{Pod, Zeroable};

/// Children per node: one ray against [`crate::math::lanes::LANES`] boxes.
pub const WIDTH: usize = LANES;

/// `meta` of a used slot has this bit; the low 16 bits are the leaf's
/// primitive count (0: an interior child).
pub const SLOT_USED: u32 = 1 << 31;
/// `meta` bit of a leaf that holds spheres and only primitives with an
/// 8-wide kernel: their copies in [`LeafLanes`] let one ray test all its
/// spheres with one 8-wide kernel call.
pub const SLOT_SPHERES: u32 = 1 << 30;
/// `meta` bit of such a leaf that holds triangles (likewise).
pub const SLOT_TRIANGLES: u32 = 1 << 29;
/// `meta` bit of such a leaf that holds cones (likewise).
pub const SLOT_CONES: u32 = 1 << 28;
/// Any of the kinds with an 8-wide leaf kernel.
pub const SLOT_LANES: u32 = SLOT_SPHERES | SLOT_TRIANGLES | SLOT_CONES;
const COUNT: u32 = 0xFFFF;

/// The leaf primitive count held in a slot's `meta` (0: an interior child).
#[inline(always)]
pub fn meta_count(meta: u32) -> u32 {
    meta & COUNT
}

/// One wide node, 256 bytes: the children's boxes by axis, then per slot the
/// child (a wide node index, or the first index into `prim_ids` for a leaf)
/// and its `meta`. Unused slots have `meta == 0`; their boxes are never
/// trusted (the traversal masks them out with `meta`'s sign bit).
#[repr(C, align(32))]
#[derive(Clone, Copy, Debug, Pod, Zeroable, PartialEq)]
pub struct WideNode {
    pub min: [[f32; WIDTH]; 3],
    pub max: [[f32; WIDTH]; 3],
    pub child: [u32; WIDTH],
    pub meta: [u32; WIDTH],
}
const _: () = assert!(std::mem::size_of::<WideNode>() == 256);

impl WideNode {
    /// The child boxes as rows of lanes: rows 0–2 the `min` planes by axis,
    /// rows 3–5 the `max` planes (rows 6 and 7 are `child` and `meta`).
    #[inline(always)]
    pub fn rows(&self) -> &Rows {
        bytemuck::cast_ref(self)
    }

    /// Slot `k` is used.
    #[inline(always)]
    pub fn used(&self, k: usize) -> bool {
        self.meta[k] & SLOT_USED != 0
    }
    /// Primitive count of slot `k` when it is a leaf, 0 for an interior child.
    #[inline(always)]
    pub fn leaf_count(&self, k: usize) -> u32 {
        meta_count(self.meta[k])
    }
    /// Slot `k` is a leaf of 8-wide kinds that holds spheres.
    #[inline(always)]
    pub fn sphere_leaf(&self, k: usize) -> bool {
        self.meta[k] & SLOT_SPHERES != 0
    }
    /// Slot `k` is a leaf of 8-wide kinds that holds triangles.
    #[inline(always)]
    pub fn triangle_leaf(&self, k: usize) -> bool {
        self.meta[k] & SLOT_TRIANGLES != 0
    }
    /// Slot `k` is a leaf of 8-wide kinds that holds cones.
    #[inline(always)]
    pub fn cone_leaf(&self, k: usize) -> bool {
        self.meta[k] & SLOT_CONES != 0
    }
}

/// The `meta` bit of a primitive's kind ([`SLOT_SPHERES`],
/// [`SLOT_TRIANGLES`], [`SLOT_CONES`]), or [`OTHER`] for a kind without an
/// 8-wide kernel.
fn lane_kind(s: &Shape) -> u32 {
    match s {
        Shape::Sphere(_) => SLOT_SPHERES,
        Shape::Triangle(_) => SLOT_TRIANGLES,
        Shape::Cone(_) => SLOT_CONES,
        _ => OTHER,
    }
}

/// The kind bit of primitives without an 8-wide kernel (never in `meta`).
const OTHER: u32 = 1 << 27;

/// Rows of a [`LeafBlock`]'s `data` holding a primitive's own values (a
/// cone's twelve are the most).
const DATA: usize = 12;
/// The rows of [`LeafBlock::data`] that mark, as float masks, the lanes
/// holding spheres, triangles and cones (one leaf may mix the three).
const KIND_ROWS: usize = DATA;

/// A primitive's values as its 8-wide kernel takes them (rows `0..DATA` of
/// its lane in a [`LeafBlock`], zero past its own) and its clip box; `None`
/// for a kind without one.
fn lane_values(s: &Shape) -> Option<([f32; DATA], crate::geometry::Aabb)> {
    let mut v = [0.0; DATA];
    let (vals, clip): (Vec<f32>, _) = match s {
        Shape::Sphere(sp) => (vec![sp.center.x, sp.center.y, sp.center.z, sp.radius2], sp.clip),
        Shape::Triangle(t) => (t.v.iter().flat_map(|p| p.to_array()).collect(), t.clip),
        Shape::Cone(c) => {
            let mut x: Vec<f32> = [c.base, c.axis, c.mid].iter().flat_map(|p| p.to_array()).collect();
            x.extend([c.height, c.r0, c.slope]);
            (x, c.clip)
        }
        _ => return None,
    };
    v[..vals.len()].copy_from_slice(&vals);
    Some((v, clip))
}

/// One wide leaf of spheres, triangles or cones as one contiguous, cache-line
/// aligned block of eight lanes (lanes past the leaf's count are zero and
/// never read): a primitive's own values in `data` (a sphere's centre and
/// `r²` in rows 0–3, a triangle's vertices in rows 0–8, a cone's base,
/// axis, middle, height, `r0` and slope in rows 0–11; rows 12–14 mark each
/// lane's kind) and its clip box in `clip` (`min` in rows 0–2, `max` in
/// 3–5; the rest pads). One leaf test touches the block's few cache lines
/// (the layout replaced columns per value, one 32-byte piece of each per
/// leaf, which is what incoherent single rays paid for).
#[repr(C, align(64))]
#[derive(Clone, Copy, Debug, Pod, Zeroable)]
pub struct LeafBlock {
    pub data: [[f32; LANES]; 16],
    pub clip: [[f32; LANES]; 8],
}
const _: () = assert!(std::mem::size_of::<LeafBlock>() == 768);

impl LeafBlock {
    #[inline(always)]
    fn row(&self, r: usize) -> F8 {
        // `& 15` keeps the index provably in bounds, so no check is emitted.
        F8::from(self.data[r & 15])
    }

    #[inline(always)]
    fn v8(&self, r: usize) -> V3<F8> {
        V3::new(self.row(r), self.row(r + 1), self.row(r + 2))
    }

    /// The spheres: centres and `r²`.
    #[inline(always)]
    pub fn spheres8(&self) -> (V3<F8>, F8) {
        (self.v8(0), self.row(3))
    }

    /// The triangles: vertices `a, b, c`.
    #[inline(always)]
    pub fn triangles8(&self) -> (V3<F8>, V3<F8>, V3<F8>) {
        (self.v8(0), self.v8(3), self.v8(6))
    }

    /// The cones.
    #[inline(always)]
    pub fn cones8(&self) -> ConeLanes<F8> {
        ConeLanes {
            base: self.v8(0),
            axis: self.v8(3),
            mid: self.v8(6),
            height: self.row(9),
            r0: self.row(10),
            slope: self.row(11),
        }
    }

    /// The lanes holding primitives of `kind` (one `meta` kind bit), as a float mask.
    #[inline(always)]
    pub fn kind_mask(&self, kind: u32) -> F8 {
        self.row(KIND_ROWS + kind_index(kind))
    }

    /// The clip boxes as near and far planes, from the rows
    /// [`ClipRows`] chose for the ray's direction.
    #[inline(always)]
    pub fn clip8(&self, rows: &ClipRows) -> (V3<F8>, V3<F8>) {
        rows.planes(&self.clip)
    }
}

/// 0, 1, 2 for the kind bits of spheres, triangles and cones.
#[inline(always)]
fn kind_index(kind: u32) -> usize {
    match kind {
        SLOT_SPHERES => 0,
        SLOT_TRIANGLES => 1,
        _ => 2,
    }
}

/// Eight rows of eight lanes: the shape of a [`WideNode`]'s child boxes
/// (with its `child` and `meta`) and of a [`LeafBlock`]'s clip boxes, both
/// with `min` in rows 0–2 and `max` in rows 3–5.
pub type Rows = [[f32; WIDTH]; 8];

/// Which rows of a [`Rows`] hold a ray's near and far planes per axis
/// (`max` is the near plane where the ray runs towards −axis), chosen once
/// per ray, so each box test loads its planes without selects. Kept as byte
/// offsets, so a load needs no index arithmetic.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ClipRows {
    /// Byte offsets of the near rows, then the far rows: each `32·r` for a
    /// row `r < 6` (only [`ClipRows::of_octant`] makes them).
    offsets: [u32; 6],
}

impl ClipRows {
    /// The rows of each direction octant (bit `a` of the index set where
    /// the direction is negative along axis `a`).
    const OCTANTS: [ClipRows; 8] = {
        const ROW: u32 = std::mem::size_of::<[f32; WIDTH]>() as u32;
        let mut t = [ClipRows { offsets: [0; 6] }; 8];
        let mut oct = 0;
        while oct < 8 {
            let mut a = 0;
            while a < 3 {
                let neg = (oct >> a) & 1 == 1;
                t[oct].offsets[a] = ROW * if neg { 3 + a as u32 } else { a as u32 };
                t[oct].offsets[3 + a] = ROW * if neg { a as u32 } else { 3 + a as u32 };
                a += 1;
            }
            oct += 1;
        }
        t
    };

    /// The rows for a ray whose direction is negative along the axes marked in `neg`.
    #[inline(always)]
    pub fn new(neg: [bool; 3]) -> Self {
        Self::of_octant(neg[0] as usize | (neg[1] as usize) << 1 | (neg[2] as usize) << 2)
    }

    /// The rows for direction octant `oct` (bit `a` set where the
    /// direction is negative along axis `a`; bits past 2 are ignored).
    #[inline(always)]
    pub fn of_octant(oct: usize) -> Self {
        Self::OCTANTS[oct & 7]
    }

    /// The near and far planes of the boxes in `rows`.
    #[inline(always)]
    pub fn planes(&self, rows: &Rows) -> (V3<F8>, V3<F8>) {
        let base = rows.as_ptr() as *const u8;
        let at = |k: usize| -> F8 {
            // SAFETY: `offsets[k]` is `32·r` with `r < 6` (see `OCTANTS`), so the
            // 32 bytes it starts are row `r` of `rows`, in bounds and aligned
            // as an `[f32; 8]`. (A checked index cost two instructions per
            // plane, 12 of a node visit's ~63.)
            F8::from(unsafe { std::ptr::read(base.add(self.offsets[k] as usize) as *const [f32; WIDTH]) })
        };
        (V3::new(at(0), at(1), at(2)), V3::new(at(3), at(4), at(5)))
    }
}

/// The spheres, triangles and cones of the wide leaves whose primitives all
/// have an 8-wide kernel, one [`LeafBlock`] per such leaf (found through
/// `block_at`, by the leaf's first position in `prim_ids`), exactly as their
/// [`Shape`]s hold them: a sphere's centre and `r²` in rows 0–3, a
/// triangle's vertices `a, b, c` in rows 0–8, a cone's base, unit axis,
/// middle, height, `r0` and slope in rows 0–11, each one's padded clip box
/// in the block's `clip` rows; and every position's kind.
#[derive(Clone, Debug, Default)]
pub struct LeafLanes {
    /// Per position: the primitive's kind bit (as in `meta`; 0 for other kinds).
    pub kind: Vec<u32>,
    pub blocks: Vec<LeafBlock>,
    /// Per position in `prim_ids`: the block of the leaf starting there
    /// (`u32::MAX` where none starts).
    pub block_at: Vec<u32>,
}

impl LeafLanes {
    fn new(prims: &[Shape], prim_ids: &[u32], leaves: &[(u32, u32)]) -> Self {
        let mut s = LeafLanes {
            kind: prim_ids.iter().map(|&i| lane_kind(&prims[i as usize]) & SLOT_LANES).collect(),
            blocks: Vec::with_capacity(leaves.len()),
            block_at: vec![u32::MAX; prim_ids.len()],
        };
        for &(first, count) in leaves {
            let mut b = LeafBlock::zeroed();
            for l in 0..count as usize {
                let k = first as usize + l;
                let Some((v, clip)) = lane_values(&prims[prim_ids[k] as usize]) else { continue };
                for (r, &x) in v.iter().enumerate() {
                    b.data[r][l] = x;
                }
                for (a, (lo, hi)) in clip.min.to_array().into_iter().zip(clip.max.to_array()).enumerate() {
                    b.clip[a][l] = lo;
                    b.clip[3 + a][l] = hi;
                }
                b.data[KIND_ROWS + kind_index(s.kind[k])][l] = f32::from_bits(u32::MAX);
            }
            s.block_at[first as usize] = s.blocks.len() as u32;
            s.blocks.push(b);
        }
        s
    }

    /// The block of the sphere, triangle or cone leaf starting at position `first`.
    #[inline(always)]
    pub fn block(&self, first: u32) -> &LeafBlock {
        &self.blocks[self.block_at[first as usize] as usize]
    }
}

/// The collapsed tree; node 0 is the root (empty when the binary tree is).
#[derive(Clone, Debug)]
pub struct WideBvh {
    pub nodes: Vec<WideNode>,
    /// Longest root-to-leaf path in wide nodes.
    pub depth: usize,
    pub lanes: LeafLanes,
    /// The median, over the leaves, of their boxes' largest extent
    /// (infinite for a tree without leaves): the scale of a "typical
    /// leaf" the shadow stage's switch measures origin spreads by.
    pub median_leaf_extent: f32,
}

impl Default for WideBvh {
    fn default() -> Self {
        WideBvh { nodes: Vec::new(), depth: 0, lanes: LeafLanes::default(), median_leaf_extent: f32::INFINITY }
    }
}

/// [`WideBvh::median_leaf_extent`] of `nodes`.
fn median_leaf_extent(nodes: &[WideNode]) -> f32 {
    let mut e: Vec<f32> = Vec::new();
    for n in nodes {
        for k in (0..WIDTH).filter(|&k| n.used(k) && n.leaf_count(k) > 0) {
            e.push((0..3).map(|a| n.max[a][k] - n.min[a][k]).fold(0.0, |m: f32, x| m.max_cs(x)));
        }
    }
    if e.is_empty() {
        return f32::INFINITY;
    }
    let m = e.len() / 2;
    *e.select_nth_unstable_by(m, f32::total_cmp).1
}

impl WideBvh {
    /// Collapse `bvh`, built over `prims`, into 8-wide nodes.
    pub fn collapse(bvh: &Bvh, prims: &[Shape]) -> WideBvh {
        let mut w = WideBvh::default();
        if !bvh.nodes.is_empty() {
            let kinds: Vec<u32> = bvh.prim_ids.iter().map(|&i| lane_kind(&prims[i as usize])).collect();
            let leaves = Leaves::new(bvh, &kinds);
            let plan = Plan::new(bvh, &leaves);
            w.depth = collapse_node(bvh, &leaves, &plan, 0, &mut w.nodes);
            let mut lane_leaves = Vec::new();
            for n in &w.nodes {
                for k in (0..WIDTH).filter(|&k| n.meta[k] & SLOT_LANES != 0) {
                    lane_leaves.push((n.child[k], n.leaf_count(k)));
                }
            }
            w.lanes = LeafLanes::new(prims, &bvh.prim_ids, &lane_leaves);
            w.median_leaf_extent = median_leaf_extent(&w.nodes);
        }
        w
    }

    /// Entries a traversal stack needs: each visit pops one entry and pushes
    /// at most [`WIDTH`], so `(WIDTH − 1)·depth + 1` bound it.
    pub fn stack_size(&self) -> usize {
        (WIDTH - 1) * self.depth + 1
    }
}

/// Which binary nodes become leaves of the wide tree, and their primitives:
/// every binary leaf, and every subtree of at most [`LANES`] primitives that
/// are all spheres or all triangles (a subtree's primitives are contiguous
/// in `prim_ids`, and one 8-wide test covers them all, so its interior
/// boxes would only cost). A leaf whose primitives all have an 8-wide
/// kernel (spheres, triangles, cones, in any mix) gets their copies in
/// [`LeafLanes`] and one kernel call per kind.
struct Leaves {
    /// Per binary node: `(first, count)` of its subtree's primitives.
    range: Vec<(u32, u32)>,
    /// Per binary node: its subtree is one wide leaf.
    leaf: Vec<bool>,
    /// Per binary node: the kind bits of its subtree's primitives.
    kind: Vec<u32>,
}

impl Leaves {
    fn new(bvh: &Bvh, kinds: &[u32]) -> Leaves {
        let n = bvh.nodes.len();
        let mut l = Leaves { range: vec![(0, 0); n], leaf: vec![false; n], kind: vec![0; n] };
        // Children come after their parent, so a reverse sweep sees them first.
        for i in (0..n).rev() {
            let node = &bvh.nodes[i];
            if node.is_leaf() {
                let r = node.first as usize..(node.first + node.count()) as usize;
                l.range[i] = (node.first, node.count());
                l.kind[i] = kinds[r].iter().fold(0, |k, &x| k | x);
                l.leaf[i] = true;
            } else {
                let (a, b) = (node.first as usize, node.first as usize + 1);
                l.range[i] = (l.range[a].0, l.range[a].1 + l.range[b].1);
                l.kind[i] = l.kind[a] | l.kind[b];
                // Merged only when all spheres or all triangles: the
                // reference walks this tree one primitive at a time, and a
                // merged leaf of cones (or of mixed kinds) costs it more
                // tests than the boxes it saves (rings_s7: +7% of its
                // instructions, +11% of its time; PERF.md §14).
                let merge = l.kind[i] == SLOT_SPHERES || l.kind[i] == SLOT_TRIANGLES;
                l.leaf[i] = merge && l.range[i].1 as usize <= LANES;
            }
        }
        l
    }

    /// The `meta` kind bits of the wide leaf at binary node `i`: its kinds
    /// when all have an 8-wide kernel (and it fits one), else none.
    fn lane_bits(&self, i: usize) -> u32 {
        if self.kind[i] & OTHER == 0 && self.range[i].1 as usize <= LANES {
            self.kind[i]
        } else {
            0
        }
    }
}

/// Which binary nodes become the wide tree's nodes and which are opened
/// into their parent's slots: of every way to cut the binary tree into
/// nodes of at most [`WIDTH`] slots that keeps [`Leaves`]' leaves, the one
/// whose wide nodes have the least total surface area (each leaf is one
/// slot in every such cut, so the leaves' cost is the same in all of them,
/// and the surface area heuristic's expected node visits are what
/// differ). Found bottom-up as in Ylitalo, Karras and Laine (2017):
/// `forest[n][i − 1]` is the least area of the wide nodes below binary
/// node `n`'s subtree covered by at most `i` slots: `n` itself as one slot
/// (a leaf, or a wide node of its own: its area plus its children's
/// subtrees in [`WIDTH`] slots), or its two children's subtrees in `j` and
/// `i − j` slots. (The greedy rule it replaced, opening the largest child
/// until eight, left many nodes of two slots.)
struct Plan {
    forest: Vec<[f32; WIDTH]>,
    /// Per node and slot budget `i`: the slots given to its first child
    /// when it is opened (0: `n` is one slot).
    split: Vec<[u8; WIDTH]>,
    /// Per node: the slots its first child's subtree gets when `n` is a
    /// wide node (its two children share [`WIDTH`]).
    node_split: Vec<u8>,
}

impl Plan {
    fn new(bvh: &Bvh, leaves: &Leaves) -> Plan {
        let n = bvh.nodes.len();
        let mut p = Plan { forest: vec![[0.0; WIDTH]; n], split: vec![[0; WIDTH]; n], node_split: vec![0; n] };
        // Children come after their parent, so a reverse sweep sees them first.
        for i in (0..n).rev() {
            let node = &bvh.nodes[i];
            if leaves.leaf[i] {
                // One slot, whatever the budget; it adds no wide node.
                continue;
            }
            let (a, b) = (node.first as usize, node.first as usize + 1);
            // The least area of the two children's subtrees in `k` slots,
            // and the first child's share (the smallest on a tie).
            let share = |p: &Plan, k: usize| {
                (1..k).map(|j| (p.forest[a][j - 1] + p.forest[b][k - j - 1], j)).min_by(|x, y| x.0.total_cmp(&y.0))
            };
            let (inner, j) = share(&p, WIDTH).expect("WIDTH ≥ 2");
            let one = node.aabb().surface_area() + inner;
            p.node_split[i] = j as u8;
            p.forest[i][0] = one;
            for k in 2..=WIDTH {
                let (open, j) = share(&p, k).expect("k ≥ 2");
                (p.forest[i][k - 1], p.split[i][k - 1]) = if open < one { (open, j as u8) } else { (one, 0) };
            }
        }
        p
    }

    /// The binary nodes that make up the slots of a budget of `k` for
    /// binary node `n`'s subtree, in tree order.
    fn slots(&self, bvh: &Bvh, n: usize, k: usize, out: &mut Vec<usize>) {
        match self.split[n][k - 1] as usize {
            0 => out.push(n),
            j => {
                let a = bvh.nodes[n].first as usize;
                self.slots(bvh, a, j, out);
                self.slots(bvh, a + 1, k - j, out);
            }
        }
    }
}

/// Emit the wide node for binary node `n` (and, depth first, its subtrees);
/// returns the depth of the emitted subtree in wide nodes.
fn collapse_node(bvh: &Bvh, leaves: &Leaves, plan: &Plan, n: usize, out: &mut Vec<WideNode>) -> usize {
    let node = &bvh.nodes[n];
    // Binary nodes that become this node's children, in tree order.
    let mut slots = Vec::with_capacity(WIDTH);
    if leaves.leaf[n] {
        slots.push(n);
    } else {
        let (a, j) = (node.first as usize, plan.node_split[n] as usize);
        plan.slots(bvh, a, j, &mut slots);
        plan.slots(bvh, a + 1, WIDTH - j, &mut slots);
    }
    let at = out.len();
    out.push(WideNode::zeroed());
    let mut w = WideNode::zeroed();
    let mut depth = 1;
    for (k, &s) in slots.iter().enumerate() {
        let c: &Node = &bvh.nodes[s];
        for a in 0..3 {
            w.min[a][k] = c.min[a];
            w.max[a][k] = c.max[a];
        }
        if leaves.leaf[s] {
            let (first, count) = leaves.range[s];
            w.child[k] = first;
            w.meta[k] = SLOT_USED | leaves.lane_bits(s) | count;
        } else {
            w.child[k] = out.len() as u32;
            w.meta[k] = SLOT_USED;
            depth = depth.max(1 + collapse_node(bvh, leaves, plan, s, out));
        }
    }
    out[at] = w;
    depth
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::geometry::{Cone, Polygon, Sphere, Triangle};
    use crate::math::rng::Rng;

    /// Every way to cover binary node `n`'s subtree with exactly `k`
    /// slots that keeps the wide leaves whole, as the slots' binary nodes
    /// (each cover once).
    fn covers(bvh: &Bvh, leaves: &Leaves, n: usize, k: usize) -> Vec<Vec<usize>> {
        let node = &bvh.nodes[n];
        if k == 1 {
            return vec![vec![n]];
        }
        let mut all = Vec::new();
        if !leaves.leaf[n] {
            let a = node.first as usize;
            for j in 1..k {
                for x in covers(bvh, leaves, a, j) {
                    for y in covers(bvh, leaves, a + 1, k - j) {
                        all.push([x.clone(), y].concat());
                    }
                }
            }
        }
        all
    }

    /// The least total area of the wide nodes at and below binary node
    /// `n` as one slot, by enumerating every cover of its subtree with two
    /// to eight slots (the definition [`Plan`] finds bottom-up); memoised
    /// per node in `memo`.
    fn least_area(bvh: &Bvh, leaves: &Leaves, n: usize, memo: &mut Vec<Option<f64>>) -> f64 {
        if leaves.leaf[n] {
            return 0.0;
        }
        if let Some(c) = memo[n] {
            return c;
        }
        let mut best = f64::INFINITY;
        for k in 2..=WIDTH {
            for cover in covers(bvh, leaves, n, k) {
                let c: f64 = cover.iter().map(|&s| least_area(bvh, leaves, s, memo)).sum();
                best = best.min(c);
            }
        }
        best += bvh.nodes[n].aabb().surface_area() as f64;
        memo[n] = Some(best);
        best
    }

    /// The total area of the emitted wide nodes, and their slots in use.
    fn tree_area(w: &WideBvh) -> (f64, Vec<usize>) {
        let mut area = 0.0;
        let mut slots = Vec::new();
        for nd in &w.nodes {
            let used: Vec<usize> = (0..WIDTH).filter(|&k| nd.used(k)).collect();
            let b = used.iter().fold(crate::geometry::Aabb::EMPTY, |b, &k| {
                b.union(&crate::geometry::Aabb {
                    min: V3::new(nd.min[0][k], nd.min[1][k], nd.min[2][k]),
                    max: V3::new(nd.max[0][k], nd.max[1][k], nd.max[2][k]),
                })
            });
            area += b.surface_area() as f64;
            slots.push(used.len());
        }
        (area, slots)
    }

    /// A few dozen primitives of mixed kinds (triangles mostly; spheres,
    /// cones and polygons), clustered so that the tree has leaves of
    /// several sizes.
    fn scene(rng: &mut Rng, n: usize) -> Vec<Shape> {
        (0..n)
            .map(|i| {
                let c = rng.v3(-4.0, 4.0) * if i % 3 == 0 { 1.0 } else { 0.3 };
                let e = |rng: &mut Rng| c + rng.v3(-0.5, 0.5);
                match rng.below(10) {
                    0 => Shape::Sphere(Sphere::new(c, rng.range(0.05, 0.4))),
                    1 => Shape::Cone(Cone::new(c, 0.2, e(rng), 0.1)),
                    2 => Shape::Polygon(Polygon::new(vec![c, e(rng), e(rng), e(rng)])),
                    _ => Shape::Triangle(Triangle::new(c, e(rng), e(rng), None)),
                }
            })
            .collect()
    }

    /// The plan is the least-area collapse: on random trees its root's
    /// area equals the least over every cut into nodes of at most eight
    /// slots that keeps the leaves (found by enumeration), and the emitted
    /// wide nodes have that area (a wide node's box is its binary node's,
    /// the union of its slots). The plan sums in `f32`, the checks in
    /// `f64`: equal to 1e-5.
    #[test]
    fn plan_is_the_least_area_collapse() {
        let mut rng = Rng::new(11);
        let mut fuller = 0;
        for case in 0..60 {
            let prims = scene(&mut rng, 4 + case % 40);
            let bvh = Bvh::build(&prims);
            let kinds: Vec<u32> = bvh.prim_ids.iter().map(|&i| lane_kind(&prims[i as usize])).collect();
            let leaves = Leaves::new(&bvh, &kinds);
            if bvh.nodes.is_empty() || leaves.leaf[0] {
                continue;
            }
            let plan = Plan::new(&bvh, &leaves);
            let want = least_area(&bvh, &leaves, 0, &mut vec![None; bvh.nodes.len()]);
            let got = plan.forest[0][0] as f64;
            assert!((got - want).abs() <= 1e-5 * want, "case {case}: plan {got}, least {want}");
            let (emitted, slots) = tree_area(&bvh.wide);
            assert!((emitted - got).abs() <= 1e-5 * got, "case {case}: emitted {emitted}, plan {got}");
            fuller += slots.iter().filter(|&&n| n > 2).count();
        }
        assert!(fuller > 0, "the random trees never needed a node of more than two slots");
    }
}
