//! Queue reordering: before traversal, sort a queue so that each packet of
//! eight holds similar rays. Shadow rays are grouped by light (they then share
//! a target and run nearly parallel from neighbouring points); reflection and
//! refraction rays by direction octant, then by a Morton code of their origin.
//! The order changes no bit of the image: the film sums deposits exactly.

use super::queues::{RayQueue, ShadowQueue};
use crate::geometry::Aabb;

/// Spread the low 10 bits of `v` to every third bit.
#[inline]
fn spread3(v: u32) -> u32 {
    let mut x = v & 0x3FF;
    x = (x | (x << 16)) & 0x0300_00FF;
    x = (x | (x << 8)) & 0x0300_F00F;
    x = (x | (x << 4)) & 0x030C_30C3;
    x = (x | (x << 2)) & 0x0924_9249;
    x
}

/// A 30-bit Morton code of `p` within `b` (10 bits per axis).
#[inline]
fn morton(p: [f32; 3], b: &Aabb) -> u32 {
    let q = |v: f32, lo: f32, hi: f32| {
        let t = if hi > lo { (v - lo) / (hi - lo) } else { 0.0 };
        let t = if t > 0.0 { t } else { 0.0 };
        ((t * 1023.0) as u32).min(1023)
    };
    spread3(q(p[0], b.min.x, b.max.x))
        | spread3(q(p[1], b.min.y, b.max.y)) << 1
        | spread3(q(p[2], b.min.z, b.max.z)) << 2
}

/// Reusable buffers of the reordering stage.
#[derive(Default)]
pub struct Reorder {
    keys: Vec<(u64, u32)>,
    order: Vec<u32>,
}

impl Reorder {
    /// Room for sorting `rays` rays and `shadows` shadow rays without reallocating.
    pub fn reserve(&mut self, rays: usize, shadows: usize) {
        self.keys.reserve_exact(rays.saturating_sub(self.keys.len()));
        self.order.reserve_exact(rays.max(shadows).saturating_sub(self.order.len()));
    }

    /// Bytes its buffers hold.
    pub fn memory_bytes(&self) -> usize {
        self.keys.capacity() * std::mem::size_of::<(u64, u32)>() + self.order.capacity() * 4
    }

    /// Sort `q` by (direction octant, origin Morton code), via `scratch`.
    pub fn rays(&mut self, q: &mut RayQueue, scratch: &mut RayQueue, bounds: &Aabb) {
        if q.len <= crate::math::lanes::LANES {
            return;
        }
        self.keys.clear();
        for i in 0..q.len {
            let (o, d) = (q.o.get(i), q.d.get(i));
            let oct = (d.x < 0.0) as u64 | ((d.y < 0.0) as u64) << 1 | ((d.z < 0.0) as u64) << 2;
            let m = morton(o.to_array(), bounds) as u64;
            self.keys.push((oct << 32 | m, i as u32));
        }
        self.apply(q, scratch);
    }

    fn apply(&mut self, q: &mut RayQueue, scratch: &mut RayQueue) {
        self.keys.sort_unstable();
        self.order.clear();
        self.order.extend(self.keys.iter().map(|k| k.1));
        scratch.gather_from(q, &self.order);
        std::mem::swap(q, scratch);
    }

    /// Group `q` by light, keeping the hit order within a light (a stable
    /// counting sort, [`light_order`]), via `scratch`.
    pub fn shadows(&mut self, q: &mut ShadowQueue, scratch: &mut ShadowQueue, lights: usize) {
        if lights <= 1 || q.len <= crate::math::lanes::LANES {
            return;
        }
        light_order(q, lights, &mut self.order);
        scratch.gather_from(q, &self.order);
        std::mem::swap(q, scratch);
    }
}

/// The indices of `q` grouped by light (`0..lights`), each light's in queue
/// order: a stable counting sort, written to `order`.
pub fn light_order(q: &ShadowQueue, lights: usize, order: &mut Vec<u32>) {
    let light = &q.light.as_slice()[..q.len];
    let mut start = vec![0u32; lights + 1];
    for &l in light {
        start[l as usize + 1] += 1;
    }
    for i in 0..lights {
        start[i + 1] += start[i];
    }
    order.clear();
    order.resize(q.len, 0);
    for (i, &l) in light.iter().enumerate() {
        let slot = &mut start[l as usize];
        order[*slot as usize] = i as u32;
        *slot += 1;
    }
}
