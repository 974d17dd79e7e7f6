//! Stage 1, generate: one eye ray per sample of every pixel of a tile.

use super::queues::RayQueue;
use super::Tile;
use crate::camera::PrimaryRays;

/// Packets cover 4 × 2 pixels: square footprints keep their rays coherent.
const BLOCK_W: u32 = 4;
const BLOCK_H: u32 = 2;

/// Fill `rays` with the tile's eye rays, in 4 × 2 pixel blocks (row-major
/// blocks, row-major within a block), every sample of a pixel in turn.
pub fn generate(cam: &PrimaryRays, tile: &Tile, spp: u32, rays: &mut RayQueue) {
    rays.clear();
    for by in (0..tile.h).step_by(BLOCK_H as usize) {
        for bx in (0..tile.w).step_by(BLOCK_W as usize) {
            for ty in by..(by + BLOCK_H).min(tile.h) {
                for tx in bx..(bx + BLOCK_W).min(tile.w) {
                    let pixel = ty * tile.w + tx;
                    for k in 0..spp {
                        let (o, d) = cam.ray(tile.x0 + tx, tile.y0 + ty, k);
                        rays.push(o.x, o.y, o.z, d.x, d.y, d.z, 1.0, 1.0, 1.0, 0.0, 0.0, 0.0, pixel, 1, u32::MAX);
                    }
                }
            }
        }
    }
}
