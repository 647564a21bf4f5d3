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

use std::collections::HashMap;
use std::path::Path;
use std::sync::OnceLock;

use plotters::coord::ranged1d::{KeyPointHint, NoDefaultFormatting, Ranged, ValueFormatter};
use plotters::coord::Shift;
use plotters::prelude::*;
use plotters::style::text_anchor::{HPos, Pos, VPos};
use plotters::style::FontTransform;

/// The embedded font (DejaVu Sans, free licence: assets/DejaVuSans.LICENSE).
static FONT_BYTES: &[u8] = include_bytes!("../assets/DejaVuSans.ttf");
/// The family name the font is registered under, which the SVG backend
/// writes verbatim as each `<text>`'s `font-family`: a CSS font list, so a
/// viewer uses DejaVu Sans (whose metrics the layout used) when it has it
/// and its generic sans-serif otherwise.
const FONT: &str = "DejaVu Sans, sans-serif";

/// Smallest and largest accepted image side, pixels.
const MIN_SIZE: (u32, u32) = (200, 150);
const MAX_SIDE: u32 = 16384;
/// SVGs are drawn in a coordinate system this many times finer than shown.
const SVG_OVERSAMPLE: u32 = 2;

/// Neutral grey for singular / undefined (non-finite) cells.
const UNDEFINED_GREY: RGBColor = RGBColor(150, 150, 150);
const DARK_GREY: RGBColor = RGBColor(70, 70, 70);
const GRID_GREY: RGBColor = RGBColor(222, 222, 222);
const MINOR_GREY: RGBColor = RGBColor(240, 240, 240);
const HATCH_GREY: RGBColor = RGBColor(120, 120, 120);

/// How heatmap values are mapped to colours.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum ColourScale {
    /// The value itself.
    #[default]
    Linear,
    /// log10 of the value, for indices that blow up near singularities.
    /// Values <= 0 get the lowest colour (and the colour bar shows a
    /// "below range" triangle).
    Log,
}

/// Line style of an overlay contour or a series.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum OverlayStyle {
    /// A continuous line.
    #[default]
    Solid,
    /// A dashed line (dashes measured in pixels along the curve).
    Dashed,
}

/// A curve drawn over a heatmap: the zero-level contour of `field`.
#[derive(Debug, Clone)]
pub struct Overlay {
    /// Legend text.
    pub label: String,
    /// Line colour (RGB).
    pub colour: (u8, u8, u8),
    /// Same nx*ny grid as the heatmap, row-major: index = iy*nx + ix.
    /// Non-finite samples give no crossing.
    pub field: Vec<f64>,
    /// Solid or dashed.
    pub style: OverlayStyle,
}

/// A colour map of a scalar on a regular grid, with overlays and markers.
#[derive(Debug, Clone)]
pub struct Heatmap<'a> {
    /// Title, drawn on top.
    pub title: String,
    /// Horizontal axis label, with unit, e.g. `"x [mm]"`.
    pub x_label: String,
    /// Vertical axis label, with unit.
    pub y_label: String,
    /// Colour-bar label, with unit, e.g. "sigma_r [rad/mm]".
    pub colour_label: String,
    /// First and last cell centre along x (inclusive).
    pub x: (f64, f64),
    /// First and last cell centre along y (inclusive).
    pub y: (f64, f64),
    /// Number of cells along x (at least 2).
    pub nx: usize,
    /// Number of cells along y (at least 2).
    pub ny: usize,
    /// nx*ny values, row-major (iy*nx + ix), cell centres at
    /// linspace(x.0, x.1, nx) and linspace(y.0, y.1, ny). Non-finite values
    /// (singular, undefined) are drawn in a neutral grey and listed in the
    /// legend as "singular / undefined".
    pub values: &'a [f64],
    /// false = outside the region of interest: drawn lighter and hatched.
    /// The colour range is taken from the cells inside when there are any.
    pub mask: Option<&'a [bool]>,
    /// Linear or log10 colour scale.
    pub scale: ColourScale,
    /// Zero-level contours drawn over the map.
    pub overlays: Vec<Overlay>,
    /// Labelled points (x, y, label). Short labels (at most 8 characters
    /// each) are written next to the points; otherwise the points are
    /// numbered and the labels listed in the legend. Points off the map are
    /// listed as "(off the plot)".
    pub markers: Vec<(f64, f64, String)>,
}

/// One curve of a line plot.
#[derive(Debug, Clone)]
pub struct Series {
    /// Legend text.
    pub label: String,
    /// Line colour (RGB).
    pub colour: (u8, u8, u8),
    /// Abscissae.
    pub xs: Vec<f64>,
    /// Ordinates, same length as `xs`; non-finite values (and values <= 0 on
    /// a log axis) leave a gap in the line.
    pub ys: Vec<f64>,
    /// Solid or dashed.
    pub style: OverlayStyle,
}

/// Shaded intervals of the x axis of a line plot, across the whole height
/// and under the curves (e.g. the samples outside the static equilibrium
/// workspace), with one legend entry.
#[derive(Debug, Clone, Default)]
pub struct Shading {
    /// Legend text.
    pub label: String,
    /// Fill colour (RGB).
    pub colour: (u8, u8, u8),
    /// (from, to) intervals of x; non-finite ones are skipped. The x range
    /// of the plot covers them.
    pub intervals: Vec<(f64, f64)>,
}

/// A vertical line across a line plot at `x` (e.g. a singularity).
#[derive(Debug, Clone)]
pub struct XMark {
    /// Abscissa (skipped when non-finite; the x range covers it).
    pub x: f64,
    /// Legend text; marks with the same label share one entry.
    pub label: String,
    /// Line colour (RGB).
    pub colour: (u8, u8, u8),
    /// Solid or dashed.
    pub style: OverlayStyle,
}

/// A line plot (one panel).
#[derive(Debug, Clone, Default)]
pub struct LinePlot {
    /// Title, drawn on top.
    pub title: String,
    /// Horizontal axis label, with unit.
    pub x_label: String,
    /// Vertical axis label, with unit.
    pub y_label: String,
    /// The curves.
    pub series: Vec<Series>,
    /// Logarithmic y axis (decade ticks).
    pub log_y: bool,
    /// The same length per pixel on both axes (a drawing, e.g. a robot's
    /// layout): the ranges are widened to match; no clipping of outliers.
    /// Ignored with `log_y`.
    pub equal_aspect: bool,
    /// Show every point: no clipping of the y range at percentiles (which
    /// otherwise keeps a blown-up tail near a singularity from flattening
    /// the rest).
    pub full_range: bool,
    /// Labelled points (x, y, label), e.g. the located minima; labelled
    /// like [`Heatmap::markers`].
    pub markers: Vec<(f64, f64, String)>,
    /// Shaded x intervals, if any.
    pub shading: Option<Shading>,
    /// Vertical lines.
    pub x_marks: Vec<XMark>,
    /// Lines of text under the title (e.g. why something is not drawn).
    pub notes: Vec<String>,
}

/// Why a plot could not be made. Every message names the output file.
#[derive(Debug, thiserror::Error)]
pub enum PlotError {
    /// The input is inconsistent (lengths, ranges, image size).
    #[error("{path}: cannot plot: {reason}")]
    Invalid {
        /// the target file
        path: String,
        /// what is wrong
        reason: String,
    },
    /// The embedded font could not be registered.
    #[error("{path}: cannot plot: the embedded font (assets/DejaVuSans.ttf) is not a valid font")]
    Font {
        /// the target file
        path: String,
    },
    /// plotters failed while drawing.
    #[error("{path}: drawing failed: {message}")]
    Draw {
        /// the target file
        path: String,
        /// plotters' message
        message: String,
    },
    /// The file could not be written (nothing is left behind).
    #[error("{path}: cannot write output: {source}")]
    Write {
        /// the target file
        path: String,
        /// the OS error
        source: std::io::Error,
    },
}

// ---------------------------------------------------------------------------
// public entry points
// ---------------------------------------------------------------------------

/// Render `map` as the bytes of a PNG of `size` (width, height) pixels
/// (`path` names it in errors).
pub fn heatmap_png(path: &Path, map: &Heatmap, size: (u32, u32)) -> Result<Vec<u8>, PlotError> {
    let invalid = |reason: String| PlotError::Invalid {
        path: path.display().to_string(),
        reason,
    };
    check_size(size).map_err(invalid)?;
    validate_heatmap(map).map_err(invalid)?;
    ensure_font(path)?;
    render_png(path, size, |root| draw_heatmap(root, map))
}

/// Render `plot` as an SVG of `size` (width, height) pixels (`path` names
/// it in errors).
pub fn line_svg(path: &Path, plot: &LinePlot, size: (u32, u32)) -> Result<String, PlotError> {
    line_svgs_stacked(path, std::slice::from_ref(plot), size)
}

/// Render `plots` as panels one above the other (each gets an equal share of
/// the height of `size`) into one SVG at `path`, like the paper's Fig. 3
/// (rotational sensitivity on top, translational below).
pub fn line_svgs_stacked(path: &Path, plots: &[LinePlot], size: (u32, u32)) -> Result<String, PlotError> {
    line_svgs_grid(path, plots, 1, size)
}

/// Render `plots` as panels in rows of `columns` (left to right, then top
/// to bottom; each panel gets an equal share of `size`) into one SVG.
pub fn line_svgs_grid(path: &Path, plots: &[LinePlot], columns: usize, size: (u32, u32)) -> Result<String, PlotError> {
    let invalid = |reason: String| PlotError::Invalid {
        path: path.display().to_string(),
        reason,
    };
    if plots.is_empty() || columns == 0 {
        return Err(invalid("no plot to draw (empty list of panels)".into()));
    }
    check_size(size).map_err(invalid)?;
    let columns = columns.min(plots.len());
    let rows = plots.len().div_ceil(columns);
    let panel_w = size.0 / columns as u32;
    let panel_h = size.1 / rows as u32;
    if panel_h < MIN_SIZE.1 || panel_w < MIN_SIZE.0 {
        return Err(invalid(format!(
            "{} panels in {} x {} px leave {panel_w} x {panel_h} px each (at least {} x {} needed)",
            plots.len(),
            size.0,
            size.1,
            MIN_SIZE.0,
            MIN_SIZE.1
        )));
    }
    for p in plots {
        validate_line_plot(p).map_err(invalid)?;
    }
    ensure_font(path)?;
    // drawn at SVG_OVERSAMPLE times the size (plotters' coordinates are whole
    // pixels: this halves the rounding kinks of the curves), shown at `size`
    let k = SVG_OVERSAMPLE;
    render_svg(path, (size.0 * k, size.1 * k), size, |root| {
        for (i, p) in plots.iter().enumerate() {
            let (col, row) = ((i % columns) as u32, (i / columns) as u32);
            let rect = IRect {
                x: (col * panel_w * k) as i32,
                y: (row * panel_h * k) as i32,
                w: panel_w * k,
                h: panel_h * k,
            };
            draw_line_panel(root, rect, p, k)?;
        }
        Ok(())
    })
}

/// The zero-level contour of `field` sampled on the nx*ny grid with nodes at
/// linspace(x.0, x.1, nx) x linspace(y.0, y.1, ny) (row-major, index
/// iy*nx + ix), by marching squares: a crossing lies on each grid edge whose
/// two samples have different signs (>= 0 vs < 0), placed by linear
/// interpolation; an edge with a non-finite sample has no crossing; saddle
/// cells are resolved with the cell-centre mean. Returns polylines in data
/// coordinates, chained through shared edges; a closed loop repeats its first
/// point at the end. Inconsistent input (length, grid smaller than 2 x 2)
/// gives no contour.
pub fn zero_contour(field: &[f64], nx: usize, ny: usize, x: (f64, f64), y: (f64, f64)) -> Vec<Vec<(f64, f64)>> {
    if nx < 2 || ny < 2 || nx.checked_mul(ny) != Some(field.len()) {
        return Vec::new();
    }
    let dx = (x.1 - x.0) / (nx - 1) as f64;
    let dy = (y.1 - y.0) / (ny - 1) as f64;
    let at = |ix: usize, iy: usize| field[iy * nx + ix];
    // edge keys: 2*node for the edge to the right (+x), 2*node+1 for the edge up (+y)
    let mut points: HashMap<usize, (f64, f64)> = HashMap::new();
    let mut crossing = |key: usize, (ix0, iy0): (usize, usize), (ix1, iy1): (usize, usize)| -> Option<usize> {
        let a = at(ix0, iy0);
        let b = at(ix1, iy1);
        if !a.is_finite() || !b.is_finite() || (a >= 0.0) == (b >= 0.0) {
            return None;
        }
        let t = a / (a - b);
        let px = x.0 + (ix0 as f64 + t * (ix1 as f64 - ix0 as f64)) * dx;
        let py = y.0 + (iy0 as f64 + t * (iy1 as f64 - iy0 as f64)) * dy;
        points.entry(key).or_insert((px, py));
        Some(key)
    };
    let mut segments: Vec<(usize, usize)> = Vec::new();
    for iy in 0..ny - 1 {
        for ix in 0..nx - 1 {
            let n = iy * nx + ix;
            let bottom = crossing(2 * n, (ix, iy), (ix + 1, iy));
            let right = crossing(2 * (n + 1) + 1, (ix + 1, iy), (ix + 1, iy + 1));
            let top = crossing(2 * (n + nx), (ix, iy + 1), (ix + 1, iy + 1));
            let left = crossing(2 * n + 1, (ix, iy), (ix, iy + 1));
            let found: Vec<usize> = [bottom, right, top, left].into_iter().flatten().collect();
            match found.len() {
                2 => segments.push((found[0], found[1])),
                4 => {
                    let (b, r, t, l) = (found[0], found[1], found[2], found[3]);
                    let v00 = at(ix, iy);
                    let centre = 0.25 * (v00 + at(ix + 1, iy) + at(ix + 1, iy + 1) + at(ix, iy + 1));
                    if (centre >= 0.0) == (v00 >= 0.0) {
                        // v00 and v11 connect through the centre: cut off v10 and v01
                        segments.push((b, r));
                        segments.push((t, l));
                    } else {
                        segments.push((l, b));
                        segments.push((r, t));
                    }
                }
                _ => {}
            }
        }
    }
    // chain segments through shared edge crossings (each crossing has at most 2)
    let mut by_key: HashMap<usize, Vec<usize>> = HashMap::new();
    for (i, &(a, b)) in segments.iter().enumerate() {
        by_key.entry(a).or_default().push(i);
        by_key.entry(b).or_default().push(i);
    }
    let mut used = vec![false; segments.len()];
    let mut lines = Vec::new();
    for start in 0..segments.len() {
        if used[start] {
            continue;
        }
        used[start] = true;
        let mut chain = std::collections::VecDeque::from([segments[start].0, segments[start].1]);
        let mut closed = false;
        for forward in [true, false] {
            if closed {
                break;
            }
            loop {
                let end = if forward { chain.back() } else { chain.front() };
                let Some(&end) = end else { break };
                let next = by_key
                    .get(&end)
                    .and_then(|segs| segs.iter().copied().find(|&s| !used[s]));
                let Some(s) = next else { break };
                used[s] = true;
                let other = if segments[s].0 == end {
                    segments[s].1
                } else {
                    segments[s].0
                };
                if forward {
                    chain.push_back(other);
                } else {
                    chain.push_front(other);
                }
                if chain.front() == chain.back() {
                    closed = true;
                    break;
                }
            }
        }
        lines.push(chain.iter().filter_map(|k| points.get(k).copied()).collect());
    }
    lines
}

// ---------------------------------------------------------------------------
// validation, font, atomic output
// ---------------------------------------------------------------------------

fn check_size((w, h): (u32, u32)) -> Result<(), String> {
    if w < MIN_SIZE.0 || h < MIN_SIZE.1 || w > MAX_SIDE || h > MAX_SIDE {
        return Err(format!(
            "image size {w} x {h} px is outside {} x {} .. {MAX_SIDE} x {MAX_SIDE}",
            MIN_SIZE.0, MIN_SIZE.1
        ));
    }
    Ok(())
}

fn validate_heatmap(map: &Heatmap) -> Result<(), String> {
    if map.nx < 2 || map.ny < 2 {
        return Err(format!(
            "the grid is {} x {} cells: at least 2 x 2 needed",
            map.nx, map.ny
        ));
    }
    let n = map
        .nx
        .checked_mul(map.ny)
        .ok_or_else(|| format!("the grid {} x {} is too large", map.nx, map.ny))?;
    if map.values.len() != n {
        return Err(format!(
            "values has {} entries, the {} x {} grid needs {n}",
            map.values.len(),
            map.nx,
            map.ny
        ));
    }
    if let Some(m) = map.mask {
        if m.len() != n {
            return Err(format!("mask has {} entries, the grid needs {n}", m.len()));
        }
    }
    for o in &map.overlays {
        if o.field.len() != n {
            return Err(format!(
                "overlay '{}' has {} samples, the grid needs {n}",
                o.label,
                o.field.len()
            ));
        }
    }
    for (name, r) in [("x", map.x), ("y", map.y)] {
        if !(r.0.is_finite() && r.1.is_finite() && r.0 < r.1) {
            return Err(format!("the {name} range {:?} must be finite and increasing", r));
        }
    }
    Ok(())
}

fn validate_line_plot(p: &LinePlot) -> Result<(), String> {
    for s in &p.series {
        if s.xs.len() != s.ys.len() {
            return Err(format!(
                "series '{}' of plot '{}' has {} x values and {} y values",
                s.label,
                p.title,
                s.xs.len(),
                s.ys.len()
            ));
        }
    }
    Ok(())
}

/// Register the embedded font once (plotters' font table is global).
fn ensure_font(path: &Path) -> Result<(), PlotError> {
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

fn path_str(path: &Path) -> String {
    path.display().to_string()
}

/// Render with `draw` into an RGB buffer of `size` pixels and encode it as
/// PNG in memory.
fn render_png<F>(path: &Path, size: (u32, u32), draw: F) -> Result<Vec<u8>, PlotError>
where
    F: FnOnce(&DrawingArea<BitMapBackend, Shift>) -> Result<(), String>,
{
    use image::ImageEncoder;
    let draw_err = |message: String| PlotError::Draw {
        path: path_str(path),
        message,
    };
    let mut rgb = vec![0u8; size.0 as usize * size.1 as usize * 3];
    {
        let root = BitMapBackend::with_buffer(&mut rgb, size).into_drawing_area();
        draw(&root).map_err(draw_err)?;
        root.present().map_err(|e| draw_err(e.to_string()))?;
    }
    let mut png = Vec::new();
    image::codecs::png::PngEncoder::new(&mut png)
        .write_image(&rgb, size.0, size.1, image::ColorType::Rgb8)
        .map_err(|e| draw_err(format!("PNG encoding failed: {e}")))?;
    Ok(png)
}

/// Render with `draw` into an SVG string of `size` user units, shown as
/// `shown` pixels (the viewBox keeps `size`).
fn render_svg<F>(path: &Path, size: (u32, u32), shown: (u32, u32), draw: F) -> Result<String, PlotError>
where
    F: FnOnce(&DrawingArea<SVGBackend, Shift>) -> Result<(), String>,
{
    let mut svg = String::new();
    {
        let root = SVGBackend::with_string(&mut svg, size).into_drawing_area();
        draw(&root).map_err(|message| PlotError::Draw {
            path: path_str(path),
            message,
        })?;
        root.present().map_err(|e| PlotError::Draw {
            path: path_str(path),
            message: e.to_string(),
        })?;
    }
    Ok(svg.replacen(
        &format!("width=\"{}\" height=\"{}\"", size.0, size.1),
        &format!("width=\"{}\" height=\"{}\"", shown.0, shown.1),
        1,
    ))
}

// ---------------------------------------------------------------------------
// numbers: ranges, ticks, labels
// ---------------------------------------------------------------------------

/// A value range chosen from data, maybe clipped at percentiles.
#[derive(Debug, Clone, Copy)]
struct DataRange {
    lo: f64,
    hi: f64,
    clipped_lo: bool,
    clipped_hi: bool,
    min: f64,
    max: f64,
}

/// Range of finite `vals`: [min, max], except that a tail reaching beyond the
/// bulk ([q, 1-q] quantiles, spread s) by more than `trigger`*s is clipped to
/// the quantile plus `keep`*s. Fewer than 20 values are never clipped.
fn robust_range(vals: &mut [f64], q: f64, trigger: f64, keep: f64) -> Option<DataRange> {
    if vals.is_empty() {
        return None;
    }
    vals.sort_by(f64::total_cmp);
    let n = vals.len();
    let (min, max) = (vals[0], vals[n - 1]);
    let mut r = DataRange {
        lo: min,
        hi: max,
        clipped_lo: false,
        clipped_hi: false,
        min,
        max,
    };
    if n >= 20 {
        let quant = |p: f64| vals[((p * (n - 1) as f64).round() as usize).min(n - 1)];
        let (qlo, qhi) = (quant(q), quant(1.0 - q));
        let spread = qhi - qlo;
        if spread > 0.0 {
            if max > qhi + trigger * spread {
                r.hi = qhi + keep * spread;
                r.clipped_hi = true;
            }
            if min < qlo - trigger * spread {
                r.lo = qlo - keep * spread;
                r.clipped_lo = true;
            }
        }
    }
    if r.hi <= r.lo {
        let d = if r.lo != 0.0 { 0.05 * r.lo.abs() } else { 0.5 };
        r.lo -= d;
        r.hi += d;
    }
    Some(r)
}

/// An axis: range (in plotted, maybe log10, coordinates), ticks and labels.
#[derive(Debug, Clone)]
struct Axis {
    lo: f64,
    hi: f64,
    ticks: Vec<f64>,
    minor: Vec<f64>,
    /// coordinates are log10 of the value
    log: bool,
    /// log axis with ticks at decades only
    decades: bool,
    /// linear tick step (for label precision)
    step: f64,
    /// labels in scientific notation
    sci: bool,
}

fn nice_step(span: f64, target: usize) -> f64 {
    let raw = span / target.max(1) as f64;
    let mag = 10f64.powf(raw.log10().floor());
    let f = raw / mag;
    let nice = if f <= 1.0 {
        1.0
    } else if f <= 2.0 {
        2.0
    } else if f <= 5.0 {
        5.0
    } else {
        10.0
    };
    nice * mag
}

fn linear_ticks(lo: f64, hi: f64, target: usize) -> (Vec<f64>, f64) {
    let step = nice_step(hi - lo, target);
    if !(step.is_finite() && step > 0.0) {
        return (vec![lo, hi], hi - lo);
    }
    let first = (lo / step - 1e-9).ceil() as i64;
    let last = (hi / step + 1e-9).floor() as i64;
    let ticks = (first..=last.min(first.saturating_add(100)))
        .map(|k| {
            let v = k as f64 * step;
            if v.abs() < step * 1e-9 {
                0.0
            } else {
                v
            }
        })
        .collect();
    (ticks, step)
}

fn linear_axis(lo: f64, hi: f64, target: usize) -> Axis {
    let (ticks, step) = linear_ticks(lo, hi, target);
    let big = ticks.iter().fold(0f64, |m, t| m.max(t.abs()));
    Axis {
        lo,
        hi,
        ticks,
        minor: Vec::new(),
        log: false,
        decades: false,
        step,
        sci: big >= 1e5 || (big > 0.0 && big < 1e-3),
    }
}

/// An axis over log10 coordinates [lo, hi].
fn log_axis(lo: f64, hi: f64, target: usize) -> Axis {
    let k0 = (lo - 1e-9).ceil() as i64;
    let k1 = (hi + 1e-9).floor() as i64;
    let count = (k1 - k0 + 1).max(0) as usize;
    let mut axis = Axis {
        lo,
        hi,
        ticks: Vec::new(),
        minor: Vec::new(),
        log: true,
        decades: false,
        step: 1.0,
        sci: false,
    };
    if hi - lo >= 2.5 && count >= 2 {
        let stride = count.div_ceil(target.max(2)).max(1) as i64;
        axis.decades = true;
        axis.ticks = (k0..=k1)
            .filter(|k| k.rem_euclid(stride) == 0)
            .map(|k| k as f64)
            .collect();
        if axis.ticks.len() < 2 {
            axis.ticks = vec![k0 as f64, k1 as f64];
        }
        if stride == 1 && count <= 12 {
            for k in (k0 - 1)..=k1 {
                for m in 2..=9 {
                    let t = k as f64 + (m as f64).log10();
                    if t > lo && t < hi {
                        axis.minor.push(t);
                    }
                }
            }
        }
        return axis;
    }
    // less than 2.5 decades: ticks at 1, 2, 5 x 10^k (plain numbers), minor
    // ticks at the other multiples; less than ~3 such ticks: linear ticks of the value
    let mut ticks = Vec::new();
    for k in (k0 - 1)..=(k1 + 1) {
        for m in 1..=9 {
            let t = k as f64 + (m as f64).log10();
            if t >= lo - 1e-9 && t <= hi + 1e-9 {
                if [1, 2, 5].contains(&m) {
                    ticks.push(t);
                } else {
                    axis.minor.push(t);
                }
            }
        }
    }
    if ticks.len() < 3 {
        axis.minor.clear();
        let (vt, _) = linear_ticks(10f64.powf(lo), 10f64.powf(hi), target);
        ticks = vt.into_iter().filter(|v| *v > 0.0).map(f64::log10).collect();
    }
    axis.ticks = ticks;
    axis
}

/// The axis as a plotters coordinate: linear in the plotted coordinate, with
/// exactly our ticks (bold) and minor ticks (light), labelled by `label`.
impl Ranged for Axis {
    type FormatOption = NoDefaultFormatting;
    type ValueType = f64;

    fn map(&self, v: &f64, limit: (i32, i32)) -> i32 {
        let t = (v - self.lo) / (self.hi - self.lo);
        let len = (limit.1 - limit.0) as f64;
        if len >= 0.0 {
            limit.0 + (len * t + 1e-3).floor() as i32
        } else {
            limit.0 + (len * t - 1e-3).ceil() as i32
        }
    }
    fn key_points<Hint: KeyPointHint>(&self, hint: Hint) -> Vec<f64> {
        if hint.weight().allow_light_points() {
            self.minor.clone()
        } else {
            self.ticks.clone()
        }
    }
    fn range(&self) -> std::ops::Range<f64> {
        self.lo..self.hi
    }
}

impl ValueFormatter<f64> for Axis {
    fn format(v: &f64) -> String {
        fmt_sig(*v, 3)
    }
    fn format_ext(&self, v: &f64) -> String {
        self.label(*v)
    }
}

impl Axis {
    fn label(&self, t: f64) -> String {
        if self.log {
            if self.decades {
                format!("10{}", superscript(t.round() as i64))
            } else {
                fmt_sig(10f64.powf(t), 3)
            }
        } else {
            fmt_tick(t, self.step, self.sci)
        }
    }
}

fn superscript(k: i64) -> String {
    const DIGITS: [char; 10] = ['⁰', '¹', '²', '³', '⁴', '⁵', '⁶', '⁷', '⁸', '⁹'];
    k.to_string()
        .chars()
        .map(|c| match c {
            '-' => '⁻',
            d => d.to_digit(10).map_or(d, |i| DIGITS[i as usize]),
        })
        .collect()
}

fn trim_zeros(s: String) -> String {
    if s.contains('.') {
        s.trim_end_matches('0').trim_end_matches('.').to_string()
    } else {
        s
    }
}

/// A tick label with the precision of the tick step.
fn fmt_tick(v: f64, step: f64, sci: bool) -> String {
    if v == 0.0 || v.abs() < step * 1e-9 {
        return "0".into();
    }
    if !v.is_finite() {
        return format!("{v}");
    }
    if sci {
        // the exponent form of the formatter, not v / 10^exp (which overflows
        // for subnormal v and printed "infe-324")
        let exp = v.abs().log10().floor();
        let digits = (exp - step.log10().floor()).clamp(0.0, 4.0) as usize;
        let s = format!("{v:.digits$e}");
        match s.split_once('e') {
            Some((m, e)) => format!("{}e{e}", trim_zeros(m.to_string())),
            None => s,
        }
    } else {
        let decimals = (-(step.log10() + 1e-9).floor()).clamp(0.0, 10.0) as usize;
        format!("{v:.decimals$}")
    }
}

/// `v` with about `sig` significant digits, scientific when very large/small.
pub(crate) fn fmt_sig(v: f64, sig: usize) -> String {
    if !v.is_finite() {
        return format!("{v}");
    }
    let a = v.abs();
    if a == 0.0 {
        return "0".into();
    }
    if !(1e-3..1e5).contains(&a) {
        let s = format!("{:.*e}", sig.saturating_sub(1), v);
        return match s.split_once('e') {
            Some((m, e)) => format!("{}e{e}", trim_zeros(m.to_string())),
            None => s,
        };
    }
    let decimals = (sig as f64 - 1.0 - a.log10().floor()).clamp(0.0, 8.0) as usize;
    trim_zeros(format!("{v:.decimals$}"))
}

// ---------------------------------------------------------------------------
// pixel-space geometry: mapping, clipping, dashing
// ---------------------------------------------------------------------------

/// An integer pixel rectangle (absolute backend coordinates).
#[derive(Debug, Clone, Copy)]
struct IRect {
    x: i32,
    y: i32,
    w: u32,
    h: u32,
}

/// A pixel rectangle for clipping, y down.
#[derive(Debug, Clone, Copy)]
struct PixRect {
    x0: f64,
    x1: f64,
    y0: f64,
    y1: f64,
}

/// Affine map from plotted coordinates to pixels, with the same corner
/// pixels as the plotters chart it was taken from.
#[derive(Debug, Clone, Copy)]
struct Frame {
    x: (f64, f64),
    y: (f64, f64),
    px: (f64, f64),
    py: (f64, f64),
}

impl Frame {
    fn from_chart<DB: DrawingBackend, X, Y>(chart: &ChartContext<DB, Cartesian2d<X, Y>>, x: &Axis, y: &Axis) -> Self
    where
        X: Ranged<ValueType = f64>,
        Y: Ranged<ValueType = f64>,
    {
        let a = chart.backend_coord(&(x.lo, y.lo));
        let b = chart.backend_coord(&(x.hi, y.hi));
        Frame {
            x: (x.lo, x.hi),
            y: (y.lo, y.hi),
            px: (a.0 as f64, b.0 as f64),
            py: (a.1 as f64, b.1 as f64),
        }
    }
    fn px_of(&self, x: f64, y: f64) -> (f64, f64) {
        (
            self.px.0 + (x - self.x.0) / (self.x.1 - self.x.0) * (self.px.1 - self.px.0),
            self.py.0 + (y - self.y.0) / (self.y.1 - self.y.0) * (self.py.1 - self.py.0),
        )
    }
    fn data_at(&self, px: f64, py: f64) -> (f64, f64) {
        (
            self.x.0 + (px - self.px.0) / (self.px.1 - self.px.0) * (self.x.1 - self.x.0),
            self.y.0 + (py - self.py.0) / (self.py.1 - self.py.0) * (self.y.1 - self.y.0),
        )
    }
    fn rect(&self) -> PixRect {
        PixRect {
            x0: self.px.0.min(self.px.1),
            x1: self.px.0.max(self.px.1),
            y0: self.py.0.min(self.py.1),
            y1: self.py.0.max(self.py.1),
        }
    }
}

impl PixRect {
    fn contains(&self, (x, y): (f64, f64)) -> bool {
        x >= self.x0 && x <= self.x1 && y >= self.y0 && y <= self.y1
    }
}

type Pt = (f64, f64);

/// Liang-Barsky: the part of segment a-b inside `r`, with the parameters
/// (t0, t1) of its ends along a-b.
fn clip_segment(a: Pt, b: Pt, r: &PixRect) -> Option<(Pt, Pt, f64, f64)> {
    if ![a.0, a.1, b.0, b.1].iter().all(|v| v.is_finite()) {
        return None;
    }
    let (dx, dy) = (b.0 - a.0, b.1 - a.1);
    let (mut t0, mut t1) = (0.0f64, 1.0f64);
    for (p, q) in [(-dx, a.0 - r.x0), (dx, r.x1 - a.0), (-dy, a.1 - r.y0), (dy, r.y1 - a.1)] {
        if p == 0.0 {
            if q < 0.0 {
                return None;
            }
        } else {
            let t = q / p;
            if p < 0.0 {
                t0 = t0.max(t);
            } else {
                t1 = t1.min(t);
            }
        }
    }
    if t0 > t1 {
        return None;
    }
    let at = |t: f64| (a.0 + t * dx, a.1 + t * dy);
    Some((at(t0), at(t1), t0, t1))
}

/// The parts of a polyline inside `r`.
fn clip_polyline(pts: &[Pt], r: &PixRect) -> Vec<Vec<Pt>> {
    let mut out: Vec<Vec<Pt>> = Vec::new();
    let mut current: Vec<Pt> = Vec::new();
    for w in pts.windows(2) {
        match clip_segment(w[0], w[1], r) {
            Some((p, q, t0, t1)) => {
                if current.is_empty() || t0 > 0.0 {
                    if current.len() >= 2 {
                        out.push(std::mem::take(&mut current));
                    }
                    current = vec![p];
                }
                current.push(q);
                if t1 < 1.0 {
                    out.push(std::mem::take(&mut current));
                }
            }
            None => {
                if current.len() >= 2 {
                    out.push(std::mem::take(&mut current));
                }
                current.clear();
            }
        }
    }
    if current.len() >= 2 {
        out.push(current);
    }
    out
}

/// Cut a pixel-space polyline into dashes of `on` px separated by `off` px.
fn dash_polyline(pts: &[Pt], on: f64, off: f64) -> Vec<Vec<Pt>> {
    let mut out = Vec::new();
    let mut drawing = true;
    let mut left = on;
    let mut current = match pts.first() {
        Some(&p) => vec![p],
        None => return out,
    };
    for w in pts.windows(2) {
        let (a, b) = (w[0], w[1]);
        let len = ((b.0 - a.0).powi(2) + (b.1 - a.1).powi(2)).sqrt();
        let mut pos = 0.0;
        while len - pos > left {
            pos += left;
            let t = pos / len;
            let p = (a.0 + t * (b.0 - a.0), a.1 + t * (b.1 - a.1));
            if drawing {
                current.push(p);
                out.push(std::mem::take(&mut current));
                left = off;
            } else {
                current = vec![p];
                left = on;
            }
            drawing = !drawing;
        }
        left -= len - pos;
        if drawing {
            current.push(b);
        }
    }
    if drawing && current.len() >= 2 {
        out.push(current);
    }
    out
}

/// Drop points closer than `min_px` to the last kept one (keeps both ends):
/// a dense curve rounded to whole pixels would otherwise look jagged (the
/// thick-line outline of plotters puts miter spikes at the tiny kinks).
fn simplify(pts: &[Pt], min_px: f64) -> Vec<Pt> {
    let mut out: Vec<Pt> = Vec::with_capacity(pts.len());
    for (i, &p) in pts.iter().enumerate() {
        let far = out
            .last()
            .is_none_or(|q: &Pt| (p.0 - q.0).powi(2) + (p.1 - q.1).powi(2) >= min_px * min_px);
        if far || i + 1 == pts.len() {
            out.push(p);
        }
    }
    out
}

fn rgb(c: (u8, u8, u8)) -> RGBColor {
    RGBColor(c.0, c.1, c.2)
}

fn ipt(p: Pt) -> (i32, i32) {
    (p.0.round() as i32, p.1.round() as i32)
}

fn de<E: std::fmt::Display>(e: E) -> String {
    e.to_string()
}

/// Draw a pixel-space polyline, clipped to `clip`, solid or dashed; with an
/// optional white halo underneath for contrast on dark backgrounds.
#[allow(clippy::too_many_arguments)]
fn stroke<DB: DrawingBackend>(
    root: &DrawingArea<DB, Shift>,
    pts: &[Pt],
    clip: &PixRect,
    colour: RGBColor,
    width: u32,
    style: OverlayStyle,
    halo: bool,
    z: &Sizes,
) -> Result<(), String> {
    let min_px = if z.raster { 3.0 } else { 0.75 * z.s };
    let mut pieces: Vec<Vec<Pt>> = clip_polyline(pts, clip).iter().map(|p| simplify(p, min_px)).collect();
    if style == OverlayStyle::Dashed {
        pieces = pieces
            .iter()
            .flat_map(|p| dash_polyline(p, 10.0 * z.s, 8.0 * z.s))
            .collect();
    }
    if z.raster {
        let passes: &[(RGBColor, u32)] = if halo {
            &[(WHITE, width + 2), (colour, width)]
        } else {
            &[(colour, width)]
        };
        for &(c, wd) in passes {
            for p in &pieces {
                thick_polyline(root, p, c, wd)?;
            }
        }
        return Ok(());
    }
    let passes: &[(RGBColor, u32)] = if halo {
        &[(WHITE, width + 2), (colour, width)]
    } else {
        &[(colour, width)]
    };
    for &(c, wd) in passes {
        for p in &pieces {
            let ip: Vec<(i32, i32)> = p.iter().map(|&q| ipt(q)).collect();
            root.draw(&PathElement::new(ip, c.stroke_width(wd))).map_err(de)?;
        }
    }
    Ok(())
}

/// A thick polyline for a bitmap: one filled quad per segment and a disc at
/// every vertex (round joins and caps). plotters' own thick paths use miter
/// joins, which spike at the small kinks of a dense, pixel-rounded curve.
fn thick_polyline<DB: DrawingBackend>(
    root: &DrawingArea<DB, Shift>,
    pts: &[Pt],
    c: RGBColor,
    width: u32,
) -> Result<(), String> {
    if width <= 1 {
        let ip: Vec<(i32, i32)> = pts.iter().map(|&q| ipt(q)).collect();
        return root.draw(&PathElement::new(ip, c.stroke_width(1))).map_err(de);
    }
    let r = width as f64 / 2.0;
    for w in pts.windows(2) {
        let (a, b) = (w[0], w[1]);
        let (dx, dy) = (b.0 - a.0, b.1 - a.1);
        let l = (dx * dx + dy * dy).sqrt();
        if l < 1e-9 {
            continue;
        }
        let n = (-dy / l * r, dx / l * r);
        let quad = vec![
            ipt((a.0 + n.0, a.1 + n.1)),
            ipt((b.0 + n.0, b.1 + n.1)),
            ipt((b.0 - n.0, b.1 - n.1)),
            ipt((a.0 - n.0, a.1 - n.1)),
        ];
        root.draw(&Polygon::new(quad, c.filled())).map_err(de)?;
    }
    let disc = (r - 0.5).round().max(1.0) as i32;
    for &p in pts {
        root.draw(&Circle::new(ipt(p), disc, c.filled())).map_err(de)?;
    }
    Ok(())
}

// ---------------------------------------------------------------------------
// text, legend, markers
// ---------------------------------------------------------------------------

fn font(size: f64) -> TextStyle<'static> {
    TextStyle::from((FONT, size).into_font()).color(&BLACK)
}

fn text_size<DB: DrawingBackend>(root: &DrawingArea<DB, Shift>, text: &str, size: f64) -> (u32, u32) {
    root.estimate_text_size(text, &font(size))
        .unwrap_or(((text.chars().count() as f64 * size * 0.6) as u32, size as u32))
}

fn max_text_w<DB: DrawingBackend>(root: &DrawingArea<DB, Shift>, texts: &[String], size: f64) -> u32 {
    texts.iter().map(|t| text_size(root, t, size).0).max().unwrap_or(0)
}

/// Font sizes and line widths for one panel, scaled with its size.
#[derive(Debug, Clone, Copy)]
struct Sizes {
    s: f64,
    /// drawing into a bitmap (thick lines drawn by `thick_polyline`)
    raster: bool,
    title: f64,
    label: f64,
    tick: f64,
    legend: f64,
}

impl Sizes {
    fn for_panel(w: u32, h: u32, raster: bool) -> Self {
        let s = ((w as f64 * h as f64).sqrt() / 700.0).clamp(0.8, 2.0);
        Sizes {
            s,
            raster,
            title: 20.0 * s,
            label: 16.0 * s,
            tick: 14.0 * s,
            legend: 14.0 * s,
        }
    }
    /// The same sizes in a coordinate system `k` times finer.
    fn scaled(mut self, k: u32) -> Self {
        let k = k as f64;
        self.s *= k;
        self.title *= k;
        self.label *= k;
        self.tick *= k;
        self.legend *= k;
        self
    }
    fn px(&self, v: f64) -> i32 {
        (v * self.s).round() as i32
    }
    /// Width of thin lines (frames, ticks).
    fn thin(&self) -> u32 {
        self.s.round().max(1.0) as u32
    }
    fn line(&self) -> u32 {
        (2.0 * self.s).round().max(1.0) as u32
    }
}

enum Swatch {
    Line(RGBColor, OverlayStyle),
    Patch(RGBColor, bool),
    Marker,
}

struct LegendEntry {
    swatch: Swatch,
    text: String,
}

/// Markers are numbered on the plot (and explained in the legend) when any
/// label is long; short labels are written next to the points themselves.
fn markers_numbered(markers: &[(f64, f64, String)]) -> bool {
    markers.iter().any(|m| m.2.chars().count() > 8)
}

/// Legend entries of the markers: all of them when numbered, else only
/// those that are off the plot.
fn marker_entries(markers: &[(f64, f64, String)], shown: &[bool]) -> Vec<LegendEntry> {
    let numbered = markers_numbered(markers);
    markers
        .iter()
        .zip(shown)
        .enumerate()
        .filter(|(_, (_, &on))| numbered || !on)
        .map(|(i, ((_, _, label), &on))| LegendEntry {
            swatch: Swatch::Marker,
            text: match (numbered, on) {
                (true, true) => format!("{}: {label}", i + 1),
                (true, false) => format!("{}: {label} (off the plot)", i + 1),
                (false, _) => format!("{label} (off the plot)"),
            },
        })
        .collect()
}

/// Greedy rows of legend entries within `width`; returns per entry
/// (row, x offset within its row) and per row its total width.
fn legend_rows<DB: DrawingBackend>(
    root: &DrawingArea<DB, Shift>,
    entries: &[LegendEntry],
    width: u32,
    z: &Sizes,
) -> (Vec<(usize, i32)>, Vec<i32>) {
    let sw = z.px(30.0) + z.px(6.0);
    let gap = z.px(22.0);
    let mut place = Vec::new();
    let mut rows: Vec<i32> = Vec::new();
    let mut x = 0;
    for e in entries {
        let w = sw + text_size(root, &e.text, z.legend).0 as i32;
        if rows.is_empty() || (x > 0 && x + w > width as i32) {
            rows.push(0);
            x = 0;
        }
        let row = rows.len() - 1;
        place.push((row, x));
        x += w + gap;
        rows[row] = x - gap;
    }
    (place, rows)
}

fn legend_height<DB: DrawingBackend>(
    root: &DrawingArea<DB, Shift>,
    entries: &[LegendEntry],
    width: u32,
    z: &Sizes,
) -> u32 {
    if entries.is_empty() {
        return 0;
    }
    let (_, rows) = legend_rows(root, entries, width, z);
    (rows.len() as f64 * z.legend * 1.6 + z.legend * 0.8).ceil() as u32
}

fn draw_legend<DB: DrawingBackend>(
    root: &DrawingArea<DB, Shift>,
    entries: &[LegendEntry],
    area: IRect,
    z: &Sizes,
) -> Result<(), String> {
    if entries.is_empty() {
        return Ok(());
    }
    let (place, rows) = legend_rows(root, entries, area.w, z);
    let row_h = z.legend * 1.6;
    let sw = z.px(30.0);
    for (e, &(row, x)) in entries.iter().zip(&place) {
        let x0 = area.x + (area.w as i32 - rows[row]) / 2 + x;
        let yc = area.y + (z.legend * 0.4 + row_h * (row as f64 + 0.5)).round() as i32;
        match e.swatch {
            Swatch::Line(c, style) => {
                let pts = [(x0 as f64, yc as f64), ((x0 + sw) as f64, yc as f64)];
                let clip = PixRect {
                    x0: x0 as f64 - 1.0,
                    x1: (x0 + sw) as f64 + 1.0,
                    y0: yc as f64 - 5.0,
                    y1: yc as f64 + 5.0,
                };
                // a light line (e.g. white on the map) gets a dark backing
                if 0.299 * c.0 as f64 + 0.587 * c.1 as f64 + 0.114 * c.2 as f64 > 190.0 {
                    let h = z.px(5.0);
                    root.draw(&Rectangle::new(
                        [(x0 - z.px(2.0), yc - h), (x0 + sw + z.px(2.0), yc + h)],
                        RGBColor(90, 90, 90).filled(),
                    ))
                    .map_err(de)?;
                }
                stroke(root, &pts, &clip, c, z.line() + 1, style, false, z)?;
            }
            Swatch::Patch(c, hatched) => {
                let h = z.px(7.0);
                let (a, b) = ((x0 + z.px(3.0), yc - h), (x0 + sw - z.px(3.0), yc + h));
                root.draw(&Rectangle::new([a, b], c.filled())).map_err(de)?;
                if hatched {
                    hatch_rect(root, a, b)?;
                }
                root.draw(&Rectangle::new([a, b], DARK_GREY.stroke_width(z.thin())))
                    .map_err(de)?;
            }
            Swatch::Marker => draw_marker_symbol(root, (x0 + sw / 2, yc), z)?,
        }
        let style = font(z.legend).pos(Pos::new(HPos::Left, VPos::Center));
        root.draw_text(&e.text, &style, (x0 + sw + z.px(6.0), yc)).map_err(de)?;
    }
    Ok(())
}

fn hatch_rect<DB: DrawingBackend>(root: &DrawingArea<DB, Shift>, a: (i32, i32), b: (i32, i32)) -> Result<(), String> {
    for y in a.1..=b.1 {
        for x in a.0..=b.0 {
            if hatch_at(x, y) {
                root.draw_pixel((x, y), &HATCH_GREY).map_err(de)?;
            }
        }
    }
    Ok(())
}

fn hatch_at(x: i32, y: i32) -> bool {
    (x + y).rem_euclid(7) == 0
}

fn draw_marker_symbol<DB: DrawingBackend>(
    root: &DrawingArea<DB, Shift>,
    c: (i32, i32),
    z: &Sizes,
) -> Result<(), String> {
    let r = z.px(5.0).max(3);
    root.draw(&Circle::new(c, r, WHITE.filled())).map_err(de)?;
    root.draw(&Circle::new(c, r, BLACK.stroke_width(z.line())))
        .map_err(de)?;
    root.draw(&Circle::new(c, z.px(1.2).max(1), BLACK.filled()))
        .map_err(de)?;
    Ok(())
}

/// Numbered markers in pixel space (those outside `clip` are skipped).
fn draw_markers<DB: DrawingBackend>(
    root: &DrawingArea<DB, Shift>,
    markers: &[(f64, f64, String)],
    to_px: impl Fn(f64, f64) -> Option<Pt>,
    clip: &PixRect,
    z: &Sizes,
) -> Result<(), String> {
    let numbered = markers_numbered(markers);
    for (i, (mx, my, label)) in markers.iter().enumerate() {
        let Some(p) = to_px(*mx, *my).filter(|&p| clip.contains(p)) else {
            continue;
        };
        let c = ipt(p);
        draw_marker_symbol(root, c, z)?;
        // number (or short label) in a small white box, up and right of the
        // point (left / below when near the edge)
        let num = if numbered { format!("{}", i + 1) } else { label.clone() };
        let (tw, th) = text_size(root, &num, z.tick);
        let pad = z.px(2.0);
        let right = (c.0 + z.px(7.0) + tw as i32 + 2 * pad) as f64 <= clip.x1;
        let x0 = if right {
            c.0 + z.px(7.0)
        } else {
            c.0 - z.px(7.0) - tw as i32 - 2 * pad
        };
        let up = (c.1 - z.px(7.0) - th as i32 - 2 * pad) as f64 >= clip.y0;
        let y0 = if up {
            c.1 - z.px(7.0) - th as i32 - 2 * pad
        } else {
            c.1 + z.px(7.0)
        };
        let (a, b) = ((x0, y0), (x0 + tw as i32 + 2 * pad, y0 + th as i32 + 2 * pad));
        root.draw(&Rectangle::new([a, b], WHITE.filled())).map_err(de)?;
        root.draw(&Rectangle::new([a, b], BLACK.stroke_width(z.thin())))
            .map_err(de)?;
        let style = font(z.tick).pos(Pos::new(HPos::Center, VPos::Center));
        root.draw_text(&num, &style, ((a.0 + b.0) / 2, (a.1 + b.1) / 2))
            .map_err(de)?;
    }
    Ok(())
}

fn draw_centred_note<DB: DrawingBackend>(
    root: &DrawingArea<DB, Shift>,
    text: &str,
    r: &PixRect,
    z: &Sizes,
) -> Result<(), String> {
    let (tw, th) = text_size(root, text, z.label);
    let c = (((r.x0 + r.x1) / 2.0) as i32, ((r.y0 + r.y1) / 2.0) as i32);
    let pad = z.px(8.0);
    let a = (c.0 - tw as i32 / 2 - pad, c.1 - th as i32 / 2 - pad);
    let b = (c.0 + tw as i32 / 2 + pad, c.1 + th as i32 / 2 + pad);
    root.draw(&Rectangle::new([a, b], WHITE.filled())).map_err(de)?;
    root.draw(&Rectangle::new([a, b], BLACK.stroke_width(z.thin())))
        .map_err(de)?;
    let style = font(z.label).pos(Pos::new(HPos::Center, VPos::Center));
    root.draw_text(text, &style, c).map_err(de)
}

fn draw_title<DB: DrawingBackend>(
    root: &DrawingArea<DB, Shift>,
    text: &str,
    cx: i32,
    y: i32,
    size: f64,
) -> Result<(), String> {
    let style = font(size).pos(Pos::new(HPos::Center, VPos::Top));
    root.draw_text(text, &style, (cx, y)).map_err(de)
}

// ---------------------------------------------------------------------------
// heatmap
// ---------------------------------------------------------------------------

fn viridis(u: f64) -> RGBColor {
    ViridisRGB::get_color(u.clamp(0.0, 1.0))
}

fn lighten(c: RGBColor, f: f64) -> RGBColor {
    let l = |v: u8| (v as f64 + (255.0 - v as f64) * f).round() as u8;
    RGBColor(l(c.0), l(c.1), l(c.2))
}

fn draw_heatmap<DB: DrawingBackend>(root: &DrawingArea<DB, Shift>, map: &Heatmap) -> Result<(), String> {
    let (w, h) = root.dim_in_pixel();
    let z = Sizes::for_panel(w, h, true);
    root.fill(&WHITE).map_err(de)?;
    let (nx, ny) = (map.nx, map.ny);
    let n = nx * ny;
    let inside = |i: usize| map.mask.is_none_or(|m| m[i]);

    // plotted coordinate of each cell: NaN = undefined, -inf = below a log scale
    let t: Vec<f64> = map
        .values
        .iter()
        .map(|&v| match map.scale {
            _ if !v.is_finite() => f64::NAN,
            ColourScale::Linear => v,
            ColourScale::Log if v > 0.0 => v.log10(),
            ColourScale::Log => f64::NEG_INFINITY,
        })
        .collect();
    let any_undefined = t.iter().any(|v| v.is_nan());
    let any_outside = map.mask.is_some_and(|m| m.iter().any(|&b| !b));
    // the colour range comes from the region of interest when it has finite values
    let use_inside = (0..n).any(|i| inside(i) && t[i].is_finite());
    let counted = |i: usize| !use_inside || inside(i);
    let mut pool: Vec<f64> = (0..n)
        .filter(|&i| counted(i) && t[i].is_finite())
        .map(|i| t[i])
        .collect();
    let (raw_min, raw_max) = (0..n)
        .filter(|&i| counted(i) && map.values[i].is_finite())
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), i| {
            (lo.min(map.values[i]), hi.max(map.values[i]))
        });
    let any_below = (0..n).any(|i| counted(i) && t[i] == f64::NEG_INFINITY);
    let range = robust_range(&mut pool, 0.01, 1.0, 0.0);
    let no_data = range.is_none();
    let mut cr = range.unwrap_or(DataRange {
        lo: 0.0,
        hi: 1.0,
        clipped_lo: false,
        clipped_hi: false,
        min: 0.0,
        max: 1.0,
    });
    if any_below {
        cr.clipped_lo = true;
    }

    // cell colours (before masking)
    let colour_of = |tv: f64| -> RGBColor {
        if tv.is_nan() {
            UNDEFINED_GREY
        } else {
            viridis((tv - cr.lo) / (cr.hi - cr.lo))
        }
    };
    let cell_colour: Vec<RGBColor> = t.iter().map(|&tv| colour_of(tv)).collect();

    // legend
    let mut entries: Vec<LegendEntry> = Vec::new();
    let contours: Vec<Vec<Vec<Pt>>> = map
        .overlays
        .iter()
        .map(|o| zero_contour(&o.field, nx, ny, map.x, map.y))
        .collect();
    for (o, c) in map.overlays.iter().zip(&contours) {
        entries.push(LegendEntry {
            swatch: Swatch::Line(rgb(o.colour), o.style),
            text: if c.is_empty() {
                format!("{} (not in view)", o.label)
            } else {
                o.label.clone()
            },
        });
    }
    if any_undefined {
        entries.push(LegendEntry {
            swatch: Swatch::Patch(UNDEFINED_GREY, false),
            text: "singular / undefined".into(),
        });
    }
    if any_outside {
        entries.push(LegendEntry {
            swatch: Swatch::Patch(lighten(viridis(0.5), 0.6), true),
            text: "outside region of interest".into(),
        });
    }
    let dxc = (map.x.1 - map.x.0) / (nx - 1) as f64;
    let dyc = (map.y.1 - map.y.0) / (ny - 1) as f64;
    let (xlo, xhi) = (map.x.0 - dxc / 2.0, map.x.1 + dxc / 2.0);
    let (ylo, yhi) = (map.y.0 - dyc / 2.0, map.y.1 + dyc / 2.0);
    let shown: Vec<bool> = map
        .markers
        .iter()
        .map(|&(mx, my, _)| (xlo..=xhi).contains(&mx) && (ylo..=yhi).contains(&my))
        .collect();
    entries.extend(marker_entries(&map.markers, &shown));

    // layout
    let pad = z.px(12.0);
    let title_h = (z.title * 1.9).ceil() as i32;
    let legend_h = legend_height(root, &entries, w - 2 * pad as u32, &z) as i32;
    let xl = (z.tick * 1.3 + z.label * 1.6 + 10.0 * z.s).ceil() as i32; // x label area
    let top_note = (z.tick * 1.6).ceil() as i32; // room above the plot for the colour-bar note
    let avail_h = h as i32 - title_h - legend_h - xl - top_note - pad;

    // colour bar column: bar, ticks, labels, rotated label
    let cb_target = ((avail_h as f64 / (45.0 * z.s)) as usize).clamp(2, 10);
    let caxis = match map.scale {
        ColourScale::Linear => linear_axis(cr.lo, cr.hi, cb_target),
        ColourScale::Log => log_axis(cr.lo, cr.hi, cb_target),
    };
    let ctick_labels: Vec<String> = caxis.ticks.iter().map(|&v| caxis.label(v)).collect();
    let bar_w = z.px(22.0);
    let low_note = if any_below && map.scale == ColourScale::Log {
        format!("min {} (≤ 0 at bottom)", fmt_sig(raw_min, 3))
    } else {
        format!("min {}", fmt_sig(raw_min, 3))
    };
    let note_texts: Vec<String> = [
        cr.clipped_hi.then(|| format!("max {}", fmt_sig(raw_max, 3))),
        cr.clipped_lo.then(|| low_note.clone()),
    ]
    .into_iter()
    .flatten()
    .collect();
    let cb_w = bar_w
        + z.px(8.0)
        + (max_text_w(root, &ctick_labels, z.tick) as i32).max(max_text_w(root, &note_texts, z.tick) as i32 - bar_w)
        + z.px(10.0)
        + (z.label * 1.3).ceil() as i32;

    // y axis ticks and label area (first guess of the height)
    let y_target = |ph: i32| ((ph as f64 / (55.0 * z.s)) as usize).clamp(2, 10);
    let mut yaxis = linear_axis(ylo, yhi, y_target(avail_h));
    let ylabels: Vec<String> = yaxis.ticks.iter().map(|&v| yaxis.label(v)).collect();
    let yl = max_text_w(root, &ylabels, z.tick) as i32 + (z.label * 1.3 + 14.0 * z.s).ceil() as i32;
    let x_probe = linear_axis(xlo, xhi, 8);
    let x_end_w = max_text_w(root, &[x_probe.label(xlo), x_probe.label(xhi), "-0000".into()], z.tick) as i32;
    let right_margin = x_end_w / 2 + z.px(4.0);
    let cb_gap = z.px(18.0);
    let avail_w = w as i32 - 2 * pad - yl - right_margin - cb_gap - cb_w;
    if avail_w < 50 || avail_h < 50 {
        return Err(format!(
            "image {w} x {h} px is too small for the plot, its labels and legend"
        ));
    }
    // equal aspect (same unit on both axes) when it costs at most a factor 3
    let (mut pw, mut ph) = (avail_w, avail_h);
    let data_ratio = (xhi - xlo) / (yhi - ylo);
    let pix_ratio = pw as f64 / ph as f64;
    if (data_ratio / pix_ratio).max(pix_ratio / data_ratio) <= 3.0 {
        if pix_ratio > data_ratio {
            pw = (ph as f64 * data_ratio).round() as i32;
        } else {
            ph = (pw as f64 / data_ratio).round() as i32;
        }
    }
    if ph != avail_h {
        yaxis = linear_axis(ylo, yhi, y_target(ph));
    }
    let xaxis = linear_axis(xlo, xhi, ((pw as f64 / (85.0 * z.s)) as usize).clamp(2, 10));
    let group_w = yl + pw + right_margin + cb_gap + cb_w;
    let gx = (w as i32 - group_w) / 2;
    let gy = title_h + top_note + (avail_h - ph) / 2;

    // chart (axes by plotters)
    let chart_area = root
        .clone()
        .shrink((gx, gy), ((yl + pw + right_margin) as u32, (ph + xl) as u32));
    let mut chart = ChartBuilder::on(&chart_area)
        .margin_right(right_margin as u32)
        .x_label_area_size(xl as u32)
        .y_label_area_size(yl as u32)
        .build_cartesian_2d(xaxis.clone(), yaxis.clone())
        .map_err(de)?;
    let frame = Frame::from_chart(&chart, &xaxis, &yaxis);
    let clip = frame.rect();

    // cells, pixel by pixel (works for any grid density), then the mask hatching
    let (cx0, cx1) = (clip.x0.round() as i32, clip.x1.round() as i32);
    let (cy0, cy1) = (clip.y0.round() as i32, clip.y1.round() as i32);
    let cols: Vec<usize> = (cx0..=cx1)
        .map(|px| {
            let (x, _) = frame.data_at(px as f64, frame.py.0);
            (((x - map.x.0) / dxc).round().max(0.0) as usize).min(nx - 1)
        })
        .collect();
    for py in cy0..=cy1 {
        let (_, y) = frame.data_at(frame.px.0, py as f64);
        let iy = (((y - map.y.0) / dyc).round().max(0.0) as usize).min(ny - 1);
        for (k, px) in (cx0..=cx1).enumerate() {
            let i = iy * nx + cols[k];
            let c = if inside(i) {
                cell_colour[i]
            } else if hatch_at(px, py) {
                HATCH_GREY
            } else {
                lighten(cell_colour[i], 0.6)
            };
            root.draw_pixel((px, py), &c).map_err(de)?;
        }
    }

    // overlays: zero contours
    for (o, lines) in map.overlays.iter().zip(&contours) {
        for line in lines {
            let pts: Vec<Pt> = line.iter().map(|&(x, y)| frame.px_of(x, y)).collect();
            stroke(root, &pts, &clip, rgb(o.colour), z.line() + 1, o.style, true, &z)?;
        }
    }

    // axes, ticks, labels
    chart
        .configure_mesh()
        .disable_mesh()
        .axis_style(BLACK.stroke_width(z.thin()))
        .set_all_tick_mark_size(z.px(5.0))
        .x_desc(map.x_label.as_str())
        .y_desc(map.y_label.as_str())
        .label_style(font(z.tick))
        .axis_desc_style(font(z.label))
        .draw()
        .map_err(de)?;
    root.draw(&Rectangle::new([(cx0, cy0), (cx1, cy1)], BLACK.stroke_width(z.thin())))
        .map_err(de)?;

    // markers
    draw_markers(
        root,
        &map.markers,
        |x, y| (x.is_finite() && y.is_finite()).then(|| frame.px_of(x, y)),
        &clip,
        &z,
    )?;

    if no_data {
        draw_centred_note(root, "no finite values", &clip, &z)?;
    }

    // colour bar, aligned with the plot
    let bx0 = gx + yl + pw + right_margin + cb_gap;
    let tri = z.px(12.0);
    let bar_top = cy0 + if cr.clipped_hi { tri } else { 0 };
    let bar_bot = cy1 - if cr.clipped_lo { tri } else { 0 };
    let bar_y = |tv: f64| bar_bot as f64 - (tv - cr.lo) / (cr.hi - cr.lo) * (bar_bot - bar_top) as f64;
    for py in bar_top..=bar_bot {
        let u = (bar_bot - py) as f64 / (bar_bot - bar_top).max(1) as f64;
        let c = if no_data { UNDEFINED_GREY } else { viridis(u) };
        root.draw(&Rectangle::new([(bx0, py), (bx0 + bar_w, py + 1)], c.filled()))
            .map_err(de)?;
    }
    root.draw(&Rectangle::new(
        [(bx0, bar_top), (bx0 + bar_w, bar_bot)],
        BLACK.stroke_width(z.thin()),
    ))
    .map_err(de)?;
    let tick_style = font(z.tick).pos(Pos::new(HPos::Left, VPos::Center));
    if !no_data {
        for (tv, label) in caxis.ticks.iter().zip(&ctick_labels) {
            let y = bar_y(*tv).round() as i32;
            root.draw(&PathElement::new(
                vec![(bx0 + bar_w - z.px(5.0), y), (bx0 + bar_w + z.px(4.0), y)],
                BLACK.stroke_width(z.thin()),
            ))
            .map_err(de)?;
            root.draw_text(label, &tick_style, (bx0 + bar_w + z.px(7.0), y))
                .map_err(de)?;
        }
        for &m in &caxis.minor {
            let y = bar_y(m).round() as i32;
            root.draw(&PathElement::new(
                vec![(bx0 + bar_w - z.px(3.0), y), (bx0 + bar_w, y)],
                BLACK.stroke_width(z.thin()),
            ))
            .map_err(de)?;
        }
    }
    // out-of-range triangles with the extreme value
    let note_style = font(z.tick * 0.9).pos(Pos::new(HPos::Left, VPos::Bottom));
    // a filled, outlined triangle from the bar's end `base_y` to its tip
    let triangle = |tip_y: i32, base_y: i32, fill: f64| -> Result<(), String> {
        let tip = (bx0 + bar_w / 2, tip_y);
        let poly = vec![tip, (bx0, base_y), (bx0 + bar_w, base_y)];
        root.draw(&Polygon::new(poly.clone(), viridis(fill).filled()))
            .map_err(de)?;
        root.draw(&PathElement::new(
            [poly, vec![tip]].concat(),
            BLACK.stroke_width(z.thin()),
        ))
        .map_err(de)
    };
    if cr.clipped_hi {
        triangle(cy0, bar_top, 1.0)?;
        root.draw_text(
            &format!("max {}", fmt_sig(raw_max, 3)),
            &note_style,
            (bx0, cy0 - z.px(3.0)),
        )
        .map_err(de)?;
    }
    if cr.clipped_lo {
        triangle(cy1, bar_bot, 0.0)?;
        let style = font(z.tick * 0.9).pos(Pos::new(HPos::Left, VPos::Top));
        root.draw_text(&low_note, &style, (bx0, cy1 + z.px(3.0))).map_err(de)?;
    }
    let label_x = bx0 + bar_w + z.px(8.0) + max_text_w(root, &ctick_labels, z.tick) as i32 + z.px(10.0);
    let label_style = font(z.label)
        .pos(Pos::new(HPos::Center, VPos::Top))
        .transform(FontTransform::Rotate270);
    root.draw_text(&map.colour_label, &label_style, (label_x, (cy0 + cy1) / 2))
        .map_err(de)?;

    // legend below the x label area, title on top
    let legend_area = IRect {
        x: pad,
        y: gy + ph + xl + z.px(4.0),
        w: w - 2 * pad as u32,
        h: legend_h as u32,
    };
    draw_legend(root, &entries, legend_area, &z)?;
    draw_title(root, &map.title, w as i32 / 2, z.px(10.0), z.title)?;
    Ok(())
}

// ---------------------------------------------------------------------------
// line plots
// ---------------------------------------------------------------------------

/// One line-plot panel in `area` (absolute coordinates), which is `k` times
/// finer than the pixels it is shown with.
fn draw_line_panel<DB: DrawingBackend>(
    root: &DrawingArea<DB, Shift>,
    area: IRect,
    plot: &LinePlot,
    k: u32,
) -> Result<(), String> {
    let k = k.max(1);
    let z = Sizes::for_panel(area.w / k, area.h / k, false).scaled(k);
    root.draw(&Rectangle::new(
        [(area.x, area.y), (area.x + area.w as i32, area.y + area.h as i32)],
        WHITE.filled(),
    ))
    .map_err(de)?;
    let ok_y = |y: f64| y.is_finite() && (!plot.log_y || y > 0.0);
    let ty = |y: f64| if plot.log_y { y.log10() } else { y };

    // ranges from the finite points (x unclipped, y robust)
    let mut xs: Vec<f64> = Vec::new();
    let mut ys: Vec<f64> = Vec::new();
    for s in &plot.series {
        for (&x, &y) in s.xs.iter().zip(&s.ys) {
            if x.is_finite() && ok_y(y) {
                xs.push(x);
                ys.push(ty(y));
            }
        }
    }
    let no_data = xs.is_empty();
    for &(mx, my, _) in &plot.markers {
        if mx.is_finite() && ok_y(my) {
            xs.push(mx);
        }
    }
    let intervals: Vec<(f64, f64)> = plot
        .shading
        .iter()
        .flat_map(|sh| sh.intervals.iter().copied())
        .collect();
    let marks = plot.x_marks.iter().map(|m| m.x);
    xs.extend(
        intervals
            .iter()
            .flat_map(|&(a, b)| [a, b])
            .chain(marks)
            .filter(|v| v.is_finite()),
    );
    let equal = plot.equal_aspect && !plot.log_y;
    let xr = robust_range(&mut xs, 0.0, f64::INFINITY, 0.0);
    let (mut xlo, mut xhi) = xr.map_or((0.0, 1.0), |r| (r.lo, r.hi));
    if equal {
        let pad = 0.05 * (xhi - xlo);
        xlo -= pad;
        xhi += pad;
    }
    let yr = if equal || plot.full_range {
        robust_range(&mut ys, 0.0, f64::INFINITY, 0.0)
    } else {
        robust_range(&mut ys, 0.05, 1.5, 0.5)
    };
    let (mut ylo, mut yhi) = yr.map_or((0.0, 1.0), |r| (r.lo, r.hi));
    for &(mx, my, _) in &plot.markers {
        if mx.is_finite() && ok_y(my) {
            ylo = ylo.min(ty(my));
            yhi = yhi.max(ty(my));
        }
    }
    let span = yhi - ylo;
    if !yr.is_some_and(|r| r.clipped_lo) {
        ylo -= 0.05 * span;
    }
    if !yr.is_some_and(|r| r.clipped_hi) {
        yhi += 0.05 * span;
    }
    let clip_note = yr.and_then(|r| {
        let unit = |v: f64| fmt_sig(if plot.log_y { 10f64.powf(v) } else { v }, 3);
        match (r.clipped_lo, r.clipped_hi) {
            (false, false) => None,
            (false, true) => Some(format!(
                "y axis clipped above the 95th percentile (max {} off scale)",
                unit(r.max)
            )),
            (true, false) => Some(format!(
                "y axis clipped below the 5th percentile (min {} off scale)",
                unit(r.min)
            )),
            (true, true) => Some(format!(
                "y axis clipped to the 5th-95th percentile band (min {}, max {} off scale)",
                unit(r.min),
                unit(r.max)
            )),
        }
    });

    // legend entries (markers' visibility known only after drawing: reserve with "shown")
    let mut entries: Vec<LegendEntry> = plot
        .series
        .iter()
        .map(|s| LegendEntry {
            swatch: Swatch::Line(rgb(s.colour), s.style),
            text: s.label.clone(),
        })
        .collect();
    if let Some(sh) = &plot.shading {
        if sh.intervals.iter().any(|(a, b)| a.is_finite() && b.is_finite()) {
            entries.push(LegendEntry {
                swatch: Swatch::Patch(rgb(sh.colour), false),
                text: sh.label.clone(),
            });
        }
    }
    let mut mark_labels: Vec<&str> = Vec::new();
    for m in plot.x_marks.iter().filter(|m| m.x.is_finite()) {
        if !mark_labels.contains(&m.label.as_str()) {
            mark_labels.push(&m.label);
            entries.push(LegendEntry {
                swatch: Swatch::Line(rgb(m.colour), m.style),
                text: m.label.clone(),
            });
        }
    }
    let shown: Vec<bool> = plot
        .markers
        .iter()
        .map(|&(mx, my, _)| ok_y(my) && (xlo..=xhi).contains(&mx) && (ylo..=yhi).contains(&ty(my)))
        .collect();
    entries.extend(marker_entries(&plot.markers, &shown));

    // layout
    let pad = z.px(10.0);
    let notes: Vec<&String> = clip_note.iter().chain(&plot.notes).collect();
    let title_h = (z.title * 1.7).ceil() as i32 + notes.len() as i32 * (z.tick * 1.5) as i32;
    let legend_h = legend_height(root, &entries, area.w - 2 * pad as u32, &z) as i32;
    let xl = (z.tick * 1.3 + z.label * 1.6 + 10.0 * z.s).ceil() as i32;
    let top = z.px(8.0);
    let ph = area.h as i32 - title_h - top - xl - legend_h - pad;
    let mut yaxis = if plot.log_y {
        log_axis(ylo, yhi, ((ph as f64 / (45.0 * z.s)) as usize).clamp(2, 12))
    } else {
        linear_axis(ylo, yhi, ((ph as f64 / (50.0 * z.s)) as usize).clamp(2, 10))
    };
    let ylabels: Vec<String> = yaxis.ticks.iter().map(|&v| yaxis.label(v)).collect();
    let yl = max_text_w(root, &ylabels, z.tick) as i32 + (z.label * 1.3 + 14.0 * z.s).ceil() as i32;
    let x_probe = linear_axis(xlo, xhi, 8);
    let x_end_w = max_text_w(root, &[x_probe.label(xlo), x_probe.label(xhi), "-0000".into()], z.tick) as i32;
    let right_margin = x_end_w / 2 + z.px(6.0);
    let pw = area.w as i32 - 2 * pad - yl - right_margin;
    if equal && pw > 0 && ph > 0 {
        // widen the range with less length per pixel to match the other
        let (ux, uy) = ((xhi - xlo) / pw as f64, (yhi - ylo) / ph as f64);
        if ux > uy {
            let (c, h) = (0.5 * (ylo + yhi), 0.5 * ux * ph as f64);
            (ylo, yhi) = (c - h, c + h);
            yaxis = linear_axis(ylo, yhi, ((ph as f64 / (50.0 * z.s)) as usize).clamp(2, 10));
        } else {
            let (c, h) = (0.5 * (xlo + xhi), 0.5 * uy * pw as f64);
            (xlo, xhi) = (c - h, c + h);
        }
    }
    if pw < 50 || ph < 40 {
        return Err(format!(
            "panel '{}' ({} x {} px) is too small for the plot, its labels and legend",
            plot.title,
            area.w / k,
            area.h / k
        ));
    }
    let xaxis = linear_axis(xlo, xhi, ((pw as f64 / (85.0 * z.s)) as usize).clamp(2, 10));
    let gx = area.x + pad;
    let gy = area.y + title_h + top;
    let chart_area = root
        .clone()
        .shrink((gx, gy), ((yl + pw + right_margin) as u32, (ph + xl) as u32));
    let mut chart = ChartBuilder::on(&chart_area)
        .margin_right(right_margin as u32)
        .x_label_area_size(xl as u32)
        .y_label_area_size(yl as u32)
        .build_cartesian_2d(xaxis.clone(), yaxis.clone())
        .map_err(de)?;
    let frame = Frame::from_chart(&chart, &xaxis, &yaxis);
    let clip = frame.rect();

    // shaded intervals, under the grid and the curves
    if let Some(sh) = &plot.shading {
        for &(a, b) in sh.intervals.iter().filter(|(a, b)| a.is_finite() && b.is_finite()) {
            let (pa, pb) = (frame.px_of(a, frame.y.0).0, frame.px_of(b, frame.y.0).0);
            let x0 = pa.min(pb).max(clip.x0).round() as i32;
            let x1 = pa.max(pb).min(clip.x1).round() as i32;
            if x1 >= x0 {
                root.draw(&Rectangle::new(
                    [(x0, clip.y0.round() as i32), (x1.max(x0 + 1), clip.y1.round() as i32)],
                    rgb(sh.colour).filled(),
                ))
                .map_err(de)?;
            }
        }
    }
    chart
        .configure_mesh()
        .disable_x_mesh()
        .axis_style(BLACK.stroke_width(z.thin()))
        .set_all_tick_mark_size(z.px(5.0))
        .bold_line_style(GRID_GREY.stroke_width(z.thin()))
        .light_line_style(MINOR_GREY.stroke_width(z.thin()))
        .x_desc(plot.x_label.as_str())
        .y_desc(plot.y_label.as_str())
        .label_style(font(z.tick))
        .axis_desc_style(font(z.label))
        .draw()
        .map_err(de)?;

    // series: runs of finite points, split at gaps
    for s in &plot.series {
        let c = rgb(s.colour);
        let mut run: Vec<Pt> = Vec::new();
        let flush = |run: &mut Vec<Pt>| -> Result<(), String> {
            if run.len() == 1 {
                let p = run[0];
                if clip.contains(p) {
                    root.draw(&Circle::new(ipt(p), z.px(2.5).max(2), c.filled()))
                        .map_err(de)?;
                }
            } else if run.len() >= 2 {
                stroke(root, run, &clip, c, z.line(), s.style, false, &z)?;
            }
            run.clear();
            Ok(())
        };
        for (&x, &y) in s.xs.iter().zip(&s.ys) {
            if x.is_finite() && ok_y(y) {
                run.push(frame.px_of(x, ty(y)));
            } else {
                flush(&mut run)?;
            }
        }
        flush(&mut run)?;
    }
    // vertical lines over the curves
    for m in plot.x_marks.iter().filter(|m| m.x.is_finite()) {
        let px = frame.px_of(m.x, frame.y.0).0;
        let pts = [(px, clip.y0), (px, clip.y1)];
        stroke(root, &pts, &clip, rgb(m.colour), z.line(), m.style, false, &z)?;
    }
    root.draw(&Rectangle::new(
        [ipt((clip.x0, clip.y0)), ipt((clip.x1, clip.y1))],
        BLACK.stroke_width(z.thin()),
    ))
    .map_err(de)?;

    draw_markers(
        root,
        &plot.markers,
        |x, y| (x.is_finite() && ok_y(y)).then(|| frame.px_of(x, ty(y))),
        &clip,
        &z,
    )?;
    if no_data {
        draw_centred_note(root, "no finite values", &clip, &z)?;
    }
    let legend_area = IRect {
        x: area.x + pad,
        y: gy + ph + xl + z.px(2.0),
        w: area.w - 2 * pad as u32,
        h: legend_h as u32,
    };
    draw_legend(root, &entries, legend_area, &z)?;
    let cx = area.x + area.w as i32 / 2;
    draw_title(root, &plot.title, cx, area.y + z.px(8.0), z.title)?;
    let style = font(z.tick).color(&DARK_GREY).pos(Pos::new(HPos::Center, VPos::Top));
    for (i, note) in notes.iter().enumerate() {
        let y = area.y + z.px(8.0) + (z.title * 1.35) as i32 + i as i32 * (z.tick * 1.5) as i32;
        root.draw_text(note.as_str(), &style, (cx, y)).map_err(de)?;
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    const PNG_SIGNATURE: &[u8] = &[0x89, b'P', b'N', b'G', b'\r', b'\n', 0x1a, b'\n'];

    /// Set CSPR_PLOT_DIR to also keep a copy of the test images there (for looking at them).
    fn keep(p: &Path) {
        if let Ok(dir) = std::env::var("CSPR_PLOT_DIR") {
            let _ = std::fs::create_dir_all(&dir);
            if let Some(name) = p.file_name() {
                let _ = std::fs::copy(p, Path::new(&dir).join(name));
            }
        }
    }

    fn linspace(a: f64, b: f64, n: usize) -> Vec<f64> {
        (0..n).map(|i| a + (b - a) * i as f64 / (n - 1) as f64).collect()
    }

    /// 120 x 80 cells over x in [-60, 60] mm, y in [-40, 40] mm: an index that
    /// blows up near the line y = 0.4 x + 5 (non-finite on a stripe), a mask
    /// (ellipse), a circle overlay (r = 25) and a line overlay (x = 30).
    fn synthetic(nx: usize, ny: usize) -> (Vec<f64>, Vec<bool>, Vec<f64>, Vec<f64>) {
        let (xs, ys) = (linspace(-60.0, 60.0, nx), linspace(-40.0, 40.0, ny));
        let (mut v, mut m, mut circle, mut line) = (vec![], vec![], vec![], vec![]);
        for &y in &ys {
            for &x in &xs {
                let d = (y - 0.4 * x - 5.0).abs() / (1.0f64 + 0.16).sqrt();
                v.push(if d < 1.2 {
                    f64::NAN
                } else {
                    0.02 * (1.0 + 0.01 * x) / d.powi(2)
                });
                m.push((x / 56.0).powi(2) + (y / 37.0).powi(2) < 1.0);
                circle.push(25.0 * 25.0 - x * x - y * y);
                line.push(x - 30.0);
            }
        }
        (v, m, circle, line)
    }

    fn heatmap_of<'a>(
        v: &'a [f64],
        m: &'a [bool],
        circle: Vec<f64>,
        line: Vec<f64>,
        nx: usize,
        ny: usize,
    ) -> Heatmap<'a> {
        Heatmap {
            title: "sigma_r over the plane z = 300 mm".into(),
            x_label: "x [mm]".into(),
            y_label: "y [mm]".into(),
            colour_label: "sigma_r [rad/mm]".into(),
            x: (-60.0, 60.0),
            y: (-40.0, 40.0),
            nx,
            ny,
            values: v,
            mask: Some(m),
            scale: ColourScale::Log,
            overlays: vec![
                Overlay {
                    label: "SEW boundary (tension margin = 0)".into(),
                    colour: (255, 255, 255),
                    field: circle,
                    style: OverlayStyle::Solid,
                },
                Overlay {
                    label: "plane Pi (det M_sup = 0)".into(),
                    colour: (220, 30, 30),
                    field: line,
                    style: OverlayStyle::Dashed,
                },
            ],
            markers: vec![
                (10.0, 20.0, "exit point A".into()),
                (-35.0, -12.0, "exit point B".into()),
            ],
        }
    }

    #[test]
    fn heatmap_png_with_singular_stripe_mask_overlays_log_scale() {
        let dir = tempfile::tempdir().unwrap();
        let p = dir.path().join("heatmap.png");
        let (v, m, c, l) = synthetic(120, 80);
        assert!(v.iter().any(|x| x.is_nan()));
        let map = heatmap_of(&v, &m, c, l, 120, 80);
        std::fs::write(&p, heatmap_png(&p, &map, (1000, 700)).unwrap()).unwrap();
        let bytes = std::fs::read(&p).unwrap();
        assert!(bytes.starts_with(PNG_SIGNATURE));
        assert!(bytes.len() > 20_000, "{} bytes", bytes.len());
        // nothing but the image is left in the folder
        assert_eq!(std::fs::read_dir(dir.path()).unwrap().count(), 1);
        keep(&p);
    }

    #[test]
    fn heatmap_linear_scale_small_image_and_dense_grid() {
        let dir = tempfile::tempdir().unwrap();
        let (nx, ny) = (400, 300);
        let (v, m, c, l) = synthetic(nx, ny);
        let mut map = heatmap_of(&v, &m, c, l, nx, ny);
        map.scale = ColourScale::Linear;
        map.mask = None;
        let p = dir.path().join("heatmap-linear.png");
        std::fs::write(&p, heatmap_png(&p, &map, (640, 420)).unwrap()).unwrap();
        assert!(std::fs::read(&p).unwrap().starts_with(PNG_SIGNATURE));
        keep(&p);
    }

    #[test]
    fn heatmap_all_nan_says_no_finite_values() {
        let dir = tempfile::tempdir().unwrap();
        let v = vec![f64::NAN; 30 * 20];
        let map = Heatmap {
            title: "all singular".into(),
            x_label: "x [m]".into(),
            y_label: "y [m]".into(),
            colour_label: "sigma_p [-]".into(),
            x: (0.0, 1.0),
            y: (0.0, 1.0),
            nx: 30,
            ny: 20,
            values: &v,
            mask: None,
            scale: ColourScale::Log,
            overlays: vec![Overlay {
                label: "nothing".into(),
                colour: (0, 0, 0),
                field: vec![f64::NAN; 600],
                style: OverlayStyle::Solid,
            }],
            markers: vec![(f64::NAN, 0.5, "nowhere".into())],
        };
        let p = dir.path().join("empty.png");
        std::fs::write(&p, heatmap_png(&p, &map, (500, 400)).unwrap()).unwrap();
        assert!(std::fs::read(&p).unwrap().starts_with(PNG_SIGNATURE));
        keep(&p);
    }

    #[test]
    fn heatmap_errors_name_the_file_and_leave_nothing() {
        let dir = tempfile::tempdir().unwrap();
        let p = dir.path().join("bad.png");
        let v = vec![1.0; 10];
        let mut map = Heatmap {
            title: String::new(),
            x_label: String::new(),
            y_label: String::new(),
            colour_label: String::new(),
            x: (0.0, 1.0),
            y: (0.0, 1.0),
            nx: 4,
            ny: 4,
            values: &v,
            mask: None,
            scale: ColourScale::Linear,
            overlays: vec![],
            markers: vec![],
        };
        let e = heatmap_png(&p, &map, (600, 400)).unwrap_err().to_string();
        assert!(e.contains("bad.png") && e.contains("values has 10"), "{e}");
        map.nx = 5;
        map.ny = 2;
        map.x = (1.0, f64::NAN);
        let e = heatmap_png(&p, &map, (600, 400)).unwrap_err().to_string();
        assert!(e.contains("x range"), "{e}");
        map.x = (0.0, 1.0);
        let e = heatmap_png(&p, &map, (10, 10)).unwrap_err().to_string();
        assert!(e.contains("image size"), "{e}");
        // a legend too tall for the image: a drawing error, and no partial file
        map.markers = (0..80).map(|i| (0.5, 0.5, format!("marker number {i}"))).collect();
        let e = heatmap_png(&p, &map, (300, 200)).unwrap_err().to_string();
        assert!(e.contains("bad.png") && e.contains("too small"), "{e}");
        assert_eq!(std::fs::read_dir(dir.path()).unwrap().count(), 0);
    }

    fn fig3_like() -> Vec<LinePlot> {
        let s = linspace(0.0, 1.0, 301);
        let near = |c: f64, x: f64| (x - c).abs().max(1e-9);
        let sig_r: Vec<f64> = s
            .iter()
            .map(|&x| {
                if (x - 0.62).abs() < 0.01 {
                    f64::INFINITY
                } else {
                    2e-3 / near(0.62, x) + 1e-3
                }
            })
            .collect();
        let sig_r2: Vec<f64> = s.iter().map(|&x| 4e-3 * (1.0 + 3.0 * (x - 0.3).powi(2))).collect();
        let sig_p: Vec<f64> = s
            .iter()
            .map(|&x| {
                if (0.40..0.45).contains(&x) {
                    f64::NAN
                } else {
                    1.5 + (6.0 * x).sin() + 0.05 / near(0.62, x)
                }
            })
            .collect();
        // the located minimum of the lower curve, right of the singularity
        let (imin, _) = sig_p
            .iter()
            .enumerate()
            .filter(|(i, v)| s[*i] > 0.7 && v.is_finite())
            .fold((0, f64::INFINITY), |m, (i, &v)| if v < m.1 { (i, v) } else { m });
        let min_p = (s[imin], sig_p[imin]);
        vec![
            LinePlot {
                title: "Rotational sensitivity along the path".into(),
                x_label: "path parameter s [-]".into(),
                y_label: "sigma_r [rad/mm]".into(),
                series: vec![
                    Series {
                        label: "design A".into(),
                        colour: (31, 119, 180),
                        xs: s.clone(),
                        ys: sig_r,
                        style: OverlayStyle::Solid,
                    },
                    Series {
                        label: "design B".into(),
                        colour: (214, 39, 40),
                        xs: s.clone(),
                        ys: sig_r2,
                        style: OverlayStyle::Dashed,
                    },
                ],
                log_y: true,
                equal_aspect: false,
                full_range: false,
                markers: vec![(0.3, 4e-3, "min design B: 4.0e-3 at s = 0.30".into())],
                shading: None,
                x_marks: Vec::new(),
                notes: Vec::new(),
            },
            LinePlot {
                title: "Translational sensitivity along the path".into(),
                x_label: "path parameter s [-]".into(),
                y_label: "sigma_p [mm/mm]".into(),
                series: vec![Series {
                    label: "design A (gap: undefined)".into(),
                    colour: (44, 160, 44),
                    xs: s.clone(),
                    ys: sig_p,
                    style: OverlayStyle::Solid,
                }],
                log_y: false,
                equal_aspect: false,
                full_range: false,
                markers: vec![(min_p.0, min_p.1, format!("min {:.3} at s = {:.2}", min_p.1, min_p.0))],
                shading: None,
                x_marks: Vec::new(),
                notes: Vec::new(),
            },
        ]
    }

    #[test]
    fn stacked_line_svg_with_gaps() {
        let dir = tempfile::tempdir().unwrap();
        let p = dir.path().join("fig3.svg");
        std::fs::write(&p, line_svgs_stacked(&p, &fig3_like(), (900, 1000)).unwrap()).unwrap();
        let text = std::fs::read_to_string(&p).unwrap();
        assert!(text.contains("<svg"));
        assert!(text.len() > 10_000, "{} bytes", text.len());
        assert!(text.contains("clipped"), "the clipped axis is announced");
        keep(&p);
        // single panel, and an empty one
        let q = dir.path().join("single.svg");
        std::fs::write(&q, line_svg(&q, &fig3_like()[1], (800, 500)).unwrap()).unwrap();
        assert!(std::fs::read_to_string(&q).unwrap().contains("<svg"));
        keep(&q);
        let empty = LinePlot {
            title: "nothing finite".into(),
            x_label: "s [-]".into(),
            y_label: "sigma [-]".into(),
            series: vec![Series {
                label: "all NaN".into(),
                colour: (0, 0, 0),
                xs: vec![0.0, 1.0],
                ys: vec![f64::NAN, f64::INFINITY],
                style: OverlayStyle::Solid,
            }],
            log_y: true,
            equal_aspect: false,
            full_range: false,
            markers: vec![],
            shading: None,
            x_marks: Vec::new(),
            notes: Vec::new(),
        };
        let r = dir.path().join("empty.svg");
        std::fs::write(&r, line_svg(&r, &empty, (600, 400)).unwrap()).unwrap();
        assert!(std::fs::read_to_string(&r).unwrap().contains("no finite values"));
        keep(&r);
    }

    #[test]
    fn odd_inputs_draw_without_panicking() {
        let dir = tempfile::tempdir().unwrap();
        // wide strip (no equal aspect), log scale with zeros, negatives and a huge outlier
        let (nx, ny) = (50, 12);
        let mut v: Vec<f64> = (0..nx * ny).map(|i| 1.0 + (i % nx) as f64).collect();
        v[3] = 0.0;
        v[4] = -2.0;
        v[5] = 1e30;
        v[6] = f64::NEG_INFINITY;
        let map = Heatmap {
            title: "strip".into(),
            x_label: "x [mm]".into(),
            y_label: "z [mm]".into(),
            colour_label: "pi_A [-]".into(),
            x: (0.0, 2.0e6),
            y: (-5.0e-4, 5.0e-4),
            nx,
            ny,
            values: &v,
            mask: None,
            scale: ColourScale::Log,
            overlays: vec![],
            markers: vec![(1.0e6, 0.0, "centre".into()), (9.0e9, 0.0, "far away".into())],
        };
        let p = dir.path().join("strip.png");
        std::fs::write(&p, heatmap_png(&p, &map, (900, 400)).unwrap()).unwrap();
        keep(&p);
        let mut lin = map.clone();
        lin.scale = ColourScale::Linear;
        let p = dir.path().join("strip-linear.png");
        std::fs::write(&p, heatmap_png(&p, &lin, (900, 400)).unwrap()).unwrap();
        keep(&p);
        // isolated points, a constant series, negatives on a log axis, one point
        let plot = LinePlot {
            title: "odd series".into(),
            x_label: "t [s]".into(),
            y_label: "f [-]".into(),
            series: vec![
                Series {
                    label: "isolated".into(),
                    colour: (0, 0, 200),
                    xs: vec![0.0, 1.0, 2.0, 3.0, 4.0],
                    ys: vec![1.0, f64::NAN, 2.0, f64::NAN, -1.0],
                    style: OverlayStyle::Solid,
                },
                Series {
                    label: "constant".into(),
                    colour: (200, 0, 0),
                    xs: vec![0.0, 4.0],
                    ys: vec![3.0, 3.0],
                    style: OverlayStyle::Dashed,
                },
                Series {
                    label: "empty".into(),
                    colour: (0, 0, 0),
                    xs: vec![],
                    ys: vec![],
                    style: OverlayStyle::Solid,
                },
            ],
            log_y: true,
            equal_aspect: false,
            full_range: false,
            markers: vec![(f64::NAN, 1.0, "nan".into()), (2.0, 2.0, "two".into())],
            shading: None,
            x_marks: Vec::new(),
            notes: Vec::new(),
        };
        let p = dir.path().join("odd.svg");
        std::fs::write(&p, line_svg(&p, &plot, (700, 450)).unwrap()).unwrap();
        keep(&p);
        let single = LinePlot {
            series: vec![Series {
                label: "one point".into(),
                colour: (0, 0, 0),
                xs: vec![5.0],
                ys: vec![0.0],
                style: OverlayStyle::Solid,
            }],
            ..LinePlot::default()
        };
        let one = dir.path().join("one.svg");
        std::fs::write(&one, line_svg(&one, &single, (400, 300)).unwrap()).unwrap();
    }

    #[test]
    fn shading_marks_and_notes() {
        let dir = tempfile::tempdir().unwrap();
        let mut plot = fig3_like().remove(1);
        // an interval beyond the data widens the x range; non-finite ones are skipped
        plot.shading = Some(Shading {
            label: "shaded".into(),
            colour: (210, 210, 210),
            intervals: vec![(0.8, 1.2), (f64::NAN, 0.5)],
        });
        let mark = |x: f64| XMark {
            x,
            label: "mark".into(),
            colour: (220, 20, 20),
            style: OverlayStyle::Dashed,
        };
        plot.x_marks = vec![mark(0.62), mark(0.7), mark(f64::INFINITY)];
        plot.notes = vec!["first note".into(), "second note".into()];
        let p = dir.path().join("shaded.svg");
        let svg = line_svg(&p, &plot, (800, 500)).unwrap();
        assert_eq!(svg.matches("fill=\"#D2D2D2\"").count(), 2, "one band and its swatch");
        assert_eq!(svg.matches(">\nmark\n<").count(), 1, "one legend entry per label");
        assert!(svg.contains("first note") && svg.contains("second note"));
        std::fs::write(&p, svg).unwrap();
        keep(&p);
    }

    #[test]
    fn line_plot_errors() {
        let dir = tempfile::tempdir().unwrap();
        let p = dir.path().join("bad.svg");
        let e = line_svgs_stacked(&p, &[], (600, 400)).unwrap_err().to_string();
        assert!(e.contains("bad.svg"), "{e}");
        let mut plot = fig3_like().remove(0);
        plot.series[0].ys.pop();
        let e = line_svg(&p, &plot, (600, 400)).unwrap_err().to_string();
        assert!(e.contains("bad.svg") && e.contains("design A"), "{e}");
        let e = line_svgs_stacked(&p, &fig3_like(), (600, 200)).unwrap_err().to_string();
        assert!(e.contains("panels"), "{e}");
        assert_eq!(std::fs::read_dir(dir.path()).unwrap().count(), 0);
    }

    #[test]
    fn zero_contour_of_a_circle_is_within_half_a_cell() {
        let (n, r) = (61, 0.63);
        let g = linspace(-1.0, 1.0, n);
        let h = 2.0 / (n - 1) as f64;
        let mut f = Vec::new();
        for &y in &g {
            for &x in &g {
                f.push(x * x + y * y - r * r);
            }
        }
        let lines = zero_contour(&f, n, n, (-1.0, 1.0), (-1.0, 1.0));
        assert_eq!(lines.len(), 1, "one closed loop");
        let line = &lines[0];
        assert!(line.len() > 100);
        assert_eq!(line.first(), line.last(), "closed");
        for &(x, y) in line {
            let d = ((x * x + y * y).sqrt() - r).abs();
            assert!(d < 0.5 * h, "point ({x}, {y}) is {d} off the circle");
        }
        // a non-finite stripe cuts the loop open, never crosses it
        let mut g2 = f.clone();
        for iy in 0..n {
            g2[iy * n + n / 2] = f64::NAN;
        }
        let lines = zero_contour(&g2, n, n, (-1.0, 1.0), (-1.0, 1.0));
        assert_eq!(lines.len(), 2);
        for l in &lines {
            assert!(l.iter().all(|&(x, _)| (x.abs()) > h * 0.99));
        }
        assert!(zero_contour(&f, n, n + 1, (-1.0, 1.0), (-1.0, 1.0)).is_empty());
    }

    #[test]
    fn clipping_and_dashing() {
        let r = PixRect {
            x0: 0.0,
            x1: 10.0,
            y0: 0.0,
            y1: 10.0,
        };
        // in, out through the top, back in: two pieces
        let pieces = clip_polyline(&[(1.0, 5.0), (5.0, -5.0), (9.0, 5.0)], &r);
        assert_eq!(pieces.len(), 2);
        assert!(pieces.iter().flatten().all(|&p| r.contains(p)));
        let dashes = dash_polyline(&[(0.0, 0.0), (100.0, 0.0)], 9.0, 6.0);
        assert_eq!(dashes.len(), 7);
        assert!((dashes[0][1].0 - 9.0).abs() < 1e-9 && (dashes[1][0].0 - 15.0).abs() < 1e-9);
    }

    #[test]
    fn tick_labels_of_extreme_values() {
        assert_eq!(fmt_tick(5e-324, 5e-324, true), "5e-324");
        assert_eq!(fmt_tick(1.5e300, 1e299, true), "1.5e300");
        assert_eq!(fmt_tick(-2.5e-7, 1e-8, true), "-2.5e-7");
        assert_eq!(fmt_tick(f64::INFINITY, 1.0, true), "inf");
    }

    #[test]
    fn ticks_and_labels() {
        let a = log_axis(-3.2, 2.1, 8);
        assert_eq!(a.ticks, vec![-3.0, -2.0, -1.0, 0.0, 1.0, 2.0]);
        assert_eq!(a.label(-3.0), "10⁻³");
        let b = log_axis(0.1, 0.9, 6);
        assert!(b.ticks.len() >= 2 && !b.decades, "{:?}", b.ticks);
        assert_eq!(b.label(2f64.log10()), "2");
        let c = linear_axis(-0.05, 1.05, 6);
        assert_eq!(c.ticks.len(), 6);
        assert_eq!(c.label(0.4), "0.4");
        assert_eq!(fmt_sig(3.21e6, 3), "3.21e6");
        assert_eq!(fmt_sig(0.012345, 3), "0.0123");
        let d = linear_axis(0.0, 3e6, 4);
        assert_eq!(d.label(1e6), "1e6");
        let mut v: Vec<f64> = (1..=200).map(|i| 1.0 / (i as f64 * 0.005)).collect();
        let r = robust_range(&mut v, 0.05, 1.5, 0.5).unwrap();
        assert!(r.clipped_hi && r.hi < 100.0 && r.max == 200.0, "{r:?}");
    }
}
