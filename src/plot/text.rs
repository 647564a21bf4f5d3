//! Text: the embedded font (registered once), text styles and measuring
//! text for layout.

use std::path::Path;
use std::sync::OnceLock;

use plotters::coord::Shift;
use plotters::prelude::*;

use super::PlotError;

/// The embedded font (DejaVu Sans, free licence: assets/DejaVuSans.LICENSE).
static FONT_BYTES: &[u8] = include_bytes!("../../assets/DejaVuSans.ttf");

/// The family name the font is registered under, which the SVG backend
/// writes verbatim as each `<text>`'s `font-family`: a CSS font list, so a
/// viewer uses DejaVu Sans (whose metrics the layout used) when it has it
/// and its generic sans-serif otherwise.
const FONT: &str = "DejaVu Sans, sans-serif";

/// Register the embedded font once (plotters' font table is global).
pub(super) fn ensure_font(path: &Path) -> Result<(), PlotError> {
    static REGISTERED: OnceLock<bool> = OnceLock::new();
    let ok = *REGISTERED.get_or_init(|| plotters::style::register_font(FONT, FontStyle::Normal, FONT_BYTES).is_ok());
    if ok {
        Ok(())
    } else {
        Err(PlotError::Font {
            path: path.display().to_string(),
        })
    }
}

pub(super) fn font(size: f64) -> TextStyle<'static> {
    TextStyle::from((FONT, size).into_font()).color(&BLACK)
}

pub(super) fn text_size<DB: DrawingBackend>(root: &DrawingArea<DB, Shift>, text: &str, size: f64) -> (u32, u32) {
    root.estimate_text_size(text, &font(size))
        .unwrap_or(((text.chars().count() as f64 * size * 0.6) as u32, size as u32))
}

pub(super) fn max_text_w<DB: DrawingBackend>(root: &DrawingArea<DB, Shift>, texts: &[String], size: f64) -> u32 {
    texts.iter().map(|t| text_size(root, t, size).0).max().unwrap_or(0)
}
