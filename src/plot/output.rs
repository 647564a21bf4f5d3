//! The entry points: check the input, register the font, draw into a
//! bitmap or an SVG and encode it (PNG in memory, SVG as a string shown at
//! its nominal size).

use std::path::Path;

use plotters::coord::Shift;
use plotters::prelude::*;

use super::geometry::IRect;
use super::heatmap::draw_heatmap;
use super::line::draw_line_panel;
use super::text::ensure_font;
use super::{Heatmap, LinePlot, PlotError};

/// Smallest and largest accepted image side, pixels.
const MIN_SIZE: (u32, u32) = (200, 150);

const MAX_SIDE: u32 = 16384;

/// SVGs are drawn in a coordinate system this many times finer than shown.
const SVG_OVERSAMPLE: u32 = 2;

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
    if let super::Outside::Classes { class, labels } = &map.outside {
        if class.len() != n {
            return Err(format!(
                "outside classes have {} entries, the grid needs {n}",
                class.len()
            ));
        }
        if let Some(c) = class.iter().find(|&&c| c >= labels.len()) {
            return Err(format!("outside class {c} has no label (of {})", labels.len()));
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
    Ok(xml_legal(&svg).replacen(
        &format!("width=\"{}\" height=\"{}\"", size.0, size.1),
        &format!("width=\"{}\" height=\"{}\"", shown.0, shown.1),
        1,
    ))
}

/// An SVG with every character XML 1.0 forbids (controls other than tab
/// and line ends, the non-characters U+FFFE and U+FFFF), which only user
/// text (a design's name in a title) can bring, shown as U+FFFD: plotters
/// escapes markup but not these, and no XML reader takes a file that has
/// one.
fn xml_legal(svg: &str) -> String {
    let bad = |c: char| (c < ' ' && !matches!(c, '\t' | '\n' | '\r')) || matches!(c, '\u{FFFE}' | '\u{FFFF}');
    if !svg.contains(bad) {
        return svg.to_string();
    }
    svg.chars().map(|c| if bad(c) { '\u{FFFD}' } else { c }).collect()
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::plot::test_support::keep;
    use crate::plot::{ColourScale, OverlayStyle, Series};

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
            outside: Default::default(),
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
            shading: Vec::new(),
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
}
