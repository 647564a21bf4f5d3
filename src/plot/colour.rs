//! Colours: the greys every plot shares and the heatmaps' colour map
//! (viridis).

use plotters::prelude::*;

/// Neutral grey for singular / undefined (non-finite) cells.
pub(super) const UNDEFINED_GREY: RGBColor = RGBColor(150, 150, 150);

pub(super) const DARK_GREY: RGBColor = RGBColor(70, 70, 70);

pub(super) const GRID_GREY: RGBColor = RGBColor(222, 222, 222);

pub(super) const MINOR_GREY: RGBColor = RGBColor(240, 240, 240);

pub(super) const HATCH_GREY: RGBColor = RGBColor(120, 120, 120);

pub(super) fn rgb(c: (u8, u8, u8)) -> RGBColor {
    RGBColor(c.0, c.1, c.2)
}

pub(super) fn viridis(u: f64) -> RGBColor {
    ViridisRGB::get_color(u.clamp(0.0, 1.0))
}

pub(super) fn lighten(c: RGBColor, f: f64) -> RGBColor {
    let l = |v: u8| (v as f64 + (255.0 - v as f64) * f).round() as u8;
    RGBColor(l(c.0), l(c.1), l(c.2))
}
