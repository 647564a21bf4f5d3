//! The figure of `cspr trajectory` (like the paper's Fig. 6): the position
//! error |dp|_2 along the log with its first-order bound sigma_p |d rho|_inf
//! on top, the rotation angle with sigma_r |d rho|_inf below, against time.

use std::path::Path;

use super::{BLUE, ORANGE};
use crate::plot::{fmt_sig, line_svgs_stacked, LinePlot, OverlayStyle, PlotError, Series};
use crate::report::trajectory::{RowReport, TrajectoryReport};
use crate::spec::Unit;

/// Rows drawn per series before a long log is thinned.
const MAX_PLOTTED_ROWS: usize = 4000;

/// A series of more than `max` points thinned to its envelope: the rows in
/// max / 2 equal groups, each drawn as its smallest and largest value in
/// time order (a gap, NaN, where a group has a row without a value), so
/// that every peak stays visible.
fn envelope(xs: &[f64], ys: &[f64], max: usize) -> (Vec<f64>, Vec<f64>) {
    if xs.len() <= max {
        return (xs.to_vec(), ys.to_vec());
    }
    let groups = max / 2;
    let (mut ox, mut oy) = (Vec::with_capacity(max + groups), Vec::with_capacity(max + groups));
    for g in 0..groups {
        let (a, b) = (g * xs.len() / groups, (g + 1) * xs.len() / groups);
        let mut lo: Option<usize> = None;
        let mut hi: Option<usize> = None;
        let mut gap = false;
        for i in a..b {
            if !ys[i].is_finite() {
                gap = true;
                continue;
            }
            if lo.is_none_or(|l| ys[i] < ys[l]) {
                lo = Some(i);
            }
            if hi.is_none_or(|h| ys[i] > ys[h]) {
                hi = Some(i);
            }
        }
        if let (Some(l), Some(h)) = (lo, hi) {
            let (first, second) = if l <= h { (l, h) } else { (h, l) };
            ox.extend([xs[first], xs[second]]);
            oy.extend([ys[first], ys[second]]);
        }
        if gap {
            ox.push(xs[b - 1]);
            oy.push(f64::NAN);
        }
    }
    (ox, oy)
}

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
    let series = |label: String, colour, ys: Vec<f64>, style| {
        let (xs, ys) = envelope(&ts, &ys, MAX_PLOTTED_ROWS);
        Series {
            label,
            colour,
            xs,
            ys,
            style,
        }
    };
    let s = &r.summary;
    let thinned = (ts.len() > MAX_PLOTTED_ROWS).then(|| {
        format!(
            "{} rows drawn as the minimum and maximum of each of {} equal groups (no peak is lost)",
            ts.len(),
            MAX_PLOTTED_ROWS / 2
        )
    });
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
        n.extend(thinned.clone());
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

#[cfg(test)]
mod tests {
    use super::envelope;

    #[test]
    fn the_envelope_keeps_every_peak_and_gap() {
        let xs: Vec<f64> = (0..10_000).map(|i| i as f64 * 0.01).collect();
        let mut ys: Vec<f64> = xs.iter().map(|t| (7.0 * t).sin()).collect();
        ys[1234] = 5.0;
        ys[8000] = f64::NAN;
        let (ox, oy) = envelope(&xs, &ys, 400);
        assert!(ox.len() <= 600 && ox.windows(2).all(|w| w[0] <= w[1]));
        let finite = oy.iter().copied().filter(|y| y.is_finite());
        assert_eq!(finite.clone().fold(f64::MIN, f64::max), 5.0);
        let true_min = ys.iter().copied().filter(|y| y.is_finite()).fold(f64::MAX, f64::min);
        assert_eq!(finite.fold(f64::MAX, f64::min), true_min);
        assert_eq!(oy.iter().filter(|y| y.is_nan()).count(), 1);
        assert_eq!(
            envelope(&xs[..300], &ys[..300], 400),
            (xs[..300].to_vec(), ys[..300].to_vec())
        );
    }
}
