//! The reference's own single-ray traversal of the scene's BVH, in its
//! 8-wide form ([`crate::accel::wide`]; the same leaves and boxes as the
//! binary tree, fewer levels): plain scalar code, one child box at a time,
//! a stack, nearest child first, and the tie rule of WHITTED.md §3 (a lower
//! index wins an exact tie). With the conservative shared box test this finds
//! exactly the brute-force answer ([`Traverser::intersect1_brute`], kept for
//! reference). The verbs follow the crate's grammar: `intersect1` (closest
//! hit), `occluded1` (any hit).

use crate::accel::bvh::{slab_planes, Bvh};
use crate::accel::wide::{meta_count, WideNode, SLOT_USED, WIDTH};
use crate::geometry::{Ray, RayHit1};
use crate::math::vec::{Vec3, V3};
use crate::scene::Scene;
use std::cell::RefCell;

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

/// Slot `k`'s near and far planes for a ray whose direction signs are `neg`.
#[inline(always)]
fn slot_planes(n: &WideNode, k: usize, neg: [bool; 3]) -> (Vec3, Vec3) {
    let pick = |a: usize| if neg[a] { (n.max[a][k], n.min[a][k]) } else { (n.min[a][k], n.max[a][k]) };
    let ((nx, fx), (ny, fy), (nz, fz)) = (pick(0), pick(1), pick(2));
    (V3::new(nx, ny, nz), V3::new(fx, fy, fz))
}

impl<'a> Traverser<'a> {
    pub fn new(scene: &'a Scene) -> Self {
        Traverser { scene, bvh: scene.bvh() }
    }

    /// Traverse the structure `accel` selects (the BVH, or brute force).
    pub fn with_accel(scene: &'a Scene, accel: crate::frame::options::Accel) -> Self {
        Traverser { scene, bvh: scene.accel(accel) }
    }

    #[inline(always)]
    fn test(&self, i: u32, ray: &Ray<f32>, t_max: f32, best: &mut RayHit1) {
        let h = self.scene.prims[i as usize].intersect(ray, t_max);
        best.offer(&h, i as i32, true);
    }

    /// Closest hit with `0 < t < t_max`; ties go to the lower primitive index.
    pub fn intersect1(&self, o: Vec3, d: Vec3, t_max: f32) -> RayHit1 {
        let mut best = RayHit1::miss(t_max);
        let ray = Ray::new(o, d);
        for &i in &self.bvh.unbounded {
            self.test(i, &ray, t_max, &mut best);
        }
        let nodes = &self.bvh.wide.nodes;
        if nodes.is_empty() {
            return best;
        }
        let inv = ray.inv;
        let neg = [inv.x < 0.0, inv.y < 0.0, inv.z < 0.0];
        // The thread's stack, taken out for the walk and put back after it
        // (a walk inside `with_borrow_mut`'s closure read the ray through the
        // closure's captures and cost up to 24% more instructions).
        let mut stack = STACK.take();
        {
            stack.clear();
            stack.push(Entry { child: 0, meta: SLOT_USED, t: f32::NEG_INFINITY });
            while let Some(e) = stack.pop() {
                let t_best = best.t;
                // Skip a box entered strictly beyond the best hit (WHITTED.md §3).
                if e.t > t_best {
                    continue;
                }
                let leaf = meta_count(e.meta);
                if leaf > 0 {
                    for &i in &self.bvh.prim_ids[e.child as usize..(e.child + leaf) as usize] {
                        self.test(i, &ray, t_max, &mut best);
                    }
                    continue;
                }
                let node = &nodes[e.child as usize];
                // Push the children the ray enters, farthest first (an
                // insertion sort), so the nearest is visited next.
                let first = stack.len();
                for k in (0..WIDTH).take_while(|&k| node.used(k)) {
                    let (near, far) = slot_planes(node, k, neg);
                    let (hit, t) = slab_planes::<f32>(near, far, o, inv, t_best);
                    if hit {
                        let mut j = stack.len();
                        stack.push(Entry { child: node.child[k], meta: node.meta[k], t });
                        while j > first && stack[j - 1].t < t {
                            stack.swap(j - 1, j);
                            j -= 1;
                        }
                    }
                }
            }
        }
        STACK.set(stack);
        best
    }

    /// Any hit with `0 < t < t_max`: is the ray blocked? (The ray tree shows
    /// the nearest blocker, [`Self::intersect1`]'s answer, not the first found.)
    pub fn occluded1(&self, o: Vec3, d: Vec3, t_max: f32) -> bool {
        let scene = self.scene;
        let ray = Ray::new(o, d);
        let hit = |i: u32| scene.prims[i as usize].intersect(&ray, t_max).mask;
        if self.bvh.unbounded.iter().any(|&i| hit(i)) {
            return true;
        }
        let nodes = &self.bvh.wide.nodes;
        if nodes.is_empty() {
            return false;
        }
        let inv = ray.inv;
        let neg = [inv.x < 0.0, inv.y < 0.0, inv.z < 0.0];
        // As in `intersect1`.
        let mut stack = STACK.take();
        let blocked = 'walk: {
            stack.clear();
            stack.push(Entry { child: 0, meta: SLOT_USED, t: 0.0 });
            // Only interior children go on the stack; an entered leaf is tested at once.
            while let Some(e) = stack.pop() {
                let node = &nodes[e.child as usize];
                for k in (0..WIDTH).take_while(|&k| node.used(k)) {
                    let (near, far) = slot_planes(node, k, neg);
                    if !slab_planes::<f32>(near, far, o, inv, t_max).0 {
                        continue;
                    }
                    let (first, leaf) = (node.child[k], node.leaf_count(k));
                    if leaf == 0 {
                        stack.push(Entry { child: first, meta: SLOT_USED, t: 0.0 });
                    } else if self.bvh.prim_ids[first as usize..(first + leaf) as usize].iter().any(|&i| hit(i)) {
                        break 'walk true;
                    }
                }
            }
            false
        };
        STACK.set(stack);
        blocked
    }

    /// Brute force over every primitive, the plain version kept for reference
    /// (tests require the traversal to equal it).
    pub fn intersect1_brute(&self, o: Vec3, d: Vec3, t_max: f32) -> RayHit1 {
        let mut best = RayHit1::miss(t_max);
        let ray = Ray::new(o, d);
        for i in 0..self.scene.prims.len() as u32 {
            self.test(i, &ray, t_max, &mut best);
        }
        best
    }
}
