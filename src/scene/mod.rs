//! The scene model: everything WHITTED.md describes, in one place, shared by
//! both engines. Loaders (`nff`, `format`, `obj`) build a [`Scene`] through
//! [`SceneBuilder`], which validates and precomputes what the engines need.

pub mod background;
pub mod decimal;
pub mod envmap;
pub mod error;
pub mod format;
pub mod nff;
pub mod obj;
pub mod ply;

pub use background::{Background, ProceduralSky, UpAxis};
pub use envmap::EnvMap;
pub use error::SceneError;

use crate::geometry::{Aabb, Kind, Shape};
use crate::math::optics::FresnelModel;
use crate::math::vec::{cross, normalize, Vec3, V3};
use std::path::Path;

/// Pinhole camera (WHITTED.md §1). `fov_deg` is the vertical field of view,
/// edge to edge of the image.
#[derive(Clone, Debug)]
pub struct Camera {
    pub from: Vec3,
    pub at: Vec3,
    pub up: Vec3,
    pub fov_deg: f32,
}

/// The camera's orthonormal frame and image-plane scale, computed once.
#[derive(Clone, Copy, Debug)]
pub struct CameraFrame {
    pub origin: Vec3,
    /// `w = normalize(at − from)`
    pub w: Vec3,
    /// `u = normalize(w × up)`
    pub u: Vec3,
    /// `v = u × w`
    pub v: Vec3,
    /// `h = tan(fov/2)`
    pub h: f32,
}

impl Camera {
    pub fn frame(&self) -> CameraFrame {
        let w = normalize(self.at - self.from);
        let u = normalize(cross(w, self.up));
        let v = cross(u, w);
        let h = (self.fov_deg.to_radians() * 0.5).tan();
        CameraFrame { origin: self.from, w, u, v, h }
    }
}

/// How a light's irradiance falls off with distance `d`.
#[derive(Clone, Copy, Debug, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Falloff {
    /// `E = colour / d²` (the lecture's default).
    InverseSquare,
    /// `E = colour` (NFF lights).
    None,
}

#[derive(Clone, Debug)]
pub struct Light {
    pub position: Vec3,
    pub color: Vec3,
    pub falloff: Falloff,
}

/// Whitted's 1980 floor: a 3-D checkerboard of cell size `scale`,
/// `kd = a` where `⌊x/s + ½⌋ + ⌊y/s + ½⌋ + ⌊z/s + ½⌋` is even, else `b`.
/// (The half-cell shift keeps a floor at a coordinate of 0 away from a cell boundary.)
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Checker {
    pub a: Vec3,
    pub b: Vec3,
    pub scale: f32,
}

impl Checker {
    pub fn eval(&self, p: Vec3) -> Vec3 {
        let f = |c: f32| (c / self.scale + 0.5).floor() as i64;
        if (f(p.x) + f(p.y) + f(p.z)).rem_euclid(2) == 0 {
            self.a
        } else {
            self.b
        }
    }
}

/// A material (WHITTED.md §4). All colours linear RGB.
#[derive(Clone, Debug, PartialEq)]
pub struct Material {
    pub kd: Vec3,
    pub ks: Vec3,
    /// Phong exponent α.
    pub shininess: f32,
    pub kr: Vec3,
    pub kt: Vec3,
    /// Index of refraction η (used when `kt ≠ 0`).
    pub ior: f32,
    /// Beer–Lambert absorption per unit length inside.
    pub sigma: Vec3,
    pub fresnel: FresnelModel,
    /// When set, replaces `kd` by the checker's colour at the hit point.
    pub checker: Option<Checker>,
}

impl Default for Material {
    /// White diffuse, nothing else (NFF's material before the first `f`).
    fn default() -> Self {
        Material {
            kd: Vec3::ONE,
            ks: Vec3::ZERO,
            shininess: 1.0,
            kr: Vec3::ZERO,
            kt: Vec3::ZERO,
            ior: 1.0,
            sigma: Vec3::ZERO,
            fresnel: FresnelModel::Schlick,
            checker: None,
        }
    }
}

impl Material {
    /// The diffuse colour at a point (textured or not).
    #[inline]
    pub fn kd_at(&self, p: Vec3) -> Vec3 {
        match &self.checker {
            Some(c) => c.eval(p),
            None => self.kd,
        }
    }
    /// A dielectric: `kt ≠ 0`.
    #[inline]
    pub fn is_dielectric(&self) -> bool {
        self.kt.is_nonzero()
    }
    /// Shadow rays are cast only when `kd` or `ks` is non-zero.
    #[inline]
    pub fn casts_shadow_rays(&self) -> bool {
        self.kd.is_nonzero() || self.checker.is_some() || self.ks.is_nonzero()
    }

    /// The checks every loader (NFF, TOML, MTL) applies to a finished
    /// material, so no format lets through what another refuses: every value
    /// finite, colours non-negative, the reflectances `kd`, `ks`, `kr`, `kt`
    /// and checker colours at most 1 per channel (a larger one adds energy at
    /// every bounce and, over a deep ray tree, overflows the f32 weights into
    /// NaN), `α ≥ 0`, and `η > 0` for a dielectric. The message names the field.
    pub fn validate(&self) -> Result<(), String> {
        let mut colours = vec![("kd", self.kd), ("ks", self.ks), ("kr", self.kr), ("kt", self.kt)];
        if let Some(c) = &self.checker {
            colours.push(("checker a", c.a));
            colours.push(("checker b", c.b));
        }
        for (name, c) in &colours {
            let show = format!("{name} = ({}, {}, {})", c.x, c.y, c.z);
            if !c.is_finite() {
                return Err(format!("{show} is not finite"));
            }
            if c.x < 0.0 || c.y < 0.0 || c.z < 0.0 {
                return Err(format!("{show} must be non-negative"));
            }
            if c.x > 1.0 || c.y > 1.0 || c.z > 1.0 {
                return Err(format!(
                    "{show}: reflectances (kd, ks, kr, kt and checker colours) must be at most 1 per channel, \
                     as a larger one adds energy at every bounce; make the lights brighter instead"
                ));
            }
        }
        if !(self.sigma.is_finite() && self.sigma.x >= 0.0 && self.sigma.y >= 0.0 && self.sigma.z >= 0.0) {
            return Err("absorption sigma must be finite and non-negative".into());
        }
        if !(self.shininess.is_finite() && self.shininess >= 0.0) {
            return Err(format!("Phong exponent {} must be finite and non-negative", self.shininess));
        }
        if self.is_dielectric() && !(self.ior.is_finite() && self.ior > 0.0) {
            return Err(format!("index of refraction {} must be positive", self.ior));
        }
        Ok(())
    }
}

/// Bounds on what loading a scene may allocate. The CLI passes its memory
/// limit (`--max-memory`, else the available memory), so a small file that
/// declares a huge image (an EXR decompression bomb) is refused from its
/// header, before anything is decoded.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct LoadLimits {
    /// The most bytes an environment map's texels may take.
    pub max_bytes: u64,
}

impl Default for LoadLimits {
    /// No limit beyond what fits the address space.
    fn default() -> Self {
        LoadLimits { max_bytes: u64::MAX }
    }
}

/// The largest scene, mesh or material file read, in bytes: a bound on what
/// a text file can make us allocate (a path to `/dev/zero` is refused
/// earlier, as not a regular file; this catches a file that grows).
pub const MAX_TEXT_FILE_BYTES: u64 = 1 << 30;

/// A fully built scene: what both engines read.
#[derive(Clone, Debug)]
pub struct Scene {
    /// Where it came from, for messages and statistics.
    pub name: String,
    pub camera: Camera,
    pub width: u32,
    pub height: u32,
    pub lights: Vec<Light>,
    pub ambient: Vec3,
    pub materials: Vec<Material>,
    pub prims: Vec<Shape>,
    /// `prim_material[i]` indexes `materials` for `prims[i]`.
    pub prim_material: Vec<u32>,
    pub background: Background,
    /// `S` of WHITTED.md §6: the diagonal of the bounded primitives' box (1 if none).
    pub scene_scale: f32,
    pub bounds: Aabb,
    /// The BVH, built on first use and shared by both engines.
    pub bvh: std::sync::OnceLock<crate::accel::Bvh>,
    /// The brute-force "hierarchy" ([`crate::accel::Bvh::flat`]), built on first use.
    pub flat: std::sync::OnceLock<crate::accel::Bvh>,
    /// Every file the scene was read from (the scene file, meshes, material
    /// libraries, environment maps), so outputs can be kept off them.
    pub sources: Vec<std::path::PathBuf>,
}

impl Scene {
    /// The scene's BVH (built on the first call).
    pub fn bvh(&self) -> &crate::accel::Bvh {
        self.bvh.get_or_init(|| crate::accel::Bvh::build(&self.prims))
    }

    /// The acceleration structure for `accel`.
    pub fn accel(&self, accel: crate::frame::options::Accel) -> &crate::accel::Bvh {
        match accel {
            crate::frame::options::Accel::Bvh => self.bvh(),
            crate::frame::options::Accel::None => self.flat.get_or_init(|| crate::accel::Bvh::flat(&self.prims)),
        }
    }

    /// Load `.nff` or the project's `.toml` format, chosen by extension.
    pub fn load(path: &Path) -> Result<Scene, SceneError> {
        Scene::load_with(path, LoadLimits::default())
    }

    /// [`Scene::load`] within `limits`.
    pub fn load_with(path: &Path, limits: LoadLimits) -> Result<Scene, SceneError> {
        let ext = path.extension().and_then(|e| e.to_str()).unwrap_or("").to_ascii_lowercase();
        match ext.as_str() {
            "nff" => nff::load(path),
            "toml" => format::load_with(path, limits),
            _ => Err(SceneError::new(path, None, format!("unknown scene format '.{ext}' (expected .nff or .toml)"))),
        }
    }

    #[inline]
    pub fn material_of(&self, prim: u32) -> &Material {
        &self.materials[self.prim_material[prim as usize] as usize]
    }

    /// Primitive counts by kind.
    pub fn counts(&self) -> std::collections::BTreeMap<Kind, usize> {
        let mut m = std::collections::BTreeMap::new();
        for p in &self.prims {
            *m.entry(p.kind()).or_insert(0) += 1;
        }
        m
    }

    /// The offset distance of §6 at point `p`: `ε = 1e-5·(S + max|p_i|)`.
    #[inline]
    pub fn epsilon(&self, p: Vec3) -> f32 {
        1e-5 * (self.scene_scale + p.max_abs())
    }
}

/// Builds a [`Scene`], checking every value, and computing `S` and bounds.
#[derive(Debug)]
pub struct SceneBuilder {
    pub name: String,
    pub camera: Camera,
    pub width: u32,
    pub height: u32,
    pub lights: Vec<Light>,
    pub ambient: Vec3,
    pub materials: Vec<Material>,
    pub prims: Vec<Shape>,
    pub prim_material: Vec<u32>,
    pub background: Background,
    /// The files read so far (see [`Scene::sources`]).
    pub sources: Vec<std::path::PathBuf>,
}

impl SceneBuilder {
    pub fn new(name: impl Into<String>) -> Self {
        SceneBuilder {
            name: name.into(),
            camera: Camera { from: V3::new(0.0, 0.0, 5.0), at: Vec3::ZERO, up: V3::new(0.0, 1.0, 0.0), fov_deg: 45.0 },
            width: 640,
            height: 480,
            lights: Vec::new(),
            ambient: Vec3::ZERO,
            materials: Vec::new(),
            prims: Vec::new(),
            prim_material: Vec::new(),
            background: Background::Constant(Vec3::ZERO),
            sources: Vec::new(),
        }
    }

    /// Add a material, returning its index.
    pub fn material(&mut self, m: Material) -> u32 {
        if let Some(i) = self.materials.iter().position(|x| *x == m) {
            return i as u32;
        }
        self.materials.push(m);
        (self.materials.len() - 1) as u32
    }

    pub fn push(&mut self, shape: Shape, material: u32) {
        self.prims.push(shape);
        self.prim_material.push(material);
    }

    pub fn build(self) -> Scene {
        let mut bounds = Aabb::EMPTY;
        for p in &self.prims {
            if let Some(b) = p.bounds() {
                bounds = bounds.union(&b);
            }
        }
        let diag = bounds.diagonal();
        let scene_scale = if bounds.is_empty() || !(diag > 0.0) || !diag.is_finite() { 1.0 } else { diag };
        let mut materials = self.materials;
        if materials.is_empty() {
            materials.push(Material::default());
        }
        Scene {
            name: self.name,
            camera: self.camera,
            width: self.width,
            height: self.height,
            lights: self.lights,
            ambient: self.ambient,
            materials,
            prims: self.prims,
            prim_material: self.prim_material,
            background: self.background,
            scene_scale,
            bounds,
            bvh: std::sync::OnceLock::new(),
            flat: std::sync::OnceLock::new(),
            sources: self.sources,
        }
    }
}

impl crate::frame::options::RenderOptions {
    /// The defaults ([`RenderOptions::at_size`](crate::frame::options::RenderOptions::at_size)) at the scene's own resolution.
    pub fn for_scene(scene: &Scene) -> Self {
        Self::at_size(scene.width, scene.height)
    }
}
