//! Legends: entries (line swatches, colour patches, markers), their layout
//! in rows and drawing them.

use plotters::coord::Shift;
use plotters::prelude::*;
use plotters::style::text_anchor::{HPos, Pos, VPos};

use super::colour::DARK_GREY;
use super::draw::{de, draw_marker_symbol, stroke, Sizes};
use super::geometry::{IRect, PixRect};
use super::text::{font, text_size};
use super::OverlayStyle;

pub(super) enum Swatch {
    Line(RGBColor, OverlayStyle),
    /// A filled patch, hatched when a hatch is given.
    Patch(RGBColor, Option<Hatch>),
    Marker,
}

/// A hatch: one of [`HATCH_PATTERNS`] line patterns in a colour.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(super) struct Hatch {
    pub(super) pattern: usize,
    pub(super) colour: RGBColor,
}

/// The hatch line patterns: `/`, `\`, horizontal, vertical.
pub(super) const HATCH_PATTERNS: usize = 4;

impl Hatch {
    /// Whether pixel (x, y) is on a line of the hatch.
    pub(super) fn at(&self, x: i32, y: i32) -> bool {
        match self.pattern % HATCH_PATTERNS {
            0 => (x + y).rem_euclid(7) == 0,
            1 => (x - y).rem_euclid(7) == 0,
            2 => y.rem_euclid(6) == 0,
            _ => x.rem_euclid(6) == 0,
        }
    }
}

pub(super) struct LegendEntry {
    pub(super) swatch: Swatch,
    pub(super) text: String,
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

pub(super) fn legend_height<DB: DrawingBackend>(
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

pub(super) fn draw_legend<DB: DrawingBackend>(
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
            Swatch::Patch(c, hatch) => {
                let h = z.px(7.0);
                let (a, b) = ((x0 + z.px(3.0), yc - h), (x0 + sw - z.px(3.0), yc + h));
                root.draw(&Rectangle::new([a, b], c.filled())).map_err(de)?;
                if let Some(hatch) = hatch {
                    hatch_rect(root, a, b, hatch)?;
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

fn hatch_rect<DB: DrawingBackend>(
    root: &DrawingArea<DB, Shift>,
    a: (i32, i32),
    b: (i32, i32),
    hatch: Hatch,
) -> Result<(), String> {
    for y in a.1..=b.1 {
        for x in a.0..=b.0 {
            if hatch.at(x, y) {
                root.draw_pixel((x, y), &hatch.colour).map_err(de)?;
            }
        }
    }
    Ok(())
}
