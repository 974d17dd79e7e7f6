//! The reference's own single-ray traversal of the scene's BVH: a stack,
//! near child first, and the tie rule of WHITTED.md §3 (a lower index wins
//! an exact tie). With the conservative shared box test this finds exactly
//! the brute-force answer ([`Traverser::closest_hit_brute`], kept for reference).

use crate::accel::bvh::{slab, Bvh, STACK};
use crate::scene::Scene;
use crate::vec::{Vec3, V3};

/// The closest hit of a ray: primitive, distance and surface parameters.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ClosestHit {
    pub prim: u32,
    pub t: f32,
    pub u: f32,
    pub v: f32,
}

pub struct Traverser<'a> {
    scene: &'a Scene,
    bvh: &'a Bvh,
}

#[inline(always)]
fn recip(d: Vec3) -> Vec3 {
    V3::new(1.0 / d.x, 1.0 / d.y, 1.0 / d.z)
}

impl<'a> Traverser<'a> {
    pub fn new(scene: &'a Scene) -> Self {
        Traverser { scene, bvh: scene.bvh() }
    }

    /// Traverse the structure `accel` selects (the BVH, or brute force).
    pub fn with_accel(scene: &'a Scene, accel: crate::render::Accel) -> Self {
        Traverser { scene, bvh: scene.accel(accel) }
    }

    #[inline(always)]
    fn test(&self, i: u32, o: Vec3, d: Vec3, t_max: f32, best: &mut Option<ClosestHit>) {
        let h = self.scene.prims[i as usize].intersect::<f32>(o, d, t_max);
        if h.mask {
            let better = match best {
                None => true,
                Some(b) => h.t < b.t || (h.t == b.t && i < b.prim),
            };
            if better {
                *best = Some(ClosestHit { prim: i, t: h.t, u: h.u, v: h.v });
            }
        }
    }

    /// Closest hit with `0 < t < t_max`; ties go to the lower primitive index.
    pub fn closest_hit(&self, o: Vec3, d: Vec3, t_max: f32) -> Option<ClosestHit> {
        let mut best = None;
        for &i in &self.bvh.unbounded {
            self.test(i, o, d, t_max, &mut best);
        }
        if self.bvh.nodes.is_empty() {
            return best;
        }
        let inv = recip(d);
        let neg = [d.x < 0.0, d.y < 0.0, d.z < 0.0];
        let mut stack = [0u32; STACK];
        let mut sp = 1;
        while sp > 0 {
            sp -= 1;
            let node = &self.bvh.nodes[stack[sp] as usize];
            let t_best = best.map_or(t_max, |b| b.t);
            let (hit, _) = slab::<f32>(node.min, node.max, o, inv, t_best);
            if !hit {
                continue;
            }
            if node.is_leaf() {
                let f = node.first as usize;
                for &i in &self.bvh.prim_ids[f..f + node.count() as usize] {
                    self.test(i, o, d, t_max, &mut best);
                }
            } else {
                // Near child last on the stack, so it is visited first.
                let (near, far) =
                    if neg[node.axis()] { (node.first + 1, node.first) } else { (node.first, node.first + 1) };
                stack[sp] = far;
                stack[sp + 1] = near;
                sp += 2;
            }
        }
        best
    }

    /// Any hit with `0 < t < t_max`: the first blocker found, and its `t`.
    pub fn any_hit(&self, o: Vec3, d: Vec3, t_max: f32) -> Option<(u32, f32)> {
        let scene = self.scene;
        for &i in &self.bvh.unbounded {
            let h = scene.prims[i as usize].intersect::<f32>(o, d, t_max);
            if h.mask {
                return Some((i, h.t));
            }
        }
        if self.bvh.nodes.is_empty() {
            return None;
        }
        let inv = recip(d);
        let mut stack = [0u32; STACK];
        let mut sp = 1;
        while sp > 0 {
            sp -= 1;
            let node = &self.bvh.nodes[stack[sp] as usize];
            if !slab::<f32>(node.min, node.max, o, inv, t_max).0 {
                continue;
            }
            if node.is_leaf() {
                let f = node.first as usize;
                for &i in &self.bvh.prim_ids[f..f + node.count() as usize] {
                    let h = scene.prims[i as usize].intersect::<f32>(o, d, t_max);
                    if h.mask {
                        return Some((i, h.t));
                    }
                }
            } else {
                stack[sp] = node.first;
                stack[sp + 1] = node.first + 1;
                sp += 2;
            }
        }
        None
    }

    /// Brute force over every primitive, the plain version kept for reference
    /// (tests require the traversal to equal it).
    pub fn closest_hit_brute(&self, o: Vec3, d: Vec3, t_max: f32) -> Option<ClosestHit> {
        let mut best = None;
        for i in 0..self.scene.prims.len() as u32 {
            self.test(i, o, d, t_max, &mut best);
        }
        best
    }
}
