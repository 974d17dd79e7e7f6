//! Stage 1, generate: one eye ray per sample of every pixel of a tile, in
//! chunks of at most a wave's capacity (the tile's eye rays need not fit
//! one wave: `--spp` and `--tile` make them as many as asked).

use super::queues::{RayItem, RayQueue};
use super::Tile;
use crate::math::lanes::{F8, LANES};
use crate::math::vec::{Vec3, V3};
use crate::transport::camera::{sample_offset, PrimaryRays};

/// Eye rays go out in blocks of 8 × 8 pixels (every sample of a pixel in
/// turn, rows of eight within a block), so at one sample per pixel a large
/// packet of 64 ([`super::packet64`]) covers a square footprint, and each
/// of its 8-ray groups one row of it.
const BLOCK_W: u32 = LANES as u32;
const BLOCK_H: u32 = 8;

/// Where generation of a tile's eye rays stands: the next block (its
/// top-left pixel `bx, by`), pixel `tx, ty` and sample to emit. The default
/// is the tile's first.
#[derive(Clone, Copy, Debug, Default)]
pub struct Cursor {
    bx: u32,
    by: u32,
    tx: u32,
    ty: u32,
    sample: u32,
}

/// Fill `rays` with the tile's next eye rays from `cur`, at most `max` of
/// them (at least 1), in 8 × 8 pixel blocks (row-major blocks, row-major
/// within a block), every sample of a pixel in turn. Returns whether it
/// emitted any (`false` once the tile's eye rays are all out).
pub fn generate(cam: &PrimaryRays, tile: &Tile, spp: u32, cur: &mut Cursor, max: usize, rays: &mut RayQueue) -> bool {
    rays.clear();
    let max = max.max(1);
    let mut batch = Batch::default();
    while cur.by < tile.h {
        let (x_end, y_end) = ((cur.bx + BLOCK_W).min(tile.w), (cur.by + BLOCK_H).min(tile.h));
        while cur.ty < y_end {
            if spp == 1 && cur.tx == cur.bx && x_end - cur.bx == BLOCK_W && batch.n == 0 && rays.len + LANES <= max {
                // A whole row of the block, one sample per pixel: its eight
                // rays at once, as the loop below would add them.
                let (x0, y) = (tile.x0 + cur.tx, tile.y0 + cur.ty);
                for k in 0..LANES {
                    let x = x0 + k as u32;
                    let (sx, sy) = sample_offset(cam.seed, x, y, 0, cam.spp);
                    batch.add(x as f32 + sx, y as f32 + sy, cur.ty * tile.w + cur.tx + k as u32);
                }
                batch.flush(cam, rays);
                cur.ty += 1;
                continue;
            }
            while cur.tx < x_end {
                let pixel = cur.ty * tile.w + cur.tx;
                while cur.sample < spp {
                    if rays.len + batch.n == max {
                        batch.flush(cam, rays);
                        return true;
                    }
                    let (x, y) = (tile.x0 + cur.tx, tile.y0 + cur.ty);
                    let (sx, sy) = sample_offset(cam.seed, x, y, cur.sample, cam.spp);
                    batch.add(x as f32 + sx, y as f32 + sy, pixel);
                    if batch.n == LANES {
                        batch.flush(cam, rays);
                    }
                    cur.sample += 1;
                }
                cur.sample = 0;
                cur.tx += 1;
            }
            cur.tx = cur.bx;
            cur.ty += 1;
        }
        // The next block: to the right, or the first of the next block row.
        cur.bx += BLOCK_W;
        if cur.bx >= tile.w {
            cur.bx = 0;
            cur.by += BLOCK_H;
        }
        (cur.tx, cur.ty) = (cur.bx, cur.by);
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
