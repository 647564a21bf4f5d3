//! The figures cspr draws: profiles (like the paper's Fig. 3) and slice maps
//! (Figs. 2 and 4), built from reports and drawn with [`crate::plot`]. They
//! return the files' bytes; the caller writes them with the run's other
//! outputs.

use std::path::{Path, PathBuf};

use crate::design::Design;
use crate::plot::{
    heatmap_png, line_svgs_stacked, ColourScale, Heatmap, LinePlot, Overlay, OverlayStyle, PlotError, Series,
};
use crate::report::ProfileReport;
use crate::spec::Unit;
use crate::workspace::map::SliceMap;

const BLUE: (u8, u8, u8) = (31, 119, 180);
const ORANGE: (u8, u8, u8) = (255, 127, 14);
const GREEN: (u8, u8, u8) = (44, 160, 44);

/// Files rendered for writing: (target path, bytes).
pub type Rendered = Vec<(PathBuf, Vec<u8>)>;

/// The names of the files [`map_plots`] renders into its folder.
pub const MAP_FILES: [&str; 2] = ["sigma_r.png", "sigma_p.png"];

/// Two stacked panels along z: sigma_r and its splits on top, sigma_p and its
/// splits below, the located minima marked (SVG; `path` names it in errors).
pub fn profile_plot(path: &Path, r: &ProfileReport, unit: Unit) -> Result<String, PlotError> {
    line_svgs_stacked(path, &profile_panels(r, unit), (900, 1000))
}

/// The two panels of [`profile_plot`]: sigma_r, sigma_r,xy, sigma_r,z, then
/// sigma_p, sigma_p,xy, sigma_p,z, each series the report's column of that
/// name (NaN where null), with the minima as markers.
pub fn profile_panels(r: &ProfileReport, unit: Unit) -> [LinePlot; 2] {
    let p = &r.profile;
    let zs: Vec<f64> = p.points.iter().map(|q| q.z).collect();
    let col = |f: fn(&crate::workspace::profile::ProfilePoint) -> Option<f64>| -> Vec<f64> {
        p.points.iter().map(|q| f(q).unwrap_or(f64::NAN)).collect()
    };
    let series = |label: &str, colour, ys, style| Series {
        label: label.into(),
        colour,
        xs: zs.clone(),
        ys,
        style,
    };
    let rot = LinePlot {
        title: format!(
            "{}: rotational sensitivity at x = {}, y = {} {unit}",
            r.design, p.x, p.y
        ),
        x_label: format!("z [{unit}]"),
        y_label: format!("sigma_r [rad/{unit}]"),
        series: vec![
            series("sigma_r", BLUE, col(|q| q.sigma_r), OverlayStyle::Solid),
            series("sigma_r,xy", ORANGE, col(|q| q.sigma_r_xy), OverlayStyle::Dashed),
            series("sigma_r,z", GREEN, col(|q| q.sigma_r_z), OverlayStyle::Dashed),
        ],
        log_y: true,
        equal_aspect: false,
        full_range: false,
        markers: p
            .minimum_sigma_r
            .iter()
            .map(|m| (m.z, m.value, format!("min at z = {:.4}", m.z)))
            .collect(),
    };
    let pos = LinePlot {
        title: format!("{}: translational sensitivity", r.design),
        x_label: format!("z [{unit}]"),
        y_label: "sigma_p [-]".into(),
        series: vec![
            series("sigma_p", BLUE, col(|q| q.sigma_p), OverlayStyle::Solid),
            series("sigma_p,xy", ORANGE, col(|q| q.sigma_p_xy), OverlayStyle::Dashed),
            series("sigma_p,z", GREEN, col(|q| q.sigma_p_z), OverlayStyle::Dashed),
        ],
        log_y: true,
        equal_aspect: false,
        full_range: false,
        markers: p
            .minimum_sigma_p
            .iter()
            .map(|m| (m.z, m.value, format!("min at z = {:.4}", m.z)))
            .collect(),
    };
    [rot, pos]
}

/// `sigma_r.png` and `sigma_p.png` in `dir` ([`MAP_FILES`]): log-scale maps,
/// grey outside the static equilibrium workspace, with its boundary (and the
/// wrench-feasible one when a requirement is given), plane Pi and quadric
/// Sigma drawn.
pub fn map_plots(dir: &Path, design: &Design, m: &SliceMap, explicit: bool) -> Result<Rendered, PlotError> {
    map_plots_with(dir, design, m, explicit, &[])
}

/// [`map_plots`] with more zero-contour overlays (e.g. a task box).
pub fn map_plots_with(
    dir: &Path,
    design: &Design,
    m: &SliceMap,
    explicit: bool,
    extra: &[Overlay],
) -> Result<Rendered, PlotError> {
    let unit = design.unit;
    let mask = m.in_sew();
    let mut overlays = map_overlays(m, explicit);
    overlays.extend(extra.iter().cloned());
    let markers: Vec<(f64, f64, String)> = design
        .a
        .iter()
        .enumerate()
        .filter(|(_, a)| a.x >= m.x.0 && a.x <= m.x.1 && a.y >= m.y.0 && a.y <= m.y.1)
        .map(|(i, a)| (a.x, a.y, format!("A{}", i + 1)))
        .collect();
    let mut files = Rendered::new();
    for (name, values, label) in [
        ("sigma_r", &m.sigma_r, format!("sigma_r [rad/{unit}]")),
        ("sigma_p", &m.sigma_p, "sigma_p [-]".to_string()),
    ] {
        let map = Heatmap {
            title: format!("{}: {name} at z = {} {unit}", design.name, m.z),
            x_label: format!("x [{unit}]"),
            y_label: format!("y [{unit}]"),
            colour_label: label,
            x: m.x,
            y: m.y,
            nx: m.nx,
            ny: m.ny,
            values,
            mask: Some(&mask),
            scale: ColourScale::Log,
            overlays: overlays.clone(),
            markers: markers.clone(),
        };
        let path = dir.join(format!("{name}.png"));
        let png = heatmap_png(&path, &map, (1000, 850))?;
        files.push((path, png));
    }
    Ok(files)
}

/// The zero-contour overlays of a slice map, each drawn from its own field:
/// the static-workspace boundary (min tension), plane Pi (det M_sup), quadric
/// Sigma (pi_A) and, when `explicit` (a requirement is given), the
/// wrench-feasible boundary (the margin).
pub fn map_overlays(m: &SliceMap, explicit: bool) -> Vec<Overlay> {
    let mut overlays = vec![
        Overlay {
            label: "static workspace boundary".into(),
            colour: (255, 255, 255),
            field: m.min_tension.clone(),
            style: OverlayStyle::Solid,
        },
        Overlay {
            label: "plane Pi (det M_sup = 0)".into(),
            colour: (220, 20, 20),
            field: m.det_m_sup.clone(),
            style: OverlayStyle::Solid,
        },
        Overlay {
            label: "quadric Sigma (pi_A = 0)".into(),
            colour: (0, 0, 0),
            field: m.pi_a.clone(),
            style: OverlayStyle::Solid,
        },
    ];
    if explicit {
        overlays.push(Overlay {
            label: "wrench-feasible boundary".into(),
            colour: (255, 0, 255),
            field: m.margin.clone(),
            style: OverlayStyle::Dashed,
        });
    }
    overlays
}

pub mod optimise;
