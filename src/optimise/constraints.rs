//! The constraints of a design task: what holds and by how much, for the
//! penalty (in [`crate::optimise::objective`]) and for the report.
//!
//! Every task grid point must be non-singular, clear of both singularity
//! loci (|det M_sup| and the pi_A ratio at or above their minima), and have
//! a tension margin at or above the minimum: with tension limits or a wrench
//! set, the wrench-feasibility margin (>= min_tension_margin, N); without,
//! the smallest tension (all cables taut: > 0, and >= min_tension_margin when
//! that is positive). Every exit point must lie inside the installation space
//! when one is given; every parameter within its bounds.

use serde::Serialize;

use crate::spec::Unit;
use crate::workspace::evaluator::{TaskCriteria, TaskMetrics};

/// One constraint as reported.
#[derive(Debug, Clone, PartialEq, Serialize, schemars::JsonSchema)]
pub struct ConstraintRow {
    /// what must hold
    pub description: String,
    /// the design's value (null where there is nothing to measure, e.g. a
    /// margin when every point is singular)
    pub value: Option<f64>,
    /// the bound
    pub bound: f64,
    /// `">="` (value must be at least the bound) or `"<="`
    pub relation: &'static str,
    /// unit of value and bound
    pub unit: String,
    /// whether it holds
    pub holds: bool,
}

/// Every constraint of a design, as reported.
#[derive(Debug, Clone, PartialEq, Serialize, schemars::JsonSchema)]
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
}

impl ConstraintsReport {
    /// True when every constraint holds.
    pub fn all_hold(&self) -> bool {
        [
            &self.non_singular,
            &self.min_det_m_sup,
            &self.min_pi_a_ratio,
            &self.min_tension_margin,
            &self.parameter_bounds,
        ]
        .into_iter()
        .chain(self.installation_space.as_ref())
        .all(|r| r.holds)
    }
}

/// Whether the tension constraint holds (`explicit`: limits or a wrench set
/// were given, so the margin is the wrench-feasibility margin).
pub fn margin_holds(t: &TaskMetrics, c: &TaskCriteria, explicit: bool) -> bool {
    let regular = t.points - t.singular;
    regular > 0
        && t.unsolved == 0
        && t.min_margin >= c.min_margin
        && (explicit || c.min_margin > 0.0 || t.min_margin > 0.0)
}

/// Every constraint of the penalty holds (the parameter bounds hold by
/// construction of the search).
pub fn all_hold(t: &TaskMetrics, c: &TaskCriteria, explicit: bool, installation_excess: f64) -> bool {
    t.singular == 0
        && t.min_det_m_sup >= c.min_det_m_sup
        && t.min_pi_a_ratio >= c.min_pi_a_ratio
        && margin_holds(t, c, explicit)
        && installation_excess <= 0.0
}

/// The report of a design's constraints. `installation_excess` is None
/// without an installation space; `bounds_excess` the largest excursion of a
/// free parameter outside its bounds (0 for any design the search returns).
pub fn report(
    t: &TaskMetrics,
    c: &TaskCriteria,
    explicit: bool,
    unit: Unit,
    installation_excess: Option<f64>,
    bounds_excess: f64,
) -> ConstraintsReport {
    let row = |description: String, value: Option<f64>, bound: f64, relation, unit: String, holds| ConstraintRow {
        description,
        value,
        bound,
        relation,
        unit,
        holds,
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
            t.singular == 0,
        ),
        min_det_m_sup: row(
            "clearance from plane Pi: |det M_sup| at every grid point".into(),
            Some(t.min_det_m_sup),
            c.min_det_m_sup,
            ">=",
            "1 (dimensionless)".into(),
            t.min_det_m_sup >= c.min_det_m_sup,
        ),
        min_pi_a_ratio: row(
            "clearance from quadric Sigma: |pi_A| / (|d_12||d_34||d_56|) at every grid point".into(),
            Some(t.min_pi_a_ratio),
            c.min_pi_a_ratio,
            ">=",
            "1 (dimensionless)".into(),
            t.min_pi_a_ratio >= c.min_pi_a_ratio,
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
            margin_holds(t, c, explicit),
        ),
        installation_space: installation_excess.map(|e| {
            row(
                "every exit point inside the installation space: largest distance outside it".into(),
                Some(e.max(0.0)),
                0.0,
                "<=",
                unit.symbol().into(),
                e <= 0.0,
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
    }
}
