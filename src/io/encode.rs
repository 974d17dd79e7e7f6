//! Image encoders, one per output format, chosen by the file name's extension:
//!
//! - `.pfm`, `.exr`: the pixel values, unchanged (bit for bit).
//! - `.png`: 8-bit sRGB through [`to_srgb8`](crate::io::to_srgb8), deflated
//!   with the encoder's fast settings (a 513² image in a few milliseconds;
//!   the pixels are the same whatever the compression).

use crate::frame::film::Image;
use crate::io::atomic::{check_writable, write_atomic_with, WriteSeek};
use crate::io::error::{encode_err, OutputError};
use crate::io::tonemap::{to_srgb8_image, PngOptions};
use std::io::{self, Cursor, Write};
use std::path::Path;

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

/// Writes 8-bit RGB rows (`3·width·height` bytes, row 0 at the top) as a
/// PNG to `w`: deflate at the encoder's fast setting with the `Up` filter
/// (the quickest of the filters measured): on a 513² render some 20× quicker
/// than the default setting, for a file ~30% larger (benches/png.rs). The
/// pixels are the same whatever the setting. `path` only names the file in
/// errors.
pub(crate) fn png_to(rgb8: &[u8], width: u32, height: u32, path: &Path, w: &mut dyn Write) -> Result<(), OutputError> {
    use image::codecs::png::{CompressionType, FilterType, PngEncoder};
    use image::ImageEncoder;
    PngEncoder::new_with_quality(w, CompressionType::Fast, FilterType::Up)
        .write_image(rgb8, width, height, image::ExtendedColorType::Rgb8)
        .map_err(|e| encode_err(path, format!("PNG encoding failed: {e}")))
}

fn png_bytes(rgb8: &[u8], width: u32, height: u32, path: &Path) -> Result<Vec<u8>, OutputError> {
    let mut out = Vec::new();
    png_to(rgb8, width, height, path, &mut out)?;
    Ok(out)
}

/// The `.png` file's bytes: 8-bit sRGB RGB through [`to_srgb8`](crate::io::to_srgb8). `path` only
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

/// [`format_for`] and [`check_writable`] together: everything about the
/// output path that can fail, checked before rendering.
pub fn check_output(path: &Path) -> Result<Format, OutputError> {
    let f = format_for(path)?;
    check_writable(path)?;
    Ok(f)
}

/// Writes `img` to `path` in the format its extension names ([`format_for`]),
/// streamed through [`write_atomic_with`]. `opts` only matters for `.png`.
pub fn write_image(img: &Image, path: &Path, opts: &PngOptions) -> Result<(), OutputError> {
    let format = format_for(path)?;
    check_dims(img, path)?;
    write_atomic_with(path, |w| encode_to(img, format, opts, path, w))
}
