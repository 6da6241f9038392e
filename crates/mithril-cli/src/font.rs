//! The font of every figure: DejaVu Sans, shipped in `assets/` (Bitstream Vera license, see
//! `assets/README`) and embedded in the binary, so that figures need no system font library.

use anyhow::{Result, anyhow};
use plotters::style::FontStyle;

static FONT: &[u8] = include_bytes!("../assets/DejaVuSans.ttf");

/// Registers the embedded font as plotters' "sans-serif" (needed once before drawing text).
pub fn register() -> Result<()> {
    plotters::style::register_font("sans-serif", FontStyle::Normal, FONT)
        .map_err(|_| anyhow!("the embedded font is not a valid TrueType font"))
}
