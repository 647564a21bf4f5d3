//! Colours: the greys every plot shares and the heatmaps' colour map
//! (viridis).

use plotters::prelude::*;

/// Neutral grey for singular / undefined (non-finite) cells.
pub(super) const UNDEFINED_GREY: RGBColor = RGBColor(150, 150, 150);

pub(super) const DARK_GREY: RGBColor = RGBColor(70, 70, 70);

pub(super) const GRID_GREY: RGBColor = RGBColor(222, 222, 222);

pub(super) const MINOR_GREY: RGBColor = RGBColor(240, 240, 240);

pub(super) const HATCH_GREY: RGBColor = RGBColor(120, 120, 120);

/// The hatch colours of classes of masked cells (e.g. one per failing
/// constraint), in order; each class also has a pattern of its own.
pub(super) const CLASS_COLOURS: [RGBColor; 8] = [
    RGBColor(200, 30, 30),
    RGBColor(30, 70, 200),
    RGBColor(20, 130, 50),
    RGBColor(140, 40, 170),
    RGBColor(210, 110, 0),
    RGBColor(0, 130, 140),
    RGBColor(110, 70, 30),
    RGBColor(0, 0, 0),
];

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
