//! The scalar recursive reference engine (being written).
use crate::film::Image;
use crate::render::RenderOptions;
use crate::scene::Scene;
use crate::stats::RayCounts;
pub fn render(_scene: &Scene, opts: &RenderOptions) -> (Image, RayCounts) {
    (Image::new(opts.width, opts.height), RayCounts::default())
}
