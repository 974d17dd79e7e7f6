//! An 8-wide BVH, collapsed from the binary [`Bvh`]: each node holds the
//! boxes of up to eight children side by side (structure of arrays), so one
//! ray tests all eight with a single 8-wide [`slab_planes`](super::bvh::slab_planes). Incoherent rays, which
//! keep only a lane or two of a packet busy, traverse this tree one at a time
//! with full vectors instead (the layout Embree uses for single rays).
//!
//! The collapse keeps the binary tree's leaves unchanged (the same ranges of
//! [`Bvh::prim_ids`]) and only removes interior levels: a node starts from the
//! two children of a binary node and repeatedly opens the interior child with
//! the largest surface area until it has eight children or only leaves. So
//! every primitive stays in exactly one leaf and every box is a binary node's
//! box, and the pruning rule of WHITTED.md §3 makes any traversal order of it
//! find the brute-force answer.

use super::bvh::{Bvh, Node};
use crate::geometry::Shape;
use crate::math::lanes::{F8, LANES};
use crate::math::vec::V3;
use bytemuck::{Pod, Zeroable};

/// Children per node: one ray against [`crate::math::lanes::LANES`] boxes.
pub const WIDTH: usize = LANES;

/// `meta` of a used slot has this bit; the low 16 bits are the leaf's
/// primitive count (0: an interior child).
pub const SLOT_USED: u32 = 1 << 31;
/// `meta` bit of a leaf whose primitives are all spheres: their copies in
/// [`LeafLanes`] let one ray test them all with one 8-wide kernel call.
pub const SLOT_SPHERES: u32 = 1 << 30;
/// `meta` bit of a leaf whose primitives are all triangles (likewise).
pub const SLOT_TRIANGLES: u32 = 1 << 29;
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
    pub fn rows(&self) -> &[[f32; WIDTH]; 8] {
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
    /// Slot `k` is a leaf of spheres only.
    #[inline(always)]
    pub fn sphere_leaf(&self, k: usize) -> bool {
        self.meta[k] & SLOT_SPHERES != 0
    }
    /// Slot `k` is a leaf of triangles only.
    #[inline(always)]
    pub fn triangle_leaf(&self, k: usize) -> bool {
        self.meta[k] & SLOT_TRIANGLES != 0
    }
}

/// Which 8-wide kernel a primitive's leaf can use.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum LaneKind {
    Sphere,
    Triangle,
    Other,
}

fn lane_kind(s: &Shape) -> LaneKind {
    match s {
        Shape::Sphere(_) => LaneKind::Sphere,
        Shape::Triangle(_) => LaneKind::Triangle,
        _ => LaneKind::Other,
    }
}

/// Column of the clip boxes in [`LeafLanes`]: `min` in `CLIP..CLIP + 3`,
/// `max` in `CLIP + 3..CLIP + 6`.
const CLIP: usize = 9;

/// One wide leaf of spheres or triangles as one contiguous, cache-line
/// aligned block of eight lanes (lanes past the leaf's count are zero and
/// never read): rows as the columns of [`LeafLanes`] (a sphere's centre and
/// `r²` in rows 0–3, a triangle's vertices in rows 0–8, the clip box's `min`
/// in rows 9–11 and `max` in rows 12–14; row 15 pads to 512 bytes). One leaf
/// test touches 8 cache lines instead of one 32-byte piece of each of 15
/// columns, which is what incoherent single rays pay for.
#[repr(C, align(64))]
#[derive(Clone, Copy, Debug, Pod, Zeroable)]
pub struct LeafBlock {
    pub rows: [[f32; LANES]; 16],
}
const _: () = assert!(std::mem::size_of::<LeafBlock>() == 512);

impl LeafBlock {
    #[inline(always)]
    fn row(&self, r: usize) -> F8 {
        F8::from(self.rows[r & 15])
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

    /// The clip boxes as near and far planes, from the rows
    /// [`clip_rows`] chose for the ray's direction.
    #[inline(always)]
    pub fn clip8(&self, rows: &ClipRows) -> (V3<F8>, V3<F8>) {
        let (n, f) = (&rows.near, &rows.far);
        (
            V3::new(self.row(n[0]), self.row(n[1]), self.row(n[2])),
            V3::new(self.row(f[0]), self.row(f[1]), self.row(f[2])),
        )
    }
}

/// The rows of a [`LeafBlock`] holding a ray's near and far clip planes per axis.
#[derive(Clone, Copy, Debug)]
pub struct ClipRows {
    pub near: [usize; 3],
    pub far: [usize; 3],
}

/// [`ClipRows`] for a ray whose direction is negative along the axes marked in `neg`.
#[inline(always)]
pub fn clip_rows(neg: [bool; 3]) -> ClipRows {
    let row = |a: usize, near: bool| if neg[a] == near { CLIP + 3 + a } else { CLIP + a };
    ClipRows { near: [row(0, true), row(1, true), row(2, true)], far: [row(0, false), row(1, false), row(2, false)] }
}

/// The spheres and triangles of the leaves, by position in `prim_ids`
/// (structure of arrays, padded by `LANES − 1` so eight lanes can be loaded
/// from any leaf start), exactly as their [`Shape`]s hold them: a sphere's
/// centre and `r²` in columns 0–3, a triangle's vertices `a, b, c` in
/// columns 0–8, and either's padded clip box (`min`, `max`) in columns 9–14.
/// Positions of other primitives are zero and never read.
/// The same data once more as one [`LeafBlock`] per wide leaf of spheres or
/// triangles, found through `block_at` (by the leaf's first position).
#[derive(Clone, Debug, Default)]
pub struct LeafLanes {
    pub cols: [Vec<f32>; 15],
    pub blocks: Vec<LeafBlock>,
    /// Per position in `prim_ids`: the block of the leaf starting there
    /// (`u32::MAX` where none starts).
    pub block_at: Vec<u32>,
}

impl LeafLanes {
    fn new(prims: &[Shape], prim_ids: &[u32], leaves: &[(u32, u32)]) -> Self {
        let n = prim_ids.len() + LANES - 1;
        let mut s = LeafLanes {
            cols: std::array::from_fn(|_| vec![0.0; n]),
            blocks: Vec::with_capacity(leaves.len()),
            block_at: vec![u32::MAX; prim_ids.len()],
        };
        for (k, &i) in prim_ids.iter().enumerate() {
            let (v, clip): (Vec<f32>, _) = match &prims[i as usize] {
                Shape::Sphere(sp) => (vec![sp.center.x, sp.center.y, sp.center.z, sp.radius2], sp.clip),
                Shape::Triangle(t) => (t.v.iter().flat_map(|p| p.to_array()).collect(), t.clip),
                _ => continue,
            };
            for (col, &x) in s.cols.iter_mut().zip(&v) {
                col[k] = x;
            }
            for (a, (lo, hi)) in clip.min.to_array().into_iter().zip(clip.max.to_array()).enumerate() {
                s.cols[CLIP + a][k] = lo;
                s.cols[CLIP + 3 + a][k] = hi;
            }
        }
        for &(first, count) in leaves {
            let mut b = LeafBlock::zeroed();
            for (r, col) in s.cols.iter().enumerate() {
                b.rows[r][..count as usize].copy_from_slice(&col[first as usize..(first + count) as usize]);
            }
            s.block_at[first as usize] = s.blocks.len() as u32;
            s.blocks.push(b);
        }
        s
    }

    /// The block of the sphere or triangle leaf starting at position `first`.
    #[inline(always)]
    pub fn block(&self, first: u32) -> &LeafBlock {
        &self.blocks[self.block_at[first as usize] as usize]
    }

    #[inline(always)]
    fn col8(&self, c: usize, k: usize) -> F8 {
        F8::from(<[f32; LANES]>::try_from(&self.cols[c][k..k + LANES]).expect("padded"))
    }

    #[inline(always)]
    fn v8(&self, c: usize, k: usize) -> V3<F8> {
        V3::new(self.col8(c, k), self.col8(c + 1, k), self.col8(c + 2, k))
    }

    /// Spheres at positions `k .. k + 8`: centres and `r²`.
    #[inline(always)]
    pub fn spheres8(&self, k: usize) -> (V3<F8>, F8) {
        (self.v8(0, k), self.col8(3, k))
    }

    /// Triangles at positions `k .. k + 8`: vertices `a, b, c`.
    #[inline(always)]
    pub fn triangles8(&self, k: usize) -> (V3<F8>, V3<F8>, V3<F8>) {
        (self.v8(0, k), self.v8(3, k), self.v8(6, k))
    }

    /// The clip boxes at positions `k .. k + 8` as near and far planes for a
    /// ray whose direction is negative along the axes marked in `neg`.
    #[inline(always)]
    pub fn clip8(&self, k: usize, neg: [bool; 3]) -> (V3<F8>, V3<F8>) {
        let plane = |a: usize, near: bool| self.col8(if neg[a] == near { CLIP + 3 + a } else { CLIP + a }, k);
        (
            V3::new(plane(0, true), plane(1, true), plane(2, true)),
            V3::new(plane(0, false), plane(1, false), plane(2, false)),
        )
    }
}

/// The collapsed tree; node 0 is the root (empty when the binary tree is).
#[derive(Clone, Debug, Default)]
pub struct WideBvh {
    pub nodes: Vec<WideNode>,
    /// Longest root-to-leaf path in wide nodes.
    pub depth: usize,
    pub lanes: LeafLanes,
}

impl WideBvh {
    /// Collapse `bvh`, built over `prims`, into 8-wide nodes.
    pub fn collapse(bvh: &Bvh, prims: &[Shape]) -> WideBvh {
        let mut w = WideBvh::default();
        if !bvh.nodes.is_empty() {
            let kinds: Vec<LaneKind> = bvh.prim_ids.iter().map(|&i| lane_kind(&prims[i as usize])).collect();
            w.depth = collapse_node(bvh, &Leaves::new(bvh, &kinds), 0, &mut w.nodes);
            let mut lane_leaves = Vec::new();
            for n in &w.nodes {
                for k in (0..WIDTH).filter(|&k| n.sphere_leaf(k) || n.triangle_leaf(k)) {
                    lane_leaves.push((n.child[k], n.leaf_count(k)));
                }
            }
            w.lanes = LeafLanes::new(prims, &bvh.prim_ids, &lane_leaves);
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
/// in `prim_ids`, and one 8-wide test covers them all, so its interior boxes
/// would only cost).
struct Leaves {
    /// Per binary node: `(first, count)` of its subtree's primitives.
    range: Vec<(u32, u32)>,
    /// Per binary node: its subtree is one wide leaf.
    leaf: Vec<bool>,
    /// Per binary node: the kind all its subtree's primitives share, if any.
    kind: Vec<LaneKind>,
}

impl Leaves {
    fn new(bvh: &Bvh, kinds: &[LaneKind]) -> Leaves {
        let n = bvh.nodes.len();
        let mut l = Leaves { range: vec![(0, 0); n], leaf: vec![false; n], kind: vec![LaneKind::Other; n] };
        let common = |a: LaneKind, b: LaneKind| if a == b { a } else { LaneKind::Other };
        // Children come after their parent, so a reverse sweep sees them first.
        for i in (0..n).rev() {
            let node = &bvh.nodes[i];
            if node.is_leaf() {
                let r = node.first as usize..(node.first + node.count()) as usize;
                l.range[i] = (node.first, node.count());
                l.kind[i] = kinds[r].iter().copied().reduce(common).unwrap_or(LaneKind::Other);
                l.leaf[i] = true;
            } else {
                let (a, b) = (node.first as usize, node.first as usize + 1);
                l.range[i] = (l.range[a].0, l.range[a].1 + l.range[b].1);
                l.kind[i] = common(l.kind[a], l.kind[b]);
                l.leaf[i] = l.kind[i] != LaneKind::Other && l.range[i].1 as usize <= LANES;
            }
        }
        l
    }
}

/// Emit the wide node for binary node `n` (and, depth first, its subtrees);
/// returns the depth of the emitted subtree in wide nodes.
fn collapse_node(bvh: &Bvh, leaves: &Leaves, n: usize, out: &mut Vec<WideNode>) -> usize {
    let node = &bvh.nodes[n];
    // Binary nodes that become this node's children, in tree order.
    let mut slots: Vec<usize> =
        if leaves.leaf[n] { vec![n] } else { vec![node.first as usize, node.first as usize + 1] };
    while slots.len() < WIDTH {
        // Open the interior child with the largest surface area (the first on a tie).
        let mut pick: Option<(usize, f32)> = None;
        for (k, &s) in slots.iter().enumerate() {
            let area = bvh.nodes[s].aabb().surface_area();
            if !leaves.leaf[s] && pick.is_none_or(|(_, a)| area > a) {
                pick = Some((k, area));
            }
        }
        let Some((k, _)) = pick else { break };
        let first = bvh.nodes[slots[k]].first as usize;
        slots.splice(k..=k, [first, first + 1]);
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
            let kind = match leaves.kind[s] {
                LaneKind::Sphere => SLOT_SPHERES,
                LaneKind::Triangle => SLOT_TRIANGLES,
                LaneKind::Other => 0,
            };
            w.meta[k] = SLOT_USED | kind | count;
        } else {
            w.child[k] = out.len() as u32;
            w.meta[k] = SLOT_USED;
            depth = depth.max(1 + collapse_node(bvh, leaves, s, out));
        }
    }
    out[at] = w;
    depth
}
