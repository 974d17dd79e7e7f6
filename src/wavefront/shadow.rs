//! Stage 4, shadow: the any-hit occlusion kernel over the shadow queue; each
//! unblocked ray adds the contribution it carries to the film.

use super::queues::{active, OcclusionQueue, ShadowQueue};
use super::traverse::Traverser8;
use super::{KernelStats, TreeLog};
use crate::film::PixelSum;
use crate::lanes::{mask_lane, LANES};
use crate::raytree::TreeNode;
use crate::stats::RayKind;
use crate::vec::{Vec3, V3};

/// Test every shadow ray; deposit the unblocked ones.
pub fn shadow(
    tr: &Traverser8,
    q: &ShadowQueue,
    occ: &mut OcclusionQueue,
    film: &mut [PixelSum],
    stats: &mut KernelStats,
    tree: &mut TreeLog,
    by_ray: bool,
) {
    occ.resize(q.len);
    if by_ray {
        // One ray at a time through the 8-wide BVH.
        let mut stack = tr.wide_stack();
        for i in 0..q.len {
            let o = V3::new(q.ox.get(i), q.oy.get(i), q.oz.get(i));
            let d = V3::new(q.dx.get(i), q.dy.get(i), q.dz.get(i));
            let blocked = tr.occluded_by_ray(o, d, q.tmax.get(i), &mut stack, &mut stats.work);
            occ.blocked.set(i, blocked as u32);
        }
    } else {
        // Eight rays per packet.
        for b in 0..q.blocks() {
            let o = V3::new(q.ox.load8(b), q.oy.load8(b), q.oz.load8(b));
            let d = V3::new(q.dx.load8(b), q.dy.load8(b), q.dz.load8(b));
            let blocked = tr.occluded8(o, d, q.tmax.load8(b), active(q.len, b), &mut stats.work);
            for lane in 0..LANES {
                let i = b * LANES + lane;
                if i < q.len {
                    occ.blocked.set(i, mask_lane(blocked, lane) as u32);
                }
            }
        }
    }
    stats.calls += 1;
    stats.rays += q.len as u64;
    stats.blocks += q.blocks() as u64;

    /* film: unblocked rays deposit */
    for i in 0..q.len {
        let c = V3::new(q.cr.get(i), q.cg.get(i), q.cb.get(i));
        let blocked = occ.blocked.get(i) != 0;
        if !blocked {
            film[q.pixel.get(i) as usize].deposit(c);
        }
        if let Some(log) = tree.as_mut() {
            let o = V3::new(q.ox.get(i), q.oy.get(i), q.oz.get(i));
            let d = V3::new(q.dx.get(i), q.dy.get(i), q.dz.get(i));
            let tmax = q.tmax.get(i);
            // The nearest blocker, as the reference's tree shows it.
            let (prim, t) = if blocked {
                tr.closest1(o, d, tmax).map_or((None, tmax), |(p, t)| (Some(p), t))
            } else {
                (None, tmax)
            };
            let parent = q.parent.get(i);
            let depth = log.tree.nodes[parent as usize].depth;
            let weight = log.hit_weight[parent as usize];
            log.push(
                TreeNode {
                    parent: Some(parent),
                    kind: RayKind::Shadow,
                    depth,
                    light: Some(q.light.get(i)),
                    prim,
                    t,
                    weight,
                    contribution: if blocked { Vec3::ZERO } else { c },
                },
                weight,
            );
        }
    }
}
