//! One frame from its crops: `wavetrace render --crop` writes, beside each
//! `.pfm` or `.exr` crop, a sidecar `CROP.json` ([`CropInfo`]) with the crop
//! window, the full frame's size and a hash of everything that fixes the
//! frame's pixels ([`frame_hash`]); [`assemble`] checks that a set of crops
//! tiles one frame exactly (no gap, no overlap, one frame) and pastes them.
//!
//! Every pixel of a crop is computed exactly as in the full render (the
//! camera and the sample pattern use full-frame pixel coordinates), so the
//! assembled `.pfm`/`.exr` holds the full render's bits.
//!
//! The hash covers: the wavetrace version, the bytes of every file the scene
//! was read from (scene, meshes, material libraries, environment maps, in
//! load order), and the options that change pixels: full width and height,
//! samples per pixel, depth cap and seed. The engine, thread count, tile
//! size, traversal and acceleration structure are left out: they never
//! change a pixel (the golden and equivalence tests check it).

use crate::frame::film::Image;
use crate::frame::options::{Crop, RenderOptions};
use crate::io::{self as output, OutputError};
use crate::Scene;
use serde::{Deserialize, Serialize};
use std::io::Read;
use std::path::{Path, PathBuf};

/// The version of the sidecar's layout.
pub const SIDECAR_VERSION: u32 = 1;

/// The largest sidecar read (it is a few hundred bytes).
const MAX_SIDECAR_BYTES: u64 = 64 << 10;

/// What a crop's sidecar records.
#[derive(Clone, Debug, PartialEq, Eq, Serialize, Deserialize)]
pub struct CropInfo {
    /// [`SIDECAR_VERSION`].
    pub wavetrace_crop: u32,
    pub full_width: u32,
    pub full_height: u32,
    /// `[x0, y0, x1, y1]`, full-frame pixels, `x1`, `y1` exclusive.
    pub crop: [u32; 4],
    /// [`frame_hash`] of the render, 16 hex digits.
    pub frame_hash: String,
    /// The scene file as given (for messages only; the hash decides).
    pub scene: String,
}

impl CropInfo {
    /// The record of a render of `scene` (from `scene_path`) with `opts`,
    /// which must have a crop.
    pub fn of_render(scene: &Scene, scene_path: &Path, opts: &RenderOptions) -> Result<CropInfo, String> {
        let c = opts.window();
        Ok(CropInfo {
            wavetrace_crop: SIDECAR_VERSION,
            full_width: opts.width,
            full_height: opts.height,
            crop: [c.x0, c.y0, c.x1, c.y1],
            frame_hash: frame_hash(scene, opts)?,
            scene: scene_path.display().to_string(),
        })
    }

    pub fn window(&self) -> Crop {
        let [x0, y0, x1, y1] = self.crop;
        Crop { x0, y0, x1, y1 }
    }
}

/// 64-bit FNV-1a: a fingerprint (not a defence against forgery) that is the
/// same on every platform.
struct Fnv(u64);

impl Fnv {
    fn new() -> Self {
        Fnv(0xcbf2_9ce4_8422_2325)
    }
    fn write(&mut self, bytes: &[u8]) {
        for &b in bytes {
            self.0 ^= b as u64;
            self.0 = self.0.wrapping_mul(0x100_0000_01b3);
        }
    }
    /// A length-prefixed field, so that two fields cannot run into each other.
    fn field(&mut self, bytes: &[u8]) {
        self.write(&(bytes.len() as u64).to_le_bytes());
        self.write(bytes);
    }
}

/// The hash of what fixes the frame's pixels (see the module docs), as 16
/// hex digits. Reads the scene's source files again, streamed.
pub fn frame_hash(scene: &Scene, opts: &RenderOptions) -> Result<String, String> {
    let mut h = Fnv::new();
    h.field(env!("CARGO_PKG_VERSION").as_bytes());
    for src in &scene.sources {
        let mut f = std::fs::File::open(src).map_err(|e| format!("cannot read {} to hash it: {e}", src.display()))?;
        let len = f.metadata().map(|m| m.len()).unwrap_or(0);
        h.write(&len.to_le_bytes());
        let mut buf = vec![0u8; 1 << 16];
        loop {
            let n = f.read(&mut buf).map_err(|e| format!("cannot read {} to hash it: {e}", src.display()))?;
            if n == 0 {
                break;
            }
            h.write(&buf[..n]);
        }
    }
    for v in [opts.width as u64, opts.height as u64, opts.spp as u64, opts.max_depth as u64, opts.seed] {
        h.write(&v.to_le_bytes());
    }
    Ok(format!("{:016x}", h.0))
}

/// Where the sidecar of `image` lives: `IMAGE.json` (`out.pfm.json`).
pub fn sidecar_path(image: &Path) -> PathBuf {
    let mut s = image.as_os_str().to_owned();
    s.push(".json");
    PathBuf::from(s)
}

/// Write `info` beside `image`, atomically (and removed with the command's
/// other outputs if the command fails).
pub fn write_sidecar(image: &Path, info: &CropInfo) -> Result<(), OutputError> {
    let text = serde_json::to_string_pretty(info).expect("a CropInfo serialises");
    output::write_bytes_atomic(&sidecar_path(image), format!("{text}\n").as_bytes())
}

/// Read and check the sidecar of `image`.
pub fn read_sidecar(image: &Path) -> Result<CropInfo, String> {
    let path = sidecar_path(image);
    let fail = |m: String| format!("{}: {m}", path.display());
    let meta = std::fs::metadata(&path).map_err(|e| {
        fail(format!(
            "cannot read the crop record of {} ({e}); only images written by `wavetrace render --crop` can be assembled",
            image.display()
        ))
    })?;
    if !meta.is_file() || meta.len() > MAX_SIDECAR_BYTES {
        return Err(fail(format!("not a crop record (a regular file of at most {MAX_SIDECAR_BYTES} bytes)")));
    }
    let text = std::fs::read_to_string(&path).map_err(|e| fail(format!("cannot read: {e}")))?;
    let info: CropInfo = serde_json::from_str(&text).map_err(|e| fail(format!("not a crop record: {e}")))?;
    if info.wavetrace_crop != SIDECAR_VERSION {
        return Err(fail(format!(
            "crop record version {} (this wavetrace reads {SIDECAR_VERSION})",
            info.wavetrace_crop
        )));
    }
    let c = info.window();
    if c.x0 >= c.x1 || c.y0 >= c.y1 || c.x1 > info.full_width || c.y1 > info.full_height {
        return Err(fail(format!(
            "crop {},{},{},{} is empty or outside the {}x{} frame",
            c.x0, c.y0, c.x1, c.y1, info.full_width, info.full_height
        )));
    }
    Ok(info)
}

fn area(c: &Crop) -> u64 {
    (c.x1 - c.x0) as u64 * (c.y1 - c.y0) as u64
}

fn overlap(a: &Crop, b: &Crop) -> bool {
    a.x0 < b.x1 && b.x0 < a.x1 && a.y0 < b.y1 && b.y0 < a.y1
}

fn shown(c: &Crop) -> String {
    format!("{},{},{},{}", c.x0, c.y0, c.x1, c.y1)
}

/// Check that the crops (`(image, record)`) are of one frame and tile it
/// exactly; the full frame's size.
pub fn check_tiling(crops: &[(PathBuf, CropInfo)]) -> Result<(u32, u32), String> {
    let Some((first_path, first)) = crops.first() else {
        return Err("assemble needs at least one crop".into());
    };
    for (p, c) in &crops[1..] {
        if (c.full_width, c.full_height) != (first.full_width, first.full_height) {
            return Err(format!(
                "{} is a crop of a {}x{} frame, {} of a {}x{} frame: they are not of one frame",
                p.display(),
                c.full_width,
                c.full_height,
                first_path.display(),
                first.full_width,
                first.full_height
            ));
        }
        if c.frame_hash != first.frame_hash {
            return Err(format!(
                "{} and {} are crops of different scenes or options (frame hash {} vs {}): render every crop from the same scene files with the same --width, --height, --spp, --max-depth and --seed",
                p.display(),
                first_path.display(),
                c.frame_hash,
                first.frame_hash
            ));
        }
    }
    for (i, (pa, a)) in crops.iter().enumerate() {
        for (pb, b) in &crops[..i] {
            if overlap(&a.window(), &b.window()) {
                return Err(format!(
                    "{} (crop {}) and {} (crop {}) overlap",
                    pa.display(),
                    shown(&a.window()),
                    pb.display(),
                    shown(&b.window())
                ));
            }
        }
    }
    let (w, h) = (first.full_width, first.full_height);
    let covered: u64 = crops.iter().map(|(_, c)| area(&c.window())).sum();
    if covered != w as u64 * h as u64 {
        let at = first_uncovered(crops, w, h).map(|(x, y)| format!(", e.g. pixel ({x}, {y})")).unwrap_or_default();
        return Err(format!(
            "the crops leave a gap: they cover {covered} of the {w}x{h} frame's {} pixels{at}",
            w as u64 * h as u64
        ));
    }
    Ok((w, h))
}

/// A pixel no crop covers, when the crops are few enough to search: the
/// top-left corner of an uncovered region lies at `x ∈ {0} ∪ {x1}` and
/// `y ∈ {0} ∪ {y1}` of the crops.
fn first_uncovered(crops: &[(PathBuf, CropInfo)], w: u32, h: u32) -> Option<(u32, u32)> {
    if crops.len() > 256 {
        return None;
    }
    let mut xs: Vec<u32> = std::iter::once(0).chain(crops.iter().map(|(_, c)| c.crop[2])).filter(|&x| x < w).collect();
    let mut ys: Vec<u32> = std::iter::once(0).chain(crops.iter().map(|(_, c)| c.crop[3])).filter(|&y| y < h).collect();
    xs.sort_unstable();
    ys.sort_unstable();
    let inside = |x: u32, y: u32, c: &Crop| c.x0 <= x && x < c.x1 && c.y0 <= y && y < c.y1;
    ys.iter()
        .flat_map(|&y| xs.iter().map(move |&x| (x, y)))
        .find(|&(x, y)| !crops.iter().any(|(_, c)| inside(x, y, &c.window())))
}

/// Read one crop's pixels, checking its size against its record before
/// decoding anything large.
fn read_crop(path: &Path, info: &CropInfo) -> Result<Image, String> {
    let c = info.window();
    let (w, h) = (c.x1 - c.x0, c.y1 - c.y0);
    let meta = std::fs::metadata(path).map_err(|e| format!("{}: cannot read: {e}", path.display()))?;
    match output::format_for(path).map_err(|_| format!("{}: a crop must be a .pfm or .exr file", path.display()))? {
        output::Format::Pfm => {
            // "PF\nW H\n-1.0\n" and 12 bytes a pixel: a larger file is not this crop.
            if meta.len() > area(&c) * 12 + 64 {
                return Err(format!(
                    "{}: {} bytes is too large for its crop {} ({w}x{h} pixels)",
                    path.display(),
                    meta.len(),
                    shown(&c)
                ));
            }
        }
        output::Format::Exr => {
            let m = exr::meta::MetaData::read_from_file(path, false)
                .map_err(|e| format!("{}: EXR decoding failed: {e}", path.display()))?;
            let size = m
                .headers
                .first()
                .map(|hd| hd.layer_size)
                .ok_or_else(|| format!("{}: EXR has no layer", path.display()))?;
            if (size.width() as u64, size.height() as u64) != (w as u64, h as u64) {
                return Err(format!(
                    "{}: the image is {}x{} but its crop {} is {w}x{h}",
                    path.display(),
                    size.width(),
                    size.height(),
                    shown(&c)
                ));
            }
        }
        output::Format::Png => {
            return Err(format!("{}: a crop must be a .pfm or .exr file (PNG is 8-bit)", path.display()))
        }
    }
    let img = output::read_image(path).map_err(|e| e.to_string())?;
    if (img.width, img.height) != (w, h) {
        return Err(format!(
            "{}: the image is {}x{} but its crop {} is {w}x{h}",
            path.display(),
            img.width,
            img.height,
            shown(&c)
        ));
    }
    Ok(img)
}

/// The full frame from its crops (each with its sidecar), refusing crops
/// that do not tile one frame exactly, and a frame of more than `max_bytes`
/// (its pixels and one crop's, held at once).
pub fn assemble(crops: &[PathBuf], max_bytes: u64) -> Result<Image, String> {
    let infos = crops.iter().map(|p| read_sidecar(p).map(|i| (p.clone(), i))).collect::<Result<Vec<_>, _>>()?;
    let (w, h) = check_tiling(&infos)?;
    let largest = infos.iter().map(|(_, i)| area(&i.window())).max().unwrap_or(0);
    let need = (w as u64 * h as u64 + largest).saturating_mul(12);
    if need > max_bytes {
        return Err(format!(
            "assembling the {w}x{h} frame needs about {} MiB but only {} MiB are allowed",
            need >> 20,
            max_bytes >> 20
        ));
    }
    let mut full = Image::new(w, h);
    for (path, info) in &infos {
        let img = read_crop(path, info)?;
        let c = info.window();
        let cw = (c.x1 - c.x0) as usize;
        for row in 0..(c.y1 - c.y0) as usize {
            let dst = (c.y0 as usize + row) * w as usize + c.x0 as usize;
            full.pixels[dst..dst + cw].copy_from_slice(&img.pixels[row * cw..(row + 1) * cw]);
        }
    }
    Ok(full)
}
