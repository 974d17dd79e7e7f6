//! The one font of raster text (PNG heat-map legends and PNG plots): DejaVu
//! Sans, embedded from `data/fonts/` (its licence lies beside it), and
//! registered with plotters' `ab_glyph` renderer under the family name
//! [`FAMILY`] on first use. SVG output names the family (plotters still
//! measures the text with this font to lay the chart out).

use std::sync::Once;

/// The family name text is drawn in.
pub const FAMILY: &str = "sans-serif";

static DEJAVU_SANS: &[u8] = include_bytes!("../../data/fonts/DejaVuSans.ttf");

/// Registers the embedded font with plotters, once per process; every
/// function that draws raster text calls this first.
pub fn ensure_registered() {
    static ONCE: Once = Once::new();
    ONCE.call_once(|| {
        plotters::style::register_font(FAMILY, plotters::style::FontStyle::Normal, DEJAVU_SANS)
            .unwrap_or_else(|_| panic!("the embedded DejaVu Sans is a valid TrueType font"));
    });
}
