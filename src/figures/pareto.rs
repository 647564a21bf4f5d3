//! The figure of `cspr pareto`: the front of sigma_r against sigma_p (the
//! spec's statistic over the task grid), its knee, the initial design and
//! the weighted optimum.

use std::path::Path;

use super::BLUE;
use crate::plot::{fmt_sig, line_svg, LinePlot, OverlayStyle, PlotError, Series};
use crate::report::pareto::ParetoReport;

/// The front as one SVG (`path` names it in errors).
pub fn pareto_plot(path: &Path, r: &ParetoReport) -> Result<String, PlotError> {
    line_svg(path, &pareto_panel(r), (900, 700))
}

/// The panel of [`pareto_plot`].
pub fn pareto_panel(r: &ParetoReport) -> LinePlot {
    let u = r.unit.symbol();
    let stat = format!("{:?}", r.statistic).to_lowercase();
    let (xs, ys): (Vec<f64>, Vec<f64>) = r.front.iter().map(|e| (e.sigma_p, e.sigma_r)).unzip();
    let knee = &r.front[r.knee];
    let at =
        |e: &crate::report::pareto::FrontEntry| format!("{}, {} rad/{u}", fmt_sig(e.sigma_p, 4), fmt_sig(e.sigma_r, 4));
    LinePlot {
        title: format!("{}: Pareto front of {stat} sigma_r against {stat} sigma_p", r.name),
        x_label: format!("{stat} sigma_p over the task grid [1]"),
        y_label: format!("{stat} sigma_r over the task grid [rad/{u}]"),
        series: vec![
            Series {
                label: format!("front ({} non-dominated designs)", r.front.len()),
                colour: BLUE,
                xs: xs.clone(),
                ys: ys.clone(),
                style: OverlayStyle::Solid,
            },
            Series {
                label: "front designs".into(),
                colour: BLUE,
                xs,
                ys,
                style: OverlayStyle::Dots,
            },
        ],
        markers: vec![
            (knee.sigma_p, knee.sigma_r, "knee".into()),
            (r.initial.sigma_p, r.initial.sigma_r, "initial".into()),
            (r.weighted.sigma_p, r.weighted.sigma_r, "weighted".into()),
        ],
        notes: vec![
            format!(
                "initial design ({}), weighted optimum ({}), knee ({})",
                at(&r.initial),
                at(&r.weighted),
                at(knee)
            ),
            format!(
                "epsilon-constraint: min sigma_r subject to sigma_p <= eps; {} points asked (and the weighted optimum \
             of the spec), {} kept{}",
                r.points,
                r.front.len(),
                if r.dropped > 0 {
                    format!(" ({} dominated, duplicate or infeasible left out)", r.dropped)
                } else {
                    String::new()
                }
            ),
        ],
        full_range: true,
        ..LinePlot::default()
    }
}
