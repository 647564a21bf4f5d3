//! Annotations: labelled markers (numbered, with legend entries, when their
//! labels are long), centred notes and titles.

use plotters::coord::Shift;
use plotters::prelude::*;
use plotters::style::text_anchor::{HPos, Pos, VPos};

use super::draw::{de, draw_marker_symbol, ipt, Sizes};
use super::geometry::{PixRect, Pt};
use super::legend::{LegendEntry, Swatch};
use super::text::{font, text_size};

/// Markers are numbered on the plot (and explained in the legend) when any
/// label is long; short labels are written next to the points themselves.
fn markers_numbered(markers: &[(f64, f64, String)]) -> bool {
    markers.iter().any(|m| m.2.chars().count() > 8)
}

/// Legend entries of the markers: all of them when numbered, else only
/// those that are off the plot.
pub(super) fn marker_entries(markers: &[(f64, f64, String)], shown: &[bool]) -> Vec<LegendEntry> {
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

/// Numbered markers in pixel space (those outside `clip` are skipped).
pub(super) fn draw_markers<DB: DrawingBackend>(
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

pub(super) fn draw_centred_note<DB: DrawingBackend>(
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

pub(super) fn draw_title<DB: DrawingBackend>(
    root: &DrawingArea<DB, Shift>,
    text: &str,
    cx: i32,
    y: i32,
    size: f64,
) -> Result<(), String> {
    let style = font(size).pos(Pos::new(HPos::Center, VPos::Top));
    root.draw_text(text, &style, (cx, y)).map_err(de)
}
