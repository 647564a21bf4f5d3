//! Drawing in pixel space: the text sizes and line widths of a panel, and
//! strokes (clipped, solid or dashed, with round-jointed thick lines in
//! bitmaps).

use plotters::coord::Shift;
use plotters::prelude::*;

use super::geometry::{clip_polyline, dash_polyline, simplify, PixRect, Pt};
use super::OverlayStyle;

pub(super) fn ipt(p: Pt) -> (i32, i32) {
    (p.0.round() as i32, p.1.round() as i32)
}

pub(super) fn de<E: std::fmt::Display>(e: E) -> String {
    e.to_string()
}

/// Draw a pixel-space polyline, clipped to `clip`, solid or dashed; with an
/// optional white halo underneath for contrast on dark backgrounds.
#[allow(clippy::too_many_arguments)]
pub(super) fn stroke<DB: DrawingBackend>(
    root: &DrawingArea<DB, Shift>,
    pts: &[Pt],
    clip: &PixRect,
    colour: RGBColor,
    width: u32,
    style: OverlayStyle,
    halo: bool,
    z: &Sizes,
) -> Result<(), String> {
    if style == OverlayStyle::Dots {
        // a legend swatch (two points) shows three dots
        let dots: Vec<Pt> = match pts {
            [a, b] => (0..3)
                .map(|k| {
                    let t = 0.15 + 0.35 * k as f64;
                    (a.0 + t * (b.0 - a.0), a.1 + t * (b.1 - a.1))
                })
                .collect(),
            _ => pts.to_vec(),
        };
        let r = (z.px(2.0) as u32).max(width).max(1);
        for p in dots.iter().filter(|p| clip.contains(**p)) {
            root.draw(&Circle::new(ipt(*p), r, colour.filled())).map_err(de)?;
        }
        return Ok(());
    }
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

/// Font sizes and line widths for one panel, scaled with its size.
#[derive(Debug, Clone, Copy)]
pub(super) struct Sizes {
    pub(super) s: f64,
    /// drawing into a bitmap (thick lines drawn by `thick_polyline`)
    raster: bool,
    pub(super) title: f64,
    pub(super) label: f64,
    pub(super) tick: f64,
    pub(super) legend: f64,
}

impl Sizes {
    pub(super) fn for_panel(w: u32, h: u32, raster: bool) -> Self {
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
    pub(super) fn scaled(mut self, k: u32) -> Self {
        let k = k as f64;
        self.s *= k;
        self.title *= k;
        self.label *= k;
        self.tick *= k;
        self.legend *= k;
        self
    }
    pub(super) fn px(&self, v: f64) -> i32 {
        (v * self.s).round() as i32
    }
    /// Width of thin lines (frames, ticks).
    pub(super) fn thin(&self) -> u32 {
        self.s.round().max(1.0) as u32
    }
    pub(super) fn line(&self) -> u32 {
        (2.0 * self.s).round().max(1.0) as u32
    }
}

/// The marker symbol at pixel `c`: a white disc ringed in black with a
/// black dot (numbered markers and their legend swatch).
pub(super) fn draw_marker_symbol<DB: DrawingBackend>(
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
