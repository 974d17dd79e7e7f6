//! Stage 1, generate: one eye ray per sample of every pixel of a tile, in
//! chunks of at most a wave's capacity (the tile's eye rays need not fit
//! one wave: `--spp` and `--tile` make them as many as asked).

use super::queues::RayQueue;
use super::Tile;
use crate::camera::PrimaryRays;

/// Packets cover 4 × 2 pixels: square footprints keep their rays coherent.
const BLOCK_W: u32 = 4;
const BLOCK_H: u32 = 2;

/// Where generation of a tile's eye rays stands: the next (block, pixel of
/// the block, sample) to emit.
#[derive(Clone, Copy, Debug, Default)]
pub struct Cursor {
    block: u32,
    pixel: u32,
    sample: u32,
}

/// Fill `rays` with the tile's next eye rays from `cur`, at most `max` of
/// them (at least 1), in 4 × 2 pixel blocks (row-major blocks, row-major
/// within a block), every sample of a pixel in turn. Returns whether it
/// emitted any (`false` once the tile's eye rays are all out).
pub fn generate(cam: &PrimaryRays, tile: &Tile, spp: u32, cur: &mut Cursor, max: usize, rays: &mut RayQueue) -> bool {
    rays.clear();
    let max = max.max(1);
    let nbx = tile.w.div_ceil(BLOCK_W);
    let blocks = nbx * tile.h.div_ceil(BLOCK_H);
    while cur.block < blocks {
        let bx = (cur.block % nbx) * BLOCK_W;
        let by = (cur.block / nbx) * BLOCK_H;
        let bw = BLOCK_W.min(tile.w - bx);
        let bh = BLOCK_H.min(tile.h - by);
        while cur.pixel < bw * bh {
            let (tx, ty) = (bx + cur.pixel % bw, by + cur.pixel / bw);
            let pixel = ty * tile.w + tx;
            while cur.sample < spp {
                if rays.len == max {
                    return true;
                }
                let (o, d) = cam.ray(tile.x0 + tx, tile.y0 + ty, cur.sample);
                rays.push(o.x, o.y, o.z, d.x, d.y, d.z, 1.0, 1.0, 1.0, 0.0, 0.0, 0.0, pixel, 1, u32::MAX);
                cur.sample += 1;
            }
            cur.sample = 0;
            cur.pixel += 1;
        }
        cur.pixel = 0;
        cur.block += 1;
    }
    !rays.is_empty()
}
