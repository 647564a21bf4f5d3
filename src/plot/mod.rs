//! Plots: heatmaps of an index over a planar slice of the workspace (PNG) and
//! line plots along a path (SVG), drawn with plotters.
//!
//! Text is laid out with the DejaVu Sans font embedded in the binary
//! (`assets/DejaVuSans.ttf`, registered at run time with plotters' ab_glyph
//! backend), so no system font is needed to draw. A PNG's text is
//! rasterised from that font. An SVG's text stays text: `<text>` elements
//! with `font-family="DejaVu Sans, sans-serif"` (the font is not embedded),
//! which the viewer renders with its own DejaVu Sans, or with its default
//! sans-serif font when it has none (labels may then come out a little
//! wider or narrower than the space laid out for them).
//!
//! Plots are rendered to bytes (PNG encoded in memory, SVG as a string); the
//! caller writes them with the rest of a run's outputs
//! ([`crate::io::Staging`]), so a failed run leaves no partial file. `path`
//! arguments name the target in error messages only.
//!
//! Everything that is drawn inside a plot area (cells, contours, series,
//! markers) is drawn by this module in pixel space and clipped to the plot
//! rectangle; plotters draws the axes, ticks and labels. (plotters clamps
//! out-of-range points to the border instead of clipping them, which would
//! draw a blown-up series as a flat line along the top.)
//!
//! One file per concern: `figure` what a plot is made of (the public
//! descriptions), `error` why it failed, `output` the entry points and
//! encoding, `text` the font, `axes` ranges, ticks and labels, `geometry`
//! pixel-space mapping, clipping and dashing, `draw` sizes and strokes,
//! `colour` the greys and the colour map, `legend`, `annotations` (markers,
//! notes, titles), `contour` (marching squares), and the two kinds of plot,
//! `heatmap` (with its colour bar) and `line` (line-plot panels).

mod annotations;
mod axes;
mod colour;
mod contour;
mod draw;
mod error;
mod figure;
mod geometry;
mod heatmap;
mod legend;
mod line;
mod output;
mod text;

pub(crate) use axes::fmt_sig;
pub use contour::zero_contour;
pub use error::PlotError;
pub use figure::{ColourScale, Heatmap, LinePlot, Outside, Overlay, OverlayStyle, Series, Shading, XMark};
pub use output::{heatmap_png, line_svg, line_svgs_grid, line_svgs_stacked};

/// Helpers of the tests of every file here.
#[cfg(test)]
mod test_support {
    use std::path::Path;

    pub(super) const PNG_SIGNATURE: &[u8] = &[0x89, b'P', b'N', b'G', b'\r', b'\n', 0x1a, b'\n'];

    /// Set CSPR_PLOT_DIR to also keep a copy of the test images there (for looking at them).
    pub(super) fn keep(p: &Path) {
        if let Ok(dir) = std::env::var("CSPR_PLOT_DIR") {
            let _ = std::fs::create_dir_all(&dir);
            if let Some(name) = p.file_name() {
                let _ = std::fs::copy(p, Path::new(&dir).join(name));
            }
        }
    }

    pub(super) fn linspace(a: f64, b: f64, n: usize) -> Vec<f64> {
        (0..n).map(|i| a + (b - a) * i as f64 / (n - 1) as f64).collect()
    }
}
