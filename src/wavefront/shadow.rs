//! Stage 4, shadow: the any-hit occlusion kernel over the shadow queue; each
//! unblocked ray adds the contribution it carries to the film. One ray at a
//! time, the queue is walked light by light (a light's rays stay in queue
//! order, so neighbouring pixels' rays to it come together), and each ray
//! first tests the primitive that blocked the ray before it
//! ([`Traverser8::occluded1_cached`]): coherent shadow rays are mostly
//! blocked by the same primitive, and any blocker answers an any-hit query.
//! Packets of 64 rays do the same with the blocker of a packet blocked in
//! every lane ([`super::packet64::Traverser64::occluded64_cached`]).

use super::queues::{active, OcclusionQueue, ShadowQueue};
use super::traverse::{RayBlock, TraversalCounters, Traverser8};
use super::{KernelStats, TreeLog};
use crate::frame::film::{deposit8, PixelSum};
use crate::frame::stats::RayKind;
use crate::geometry::{RayHit1, MISS};
use crate::math::lanes::{mask_lane, LANES};
use crate::math::vec::Vec3;
use crate::transport::raytree::TreeNode;

/// Test every shadow ray (by `kernel`); deposit the unblocked ones.
#[allow(clippy::too_many_arguments)]
pub fn shadow(
    tr: &Traverser8,
    q: &ShadowQueue,
    occ: &mut OcclusionQueue,
    film: &mut [PixelSum],
    stats: &mut KernelStats,
    tree: &mut TreeLog,
    tr64: &super::packet64::Traverser64,
    kernel: super::intersect::Kernel,
) {
    occ.resize(q.len);
    let mut stack = tr.wide_stack();
    if kernel == super::intersect::Kernel::Packet64 || kernel == super::intersect::Kernel::Switch {
        let switch = kernel == super::intersect::Kernel::Switch;
        super::intersect::occluded_grouped(tr, tr64, q, occ, stats, switch);
    } else if kernel == super::intersect::Kernel::Ray1 {
        // One ray at a time through the 8-wide BVH, in queue order (one
        // light's rays, neighbouring pixels together), each first tested
        // against the primitive that blocked the one before to its light.
        let mut run = (u32::MAX, MISS);
        for b in 0..q.blocks() {
            let block = RayBlock::new(q.o.load8(b), q.d.load8(b));
            super::intersect::single_shadow_block(tr, q, b, &block, &mut run, occ, &mut stack, stats);
        }
    } else {
        // Eight rays per packet.
        for b in 0..q.blocks() {
            let (act, d) = (active(q.len, b), q.d.load8(b));
            let blocked = tr.occluded8(q.o.load8(b), d, q.t_max.load8(b), act, &mut stats.work);
            for lane in 0..LANES {
                let i = b * LANES + lane;
                if i < q.len {
                    occ.blocked.set(i, mask_lane(blocked, lane) as u32);
                }
            }
        }
    }
    stats.rays += q.len as u64;
    stats.blocks += q.blocks() as u64;

    /* film: unblocked rays deposit, eight at a time */
    if tree.is_none() {
        for b in 0..q.blocks() {
            let blocked: [u32; LANES] = occ.blocked.blocks()[b].0;
            let lanes = (0..LANES).filter(|&l| blocked[l] == 0).fold(0, |m, l| m | 1 << l);
            let lanes = lanes & active(q.len, b).move_mask() as u32;
            deposit8(film, &q.pixel.blocks()[b].0, lanes, q.contribution.load8(b));
        }
        return;
    }
    for i in 0..q.len {
        let s = q.get(i);
        let blocked = occ.blocked.get(i) != 0;
        if !blocked {
            film[s.pixel as usize].deposit(s.contribution);
        }
        if let Some(log) = tree.as_mut() {
            // The nearest blocker, as the reference's tree shows it.
            let h = if blocked {
                tr.intersect1(s.o, s.d, s.t_max, &mut stack, &mut TraversalCounters::default())
            } else {
                RayHit1::miss(s.t_max)
            };
            let (prim, t) = (h.hit(), h.t);
            let parent = s.parent;
            let depth = log.tree.nodes[parent as usize].depth;
            let weight = log.hit_weight[parent as usize];
            log.push(
                TreeNode {
                    parent: Some(parent),
                    kind: RayKind::Shadow,
                    depth,
                    light: Some(s.light),
                    prim,
                    t,
                    weight,
                    contribution: if blocked { Vec3::ZERO } else { s.contribution },
                },
                weight,
            );
        }
    }
}
