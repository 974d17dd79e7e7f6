//! A binned-SAH bounding volume hierarchy over the bounded primitives
//! (infinite planes are kept aside and tested by every ray), in a flat array
//! of 32-byte [`Node`]s.
//!
//! The pruning rule of docs/MODEL.md §3: a node is skipped only when the ray
//! enters its box strictly beyond the best `t` found so far, and the box test
//! ([`crate::geometry::slab`]) is conservative. The tree is built over the
//! primitives' own padded boxes, the boxes their hits are clipped to, so a
//! leaf's box holds every hit its primitives can report, and every traversal
//! order, scalar or 8-wide, finds the brute-force answer, ties included.

use super::wide::WideBvh;
use crate::geometry::Aabb;
use crate::geometry::Shape;
use crate::math::lanes::Real;
use crate::math::vec::Vec3;
use bytemuck::{Pod, Zeroable};

/// One BVH node, 32 bytes. `count == 0`: interior, children at `first` and
/// `first + 1`; else a leaf of `count` primitives at `prim_ids[first..]`.
#[repr(C)]
#[derive(Clone, Copy, Debug, Pod, Zeroable, PartialEq)]
pub struct Node {
    pub min: [f32; 3],
    pub first: u32,
    pub max: [f32; 3],
    /// Leaf primitive count in the low 16 bits; split axis in bits 16..18 (interior).
    pub count_axis: u32,
}
const _: () = assert!(std::mem::size_of::<Node>() == 32);

impl Node {
    #[inline(always)]
    pub fn count(&self) -> u32 {
        self.count_axis & 0xFFFF
    }
    #[inline(always)]
    pub fn axis(&self) -> usize {
        (self.count_axis >> 16) as usize
    }
    #[inline(always)]
    pub fn is_leaf(&self) -> bool {
        self.count() > 0
    }
    pub fn aabb(&self) -> Aabb {
        Aabb { min: Vec3::from_array(self.min), max: Vec3::from_array(self.max) }
    }
}

/// Largest number of primitives in a leaf (the SAH decides below it; one
/// 8-wide leaf kernel call covers a leaf of eight).
pub const MAX_LEAF: usize = 8;
/// SAH cost of one box test relative to one primitive test. Chosen from
/// 0.5, 1, 2, 3, 4 (with leaves of at most 4 or 8) by the instructions of
/// whole frames on the seven SPD scenes, both engines (PERF.md §18).
const TRAVERSAL_COST: f32 = 2.0;
/// Traversal stack size: the build keeps the tree shallower than this.
pub const STACK: usize = 128;
/// SAH bins per axis (32 rather than 16: 1–13% fewer instructions in the
/// single-ray kernels on teapot_s12, PERF.md §24; an exact sweep over
/// the centroids of nodes of up to 64 primitives gained nothing more).
const BINS: usize = 32;

#[derive(Clone, Debug, Default)]
pub struct Bvh {
    pub nodes: Vec<Node>,
    /// Primitive indices in leaf order.
    pub prim_ids: Vec<u32>,
    /// Unbounded primitives (planes), tested by every ray.
    pub unbounded: Vec<u32>,
    /// The same tree collapsed to 8-wide nodes, for single-ray traversal.
    pub wide: WideBvh,
    pub build_seconds: f64,
}

pub use crate::geometry::slab::{slab, slab_planes};

struct Item {
    id: u32,
    bounds: Aabb,
    centroid: Vec3,
    triangle: bool,
}

fn comp(v: Vec3, a: usize) -> f32 {
    match a {
        0 => v.x,
        1 => v.y,
        _ => v.z,
    }
}

impl Bvh {
    /// Build over every bounded primitive of `prims` (a scene's primitives,
    /// whose indices are their identities). The tree knows nothing of scenes
    /// or options: only the primitives' bounds and clip boxes.
    pub fn build(prims: &[Shape]) -> Bvh {
        let t0 = std::time::Instant::now();
        let mut items = Vec::new();
        let mut unbounded = Vec::new();
        for (i, p) in prims.iter().enumerate() {
            match p.bounds() {
                Some(b) if !b.is_empty() && b.min.is_finite() && b.max.is_finite() => {
                    // The primitive's own clip box (its padded bounds), so a
                    // leaf's box holds every box its primitives clip hits to.
                    let b = p.clip_box().expect("bounded");
                    items.push(Item {
                        id: i as u32,
                        bounds: b,
                        centroid: b.center(),
                        triangle: matches!(p, Shape::Triangle(_)),
                    })
                }
                _ => unbounded.push(i as u32),
            }
        }
        let mut bvh = Bvh { unbounded, ..Default::default() };
        if !items.is_empty() {
            let (nodes, ids) = build_subtree(&mut items, 0);
            bvh.nodes = nodes;
            bvh.prim_ids = ids;
            bvh.wide = WideBvh::collapse(&bvh, prims);
        }
        bvh.build_seconds = t0.elapsed().as_secs_f64();
        bvh
    }

    /// No hierarchy: every primitive in the unbounded list, tested by every
    /// ray in index order. Brute force, for measuring what the BVH buys.
    pub fn flat(prims: &[Shape]) -> Bvh {
        Bvh { unbounded: (0..prims.len() as u32).collect(), ..Default::default() }
    }

    pub fn leaf_count(&self) -> usize {
        self.nodes.iter().filter(|n| n.is_leaf()).count()
    }

    pub fn depth(&self) -> usize {
        fn d(b: &Bvh, i: usize) -> usize {
            let n = &b.nodes[i];
            if n.is_leaf() {
                1
            } else {
                1 + d(b, n.first as usize).max(d(b, n.first as usize + 1))
            }
        }
        if self.nodes.is_empty() {
            0
        } else {
            d(self, 0)
        }
    }
}

/// The box around two non-empty boxes, per axis `min` of the minima and
/// `max` of the maxima: half the compare-and-selects of [`Aabb::union`]
/// (which grows by both corners of its argument, so that it also takes a
/// box given by any two corners), the same values (a bound that ties may
/// differ only in the sign of a zero, which no box test can tell).
#[inline(always)]
fn join(a: &Aabb, b: &Aabb) -> Aabb {
    let (x, y) = (a.min, b.min);
    let (p, q) = (a.max, b.max);
    Aabb {
        min: Vec3::new(x.x.min_cs(y.x), x.y.min_cs(y.y), x.z.min_cs(y.z)),
        max: Vec3::new(p.x.max_cs(q.x), p.y.max_cs(q.y), p.z.max_cs(q.z)),
    }
}

/// The SAH bin of centroid `c` along `axis`, of [`BINS`] over `[lo, lo + span]`.
#[inline(always)]
fn bin_of(c: Vec3, axis: usize, lo: f32, span: f32) -> usize {
    (((comp(c, axis) - lo) / span * BINS as f32) as usize).min(BINS - 1)
}

/// A bin of the SAH: the box of its items' boxes and their count.
type Bin = (Aabb, usize);

/// The cheapest SAH split of `items` (inside `bounds`) between bins along
/// `axis`: `(cost, first bin of the right side)`; cost ∞ when no split
/// leaves both sides non-empty.
fn best_split(items: &[Item], bounds: &Aabb, axis: usize, lo: f32, span: f32) -> (f32, usize) {
    let mut bins = [(Aabb::EMPTY, 0usize); BINS];
    for it in items {
        let b = &mut bins[bin_of(it.centroid, axis, lo, span)];
        b.0 = join(&b.0, &it.bounds);
        b.1 += 1;
    }
    sweep(&bins, bounds)
}

/// [`best_split`] along all three axes in one pass over `items` (centroid
/// box from `lo` with extent `ext`): per item one 4-wide division gives the
/// three bins, each lane the division [`bin_of`] does, so the bins and
/// splits are the same. An axis with no usable extent gets cost ∞.
fn best_splits3(items: &[Item], bounds: &Aabb, lo: Vec3, ext: Vec3) -> [(f32, usize); 3] {
    use wide::f32x4;
    let usable = |span: f32| span > 0.0 && span.is_finite();
    let span = [ext.x, ext.y, ext.z].map(|e| if usable(e) { e } else { 1.0 });
    let (lo4, span4) = (f32x4::from([lo.x, lo.y, lo.z, 0.0]), f32x4::from([span[0], span[1], span[2], 1.0]));
    let scale = f32x4::splat(BINS as f32);
    let mut bins = [[(Aabb::EMPTY, 0usize); BINS]; 3];
    for it in items {
        let c = it.centroid;
        let q = ((f32x4::from([c.x, c.y, c.z, 0.0]) - lo4) / span4 * scale).to_array();
        for (a, axis_bins) in bins.iter_mut().enumerate() {
            let b = &mut axis_bins[(q[a] as usize).min(BINS - 1)];
            b.0 = join(&b.0, &it.bounds);
            b.1 += 1;
        }
    }
    let ext = [ext.x, ext.y, ext.z];
    std::array::from_fn(|a| if usable(ext[a]) { sweep(&bins[a], bounds) } else { (f32::INFINITY, 0) })
}

/// The cheapest split between the `bins` of one axis (of a node inside
/// `bounds`): `(cost, first bin of the right side)`, cost ∞ when no split
/// leaves both sides non-empty.
///
/// Only the planes just after a non-empty bin are tried: a plane after an
/// empty bin splits the items as the plane before that bin does, at the
/// same cost, and the sweep keeps the first of equal costs, so the answer
/// is that of trying all `BINS − 1` planes (and costs `O(non-empty bins)`,
/// which for the many small nodes deep in a tree is a few). An empty bin is
/// skipped, not united: `Aabb::union` with an empty box gives all of space
/// (its `max` grows to +∞ with the empty `min`), which made every split
/// past an empty bin cost ∞.
fn sweep(bins: &[Bin; BINS], bounds: &Aabb) -> (f32, usize) {
    let mut full = [0usize; BINS];
    let mut m = 0;
    for (k, bin) in bins.iter().enumerate() {
        if bin.1 > 0 {
            full[m] = k;
            m += 1;
        }
    }
    let mut best = (f32::INFINITY, 0);
    if m < 2 {
        return best;
    }
    // Suffix boxes: `right[i]` holds the non-empty bins `full[i..m]`.
    let mut right = [(Aabb::EMPTY, 0usize); BINS];
    let mut acc = (Aabb::EMPTY, 0usize);
    for i in (1..m).rev() {
        let bin = &bins[full[i]];
        acc = (join(&acc.0, &bin.0), acc.1 + bin.1);
        right[i] = acc;
    }
    let base = TRAVERSAL_COST * bounds.surface_area();
    let mut left = (Aabb::EMPTY, 0usize);
    for i in 1..m {
        let bin = &bins[full[i - 1]];
        left = (join(&left.0, &bin.0), left.1 + bin.1);
        let (rb, rn) = right[i];
        let cost = base + left.0.surface_area() * left.1 as f32 + rb.surface_area() * rn as f32;
        if cost < best.0 {
            best = (cost, full[i - 1] + 1);
        }
    }
    best
}

/// Build the subtree over `items`; returns its nodes (root first) and the
/// primitive order. Large halves build in parallel.
fn build_subtree(items: &mut [Item], depth: u32) -> (Vec<Node>, Vec<u32>) {
    let mut bounds = Aabb::EMPTY;
    let mut cb = Aabb::EMPTY;
    for it in items.iter() {
        bounds = join(&bounds, &it.bounds);
        cb.grow(it.centroid);
    }
    let leaf = |items: &[Item]| {
        let node =
            Node { min: bounds.min.to_array(), first: 0, max: bounds.max.to_array(), count_axis: items.len() as u32 };
        (vec![node], items.iter().map(|i| i.id).collect())
    };
    if items.len() <= MAX_LEAF.min(2) {
        return leaf(items);
    }
    /* Binned SAH. Nodes of mostly triangles try all three axes; others only
    the centroid box's longest (trying all three cut node visits on
    triangle scenes but raised them on the sphere scenes by 10–20%; measured
    2026-12-16, PERF.md §13). */
    let ext = cb.max - cb.min;
    let longest = if ext.x >= ext.y && ext.x >= ext.z {
        0
    } else if ext.y >= ext.z {
        1
    } else {
        2
    };
    let triangles = items.iter().filter(|it| it.triangle).count();
    let axes: &[usize] = if 2 * triangles > items.len() { &[0, 1, 2] } else { std::slice::from_ref(&longest) };
    let mut axis = longest;
    let mut mid = items.len() / 2;
    let mut split_found = false;
    // Past a depth of 48, object-median splits bound the depth (and the traversal stacks).
    if depth < 48 {
        let mut best = (f32::INFINITY, 0, longest);
        if axes.len() == 3 {
            for (a, (cost, s)) in best_splits3(items, &bounds, cb.min, ext).into_iter().enumerate() {
                if cost < best.0 {
                    best = (cost, s, a);
                }
            }
        } else {
            for &a in axes {
                let (lo, span) = (comp(cb.min, a), comp(ext, a));
                if span > 0.0 && span.is_finite() {
                    let (cost, s) = best_split(items, &bounds, a, lo, span);
                    if cost < best.0 {
                        best = (cost, s, a);
                    }
                }
            }
        }
        let (cost, s, a) = best;
        let leaf_cost = bounds.surface_area() * items.len() as f32;
        if cost.is_finite() {
            if items.len() <= MAX_LEAF && cost >= leaf_cost {
                return leaf(items);
            }
            axis = a;
            let (lo, span) = (comp(cb.min, a), comp(ext, a));
            // Partition by bin.
            let mut i = 0;
            for j in 0..items.len() {
                if bin_of(items[j].centroid, axis, lo, span) < s {
                    items.swap(i, j);
                    i += 1;
                }
            }
            mid = i;
            split_found = mid > 0 && mid < items.len();
        }
    }
    if !split_found {
        if items.len() <= MAX_LEAF {
            return leaf(items);
        }
        items.sort_by(|a, b| comp(a.centroid, axis).total_cmp(&comp(b.centroid, axis)).then(a.id.cmp(&b.id)));
        mid = items.len() / 2;
    }
    let (l, r) = items.split_at_mut(mid);
    let ((ln, li), (rn, ri)) = if l.len() + r.len() > 4096 {
        rayon::join(|| build_subtree(l, depth + 1), || build_subtree(r, depth + 1))
    } else {
        (build_subtree(l, depth + 1), build_subtree(r, depth + 1))
    };
    /* assemble: root, left child, right child, then their subtrees */
    let mut nodes = Vec::with_capacity(1 + ln.len() + rn.len());
    nodes.push(Node {
        min: bounds.min.to_array(),
        first: 1,
        max: bounds.max.to_array(),
        count_axis: (axis as u32) << 16,
    });
    let left_sub = 3u32; // left subtree's interior nodes start here
    let right_sub = left_sub + ln.len() as u32 - 1;
    let fix = |n: &Node, base: u32, id_off: u32| -> Node {
        let mut m = *n;
        if m.is_leaf() {
            m.first += id_off;
        } else {
            // Children of subtree node k live at subtree index first, first+1 (k ≥ 1 → base + k − 1).
            m.first = base + m.first - 1;
        }
        m
    };
    nodes.push(fix(&ln[0], left_sub, 0));
    nodes.push(fix(&rn[0], right_sub, li.len() as u32));
    for n in &ln[1..] {
        nodes.push(fix(n, left_sub, 0));
    }
    for n in &rn[1..] {
        nodes.push(fix(n, right_sub, li.len() as u32));
    }
    let mut ids = li;
    ids.extend(ri);
    (nodes, ids)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Every plane `s` in `1..BINS` tried in turn (the sweep before it
    /// skipped the planes after empty bins): the definition `sweep` keeps.
    fn sweep_every_plane(bins: &[Bin; BINS], bounds: &Aabb) -> (f32, usize) {
        let add = |acc: Bin, bin: &Bin| if bin.1 == 0 { acc } else { (join(&acc.0, &bin.0), acc.1 + bin.1) };
        let mut right = [(Aabb::EMPTY, 0usize); BINS];
        let mut acc = (Aabb::EMPTY, 0usize);
        for k in (1..BINS).rev() {
            acc = add(acc, &bins[k]);
            right[k] = acc;
        }
        let mut best = (f32::INFINITY, 0);
        let mut left = (Aabb::EMPTY, 0usize);
        for s in 1..BINS {
            left = add(left, &bins[s - 1]);
            let (rb, rn) = right[s];
            if left.1 == 0 || rn == 0 {
                continue;
            }
            let cost = TRAVERSAL_COST * bounds.surface_area()
                + left.0.surface_area() * left.1 as f32
                + rb.surface_area() * rn as f32;
            if cost < best.0 {
                best = (cost, s);
            }
        }
        best
    }

    /// `sweep`, which tries only the planes after non-empty bins, picks the
    /// same plane at the same cost (bit for bit) as trying every plane, over
    /// random bins: mostly empty, all full, one or two full, repeated
    /// boxes (equal costs, where the first plane must win).
    #[test]
    fn sweep_over_full_bins_equals_trying_every_plane() {
        let mut r = crate::math::rng::Rng::new(0x243F_6A88);
        let mut rnd = move || r.next_u64() as u32;
        let mut ties = 0;
        for trial in 0..20_000 {
            let fill = [1, 3, 8, 16][(rnd() % 4) as usize];
            let same = rnd() % 3 == 0;
            let fixed = Aabb { min: Vec3::new(0.0, 0.0, 0.0), max: Vec3::new(1.0, 2.0, 3.0) };
            let mut bins = [(Aabb::EMPTY, 0usize); BINS];
            let mut bounds = Aabb::EMPTY;
            for bin in bins.iter_mut() {
                if rnd() % 16 >= fill {
                    continue;
                }
                let mut f = || (rnd() % 1000) as f32 / 100.0;
                let (lo, e) = (Vec3::new(f(), f(), f()), Vec3::new(f(), f(), f()));
                let b = if same { fixed } else { Aabb { min: lo, max: lo + e } };
                *bin = (b, 1 + if same { 2 } else { (rnd() % 5) as usize });
                bounds = join(&bounds, &b);
            }
            let (got, want) = (sweep(&bins, &bounds), sweep_every_plane(&bins, &bounds));
            assert_eq!((got.0.to_bits(), got.1), (want.0.to_bits(), want.1), "trial {trial}: {bins:?}");
            ties += same as u32;
        }
        assert!(ties > 1000);
    }
}
