//! Stage 1, generate: one eye ray per sample of every pixel of a tile, in
//! chunks of at most a wave's capacity (the tile's eye rays need not fit
//! one wave: `--spp` and `--tile` make them as many as asked).

use super::queues::{RayItem, RayQueue};
use super::Tile;
use crate::math::lanes::{F8, LANES};
use crate::math::vec::{Vec3, V3};
use crate::transport::camera::{sample_offset, PrimaryRays};

/// Eye rays go out in blocks of 8 × 8 pixels, each block in eight groups
/// of 4 × 2 pixels (two groups across, four down; row-major within a
/// group), every sample of a pixel in turn. At one sample per pixel a large
/// packet of 64 ([`super::packet64`]) then covers a square footprint, and
/// each of its 8-ray groups a near-square piece of it: the tightest
/// interval bounds for the groups' culls (the order of `embree-compare`'s
/// 4 × 2 packets). The order of rays changes no bits: each ray is traced on
/// its own terms and the film's sums do not depend on the order of deposits.
const BLOCK_W: u32 = LANES as u32;
const BLOCK_H: u32 = 8;
/// Pixels per block.
const BLOCK: u32 = BLOCK_W * BLOCK_H;

/// Pixel `k` of a block in emission order, as its offset `(dx, dy)` from
/// the block's top-left pixel: group `k / 8`, pixel `k % 8` within it.
#[inline(always)]
fn block_pixel(k: u32) -> (u32, u32) {
    let (g, i) = (k / 8, k % 8);
    (4 * (g % 2) + i % 4, 2 * (g / 2) + i / 4)
}

/// Where generation of a tile's eye rays stands: the next block (its
/// top-left pixel `bx, by`), its pixel `k` in emission order
/// (`block_pixel`) and the sample to emit. The default is the tile's first.
#[derive(Clone, Copy, Debug, Default)]
pub struct Cursor {
    bx: u32,
    by: u32,
    k: u32,
    sample: u32,
}

/// Fill `rays` with the tile's next eye rays from `cur`, at most `max` of
/// them (at least 1), in 8 × 8 pixel blocks (row-major blocks; 4 × 2 pixel
/// groups within a block, `block_pixel`), every sample of a pixel in turn
/// (pixels outside the tile are skipped). Returns whether it emitted any
/// (`false` once the tile's eye rays are all out).
pub fn generate(cam: &PrimaryRays, tile: &Tile, spp: u32, cur: &mut Cursor, max: usize, rays: &mut RayQueue) -> bool {
    rays.clear();
    let max = max.max(1);
    let mut batch = Batch::default();
    while cur.by < tile.h {
        let full = cur.bx + BLOCK_W <= tile.w && cur.by + BLOCK_H <= tile.h;
        while cur.k < BLOCK {
            if spp == 1 && full && cur.k.is_multiple_of(8) && batch.n == 0 && rays.len + LANES <= max {
                // A whole group, one sample per pixel: its eight rays at
                // once, as the loop below would add them.
                for i in 0..LANES as u32 {
                    let (dx, dy) = block_pixel(cur.k + i);
                    let (tx, ty) = (cur.bx + dx, cur.by + dy);
                    let (x, y) = (tile.x0 + tx, tile.y0 + ty);
                    let (sx, sy) = sample_offset(cam.seed, x, y, 0, cam.spp);
                    batch.add(x as f32 + sx, y as f32 + sy, ty * tile.w + tx);
                }
                batch.flush(cam, rays);
                cur.k += LANES as u32;
                continue;
            }
            let (dx, dy) = block_pixel(cur.k);
            let (tx, ty) = (cur.bx + dx, cur.by + dy);
            if tx < tile.w && ty < tile.h {
                let pixel = ty * tile.w + tx;
                while cur.sample < spp {
                    if rays.len + batch.n == max {
                        batch.flush(cam, rays);
                        return true;
                    }
                    let (x, y) = (tile.x0 + tx, tile.y0 + ty);
                    let (sx, sy) = sample_offset(cam.seed, x, y, cur.sample, cam.spp);
                    batch.add(x as f32 + sx, y as f32 + sy, pixel);
                    if batch.n == LANES {
                        batch.flush(cam, rays);
                    }
                    cur.sample += 1;
                }
                cur.sample = 0;
            }
            cur.k += 1;
        }
        // The next block: to the right, or the first of the next block row.
        cur.k = 0;
        cur.bx += BLOCK_W;
        if cur.bx >= tile.w {
            cur.bx = 0;
            cur.by += BLOCK_H;
        }
    }
    batch.flush(cam, rays);
    !rays.is_empty()
}

/// Up to eight eye rays waiting to be made together: their sample
/// positions (`x + sx`, `y + sy`) and pixels, in emission order.
#[derive(Default)]
struct Batch {
    n: usize,
    x: [f32; LANES],
    y: [f32; LANES],
    pixel: [u32; LANES],
}

impl Batch {
    #[inline(always)]
    fn add(&mut self, x: f32, y: f32, pixel: u32) {
        (self.x[self.n], self.y[self.n], self.pixel[self.n]) = (x, y, pixel);
        self.n += 1;
    }

    /// Make the waiting rays eight lanes at a time ([`PrimaryRays::direction`],
    /// the reference's formula per lane) and append them to `rays`, as a
    /// push of each [`RayItem::eye`] would.
    #[inline(always)]
    fn flush(&mut self, cam: &PrimaryRays, rays: &mut RayQueue) {
        if self.n == 0 {
            return;
        }
        let d = cam.direction(F8::from(self.x), F8::from(self.y));
        // Every field but the direction and pixel is the same for all eye rays.
        let e = RayItem::eye(cam.frame.origin, Vec3::ZERO, 0);
        let v3 = |v: Vec3| V3::splat(v);
        let bits = (1u32 << self.n) - 1;
        rays.append8(bits, v3(e.o), d, v3(e.weight), v3(e.sigma), self.pixel, [e.depth; LANES], [e.parent; LANES]);
        self.n = 0;
    }
}
