//! Stage 1, generate: one eye ray per sample of every pixel of a tile.

use super::queues::RayQueue;
use super::Tile;
use crate::camera::PrimaryRays;

/// Fill `rays` with the tile's eye rays, pixel by pixel, sample by sample.
pub fn generate(cam: &PrimaryRays, tile: &Tile, spp: u32, rays: &mut RayQueue) {
    rays.clear();
    for ty in 0..tile.h {
        for tx in 0..tile.w {
            let pixel = ty * tile.w + tx;
            for k in 0..spp {
                let (o, d) = cam.ray(tile.x0 + tx, tile.y0 + ty, k);
                rays.push(o.x, o.y, o.z, d.x, d.y, d.z, 1.0, 1.0, 1.0, 0.0, 0.0, 0.0, pixel, 1, u32::MAX);
            }
        }
    }
}
