//! Image output (WHITTED.md §8): 8-bit sRGB `.png`, linear f32 `.pfm` and
//! `.exr`, written so that a failed or interrupted write never leaves a
//! truncated file, plus false-colour heat maps for per-pixel statistics.
//!
//! - `.pfm`, `.exr`: the pixel values, unchanged (bit for bit).
//! - `.png`: `round(255 · srgb(clamp(tonemap(exposure · L), 0, 1)))`
//!   ([`to_srgb8`]).
//!
//! Every writer goes through [`write_atomic_with`]: the encoder streams into
//! a temporary file in the target's directory (no second copy of the image
//! in memory), then `fsync`, `rename` over the target. A reader of the
//! target sees the old file or the new one, never a part of one. The
//! temporary files in flight and the outputs written are recorded, so an
//! interrupted command can remove them all ([`abandon_outputs`]).

use crate::film::Image;
use std::fs::{self, File, OpenOptions};
use std::io::{self, BufWriter, Cursor, Seek, Write};
use std::path::{Path, PathBuf};
use std::sync::Mutex;

// ---------------------------------------------------------------------------
// Errors
// ---------------------------------------------------------------------------

/// The one error type of output. Its `Display` is one line that names the
/// file and the problem, e.g.
/// `error writing out/x.png: No space left on device (os error 28)`.
#[derive(Debug, thiserror::Error)]
pub enum OutputError {
    #[error("error writing {}: unknown image format {ext:?} (use a .png, .pfm or .exr file name)", path.display())]
    UnknownFormat { path: PathBuf, ext: String },
    #[error("error writing {}: directory {} does not exist (create it first, e.g. `mkdir -p {}`, or choose another output path)", path.display(), dir.display(), dir.display())]
    NoDirectory { path: PathBuf, dir: PathBuf },
    #[error("error writing {}: {} is not a directory", path.display(), dir.display())]
    NotADirectory { path: PathBuf, dir: PathBuf },
    #[error("error writing {}: it is a directory (give a file name, e.g. {})", path.display(), path.join("image.png").display())]
    IsDirectory { path: PathBuf },
    #[error("error writing {}: it is not a regular file (a FIFO, socket or block device cannot be written safely); give a file name", path.display())]
    NotRegular { path: PathBuf },
    #[error("error writing {}: interrupted", path.display())]
    Interrupted { path: PathBuf },
    #[error("error writing {}: cannot create files in directory {}: {source} (check its permissions and free space, or choose another output path)", path.display(), dir.display())]
    NotWritable { path: PathBuf, dir: PathBuf, source: io::Error },
    #[error("error writing {}: cannot create temporary file {}: {source}", path.display(), temp.display())]
    TempFile { path: PathBuf, temp: PathBuf, source: io::Error },
    #[error("error writing {}: {source}", path.display())]
    Write { path: PathBuf, source: io::Error },
    #[error("error writing {}: {message}", path.display())]
    Encode { path: PathBuf, message: String },
    #[error("error reading {}: {source}", path.display())]
    Read { path: PathBuf, source: io::Error },
    #[error("error reading {}: {message}", path.display())]
    Decode { path: PathBuf, message: String },
}

impl OutputError {
    /// The file the error is about (the target, not a temporary file).
    pub fn path(&self) -> &Path {
        use OutputError::*;
        match self {
            UnknownFormat { path, .. }
            | NoDirectory { path, .. }
            | NotADirectory { path, .. }
            | IsDirectory { path }
            | NotRegular { path }
            | Interrupted { path }
            | NotWritable { path, .. }
            | TempFile { path, .. }
            | Write { path, .. }
            | Encode { path, .. }
            | Read { path, .. }
            | Decode { path, .. } => path,
        }
    }
}

fn encode_err(path: &Path, message: impl Into<String>) -> OutputError {
    OutputError::Encode { path: path.to_path_buf(), message: message.into() }
}
fn decode_err(path: &Path, message: impl Into<String>) -> OutputError {
    OutputError::Decode { path: path.to_path_buf(), message: message.into() }
}

// ---------------------------------------------------------------------------
// Tone mapping and sRGB
// ---------------------------------------------------------------------------

/// Optional tone map for `.png`, applied to `exposure · L` before the clamp.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, clap::ValueEnum)]
pub enum ToneMap {
    /// No tone map: clamp to [0, 1].
    #[default]
    None,
    /// Reinhard: `x / (1 + x)`.
    Reinhard,
    /// Narkowicz's ACES filmic fit:
    /// `x(2.51x + 0.03) / (x(2.43x + 0.59) + 0.14)`, capped at 1.
    Aces,
}

impl ToneMap {
    /// The tone curve at `x`. Negative and NaN inputs give 0. `Reinhard` and
    /// `Aces` are monotone non-decreasing and return a value in [0, 1];
    /// `None` returns `x` (the caller clamps).
    pub fn apply(self, x: f32) -> f32 {
        if x.is_nan() || x <= 0.0 {
            return 0.0;
        }
        match self {
            ToneMap::None => x,
            ToneMap::Reinhard => {
                if x.is_infinite() {
                    1.0
                } else {
                    let x = x as f64;
                    (x / (1.0 + x)) as f32
                }
            }
            ToneMap::Aces => {
                if x.is_infinite() {
                    1.0
                } else {
                    let x = x as f64;
                    let y = (x * (2.51 * x + 0.03)) / (x * (2.43 * x + 0.59) + 0.14);
                    y.min(1.0) as f32
                }
            }
        }
    }
}

/// Options of the 8-bit `.png` conversion (HDR formats ignore them).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct PngOptions {
    /// Linear scale applied before the tone map; 1 by default.
    pub exposure: f32,
    pub tonemap: ToneMap,
}

impl Default for PngOptions {
    fn default() -> Self {
        PngOptions { exposure: 1.0, tonemap: ToneMap::None }
    }
}

/// The standard sRGB transfer curve (IEC 61966-2-1) of a linear value in
/// [0, 1]: `12.92·L` for `L ≤ 0.0031308`, else `1.055·L^(1/2.4) − 0.055`.
pub fn srgb_encode(linear: f32) -> f32 {
    let l = linear as f64;
    let v = if l <= 0.0031308 { 12.92 * l } else { 1.055 * l.powf(1.0 / 2.4) - 0.055 };
    v as f32
}

/// One linear channel as an 8-bit sRGB value:
/// `round(255 · srgb(clamp(tonemap(exposure · c), 0, 1)))`. NaN gives 0,
/// +∞ gives 255.
pub fn to_srgb8(c: f32, opts: &PngOptions) -> u8 {
    let x = opts.tonemap.apply(opts.exposure * c);
    let x = if x.is_nan() { 0.0 } else { x.clamp(0.0, 1.0) };
    (255.0 * srgb_encode(x) as f64).round().clamp(0.0, 255.0) as u8
}

/// The whole image as 8-bit sRGB, row 0 at the top, 3 bytes per pixel.
pub fn to_srgb8_image(img: &Image, opts: &PngOptions) -> Vec<u8> {
    img.pixels.iter().flat_map(|p| p.map(|c| to_srgb8(c, opts))).collect()
}

// ---------------------------------------------------------------------------
// Formats and encoders
// ---------------------------------------------------------------------------

/// An output file format, chosen by the file name's extension.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Format {
    /// 8-bit sRGB, RGB.
    Png,
    /// Portable float map: linear f32 RGB, little-endian, bottom row first.
    Pfm,
    /// OpenEXR: linear 32-bit float RGB, lossless.
    Exr,
}

/// The format named by `path`'s extension (`.png`, `.pfm`, `.exr`, any
/// case); an error naming the file for anything else.
pub fn format_for(path: &Path) -> Result<Format, OutputError> {
    let ext = path.extension().and_then(|e| e.to_str()).unwrap_or("").to_ascii_lowercase();
    match ext.as_str() {
        "png" => Ok(Format::Png),
        "pfm" => Ok(Format::Pfm),
        "exr" => Ok(Format::Exr),
        _ => Err(OutputError::UnknownFormat {
            path: path.to_path_buf(),
            ext: if ext.is_empty() { "(none)".into() } else { format!(".{ext}") },
        }),
    }
}

fn check_dims(img: &Image, path: &Path) -> Result<(), OutputError> {
    let n = img.width as usize * img.height as usize;
    if img.width == 0 || img.height == 0 {
        return Err(encode_err(path, format!("empty image ({}x{})", img.width, img.height)));
    }
    if img.pixels.len() != n {
        return Err(encode_err(
            path,
            format!("image has {} pixels, expected {}x{} = {n}", img.pixels.len(), img.width, img.height),
        ));
    }
    Ok(())
}

fn png_bytes(rgb8: &[u8], width: u32, height: u32, path: &Path) -> Result<Vec<u8>, OutputError> {
    let mut out = Vec::new();
    png_to(rgb8, width, height, path, &mut out)?;
    Ok(out)
}

fn png_to(rgb8: &[u8], width: u32, height: u32, path: &Path, w: &mut dyn Write) -> Result<(), OutputError> {
    use image::ImageEncoder;
    image::codecs::png::PngEncoder::new(w)
        .write_image(rgb8, width, height, image::ExtendedColorType::Rgb8)
        .map_err(|e| encode_err(path, format!("PNG encoding failed: {e}")))
}

/// The `.png` file's bytes: 8-bit sRGB RGB through [`to_srgb8`]. `path` only
/// names the file in errors.
pub fn encode_png(img: &Image, opts: &PngOptions, path: &Path) -> Result<Vec<u8>, OutputError> {
    check_dims(img, path)?;
    png_bytes(&to_srgb8_image(img, opts), img.width, img.height, path)
}

/// The `.pfm` file's bytes: `"PF\n{w} {h}\n-1.0\n"`, then the rows from the
/// bottom row up, each pixel's R, G, B as little-endian f32, bits unchanged.
pub fn encode_pfm(img: &Image) -> Vec<u8> {
    let mut out = Vec::with_capacity(img.pixels.len() * 12 + 32);
    pfm_to(img, &mut out).expect("writing to a Vec cannot fail");
    out
}

/// [`encode_pfm`], streamed to `out` one row at a time.
fn pfm_to(img: &Image, out: &mut dyn Write) -> io::Result<()> {
    let (w, h) = (img.width as usize, img.height as usize);
    write!(out, "PF\n{} {}\n-1.0\n", img.width, img.height)?;
    let mut row = Vec::with_capacity(w * 12);
    for y in (0..h).rev() {
        row.clear();
        for p in &img.pixels[y * w..(y + 1) * w] {
            for c in p {
                row.extend_from_slice(&c.to_le_bytes());
            }
        }
        out.write_all(&row)?;
    }
    Ok(())
}

/// The `.exr` file's bytes: one layer of 32-bit float R, G, B, ZIP
/// compressed (lossless), values unchanged.
pub fn encode_exr(img: &Image, path: &Path) -> Result<Vec<u8>, OutputError> {
    check_dims(img, path)?;
    let mut cursor = Cursor::new(Vec::new());
    exr_to(img, path, &mut cursor)?;
    Ok(cursor.into_inner())
}

/// [`encode_exr`], streamed to `out` block by block (the encoder seeks back
/// to fill in its offset table).
fn exr_to(img: &Image, path: &Path, out: &mut dyn WriteSeek) -> Result<(), OutputError> {
    use exr::prelude::{Encoding, SpecificChannels, Vec2, WritableImage};
    let w = img.width as usize;
    let channels = SpecificChannels::rgb(|Vec2(x, y): Vec2<usize>| {
        let p = img.pixels[y * w + x];
        (p[0], p[1], p[2])
    });
    let image = exr::image::Image::from_encoded_channels((w, img.height as usize), Encoding::SMALL_LOSSLESS, channels);
    image.write().to_buffered(out).map_err(|e| encode_err(path, format!("EXR encoding failed: {e}")))
}

/// Extra bytes, beyond the image itself, that writing a `width` x `height`
/// image in `format` holds: the 8-bit raster for `.png` (the PNG and EXR
/// encoders stream their output; `.pfm` is written row by row).
pub fn encode_bytes(format: Format, width: u32, height: u32) -> u64 {
    let pixels = width as u64 * height as u64;
    match format {
        Format::Png => pixels * 3,
        Format::Pfm => 0,
        // The EXR encoder compresses blocks of 16 rows in parallel, and holds
        // a few dozen of them in flight (measured: ~5 MiB for 2048 columns).
        Format::Exr => width as u64 * 12 * 16 * 32,
    }
}

/// What the streaming encoders write to: a file (or, for a device, a buffer).
pub trait WriteSeek: Write + Seek {}
impl<T: Write + Seek> WriteSeek for T {}

/// The bytes of `img` in `format`.
pub fn encode(img: &Image, format: Format, opts: &PngOptions, path: &Path) -> Result<Vec<u8>, OutputError> {
    match format {
        Format::Png => encode_png(img, opts, path),
        Format::Pfm => check_dims(img, path).map(|_| encode_pfm(img)),
        Format::Exr => encode_exr(img, path),
    }
}

/// [`encode`], streamed to `out`.
fn encode_to(
    img: &Image,
    format: Format,
    opts: &PngOptions,
    path: &Path,
    out: &mut dyn WriteSeek,
) -> Result<(), OutputError> {
    check_dims(img, path)?;
    match format {
        Format::Png => png_to(&to_srgb8_image(img, opts), img.width, img.height, path, out),
        Format::Pfm => pfm_to(img, out).map_err(|e| OutputError::Write { path: path.to_path_buf(), source: e }),
        Format::Exr => exr_to(img, path, out),
    }
}

// ---------------------------------------------------------------------------
// Writing
// ---------------------------------------------------------------------------

/// Serialises writes in this process, so one temporary name per target and
/// process ([`temp_path_for`]) is enough.
static WRITE_LOCK: Mutex<()> = Mutex::new(());

fn parent_dir(path: &Path) -> PathBuf {
    match path.parent() {
        Some(p) if !p.as_os_str().is_empty() => p.to_path_buf(),
        _ => PathBuf::from("."),
    }
}

/// The temporary file a write to `path` goes through:
/// `<dir>/.<name>.<pid>.tmp`, in the same directory so the final `rename`
/// stays on one file system. After an interrupted write (a kill between
/// creating and renaming) this hidden file may be left; the target is not.
pub fn temp_path_for(path: &Path) -> PathBuf {
    let name = path.file_name().map(|n| n.to_string_lossy().into_owned()).unwrap_or_else(|| "output".into());
    parent_dir(path).join(format!(".{name}.{}.tmp", std::process::id()))
}

/// Where a write to `path` really goes.
enum Target {
    /// A regular file (existing or not): write a temporary file and rename
    /// it over this path (the symlink's target when `path` is a symlink).
    Atomic(PathBuf),
    /// Something that is not a regular file (a device such as `/dev/full`, a
    /// pipe): written to directly, since it cannot be replaced by a rename.
    Direct,
}

fn classify(path: &Path) -> Result<Target, OutputError> {
    match fs::metadata(path) {
        Ok(m) if m.is_dir() => Err(OutputError::IsDirectory { path: path.to_path_buf() }),
        Ok(m) if is_char_device(&m) => Ok(Target::Direct),
        // A FIFO would block the write (and the process) until a reader
        // comes; a socket or block device is no place for an image.
        Ok(m) if !m.is_file() => Err(OutputError::NotRegular { path: path.to_path_buf() }),
        Ok(_) => {
            let is_link = fs::symlink_metadata(path).map(|m| m.file_type().is_symlink()).unwrap_or(false);
            if is_link {
                let real =
                    fs::canonicalize(path).map_err(|e| OutputError::Write { path: path.to_path_buf(), source: e })?;
                Ok(Target::Atomic(real))
            } else {
                Ok(Target::Atomic(path.to_path_buf()))
            }
        }
        Err(_) => {
            let dir = parent_dir(path);
            match fs::metadata(&dir) {
                Ok(m) if m.is_dir() => Ok(Target::Atomic(path.to_path_buf())),
                Ok(_) => Err(OutputError::NotADirectory { path: path.to_path_buf(), dir }),
                Err(e) if e.kind() == io::ErrorKind::NotFound => {
                    // A file somewhere up the chain gives ENOTDIR-like NotFound
                    // on some systems; name the first ancestor that is a file.
                    let mut a = dir.parent();
                    while let Some(p) = a {
                        if p.as_os_str().is_empty() {
                            break;
                        }
                        if let Ok(m) = fs::metadata(p) {
                            if !m.is_dir() {
                                return Err(OutputError::NotADirectory {
                                    path: path.to_path_buf(),
                                    dir: p.to_path_buf(),
                                });
                            }
                            break;
                        }
                        a = p.parent();
                    }
                    Err(OutputError::NoDirectory { path: path.to_path_buf(), dir })
                }
                Err(e) if e.raw_os_error() == Some(20) => {
                    // ENOTDIR: a component of the directory is a file.
                    Err(OutputError::NotADirectory { path: path.to_path_buf(), dir })
                }
                Err(e) => Err(OutputError::NotWritable { path: path.to_path_buf(), dir, source: e }),
            }
        }
    }
}

#[cfg(unix)]
fn is_char_device(m: &fs::Metadata) -> bool {
    use std::os::unix::fs::FileTypeExt;
    m.file_type().is_char_device()
}

#[cfg(not(unix))]
fn is_char_device(_: &fs::Metadata) -> bool {
    false
}

// ---------------------------------------------------------------------------
// What this process wrote, for interrupts
// ---------------------------------------------------------------------------

/// The temporary files being written and the outputs finished by this
/// process. An interrupted command removes them all ([`abandon_outputs`]),
/// so Ctrl-C leaves no output, whichever stage it lands in.
struct Written {
    temps: Vec<PathBuf>,
    outputs: Vec<PathBuf>,
    /// Set by [`abandon_outputs`]: no write may finish any more.
    abandoned: bool,
    /// Set by [`seal_outputs`]: the command is done; keep what it wrote.
    sealed: bool,
}

static WRITTEN: Mutex<Written> =
    Mutex::new(Written { temps: Vec::new(), outputs: Vec::new(), abandoned: false, sealed: false });

fn written() -> std::sync::MutexGuard<'static, Written> {
    WRITTEN.lock().unwrap_or_else(|e| e.into_inner())
}

/// Removes every temporary file in flight and every output this process
/// wrote, and makes any write still running fail instead of finishing.
/// Returns false (and removes nothing) when [`seal_outputs`] came first.
/// For an interrupt handler: call it, then exit.
pub fn abandon_outputs() -> bool {
    let mut w = written();
    if w.sealed {
        return false;
    }
    w.abandoned = true;
    for p in w.temps.iter().chain(w.outputs.iter()) {
        let _ = fs::remove_file(p);
    }
    true
}

/// The command has finished: a later [`abandon_outputs`] leaves its outputs.
/// Returns false when an interrupt abandoned them first.
pub fn seal_outputs() -> bool {
    let mut w = written();
    w.sealed = !w.abandoned;
    w.sealed
}

/// Records `temp` before it is created, so an interrupt from here on removes it.
fn track_temp(temp: &Path) -> Result<(), ()> {
    let mut w = written();
    if w.abandoned {
        return Err(());
    }
    w.temps.push(temp.to_path_buf());
    Ok(())
}

fn untrack_temp(temp: &Path) {
    written().temps.retain(|p| p != temp);
}

/// Renames `temp` over `real` and records `real` as written, in one step
/// under the record's lock, so an interrupt sees the one or the other.
fn commit(temp: &Path, real: &Path) -> io::Result<()> {
    let mut w = written();
    if w.abandoned {
        return Err(io::Error::new(io::ErrorKind::Interrupted, "interrupted"));
    }
    fs::rename(temp, real)?;
    w.temps.retain(|p| p != temp);
    w.outputs.push(real.to_path_buf());
    Ok(())
}

/// Checks, before rendering, that `path` can be written: its directory
/// exists, and a file can be created and removed there (a probe file next to
/// the target). A path that exists and is not a regular file (a device) is
/// only checked to open for writing when it is a character device. The error
/// says what is wrong and how to fix it. Does not check the extension; see
/// [`check_output`].
pub fn check_writable(path: &Path) -> Result<(), OutputError> {
    match classify(path)? {
        Target::Direct => {
            #[cfg(unix)]
            {
                use std::os::unix::fs::FileTypeExt;
                let is_char = fs::metadata(path).map(|m| m.file_type().is_char_device()).unwrap_or(false);
                if is_char {
                    OpenOptions::new()
                        .write(true)
                        .open(path)
                        .map_err(|e| OutputError::Write { path: path.to_path_buf(), source: e })?;
                }
            }
            Ok(())
        }
        Target::Atomic(real) => {
            let dir = parent_dir(&real);
            let name = real.file_name().map(|n| n.to_string_lossy().into_owned()).unwrap_or_default();
            let probe = dir.join(format!(".{name}.{}.check.tmp", std::process::id()));
            track_temp(&probe).map_err(|_| OutputError::Interrupted { path: path.to_path_buf() })?;
            let r = match OpenOptions::new().write(true).create(true).truncate(true).open(&probe) {
                Ok(f) => {
                    drop(f);
                    let _ = fs::remove_file(&probe);
                    Ok(())
                }
                Err(e) => Err(OutputError::NotWritable { path: path.to_path_buf(), dir, source: e }),
            };
            untrack_temp(&probe);
            r
        }
    }
}

/// [`format_for`] and [`check_writable`] together: everything about the
/// output path that can fail, checked before rendering.
pub fn check_output(path: &Path) -> Result<Format, OutputError> {
    let f = format_for(path)?;
    check_writable(path)?;
    Ok(f)
}

/// Writes `bytes` to `path` so that a failure leaves the previous file (or
/// none), never a truncated one: the bytes go to [`temp_path_for`]`(path)`,
/// which is `fsync`ed and renamed over `path` (an existing file's permission
/// bits are kept). On any error the temporary file is removed. A `path` that
/// is a character device (`/dev/full`, `/dev/null`) is written directly and
/// its error reported; any other non-regular file (a FIFO) is refused.
pub fn write_bytes_atomic(path: &Path, bytes: &[u8]) -> Result<(), OutputError> {
    write_atomic_with(path, |w| {
        w.write_all(bytes).map_err(|e| OutputError::Write { path: path.to_path_buf(), source: e })
    })
}

/// [`write_bytes_atomic`] for a writer that streams its bytes: `fill`
/// writes the file's content to the temporary file through a buffer (to a
/// buffer in memory, then the device, for a character device).
pub fn write_atomic_with(
    path: &Path,
    fill: impl FnOnce(&mut dyn WriteSeek) -> Result<(), OutputError>,
) -> Result<(), OutputError> {
    let _guard = WRITE_LOCK.lock().unwrap_or_else(|e| e.into_inner());
    let werr = |e: io::Error| OutputError::Write { path: path.to_path_buf(), source: e };
    let real = match classify(path)? {
        Target::Direct => {
            // A device cannot seek back (EXR does): fill a buffer first.
            let mut buf = Cursor::new(Vec::new());
            fill(&mut buf)?;
            let mut f = OpenOptions::new().write(true).open(path).map_err(werr)?;
            f.write_all(buf.get_ref()).map_err(werr)?;
            return f.flush().map_err(werr);
        }
        Target::Atomic(real) => real,
    };
    let temp = temp_path_for(&real);
    track_temp(&temp).map_err(|_| OutputError::Interrupted { path: path.to_path_buf() })?;
    let result = write_temp(path, &real, &temp, fill);
    if result.is_err() {
        let _ = fs::remove_file(&temp);
        untrack_temp(&temp);
    }
    result?;
    // Make the rename durable; not every file system allows this.
    if let Ok(d) = File::open(parent_dir(&real)) {
        let _ = d.sync_all();
    }
    Ok(())
}

/// The body of [`write_atomic_with`]: create `temp`, fill it, sync it, and
/// rename it over `real`.
fn write_temp(
    path: &Path,
    real: &Path,
    temp: &Path,
    fill: impl FnOnce(&mut dyn WriteSeek) -> Result<(), OutputError>,
) -> Result<(), OutputError> {
    let werr = |e: io::Error| OutputError::Write { path: path.to_path_buf(), source: e };
    let f = match OpenOptions::new().write(true).create(true).truncate(true).open(temp) {
        Ok(f) => f,
        Err(e) => {
            return Err(match e.kind() {
                io::ErrorKind::PermissionDenied => {
                    OutputError::NotWritable { path: path.to_path_buf(), dir: parent_dir(real), source: e }
                }
                _ => OutputError::TempFile { path: path.to_path_buf(), temp: temp.to_path_buf(), source: e },
            })
        }
    };
    let mut w = BufWriter::with_capacity(1 << 16, f);
    fill(&mut w)?;
    let f = w.into_inner().map_err(|e| werr(e.into_error()))?;
    f.sync_all().map_err(werr)?;
    if let Ok(m) = fs::metadata(real) {
        let _ = f.set_permissions(m.permissions());
    }
    drop(f);
    commit(temp, real).map_err(|e| match e.kind() {
        io::ErrorKind::Interrupted => OutputError::Interrupted { path: path.to_path_buf() },
        _ => werr(e),
    })
}

/// Writes `img` to `path` in the format its extension names ([`format_for`]),
/// streamed through [`write_atomic_with`]. `opts` only matters for `.png`.
pub fn write_image(img: &Image, path: &Path, opts: &PngOptions) -> Result<(), OutputError> {
    let format = format_for(path)?;
    check_dims(img, path)?;
    write_atomic_with(path, |w| encode_to(img, format, opts, path, w))
}

// ---------------------------------------------------------------------------
// Reading (tests and tools)
// ---------------------------------------------------------------------------

/// Reads a PFM file (`PF` colour or `Pf` grey, either byte order), rows
/// returned top first. Values are bit-exact.
pub fn read_pfm(path: &Path) -> Result<Image, OutputError> {
    let data = fs::read(path).map_err(|e| OutputError::Read { path: path.to_path_buf(), source: e })?;
    parse_pfm(&data).map_err(|m| decode_err(path, m))
}

fn parse_pfm(data: &[u8]) -> Result<Image, String> {
    // Header: three whitespace-separated tokens, then exactly one whitespace
    // byte before the raster.
    let mut pos = 0usize;
    let mut tokens = Vec::new();
    while tokens.len() < 4 {
        while pos < data.len() && data[pos].is_ascii_whitespace() {
            pos += 1;
        }
        let start = pos;
        while pos < data.len() && !data[pos].is_ascii_whitespace() {
            pos += 1;
        }
        if start == pos {
            return Err("truncated PFM header".into());
        }
        tokens.push(std::str::from_utf8(&data[start..pos]).map_err(|_| "bad PFM header".to_string())?);
    }
    if pos >= data.len() {
        return Err("truncated PFM header".into());
    }
    pos += 1; // the single whitespace byte after the scale
    let channels = match tokens[0] {
        "PF" => 3,
        "Pf" => 1,
        t => return Err(format!("not a PFM file (magic {t:?}, expected \"PF\" or \"Pf\")")),
    };
    let w: u32 = tokens[1].parse().map_err(|_| format!("bad PFM width {:?}", tokens[1]))?;
    let h: u32 = tokens[2].parse().map_err(|_| format!("bad PFM height {:?}", tokens[2]))?;
    let scale: f64 = tokens[3].parse().map_err(|_| format!("bad PFM scale {:?}", tokens[3]))?;
    if scale == 0.0 || !scale.is_finite() {
        return Err(format!("bad PFM scale {:?}", tokens[3]));
    }
    let little = scale < 0.0;
    let n = w as usize * h as usize;
    let need = n * channels * 4;
    let raster = &data[pos..];
    if raster.len() < need {
        return Err(format!("truncated PFM raster: {} bytes, expected {need} for {w}x{h}", raster.len()));
    }
    let mut img = Image::new(w, h);
    let value = |i: usize| {
        let b = [raster[4 * i], raster[4 * i + 1], raster[4 * i + 2], raster[4 * i + 3]];
        if little {
            f32::from_le_bytes(b)
        } else {
            f32::from_be_bytes(b)
        }
    };
    for row in 0..h as usize {
        let y = h as usize - 1 - row; // file rows run bottom to top
        for x in 0..w as usize {
            let k = (row * w as usize + x) * channels;
            let p = if channels == 3 { [value(k), value(k + 1), value(k + 2)] } else { [value(k); 3] };
            img.pixels[y * w as usize + x] = p;
        }
    }
    Ok(img)
}

/// Reads the R, G, B channels of the first layer of an EXR file as f32
/// (32-bit float channels are bit-exact).
pub fn read_exr(path: &Path) -> Result<Image, OutputError> {
    use exr::prelude::traits::*;
    use exr::prelude::{RgbChannels, Vec2};
    if let Err(e) = fs::metadata(path) {
        return Err(OutputError::Read { path: path.to_path_buf(), source: e });
    }
    let image = read()
        .no_deep_data()
        .largest_resolution_level()
        .rgb_channels(
            |res: Vec2<usize>, _: &RgbChannels| Image::new(res.width() as u32, res.height() as u32),
            |img: &mut Image, pos: Vec2<usize>, (r, g, b): (f32, f32, f32)| {
                let w = img.width as usize;
                img.pixels[pos.y() * w + pos.x()] = [r, g, b];
            },
        )
        .first_valid_layer()
        .all_attributes()
        .from_file(path)
        .map_err(|e| decode_err(path, format!("EXR decoding failed: {e}")))?;
    Ok(image.layer_data.channel_data.pixels)
}

/// Reads a linear image: `.pfm` or `.exr` by extension.
pub fn read_image(path: &Path) -> Result<Image, OutputError> {
    match format_for(path) {
        Ok(Format::Pfm) => read_pfm(path),
        Ok(Format::Exr) => read_exr(path),
        _ => Err(decode_err(path, "only .pfm and .exr files can be read back")),
    }
}

// ---------------------------------------------------------------------------
// Heat maps
// ---------------------------------------------------------------------------

/// Viridis (matplotlib's perceptually uniform map) at 9 stops, 8-bit sRGB.
const VIRIDIS: [[u8; 3]; 9] = [
    [0x44, 0x01, 0x54],
    [0x47, 0x2D, 0x7B],
    [0x3B, 0x52, 0x8B],
    [0x2C, 0x72, 0x8E],
    [0x21, 0x90, 0x8C],
    [0x27, 0xAD, 0x81],
    [0x5D, 0xC8, 0x63],
    [0xAA, 0xDC, 0x32],
    [0xFD, 0xE7, 0x25],
];

/// Colour of non-finite values in a heat map.
pub const HEATMAP_NONFINITE: [u8; 3] = [255, 0, 255];
const LEGEND_BG: [u8; 3] = [24, 24, 24];
const LEGEND_FG: [u8; 3] = [255, 255, 255];

/// A viridis-like colour map: `t` in [0, 1] (clamped; NaN as 0) to 8-bit
/// sRGB, dark purple → blue → green → yellow, lightness increasing.
pub fn viridis(t: f32) -> [u8; 3] {
    let t = if t.is_nan() { 0.0 } else { t.clamp(0.0, 1.0) };
    let x = t * (VIRIDIS.len() - 1) as f32;
    let i = (x.floor() as usize).min(VIRIDIS.len() - 2);
    let f = x - i as f32;
    let (a, b) = (VIRIDIS[i], VIRIDIS[i + 1]);
    [0, 1, 2].map(|k| (a[k] as f32 + (b[k] as f32 - a[k] as f32) * f).round() as u8)
}

/// 5x7 glyphs, one row per byte (bit 4 = leftmost column). Lower-case
/// letters other than `e` are drawn as capitals. Shared with `plot.rs`.
pub fn glyph(c: char) -> Option<[u8; 7]> {
    Some(match c {
        '0' => [0x0E, 0x11, 0x13, 0x15, 0x19, 0x11, 0x0E],
        '1' => [0x04, 0x0C, 0x04, 0x04, 0x04, 0x04, 0x0E],
        '2' => [0x0E, 0x11, 0x01, 0x02, 0x04, 0x08, 0x1F],
        '3' => [0x1F, 0x02, 0x04, 0x02, 0x01, 0x11, 0x0E],
        '4' => [0x02, 0x06, 0x0A, 0x12, 0x1F, 0x02, 0x02],
        '5' => [0x1F, 0x10, 0x1E, 0x01, 0x01, 0x11, 0x0E],
        '6' => [0x06, 0x08, 0x10, 0x1E, 0x11, 0x11, 0x0E],
        '7' => [0x1F, 0x01, 0x02, 0x04, 0x08, 0x08, 0x08],
        '8' => [0x0E, 0x11, 0x11, 0x0E, 0x11, 0x11, 0x0E],
        '9' => [0x0E, 0x11, 0x11, 0x0F, 0x01, 0x02, 0x0C],
        '.' => [0x00, 0x00, 0x00, 0x00, 0x00, 0x0C, 0x0C],
        '-' => [0x00, 0x00, 0x00, 0x1F, 0x00, 0x00, 0x00],
        '+' => [0x00, 0x04, 0x04, 0x1F, 0x04, 0x04, 0x00],
        'e' => [0x00, 0x00, 0x0E, 0x11, 0x1F, 0x10, 0x0E],
        ' ' => [0x00; 7],
        '_' => [0x00, 0x00, 0x00, 0x00, 0x00, 0x00, 0x1F],
        ':' => [0x00, 0x0C, 0x0C, 0x00, 0x0C, 0x0C, 0x00],
        '/' => [0x00, 0x01, 0x02, 0x04, 0x08, 0x10, 0x00],
        '(' => [0x02, 0x04, 0x08, 0x08, 0x08, 0x04, 0x02],
        ')' => [0x08, 0x04, 0x02, 0x02, 0x02, 0x04, 0x08],
        '=' => [0x00, 0x00, 0x1F, 0x00, 0x1F, 0x00, 0x00],
        '%' => [0x18, 0x19, 0x02, 0x04, 0x08, 0x13, 0x03],
        'A' => [0x0E, 0x11, 0x11, 0x11, 0x1F, 0x11, 0x11],
        'B' => [0x1E, 0x11, 0x11, 0x1E, 0x11, 0x11, 0x1E],
        'C' => [0x0E, 0x11, 0x10, 0x10, 0x10, 0x11, 0x0E],
        'D' => [0x1C, 0x12, 0x11, 0x11, 0x11, 0x12, 0x1C],
        'E' => [0x1F, 0x10, 0x10, 0x1E, 0x10, 0x10, 0x1F],
        'F' => [0x1F, 0x10, 0x10, 0x1E, 0x10, 0x10, 0x10],
        'G' => [0x0E, 0x11, 0x10, 0x17, 0x11, 0x11, 0x0F],
        'H' => [0x11, 0x11, 0x11, 0x1F, 0x11, 0x11, 0x11],
        'I' => [0x0E, 0x04, 0x04, 0x04, 0x04, 0x04, 0x0E],
        'J' => [0x07, 0x02, 0x02, 0x02, 0x02, 0x12, 0x0C],
        'K' => [0x11, 0x12, 0x14, 0x18, 0x14, 0x12, 0x11],
        'L' => [0x10, 0x10, 0x10, 0x10, 0x10, 0x10, 0x1F],
        'M' => [0x11, 0x1B, 0x15, 0x15, 0x11, 0x11, 0x11],
        'N' => [0x11, 0x11, 0x19, 0x15, 0x13, 0x11, 0x11],
        'O' => [0x0E, 0x11, 0x11, 0x11, 0x11, 0x11, 0x0E],
        'P' => [0x1E, 0x11, 0x11, 0x1E, 0x10, 0x10, 0x10],
        'Q' => [0x0E, 0x11, 0x11, 0x11, 0x15, 0x12, 0x0D],
        'R' => [0x1E, 0x11, 0x11, 0x1E, 0x14, 0x12, 0x11],
        'S' => [0x0F, 0x10, 0x10, 0x0E, 0x01, 0x01, 0x1E],
        'T' => [0x1F, 0x04, 0x04, 0x04, 0x04, 0x04, 0x04],
        'U' => [0x11, 0x11, 0x11, 0x11, 0x11, 0x11, 0x0E],
        'V' => [0x11, 0x11, 0x11, 0x11, 0x11, 0x0A, 0x04],
        'W' => [0x11, 0x11, 0x11, 0x15, 0x15, 0x15, 0x0A],
        'X' => [0x11, 0x11, 0x0A, 0x04, 0x0A, 0x11, 0x11],
        'Y' => [0x11, 0x11, 0x11, 0x0A, 0x04, 0x04, 0x04],
        'Z' => [0x1F, 0x01, 0x02, 0x04, 0x08, 0x10, 0x1F],
        c if c.is_ascii_lowercase() => return glyph(c.to_ascii_uppercase()),
        _ => return None,
    })
}

/// A heat-map legend number: 4 significant digits, trailing zeros dropped,
/// scientific notation outside [1e-3, 1e5).
pub fn legend_number(v: f32) -> String {
    if v == 0.0 {
        return "0".into();
    }
    if !v.is_finite() {
        return String::new();
    }
    let a = v.abs() as f64;
    if (1e-3..1e5).contains(&a) {
        let decimals = (3 - a.log10().floor() as i32).max(0) as usize;
        let s = format!("{:.*}", decimals, v);
        if s.contains('.') {
            s.trim_end_matches('0').trim_end_matches('.').to_string()
        } else {
            s
        }
    } else {
        let s = format!("{:.3e}", v);
        match s.split_once('e') {
            Some((m, e)) => {
                let m = if m.contains('.') { m.trim_end_matches('0').trim_end_matches('.') } else { m };
                format!("{m}e{e}")
            }
            None => s,
        }
    }
}

/// An 8-bit RGB raster, row 0 at the top, 3 bytes per pixel.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct Rgb8Image {
    pub width: u32,
    pub height: u32,
    pub data: Vec<u8>,
}

impl Rgb8Image {
    fn new(width: u32, height: u32, fill: [u8; 3]) -> Self {
        let data = fill.iter().copied().cycle().take(width as usize * height as usize * 3).collect();
        Rgb8Image { width, height, data }
    }
    pub fn get(&self, x: u32, y: u32) -> [u8; 3] {
        let i = (y as usize * self.width as usize + x as usize) * 3;
        [self.data[i], self.data[i + 1], self.data[i + 2]]
    }
    fn put(&mut self, x: u32, y: u32, c: [u8; 3]) {
        if x < self.width && y < self.height {
            let i = (y as usize * self.width as usize + x as usize) * 3;
            self.data[i..i + 3].copy_from_slice(&c);
        }
    }
    fn fill_rect(&mut self, x0: u32, y0: u32, w: u32, h: u32, c: [u8; 3]) {
        for y in y0..y0 + h {
            for x in x0..x0 + w {
                self.put(x, y, c);
            }
        }
    }
    /// Draws `text` with the 5x7 font at `scale`, top-left at (x, y); unknown
    /// characters are skipped.
    fn text(&mut self, x: u32, y: u32, text: &str, scale: u32, c: [u8; 3]) {
        let mut cx = x;
        for ch in text.chars() {
            let Some(g) = glyph(ch) else { continue };
            for (row, bits) in g.iter().enumerate() {
                for col in 0..5 {
                    if bits & (0x10 >> col) != 0 {
                        self.fill_rect(cx + col * scale, y + row as u32 * scale, scale, scale, c);
                    }
                }
            }
            cx += 6 * scale;
        }
    }
}

/// Width in pixels of `text` drawn at `scale` (skipped characters take none).
fn text_width(text: &str, scale: u32) -> u32 {
    let n = text.chars().filter(|&c| glyph(c).is_some()).count() as u32;
    if n == 0 {
        0
    } else {
        n * 6 * scale - scale
    }
}

/// The layout of a heat map's legend, in pixels, for a map `width` wide.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct HeatmapLayout {
    /// Canvas size; the map sits at the top, centred when the canvas is
    /// wider than the map (a narrow map still gets a readable legend).
    pub width: u32,
    pub height: u32,
    /// Left edge of the map.
    pub map_x: u32,
    /// The colour bar: left, top, width, height.
    pub bar: (u32, u32, u32, u32),
    /// Top of the tick-label text line; text is 7·`scale` tall.
    pub text_y: u32,
    pub scale: u32,
}

/// The legend layout for a `width` x `height` map.
pub fn heatmap_layout(width: u32, height: u32) -> HeatmapLayout {
    let scale = if width >= 400 { 2 } else { 1 };
    let canvas_w = width.max(120 * scale);
    let pad = 3 * scale;
    let bar_h = 8 * scale;
    let tick_h = 2 * scale;
    let bar_y = height + pad;
    let text_y = bar_y + bar_h + tick_h + 2 * scale;
    let canvas_h = text_y + 7 * scale + pad;
    HeatmapLayout {
        width: canvas_w,
        height: canvas_h,
        map_x: (canvas_w - width) / 2,
        bar: (pad, bar_y, canvas_w - 2 * pad, bar_h),
        text_y,
        scale,
    }
}

/// Finite minimum and maximum of `values` (`(0, 0)` when none is finite).
pub fn finite_range(values: &[f32]) -> (f32, f32) {
    let mut lo = f32::INFINITY;
    let mut hi = f32::NEG_INFINITY;
    for &v in values.iter().filter(|v| v.is_finite()) {
        if v < lo {
            lo = v;
        }
        if v > hi {
            hi = v;
        }
    }
    if lo > hi {
        (0.0, 0.0)
    } else {
        (lo, hi)
    }
}

/// The heat map of `values` (`width`·`height` of them, row 0 at the top) as
/// an RGB raster: each value mapped by [`viridis`] over the finite
/// [min, max] (a constant map is drawn at mid-scale; non-finite values in
/// [`HEATMAP_NONFINITE`]), and below it a legend: the colour bar with ticks
/// at both ends, the min and max printed under them and `label` in the
/// middle (when it fits). Panics when `values.len() != width·height`.
pub fn heatmap_image(values: &[f32], width: u32, height: u32, label: &str) -> Rgb8Image {
    assert_eq!(values.len(), width as usize * height as usize, "heat map needs width·height values");
    let lay = heatmap_layout(width, height);
    let mut img = Rgb8Image::new(lay.width, lay.height, LEGEND_BG);
    let (lo, hi) = finite_range(values);
    let span = hi as f64 - lo as f64;
    let norm = |v: f32| -> f32 {
        if span > 0.0 {
            ((v as f64 - lo as f64) / span) as f32
        } else {
            0.5
        }
    };
    for y in 0..height {
        for x in 0..width {
            let v = values[(y * width + x) as usize];
            let c = if v.is_finite() { viridis(norm(v)) } else { HEATMAP_NONFINITE };
            img.put(lay.map_x + x, y, c);
        }
    }
    // Colour bar.
    let (bx, by, bw, bh) = lay.bar;
    for i in 0..bw {
        let t = if bw > 1 { i as f32 / (bw - 1) as f32 } else { 0.0 };
        img.fill_rect(bx + i, by, 1, bh, viridis(t));
    }
    // Ticks at both ends.
    let s = lay.scale;
    img.fill_rect(bx, by + bh, s, 2 * s, LEGEND_FG);
    img.fill_rect(bx + bw - s, by + bh, s, 2 * s, LEGEND_FG);
    // Labels.
    let lo_s = legend_number(lo);
    let hi_s = legend_number(hi);
    let lo_w = text_width(&lo_s, s);
    let hi_w = text_width(&hi_s, s);
    img.text(bx, lay.text_y, &lo_s, s, LEGEND_FG);
    let hi_x = (bx + bw).saturating_sub(hi_w).max(bx + lo_w + 2 * s);
    img.text(hi_x, lay.text_y, &hi_s, s, LEGEND_FG);
    let label = label.to_uppercase();
    let lw = text_width(&label, s);
    let free_from = bx + lo_w + 4 * s;
    let free_to = hi_x.saturating_sub(4 * s);
    if lw > 0 && free_to > free_from && lw <= free_to - free_from {
        let centre = (lay.width.saturating_sub(lw)) / 2;
        let x = centre.clamp(free_from, free_to - lw);
        img.text(x, lay.text_y, &label, s, LEGEND_FG);
    }
    img
}

/// Writes the heat map of `values` ([`heatmap_image`]) as a PNG to `path`
/// through [`write_bytes_atomic`]. Errors when `values.len()` is not
/// `width·height` or the map is empty.
pub fn write_heatmap(values: &[f32], width: u32, height: u32, path: &Path, label: &str) -> Result<(), OutputError> {
    if width == 0 || height == 0 {
        return Err(encode_err(path, format!("empty heat map ({width}x{height})")));
    }
    if values.len() != width as usize * height as usize {
        return Err(encode_err(
            path,
            format!(
                "heat map has {} values, expected {width}x{height} = {}",
                values.len(),
                width as usize * height as usize
            ),
        ));
    }
    let img = heatmap_image(values, width, height, label);
    let bytes = png_bytes(&img.data, img.width, img.height, path)?;
    write_bytes_atomic(path, &bytes)
}
