//! Wavefront OBJ meshes with their MTL materials, read by this module alone,
//! line by line, so that every error names the file and the line.
//!
//! Faces are fan-triangulated (`a b c d` → `a b c`, `a c d`). As in
//! `tobj`'s single-index mode (which this module replaced, bit for bit),
//! the file is cut into groups at `o`/`g` and at a `usemtl` that changes the
//! material (each when the current group has faces); within a group, each
//! distinct (position, texture coordinate, normal) index triple is one
//! vertex, and smooth normals are averaged per such vertex. A `v` line's
//! optional `w` and vertex colour are ignored (x, y, z are used as written).
//!
//! MTL → [`Material`] (scenes/README.md has the same table):
//! - `Kd` → `kd` (default white), `Ks` → `ks` (default 0), `Ns` → `α`
//!   (default 1), `Ni` → `η` (default 1; 1.5 for glass).
//! - `illum 0` and `1`: no `ks`. `illum 3`: mirror, `kr = Ks`.
//!   `illum 4`, `6`, `7`: glass: `kd = 0`, `ks = Ks`, `kt = Tf` (white if
//!   absent). Any other value (or none) is `illum 2`, Phong.
//! - dissolve `d < 1` (or `Tr = 1 − d`) on a non-glass material:
//!   `kd`, `ks`, `kr` scaled by `d`, `kt = 1 − d` (white).

use super::decimal::parse_f32;
use super::nff::shown;
use super::{Material, SceneBuilder, SceneError};
use crate::geometry::{Shape, Triangle};
use crate::math::vec::{cross, dot, Vec3, V3};
use glam::{DMat3, DVec3};
use std::collections::HashMap;
use std::path::{Path, PathBuf};

/// Placement of a mesh: `p' = R·(s·p) + t`, with `R = Rz·Ry·Rx` (degrees,
/// about the mesh's own origin: x first, then y, then z) and a uniform scale
/// `s > 0`. Normals turn by `R` only.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct MeshTransform {
    pub translate: Vec3,
    pub rotate_deg: Vec3,
    pub scale: f32,
}

impl Default for MeshTransform {
    fn default() -> Self {
        MeshTransform { translate: Vec3::ZERO, rotate_deg: Vec3::ZERO, scale: 1.0 }
    }
}

impl MeshTransform {
    /// `p ↦ R·(s·p) + t` in f64, `R = Rz·Ry·Rx` (set-up math, so glam; the
    /// products run in the order of the written-out matrices they replaced).
    pub(crate) fn placement(&self) -> Placement {
        let d = self.rotate_deg;
        let (x, y, z) = ((d.x as f64).to_radians(), (d.y as f64).to_radians(), (d.z as f64).to_radians());
        let rot = DMat3::from_rotation_z(z) * (DMat3::from_rotation_y(y) * DMat3::from_rotation_x(x));
        let t = self.translate;
        Placement { rot, scale: self.scale as f64, translate: DVec3::new(t.x as f64, t.y as f64, t.z as f64) }
    }
}

/// A [`MeshTransform`] ready to apply.
pub(crate) struct Placement {
    rot: DMat3,
    scale: f64,
    translate: DVec3,
}

impl Placement {
    /// A vertex: `R·(s·p) + t`, rounded once to f32 per coordinate.
    pub(crate) fn point(&self, p: [f32; 3]) -> Vec3 {
        to_v3(self.rot * (DVec3::from(p.map(f64::from)) * self.scale) + self.translate)
    }
    /// A normal: `R·n`.
    pub(crate) fn normal(&self, n: [f32; 3]) -> Vec3 {
        to_v3(self.rot * (DVec3::from(n.map(f64::from)) * 1.0) + DVec3::ZERO)
    }
}

fn to_v3(v: DVec3) -> Vec3 {
    V3::new(v.x as f32, v.y as f32, v.z as f32)
}

/// Where a mesh's materials come from.
#[derive(Clone, Debug)]
pub enum MeshMaterial {
    /// The MTL files the OBJ names; faces without `usemtl` get `fallback`.
    /// A missing MTL file or an unknown `usemtl` name is an error.
    Mtl { fallback: Material },
    /// One material for every face; the OBJ's MTL references are not read.
    Override(Material),
}

/// What a load added to the scene.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct MeshStats {
    pub triangles: usize,
    /// Of those, how many carry vertex normals.
    pub smooth_triangles: usize,
    /// MTL materials read (0 with [`MeshMaterial::Override`]).
    pub mtl_materials: usize,
}

/// Load `path` (an OBJ), placing it by `transform`, and push its triangles
/// (faces are fan-triangulated) into `builder`. With `smooth`, triangles get
/// vertex normals: the file's, where every vertex of the group has one, else
/// area-weighted averages of the face normals around each vertex of the
/// group; a triangle whose vertex normal would be zero stays flat.
/// Zero-area triangles are kept: they never hit.
pub fn load_mesh(
    path: &Path,
    transform: &MeshTransform,
    smooth: bool,
    material: &MeshMaterial,
    builder: &mut SceneBuilder,
) -> Result<MeshStats, SceneError> {
    if !path.is_file() {
        return Err(SceneError::new(path, None, "mesh file not found"));
    }
    let text = super::nff::read_text(path)?;
    let read_mtl = matches!(material, MeshMaterial::Mtl { .. });
    let place = transform.placement();
    let obj = parse_obj(&text, path, read_mtl, &place)?;
    builder.sources.push(path.to_path_buf());
    builder.sources.extend(obj.mtl_files.iter().cloned());

    /* materials: a group's id indexes the libraries' materials concatenated */
    let mut ids: HashMap<Option<usize>, u32> = HashMap::new();
    let mut material_index = |id: Option<usize>, b: &mut SceneBuilder| -> u32 {
        *ids.entry(id).or_insert_with(|| match (material, id) {
            (MeshMaterial::Override(m), _) => b.material(m.clone()),
            (MeshMaterial::Mtl { fallback }, None) => b.material(fallback.clone()),
            (MeshMaterial::Mtl { fallback }, Some(i)) => {
                b.material(obj.materials.get(i).cloned().unwrap_or_else(|| fallback.clone()))
            }
        })
    };

    let mut stats = MeshStats { mtl_materials: obj.materials.len(), ..MeshStats::default() };
    for group in &obj.groups {
        let mat = material_index(group.material, builder);
        let mesh = group.mesh(&obj, &place);
        let normals = if smooth { mesh.normals } else { None };
        push_triangles(&mesh.positions, normals, &mesh.indices, smooth, mat, builder, &mut stats);
    }
    Ok(stats)
}

/// A triangle's vertex index in a mesh's index list (`u32` in the PLY
/// reader, which keeps large meshes small; `usize` here).
pub(crate) trait VertexIndex: Copy {
    fn at(self) -> usize;
}
impl VertexIndex for usize {
    #[inline(always)]
    fn at(self) -> usize {
        self
    }
}
impl VertexIndex for u32 {
    #[inline(always)]
    fn at(self) -> usize {
        self as usize
    }
}

/// Push the triangles `indices` (three a triangle) over the placed vertices
/// `pos` with material `mat`. With `smooth`, triangles get vertex normals:
/// `file_normals` (already turned by the mesh's rotation) when given, else
/// area-weighted averages of the face normals around each vertex; a
/// triangle whose vertex normal would be zero or not finite stays flat.
/// Shared by the OBJ and PLY readers, so a mesh gives the same triangles in
/// either format.
pub(crate) fn push_triangles<I: VertexIndex>(
    pos: &[Vec3],
    file_normals: Option<Vec<Vec3>>,
    indices: &[I],
    smooth: bool,
    mat: u32,
    builder: &mut SceneBuilder,
    stats: &mut MeshStats,
) {
    let normals: Option<Vec<Vec3>> = if !smooth {
        None
    } else if file_normals.is_some() {
        file_normals
    } else {
        let mut acc = vec![Vec3::ZERO; pos.len()];
        for f in indices.chunks_exact(3) {
            let (a, b, c) = (pos[f[0].at()], pos[f[1].at()], pos[f[2].at()]);
            let n = cross(b - a, c - a); // length = twice the area
            for &i in f {
                acc[i.at()] = acc[i.at()] + n;
            }
        }
        Some(acc)
    };
    for f in indices.chunks_exact(3) {
        let (ia, ib, ic) = (f[0].at(), f[1].at(), f[2].at());
        let vn = normals.as_ref().and_then(|n| {
            let tri = [n[ia], n[ib], n[ic]];
            let usable = |v: &Vec3| v.is_finite() && dot(*v, *v) > 0.0;
            tri.iter().all(usable).then_some(tri)
        });
        if vn.is_some() {
            stats.smooth_triangles += 1;
        }
        builder.push(Shape::Triangle(Triangle::new(pos[ia], pos[ib], pos[ic], vn)), mat);
        stats.triangles += 1;
    }
}

/* ---------- the OBJ text ---------- */

/// One corner of a face: 0-based indices of its position, texture
/// coordinate and normal (relative indices resolved).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
struct Corner {
    v: usize,
    vt: Option<usize>,
    vn: Option<usize>,
}

/// The faces between two cuts (`o`, `g`, a `usemtl` that changes the
/// material), and the material they were given.
struct Group {
    material: Option<usize>,
    /// Triangles, three corners each (polygons already fanned).
    corners: Vec<Corner>,
}

/// A group's triangles over its own vertices: one per distinct corner, in
/// order of first use.
struct GroupMesh {
    positions: Vec<Vec3>,
    /// The file's normals, turned by the transform, when every vertex has one.
    normals: Option<Vec<Vec3>>,
    indices: Vec<usize>,
}

impl Group {
    fn mesh(&self, obj: &Obj, place: &Placement) -> GroupMesh {
        let mut index: HashMap<Corner, usize> = HashMap::new();
        let mut corners: Vec<Corner> = Vec::new();
        let indices = self
            .corners
            .iter()
            .map(|c| {
                *index.entry(*c).or_insert_with(|| {
                    corners.push(*c);
                    corners.len() - 1
                })
            })
            .collect();
        let positions = corners.iter().map(|c| obj.positions[c.v]).collect();
        let normals = (!obj.normals.is_empty() && corners.iter().all(|c| c.vn.is_some()))
            .then(|| corners.iter().map(|c| place.normal(obj.normals[c.vn.expect("checked")])).collect());
        GroupMesh { positions, normals, indices }
    }
}

/// What the OBJ file holds: the positions (placed by the mesh transform),
/// the normals as written, the groups; the MTL materials of its `mtllib`
/// lines, concatenated in order, and the MTL files read.
struct Obj {
    positions: Vec<Vec3>,
    normals: Vec<[f32; 3]>,
    groups: Vec<Group>,
    materials: Vec<Material>,
    mtl_files: Vec<PathBuf>,
}

/// The rest of the line after its keyword (`mtllib`, `usemtl`): file and
/// material names may contain spaces.
fn rest_of_line(line: &str) -> &str {
    line.split_once(' ').map(|(_, r)| r.trim()).unwrap_or("")
}

/// Parses and checks the OBJ text, line by line: every error names its line.
/// `place` is the mesh transform: a vertex that is not finite after it is
/// refused here. The MTL libraries are read when `read_mtl` (otherwise
/// `usemtl` names are not looked up and do not cut groups).
fn parse_obj(text: &str, path: &Path, read_mtl: bool, place: &Placement) -> Result<Obj, SceneError> {
    let err = |line: usize, msg: String| SceneError::new(path, Some(line), msg);
    let dir = path.parent().unwrap_or(Path::new(""));
    let mut obj = Obj {
        positions: Vec::new(),
        normals: Vec::new(),
        groups: Vec::new(),
        materials: Vec::new(),
        mtl_files: Vec::new(),
    };
    let mut nvt = 0usize;
    // Material name → index into `obj.materials` (a later library's wins).
    let mut names: HashMap<String, usize> = HashMap::new();
    let mut current = Group { material: None, corners: Vec::new() };
    let mut faces = 0usize;
    for (i, line) in text.lines().enumerate() {
        let ln = i + 1;
        let mut words = line.split_whitespace();
        let Some(key) = words.next() else { continue };
        let args: Vec<&str> = words.collect();
        let numbers = |what: &str, args: &[&str], finite: bool| -> Result<Vec<f32>, SceneError> {
            args.iter()
                .map(|a| match parse_f32(a) {
                    Ok(x) if finite && !x.is_finite() => {
                        Err(err(ln, format!("NaN or infinite value {} in '{what}'", shown(a))))
                    }
                    Ok(x) => Ok(x),
                    Err(_) => Err(err(ln, format!("expected a number in '{what}', found {}", shown(a)))),
                })
                .collect()
        };
        match key {
            "v" => {
                // x y z, then nothing, a weight w or an r g b colour (both ignored)
                if args.len() < 3 || args.len() == 5 || args.len() > 6 {
                    return Err(err(
                        ln,
                        format!("'v' needs 3 numbers (or 4 with w, 6 with a colour), found {}", args.len()),
                    ));
                }
                let x = numbers("v", &args, true)?;
                let p = place.point([x[0], x[1], x[2]]);
                if !p.is_finite() {
                    return Err(err(
                        ln,
                        format!("vertex ({}, {}, {}) is not finite after the mesh transform", p.x, p.y, p.z),
                    ));
                }
                obj.positions.push(p);
            }
            "vt" => {
                if args.len() < 2 {
                    return Err(err(ln, format!("'vt' needs at least 2 numbers, found {}", args.len())));
                }
                numbers("vt", &args[..2], false)?;
                nvt += 1;
            }
            "vn" => {
                if args.len() < 3 {
                    return Err(err(ln, format!("'vn' needs 3 numbers, found {}", args.len())));
                }
                let n = numbers("vn", &args[..3], true)?;
                obj.normals.push([n[0], n[1], n[2]]);
            }
            "f" => {
                if args.len() < 3 {
                    return Err(err(ln, format!("face needs at least 3 vertices, found {}", args.len())));
                }
                let counts = (obj.positions.len(), nvt, obj.normals.len());
                let c: Vec<Corner> =
                    args.iter().map(|a| face_corner(a, counts).map_err(|m| err(ln, m))).collect::<Result<_, _>>()?;
                for k in 1..c.len() - 1 {
                    current.corners.extend([c[0], c[k], c[k + 1]]);
                }
                faces += 1;
            }
            "l" => return Err(err(ln, "polyline elements ('l') are not supported".into())),
            "o" | "g" if !current.corners.is_empty() => {
                let material = current.material;
                obj.groups.push(std::mem::replace(&mut current, Group { material, corners: Vec::new() }));
            }
            "mtllib" if read_mtl => {
                let name = rest_of_line(line);
                if name.is_empty() {
                    return Err(err(ln, "'mtllib' needs a file name".into()));
                }
                /* one file, or several separated by spaces */
                let files: Vec<PathBuf> = if dir.join(name).is_file() {
                    vec![dir.join(name)]
                } else {
                    name.split_whitespace().map(|n| dir.join(n)).collect()
                };
                for f in files {
                    if !f.is_file() {
                        return Err(err(ln, format!("material library '{}' not found", f.display())));
                    }
                    obj.mtl_files.push(f.clone());
                    for (mname, m) in read_mtl_file(&f)? {
                        names.insert(mname, obj.materials.len());
                        obj.materials.push(m);
                    }
                }
            }
            "usemtl" => {
                let name = rest_of_line(line);
                if name.is_empty() {
                    return Err(err(ln, "'usemtl' needs a material name".into()));
                }
                if read_mtl {
                    let Some(&id) = names.get(name) else {
                        return Err(err(
                            ln,
                            format!("unknown material {} (not in any 'mtllib' read so far)", shown(name)),
                        ));
                    };
                    if current.material != Some(id) && !current.corners.is_empty() {
                        obj.groups.push(std::mem::replace(&mut current, Group { material: None, corners: Vec::new() }));
                    }
                    current.material = Some(id);
                }
            }
            _ => {}
        }
    }
    if faces == 0 {
        return Err(SceneError::new(path, None, "mesh has no faces"));
    }
    obj.groups.push(current);
    Ok(obj)
}

/// `v`, `v/vt`, `v//vn` or `v/vt/vn`, 1-based or negative (relative to the
/// `counts` = (positions, texture coordinates, normals) defined so far), in
/// range; as 0-based indices.
fn face_corner(a: &str, counts: (usize, usize, usize)) -> Result<Corner, String> {
    let parts: Vec<&str> = a.split('/').collect();
    if parts.len() > 3 {
        return Err(format!("bad face vertex {} (expected v, v/vt, v//vn or v/vt/vn)", shown(a)));
    }
    let mut idx = [None; 3];
    for (k, p) in parts.iter().enumerate() {
        let (what, n) = [("vertex", counts.0), ("texture coordinate", counts.1), ("normal", counts.2)][k];
        if p.is_empty() {
            if k == 0 {
                return Err(format!("face vertex {} has no position index", shown(a)));
            }
            continue;
        }
        let x: i64 = p.parse().map_err(|_| format!("bad face vertex {} (indices must be whole numbers)", shown(a)))?;
        let ok = if x > 0 { x as u64 <= n as u64 } else { x < 0 && x.unsigned_abs() <= n as u64 };
        if !ok {
            return Err(format!("face {what} index {x} out of range ({n} defined so far)"));
        }
        idx[k] = Some(if x > 0 { x as usize - 1 } else { n - x.unsigned_abs() as usize });
    }
    Ok(Corner { v: idx[0].expect("checked above"), vt: idx[1], vn: idx[2] })
}

/* ---------- MTL ---------- */

#[derive(Default)]
struct Mtl {
    kd: Option<Vec3>,
    ks: Option<Vec3>,
    tf: Option<Vec3>,
    ns: Option<f32>,
    ni: Option<f32>,
    d: Option<f32>,
    tr: Option<f32>,
    illum: Option<u32>,
}

impl Mtl {
    fn material(&self) -> Material {
        let ks = self.ks.unwrap_or(Vec3::ZERO);
        let mut m = Material {
            kd: self.kd.unwrap_or(Vec3::ONE),
            ks,
            shininess: self.ns.unwrap_or(1.0),
            ior: self.ni.unwrap_or(1.0),
            ..Material::default()
        };
        match self.illum.unwrap_or(2) {
            0 | 1 => m.ks = Vec3::ZERO,
            3 => m.kr = ks,
            4 | 6 | 7 => {
                m.kd = Vec3::ZERO;
                m.kt = self.tf.unwrap_or(Vec3::ONE);
                m.ior = self.ni.unwrap_or(1.5);
                return m;
            }
            _ => {}
        }
        let d = self.d.or(self.tr.map(|t| 1.0 - t)).unwrap_or(1.0);
        if d < 1.0 {
            m.kd = m.kd.scale(d);
            m.ks = m.ks.scale(d);
            m.kr = m.kr.scale(d);
            m.kt = V3::new(1.0 - d, 1.0 - d, 1.0 - d);
        }
        m
    }
}

/// Read an MTL file: its materials in order, with line-accurate errors.
fn read_mtl_file(path: &Path) -> Result<Vec<(String, Material)>, SceneError> {
    let text = super::nff::read_text(path)?;
    let err = |line: usize, msg: String| SceneError::new(path, Some(line), msg);
    // Each material with the line of its `newmtl`, for the final check.
    let mut out: Vec<(String, Mtl, usize)> = Vec::new();
    for (i, line) in text.lines().enumerate() {
        let ln = i + 1;
        let mut words = line.split_whitespace();
        let Some(key) = words.next() else { continue };
        let args: Vec<&str> = words.collect();
        if key == "newmtl" {
            let name = line.trim()[6..].trim();
            if name.is_empty() {
                return Err(err(ln, "'newmtl' needs a material name".into()));
            }
            out.push((name.to_string(), Mtl::default(), ln));
            continue;
        }
        if !["Kd", "Ks", "Tf", "Ns", "Ni", "d", "Tr", "illum"].contains(&key) {
            continue; // Ka, Ke, maps and the rest play no part here
        }
        let Some((_, cur, _)) = out.last_mut() else {
            return Err(err(ln, format!("'{key}' before any 'newmtl'")));
        };
        let num = |a: &str| -> Result<f32, SceneError> {
            match parse_f32(a) {
                Ok(x) if x.is_finite() => Ok(x),
                Ok(_) => Err(err(ln, format!("NaN or infinite value {} in '{key}'", shown(a)))),
                Err(_) => Err(err(ln, format!("expected a number in '{key}', found {}", shown(a)))),
            }
        };
        match key {
            "Kd" | "Ks" | "Tf" => {
                let c = match args.len() {
                    1 => {
                        let x = num(args[0])?;
                        V3::new(x, x, x)
                    }
                    3 => V3::new(num(args[0])?, num(args[1])?, num(args[2])?),
                    n => return Err(err(ln, format!("'{key}' needs 1 or 3 numbers, found {n}"))),
                };
                if c.x < 0.0 || c.y < 0.0 || c.z < 0.0 {
                    return Err(err(ln, format!("'{key}' must be non-negative")));
                }
                match key {
                    "Kd" => cur.kd = Some(c),
                    "Ks" => cur.ks = Some(c),
                    _ => cur.tf = Some(c),
                }
            }
            "illum" => {
                let v = match args.as_slice() {
                    [a] => a.parse::<u32>().ok().filter(|&v| v <= 10),
                    _ => None,
                };
                cur.illum = Some(v.ok_or_else(|| err(ln, "'illum' needs one whole number from 0 to 10".into()))?);
            }
            _ => {
                // `d -halo 0.5`: the halo form reads as plain dissolve
                let args: Vec<&str> = args.into_iter().filter(|a| *a != "-halo").collect();
                if args.len() != 1 {
                    return Err(err(ln, format!("'{key}' needs 1 number, found {}", args.len())));
                }
                let x = num(args[0])?;
                match key {
                    "Ns" if x < 0.0 => return Err(err(ln, "'Ns' must be non-negative".into())),
                    "Ns" => cur.ns = Some(x),
                    "Ni" if x <= 0.0 => return Err(err(ln, "'Ni' (index of refraction) must be positive".into())),
                    "Ni" => cur.ni = Some(x),
                    _ if !(0.0..=1.0).contains(&x) => {
                        return Err(err(ln, format!("'{key}' must be between 0 and 1, found {x}")))
                    }
                    "d" => cur.d = Some(x),
                    _ => cur.tr = Some(x),
                }
            }
        }
    }
    // The checks NFF and TOML apply too (reflectances at most 1, ...).
    out.into_iter()
        .map(|(name, mtl, ln)| {
            let m = mtl.material();
            m.validate().map_err(|msg| err(ln, format!("material {}: {msg}", shown(&name))))?;
            Ok((name, m))
        })
        .collect()
}
