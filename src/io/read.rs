//! Reading linear images back (`.pfm`, `.exr`), bit for bit: for tests and
//! tools that compare renders.

use crate::frame::film::Image;
use crate::io::encode::{format_for, Format};
use crate::io::error::{decode_err, OutputError};
use std::fs;
use std::path::Path;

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
