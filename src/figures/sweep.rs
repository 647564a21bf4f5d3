//! The figures of `cspr sweep`, drawn from its report: a 1-D sweep as three
//! stacked line panels (SVG), a 2-D sweep as heatmaps (PNG), the infeasible
//! designs shaded (lines) or hatched (maps), one colour or pattern per first
//! failing constraint ([`SweepReport::first_failing`]), with a legend entry
//! `infeasible: <constraint>` each, and the initial design marked.

use std::path::Path;

use crate::plot::{
    heatmap_png, line_svgs_stacked, ColourScale, Heatmap, LinePlot, Outside, Overlay, OverlayStyle, PlotError,
};
use crate::plot::{Series, Shading, XMark};
use crate::report::sweep::{SweepPointReport, SweepReport};

const BLUE: (u8, u8, u8) = (31, 119, 180);
const ORANGE: (u8, u8, u8) = (255, 127, 14);
const GREEN: (u8, u8, u8) = (44, 160, 44);
const RED: (u8, u8, u8) = (214, 39, 40);
const GREY: (u8, u8, u8) = (90, 90, 90);
const PURPLE: (u8, u8, u8) = (148, 103, 189);
/// Shades of the infeasible intervals, one per first failing constraint (in
/// the order of [`SweepReport::first_failing`]).
const INFEASIBLE_SHADES: [(u8, u8, u8); 8] = [
    (245, 205, 205),
    (205, 215, 245),
    (210, 240, 210),
    (230, 210, 240),
    (250, 225, 190),
    (200, 235, 235),
    (225, 215, 200),
    (215, 215, 215),
];

/// The legend text of the designs whose first failing constraint is `name`.
pub fn infeasible_label(name: &str) -> String {
    format!("infeasible: {name}")
}

/// Per design of the report, the index in [`SweepReport::first_failing`]
/// of its first failing constraint (None: feasible), and the legend texts
/// of those classes (`infeasible: <constraint>`; an infeasible design whose
/// `failing` is empty gets a last class "infeasible: other").
pub fn infeasible_classes(r: &SweepReport) -> (Vec<Option<usize>>, Vec<String>) {
    let mut labels: Vec<String> = r.first_failing.iter().map(|n| infeasible_label(n)).collect();
    let other = labels.len();
    let mut any_other = false;
    let classes = r
        .points
        .iter()
        .map(|p| {
            (!p.feasible).then(|| {
                match p
                    .failing
                    .first()
                    .and_then(|f| r.first_failing.iter().position(|n| n == f))
                {
                    Some(k) => k,
                    None => {
                        any_other = true;
                        other
                    }
                }
            })
        })
        .collect();
    if any_other {
        labels.push(infeasible_label("other"));
    }
    (classes, labels)
}

/// The names of the files [`sweep_maps`] renders into its folder.
pub const SWEEP_MAP_FILES: [&str; 4] = ["objective.png", "sigma_r.png", "sigma_p.png", "min_tension_margin.png"];

/// The x intervals of the runs of infeasible designs along a 1-D sweep: each
/// design stands for the interval to the midpoints with its neighbours (to
/// the end of the sweep at either end).
pub fn infeasible_intervals(xs: &[f64], feasible: &[bool]) -> Vec<(f64, f64)> {
    let n = xs.len();
    let mid = |i: usize| 0.5 * (xs[i] + xs[i + 1]);
    let mut out = Vec::new();
    let mut i = 0;
    while i < n {
        if feasible[i] {
            i += 1;
            continue;
        }
        let first = i;
        while i < n && !feasible[i] {
            i += 1;
        }
        let from = if first == 0 { xs[0] } else { mid(first - 1) };
        let to = if i == n { xs[n - 1] } else { mid(i - 1) };
        out.push((from, to));
    }
    out
}

/// A 1-D sweep's figure (SVG; `path` names it in errors): J with both
/// normalised indices (log scale; with a `robustness` section its rotation
/// too), the smallest tension margin against its
/// bound, and both clearances against theirs, each panel with the
/// infeasible designs shaded and the initial design marked.
pub fn sweep_line_plot(path: &Path, r: &SweepReport) -> Result<String, PlotError> {
    line_svgs_stacked(path, &sweep_panels(r), (900, 1200))
}

/// The three panels of [`sweep_line_plot`].
pub fn sweep_panels(r: &SweepReport) -> [LinePlot; 3] {
    let axis = &r.axes[0];
    let xs = axis.values.clone();
    let col = |f: fn(&SweepPointReport) -> f64| -> Vec<f64> { r.points.iter().map(f).collect() };
    let series = |label: &str, colour, ys: Vec<f64>, style| Series {
        label: label.into(),
        colour,
        xs: xs.clone(),
        ys,
        style,
    };
    let bound = |label: String, value: f64| Series {
        label,
        colour: RED,
        xs: vec![xs[0], xs[xs.len() - 1]],
        ys: vec![value; 2],
        style: OverlayStyle::Dashed,
    };
    let (classes, labels) = infeasible_classes(r);
    let shading: Vec<Shading> = labels
        .iter()
        .enumerate()
        .map(|(k, label)| {
            let not_k: Vec<bool> = classes.iter().map(|&c| c != Some(k)).collect();
            Shading {
                label: label.clone(),
                colour: INFEASIBLE_SHADES[k % INFEASIBLE_SHADES.len()],
                intervals: infeasible_intervals(&xs, &not_k),
            }
        })
        .collect();
    let x_marks = vec![XMark {
        x: axis.initial,
        label: format!("initial design ({} = {} {})", axis.name, axis.initial, axis.unit),
        colour: GREY,
        style: OverlayStyle::Dashed,
    }];
    let notes = if r.feasible_points == 0 {
        vec!["no swept design is feasible".to_string()]
    } else {
        Vec::new()
    };
    let x_label = format!("{} [{}]", axis.name, axis.unit);
    let stat = r.statistic.name();
    let mut markers = vec![(axis.initial, r.initial.objective, "initial".to_string())];
    if let Some(b) = &r.best {
        markers.push((xs[b.index], b.objective, "best".to_string()));
    }
    let c = &r.constraints;
    let panel = |title: String, y_label: String, series: Vec<Series>, log_y: bool| LinePlot {
        title,
        x_label: x_label.clone(),
        y_label,
        series,
        log_y,
        equal_aspect: false,
        full_range: false,
        markers: Vec::new(),
        shading: shading.clone(),
        x_marks: x_marks.clone(),
        notes: notes.clone(),
    };
    let mut objective = panel(
        format!(
            "{}: sweep of {} ({stat} over {} task grid points)",
            r.header.design, axis.name, r.grid_points
        ),
        "J, sigma ratios [1]".into(),
        vec![
            series("J", BLUE, col(|p| p.objective), OverlayStyle::Solid),
            series(
                &format!("{stat} sigma_r / {}", crate::plot::fmt_sig(r.scales.sigma_r, 4)),
                ORANGE,
                col(|p| p.sigma_r_ratio),
                OverlayStyle::Dashed,
            ),
            series(
                &format!("{stat} sigma_p / {}", crate::plot::fmt_sig(r.scales.sigma_p, 4)),
                GREEN,
                col(|p| p.sigma_p_ratio),
                OverlayStyle::Dashed,
            ),
        ],
        true,
    );
    // with a robustness section: its statistic over its initial value
    if let Some(s) = r.scales.tolerance_rotation {
        objective.series.push(series(
            &format!("tolerance rotation / {} rad (robustness)", crate::plot::fmt_sig(s, 4)),
            PURPLE,
            r.points
                .iter()
                .map(|p| p.tolerance_rotation.map_or(f64::NAN, |t| t / s))
                .collect(),
            OverlayStyle::Solid,
        ));
    }
    objective.markers = markers;
    let margin = panel(
        "smallest tension margin over the task grid".into(),
        "margin [N]".into(),
        vec![
            series(
                "min tension margin",
                BLUE,
                col(|p| p.min_tension_margin.unwrap_or(f64::NAN)),
                OverlayStyle::Solid,
            ),
            bound(format!("bound {} N", c.min_tension_margin), c.min_tension_margin),
        ],
        false,
    );
    let mut clearance = panel(
        "clearances from the singularities (plane Pi, quadric Sigma)".into(),
        "clearance [1]".into(),
        vec![
            series("min |det M_sup|", BLUE, col(|p| p.min_det_m_sup), OverlayStyle::Solid),
            series("min pi_A ratio", ORANGE, col(|p| p.min_pi_a_ratio), OverlayStyle::Solid),
            bound(
                format!("bounds {} / {}", c.min_det_m_sup, c.min_pi_a_ratio),
                c.min_det_m_sup.max(c.min_pi_a_ratio),
            ),
        ],
        true,
    );
    // the bounds (1e-3 by default) stay in view
    clearance.full_range = true;
    [objective, margin, clearance]
}

/// A 2-D sweep's maps in `dir` ([`SWEEP_MAP_FILES`]): J, sigma_r and sigma_p
/// (log scale) and the smallest tension margin (linear) over the two swept
/// parameters, the infeasible designs hatched, one pattern and colour per
/// first failing constraint ([`infeasible_classes`]), the boundary of the
/// feasible region drawn, the initial design and the best feasible one
/// marked.
pub fn sweep_maps(dir: &Path, r: &SweepReport) -> Result<super::Rendered, PlotError> {
    let (ax, ay) = (&r.axes[0], &r.axes[1]);
    let (nx, ny) = (ax.values.len(), ay.values.len());
    let mask: Vec<bool> = r.points.iter().map(|p| p.feasible).collect();
    let (classes, labels) = infeasible_classes(r);
    let outside = Outside::Classes {
        class: classes.iter().map(|c| c.unwrap_or(0)).collect(),
        labels,
    };
    let boundary = Overlay {
        label: "feasible region boundary".into(),
        colour: (255, 255, 255),
        field: mask.iter().map(|&f| if f { 1.0 } else { -1.0 }).collect(),
        style: OverlayStyle::Solid,
    };
    let mut markers = vec![(ax.initial, ay.initial, "initial".to_string())];
    if let Some(b) = &r.best {
        markers.push((ax.values[b.index % nx], ay.values[b.index / nx], "best".to_string()));
    }
    let unit = r.header.unit;
    let stat = r.statistic.name();
    let mut files = super::Rendered::new();
    let maps: [(&str, Vec<f64>, String, ColourScale); 4] = [
        (
            "objective",
            r.points.iter().map(|p| p.objective).collect(),
            "J [1]".into(),
            ColourScale::Log,
        ),
        (
            "sigma_r",
            r.points.iter().map(|p| p.sigma_r).collect(),
            format!("{stat} sigma_r [rad/{unit}]"),
            ColourScale::Log,
        ),
        (
            "sigma_p",
            r.points.iter().map(|p| p.sigma_p).collect(),
            format!("{stat} sigma_p [1]"),
            ColourScale::Log,
        ),
        (
            "min_tension_margin",
            r.points
                .iter()
                .map(|p| p.min_tension_margin.unwrap_or(f64::NAN))
                .collect(),
            "min tension margin [N]".into(),
            ColourScale::Linear,
        ),
    ];
    for (name, values, label, scale) in maps {
        let map = Heatmap {
            title: format!("{}: {name}", r.header.design),
            x_label: format!("{} [{}]", ax.name, ax.unit),
            y_label: format!("{} [{}]", ay.name, ay.unit),
            colour_label: label,
            x: (ax.values[0], ax.values[nx - 1]),
            y: (ay.values[0], ay.values[ny - 1]),
            nx,
            ny,
            values: &values,
            mask: Some(&mask),
            outside: outside.clone(),
            scale,
            overlays: vec![boundary.clone()],
            markers: markers.clone(),
        };
        let path = dir.join(format!("{name}.png"));
        let png = heatmap_png(&path, &map, (1000, 850))?;
        files.push((path, png));
    }
    Ok(files)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn infeasible_runs_become_intervals() {
        let xs = [0.0, 1.0, 2.0, 3.0, 4.0];
        assert_eq!(infeasible_intervals(&xs, &[true; 5]), vec![]);
        assert_eq!(infeasible_intervals(&xs, &[false; 5]), vec![(0.0, 4.0)]);
        assert_eq!(
            infeasible_intervals(&xs, &[false, true, false, false, true]),
            vec![(0.0, 0.5), (1.5, 3.5)]
        );
        assert_eq!(
            infeasible_intervals(&xs, &[true, true, true, true, false]),
            vec![(3.5, 4.0)]
        );
    }
}
