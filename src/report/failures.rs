//! Why a design fails its constraints, in words a builder can act on: for
//! each failing constraint of an optimise report, the worst point, the cable
//! or pair, the load case and the limit ("cable 3 needs 62.1 N > max 60 N at
//! (250, 250, -500) mm under payload 0.5 kg, acceleration (+0.5, +0.5, +1)
//! m/s^2"), from the report's metrics and the design.

use serde::{Deserialize, Serialize};

use crate::design::{Design, Vec3};
use crate::optimise::constraints::ConstraintsReport;
use crate::optimise::job::ClarabelCheck;
use crate::plot::fmt_sig;
use crate::report::accuracy::point;
use crate::report::WorkspaceMetrics;
use crate::spec::Unit;
use crate::task::{Load, Requirement};
use crate::workspace::feasibility::{margin_cause, Limit};

/// One failing constraint, explained.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, schemars::JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct Failure {
    /// the constraint's key in `constraints` (or `clarabel_check`)
    pub constraint: String,
    /// what fails, where and by how much, in a sentence
    pub message: String,
    /// the worst grid point (P), design unit (null when the constraint is
    /// not about one point)
    pub at: Option<[f64; 3]>,
    /// the cables concerned, 1-based (empty when none in particular)
    pub cables: Vec<usize>,
    /// the load case at the worst point (tension constraints)
    pub load: Option<Load>,
    /// the value there (a tension, a distance, a clearance), in the
    /// constraint's unit
    pub value: Option<f64>,
    /// the limit it breaks, same unit
    pub limit: Option<f64>,
}

/// A number of a message.
fn v(x: f64) -> String {
    fmt_sig(x, 4)
}

/// A value and the bound it breaks, with enough digits to tell them apart
/// (4 significant, up to 10).
fn apart(value: f64, bound: f64) -> (String, String) {
    (4..=10)
        .map(|d| (fmt_sig(value, d), fmt_sig(bound, d)))
        .find(|(a, b)| a != b)
        .unwrap_or_else(|| (fmt_sig(value, 10), fmt_sig(bound, 10)))
}

/// A load case of a message: "payload 0.5 kg, acceleration (+0.5, +0.5, +1) m/s^2".
pub fn load_text(l: &Load) -> String {
    let a = |x: f64| {
        if x > 0.0 {
            format!("+{}", fmt_sig(x, 4))
        } else {
            fmt_sig(x, 4)
        }
    };
    format!(
        "payload {} kg, acceleration ({}, {}, {}) m/s^2",
        v(l.payload),
        a(l.acceleration[0]),
        a(l.acceleration[1]),
        a(l.acceleration[2])
    )
}

/// What the explanations are made from: an optimum's report sections.
pub struct Evidence<'a> {
    /// the design's unit
    pub unit: Unit,
    /// its workspace summary over the task grid (worst points)
    pub metrics: &'a WorkspaceMetrics,
    /// its constraints
    pub constraints: &'a ConstraintsReport,
    /// the Clarabel recheck of its margins
    pub clarabel_check: &'a ClarabelCheck,
    /// the worst grid point of its placement-tolerance rotation, with a
    /// `robustness` section
    pub robustness_worst_at: Option<[f64; 3]>,
}

/// The failures of the optimum `design` (its constraints that do not hold,
/// and a Clarabel recheck that disagrees), in report order.
pub fn failures_of(
    report: &Evidence<'_>,
    design: &Design,
    req: &Requirement,
    installation: Option<(Vec3, Vec3)>,
) -> Vec<Failure> {
    let unit = report.unit;
    let m = report.metrics;
    let mut out = Vec::new();
    let failure = |constraint: &str, message: String| Failure {
        constraint: constraint.into(),
        message,
        at: None,
        cables: Vec::new(),
        load: None,
        value: None,
        limit: None,
    };
    for (name, row) in report.constraints.rows() {
        let Some(row) = row.filter(|r| !r.holds) else {
            continue;
        };
        let f = match name {
            "min_tension_margin" => tension_failure(name, row.bound, m.min_tension_margin_at, design, req, unit),
            "non_singular" => Failure {
                at: m.min_det_m_sup_at,
                ..failure(
                    name,
                    format!(
                        "{} of the {} task grid points are singular (actuation {}, constraint {}): the tensions \
                         and indices are undefined there",
                        m.singular.actuation + m.singular.constraint,
                        m.points,
                        m.singular.actuation,
                        m.singular.constraint
                    ),
                )
            },
            "min_det_m_sup" | "min_pi_a_ratio" => {
                let (value, at, locus) = if name == "min_det_m_sup" {
                    (m.min_det_m_sup, m.min_det_m_sup_at, "plane Pi (actuation singularity)")
                } else {
                    (
                        m.min_pi_a_ratio,
                        m.min_pi_a_ratio_at,
                        "quadric Sigma (constraint singularity)",
                    )
                };
                Failure {
                    at,
                    value,
                    limit: Some(row.bound),
                    ..failure(
                        name,
                        format!(
                            "{name} is {} < {} at {}: the platform comes too close to {locus}",
                            value.map_or("n/a".into(), v),
                            v(row.bound),
                            at.map_or("n/a".into(), |p| point(&p, unit))
                        ),
                    )
                }
            }
            "installation_space" => installation_failure(name, design, installation, unit),
            "cable_distance" => {
                let cables = m.min_cable_distance_cables.map_or(Vec::new(), |c| c.to_vec());
                let (d, b) = apart(m.min_cable_distance.unwrap_or(f64::NAN), row.bound);
                Failure {
                    at: m.min_cable_distance_at,
                    cables: cables.clone(),
                    value: m.min_cable_distance,
                    limit: Some(row.bound),
                    ..failure(
                        name,
                        format!(
                            "cables {} come within {d} {unit} of each other at {}, below the {b} {unit} asked",
                            cables.iter().map(|c| c.to_string()).collect::<Vec<_>>().join(" and "),
                            m.min_cable_distance_at.map_or("n/a".into(), |p| point(&p, unit)),
                        ),
                    )
                }
            }
            "cable_crossings" => Failure {
                cables: m.crossing_cables.iter().flatten().copied().collect(),
                ..failure(
                    name,
                    format!(
                        "cables {} cross somewhere in the task box (exact check of the whole box): they would pass \
                         through each other",
                        m.crossing_cables
                            .iter()
                            .map(|[i, j]| format!("{i}-{j}"))
                            .collect::<Vec<_>>()
                            .join(", ")
                    ),
                )
            },
            "body_clearance" => {
                let (d, b) = apart(m.min_body_clearance.unwrap_or(f64::NAN), row.bound);
                Failure {
                    at: m.min_body_clearance_at,
                    cables: m.min_body_clearance_cable.into_iter().collect(),
                    value: m.min_body_clearance,
                    limit: Some(row.bound),
                    ..failure(
                        name,
                        format!(
                            "cable {} comes within {d} {unit} of the platform body at {}, below the {b} {unit} asked",
                            m.min_body_clearance_cable.map_or("?".into(), |c| c.to_string()),
                            m.min_body_clearance_at.map_or("n/a".into(), |p| point(&p, unit)),
                        ),
                    )
                }
            }
            "robustness" => {
                let at = report.robustness_worst_at;
                Failure {
                    at,
                    value: row.value,
                    limit: Some(row.bound),
                    ..failure(
                        name,
                        format!(
                            "the placement-tolerance rotation is {} rad > max_rotation {} rad (worst at {})",
                            row.value.map_or("n/a".into(), v),
                            v(row.bound),
                            at.map_or("n/a".into(), |p| point(&p, unit))
                        ),
                    )
                }
            }
            _ => Failure {
                value: row.value,
                limit: Some(row.bound),
                ..failure(
                    name,
                    format!(
                        "{}: {} {} {} does not hold",
                        row.description,
                        row.value.map_or("n/a".into(), v),
                        row.relation,
                        v(row.bound)
                    ),
                )
            },
        };
        out.push(f);
    }
    let c = report.clarabel_check;
    if c.holds == Some(false) {
        let bound = report.constraints.min_tension_margin.bound;
        let mut f = tension_failure("clarabel_check", bound, c.min_tension_margin_at, design, req, unit);
        let (got, want) = apart(c.min_tension_margin.unwrap_or(f64::NAN), bound);
        let lp = format!(
            "the Clarabel LP finds a smallest margin of {got} N{}, below {want} N",
            c.min_tension_margin_at
                .map_or(String::new(), |p| format!(" at {}", point(&p, unit)))
        );
        // the closed form's failure already names the cable; else say it here
        f.message = if report.constraints.min_tension_margin.holds {
            format!("{lp}: {}", f.message)
        } else {
            format!("{lp}, as the closed form does")
        };
        out.push(f);
    }
    out
}

/// The tension margin at its worst point: which cable, load and limit.
fn tension_failure(
    name: &str,
    bound: f64,
    at: Option<[f64; 3]>,
    design: &Design,
    req: &Requirement,
    unit: Unit,
) -> Failure {
    let cause = at.and_then(|p| margin_cause(design, req, &Vec3::from(p)));
    let Some((c, p)) = cause.zip(at) else {
        return Failure {
            constraint: name.into(),
            message: "every task grid point is singular: no tension is defined".into(),
            at,
            cables: Vec::new(),
            load: None,
            value: None,
            limit: None,
        };
    };
    let what = match c.limit {
        Limit::Max => format!("needs {} N > max {} N", v(c.tension), v(c.bound)),
        Limit::Min if req.limits.min > 0.0 => format!("carries {} N < min {} N", v(c.tension), v(c.bound)),
        Limit::Min => format!("carries {} N", v(c.tension)),
    };
    let wanted = match c.limit {
        Limit::Max => format!("at most {} N", v(c.bound - bound)),
        Limit::Min => format!("at least {} N", v(c.bound + bound)),
    };
    Failure {
        constraint: name.into(),
        message: format!(
            "cable {} {what} at {} under {} (margin {} N; every cable must carry {wanted} at every point and load)",
            c.cable + 1,
            point(&p, unit),
            load_text(&c.load),
            v(c.margin)
        ),
        at: Some(p),
        cables: vec![c.cable + 1],
        load: Some(c.load),
        value: Some(c.tension),
        limit: Some(c.bound),
    }
}

/// The exit point farthest outside the installation space.
fn installation_failure(name: &str, design: &Design, space: Option<(Vec3, Vec3)>, unit: Unit) -> Failure {
    let mut worst = (f64::NEG_INFINITY, 0, 0, "");
    if let Some((lo, hi)) = space {
        for (i, a) in design.a().iter().enumerate() {
            for k in 0..3 {
                for (d, side) in [(lo[k] - a[k], "min"), (a[k] - hi[k], "max")] {
                    if d > worst.0 {
                        worst = (d, i, k, side);
                    }
                }
            }
        }
    }
    let (d, i, k, side) = worst;
    let a = design.a()[i];
    Failure {
        constraint: name.into(),
        message: format!(
            "exit point {} at {} is {} {unit} outside the installation space (beyond its {side} {})",
            i + 1,
            point(&[a.x, a.y, a.z], unit),
            v(d),
            ["x", "y", "z"][k]
        ),
        at: None,
        cables: vec![i + 1],
        load: None,
        value: Some(d),
        limit: Some(0.0),
    }
}
