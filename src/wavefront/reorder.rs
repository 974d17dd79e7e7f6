//! Queue reordering: before traversal, sort a queue so that each packet of
//! eight holds similar rays. Shadow rays need no pass: the shade stage
//! queues them by light (one queue per light, so a light's rays share a
//! target and run nearly parallel from neighbouring points); reflection and
//! refraction rays by direction octant, keeping the order their pixels were
//! shaded in within an octant, or with `RenderOptions::sort_rays`
//! (`--sort-rays`) by octant, then by a Morton code of their origin (the
//! Morton sort cost more than it saved on six of the seven SPD scenes; the
//! octant pass keeps its gain on gears_s4 for a fraction of its cost,
//! PERF.md §15).
//! The order changes no bit of the image: the film sums deposits exactly.

use super::queues::RayQueue;
use crate::geometry::Aabb;
use crate::math::vec::Vec3;

/// `SPREAD[v]`: the 10 bits of `v` moved to every third bit (bit `k` to
/// bit `3k`), built at compile time so a code takes three table reads.
const SPREAD: [u32; 1024] = {
    let mut t = [0u32; 1024];
    let mut v = 0;
    while v < 1024 {
        let mut k = 0;
        while k < 10 {
            t[v] |= ((v as u32 >> k) & 1) << (3 * k);
            k += 1;
        }
        v += 1;
    }
    t
};

/// Maps a point to its 30-bit Morton code within a box (10 bits per axis):
/// the box's corner and the scale `1023 / extent` per axis, found once per
/// queue (a multiplication per axis instead of a division).
struct MortonGrid {
    lo: [f32; 3],
    scale: [f32; 3],
}

impl MortonGrid {
    fn new(b: &Aabb) -> Self {
        let (lo, hi) = (b.min.to_array(), b.max.to_array());
        MortonGrid { lo, scale: std::array::from_fn(|a| if hi[a] > lo[a] { 1023.0 / (hi[a] - lo[a]) } else { 0.0 }) }
    }

    #[inline]
    fn code(&self, p: [f32; 3]) -> u32 {
        // `as u32` saturates: below the box (and NaN) to 0, above it past 1023.
        let q = |a: usize| (((p[a] - self.lo[a]) * self.scale[a]) as u32).min(1023);
        SPREAD[q(0) as usize] | SPREAD[q(1) as usize] << 1 | SPREAD[q(2) as usize] << 2
    }
}

/// The octant of a direction: its three sign bits (x lowest; −0 counts as positive, as `< 0` says).
#[inline]
fn octant(d: Vec3) -> u32 {
    (d.x < 0.0) as u32 | ((d.y < 0.0) as u32) << 1 | ((d.z < 0.0) as u32) << 2
}

/// Reusable buffers of the reordering stage.
#[derive(Default)]
pub struct Reorder {
    /// Sort keys with their queue index, and the radix sort's second buffer.
    keys: Vec<(u32, u32)>,
    spare: Vec<(u32, u32)>,
    order: Vec<u32>,
}

impl Reorder {
    /// Room for sorting `rays` rays without reallocating.
    pub fn reserve(&mut self, rays: usize) {
        self.keys.reserve_exact(rays.saturating_sub(self.keys.len()));
        self.spare.reserve_exact(rays.saturating_sub(self.spare.len()));
        self.order.reserve_exact(rays.saturating_sub(self.order.len()));
    }

    /// Write every buffer's room once, so that its pages are mapped
    /// before a frame needs them (the buffers stay empty).
    pub fn touch(&mut self) {
        for v in [&mut self.keys, &mut self.spare] {
            v.resize(v.capacity(), (0, 0));
            v.clear();
        }
        self.order.resize(self.order.capacity(), 0);
        self.order.clear();
    }

    /// Bytes its buffers hold.
    pub fn memory_bytes(&self) -> usize {
        (self.keys.capacity() + self.spare.capacity()) * std::mem::size_of::<(u32, u32)>() + self.order.capacity() * 4
    }

    /// Sort `q` by (direction octant, origin Morton code), via `scratch`:
    /// the key is the octant's 3 bits over the code's top 29 bits, and a
    /// stable radix sort keeps queue order among equal keys.
    pub fn rays(&mut self, q: &mut RayQueue, scratch: &mut RayQueue, bounds: &Aabb) {
        if q.len <= crate::math::lanes::LANES {
            return;
        }
        let grid = MortonGrid::new(bounds);
        self.keys.clear();
        for i in 0..q.len {
            let (o, d) = (q.o.get(i), q.d.get(i));
            self.keys.push((octant(d) << 29 | grid.code(o.to_array()) >> 1, i as u32));
        }
        radix_sort(&mut self.keys, &mut self.spare);
        self.order.clear();
        self.order.extend(self.keys.iter().map(|k| k.1));
        scratch.gather_from(q, &self.order);
        std::mem::swap(q, scratch);
    }

    /// Group `q` by direction octant, keeping queue order within an octant
    /// (a stable counting sort on three sign bits), via `scratch`; a queue
    /// already grouped is left as it is. Rays of one octant in the order
    /// their pixels were shaded make coherent 8-ray blocks where a bounce
    /// sends neighbours into different octants (the gears behind glass of
    /// gears_s4), at the cost of one pass and a gather, not a Morton sort.
    pub fn octants(&mut self, q: &mut RayQueue, scratch: &mut RayQueue) {
        if q.len <= crate::math::lanes::LANES {
            return;
        }
        self.keys.clear();
        self.keys.extend((0..q.len).map(|i| (octant(q.d.get(i)), i as u32)));
        if self.keys.windows(2).all(|w| w[0].0 <= w[1].0) {
            return;
        }
        let mut start = [0u32; 9];
        for &(k, _) in &self.keys {
            start[k as usize + 1] += 1;
        }
        for i in 0..8 {
            start[i + 1] += start[i];
        }
        self.order.clear();
        self.order.resize(q.len, 0);
        for &(k, i) in &self.keys {
            let slot = &mut start[k as usize];
            self.order[*slot as usize] = i;
            *slot += 1;
        }
        scratch.gather_from(q, &self.order);
        std::mem::swap(q, scratch);
    }
}

/// Sort `keys` by their first element, stably (least significant byte
/// first, four counting passes), using `spare` as the second buffer; a pass
/// whose byte is the same in every key is skipped.
fn radix_sort(keys: &mut Vec<(u32, u32)>, spare: &mut Vec<(u32, u32)>) {
    let mut count = [[0u32; 256]; 4];
    for &(k, _) in keys.iter() {
        for (pass, c) in count.iter_mut().enumerate() {
            c[(k >> (8 * pass)) as usize & 0xFF] += 1;
        }
    }
    spare.clear();
    spare.resize(keys.len(), (0, 0));
    for (pass, c) in count.iter_mut().enumerate() {
        if c.contains(&(keys.len() as u32)) {
            continue;
        }
        let mut at = 0;
        for n in c.iter_mut() {
            (*n, at) = (at, at + *n);
        }
        for &e in keys.iter() {
            let slot = &mut c[(e.0 >> (8 * pass)) as usize & 0xFF];
            spare[*slot as usize] = e;
            *slot += 1;
        }
        std::mem::swap(keys, spare);
    }
}

#[cfg(test)]
mod tests {
    use super::{octant, radix_sort, Reorder, SPREAD};
    use crate::math::vec::V3;
    use crate::wavefront::queues::{RayItem, RayQueue};

    /// The octant pass groups rays by the signs of their directions and
    /// keeps queue order within a group; a grouped queue is not touched.
    #[test]
    fn octant_pass_is_a_stable_grouping_by_direction_signs() {
        let mut x = 0x2545_F491u32;
        let mut next = || {
            x ^= x << 13;
            x ^= x >> 17;
            x ^= x << 5;
            (x as f32 / u32::MAX as f32) * 2.0 - 1.0
        };
        for n in [0usize, 1, 8, 9, 100, 3000] {
            let mut q = RayQueue::default();
            for i in 0..n {
                let d = V3::new(next(), next(), if i % 7 == 0 { -0.0 } else { next() });
                q.push(RayItem::eye(V3::new(i as f32, 0.0, 0.0), d, i as u32));
            }
            let before: Vec<RayItem> = (0..n).map(|i| q.get(i)).collect();
            let (mut r, mut scratch) = (Reorder::default(), RayQueue::default());
            r.octants(&mut q, &mut scratch);
            let after: Vec<RayItem> = (0..n).map(|i| q.get(i)).collect();
            let mut want = before.clone();
            if n > crate::math::lanes::LANES {
                want.sort_by_key(|it| octant(it.d));
            }
            let px = |v: &[RayItem]| v.iter().map(|it| it.pixel).collect::<Vec<_>>();
            assert_eq!(px(&after), px(&want), "n = {n}");
            // The whole item moves with its pixel.
            for it in &after {
                assert_eq!(it.o.x, it.pixel as f32);
            }
            // Grouped already: the pass leaves it as it is.
            let again: Vec<u32> = {
                r.octants(&mut q, &mut scratch);
                (0..n).map(|i| q.get(i).pixel).collect()
            };
            assert_eq!(again, px(&want), "n = {n}, second pass");
        }
    }

    /// Every table entry holds its index's bits at every third bit, and nothing else.
    #[test]
    fn spread_table_moves_bit_k_to_bit_3k() {
        for (v, &s) in SPREAD.iter().enumerate() {
            let back = (0..10).fold(0usize, |b, k| b | (((s >> (3 * k)) & 1) as usize) << k);
            assert_eq!(back, v);
            assert_eq!(s & !0x0924_9249, 0, "{v}: bits off the every-third pattern");
        }
    }

    /// The radix sort gives the stable sort's order, with keys that share
    /// bytes, skip passes and tie.
    #[test]
    fn radix_sort_is_the_stable_sort() {
        let mut x = 0x9E37_79B9u32;
        for n in [0usize, 1, 2, 9, 100, 1000] {
            for mask in [0u32, 0xFF, 0xFF00_0000, 0x0F0F_0F0F, u32::MAX] {
                let mut keys: Vec<(u32, u32)> = (0..n as u32)
                    .map(|i| {
                        x ^= x << 13;
                        x ^= x >> 17;
                        x ^= x << 5;
                        (x & mask, i)
                    })
                    .collect();
                let mut want = keys.clone();
                want.sort_by_key(|e| e.0);
                radix_sort(&mut keys, &mut Vec::new());
                assert_eq!(keys, want, "n = {n}, mask = {mask:#x}");
            }
        }
    }
}
