//! The project's own scene format: TOML, read with serde. It can say
//! everything the scene model holds (camera, ambient, lights with either
//! fall-off, materials with presets, checker, absorption and Fresnel model,
//! every primitive, OBJ meshes, and the three backgrounds). Unknown keys are
//! errors, and every error names the file and line. scenes/README.md
//! documents the format with an example.

use super::obj::{self, MeshMaterial, MeshTransform};
use super::{
    Background, Checker, EnvMap, Falloff, Light, LoadLimits, Material, ProceduralSky, Scene, SceneBuilder, SceneError,
    UpAxis,
};
use crate::geometry::{Plane, Polygon, Shape, Sphere, Triangle};
use crate::math::optics::FresnelModel;
use crate::math::vec::{dot, Vec3, V3};
use serde::Deserialize;
use std::collections::BTreeMap;
use std::ops::Range;
use std::path::{Path, PathBuf};
use std::sync::Arc;
use toml::Spanned;

type S<T> = Spanned<T>;
type R<T> = Result<T, SceneError>;

/// A vector or colour: exactly 3 numbers. (serde's `[f32; 3]` reads the
/// first three elements of a longer array and drops the rest without a word.)
#[derive(Clone, Copy, Debug)]
struct Triple([f32; 3]);

impl<'de> Deserialize<'de> for Triple {
    fn deserialize<D: serde::Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        let v: Vec<f32> = Vec::deserialize(d)?;
        <[f32; 3]>::try_from(v.as_slice())
            .map(Triple)
            .map_err(|_| serde::de::Error::custom(format!("expected exactly 3 numbers, found {}", v.len())))
    }
}

/* ---------- the file, as serde sees it ---------- */

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct FileDef {
    camera: Option<CameraDef>,
    ambient: Option<S<Triple>>,
    background: Option<BackgroundDef>,
    #[serde(default)]
    light: Vec<LightDef>,
    #[serde(default)]
    materials: BTreeMap<String, MaterialDef>,
    #[serde(default)]
    object: Vec<ObjectDef>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct CameraDef {
    from: S<Triple>,
    at: S<Triple>,
    up: Option<S<Triple>>,
    fov: S<f32>,
    width: Option<S<u32>>,
    height: Option<S<u32>>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct LightDef {
    position: S<Triple>,
    color: Option<S<Triple>>,
    intensity: Option<S<f32>>,
    falloff: Option<S<Falloff>>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct CheckerDef {
    a: S<Triple>,
    b: S<Triple>,
    scale: S<f32>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct MaterialDef {
    preset: Option<S<String>>,
    color: Option<S<Triple>>,
    glossy: Option<S<f32>>,
    kd: Option<S<Triple>>,
    ks: Option<S<Triple>>,
    shininess: Option<S<f32>>,
    kr: Option<S<Triple>>,
    kt: Option<S<Triple>>,
    ior: Option<S<f32>>,
    sigma: Option<S<Triple>>,
    fresnel: Option<S<FresnelModel>>,
    checker: Option<CheckerDef>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct ObjectDef {
    #[serde(rename = "type")]
    kind: S<String>,
    material: Option<S<String>>,
    center: Option<S<Triple>>,
    radius: Option<S<f32>>,
    normal: Option<S<Triple>>,
    point: Option<S<Triple>>,
    offset: Option<S<f32>>,
    vertices: Option<S<Vec<Triple>>>,
    normals: Option<S<Vec<Triple>>>,
    base: Option<S<Triple>>,
    apex: Option<S<Triple>>,
    base_radius: Option<S<f32>>,
    apex_radius: Option<S<f32>>,
    file: Option<S<String>>,
    translate: Option<S<Triple>>,
    rotate: Option<S<Triple>>,
    scale: Option<S<f32>>,
    smooth: Option<S<bool>>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct BackgroundDef {
    color: Option<S<Triple>>,
    envmap: Option<S<String>>,
    intensity: Option<S<f32>>,
    up: Option<S<UpAxis>>,
    rotation: Option<S<f32>>,
    sky: Option<SkyDef>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct SkyDef {
    zenith: S<Triple>,
    horizon: S<Triple>,
    ground: S<Triple>,
    sun_dir: Option<S<Triple>>,
    sun_radiance: Option<S<Triple>>,
    sun_radius_deg: Option<S<f32>>,
    up: Option<S<UpAxis>>,
}

/* ---------- loading ---------- */

/// Read and parse a `.toml` scene.
pub fn load(path: &Path) -> Result<Scene, SceneError> {
    load_with(path, LoadLimits::default())
}

/// [`load`] within `limits`.
pub fn load_with(path: &Path, limits: LoadLimits) -> Result<Scene, SceneError> {
    let text = super::nff::read_text(path)?;
    let mut scene = parse_with(&text, path, limits)?;
    scene.sources.insert(0, path.to_path_buf());
    Ok(scene)
}

/// Parse TOML scene text; `path` names the scene, and relative paths inside
/// it (meshes, environment maps) resolve against its directory.
pub fn parse(text: &str, path: &Path) -> Result<Scene, SceneError> {
    parse_with(text, path, LoadLimits::default())
}

/// [`parse`] within `limits`.
pub fn parse_with(text: &str, path: &Path, limits: LoadLimits) -> Result<Scene, SceneError> {
    let cx = Cx { path, text, dir: path.parent().map(Path::to_path_buf).unwrap_or_default(), limits };
    let def: FileDef = toml::from_str(text).map_err(|e| {
        let line = e.span().map(|s| cx.line(s.start));
        SceneError::new(path, line, e.message().trim().replace('\n', "; "))
    })?;
    cx.build(def)
}

struct Cx<'a> {
    path: &'a Path,
    text: &'a str,
    dir: PathBuf,
    limits: LoadLimits,
}

impl Cx<'_> {
    fn line(&self, offset: usize) -> usize {
        let end = offset.min(self.text.len());
        1 + self.text.as_bytes()[..end].iter().filter(|&&b| b == b'\n').count()
    }

    /// An error at the line where `span` starts.
    fn err(&self, span: Range<usize>, msg: impl Into<String>) -> SceneError {
        SceneError::new(self.path, Some(self.line(span.start)), msg)
    }

    fn num(&self, v: &S<f32>, what: &str) -> R<f32> {
        let x = *v.get_ref();
        if !x.is_finite() {
            return Err(self.err(v.span(), format!("NaN or infinite value in '{what}'")));
        }
        Ok(x)
    }

    fn vec3(&self, v: &S<Triple>, what: &str) -> R<Vec3> {
        let a = v.get_ref().0;
        if !a.iter().all(|x| x.is_finite()) {
            return Err(self.err(v.span(), format!("NaN or infinite value in '{what}'")));
        }
        Ok(Vec3::from_array(a))
    }

    fn colour(&self, v: &S<Triple>, what: &str) -> R<Vec3> {
        let c = self.vec3(v, what)?;
        if c.x < 0.0 || c.y < 0.0 || c.z < 0.0 {
            return Err(self.err(v.span(), format!("'{what}' must be non-negative")));
        }
        Ok(c)
    }

    fn unit(&self, v: &S<Triple>, what: &str) -> R<Vec3> {
        let d = self.vec3(v, what)?;
        let l = dot(d, d).sqrt();
        if !(l > 0.0 && l.is_finite()) {
            return Err(self.err(v.span(), format!("'{what}' must be a non-zero direction")));
        }
        Ok(V3::new(d.x / l, d.y / l, d.z / l))
    }

    fn build(&self, def: FileDef) -> R<Scene> {
        let mut b = SceneBuilder::new(self.path.display().to_string());

        /* camera */
        let c = def.camera.as_ref().ok_or_else(|| SceneError::new(self.path, None, "no [camera] table"))?;
        b.camera.from = self.vec3(&c.from, "from")?;
        b.camera.at = self.vec3(&c.at, "at")?;
        if let Some(up) = &c.up {
            b.camera.up = self.vec3(up, "up")?;
        }
        // A bad frame is blamed on 'up' when given, else on 'at'.
        let frame_span = c.up.as_ref().map(|u| u.span()).unwrap_or(c.at.span());
        super::nff::check_camera(b.camera.from, b.camera.at, b.camera.up).map_err(|m| self.err(frame_span, m))?;
        let fov = self.num(&c.fov, "fov")?;
        if !(fov > 0.0 && fov < 180.0) {
            return Err(self.err(c.fov.span(), format!("'fov' must be between 0 and 180 degrees, found {fov}")));
        }
        b.camera.fov_deg = fov;
        for (v, slot) in [(&c.width, &mut b.width), (&c.height, &mut b.height)] {
            if let Some(v) = v {
                let n = *v.get_ref();
                if !(1..=super::nff::MAX_RESOLUTION).contains(&n) {
                    return Err(self.err(
                        v.span(),
                        format!("image size must be from 1 to {}, found {n}", super::nff::MAX_RESOLUTION),
                    ));
                }
                *slot = n;
            }
        }

        if let Some(a) = &def.ambient {
            b.ambient = self.colour(a, "ambient")?;
        }

        /* lights */
        for d in &def.light {
            if b.lights.len() == super::nff::MAX_LIGHTS {
                return Err(self.err(d.position.span(), format!("light count exceeds {}", super::nff::MAX_LIGHTS)));
            }
            let color = match &d.color {
                Some(c) => self.colour(c, "color")?,
                None => Vec3::ONE,
            };
            let k = match &d.intensity {
                Some(i) => {
                    let k = self.num(i, "intensity")?;
                    if k < 0.0 {
                        return Err(self.err(i.span(), "'intensity' must be non-negative"));
                    }
                    k
                }
                None => 1.0,
            };
            let color = color.scale(k);
            if !color.is_finite() {
                return Err(self.err(d.position.span(), "light colour times intensity overflows"));
            }
            b.lights.push(Light {
                position: self.vec3(&d.position, "position")?,
                color,
                falloff: d.falloff.as_ref().map(|f| *f.get_ref()).unwrap_or(Falloff::InverseSquare),
            });
        }

        /* materials */
        let mut materials: BTreeMap<&str, Material> = BTreeMap::new();
        for (name, m) in &def.materials {
            materials.insert(name, self.material(m)?);
        }

        /* objects */
        for o in &def.object {
            self.object(o, &materials, &mut b)?;
        }

        /* background */
        if let Some(bg) = &def.background {
            b.background = self.background(bg)?;
            if let Some(e) = &bg.envmap {
                b.sources.push(self.dir.join(e.get_ref()));
            }
        }
        Ok(b.build())
    }

    fn material(&self, d: &MaterialDef) -> R<Material> {
        let col = |v: &Option<S<Triple>>, what: &str| v.as_ref().map(|v| self.colour(v, what)).transpose();
        let c = col(&d.color, "color")?.unwrap_or(Vec3::ONE);
        let mut m = Material {
            kd: Vec3::ZERO,
            ks: Vec3::ZERO,
            shininess: 1.0,
            kr: Vec3::ZERO,
            kt: Vec3::ZERO,
            ior: 1.5,
            sigma: Vec3::ZERO,
            fresnel: FresnelModel::Schlick,
            checker: None,
        };
        /* the preset (WHITTED.md §4), then the explicit fields over it (checked at the end) */
        let preset = d.preset.as_ref().map(|p| p.get_ref().as_str());
        if let (Some(g), false) = (&d.glossy, preset == Some("glossy")) {
            return Err(self.err(g.span(), "'glossy' needs preset = \"glossy\""));
        }
        match preset {
            None => {
                if let Some(v) = &d.color {
                    return Err(self.err(v.span(), "'color' needs a 'preset'"));
                }
            }
            Some("diffuse") => m.kd = c,
            Some("mirror") => m.kr = c,
            Some("half_mirror") => {
                m.kd = c.scale(0.5);
                m.kr = c.scale(0.5);
            }
            Some("glossy") => {
                let f = match &d.glossy {
                    Some(g) => {
                        let f = self.num(g, "glossy")?;
                        if !(0.0..=1.0).contains(&f) {
                            return Err(self.err(g.span(), format!("'glossy' must be between 0 and 1, found {f}")));
                        }
                        f
                    }
                    None => 0.5,
                };
                m.kd = c.scale(1.0 - f);
                m.ks = c.scale(f);
                m.shininess = 32.0;
            }
            Some("glass") => m.kt = c,
            Some(p) => {
                let span = d.preset.as_ref().unwrap().span();
                return Err(self.err(
                    span,
                    format!("unknown preset '{p}' (expected diffuse, mirror, half_mirror, glossy or glass)"),
                ));
            }
        }
        if let Some(v) = col(&d.kd, "kd")? {
            m.kd = v;
        }
        if let Some(v) = col(&d.ks, "ks")? {
            m.ks = v;
        }
        if let Some(v) = col(&d.kr, "kr")? {
            m.kr = v;
        }
        if let Some(v) = col(&d.kt, "kt")? {
            m.kt = v;
        }
        if let Some(v) = col(&d.sigma, "sigma")? {
            m.sigma = v;
        }
        if let Some(s) = &d.shininess {
            m.shininess = self.num(s, "shininess")?;
            if m.shininess < 0.0 {
                return Err(self.err(s.span(), "'shininess' must be non-negative"));
            }
        }
        if let Some(i) = &d.ior {
            m.ior = self.num(i, "ior")?;
            if m.ior <= 0.0 {
                return Err(self.err(i.span(), format!("'ior' must be positive, found {}", m.ior)));
            }
        }
        if let Some(f) = &d.fresnel {
            m.fresnel = *f.get_ref();
        }
        if let Some(cd) = &d.checker {
            let scale = self.num(&cd.scale, "scale")?;
            if scale <= 0.0 {
                return Err(self.err(cd.scale.span(), "checker 'scale' must be positive"));
            }
            m.checker = Some(Checker { a: self.colour(&cd.a, "a")?, b: self.colour(&cd.b, "b")?, scale });
        }
        // Blame the first field that set a colour (the preset, else kd, ks, ...).
        let span = d
            .preset
            .as_ref()
            .map(|p| p.span())
            .or(d.kd.as_ref().map(|v| v.span()))
            .or(d.ks.as_ref().map(|v| v.span()))
            .or(d.kr.as_ref().map(|v| v.span()))
            .or(d.kt.as_ref().map(|v| v.span()))
            .or(d.color.as_ref().map(|v| v.span()))
            .or(d.checker.as_ref().map(|v| v.a.span()));
        m.validate().map_err(|msg| match span {
            Some(sp) => self.err(sp, msg),
            None => SceneError::new(self.path, None, msg),
        })?;
        Ok(m)
    }

    /// Errors about the object as a whole name the line of its `type`.
    fn object(&self, d: &ObjectDef, materials: &BTreeMap<&str, Material>, b: &mut SceneBuilder) -> R<()> {
        let kind = d.kind.get_ref().as_str();
        let allowed: &[&str] = match kind {
            "sphere" => &["center", "radius"],
            "plane" => &["normal", "point", "offset"],
            "triangle" => &["vertices", "normals"],
            "polygon" => &["vertices"],
            "cone" => &["base", "apex", "base_radius", "apex_radius"],
            "cylinder" => &["base", "apex", "radius"],
            "mesh" => &["file", "translate", "rotate", "scale", "smooth"],
            k => {
                return Err(self.err(
                    d.kind.span(),
                    format!(
                        "unknown object type '{k}' (expected sphere, plane, triangle, polygon, cone, cylinder or mesh)"
                    ),
                ))
            }
        };
        /* every field given must belong to this type */
        let sp3 = |v: &Option<S<Triple>>| v.as_ref().map(|s| s.span());
        let sp1 = |v: &Option<S<f32>>| v.as_ref().map(|s| s.span());
        let given = [
            ("center", sp3(&d.center)),
            ("radius", sp1(&d.radius)),
            ("normal", sp3(&d.normal)),
            ("point", sp3(&d.point)),
            ("offset", sp1(&d.offset)),
            ("vertices", d.vertices.as_ref().map(|s| s.span())),
            ("normals", d.normals.as_ref().map(|s| s.span())),
            ("base", sp3(&d.base)),
            ("apex", sp3(&d.apex)),
            ("base_radius", sp1(&d.base_radius)),
            ("apex_radius", sp1(&d.apex_radius)),
            ("file", d.file.as_ref().map(|s| s.span())),
            ("translate", sp3(&d.translate)),
            ("rotate", sp3(&d.rotate)),
            ("scale", sp1(&d.scale)),
            ("smooth", d.smooth.as_ref().map(|s| s.span())),
        ];
        for (name, span) in given {
            if let (Some(span), false) = (span, allowed.contains(&name)) {
                return Err(self.err(span, format!("'{name}' does not apply to a '{kind}' object")));
            }
        }
        let need = |name: &str| self.err(d.kind.span(), format!("a '{kind}' object needs '{name}'"));

        /* its material */
        let material = match &d.material {
            Some(n) => Some(
                materials
                    .get(n.get_ref().as_str())
                    .ok_or_else(|| self.err(n.span(), format!("unknown material '{}'", n.get_ref())))?,
            ),
            None if kind == "mesh" => None,
            None => return Err(need("material")),
        };
        let mut push = |shape: Shape| {
            let mi = b.material(material.unwrap().clone());
            b.push(shape, mi);
        };

        match kind {
            "sphere" => {
                let c = self.vec3(d.center.as_ref().ok_or_else(|| need("center"))?, "center")?;
                let rs = d.radius.as_ref().ok_or_else(|| need("radius"))?;
                let r = self.num(rs, "radius")?;
                if r <= 0.0 {
                    return Err(self.err(rs.span(), format!("sphere radius must be positive, found {r}")));
                }
                push(Shape::Sphere(Sphere::new(c, r)));
            }
            "plane" => {
                let n = self.unit(d.normal.as_ref().ok_or_else(|| need("normal"))?, "normal")?;
                let dist = match (&d.point, &d.offset) {
                    (Some(p), None) => dot(n, self.vec3(p, "point")?),
                    (None, Some(off)) => self.num(off, "offset")?,
                    (Some(p), Some(_)) => return Err(self.err(p.span(), "a plane takes 'point' or 'offset', not both")),
                    (None, None) => return Err(need("point' or 'offset")),
                };
                push(Shape::Plane(Plane { normal: n, d: dist }));
            }
            "triangle" | "polygon" => {
                let vs = d.vertices.as_ref().ok_or_else(|| need("vertices"))?;
                let verts = self.points(vs, "vertices")?;
                if kind == "triangle" && verts.len() != 3 {
                    return Err(
                        self.err(vs.span(), format!("a triangle needs exactly 3 vertices, found {}", verts.len()))
                    );
                }
                if verts.len() < 3 {
                    return Err(
                        self.err(vs.span(), format!("polygon needs at least 3 vertices, found {}", verts.len()))
                    );
                }
                let normals = match &d.normals {
                    Some(ns) => {
                        let n = self.points(ns, "normals")?;
                        if n.len() != 3 {
                            return Err(
                                self.err(ns.span(), format!("'normals' needs exactly 3 normals, found {}", n.len()))
                            );
                        }
                        Some([n[0], n[1], n[2]])
                    }
                    None => None,
                };
                if verts.len() == 3 {
                    push(Shape::Triangle(Triangle::new(verts[0], verts[1], verts[2], normals)));
                } else {
                    push(Shape::Polygon(Polygon::new(verts)));
                }
            }
            "cone" | "cylinder" => {
                let base = self.vec3(d.base.as_ref().ok_or_else(|| need("base"))?, "base")?;
                let apex = self.vec3(d.apex.as_ref().ok_or_else(|| need("apex"))?, "apex")?;
                let (r0, r1) = if kind == "cylinder" {
                    let r = self.num(d.radius.as_ref().ok_or_else(|| need("radius"))?, "radius")?;
                    (r, r)
                } else {
                    (
                        self.num(d.base_radius.as_ref().ok_or_else(|| need("base_radius"))?, "base_radius")?,
                        self.num(d.apex_radius.as_ref().ok_or_else(|| need("apex_radius"))?, "apex_radius")?,
                    )
                };
                let span = d.base.as_ref().unwrap().span();
                let cone = super::nff::check_cone(base, r0, apex, r1).map_err(|m| self.err(span, m))?;
                push(Shape::Cone(cone));
            }
            _ => {
                /* mesh */
                let fs = d.file.as_ref().ok_or_else(|| need("file"))?;
                let file = self.dir.join(fs.get_ref());
                let mut t = MeshTransform::default();
                if let Some(v) = &d.translate {
                    t.translate = self.vec3(v, "translate")?;
                }
                if let Some(v) = &d.rotate {
                    t.rotate_deg = self.vec3(v, "rotate")?;
                }
                if let Some(s) = &d.scale {
                    t.scale = self.num(s, "scale")?;
                    if t.scale <= 0.0 {
                        return Err(self.err(s.span(), "mesh 'scale' must be positive"));
                    }
                }
                let smooth = d.smooth.as_ref().map(|s| *s.get_ref()).unwrap_or(false);
                let mm = match material {
                    Some(m) => MeshMaterial::Override(m.clone()),
                    None => MeshMaterial::Mtl { fallback: Material::default() },
                };
                let loaded = if super::ply::is_ply(&file) {
                    super::ply::load_mesh(&file, &t, smooth, &mm, self.limits.max_bytes, b)
                } else {
                    obj::load_mesh(&file, &t, smooth, &mm, b)
                };
                loaded.map_err(|e| self.err(fs.span(), format!("cannot load mesh: {e}")))?;
            }
        }
        Ok(())
    }

    fn points(&self, v: &S<Vec<Triple>>, what: &str) -> R<Vec<Vec3>> {
        let pts = v.get_ref();
        if !pts.iter().flat_map(|t| t.0).all(|x| x.is_finite()) {
            return Err(self.err(v.span(), format!("NaN or infinite value in '{what}'")));
        }
        Ok(pts.iter().map(|a| Vec3::from_array(a.0)).collect())
    }

    fn background(&self, d: &BackgroundDef) -> R<Background> {
        let chosen = [
            d.color.as_ref().map(|c| c.span()),
            d.envmap.as_ref().map(|e| e.span()),
            d.sky.as_ref().map(|s| s.zenith.span()),
        ];
        let mut chosen = chosen.into_iter().flatten();
        let msg = "background needs exactly one of 'color', 'envmap' or 'sky'";
        if chosen.next().is_none() {
            return Err(SceneError::new(self.path, None, msg));
        }
        if let Some(second) = chosen.next() {
            return Err(self.err(second, msg));
        }
        if d.envmap.is_none() {
            let extra = [
                ("intensity", d.intensity.as_ref().map(|s| s.span())),
                ("up", d.up.as_ref().map(|s| s.span())),
                ("rotation", d.rotation.as_ref().map(|s| s.span())),
            ];
            if let Some((name, Some(span))) = extra.into_iter().find(|(_, s)| s.is_some()) {
                return Err(self.err(span, format!("background '{name}' applies only with 'envmap'")));
            }
        }
        if let Some(c) = &d.color {
            return Ok(Background::Constant(self.colour(c, "color")?));
        }
        if let Some(e) = &d.envmap {
            let intensity = match &d.intensity {
                Some(i) => {
                    let k = self.num(i, "intensity")?;
                    if k < 0.0 {
                        return Err(self.err(i.span(), "'intensity' must be non-negative"));
                    }
                    k
                }
                None => 1.0,
            };
            let rotation_deg = match &d.rotation {
                Some(r) => self.num(r, "rotation")?,
                None => 0.0,
            };
            let up = d.up.as_ref().map(|u| *u.get_ref()).unwrap_or_default();
            let map = EnvMap::load_within(&self.dir.join(e.get_ref()), self.limits.max_bytes)
                .map_err(|m| self.err(e.span(), m))?;
            return Ok(Background::EnvMap { map: Arc::new(map), intensity, up, rotation_deg });
        }
        let s = d.sky.as_ref().unwrap();
        let up = s.up.as_ref().map(|u| *u.get_ref()).unwrap_or_default();
        let sun_dir = match &s.sun_dir {
            Some(v) => self.unit(v, "sun_dir")?,
            None => up.vector(),
        };
        let radius = match &s.sun_radius_deg {
            Some(r) => {
                let x = self.num(r, "sun_radius_deg")?;
                if !(0.0..=90.0).contains(&x) {
                    return Err(self.err(r.span(), format!("'sun_radius_deg' must be between 0 and 90, found {x}")));
                }
                x
            }
            None => 0.27,
        };
        Ok(Background::Sky(ProceduralSky {
            zenith: self.colour(&s.zenith, "zenith")?,
            horizon: self.colour(&s.horizon, "horizon")?,
            ground: self.colour(&s.ground, "ground")?,
            sun_dir,
            sun_radiance: match &s.sun_radiance {
                Some(v) => self.colour(v, "sun_radiance")?,
                None => Vec3::ZERO,
            },
            sun_cos: (radius as f64).to_radians().cos() as f32,
            up,
        }))
    }
}
