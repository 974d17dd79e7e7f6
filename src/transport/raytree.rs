//! The lecture's ray tree of one pixel: every ray a node, with its kind,
//! depth, what it hit, its throughput weight and what it deposited. Both
//! engines can record one; [`RayTree::render_text`] prints it in a canonical
//! order (children by kind, shadow rays by light), so the two engines'
//! trees print identically when they agree. [`svg`] draws it as a diagram,
//! [`crate::tools::overlay`] over the rendered image.

pub mod svg;

use crate::frame::stats::RayKind;
use crate::math::vec::Vec3;
use std::fmt::Write;

/// The most rays a ray tree may have to be stored and printed (`raytree`,
/// `--check-finite`'s report): a tree grows as 2^depth, and 100,000 nodes
/// take about 7 MB stored and 15 MB as text. Larger trees are counted
/// without storing them ([`crate::reference::tree_size`]) and refused.
pub const MAX_TREE_NODES: u64 = 100_000;

#[derive(Clone, Debug, PartialEq)]
pub struct TreeNode {
    pub parent: Option<u32>,
    pub kind: RayKind,
    /// Eye ray = 1; a shadow ray carries its parent's depth.
    pub depth: u32,
    /// The light a shadow ray tests.
    pub light: Option<u32>,
    /// The primitive hit (closest hit), or the blocker (shadow ray).
    pub prim: Option<u32>,
    pub t: f32,
    /// Throughput `T` the ray carries.
    pub weight: Vec3,
    /// What this node deposited on the film (ambient at a hit, sky at a miss,
    /// the light's share for an unblocked shadow ray).
    pub contribution: Vec3,
}

#[derive(Clone, Debug, Default)]
pub struct RayTree {
    pub nodes: Vec<TreeNode>,
}

impl RayTree {
    pub fn push(&mut self, n: TreeNode) -> u32 {
        self.nodes.push(n);
        (self.nodes.len() - 1) as u32
    }

    /// Each node's children (and, last, the roots) in the canonical order:
    /// by kind, then light, then index. Built once: O(n log n).
    fn children(&self) -> Vec<Vec<u32>> {
        let n = self.nodes.len();
        let mut c = vec![Vec::new(); n + 1];
        for (i, node) in self.nodes.iter().enumerate() {
            c[node.parent.map_or(n, |p| p as usize)].push(i as u32);
        }
        for v in &mut c {
            v.sort_by_key(|&i| {
                let n = &self.nodes[i as usize];
                (n.kind, n.light)
            });
        }
        c
    }

    /// The tree as indented text, one node a line.
    pub fn render_text(&self) -> String {
        let mut s = String::new();
        let children = self.children();
        // Depth first with an explicit stack: a deep tree must not overflow the call stack.
        let mut stack: Vec<(u32, usize)> = children[self.nodes.len()].iter().rev().map(|&r| (r, 0)).collect();
        while let Some((i, indent)) = stack.pop() {
            self.write_node(&mut s, i, indent);
            stack.extend(children[i as usize].iter().rev().map(|&c| (c, indent + 1)));
        }
        s
    }

    fn write_node(&self, s: &mut String, i: u32, indent: usize) {
        let n = &self.nodes[i as usize];
        let hit = match (n.kind, n.prim) {
            (RayKind::Shadow, Some(p)) => format!("blocked by prim {p} at t={:.6}", n.t),
            (RayKind::Shadow, None) => "unblocked".to_string(),
            (_, Some(p)) => format!("hit prim {p} at t={:.6}", n.t),
            (_, None) => "miss (sky)".to_string(),
        };
        let light = n.light.map(|l| format!(" light {l}")).unwrap_or_default();
        let _ = writeln!(
            s,
            "{:indent$}{}{} depth {}: {}, weight ({:.6}, {:.6}, {:.6}), contribution ({:.6e}, {:.6e}, {:.6e})",
            "",
            n.kind.name(),
            light,
            n.depth,
            hit,
            n.weight.x,
            n.weight.y,
            n.weight.z,
            n.contribution.x,
            n.contribution.y,
            n.contribution.z,
            indent = indent * 2
        );
    }
}
