//! Eric Haines' Neutral File Format (NFF), mapped onto the scene model as
//! WHITTED.md §9 says. The file is read by tokens, not lines (SPD writes a
//! cone on one line, other tools on several); `#` starts a comment that runs
//! to the end of its line. Every error names the file, the line and the
//! problem, e.g. `scenes/a.nff:12: 's' needs 4 numbers`.
//!
//! | entity | tokens | becomes |
//! |---|---|---|
//! | `v` | `from x y z`, `at x y z`, `up x y z`, `angle a`, `hither h`, `resolution w h` | the camera; `tan(fov/2) = tan(angle/2)·h/(h−1)` |
//! | `b r g b` | | constant background |
//! | `l x y z [r g b]` | | light without fall-off; no colour: grey `√n/(2n)` |
//! | `f r g b Kd Ks Shine T ior` | | the material of what follows |
//! | `s x y z r` | | sphere |
//! | `p n` + `n` vertices | | triangle (`n = 3`) or polygon (`n > 3`) |
//! | `pp n` + `n` × (vertex, normal) | | smooth triangle, or a fan of them |
//! | `c` `bx by bz r0` `ax ay az r1` | | open cone or cylinder |

use super::decimal::{parse_f32, short_decimal_prefix};
use super::{Background, Falloff, Light, Material, Scene, SceneBuilder, SceneError, MAX_TEXT_FILE_BYTES};
use crate::geometry::{Cone, Polygon, Shape, Sphere, Triangle};
use crate::math::vec::{cross, dot, Vec3, V3};
use std::path::Path;

/// The most lights a scene may hold (NFF or TOML): each costs a shadow ray
/// per hit, so more than this is a mistake, not a scene.
pub const MAX_LIGHTS: usize = 65_536;

/// The largest image side a scene may ask for.
pub const MAX_RESOLUTION: u32 = 65_536;

/// Read and parse an NFF file.
pub fn load(path: &Path) -> Result<Scene, SceneError> {
    let text = read_text(path)?;
    let mut scene = parse(&text, path)?;
    scene.sources.push(path.to_path_buf());
    Ok(scene)
}

/// Read a scene, mesh or material file as UTF-8 text, with a one-line error
/// naming it. Only a regular file is read (a symlink to `/dev/zero` or a
/// FIFO would never end), and at most [`MAX_TEXT_FILE_BYTES`] of it. A UTF-8
/// byte-order mark at the start is dropped.
pub(crate) fn read_text(path: &Path) -> Result<String, SceneError> {
    let bytes = read_file(path)?;
    let mut text = String::from_utf8(bytes).map_err(|e| {
        let line = 1 + e.as_bytes()[..e.utf8_error().valid_up_to()].iter().filter(|&&b| b == b'\n').count();
        SceneError::new(path, Some(line), "not valid UTF-8 text")
    })?;
    if text.starts_with(BOM) {
        text.drain(..BOM.len_utf8());
    }
    Ok(text)
}

/// The bytes of a scene, mesh or material file, read as [`read_text`] says.
pub(crate) fn read_file(path: &Path) -> Result<Vec<u8>, SceneError> {
    use std::io::Read;
    let fail = |msg: String| SceneError::new(path, None, msg);
    let meta = std::fs::metadata(path).map_err(|e| fail(format!("cannot read file: {e}")))?;
    if meta.is_dir() {
        return Err(fail("is a directory, not a file".into()));
    }
    if !meta.is_file() {
        return Err(fail("is not a regular file (a device, FIFO or socket cannot be read as a scene)".into()));
    }
    let too_big = || fail(format!("file is larger than {} MiB; that is not a scene", MAX_TEXT_FILE_BYTES >> 20));
    if meta.len() > MAX_TEXT_FILE_BYTES {
        return Err(too_big());
    }
    let file = std::fs::File::open(path).map_err(|e| fail(format!("cannot read file: {e}")))?;
    let mut bytes = Vec::with_capacity(meta.len() as usize);
    // One byte past the bound tells a file that grew while read.
    file.take(MAX_TEXT_FILE_BYTES + 1).read_to_end(&mut bytes).map_err(|e| fail(format!("cannot read file: {e}")))?;
    if bytes.len() as u64 > MAX_TEXT_FILE_BYTES {
        return Err(too_big());
    }
    Ok(bytes)
}

/// The UTF-8 byte-order mark some editors put at the start of a text file.
const BOM: char = '\u{feff}';

/// A token from the input as an error message shows it: quoted, control and
/// other invisible characters escaped, and cut after 40 characters, so a
/// 50 MB token or a NUL byte cannot make a 50 MB or binary message.
pub(crate) fn shown(token: &str) -> String {
    const MAX_CHARS: usize = 40;
    let mut out = String::from("'");
    for (i, c) in token.chars().enumerate() {
        if i == MAX_CHARS {
            out.push_str(&format!("…' ({} bytes)", token.len()));
            return out;
        }
        if c.is_control() || c == BOM || c == '\'' || c == '\\' {
            out.extend(c.escape_default());
        } else {
            out.push(c);
        }
    }
    out.push('\'');
    out
}

/// Parse NFF text; `path` names the scene and its messages.
pub fn parse(text: &str, path: &Path) -> Result<Scene, SceneError> {
    let text = text.strip_prefix(BOM).unwrap_or(text);
    Parser { lex: Lexer::new(text), path, last_line: 1 }.run()
}

/* ---------- tokens ---------- */

/// Whitespace-separated tokens with their 1-based line; `#` to end of line
/// is a comment, wherever it starts.
/// Byte classes of the lexer: ASCII whitespace (what `is_ascii_whitespace`
/// accepts) ends a token and is skipped, `#` ends a token and starts a comment.
const SPACE: u8 = 1;
const HASH: u8 = 2;
const CLASS: [u8; 256] = {
    let mut t = [0u8; 256];
    let mut c = 0;
    while c < 256 {
        if (c as u8).is_ascii_whitespace() {
            t[c] = SPACE;
        }
        c += 1;
    }
    t[b'#' as usize] = HASH;
    t
};

struct Lexer<'a> {
    text: &'a str,
    pos: usize,
    line: usize,
    peeked: Option<Option<(&'a str, usize)>>,
}

impl<'a> Lexer<'a> {
    fn new(text: &'a str) -> Self {
        Lexer { text, pos: 0, line: 1, peeked: None }
    }

    /// Skip whitespace and comments, counting lines.
    #[inline(always)]
    fn skip_space(&mut self) {
        let b = self.text.as_bytes();
        loop {
            while let Some(&c) = b.get(self.pos).filter(|&&c| CLASS[c as usize] & SPACE != 0) {
                self.line += usize::from(c == b'\n');
                self.pos += 1;
            }
            if b.get(self.pos) == Some(&b'#') {
                self.pos += b[self.pos..].iter().position(|&c| c == b'\n').unwrap_or(b.len() - self.pos);
                continue;
            }
            break;
        }
    }

    /// The length of the token at `pos`: up to whitespace or a comment.
    #[inline(always)]
    fn token_len(&self) -> usize {
        let b = &self.text.as_bytes()[self.pos..];
        b.iter().position(|&c| CLASS[c as usize] != 0).unwrap_or(b.len())
    }

    fn scan(&mut self) -> Option<(&'a str, usize)> {
        self.skip_space();
        if self.pos >= self.text.len() {
            return None;
        }
        let start = self.pos;
        self.pos += self.token_len();
        Some((&self.text[start..self.pos], self.line))
    }

    /// The next token, consumed, with its line, when it is a short decimal
    /// (`scene::decimal`'s fast path; most of a scene file's tokens); else
    /// nothing but whitespace and comments is consumed.
    #[inline]
    fn short_number(&mut self) -> Option<(f32, usize)> {
        if self.peeked.is_some() {
            return None;
        }
        self.skip_space();
        let (x, len) = short_decimal_prefix(&self.text.as_bytes()[self.pos..], |c| CLASS[c as usize] != 0)?;
        self.pos += len;
        Some((x, self.line))
    }

    fn next(&mut self) -> Option<(&'a str, usize)> {
        match self.peeked.take() {
            Some(t) => t,
            None => self.scan(),
        }
    }

    fn peek(&mut self) -> Option<(&'a str, usize)> {
        if self.peeked.is_none() {
            self.peeked = Some(self.scan());
        }
        self.peeked.unwrap()
    }
}

/// The entity names of NFF, and the keywords of its `v` block.
const ENTITIES: [&str; 8] = ["v", "b", "l", "f", "s", "p", "pp", "c"];
const VIEW_KEYS: [&str; 6] = ["from", "at", "up", "angle", "hither", "resolution"];

fn is_keyword(t: &str) -> bool {
    ENTITIES.contains(&t) || VIEW_KEYS.contains(&t)
}

/* ---------- the parser ---------- */

/// A light as read, before the colourless ones get Haines' grey.
struct RawLight {
    position: Vec3,
    color: Option<Vec3>,
}

struct View {
    from: Vec3,
    at: Vec3,
    up: Vec3,
    angle: f32,
    resolution: (u32, u32),
    line: usize,
}

struct Parser<'a, 'p> {
    lex: Lexer<'a>,
    path: &'p Path,
    /// The line of the last token consumed, for errors about what is missing.
    last_line: usize,
}

type R<T> = Result<T, SceneError>;

impl<'a, 'p> Parser<'a, 'p> {
    fn err(&self, line: usize, msg: impl Into<String>) -> SceneError {
        SceneError::new(self.path, Some(line), msg)
    }

    fn take(&mut self) -> Option<(&'a str, usize)> {
        let t = self.lex.next();
        if let Some((_, l)) = t {
            self.last_line = l;
        }
        t
    }

    /// One number of entity `what`; `need` describes the whole entity for the
    /// message when the number is missing.
    fn number(&mut self, what: &str, need: &dyn Fn() -> String) -> R<f32> {
        if let Some((x, line)) = self.lex.short_number() {
            self.last_line = line;
            return Ok(x);
        }
        match self.lex.peek() {
            None => Err(self.err(self.last_line, format!("unexpected end of file in '{what}' ({})", need()))),
            Some((t, line)) => match parse_f32(t) {
                Ok(x) => {
                    self.take();
                    if x.is_finite() {
                        Ok(x)
                    } else {
                        Err(self.err(line, format!("NaN or infinite value {} in '{what}'", shown(t))))
                    }
                }
                Err(_) if is_keyword(t) => {
                    Err(self.err(self.last_line, format!("{}, but {} comes first", need(), shown(t))))
                }
                Err(_) => Err(self.err(line, format!("expected a number in '{what}', found {}", shown(t)))),
            },
        }
    }

    fn vec3(&mut self, what: &str, need: &dyn Fn() -> String) -> R<Vec3> {
        let x = self.number(what, need)?;
        let y = self.number(what, need)?;
        let z = self.number(what, need)?;
        Ok(V3::new(x, y, z))
    }

    /// A non-negative whole number (a vertex count or a resolution).
    fn count(&mut self, what: &str, need: &dyn Fn() -> String) -> R<(u64, usize)> {
        match self.lex.peek() {
            None => Err(self.err(self.last_line, format!("unexpected end of file in '{what}' ({})", need()))),
            Some((t, line)) => {
                if let Ok(n) = t.parse::<u64>() {
                    self.take();
                    return Ok((n, line));
                }
                if is_keyword(t) {
                    return Err(self.err(self.last_line, format!("{}, but {} comes first", need(), shown(t))));
                }
                let msg = match t.parse::<f64>() {
                    Ok(x) if !x.is_finite() => format!("NaN or infinite value {} in '{what}'", shown(t)),
                    Ok(_) => format!("'{what}' needs a whole non-negative number, found {}", shown(t)),
                    Err(_) => format!("expected a number in '{what}', found {}", shown(t)),
                };
                Err(self.err(line, msg))
            }
        }
    }

    fn run(mut self) -> R<Scene> {
        let mut b = SceneBuilder::new(self.path.display().to_string());
        let mut view: Option<View> = None;
        let mut lights: Vec<RawLight> = Vec::new();
        let mut background = Vec3::ZERO;
        // The current material, added to the scene when a primitive first uses it.
        let mut cur = Material::default();
        let mut mat: Option<u32> = None;

        while let Some((tok, line)) = self.take() {
            match tok {
                "v" => {
                    if let Some(v) = &view {
                        return Err(
                            self.err(line, format!("a second 'v' camera block (the first is on line {})", v.line))
                        );
                    }
                    view = Some(self.view(line)?);
                }
                "b" => {
                    let c = self.vec3("b", &|| "'b' needs 3 numbers".into())?;
                    background = self.colour(c, line, "background colour")?;
                }
                "l" => {
                    let position = self.vec3("l", &|| "'l' needs 3 numbers (or 6, with a colour)".into())?;
                    let has_colour = matches!(self.lex.peek(), Some((t, _)) if parse_f32(t).is_ok());
                    let color = if has_colour {
                        let c = self.vec3("l", &|| "'l' needs 3 numbers (or 6, with a colour)".into())?;
                        Some(self.colour(c, line, "light colour")?)
                    } else {
                        None
                    };
                    if lights.len() == MAX_LIGHTS {
                        return Err(self.err(line, format!("light count exceeds {MAX_LIGHTS}")));
                    }
                    lights.push(RawLight { position, color });
                }
                "f" => {
                    let need = &|| "'f' needs 8 numbers (r g b Kd Ks Shine T ior)".to_string();
                    let mut v = [0f32; 8];
                    for x in v.iter_mut() {
                        *x = self.number("f", need)?;
                    }
                    let [r, g, bl, kd, ks, shine, t, ior] = v;
                    if r < 0.0 || g < 0.0 || bl < 0.0 || kd < 0.0 || ks < 0.0 || t < 0.0 {
                        return Err(self.err(line, "'f' colours and coefficients must be non-negative"));
                    }
                    if shine < 0.0 {
                        return Err(self.err(line, "'f' Phong exponent (Shine) must be non-negative"));
                    }
                    if t > 0.0 && ior <= 0.0 {
                        return Err(self.err(line, "'f' index of refraction must be positive when T > 0"));
                    }
                    mat = None;
                    cur = Material {
                        kd: V3::new(kd * r, kd * g, kd * bl),
                        ks: V3::new(ks, ks, ks),
                        shininess: shine,
                        kr: V3::new(ks, ks, ks),
                        kt: V3::new(t, t, t),
                        ior: if t > 0.0 { ior } else { 1.0 },
                        ..Material::default()
                    };
                    // kd = Kd·(r, g, b), ks = kr = Ks, kt = T: each at most 1.
                    cur.validate().map_err(|m| self.err(line, format!("'f' material: {m}")))?;
                }
                "s" => {
                    let need = &|| "'s' needs 4 numbers".to_string();
                    let c = self.vec3("s", need)?;
                    let r = self.number("s", need)?;
                    if r <= 0.0 {
                        return Err(self.err(line, format!("sphere radius must be positive, found {r}")));
                    }
                    put(&mut b, &cur, &mut mat, Shape::Sphere(Sphere::new(c, r)));
                }
                "p" | "pp" => {
                    let smooth = tok == "pp";
                    let what = if smooth { "pp" } else { "p" };
                    let (n, _) = self.count(what, &|| format!("'{what}' needs a vertex count"))?;
                    if n < 3 {
                        return Err(self.err(line, format!("polygon needs at least 3 vertices, found {n}")));
                    }
                    let per = if smooth { 6 } else { 3 };
                    /* never trust the count for the allocation */
                    let mut verts = Vec::with_capacity(n.min(1024) as usize);
                    let mut normals = Vec::with_capacity(if smooth { n.min(1024) as usize } else { 0 });
                    for i in 0..n {
                        let need = &|| format!("'{what}' needs {n} vertices of {per} numbers, {i} read");
                        verts.push(self.vec3(what, need)?);
                        if smooth {
                            normals.push(self.vec3(what, need)?);
                        }
                    }
                    if smooth {
                        for i in 1..verts.len() - 1 {
                            let t = Triangle::new(
                                verts[0],
                                verts[i],
                                verts[i + 1],
                                Some([normals[0], normals[i], normals[i + 1]]),
                            );
                            put(&mut b, &cur, &mut mat, Shape::Triangle(t));
                        }
                    } else if verts.len() == 3 {
                        let t = Triangle::new(verts[0], verts[1], verts[2], None);
                        put(&mut b, &cur, &mut mat, Shape::Triangle(t));
                    } else {
                        put(&mut b, &cur, &mut mat, Shape::Polygon(Polygon::new(verts)));
                    }
                }
                "c" => {
                    let need = &|| "'c' needs 8 numbers (base x y z r, apex x y z r)".to_string();
                    let base = self.vec3("c", need)?;
                    let r0 = self.number("c", need)?;
                    let apex = self.vec3("c", need)?;
                    let r1 = self.number("c", need)?;
                    let cone = check_cone(base, r0, apex, r1).map_err(|m| self.err(line, m))?;
                    put(&mut b, &cur, &mut mat, Shape::Cone(cone));
                }
                t if t.parse::<f64>().is_ok() => {
                    return Err(self.err(
                        line,
                        format!("unexpected number {} (too many numbers for the entity before it?)", shown(t)),
                    ));
                }
                t if VIEW_KEYS.contains(&t) => {
                    return Err(self.err(line, format!("'{t}' outside a 'v' camera block")));
                }
                t => return Err(self.err(line, format!("unknown entity {}", shown(t)))),
            }
        }

        /* camera */
        let v = view.ok_or_else(|| SceneError::new(self.path, None, "no 'v' camera block"))?;
        let (w, h) = v.resolution;
        // NFF's angle spans the centres of the top and bottom pixel rows.
        let half = (v.angle as f64).to_radians() * 0.5;
        let t = half.tan() * h as f64 / (h as f64 - 1.0);
        b.camera.from = v.from;
        b.camera.at = v.at;
        b.camera.up = v.up;
        b.camera.fov_deg = (2.0 * t.atan()).to_degrees() as f32;
        b.width = w;
        b.height = h;

        /* lights: Haines' grey for the colourless ones */
        let n = lights.len();
        let grey = if n > 0 { ((n as f64).sqrt() / (2.0 * n as f64)) as f32 } else { 0.0 };
        let grey = V3::new(grey, grey, grey);
        if lights.iter().any(|l| l.color.is_none()) {
            b.ambient = grey;
        }
        b.lights = lights
            .into_iter()
            .map(|l| Light { position: l.position, color: l.color.unwrap_or(grey), falloff: Falloff::None })
            .collect();
        b.background = Background::Constant(background);
        Ok(b.build())
    }

    fn colour(&self, c: Vec3, line: usize, what: &str) -> R<Vec3> {
        if c.x < 0.0 || c.y < 0.0 || c.z < 0.0 {
            return Err(self.err(line, format!("{what} must be non-negative")));
        }
        Ok(c)
    }

    /// The `v` block: its keywords in any order, each once; `hither` may be left out.
    fn view(&mut self, line: usize) -> R<View> {
        let (mut from, mut at, mut up, mut angle, mut hither, mut res) = (None, None, None, None, None, None);
        while let Some((key, kline)) = self.lex.peek() {
            if !VIEW_KEYS.contains(&key) {
                break;
            }
            self.take();
            let dup = match key {
                "from" => from.replace(self.vec3("from", &|| "'from' needs 3 numbers".into())?).is_some(),
                "at" => at.replace(self.vec3("at", &|| "'at' needs 3 numbers".into())?).is_some(),
                "up" => up.replace(self.vec3("up", &|| "'up' needs 3 numbers".into())?).is_some(),
                "angle" => {
                    let a = self.number("angle", &|| "'angle' needs 1 number".into())?;
                    if !(a > 0.0 && a < 180.0) {
                        return Err(self.err(kline, format!("angle must be between 0 and 180 degrees, found {a}")));
                    }
                    angle.replace(a).is_some()
                }
                "hither" => hither.replace(self.number("hither", &|| "'hither' needs 1 number".into())?).is_some(),
                _ => {
                    let need = &|| "'resolution' needs 2 whole numbers".to_string();
                    let (w, _) = self.count("resolution", need)?;
                    let (h, _) = self.count("resolution", need)?;
                    if w < 2 || h < 2 {
                        return Err(
                            self.err(kline, format!("resolution must be at least 2 in each direction, found {w} {h}"))
                        );
                    }
                    if w > MAX_RESOLUTION as u64 || h > MAX_RESOLUTION as u64 {
                        return Err(
                            self.err(kline, format!("resolution must be at most {MAX_RESOLUTION}, found {w} {h}"))
                        );
                    }
                    res.replace((w as u32, h as u32)).is_some()
                }
            };
            if dup {
                return Err(self.err(kline, format!("'{key}' given twice in the 'v' block")));
            }
        }
        let missing = [
            ("from", from.is_none()),
            ("at", at.is_none()),
            ("up", up.is_none()),
            ("angle", angle.is_none()),
            ("resolution", res.is_none()),
        ];
        if let Some((k, _)) = missing.iter().find(|(_, m)| *m) {
            return Err(self.err(line, format!("'v' camera block lacks '{k}'")));
        }
        let (from, at, up) = (from.unwrap(), at.unwrap(), up.unwrap());
        check_camera(from, at, up).map_err(|m| self.err(line, m))?;
        Ok(View { from, at, up, angle: angle.unwrap(), resolution: res.unwrap(), line })
    }
}

/// Push a primitive with the current material, adding that material on first use.
fn put(b: &mut SceneBuilder, cur: &Material, mat: &mut Option<u32>, shape: Shape) {
    let m = *mat.get_or_insert_with(|| b.material(cur.clone()));
    b.push(shape, m);
}

/// The camera's frame must exist: `from ≠ at`, `up` not along the view.
pub(crate) fn check_camera(from: Vec3, at: Vec3, up: Vec3) -> Result<(), String> {
    let w = at - from;
    if !w.is_nonzero() {
        return Err("camera 'from' equals 'at'".into());
    }
    if !up.is_nonzero() {
        return Err("camera 'up' is the zero vector".into());
    }
    let c = cross(w, up);
    // Parallel (or nearly: the cross product vanishes against the lengths).
    let scale = dot(w, w).sqrt() * dot(up, up).sqrt();
    let apart = dot(c, c).sqrt() > 1e-7 * scale; // false for NaN too
    if !apart {
        return Err("camera 'up' is parallel to the view direction".into());
    }
    Ok(())
}

/// The checks `Cone::new` relies on: radii ≥ 0, not both 0, `base ≠ apex`.
pub(crate) fn check_cone(base: Vec3, r0: f32, apex: Vec3, r1: f32) -> Result<Cone, String> {
    if r0 < 0.0 || r1 < 0.0 {
        return Err(format!("cone radii must be non-negative, found {r0} and {r1}"));
    }
    if r0 == 0.0 && r1 == 0.0 {
        return Err("cone radii are both zero".into());
    }
    let a = apex - base;
    let long = dot(a, a) > 0.0;
    if !long {
        return Err("degenerate cone (base equals apex)".into());
    }
    let c = Cone::new(base, r0, apex, r1);
    if !(c.height > 0.0 && c.height.is_finite() && c.axis.is_finite()) {
        return Err("degenerate cone (base and apex too close or too far)".into());
    }
    Ok(c)
}
