//! The figure of `cspr pareto`: the front of sigma_r against sigma_p (the
//! spec's statistic over the task grid), its knee, the initial design and
//! the weighted optimum. Drawn from a [`FrontView`], made from the report
//! (in memory, or read back from its JSON by `cspr html --pareto`).

use std::path::Path;

use super::BLUE;
use crate::plot::{fmt_sig, line_svg, LinePlot, OverlayStyle, PlotError, Series};
use crate::report::pareto::ParetoReport;

/// What the figure shows of a front.
#[derive(Debug, Clone, PartialEq)]
pub struct FrontView {
    /// the spec's name
    pub name: String,
    /// the length unit's symbol
    pub unit: String,
    /// `mean`, `p95` or `max`
    pub statistic: String,
    /// (sigma_p, sigma_r) of the front, by sigma_p
    pub front: Vec<(f64, f64)>,
    /// with a third axis, the margin level of each front point: the raised
    /// margin bound (N) or None for the spec's own, and whether it is the
    /// largest-margin design (empty without a third axis)
    pub levels: Vec<(Option<f64>, bool)>,
    /// index of the knee in `front`
    pub knee: usize,
    /// (sigma_p, sigma_r) of the initial design
    pub initial: (f64, f64),
    /// (sigma_p, sigma_r) of the weighted optimum
    pub weighted: (f64, f64),
    /// points asked for
    pub points: usize,
    /// points left out
    pub dropped: usize,
}

impl FrontView {
    /// The view of a report.
    pub fn of(r: &ParetoReport) -> Self {
        FrontView {
            name: r.name.clone(),
            unit: r.unit.symbol().to_string(),
            statistic: format!("{:?}", r.statistic).to_lowercase(),
            front: r.front.iter().map(|e| (e.sigma_p, e.sigma_r)).collect(),
            levels: if r.third_axis.is_some() {
                r.front.iter().map(|e| (e.margin_floor, e.largest_margin)).collect()
            } else {
                Vec::new()
            },
            knee: r.knee,
            initial: (r.initial.sigma_p, r.initial.sigma_r),
            weighted: (r.weighted.sigma_p, r.weighted.sigma_r),
            points: r.points,
            dropped: r.dropped,
        }
    }
}

/// The (sigma_p, sigma_r) extent of a front (1 for a single point, so that
/// relative comparisons stay finite).
fn extent(front: &[(f64, f64)]) -> (f64, f64) {
    let span = |f: fn(&(f64, f64)) -> f64| {
        let (lo, hi) = front
            .iter()
            .map(f)
            .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), v| (a.min(v), b.max(v)));
        if hi > lo {
            hi - lo
        } else {
            hi.abs().max(1.0)
        }
    };
    (span(|p| p.0), span(|p| p.1))
}

/// With a third axis: one line per margin level (the spec's bound, then
/// each raised one, by sigma_p) and the largest-margin design as dots.
fn level_series(r: &FrontView) -> Vec<Series> {
    const COLOURS: [(u8, u8, u8); 5] = [BLUE, (255, 127, 14), (44, 160, 44), (148, 103, 189), (140, 86, 75)];
    let mut floors: Vec<Option<f64>> = Vec::new();
    for (f, largest) in &r.levels {
        if !largest && !floors.contains(f) {
            floors.push(*f);
        }
    }
    floors.sort_by(|a, b| {
        a.unwrap_or(f64::NEG_INFINITY)
            .total_cmp(&b.unwrap_or(f64::NEG_INFINITY))
    });
    let mut out = Vec::new();
    for (k, floor) in floors.iter().enumerate() {
        let (xs, ys): (Vec<f64>, Vec<f64>) = r
            .front
            .iter()
            .zip(&r.levels)
            .filter(|(_, (f, largest))| !largest && f == floor)
            .map(|(p, _)| *p)
            .unzip();
        let label = match floor {
            None => format!("front, the spec's margin bound ({} designs)", xs.len()),
            Some(f) => format!("margin >= {} N ({} designs)", fmt_sig(*f, 4), xs.len()),
        };
        let colour = COLOURS[k % COLOURS.len()];
        out.push(Series {
            label,
            colour,
            xs: xs.clone(),
            ys: ys.clone(),
            style: OverlayStyle::Solid,
        });
        out.push(Series {
            label: String::new(),
            colour,
            xs,
            ys,
            style: OverlayStyle::Dots,
        });
    }
    let (xs, ys): (Vec<f64>, Vec<f64>) = r
        .front
        .iter()
        .zip(&r.levels)
        .filter(|(_, (_, largest))| *largest)
        .map(|(p, _)| *p)
        .unzip();
    if !xs.is_empty() {
        out.push(Series {
            label: "largest tension margin".into(),
            colour: (214, 39, 40),
            xs,
            ys,
            style: OverlayStyle::Dots,
        });
    }
    out
}

/// The front as one SVG (`path` names it in errors).
pub fn pareto_plot(path: &Path, r: &FrontView) -> Result<String, PlotError> {
    line_svg(path, &pareto_panel(r), (900, 700))
}

/// The panel of [`pareto_plot`].
pub fn pareto_panel(r: &FrontView) -> LinePlot {
    let (u, stat) = (&r.unit, &r.statistic);
    let (xs, ys): (Vec<f64>, Vec<f64>) = r.front.iter().copied().unzip();
    let knee = r.front[r.knee];
    let at = |(p, q): (f64, f64)| format!("{}, {} rad/{u}", fmt_sig(p, 4), fmt_sig(q, 4));
    LinePlot {
        title: format!("{}: Pareto front of {stat} sigma_r against {stat} sigma_p", r.name),
        x_label: format!("{stat} sigma_p over the task grid [1]"),
        y_label: format!("{stat} sigma_r over the task grid [rad/{u}]"),
        series: if r.levels.is_empty() {
            vec![
                Series {
                    label: format!(
                        "front ({} non-dominated design{})",
                        r.front.len(),
                        if r.front.len() == 1 { "" } else { "s" }
                    ),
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
            ]
        } else {
            level_series(r)
        },
        markers: {
            // the knee and the weighted optimum are often (nearly) the same design:
            // one marker when they are within 1 % of the extent
            let (dp, dr) = extent(&r.front);
            let same = (knee.0 - r.weighted.0).abs() <= 0.01 * dp && (knee.1 - r.weighted.1).abs() <= 0.01 * dr;
            let mut m = vec![(r.initial.0, r.initial.1, "initial".into())];
            if same {
                m.push((knee.0, knee.1, "knee = weighted optimum".into()));
            } else {
                m.push((knee.0, knee.1, "knee".into()));
                m.push((r.weighted.0, r.weighted.1, "weighted".into()));
            }
            m
        },
        notes: vec![
            format!(
                "initial design ({}), weighted optimum ({}), knee ({})",
                at(r.initial),
                at(r.weighted),
                at(knee)
            ),
            format!(
                "min sigma_r s.t. sigma_p <= eps: {} points asked{}, {} kept{}",
                r.points,
                if r.levels.is_empty() {
                    String::new()
                } else {
                    " per margin level, and the largest margin".to_string()
                },
                r.front.len(),
                if r.dropped > 0 {
                    format!(" ({} dominated or duplicate)", r.dropped)
                } else {
                    String::new()
                }
            ),
        ],
        full_range: true,
        ..LinePlot::default()
    }
}
