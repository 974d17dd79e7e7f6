//! PLY meshes (Greg Turk's polygon file format, the format of the Stanford
//! scans): ASCII, binary little endian and binary big endian, gzipped or not
//! (told by the gzip magic bytes, whatever the name says).
//!
//! Read: `element vertex` with scalar `x`, `y`, `z` (any numeric type) and,
//! when all three are there, `nx`, `ny`, `nz` (used with `smooth`); and
//! `element face` with a list `vertex_indices` (or `vertex_index`) of integer
//! indices, fan-triangulated as OBJ faces are. Every other element and
//! property is read past and ignored. The triangles are made by the OBJ
//! reader's code (`obj::push_triangles`), so a mesh gives the same
//! triangles in either format.
//!
//! Written here rather than with a PLY crate: the maintained ones report
//! neither line nor byte offset for every error, and build a map per
//! element. Bad input is refused with one line naming the file and the
//! line (ASCII) or byte offset (binary, of the decompressed data for a
//! gzipped file). Nothing is allocated on the file's word: every declared
//! count is checked against the bytes that follow the header (each element
//! takes at least one byte a property in binary, two in ASCII) and the
//! memory limit before anything is reserved, and a gzipped file is
//! decompressed to at most [`MAX_GZIP_RATIO`] times its size (plus 1 MiB),
//! never past the memory limit or [`MAX_TEXT_FILE_BYTES`] (a gzip bomb is
//! refused once it passes the bound, not read to its end).

use super::decimal::parse_f32;
use super::nff::shown;
use super::obj::{push_triangles, MeshMaterial, MeshStats, MeshTransform};
use super::{SceneBuilder, SceneError, MAX_TEXT_FILE_BYTES};
use crate::math::vec::Vec3;
use std::io::Read;
use std::path::Path;

/// The most a gzipped PLY may grow when decompressed, as a multiple of its
/// size (meshes compress 3–5 times; deflate at most 1032 times).
pub const MAX_GZIP_RATIO: u64 = 128;

/// The longest header read, in bytes.
const MAX_HEADER_BYTES: usize = 1 << 20;

/// What a triangle costs in the scene (its shape, material index, BVH
/// share) besides its three indices here: the bound used against the
/// memory limit.
const TRIANGLE_BYTES: u64 = 160 + 12;

/// Whether `path` names a PLY file: `.ply` or `.ply.gz`, any case.
pub fn is_ply(path: &Path) -> bool {
    let name = path.file_name().map(|n| n.to_string_lossy().to_ascii_lowercase()).unwrap_or_default();
    name.ends_with(".ply") || name.ends_with(".ply.gz")
}

/// Load the PLY mesh `path`, placed by `transform`, into `builder`, within
/// `max_bytes` of memory; see the module docs. PLY has no materials: every
/// face gets the override, or the fallback.
pub fn load_mesh(
    path: &Path,
    transform: &MeshTransform,
    smooth: bool,
    material: &MeshMaterial,
    max_bytes: u64,
    builder: &mut SceneBuilder,
) -> Result<MeshStats, SceneError> {
    let (bytes, gzipped) = read_bytes(path, max_bytes)?;
    let mesh = parse(&bytes, gzipped, path, transform, max_bytes)?;
    builder.sources.push(path.to_path_buf());
    let mat = match material {
        MeshMaterial::Override(m) => builder.material(m.clone()),
        MeshMaterial::Mtl { fallback } => builder.material(fallback.clone()),
    };
    let mut stats = MeshStats::default();
    let normals = if smooth { mesh.normals } else { None };
    push_triangles(&mesh.positions, normals, &mesh.indices, smooth, mat, builder, &mut stats);
    Ok(stats)
}

/// The file's bytes, decompressed when they start with the gzip magic.
fn read_bytes(path: &Path, max_bytes: u64) -> Result<(Vec<u8>, bool), SceneError> {
    let fail = |msg: String| SceneError::new(path, None, msg);
    let raw = super::nff::read_file(path)?;
    if !raw.starts_with(&[0x1f, 0x8b]) {
        return Ok((raw, false));
    }
    let cap = (raw.len() as u64)
        .saturating_mul(MAX_GZIP_RATIO)
        .saturating_add(1 << 20)
        .min(MAX_TEXT_FILE_BYTES)
        .min(max_bytes);
    let mut out = Vec::new();
    flate2::read::MultiGzDecoder::new(raw.as_slice())
        .take(cap + 1)
        .read_to_end(&mut out)
        .map_err(|e| fail(format!("cannot decompress (gzip): {e}")))?;
    if out.len() as u64 > cap {
        return Err(fail(format!(
            "decompresses to more than {} MiB ({}x its {} bytes, or the memory limit): refused as a gzip bomb",
            cap >> 20,
            MAX_GZIP_RATIO,
            raw.len()
        )));
    }
    Ok((out, true))
}

/* ---------- the header ---------- */

#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum Encoding {
    Ascii,
    Little,
    Big,
}

#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum Ty {
    I8,
    U8,
    I16,
    U16,
    I32,
    U32,
    F32,
    F64,
}

impl Ty {
    fn parse(s: &str) -> Option<Ty> {
        Some(match s {
            "char" | "int8" => Ty::I8,
            "uchar" | "uint8" => Ty::U8,
            "short" | "int16" => Ty::I16,
            "ushort" | "uint16" => Ty::U16,
            "int" | "int32" => Ty::I32,
            "uint" | "uint32" => Ty::U32,
            "float" | "float32" => Ty::F32,
            "double" | "float64" => Ty::F64,
            _ => return None,
        })
    }
    fn size(self) -> usize {
        match self {
            Ty::I8 | Ty::U8 => 1,
            Ty::I16 | Ty::U16 => 2,
            Ty::I32 | Ty::U32 | Ty::F32 => 4,
            Ty::F64 => 8,
        }
    }
    fn is_int(self) -> bool {
        !matches!(self, Ty::F32 | Ty::F64)
    }
    /// The range of an integer type.
    fn range(self) -> (i64, i64) {
        match self {
            Ty::I8 => (i8::MIN as i64, i8::MAX as i64),
            Ty::U8 => (0, u8::MAX as i64),
            Ty::I16 => (i16::MIN as i64, i16::MAX as i64),
            Ty::U16 => (0, u16::MAX as i64),
            Ty::I32 => (i32::MIN as i64, i32::MAX as i64),
            _ => (0, u32::MAX as i64),
        }
    }
}

#[derive(Clone, Debug)]
enum Prop {
    Scalar(Ty),
    List { count: Ty, item: Ty },
}

#[derive(Clone, Debug)]
struct Element {
    name: String,
    count: u64,
    props: Vec<(String, Prop)>,
    /// The header line that declares it.
    line: usize,
}

impl Element {
    fn scalar(&self, name: &str) -> Option<usize> {
        self.props.iter().position(|(n, p)| n == name && matches!(p, Prop::Scalar(_)))
    }
    /// The fewest bytes one element can take: one value a property in
    /// binary (a list: its count), a value and a separator in ASCII.
    fn min_bytes(&self, enc: Encoding) -> u64 {
        self.props
            .iter()
            .map(|(_, p)| match (enc, p) {
                (Encoding::Ascii, _) => 2,
                (_, Prop::Scalar(t)) | (_, Prop::List { count: t, .. }) => t.size() as u64,
            })
            .sum::<u64>()
            .max(1)
    }
}

struct Header {
    encoding: Encoding,
    elements: Vec<Element>,
    /// Where the body starts, and the number of header lines.
    body: usize,
    lines: usize,
}

fn parse_header(bytes: &[u8], path: &Path) -> Result<Header, SceneError> {
    let err = |line: usize, msg: String| SceneError::new(path, Some(line), msg);
    if !bytes.starts_with(b"ply") {
        return Err(err(1, "not a PLY file (it must start with 'ply')".into()));
    }
    let end = bytes.len().min(MAX_HEADER_BYTES);
    let mut pos = 0usize;
    let mut ln = 0usize;
    let mut encoding = None;
    let mut elements: Vec<Element> = Vec::new();
    loop {
        let Some(nl) = bytes[pos..end].iter().position(|&b| b == b'\n') else {
            return Err(err(
                ln + 1,
                if end < bytes.len() {
                    format!("no 'end_header' in the first {} KiB", MAX_HEADER_BYTES >> 10)
                } else {
                    "the header ends without 'end_header' (truncated file?)".into()
                },
            ));
        };
        ln += 1;
        let raw = &bytes[pos..pos + nl];
        pos += nl + 1;
        let line = std::str::from_utf8(raw).map_err(|_| err(ln, "the header is not ASCII text".into()))?;
        let words: Vec<&str> = line.split_whitespace().collect();
        match words.as_slice() {
            ["ply"] if ln == 1 => {}
            _ if ln == 1 => return Err(err(1, "not a PLY file (it must start with 'ply')".into())),
            ["format", f, v] => {
                if encoding.is_some() {
                    return Err(err(ln, "a second 'format' line".into()));
                }
                encoding = Some(match *f {
                    "ascii" => Encoding::Ascii,
                    "binary_little_endian" => Encoding::Little,
                    "binary_big_endian" => Encoding::Big,
                    _ => {
                        return Err(err(
                            ln,
                            format!("unknown format {} (ascii, binary_little_endian or binary_big_endian)", shown(f)),
                        ))
                    }
                });
                if *v != "1.0" {
                    return Err(err(ln, format!("PLY version {} (this reader knows 1.0)", shown(v))));
                }
            }
            ["comment", ..] | ["obj_info", ..] | [] => {}
            ["element", name, count] => {
                let count: u64 = count
                    .parse()
                    .map_err(|_| err(ln, format!("element count {} is not a whole number", shown(count))))?;
                elements.push(Element { name: name.to_string(), count, props: Vec::new(), line: ln });
            }
            ["property", rest @ ..] => {
                let Some(el) = elements.last_mut() else {
                    return Err(err(ln, "'property' before any 'element'".into()));
                };
                let ty = |s: &str| Ty::parse(s).ok_or_else(|| err(ln, format!("unknown property type {}", shown(s))));
                let (name, prop) = match rest {
                    ["list", c, i, name] => {
                        let (count, item) = (ty(c)?, ty(i)?);
                        if !count.is_int() {
                            return Err(err(
                                ln,
                                format!("a list's count type must be an integer type, not {}", shown(c)),
                            ));
                        }
                        (name, Prop::List { count, item })
                    }
                    [t, name] => (name, Prop::Scalar(ty(t)?)),
                    _ => {
                        return Err(err(
                            ln,
                            "expected 'property TYPE NAME' or 'property list COUNT_TYPE TYPE NAME'".into(),
                        ))
                    }
                };
                el.props.push((name.to_string(), prop));
            }
            ["end_header"] => break,
            [w, ..] => return Err(err(ln, format!("unknown header line starting {}", shown(w)))),
        }
    }
    let encoding = encoding.ok_or_else(|| err(2, "no 'format' line".into()))?;
    Ok(Header { encoding, elements, body: pos, lines: ln })
}

/* ---------- the body ---------- */

/// A value as read: integers exactly, floats in their own width.
#[derive(Clone, Copy, Debug)]
enum Value {
    Int(i64),
    F32(f32),
    F64(f64),
}

impl Value {
    fn to_f32(self) -> f32 {
        match self {
            Value::Int(i) => i as f32,
            Value::F32(x) => x,
            Value::F64(x) => x as f32,
        }
    }
}

/// Reads values in order, from ASCII lines or binary bytes; knows where it
/// is, for messages.
struct Body<'a> {
    path: &'a Path,
    bytes: &'a [u8],
    pos: usize,
    encoding: Encoding,
    gzipped: bool,
    /// ASCII: the current line's number and its words not yet read.
    line: usize,
    words: std::vec::IntoIter<&'a [u8]>,
}

impl<'a> Body<'a> {
    fn err(&self, msg: impl Into<String>) -> SceneError {
        match self.encoding {
            Encoding::Ascii => SceneError::new(self.path, Some(self.line), msg),
            _ => {
                let of = if self.gzipped { " of the decompressed data" } else { "" };
                SceneError::new(self.path, None, format!("byte offset {}{of}: {}", self.pos, msg.into()))
            }
        }
    }

    /// ASCII: move to the next line that is not blank (one element a line).
    fn begin(&mut self, what: &str) -> Result<(), SceneError> {
        if self.encoding != Encoding::Ascii {
            return Ok(());
        }
        loop {
            if self.pos >= self.bytes.len() {
                self.line += 1;
                return Err(
                    self.err(format!("the file ends before {what} (truncated, or the header's count is too large)"))
                );
            }
            let nl = self.bytes[self.pos..].iter().position(|&b| b == b'\n').map_or(self.bytes.len(), |i| self.pos + i);
            let line = &self.bytes[self.pos..nl];
            self.pos = nl + 1;
            self.line += 1;
            let words: Vec<&'a [u8]> = line.split(|b| b.is_ascii_whitespace()).filter(|w| !w.is_empty()).collect();
            if !words.is_empty() {
                self.words = words.into_iter();
                return Ok(());
            }
        }
    }

    /// ASCII: the line must hold nothing more.
    fn end(&mut self, what: &str) -> Result<(), SceneError> {
        let left = self.words.len();
        if left > 0 {
            return Err(self.err(format!("{left} value(s) after {what}: the line holds more than the header declares")));
        }
        Ok(())
    }

    fn value(&mut self, ty: Ty, what: &str) -> Result<Value, SceneError> {
        if self.encoding == Encoding::Ascii {
            let Some(w) = self.words.next() else {
                return Err(self.err(format!("{what} is missing: the line ends early")));
            };
            let s = std::str::from_utf8(w).unwrap_or("\u{fffd}");
            return if ty.is_int() {
                let (lo, hi) = ty.range();
                match s.parse::<i64>() {
                    Ok(i) if (lo..=hi).contains(&i) => Ok(Value::Int(i)),
                    _ => Err(self.err(format!("{what}: expected an integer from {lo} to {hi}, found {}", shown(s)))),
                }
            } else if ty == Ty::F32 {
                parse_f32(s)
                    .map(Value::F32)
                    .map_err(|_| self.err(format!("{what}: expected a number, found {}", shown(s))))
            } else {
                s.parse::<f64>()
                    .map(Value::F64)
                    .map_err(|_| self.err(format!("{what}: expected a number, found {}", shown(s))))
            };
        }
        let n = ty.size();
        if self.bytes.len() - self.pos < n {
            return Err(self.err(format!(
                "the file ends inside {what} ({} of its {n} bytes there): truncated",
                self.bytes.len() - self.pos
            )));
        }
        let b = &self.bytes[self.pos..self.pos + n];
        let mut a = [0u8; 8];
        a[..n].copy_from_slice(b);
        if self.encoding == Encoding::Big {
            a[..n].reverse();
        }
        self.pos += n;
        Ok(match ty {
            Ty::I8 => Value::Int(a[0] as i8 as i64),
            Ty::U8 => Value::Int(a[0] as i64),
            Ty::I16 => Value::Int(i16::from_le_bytes([a[0], a[1]]) as i64),
            Ty::U16 => Value::Int(u16::from_le_bytes([a[0], a[1]]) as i64),
            Ty::I32 => Value::Int(i32::from_le_bytes([a[0], a[1], a[2], a[3]]) as i64),
            Ty::U32 => Value::Int(u32::from_le_bytes([a[0], a[1], a[2], a[3]]) as i64),
            Ty::F32 => Value::F32(f32::from_le_bytes([a[0], a[1], a[2], a[3]])),
            Ty::F64 => Value::F64(f64::from_le_bytes(a)),
        })
    }

    /// The position of a value about to be read, for messages.
    fn mark(&self) -> (usize, usize) {
        (self.pos, self.line)
    }

    fn err_at(&self, at: (usize, usize), msg: String) -> SceneError {
        match self.encoding {
            Encoding::Ascii => SceneError::new(self.path, Some(at.1), msg),
            _ => {
                let of = if self.gzipped { " of the decompressed data" } else { "" };
                SceneError::new(self.path, None, format!("byte offset {}{of}: {msg}", at.0))
            }
        }
    }
}

/// A mesh as read: placed vertices, the file's normals (turned) if any,
/// three indices a triangle.
struct PlyMesh {
    positions: Vec<Vec3>,
    normals: Option<Vec<Vec3>>,
    indices: Vec<u32>,
}

fn parse(
    bytes: &[u8],
    gzipped: bool,
    path: &Path,
    transform: &MeshTransform,
    max_bytes: u64,
) -> Result<PlyMesh, SceneError> {
    let place = transform.placement();
    let h = parse_header(bytes, path)?;
    let err = |line: usize, msg: String| SceneError::new(path, Some(line), msg);

    /* which elements and properties are read */
    let vi = h.elements.iter().position(|e| e.name == "vertex");
    let fi = h.elements.iter().position(|e| e.name == "face");
    let (Some(vi), Some(fi)) = (vi, fi) else {
        return Err(err(h.lines, "a PLY mesh needs an 'element vertex' and an 'element face'".into()));
    };
    let (ve, fe) = (&h.elements[vi], &h.elements[fi]);
    let xyz = ["x", "y", "z"].map(|n| ve.scalar(n));
    let [Some(px), Some(py), Some(pz)] = xyz else {
        return Err(err(ve.line, "'element vertex' needs scalar properties x, y and z".into()));
    };
    let nxyz = match ["nx", "ny", "nz"].map(|n| ve.scalar(n)) {
        [Some(a), Some(b), Some(c)] => Some([a, b, c]),
        _ => None,
    };
    let Some(fl) = fe
        .props
        .iter()
        .position(|(n, p)| (n == "vertex_indices" || n == "vertex_index") && matches!(p, Prop::List { .. }))
    else {
        return Err(err(fe.line, "'element face' needs a list property vertex_indices".into()));
    };
    if let (_, Prop::List { item, .. }) = &fe.props[fl] {
        if !item.is_int() {
            return Err(err(fe.line, "face vertex indices must be of an integer type".into()));
        }
    }

    /* declared counts against the bytes there and the memory limit */
    let body_len = (bytes.len() - h.body) as u64;
    let mut least = 0u64;
    for e in &h.elements {
        least = least.saturating_add(e.count.saturating_mul(e.min_bytes(h.encoding)));
        // (+1: the last line may lack its newline)
        if least > body_len + 1 {
            return Err(err(
                e.line,
                format!(
                    "element '{}' declares {} elements, more than the {body_len} bytes after the header can hold (truncated file, or a bad count)",
                    e.name, e.count
                ),
            ));
        }
    }
    let vertex_bytes = ve.count.saturating_mul(if nxyz.is_some() { 24 } else { 12 });
    if vertex_bytes > max_bytes {
        return Err(err(
            ve.line,
            format!("{} vertices need more than the memory limit ({} MiB)", ve.count, max_bytes >> 20),
        ));
    }
    if ve.count > u32::MAX as u64 {
        return Err(err(ve.line, format!("{} vertices: at most {} can be indexed", ve.count, u32::MAX)));
    }

    let mut b =
        Body { path, bytes, pos: h.body, encoding: h.encoding, gzipped, line: h.lines, words: Vec::new().into_iter() };
    let mut positions = Vec::with_capacity(ve.count as usize);
    let mut normals = nxyz.map(|_| Vec::with_capacity(ve.count as usize));
    let mut indices: Vec<u32> = Vec::new();
    let mut face = Vec::new();
    for (ei, e) in h.elements.iter().enumerate() {
        for k in 0..e.count {
            let what = format!("{} {k}", e.name);
            b.begin(&what)?;
            let at = b.mark();
            let mut vals = [0f32; 6];
            for (pi, (pname, prop)) in e.props.iter().enumerate() {
                let pwhat = || format!("property '{pname}' of {what}");
                match prop {
                    Prop::Scalar(t) => {
                        let v = b.value(*t, &pwhat())?;
                        if ei == vi {
                            let slot = [px, py, pz].iter().chain(nxyz.iter().flatten()).position(|&i| i == pi);
                            if let Some(s) = slot {
                                vals[s] = v.to_f32();
                            }
                        }
                    }
                    Prop::List { count, item } => {
                        let n = match b.value(*count, &format!("the length of {}", pwhat()))? {
                            Value::Int(n) if n >= 0 => n as u64,
                            _ => return Err(b.err(format!("the length of {} is negative", pwhat()))),
                        };
                        let is_face = ei == fi && pi == fl;
                        if is_face && n < 3 {
                            return Err(b.err(format!("{what} has {n} vertices; a face needs at least 3")));
                        }
                        face.clear();
                        for j in 0..n {
                            let at = b.mark();
                            let v = b.value(*item, &format!("index {j} of {}", pwhat()))?;
                            if is_face {
                                match v {
                                    Value::Int(i) if (0..ve.count as i64).contains(&i) => face.push(i as u32),
                                    Value::Int(i) => {
                                        return Err(b.err_at(
                                            at,
                                            format!(
                                                "{what}: vertex index {i} out of range (the file declares {} vertices)",
                                                ve.count
                                            ),
                                        ))
                                    }
                                    _ => unreachable!("indices are of an integer type"),
                                }
                            }
                        }
                        if is_face {
                            let tris = indices.len() as u64 / 3 + n - 2;
                            if vertex_bytes.saturating_add(tris.saturating_mul(TRIANGLE_BYTES)) > max_bytes {
                                return Err(b.err(format!(
                                    "{what}: the mesh's {tris} triangles so far need more than the memory limit ({} MiB)",
                                    max_bytes >> 20
                                )));
                            }
                            for j in 1..face.len() - 1 {
                                indices.extend([face[0], face[j], face[j + 1]]);
                            }
                        }
                    }
                }
            }
            b.end(&what)?;
            if ei == vi {
                let p = [vals[0], vals[1], vals[2]];
                if !p.iter().all(|x| x.is_finite()) {
                    return Err(b.err_at(at, format!("{what} ({}, {}, {}) is not finite", p[0], p[1], p[2])));
                }
                let placed = place.point(p);
                if !placed.is_finite() {
                    return Err(b.err_at(
                        at,
                        format!(
                            "{what} ({}, {}, {}) is not finite after the mesh transform",
                            placed.x, placed.y, placed.z
                        ),
                    ));
                }
                positions.push(placed);
                if let Some(ns) = &mut normals {
                    ns.push(place.normal([vals[3], vals[4], vals[5]]));
                }
            }
        }
    }
    /* nothing after the last element */
    let rest = &bytes[b.pos.min(bytes.len())..];
    let trailing = match h.encoding {
        Encoding::Ascii => rest.iter().any(|c| !c.is_ascii_whitespace()),
        _ => !rest.is_empty(),
    };
    if trailing {
        let first = rest.iter().position(|c| !c.is_ascii_whitespace()).unwrap_or(0);
        b.line += 1 + rest[..first].iter().filter(|&&c| c == b'\n').count();
        return Err(b.err(format!("{} bytes after the last element: the header's counts are too small", rest.len())));
    }
    if indices.is_empty() {
        return Err(SceneError::new(path, None, "mesh has no faces"));
    }
    Ok(PlyMesh { positions, normals, indices })
}
