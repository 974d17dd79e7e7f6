//! Wavefront OBJ meshes with their MTL materials, read through `tobj` and
//! turned into triangles of the scene.
//!
//! `tobj` reports errors without a line number and panics on some malformed
//! input (`Kd 0.5 0.5`, a relative index that runs off the front), so the
//! text is checked here first, line by line, with messages that name the file
//! and line; `tobj` then only ever sees input it handles. MTL files are read
//! by this module (with the same care) and handed to `tobj` by name.
//!
//! MTL → [`Material`] (scenes/README.md has the same table):
//! - `Kd` → `kd` (default white), `Ks` → `ks` (default 0), `Ns` → `α`
//!   (default 1), `Ni` → `η` (default 1; 1.5 for glass).
//! - `illum 0` and `1`: no `ks`. `illum 3`: mirror, `kr = Ks`.
//!   `illum 4`, `6`, `7`: glass: `kd = 0`, `ks = Ks`, `kt = Tf` (white if
//!   absent). Any other value (or none) is `illum 2`, Phong.
//! - dissolve `d < 1` (or `Tr = 1 − d`) on a non-glass material:
//!   `kd`, `ks`, `kr` scaled by `d`, `kt = 1 − d` (white).

use super::nff::shown;
use super::{Material, SceneBuilder, SceneError};
use crate::geometry::{Shape, Triangle};
use crate::vec::{cross, dot, Vec3, V3};
use std::cell::Cell;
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
    /// `R = Rz·Ry·Rx`, row-major, in f64.
    fn matrix(&self) -> [[f64; 3]; 3] {
        let (x, y, z) = (
            (self.rotate_deg.x as f64).to_radians(),
            (self.rotate_deg.y as f64).to_radians(),
            (self.rotate_deg.z as f64).to_radians(),
        );
        let rx = [[1.0, 0.0, 0.0], [0.0, x.cos(), -x.sin()], [0.0, x.sin(), x.cos()]];
        let ry = [[y.cos(), 0.0, y.sin()], [0.0, 1.0, 0.0], [-y.sin(), 0.0, y.cos()]];
        let rz = [[z.cos(), -z.sin(), 0.0], [z.sin(), z.cos(), 0.0], [0.0, 0.0, 1.0]];
        mat_mul(&rz, &mat_mul(&ry, &rx))
    }
}

fn mat_mul(a: &[[f64; 3]; 3], b: &[[f64; 3]; 3]) -> [[f64; 3]; 3] {
    let mut m = [[0.0; 3]; 3];
    for (i, row) in m.iter_mut().enumerate() {
        for (j, v) in row.iter_mut().enumerate() {
            *v = a[i][0] * b[0][j] + a[i][1] * b[1][j] + a[i][2] * b[2][j];
        }
    }
    m
}

fn apply(m: &[[f64; 3]; 3], s: f64, t: [f64; 3], p: [f32; 3]) -> Vec3 {
    let p = [p[0] as f64 * s, p[1] as f64 * s, p[2] as f64 * s];
    let r = |i: usize| (m[i][0] * p[0] + m[i][1] * p[1] + m[i][2] * p[2] + t[i]) as f32;
    V3::new(r(0), r(1), r(2))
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
    let m = transform.matrix();
    let s = transform.scale as f64;
    let t = [transform.translate.x as f64, transform.translate.y as f64, transform.translate.z as f64];
    let place = |p: [f32; 3]| apply(&m, s, t, p);
    let checked = precheck(&text, path, read_mtl, &place)?;
    builder.sources.push(path.to_path_buf());
    builder.sources.extend(checked.mtl_files.iter().cloned());

    /* tobj, fed the MTL libraries already read, in the order it asks */
    let opts = tobj::LoadOptions { triangulate: true, single_index: true, ignore_points: true, ignore_lines: true };
    let next_lib = Cell::new(0usize);
    let (models, _) = tobj::load_obj_buf(&mut checked.obj_text.as_bytes(), &opts, |_| {
        let i = next_lib.get();
        next_lib.set(i + 1);
        // tobj's map type is its own (ahash's); build one by collecting.
        let (mats, names) = checked.libs.get(i).cloned().unwrap_or_default();
        Ok((mats, names.into_iter().collect()))
    })
    .map_err(|e| SceneError::new(path, None, format!("cannot read OBJ: {e}")))?;

    /* materials: tobj's ids index the libraries concatenated */
    let mut ids: HashMap<Option<usize>, u32> = HashMap::new();
    let mut material_index = |id: Option<usize>, b: &mut SceneBuilder| -> u32 {
        *ids.entry(id).or_insert_with(|| match (material, id) {
            (MeshMaterial::Override(m), _) => b.material(m.clone()),
            (MeshMaterial::Mtl { fallback }, None) => b.material(fallback.clone()),
            (MeshMaterial::Mtl { fallback }, Some(i)) => {
                b.material(checked.materials.get(i).cloned().unwrap_or_else(|| fallback.clone()))
            }
        })
    };

    let mut stats = MeshStats { mtl_materials: checked.materials.len(), ..MeshStats::default() };
    for model in &models {
        let mesh = &model.mesh;
        let mat = material_index(mesh.material_id, builder);
        let pos: Vec<Vec3> = mesh.positions.chunks_exact(3).map(|p| place([p[0], p[1], p[2]])).collect();
        // `precheck` refused these with their line already; kept for safety.
        if let Some(bad) = pos.iter().find(|p| !p.is_finite()) {
            return Err(SceneError::new(
                path,
                None,
                format!("vertex ({}, {}, {}) is not finite after the mesh transform", bad.x, bad.y, bad.z),
            ));
        }
        /* vertex normals, when asked for */
        let normals: Option<Vec<Vec3>> = if !smooth {
            None
        } else if !mesh.normals.is_empty() && mesh.normals.len() == mesh.positions.len() {
            Some(mesh.normals.chunks_exact(3).map(|n| apply(&m, 1.0, [0.0; 3], [n[0], n[1], n[2]])).collect())
        } else {
            let mut acc = vec![Vec3::ZERO; pos.len()];
            for f in mesh.indices.chunks_exact(3) {
                let (a, b, c) = (pos[f[0] as usize], pos[f[1] as usize], pos[f[2] as usize]);
                let n = cross(b - a, c - a); // length = twice the area
                for &i in f {
                    acc[i as usize] = acc[i as usize] + n;
                }
            }
            Some(acc)
        };
        for f in mesh.indices.chunks_exact(3) {
            let (ia, ib, ic) = (f[0] as usize, f[1] as usize, f[2] as usize);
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
    Ok(stats)
}

/* ---------- the line-by-line check ---------- */

type Lib = (Vec<tobj::Material>, HashMap<String, usize>);

/// What the check learnt: each `mtllib` line's library (names only, for
/// tobj), and all their materials, concatenated in the same order; the MTL
/// files read; and the OBJ text tobj reads, with each `v` line cut to its
/// `x y z` (the optional `w` and vertex colour are ignored, as documented:
/// tobj would divide by `w`, and refuses colours on only some vertices).
struct Checked {
    libs: Vec<Lib>,
    materials: Vec<Material>,
    mtl_files: Vec<PathBuf>,
    obj_text: String,
}

/// The rest of the line after its keyword, as tobj reads it.
fn rest_of_line(line: &str) -> &str {
    line.split_once(' ').map(|(_, r)| r.trim()).unwrap_or("")
}

/// `place` is the mesh transform: a vertex that is not finite after it is
/// refused here, with its line.
fn precheck(text: &str, path: &Path, read_mtl: bool, place: &dyn Fn([f32; 3]) -> Vec3) -> Result<Checked, SceneError> {
    let err = |line: usize, msg: String| SceneError::new(path, Some(line), msg);
    let dir = path.parent().unwrap_or(Path::new(""));
    let (mut nv, mut nvt, mut nvn) = (0usize, 0usize, 0usize);
    let mut checked =
        Checked { libs: Vec::new(), materials: Vec::new(), mtl_files: Vec::new(), obj_text: String::new() };
    checked.obj_text.reserve(text.len());
    let mut names: HashMap<String, usize> = HashMap::new();
    let mut faces = 0usize;
    for (i, line) in text.lines().enumerate() {
        let ln = i + 1;
        let mut words = line.split_whitespace();
        let Some(key) = words.next() else {
            checked.obj_text.push('\n');
            continue;
        };
        if key == "v" {
            let xyz: Vec<&str> = line.split_whitespace().skip(1).take(3).collect();
            checked.obj_text.push_str(&format!("v {}\n", xyz.join(" ")));
        } else {
            checked.obj_text.push_str(line);
            checked.obj_text.push('\n');
        }
        let args: Vec<&str> = words.collect();
        let numbers = |what: &str, args: &[&str], finite: bool| -> Result<(), SceneError> {
            for a in args {
                match a.parse::<f32>() {
                    Ok(x) if finite && !x.is_finite() => {
                        return Err(err(ln, format!("NaN or infinite value {} in '{what}'", shown(a))))
                    }
                    Ok(_) => {}
                    Err(_) => return Err(err(ln, format!("expected a number in '{what}', found {}", shown(a)))),
                }
            }
            Ok(())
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
                numbers("v", &args, true)?;
                let xyz = [0, 1, 2].map(|k| args[k].parse::<f32>().unwrap_or(f32::NAN));
                let p = place(xyz);
                if !p.is_finite() {
                    return Err(err(
                        ln,
                        format!("vertex ({}, {}, {}) is not finite after the mesh transform", p.x, p.y, p.z),
                    ));
                }
                nv += 1;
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
                numbers("vn", &args[..3], true)?;
                nvn += 1;
            }
            "f" => {
                if args.len() < 3 {
                    return Err(err(ln, format!("face needs at least 3 vertices, found {}", args.len())));
                }
                for a in &args {
                    check_face_vertex(a, nv, nvt, nvn).map_err(|m| err(ln, m))?;
                }
                faces += 1;
            }
            "l" => return Err(err(ln, "polyline elements ('l') are not supported".into())),
            "mtllib" => {
                let lib = if read_mtl {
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
                    let mut lib: Lib = (Vec::new(), HashMap::new());
                    for f in files {
                        if !f.is_file() {
                            return Err(err(ln, format!("material library '{}' not found", f.display())));
                        }
                        checked.mtl_files.push(f.clone());
                        for (mname, m) in read_mtl_file(&f)? {
                            let idx = lib.0.len();
                            lib.1.insert(mname.clone(), idx);
                            names.insert(mname.clone(), checked.materials.len());
                            lib.0.push(tobj::Material { name: mname, ..Default::default() });
                            checked.materials.push(m);
                        }
                    }
                    lib
                } else {
                    (Vec::new(), HashMap::new())
                };
                checked.libs.push(lib);
            }
            "usemtl" => {
                let name = rest_of_line(line);
                if name.is_empty() {
                    return Err(err(ln, "'usemtl' needs a material name".into()));
                }
                if read_mtl && !names.contains_key(name) {
                    return Err(err(ln, format!("unknown material {} (not in any 'mtllib' read so far)", shown(name))));
                }
            }
            _ => {}
        }
    }
    if faces == 0 {
        return Err(SceneError::new(path, None, "mesh has no faces"));
    }
    Ok(checked)
}

/// `v`, `v/vt`, `v//vn` or `v/vt/vn`, 1-based or negative (relative), in range.
fn check_face_vertex(a: &str, nv: usize, nvt: usize, nvn: usize) -> Result<(), String> {
    let parts: Vec<&str> = a.split('/').collect();
    if parts.len() > 3 {
        return Err(format!("bad face vertex {} (expected v, v/vt, v//vn or v/vt/vn)", shown(a)));
    }
    for (k, p) in parts.iter().enumerate() {
        let (what, n) = [("vertex", nv), ("texture coordinate", nvt), ("normal", nvn)][k];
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
    }
    Ok(())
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
            match a.parse::<f32>() {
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
