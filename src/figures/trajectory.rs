//! The figure of `cspr trajectory` (like the paper's Fig. 6): the position
//! error |dp|_2 along the log with its first-order bound sigma_p |d rho|_inf
//! on top, the rotation angle with sigma_r |d rho|_inf below, against time.

use std::path::Path;

use super::{BLUE, ORANGE};
use crate::plot::{fmt_sig, line_svgs_stacked, LinePlot, OverlayStyle, PlotError, Series};
use crate::report::trajectory::{RowReport, TrajectoryReport};
use crate::spec::Unit;

/// The two panels of [`trajectory_plot`] as one SVG (`path` names it in
/// errors).
pub fn trajectory_plot(path: &Path, r: &TrajectoryReport, unit: Unit) -> Result<String, PlotError> {
    line_svgs_stacked(path, &trajectory_panels(r, unit), (900, 900))
}

/// Position error and its bound, then rotation angle and its bound, each a
/// series over the rows' times (gaps where a row has no value).
pub fn trajectory_panels(r: &TrajectoryReport, unit: Unit) -> [LinePlot; 2] {
    let ts: Vec<f64> = r.rows.iter().map(|q| q.t).collect();
    let col =
        |f: fn(&RowReport) -> Option<f64>| -> Vec<f64> { r.rows.iter().map(|q| f(q).unwrap_or(f64::NAN)).collect() };
    let series = |label: String, colour, ys, style| Series {
        label,
        colour,
        xs: ts.clone(),
        ys,
        style,
    };
    let s = &r.summary;
    let missing = s.rows - s.ok;
    let gaps = (missing > 0).then(|| {
        format!(
            "{missing} of {} rows without a bound ({} singular, {} unconverged): gaps in the lines",
            s.rows, s.singular, s.unconverged
        )
    });
    let note = |what: &str, max: Option<f64>, value_unit: &str, ratio: Option<f64>| {
        let mut n = vec![format!(
            "max {what} = {} {value_unit}; max ratio to the bound = {}",
            max.map_or("-".into(), |v| fmt_sig(v, 4)),
            ratio.map_or("-".into(), |v| fmt_sig(v, 4))
        )];
        n.extend(gaps.clone());
        n
    };
    let pos = LinePlot {
        title: format!("{}: position error along the trajectory", r.header.design),
        x_label: "t [s]".into(),
        y_label: format!("position error [{unit}]"),
        series: vec![
            series(
                format!("sigma_p |d rho|_inf [{unit}] (first-order bound)"),
                BLUE,
                col(|q| q.position_bound),
                OverlayStyle::Solid,
            ),
            series(
                format!("|dp|_2 [{unit}] (direct kinematics)"),
                ORANGE,
                col(|q| q.position_error),
                OverlayStyle::Solid,
            ),
        ],
        full_range: true,
        notes: note(
            "|dp|_2",
            s.max_position_error.map(|m| m.value),
            unit.symbol(),
            s.max_position_ratio.map(|m| m.value),
        ),
        ..LinePlot::default()
    };
    let rot = LinePlot {
        title: format!("{}: rotation along the trajectory", r.header.design),
        x_label: "t [s]".into(),
        y_label: "rotation angle [rad]".into(),
        series: vec![
            series(
                "sigma_r |d rho|_inf [rad] (first-order bound)".into(),
                BLUE,
                col(|q| q.rotation_bound),
                OverlayStyle::Solid,
            ),
            series(
                "angle of R_m R_c^T [rad] (direct kinematics)".into(),
                ORANGE,
                col(|q| q.rotation_angle),
                OverlayStyle::Solid,
            ),
        ],
        full_range: true,
        notes: note(
            "angle",
            s.max_rotation_angle.map(|m| m.value),
            "rad",
            s.max_rotation_ratio.map(|m| m.value),
        ),
        ..LinePlot::default()
    };
    [pos, rot]
}
