//! The output of `cspr errors`: the nonlinear platform under bounded
//! cable-length errors against the first-order bounds.

use serde::Serialize;

use super::Header;
use crate::design::{Design, Vec3};
use crate::pose::errors::{ErrorAnalysis, ErrorStats};

/// Units of an error report.
#[derive(Debug, Clone, PartialEq, Serialize, serde::Deserialize, schemars::JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct ErrorUnits {
    /// position, delta, patterns, the position bound
    pub length: String,
    /// sigma_r
    pub sigma_r: String,
    /// the rotation bound
    pub rotation: crate::report::Text,
    /// sigma_p and every ratio
    pub ratio: crate::report::Text,
}

/// The first-order bounds sigma_p D and sigma_r D.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, serde::Deserialize, schemars::JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct Bounds {
    /// sigma_p D, design unit
    pub position: f64,
    /// sigma_r D, rad
    pub rotation: f64,
}

/// `cspr errors`'s report; `sigma_p`, `sigma_r`, `vertex` and `random` (each
/// with `max_position_ratio` and `max_rotation_ratio`) are a fixed interface.
#[derive(Debug, Clone, Serialize, serde::Deserialize, schemars::JsonSchema)]
pub struct ErrorReport {
    /// Design, unit, format version and units.
    #[serde(flatten)]
    pub header: Header<ErrorUnits>,
    /// the nominal position
    pub position: [f64; 3],
    /// the bound D of every cable-length error
    pub delta: f64,
    /// sigma_p at the pose
    pub sigma_p: f64,
    /// sigma_r at the pose
    pub sigma_r: f64,
    /// sigma_p D and sigma_r D
    pub bounds: Bounds,
    /// the 64 sign vertices of the error box
    pub vertex: ErrorStats,
    /// uniform random samples in the box (null with --samples 0)
    pub random: Option<ErrorStats>,
    /// the seed of the samples
    pub seed: u64,
}

impl ErrorReport {
    /// The report of an analysis at `p` for errors bounded by `delta`.
    pub fn new(design: &Design, p: Vec3, delta: f64, seed: u64, a: &ErrorAnalysis) -> Self {
        let u = design.unit();
        ErrorReport {
            header: Header::with_units(
                design,
                ErrorUnits {
                    length: u.symbol().to_string(),
                    sigma_r: format!("rad/{u}"),
                    rotation: "rad".into(),
                    ratio: "1 (dimensionless)".into(),
                },
            ),
            position: p.into(),
            delta,
            sigma_p: a.sigma_p,
            sigma_r: a.sigma_r,
            bounds: Bounds {
                position: a.sigma_p * delta,
                rotation: a.sigma_r * delta,
            },
            vertex: a.vertex,
            random: a.random,
            seed,
        }
    }
}
