//! Both engines on one scene and the same options, compared bit for bit:
//! the check that `wavetrace compare` runs and that every test of the two
//! engines relies on.
//!
//! ```
//! use wavetrace::{RenderOptions, Scene};
//! let scene = Scene::load("scenes/glass_tir.toml".as_ref()).unwrap();
//! let mut opts = RenderOptions::for_scene(&scene);
//! (opts.width, opts.height) = (24, 16);
//! let c = wavetrace::compare(&scene, &opts).unwrap();
//! assert!(c.identical(), "{} pixels differ", c.differing.len());
//! ```

use crate::frame::film::Image;
use crate::frame::options::{Engine, OptionsError, RenderOptions};
use crate::render::{try_render, RenderResult};
use crate::scene::Scene;

/// The two engines' renders of one frame and where they differ.
#[derive(Clone, Debug)]
pub struct Comparison {
    pub recursive: RenderResult,
    pub wavefront: RenderResult,
    /// Pixels (of the rendered window) whose f32 bits differ in any channel.
    pub differing: Vec<(u32, u32)>,
}

impl Comparison {
    /// Every pixel's bits and every ray count are the same.
    pub fn identical(&self) -> bool {
        self.differing.is_empty() && self.counts_agree()
    }

    pub fn counts_agree(&self) -> bool {
        self.recursive.counts == self.wavefront.counts
    }

    /// `|recursive − wavefront|` per channel (NaN where either is NaN): all
    /// zero for identical images, though a zero may hide `+0` against `−0`,
    /// which [`Comparison::difference_mask`] shows.
    pub fn difference(&self) -> Image {
        let (a, b) = (&self.recursive.image, &self.wavefront.image);
        let mut d = Image::new(a.width, a.height);
        for (o, (p, q)) in d.pixels.iter_mut().zip(a.pixels.iter().zip(&b.pixels)) {
            *o = [(p[0] - q[0]).abs(), (p[1] - q[1]).abs(), (p[2] - q[2]).abs()];
        }
        d
    }

    /// A picture of where the bits differ: red (1, 0, 0) at a differing
    /// pixel, elsewhere the recursive image's luminance at a fifth, so the
    /// scene shows through.
    pub fn difference_mask(&self) -> Image {
        let a = &self.recursive.image;
        let mut d = Image::new(a.width, a.height);
        for (o, p) in d.pixels.iter_mut().zip(&a.pixels) {
            let y = 0.2126 * p[0] + 0.7152 * p[1] + 0.0722 * p[2];
            let y = if y.is_finite() { 0.2 * y.clamp(0.0, 1.0) } else { 0.0 };
            *o = [y, y, y];
        }
        for &(x, y) in &self.differing {
            d.pixels[(y * a.width + x) as usize] = [1.0, 0.0, 0.0];
        }
        d
    }
}

/// Render `scene` with the recursive engine, then the wavefront engine, and
/// compare the images bit for bit and the ray counts.
pub fn compare(scene: &Scene, opts: &RenderOptions) -> Result<Comparison, OptionsError> {
    let recursive = try_render(scene, opts, Engine::Recursive)?;
    let wavefront = try_render(scene, opts, Engine::Wavefront)?;
    Ok(Comparison::of(recursive, wavefront))
}

impl Comparison {
    /// The comparison of two renders already made (recursive, then wavefront).
    pub fn of(recursive: RenderResult, wavefront: RenderResult) -> Self {
        let differing = recursive.image.diff_pixels(&wavefront.image);
        Comparison { recursive, wavefront, differing }
    }
}
