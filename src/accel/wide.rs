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
use bytemuck::{Pod, Zeroable};

/// Children per node: one ray against [`crate::lanes::LANES`] boxes.
pub const WIDTH: usize = 8;

/// `meta` of a used slot has this bit; the low bits are the leaf's primitive
/// count (0: an interior child).
pub const SLOT_USED: u32 = 1 << 31;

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
    /// Slot `k` is used.
    #[inline(always)]
    pub fn used(&self, k: usize) -> bool {
        self.meta[k] & SLOT_USED != 0
    }
    /// Primitive count of slot `k` when it is a leaf, 0 for an interior child.
    #[inline(always)]
    pub fn leaf_count(&self, k: usize) -> u32 {
        self.meta[k] & !SLOT_USED
    }
}

/// The collapsed tree; node 0 is the root (empty when the binary tree is).
#[derive(Clone, Debug, Default)]
pub struct WideBvh {
    pub nodes: Vec<WideNode>,
    /// Longest root-to-leaf path in wide nodes.
    pub depth: usize,
}

impl WideBvh {
    /// Collapse `bvh` into 8-wide nodes.
    pub fn collapse(bvh: &Bvh) -> WideBvh {
        let mut w = WideBvh::default();
        if !bvh.nodes.is_empty() {
            w.depth = collapse_node(bvh, 0, &mut w.nodes);
        }
        w
    }

    /// Entries a traversal stack needs: each visit pops one entry and pushes
    /// at most [`WIDTH`], so `(WIDTH − 1)·depth + 1` bound it.
    pub fn stack_size(&self) -> usize {
        (WIDTH - 1) * self.depth + 1
    }
}

/// Emit the wide node for binary node `n` (and, depth first, its subtrees);
/// returns the depth of the emitted subtree in wide nodes.
fn collapse_node(bvh: &Bvh, n: usize, out: &mut Vec<WideNode>) -> usize {
    let node = &bvh.nodes[n];
    // Binary nodes that become this node's children, in tree order.
    let mut slots: Vec<usize> =
        if node.is_leaf() { vec![n] } else { vec![node.first as usize, node.first as usize + 1] };
    while slots.len() < WIDTH {
        // Open the interior child with the largest surface area (the first on a tie).
        let mut pick: Option<(usize, f32)> = None;
        for (k, &s) in slots.iter().enumerate() {
            let c = &bvh.nodes[s];
            let area = c.aabb().surface_area();
            if !c.is_leaf() && pick.is_none_or(|(_, a)| area > a) {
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
        if c.is_leaf() {
            w.child[k] = c.first;
            w.meta[k] = SLOT_USED | c.count();
        } else {
            w.child[k] = out.len() as u32;
            w.meta[k] = SLOT_USED;
            depth = depth.max(1 + collapse_node(bvh, s, out));
        }
    }
    out[at] = w;
    depth
}
