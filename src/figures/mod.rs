//! The figures cspr draws: profiles (like the paper's Fig. 3) and slice maps
//! (Figs. 2 and 4), built from reports and drawn with [`crate::plot`]. They
//! return the files' bytes; the caller writes them with the run's other
//! outputs.

use std::path::{Path, PathBuf};

use crate::design::Design;
use crate::plot::{
    fmt_sig, heatmap_png, line_svgs_stacked, ColourScale, Heatmap, LinePlot, Outside, Overlay, OverlayStyle, PlotError,
    Series, Shading, XMark,
};
use crate::pose::Singularity;
use crate::report::ProfileReport;
use crate::spec::Unit;
use crate::workspace::map::SliceMap;
use crate::workspace::profile::{Minimum, ProfilePoint};

const BLUE: (u8, u8, u8) = (31, 119, 180);
const ORANGE: (u8, u8, u8) = (255, 127, 14);
const GREEN: (u8, u8, u8) = (44, 160, 44);

/// Files rendered for writing: (target path, bytes).
pub type Rendered = Vec<(PathBuf, Vec<u8>)>;

/// The names of the files [`map_plots`] renders into its folder.
pub const MAP_FILES: [&str; 4] = ["sigma_r.png", "sigma_p.png", "tension_margin.png", "cable_distance.png"];

/// Two stacked panels along z: sigma_r and its splits on top, sigma_p and its
/// splits below (SVG; `path` names it in errors). Both panels shade the
/// samples outside the static equilibrium workspace, mark the singular
/// points by kind ([`singular_marks`]) and mark the located minima, with
/// their values and units in the legend, flagged when a minimum lies at an
/// end of the sampled interval or outside the workspace; when no sample is
/// in the workspace they say so instead of marking a minimum.
pub fn profile_plot(path: &Path, r: &ProfileReport, unit: Unit) -> Result<String, PlotError> {
    line_svgs_stacked(path, &profile_panels(r, unit), (900, 1000))
}

/// The two panels of [`profile_plot`]: sigma_r, sigma_r,xy, sigma_r,z, then
/// sigma_p, sigma_p,xy, sigma_p,z, each series the report's column of that
/// name (NaN where null), with the minima as markers.
pub fn profile_panels(r: &ProfileReport, unit: Unit) -> [LinePlot; 2] {
    let p = &r.profile;
    let zs: Vec<f64> = p.points.iter().map(|q| q.z).collect();
    let col = |f: fn(&ProfilePoint) -> Option<f64>| -> Vec<f64> {
        p.points.iter().map(|q| f(q).unwrap_or(f64::NAN)).collect()
    };
    let series = |label: &str, colour, ys, style| Series {
        label: label.into(),
        colour,
        xs: zs.clone(),
        ys,
        style,
    };
    let any_in_sew = p.points.iter().any(|q| q.in_sew);
    let shading = vec![Shading {
        label: OUTSIDE_SEW.into(),
        colour: SEW_SHADE,
        intervals: outside_sew(&p.points),
    }];
    let x_marks = singular_marks(&p.points);
    let notes = if any_in_sew {
        Vec::new()
    } else {
        vec!["no sampled point is in the static equilibrium workspace: no minimum shown".to_string()]
    };
    let minimum = |index: &str, m: &Option<Minimum>, value_unit: &str| -> Vec<(f64, f64, String)> {
        m.iter()
            .filter(|_| any_in_sew)
            .map(|m| (m.z, m.value, minimum_label(index, m, value_unit, unit)))
            .collect()
    };
    let rot = LinePlot {
        title: format!(
            "{}: rotational sensitivity at x = {}, y = {} {unit}",
            r.header.design, p.x, p.y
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
        markers: minimum("sigma_r", &p.minimum_sigma_r, &format!("rad/{unit}")),
        shading: shading.clone(),
        x_marks: x_marks.clone(),
        notes: notes.clone(),
    };
    let pos = LinePlot {
        title: format!("{}: translational sensitivity", r.header.design),
        x_label: format!("z [{unit}]"),
        y_label: format!("sigma_p [{unit}/{unit}]"),
        series: vec![
            series("sigma_p", BLUE, col(|q| q.sigma_p), OverlayStyle::Solid),
            series("sigma_p,xy", ORANGE, col(|q| q.sigma_p_xy), OverlayStyle::Dashed),
            series("sigma_p,z", GREEN, col(|q| q.sigma_p_z), OverlayStyle::Dashed),
        ],
        log_y: true,
        equal_aspect: false,
        full_range: false,
        markers: minimum("sigma_p", &p.minimum_sigma_p, &format!("{unit}/{unit}")),
        shading,
        x_marks,
        notes,
    };
    [rot, pos]
}

/// Shade of the samples outside the static equilibrium workspace.
const SEW_SHADE: (u8, u8, u8) = (210, 210, 210);
/// Plane Pi (actuation singularity), as on the maps.
const ACTUATION_RED: (u8, u8, u8) = (220, 20, 20);
/// Quadric Sigma (constraint singularity).
const CONSTRAINT_VIOLET: (u8, u8, u8) = (120, 40, 160);

/// "min sigma_r = 0.017349 rad/mm at z = -1698.8 mm", flagged "(at the end
/// of the sampled interval)" (the index may fall further beyond it) and
/// "(outside the SEW)" when so.
fn minimum_label(index: &str, m: &Minimum, value_unit: &str, unit: Unit) -> String {
    let label = format!(
        "min {index} = {} {value_unit} at z = {} {unit}",
        fmt_sig(m.value, 5),
        fmt_sig(m.z, 5)
    );
    let flags: Vec<&str> = [
        m.at_interval_end.then_some("at the end of the sampled interval"),
        (!m.in_sew).then_some("outside the SEW"),
    ]
    .into_iter()
    .flatten()
    .collect();
    if flags.is_empty() {
        label
    } else {
        format!("{label} ({})", flags.join(", "))
    }
}

/// The z intervals of the runs of samples outside the static equilibrium
/// workspace: each sample stands for the interval to the midpoints with its
/// neighbours (to the end of the sampled interval at either end).
fn outside_sew(points: &[ProfilePoint]) -> Vec<(f64, f64)> {
    let n = points.len();
    let mid = |i: usize| 0.5 * (points[i].z + points[i + 1].z);
    let mut out = Vec::new();
    let mut i = 0;
    while i < n {
        if points[i].in_sew {
            i += 1;
            continue;
        }
        let first = i;
        while i < n && !points[i].in_sew {
            i += 1;
        }
        let from = if first == 0 { points[0].z } else { mid(first - 1) };
        let to = if i == n { points[n - 1].z } else { mid(i - 1) };
        out.push((from, to));
    }
    out
}

/// Vertical lines where the profile meets a singularity, by kind: at every
/// sample classified singular (actuation when it is both, as reported), and
/// where det M_sup (actuation: plane Pi) or pi_A (constraint: quadric Sigma)
/// changes sign between consecutive non-singular samples, at the linearly
/// interpolated zero, or across singular samples, at their middle. A surface
/// the line touches without crossing it between two samples is not seen.
pub fn singular_marks(points: &[ProfilePoint]) -> Vec<XMark> {
    let mark = |x: f64, kind: Singularity| match kind {
        Singularity::Actuation => XMark {
            x,
            label: "actuation singularity (det M_sup = 0)".into(),
            colour: ACTUATION_RED,
            style: OverlayStyle::Solid,
        },
        Singularity::Constraint => XMark {
            x,
            label: "constraint singularity (pi_A = 0)".into(),
            colour: CONSTRAINT_VIOLET,
            style: OverlayStyle::Dashed,
        },
    };
    let mut marks: Vec<XMark> = points
        .iter()
        .filter_map(|q| q.singularity.map(|k| mark(q.z, k)))
        .collect();
    let regular: Vec<usize> = (0..points.len()).filter(|&i| points[i].singularity.is_none()).collect();
    for (kind, f) in [
        (
            Singularity::Actuation,
            (|q: &ProfilePoint| q.det_m_sup) as fn(&ProfilePoint) -> f64,
        ),
        (Singularity::Constraint, |q: &ProfilePoint| q.pi_a),
    ] {
        for w in regular.windows(2) {
            let (i, j) = (w[0], w[1]);
            let (a, b) = (f(&points[i]), f(&points[j]));
            if !((a < 0.0 && b > 0.0) || (a > 0.0 && b < 0.0)) {
                continue;
            }
            let z = if j == i + 1 {
                points[i].z + a / (a - b) * (points[j].z - points[i].z)
            } else {
                0.5 * (points[i + 1].z + points[j - 1].z)
            };
            // a singular sample of this kind already marks the crossing
            if !points[i + 1..j].iter().any(|q| q.singularity == Some(kind)) {
                marks.push(mark(z, kind));
            }
        }
    }
    marks
}

/// The bounds the tension-margin and cable-distance maps draw as contours
/// (none: not drawn).
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct MapBounds {
    /// the smallest tension margin, N (`constraints.min_tension_margin`)
    pub min_tension_margin: Option<f64>,
    /// the smallest cable distance, design unit
    /// (`constraints.min_cable_distance`; none or 0: no bound)
    pub min_cable_distance: Option<f64>,
}

/// The quantities of the slice maps, in the order of [`MAP_FILES`]: the file
/// of quantity `q` is `{q}.png` (`{q}{suffix}.png` for [`map_plots_with`]).
pub const MAP_QUANTITIES: [&str; 4] = ["sigma_r", "sigma_p", "tension_margin", "cable_distance"];

/// The legend text of the cells a slice map hatches.
pub const OUTSIDE_SEW: &str = "outside the static equilibrium workspace (SEW)";

/// The maps of [`MAP_FILES`] in `dir`: sigma_r and sigma_p (log scale), the
/// tension margin (N) and the smallest distance between two cables (design
/// unit, both linear), each hatched outside the static equilibrium
/// workspace, with its boundary (and the wrench-feasible one when a
/// requirement is given), plane Pi and quadric Sigma drawn, and the bounds
/// of `bounds` on the margin and cable-distance maps.
pub fn map_plots(
    dir: &Path,
    design: &Design,
    m: &SliceMap,
    explicit: bool,
    bounds: MapBounds,
) -> Result<Rendered, PlotError> {
    map_plots_with(dir, design, m, explicit, bounds, &[], ("", ""))
}

/// [`map_plots`] with more zero-contour overlays (e.g. a task box), the
/// files named `{quantity}{suffix}.png` and `note` after the height in the
/// titles (`(suffix, note)`).
pub fn map_plots_with(
    dir: &Path,
    design: &Design,
    m: &SliceMap,
    explicit: bool,
    bounds: MapBounds,
    extra: &[Overlay],
    (suffix, note): (&str, &str),
) -> Result<Rendered, PlotError> {
    let unit = design.unit();
    let mask = m.in_sew();
    let mut overlays = map_overlays(m, explicit);
    overlays.extend(extra.iter().cloned());
    let markers: Vec<(f64, f64, String)> = design
        .a()
        .iter()
        .enumerate()
        .filter(|(_, a)| a.x >= m.x.0 && a.x <= m.x.1 && a.y >= m.y.0 && a.y <= m.y.1)
        .map(|(i, a)| (a.x, a.y, format!("A{}", i + 1)))
        .collect();
    let bound = |label: String, values: &[f64], b: f64| Overlay {
        label,
        colour: BOUND_CYAN,
        field: values.iter().map(|&v| v - b).collect(),
        style: OverlayStyle::Dashed,
    };
    let margin_bound: Vec<Overlay> = bounds
        .min_tension_margin
        .map(|b| {
            bound(
                format!("margin bound {} N (constraints.min_tension_margin)", fmt_sig(b, 4)),
                &m.margin,
                b,
            )
        })
        .into_iter()
        .collect();
    let distance_bound: Vec<Overlay> = bounds
        .min_cable_distance
        .filter(|&b| b > 0.0)
        .map(|b| {
            bound(
                format!(
                    "cable distance bound {} {unit} (constraints.min_cable_distance)",
                    fmt_sig(b, 4)
                ),
                &m.cable_distance,
                b,
            )
        })
        .into_iter()
        .collect();
    let mut files = Rendered::new();
    // (quantity, values, colour-bar label, scale, more overlays)
    type MapOf<'a> = (&'a str, &'a Vec<f64>, String, ColourScale, Vec<Overlay>);
    let maps: [MapOf; 4] = [
        (
            "sigma_r",
            &m.sigma_r,
            format!("sigma_r [rad/{unit}]"),
            ColourScale::Log,
            vec![],
        ),
        (
            "sigma_p",
            &m.sigma_p,
            "sigma_p [-]".to_string(),
            ColourScale::Log,
            vec![],
        ),
        (
            "tension_margin",
            &m.margin,
            "tension margin [N]".to_string(),
            ColourScale::Linear,
            margin_bound,
        ),
        (
            "cable_distance",
            &m.cable_distance,
            format!("smallest cable distance [{unit}]"),
            ColourScale::Linear,
            distance_bound,
        ),
    ];
    for (name, values, label, scale, more) in maps {
        let mut overlays = overlays.clone();
        overlays.extend(more);
        let map = Heatmap {
            title: format!("{}: {name} at z = {} {unit}{note}", design.name(), m.z),
            x_label: format!("x [{unit}]"),
            y_label: format!("y [{unit}]"),
            colour_label: label,
            x: m.x,
            y: m.y,
            nx: m.nx,
            ny: m.ny,
            values,
            mask: Some(&mask),
            outside: Outside::One(OUTSIDE_SEW.into()),
            scale,
            overlays,
            markers: markers.clone(),
        };
        let path = dir.join(format!("{name}{suffix}.png"));
        let png = heatmap_png(&path, &map, (1000, 850))?;
        files.push((path, png));
    }
    Ok(files)
}

/// The colour of the bound contours on the margin and cable-distance maps.
const BOUND_CYAN: (u8, u8, u8) = (0, 220, 230);

/// The zero-contour overlays of a slice map, each drawn from its own field:
/// the static-workspace boundary (min tension), plane Pi (det M_sup), quadric
/// Sigma (pi_A), when `explicit` (a requirement is given) the
/// wrench-feasible boundary (the margin), and where two cables cross (one
/// per pair; a degenerate pair crossing everywhere has a legend entry only).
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
    for c in &m.crossings {
        let (i, j) = (c.cables.0 + 1, c.cables.1 + 1);
        overlays.push(Overlay {
            label: if c.everywhere {
                format!("cables {i}-{j} cross everywhere")
            } else {
                format!("cables {i}-{j} cross")
            },
            colour: (255, 140, 0),
            field: c.field.clone(),
            style: OverlayStyle::Dashed,
        });
    }
    overlays
}

pub mod errors;
pub mod optimise;
pub mod pareto;
pub mod sweep;
pub mod trajectory;
