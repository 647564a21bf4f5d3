//! The constraints of a design task: what holds and by how much, for the
//! penalty (in [`crate::optimise::objective`]) and for the report.
//!
//! Every task grid point must be non-singular, clear of both singularity
//! loci (|det M_sup| and the pi_A ratio at or above their minima), and have
//! a tension margin at or above the minimum: with tension limits or a wrench
//! set, the wrench-feasibility margin (>= min_tension_margin, N); without,
//! the smallest tension (all cables taut: > 0, and >= min_tension_margin when
//! that is positive). Every exit point must lie inside the installation space
//! when one is given; every parameter within its bounds; and, with a
//! `robustness` section's `max_rotation`, the statistic of the
//! placement-tolerance rotation at or below it.

use serde::Serialize;
use std::borrow::Cow;

use crate::spec::Unit;
use crate::workspace::evaluator::{TaskCriteria, TaskMetrics};

/// One constraint as reported.
#[derive(Debug, Clone, PartialEq, Serialize, serde::Deserialize, schemars::JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct ConstraintRow {
    /// what must hold
    pub description: String,
    /// the design's value (null where there is nothing to measure, e.g. a
    /// margin when every point is singular)
    pub value: Option<f64>,
    /// the bound
    pub bound: f64,
    /// `">="` (value must be at least the bound) or `"<="`
    pub relation: Cow<'static, str>,
    /// unit of value and bound
    pub unit: String,
    /// whether it holds
    pub holds: bool,
}

/// Every constraint of a design, as reported.
#[derive(Debug, Clone, PartialEq, Serialize, serde::Deserialize, schemars::JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct ConstraintsReport {
    /// singular task grid points (either kind)
    pub non_singular: ConstraintRow,
    /// smallest |det M_sup| over the grid (clearance from plane Pi)
    pub min_det_m_sup: ConstraintRow,
    /// smallest |pi_A| / (|d_12||d_34||d_56|) over the grid (clearance from quadric Sigma)
    pub min_pi_a_ratio: ConstraintRow,
    /// smallest tension margin over the non-singular grid points
    pub min_tension_margin: ConstraintRow,
    /// largest distance of an exit point outside the installation space
    /// (null without one)
    pub installation_space: Option<ConstraintRow>,
    /// largest distance of a free parameter outside its bounds
    pub parameter_bounds: ConstraintRow,
    /// the robustness statistic of the placement-tolerance rotation (null
    /// without a `robustness.max_rotation`)
    pub robustness: Option<ConstraintRow>,
    /// smallest distance between the axes of two cables over the grid (the
    /// bound `constraints.min_cable_distance`, 0 without one)
    pub cable_distance: ConstraintRow,
    /// pairs of cables that cross somewhere in the task box, by the exact
    /// whole-box check (always on)
    pub cable_crossings: ConstraintRow,
    /// smallest clearance of a cable from the platform body over the grid
    /// (null without a `platform_body`)
    #[serde(skip_serializing_if = "Option::is_none")]
    pub body_clearance: Option<ConstraintRow>,
}

impl ConstraintsReport {
    /// Every constraint as the report writes it, in its order: (key, row),
    /// the row None where the report has null (not set in the spec); the
    /// body clearance only with a platform body, as the report leaves it out
    /// without one.
    pub fn rows(&self) -> Vec<(&'static str, Option<&ConstraintRow>)> {
        let mut rows = vec![
            ("non_singular", Some(&self.non_singular)),
            ("min_det_m_sup", Some(&self.min_det_m_sup)),
            ("min_pi_a_ratio", Some(&self.min_pi_a_ratio)),
            ("min_tension_margin", Some(&self.min_tension_margin)),
            ("installation_space", self.installation_space.as_ref()),
            ("parameter_bounds", Some(&self.parameter_bounds)),
            ("robustness", self.robustness.as_ref()),
            ("cable_distance", Some(&self.cable_distance)),
            ("cable_crossings", Some(&self.cable_crossings)),
        ];
        if let Some(b) = &self.body_clearance {
            rows.push(("body_clearance", Some(b)));
        }
        rows
    }

    /// The names of the constraints that do not hold, in report order.
    pub fn failing(&self) -> Vec<&'static str> {
        self.rows()
            .into_iter()
            .filter(|(_, r)| r.is_some_and(|r| !r.holds))
            .map(|(n, _)| n)
            .collect()
    }

    /// True when every constraint holds.
    pub fn all_hold(&self) -> bool {
        self.failing().is_empty()
    }
}

/// The tension rule: with `min_margin` the smallest margin over the solved
/// non-singular points (None when there is none) and `unsolved` the points
/// that could not be solved, the constraint holds when every point was
/// solved and the margin is at least `bound`, and, without tension limits or
/// a wrench set (`explicit` false) and a zero bound, strictly positive (all
/// cables taut).
pub fn margin_rule(min_margin: Option<f64>, unsolved: usize, bound: f64, explicit: bool) -> bool {
    unsolved == 0 && min_margin.is_some_and(|m| m >= bound && (explicit || bound > 0.0 || m > 0.0))
}

/// Which constraints of the penalty hold (the parameter bounds hold by
/// construction of the search).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Holds {
    /// no singular grid point
    pub non_singular: bool,
    /// |det M_sup| at or above its minimum everywhere
    pub min_det_m_sup: bool,
    /// the pi_A ratio at or above its minimum everywhere
    pub min_pi_a_ratio: bool,
    /// the tension rule ([`margin_rule`])
    pub min_tension_margin: bool,
    /// every exit point inside the installation space (true without one)
    pub installation_space: bool,
    /// the robustness statistic at or below max_rotation (true without one)
    pub robustness: bool,
    /// the two closest cables at least min_cable_distance apart everywhere
    /// (true without a bound)
    pub cable_distance: bool,
    /// no two cables cross anywhere in the task box
    pub cable_crossings: bool,
    /// no cable enters the platform body, and every one clears it by
    /// min_body_clearance everywhere (true without a body)
    pub body_clearance: bool,
}

impl Holds {
    /// From a design's task metrics; `installation_excess` is the signed
    /// distance of the farthest exit point outside the installation space
    /// (None without one).
    pub fn of(t: &TaskMetrics, c: &TaskCriteria, explicit: bool, installation_excess: Option<f64>) -> Self {
        let regular = t.points > t.singular;
        Holds {
            non_singular: t.singular == 0,
            min_det_m_sup: t.min_det_m_sup >= c.min_det_m_sup,
            min_pi_a_ratio: t.min_pi_a_ratio >= c.min_pi_a_ratio,
            min_tension_margin: margin_rule(
                (regular && t.min_margin.is_finite()).then_some(t.min_margin),
                t.unsolved,
                c.min_margin,
                explicit,
            ),
            installation_space: installation_excess.is_none_or(|e| e <= 0.0),
            robustness: match (t.tolerance_rotation, c.tolerance.and_then(|t| t.max_rotation)) {
                (Some(v), Some(bound)) => v <= bound,
                _ => true,
            },
            cable_distance: c.min_cable_distance <= 0.0 || t.min_cable_distance >= c.min_cable_distance,
            cable_crossings: t.crossings == 0,
            body_clearance: crate::workspace::body::body_holds(t.min_body_clearance, c.min_body_clearance),
        }
    }

    /// All of them.
    pub fn all(&self) -> bool {
        self.non_singular
            && self.min_det_m_sup
            && self.min_pi_a_ratio
            && self.min_tension_margin
            && self.installation_space
            && self.robustness
            && self.cable_distance
            && self.cable_crossings
            && self.body_clearance
    }
}

/// The report of a design's constraints. `installation_excess` is the
/// signed distance of the farthest exit point outside the installation
/// space (None without one); `bounds_excess` the largest excursion of a free
/// parameter outside its bounds (0 for any design the search returns: the
/// solvers' coordinate maps keep every parameter inside, so this row is a
/// record rather than a check that can fail).
pub fn report(
    t: &TaskMetrics,
    c: &TaskCriteria,
    explicit: bool,
    unit: Unit,
    installation_excess: Option<f64>,
    bounds_excess: f64,
) -> ConstraintsReport {
    let holds = Holds::of(t, c, explicit, installation_excess);
    let row = |description: String, value: Option<f64>, bound: f64, relation: &'static str, unit: String, holds| {
        ConstraintRow {
            description,
            value,
            bound,
            relation: relation.into(),
            unit,
            holds,
        }
    };
    let margin_text = if explicit {
        "every non-singular grid point is wrench-feasible with at least this tension margin (tension limits and \
         wrench set)"
            .to_string()
    } else if c.min_margin > 0.0 {
        "every non-singular grid point has all six tensions at or above this under gravity".to_string()
    } else {
        "every non-singular grid point is in the static equilibrium workspace (all six tensions > 0)".to_string()
    };
    ConstraintsReport {
        non_singular: row(
            "no task grid point is singular (actuation or constraint)".into(),
            Some(t.singular as f64),
            0.0,
            "<=",
            "points".into(),
            holds.non_singular,
        ),
        min_det_m_sup: row(
            "clearance from plane Pi: |det M_sup| at every grid point".into(),
            Some(t.min_det_m_sup),
            c.min_det_m_sup,
            ">=",
            "1 (dimensionless)".into(),
            holds.min_det_m_sup,
        ),
        min_pi_a_ratio: row(
            "clearance from quadric Sigma: |pi_A| / (|d_12||d_34||d_56|) at every grid point".into(),
            Some(t.min_pi_a_ratio),
            c.min_pi_a_ratio,
            ">=",
            "1 (dimensionless)".into(),
            holds.min_pi_a_ratio,
        ),
        min_tension_margin: row(
            if t.unsolved > 0 {
                format!(
                    "{margin_text}; {} points could not be solved and count as failing",
                    t.unsolved
                )
            } else {
                margin_text
            },
            t.min_margin.is_finite().then_some(t.min_margin),
            c.min_margin,
            ">=",
            "N".into(),
            holds.min_tension_margin,
        ),
        installation_space: installation_excess.map(|e| {
            row(
                "every exit point inside the installation space: largest distance outside it".into(),
                Some(e.max(0.0)),
                0.0,
                "<=",
                unit.symbol().into(),
                holds.installation_space,
            )
        }),
        parameter_bounds: row(
            "every free parameter within [min, max]: largest distance outside".into(),
            Some(bounds_excess),
            0.0,
            "<=",
            "parameter units".into(),
            bounds_excess <= 0.0,
        ),
        robustness: c.tolerance.and_then(|tc| {
            let bound = tc.max_rotation?;
            Some(row(
                format!(
                    "the {} over the task grid of the first-order {} platform rotation under placement errors up \
                     to {} {} (nominal cable lengths)",
                    tc.statistic.name(),
                    match tc.measure {
                        crate::workspace::evaluator::ToleranceMeasure::WorstCase => "worst-case",
                        crate::workspace::evaluator::ToleranceMeasure::Rms => "root-mean-square",
                    },
                    crate::spec::fmt_num(tc.placement),
                    unit.symbol()
                ),
                t.tolerance_rotation,
                bound,
                "<=",
                "rad".into(),
                holds.robustness,
            ))
        }),
        cable_distance: row(
            "the two closest cables (axis to axis) at every grid point: at least the cable diameter, or \
             constraints.min_cable_distance"
                .into(),
            t.min_cable_distance.is_finite().then_some(t.min_cable_distance),
            c.min_cable_distance,
            ">=",
            unit.symbol().into(),
            holds.cable_distance,
        ),
        cable_crossings: row(
            if t.crossings == 0 {
                "no two cables cross anywhere in the task box (exact check, not sampled)".into()
            } else {
                format!(
                    "no two cables cross anywhere in the task box (exact check, not sampled); crossing: {}",
                    crate::workspace::interference::pairs_of(t.crossings)
                        .iter()
                        .map(|(i, j)| format!("cables {}-{}", i + 1, j + 1))
                        .collect::<Vec<_>>()
                        .join(", ")
                )
            },
            Some(t.crossings.count_ones() as f64),
            0.0,
            "<=",
            "pairs".into(),
            holds.cable_crossings,
        ),
        // a body is measured at every point, so its clearance is finite
        body_clearance: t.min_body_clearance.is_finite().then(|| {
            row(
                "every cable's axis clear of the platform body at every grid point (none enters it): at least half \
                 the cable diameter, or constraints.min_body_clearance"
                    .into(),
                Some(t.min_body_clearance),
                c.min_body_clearance,
                ">=",
                unit.symbol().into(),
                holds.body_clearance,
            )
        }),
    }
}
