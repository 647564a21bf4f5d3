//! The output of `cspr tolerance`: the built robot's position and rotation
//! errors under placement errors of its exit and attachment points, at one
//! pose or over a grid.

use serde::Serialize;

use super::Header;
use crate::design::{Design, Vec3};
use crate::pose::tolerance::{FirstOrder, ToleranceAnalysis, ToleranceStats, ToleranceSummary};
use crate::workspace::grid::Grid;

/// Units of a tolerance report.
#[derive(Debug, Clone, PartialEq, Serialize, serde::Deserialize, schemars::JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct ToleranceUnits {
    /// positions, the placement bound, placements, position errors
    pub length: String,
    /// rotation errors (angles of R')
    pub rotation: crate::report::Text,
    /// first_order.position_sensitivity
    pub position_sensitivity: crate::report::Text,
    /// first_order.rotation_sensitivity
    pub rotation_sensitivity: String,
    /// the ratios
    pub ratio: crate::report::Text,
}

impl ToleranceUnits {
    fn of(design: &Design) -> Self {
        let u = design.unit();
        ToleranceUnits {
            length: u.symbol().to_string(),
            rotation: "rad".into(),
            position_sensitivity: "1 (unit/unit, dimensionless)".into(),
            rotation_sensitivity: format!("rad/{u}"),
            ratio: "1 (dimensionless)".into(),
        }
    }
}

/// The worst errors found, vertices and random placements together.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, serde::Deserialize, schemars::JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct Worst {
    /// max |p' - p| (null when no solve converged)
    pub position_error: Option<f64>,
    /// max rotation angle
    pub rotation_error: Option<f64>,
}

/// `cspr tolerance --point`'s report.
#[derive(Debug, Clone, Serialize, serde::Deserialize, schemars::JsonSchema)]
pub struct ToleranceReport {
    /// Design, unit, format version and units.
    #[serde(flatten)]
    pub header: Header<ToleranceUnits>,
    /// the nominal (translational) position
    pub position: [f64; 3],
    /// E, the bound of every coordinate error of every A_i and B_i
    pub placement: f64,
    /// the seed of the random placements
    pub seed: u64,
    /// the first-order worst errors and sensitivities
    pub first_order: FirstOrder,
    /// the worst errors found by the direct kinematics
    pub worst: Worst,
    /// the 64 vertex placements (worst to first order)
    pub vertex: ToleranceStats,
    /// the random placements (null with --samples 0)
    pub random: Option<ToleranceStats>,
}

impl ToleranceReport {
    /// The report of the analysis `a` at `p`.
    pub fn new(design: &Design, p: Vec3, placement: f64, seed: u64, a: &ToleranceAnalysis) -> Self {
        ToleranceReport {
            header: Header::with_units(design, ToleranceUnits::of(design)),
            position: p.into(),
            placement,
            seed,
            first_order: a.first_order,
            worst: Worst {
                position_error: a.worst_position_error(),
                rotation_error: a.worst_rotation_error(),
            },
            vertex: a.vertex,
            random: a.random,
        }
    }
}

/// `cspr tolerance --box/--n`'s report: statistics over the grid.
#[derive(Debug, Clone, Serialize, serde::Deserialize, schemars::JsonSchema)]
pub struct ToleranceGridReport {
    /// Design, unit, format version and units.
    #[serde(flatten)]
    pub header: Header<ToleranceUnits>,
    /// the grid
    pub grid: Grid,
    /// E
    pub placement: f64,
    /// random placements per point
    pub samples: usize,
    /// the seed of the batch (point k uses pose::tolerance::point_seed(seed, k))
    pub seed: u64,
    /// grid points outside the static equilibrium workspace (singular ones
    /// included): left out, as in `cspr workspace`'s statistics
    pub outside_sew: usize,
    /// the statistics over the grid's SEW points (`points` of them)
    #[serde(flatten)]
    pub summary: ToleranceSummary,
}

impl ToleranceGridReport {
    /// The report of a grid's summary.
    pub fn new(design: &Design, grid: Grid, placement: f64, samples: usize, seed: u64, s: ToleranceSummary) -> Self {
        ToleranceGridReport {
            header: Header::with_units(design, ToleranceUnits::of(design)),
            grid,
            placement,
            samples,
            seed,
            outside_sew: 0,
            summary: s,
        }
    }
}
