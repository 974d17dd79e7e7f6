//! The reference's own single-ray traversal of the scene's BVH: a stack,
//! near child first, and the tie rule of WHITTED.md §3 (a lower index wins
//! an exact tie). With the conservative shared box test this finds exactly
//! the brute-force answer ([`Traverser::closest_hit_brute`], kept for reference).

use crate::accel::bvh::{slab, Bvh};
use crate::accel::wide::{WideNode, SLOT_USED, WIDTH};
use std::cell::RefCell;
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

/// A stack entry: a child (as in [`WideNode`]) and where the ray enters its box.
#[derive(Clone, Copy)]
struct Entry {
    child: u32,
    meta: u32,
    t: f32,
}

thread_local! {
    /// The traversal stack, one per thread, reused by every ray.
    static STACK: RefCell<Vec<Entry>> = const { RefCell::new(Vec::new()) };
}

fn slot_min(n: &WideNode, k: usize) -> [f32; 3] {
    [n.min[0][k], n.min[1][k], n.min[2][k]]
}

fn slot_max(n: &WideNode, k: usize) -> [f32; 3] {
    [n.max[0][k], n.max[1][k], n.max[2][k]]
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
        let nodes = &self.bvh.wide.nodes;
        if nodes.is_empty() {
            return best;
        }
        let inv = recip(d);
        STACK.with_borrow_mut(|stack| {
            stack.clear();
            stack.push(Entry { child: 0, meta: SLOT_USED, t: f32::NEG_INFINITY });
            while let Some(e) = stack.pop() {
                let t_best = best.map_or(t_max, |b| b.t);
                // Skip a box entered strictly beyond the best hit (WHITTED.md §3).
                if e.t > t_best {
                    continue;
                }
                let leaf = e.meta & !SLOT_USED;
                if leaf > 0 {
                    for &i in &self.bvh.prim_ids[e.child as usize..(e.child + leaf) as usize] {
                        self.test(i, o, d, t_max, &mut best);
                    }
                    continue;
                }
                let node = &nodes[e.child as usize];
                // Push the children the ray enters, farthest first, so the nearest is visited next.
                let first = stack.len();
                for k in (0..WIDTH).take_while(|&k| node.used(k)) {
                    let (hit, t) = slab::<f32>(slot_min(node, k), slot_max(node, k), o, inv, t_best);
                    if hit {
                        stack.push(Entry { child: node.child[k], meta: node.meta[k], t });
                    }
                }
                stack[first..].sort_unstable_by(|a, b| b.t.total_cmp(&a.t));
            }
        });
        best
    }

    /// Any hit with `0 < t < t_max`: the first blocker found, and its `t`.
    pub fn any_hit(&self, o: Vec3, d: Vec3, t_max: f32) -> Option<(u32, f32)> {
        let scene = self.scene;
        let hit = |i: u32| {
            let h = scene.prims[i as usize].intersect::<f32>(o, d, t_max);
            h.mask.then_some((i, h.t))
        };
        if let Some(h) = self.bvh.unbounded.iter().find_map(|&i| hit(i)) {
            return Some(h);
        }
        let nodes = &self.bvh.wide.nodes;
        if nodes.is_empty() {
            return None;
        }
        let inv = recip(d);
        STACK.with_borrow_mut(|stack| {
            stack.clear();
            stack.push(Entry { child: 0, meta: SLOT_USED, t: 0.0 });
            while let Some(e) = stack.pop() {
                let leaf = e.meta & !SLOT_USED;
                if leaf > 0 {
                    let ids = &self.bvh.prim_ids[e.child as usize..(e.child + leaf) as usize];
                    if let Some(h) = ids.iter().find_map(|&i| hit(i)) {
                        return Some(h);
                    }
                    continue;
                }
                let node = &nodes[e.child as usize];
                for k in (0..WIDTH).take_while(|&k| node.used(k)) {
                    if slab::<f32>(slot_min(node, k), slot_max(node, k), o, inv, t_max).0 {
                        stack.push(Entry { child: node.child[k], meta: node.meta[k], t: 0.0 });
                    }
                }
            }
            None
        })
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
