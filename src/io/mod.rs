//! Files in and out: image output (WHITTED.md §8: 8-bit sRGB `.png`, linear
//! f32 `.pfm` and `.exr`), written so that a failed or interrupted write
//! never leaves a truncated file; reading linear images back; false-colour
//! heat maps; and charts.
//!
//! - [`encode`](mod@encode): one encoder per format, chosen by extension ([`format_for`]),
//!   and [`write_image`].
//! - [`tonemap`]: linear radiance to 8-bit sRGB for `.png` ([`to_srgb8`]).
//! - [`atomic`]: temporary file + `fsync` + `rename`, and the record of what
//!   this process wrote, so an interrupt removes it ([`abandon_outputs`]).
//! - [`read`]: `.pfm` / `.exr` back, bit for bit.
//! - [`heatmap`]: per-pixel statistics as viridis images with a legend.
//! - [`plot`]: line and bar charts to `.svg` / `.png` (plotters).
//! - [`font`]: the one embedded font for raster text.
//! - [`error`]: [`OutputError`], one line naming the file and the problem.
//!
//! Every public item is re-exported here, so callers write `io::write_image`.

pub mod atomic;
pub mod encode;
pub mod error;
pub mod font;
pub mod heatmap;
pub mod plot;
pub mod read;
pub mod tonemap;

pub use atomic::{
    abandon_outputs, check_writable, seal_outputs, temp_path_for, write_atomic_with, write_bytes_atomic, WriteSeek,
};
pub use encode::{
    check_output, encode, encode_bytes, encode_exr, encode_pfm, encode_png, format_for, write_image, Format,
};
pub use error::OutputError;
pub use heatmap::{
    finite_range, heatmap_image, heatmap_layout, legend_number, viridis, write_heatmap, HeatmapLayout,
    HEATMAP_NONFINITE,
};
pub use read::{read_exr, read_image, read_pfm};
pub use tonemap::{
    srgb8_of_unit, srgb8_of_unit_by_formula, srgb_encode, to_srgb8, to_srgb8_image, PngOptions, ToneMap,
};
