//! One pixel's ray tree drawn over the rendered image: every ray of the
//! tree as a line from its origin to its hit point (a miss: a length `2S`
//! towards the sky; a shadow ray: to its light or its blocker), projected
//! through the scene's camera and coloured by kind ([`crate::transport::raytree::svg::kind_colour`]).
//!
//! A [`crate::transport::raytree::TreeNode`] holds no positions, so [`segments`] walks the
//! reference's tree again (the closest hit and [`crate::transport::shading::scatter`],
//! as the engines do), in the order the reference records its nodes; each segment's kind, primitive and `t` are
//! those of the node at the same index of [`crate::reference::ray_tree`]
//! (`tests/raytree_pictures.rs` checks it).

use crate::frame::options::RenderOptions;
use crate::frame::stats::RayKind;
use crate::math::vec::{dot, Vec3};
use crate::reference::Traverser;
use crate::scene::{CameraFrame, Scene};
use crate::transport::camera::PrimaryRays;
use crate::transport::shading::{self, HitPoint, Surface};

/// One ray of the tree in world space.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Segment {
    pub kind: RayKind,
    /// Origin, and where the drawn line ends.
    pub a: Vec3,
    pub b: Vec3,
    /// The primitive hit (a shadow ray: its blocker) and its `t`.
    pub prim: Option<u32>,
    pub t: f32,
}

impl Segment {
    /// A shadow ray that found a blocker.
    pub fn blocked(&self) -> bool {
        self.kind == RayKind::Shadow && self.prim.is_some()
    }
}

/// The segments of sample `sample` of full-frame pixel `(x, y)`, in the
/// order of the reference's ray tree.
pub fn segments(scene: &Scene, opts: &RenderOptions, x: u32, y: u32, sample: u32) -> Vec<Segment> {
    let accel = Traverser::with_accel(scene, opts.accel);
    let cam = PrimaryRays::new(scene.camera.frame(), opts.width, opts.height, opts.spp, opts.seed);
    let far = 2.0 * scene.scene_scale;
    let (o, d) = cam.ray(x, y, sample);
    let mut out = Vec::new();
    // Depth first, a node then its shadow rays, its reflection's subtree,
    // its refraction's: the reference's recursion, with an explicit stack.
    let mut stack = vec![(o, d, 1u32, RayKind::Primary, Vec3::ONE, Vec3::ZERO)];
    while let Some((o, d, depth, kind, weight, sigma)) = stack.pop() {
        let hit = accel.intersect1(o, d, f32::INFINITY);
        let Some(prim) = hit.hit() else {
            out.push(Segment { kind, a: o, b: o + d.scale(far), prim: None, t: f32::INFINITY });
            continue;
        };
        let at = HitPoint::at(scene, prim, o, d, (hit.t, hit.u, hit.v), weight, sigma);
        let surface = Surface::at(scene.material_of(prim), at.p);
        out.push(Segment { kind, a: o, b: at.p, prim: Some(prim), t: hit.t });
        // What the hit sends on, by the function both engines call.
        let sc = shading::scatter(&at, &surface, scene.ambient, depth < opts.max_depth.max(1));
        if sc.lit() {
            for light in &scene.lights {
                let s = sc.shadow_ray(light);
                if !s.mask {
                    continue;
                }
                let h = accel.intersect1(s.o, s.d, s.t_max);
                out.push(match h.hit() {
                    Some(p) => {
                        Segment { kind: RayKind::Shadow, a: s.o, b: s.o + s.d.scale(h.t), prim: Some(p), t: h.t }
                    }
                    None => Segment { kind: RayKind::Shadow, a: s.o, b: light.position, prim: None, t: s.t_max },
                });
            }
        }
        // Refraction pushed first, so the reflection's subtree comes out first.
        for (child, kind) in [(sc.refraction, RayKind::Refraction), (sc.reflection, RayKind::Reflection)] {
            if child.mask {
                stack.push((child.o, child.d, depth + 1, kind, child.weight, child.sigma));
            }
        }
    }
    out
}

/// The camera's projection of world points to full-frame pixel coordinates
/// (continuous: pixel `(x, y)` covers `[x, x+1) × [y, y+1)`), the inverse of
/// §1's primary rays: `q = P − from`, `px = (q·u)/(q·w)`, `py = (q·v)/(q·w)`,
/// `X = W·(px/(h·a) + 1)/2`, `Y = H·(1 − py/h)/2`.
#[derive(Clone, Copy, Debug)]
pub struct Projection {
    pub frame: CameraFrame,
    pub width: f32,
    pub height: f32,
}

impl Projection {
    pub fn new(scene: &Scene, opts: &RenderOptions) -> Self {
        Projection { frame: scene.camera.frame(), width: opts.width as f32, height: opts.height as f32 }
    }

    /// Depth along the view direction.
    pub fn depth(&self, p: Vec3) -> f32 {
        dot(p - self.frame.origin, self.frame.w)
    }

    /// The pixel coordinates of `p`, which must lie in front of the camera.
    pub fn pixel(&self, p: Vec3) -> (f32, f32) {
        let f = &self.frame;
        let q = p - f.origin;
        let z = dot(q, f.w);
        let (px, py) = (dot(q, f.u) / z, dot(q, f.v) / z);
        let aspect = self.width / self.height;
        (self.width * (px / (f.h * aspect) + 1.0) / 2.0, self.height * (1.0 - py / f.h) / 2.0)
    }

    /// The segment `a → b` in pixel coordinates, cut to the part in front of
    /// the camera (depth ≥ `near`); `None` if all of it is behind.
    pub fn segment(&self, a: Vec3, b: Vec3, near: f32) -> Option<((f32, f32), (f32, f32))> {
        let (za, zb) = (self.depth(a), self.depth(b));
        if za < near && zb < near {
            return None;
        }
        let cut =
            |p: Vec3, zp: f32, q: Vec3, zq: f32| if zp < near { p + (q - p).scale((near - zp) / (zq - zp)) } else { p };
        let (a2, b2) = (cut(a, za, b, zb), cut(b, zb, a, za));
        Some((self.pixel(a2), self.pixel(b2)))
    }
}

/// Draw the segments over `img` (8-bit sRGB, the full frame): a line per
/// ray, and a 3×3 dot at each hit point.
pub fn draw(img: &mut image::RgbImage, proj: &Projection, segs: &[Segment], near: f32) {
    for s in segs {
        let c = image::Rgb(crate::transport::raytree::svg::kind_colour(s.kind, s.blocked()));
        let Some((a, b)) = proj.segment(s.a, s.b, near) else { continue };
        line(img, a, b, c);
        if s.prim.is_some() && proj.depth(s.b) >= near {
            let (x, y) = proj.pixel(s.b);
            for dy in -1..=1 {
                for dx in -1..=1 {
                    put(img, x.floor() as i64 + dx, y.floor() as i64 + dy, c);
                }
            }
        }
    }
}

fn put(img: &mut image::RgbImage, x: i64, y: i64, c: image::Rgb<u8>) {
    if x >= 0 && y >= 0 && (x as u64) < img.width() as u64 && (y as u64) < img.height() as u64 {
        img.put_pixel(x as u32, y as u32, c);
    }
}

/// A line through the pixels from `a` to `b` (one pixel a step along the
/// longer axis), first cut to the image's rectangle (Liang–Barsky), so a
/// far-away endpoint costs nothing.
fn line(img: &mut image::RgbImage, a: (f32, f32), b: (f32, f32), c: image::Rgb<u8>) {
    let (w, h) = (img.width() as f32, img.height() as f32);
    let (dx, dy) = (b.0 - a.0, b.1 - a.1);
    let (mut t0, mut t1) = (0.0f32, 1.0f32);
    for (p, q) in [(-dx, a.0), (dx, w - a.0), (-dy, a.1), (dy, h - a.1)] {
        if p == 0.0 {
            if q < 0.0 {
                return;
            }
        } else {
            let r = q / p;
            if p < 0.0 {
                t0 = if r > t0 { r } else { t0 };
            } else {
                t1 = if r < t1 { r } else { t1 };
            }
        }
    }
    if !(t0 <= t1) {
        return;
    }
    let (x0, y0) = (a.0 + t0 * dx, a.1 + t0 * dy);
    let (x1, y1) = (a.0 + t1 * dx, a.1 + t1 * dy);
    let (ax, ay) = ((x1 - x0).abs(), (y1 - y0).abs());
    let steps = (if ax > ay { ax } else { ay }).ceil() as i64;
    let steps = if steps > 1 { steps } else { 1 };
    for i in 0..=steps {
        let t = i as f32 / steps as f32;
        put(img, (x0 + t * (x1 - x0)).floor() as i64, (y0 + t * (y1 - y0)).floor() as i64, c);
    }
}

/// The overlay of pixel `(x, y)`'s tree (sample `sample`) on the frame of
/// `opts` (the wavefront engine's render, as `render -o FILE.png` writes it
/// with the default exposure), as an 8-bit sRGB image.
pub fn overlay_image(scene: &Scene, opts: &RenderOptions, x: u32, y: u32, sample: u32) -> image::RgbImage {
    let mut full = opts.clone();
    full.crop = None;
    let r = crate::render::render(scene, &full, crate::frame::options::Engine::Wavefront);
    let rgb = crate::io::to_srgb8_image(&r.image, &crate::io::PngOptions::default());
    let mut img = image::RgbImage::from_raw(full.width, full.height, rgb).expect("one RGB triple a pixel");
    let segs = segments(scene, &full, x, y, sample);
    draw(&mut img, &Projection::new(scene, &full), &segs, 1e-4 * scene.scene_scale);
    img
}

/// Write `img` as a PNG, atomically (see [`crate::io::write_atomic_with`]).
pub fn write_png(img: &image::RgbImage, path: &std::path::Path) -> Result<(), crate::io::OutputError> {
    use image::ImageEncoder;
    crate::io::write_atomic_with(path, |w| {
        image::codecs::png::PngEncoder::new(w)
            .write_image(img.as_raw(), img.width(), img.height(), image::ExtendedColorType::Rgb8)
            .map_err(|e| crate::io::OutputError::Encode {
                path: path.to_path_buf(),
                message: format!("PNG encoding failed: {e}"),
            })
    })
}
