//! The error clouds of `cspr errors --plot`: the nonlinear platform's
//! position errors dp and rotations dphi under bounded cable-length errors,
//! in top (x-y) and side (x-z) projections, against the first-order bounds
//! sigma_p D and sigma_r D (circles: every projection of the ball |dx| <= bound
//! lies inside its circle).

use std::path::Path;

use crate::design::Vec3;
use crate::plot::{fmt_sig, line_svgs_grid, LinePlot, OverlayStyle, PlotError, Series};
use crate::pose::errors::ErrorCloud;
use crate::report::errors::ErrorReport;

const BLUE: (u8, u8, u8) = (31, 119, 180);
const ORANGE: (u8, u8, u8) = (255, 127, 14);
const RED: (u8, u8, u8) = (214, 39, 40);

/// Four panels: position top and side view, rotation top and side view.
pub fn errors_plot(path: &Path, r: &ErrorReport, cloud: &ErrorCloud) -> Result<String, PlotError> {
    let u = r.header.unit.symbol();
    let [x, y, z] = r.position.map(|v| fmt_sig(v, 6));
    let title = format!(
        "{}: errors at ({x}, {y}, {z}) {u} for |d rho_i| <= {} {u}",
        r.header.design,
        fmt_sig(r.delta, 4)
    );
    let ratios = |s: &crate::pose::errors::ErrorStats| {
        let failed = if s.unconverged > 0 {
            format!(" ({} without a pose, left out)", s.unconverged)
        } else {
            String::new()
        };
        match (s.max_position_ratio, s.max_rotation_ratio) {
            (Some(p), Some(r)) => format!(
                "{failed}: max |dp| / sigma_p D = {}, max |dphi| / sigma_r D = {}",
                fmt_sig(p, 4),
                fmt_sig(r, 4)
            ),
            _ => format!("{failed}: no solve converged"),
        }
    };
    let mut notes = vec![format!("64 vertices{}", ratios(&r.vertex))];
    if let Some(s) = &r.random {
        let shown = if cloud.random.len() < s.samples {
            format!(" ({} shown)", cloud.random.len())
        } else {
            String::new()
        };
        notes.push(format!("{} random samples{shown}{}", s.samples, ratios(s)));
    }
    let mut panels = Vec::new();
    for (rotation, quantity, unit, bound, bound_name) in [
        (false, "dp", u.to_string(), r.bounds.position, "sigma_p D"),
        (true, "dphi", "rad".to_string(), r.bounds.rotation, "sigma_r D"),
    ] {
        for (axes, view) in [((0, 1), "top view"), ((0, 2), "side view")] {
            let pick = |pts: &[(Vec3, Vec3)]| -> (Vec<f64>, Vec<f64>) {
                pts.iter()
                    .map(|(dp, dphi)| {
                        let v = if rotation { dphi } else { dp };
                        (v[axes.0], v[axes.1])
                    })
                    .unzip()
            };
            let mut series = Vec::new();
            if r.random.is_some() {
                let (xs, ys) = pick(&cloud.random);
                series.push(Series {
                    label: "random samples".into(),
                    colour: BLUE,
                    xs,
                    ys,
                    style: OverlayStyle::Dots,
                });
            }
            let (xs, ys) = pick(&cloud.vertex);
            series.push(Series {
                label: "sign vertices".into(),
                colour: ORANGE,
                xs,
                ys,
                style: OverlayStyle::Dots,
            });
            let (xs, ys) = (0..=180)
                .map(|k| {
                    let t = k as f64 * std::f64::consts::TAU / 180.0;
                    (bound * t.cos(), bound * t.sin())
                })
                .unzip();
            series.push(Series {
                label: format!("first-order bound {bound_name} = {} {unit}", fmt_sig(bound, 4)),
                colour: RED,
                xs,
                ys,
                style: OverlayStyle::Dashed,
            });
            let name = ["x", "y", "z"];
            let first = panels.is_empty();
            panels.push(LinePlot {
                title: if first {
                    title.clone()
                } else {
                    format!("{}: {view}", if rotation { "rotation" } else { "position" })
                },
                x_label: format!("{quantity}_{} [{unit}]", name[axes.0]),
                y_label: format!("{quantity}_{} [{unit}]", name[axes.1]),
                series,
                log_y: false,
                equal_aspect: true,
                full_range: true,
                markers: Vec::new(),
                shading: Vec::new(),
                x_marks: Vec::new(),
                notes: if first {
                    std::iter::once(format!("position: {view}"))
                        .chain(notes.iter().cloned())
                        .collect()
                } else {
                    Vec::new()
                },
            });
        }
    }
    line_svgs_grid(path, &panels, 2, (1300, 1300))
}
