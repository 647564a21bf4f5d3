//! The output of `cspr trajectory`: per log row the position error and the
//! rotation angle between the commanded and the measured pose, against the
//! first-order bounds sigma_p |d rho|_inf and sigma_r |d rho|_inf (the
//! paper's Fig. 6), and the worst of them.

use serde::Serialize;

use super::Header;
use crate::design::Design;
use crate::pose::trajectory::{RowAnalysis, RowStatus, TrajectoryAnalysis, TrajectorySummary};
use crate::pose::Singularity;

/// Units of a trajectory report.
#[derive(Debug, Clone, PartialEq, Serialize, serde::Deserialize, schemars::JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct TrajectoryUnits {
    /// time t
    pub time: crate::report::Text,
    /// positions, length errors, position errors and bounds
    pub length: String,
    /// rotation angles and bounds
    pub rotation: crate::report::Text,
    /// sigma_p
    pub sigma_p: crate::report::Text,
    /// sigma_r
    pub sigma_r: String,
    /// every ratio
    pub ratio: crate::report::Text,
}

/// One row of the log, analysed. A quantity that is undefined for the row
/// (no pose found, a singular commanded pose, d rho at the solver's
/// resolution) is null.
#[derive(Debug, Clone, Serialize, serde::Deserialize, schemars::JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct RowReport {
    /// time
    pub t: f64,
    /// "ok", "singular", "commanded-unconverged", "measured-unconverged"
    pub status: RowStatus,
    /// position of the commanded pose (direct kinematics of the commanded
    /// lengths)
    pub commanded_position: Option<[f64; 3]>,
    /// rotation angle of the commanded pose (0 for a translational command)
    pub commanded_rotation_angle: Option<f64>,
    /// position of the measured pose
    pub measured_position: Option<[f64; 3]>,
    /// |d rho|_inf = max_i |measured_i - commanded_i|
    pub length_error: f64,
    /// |p_m - p_c|_2
    pub position_error: Option<f64>,
    /// angle of R_m R_c^T
    pub rotation_angle: Option<f64>,
    /// sigma_p at the commanded position
    pub sigma_p: Option<f64>,
    /// sigma_r at the commanded position
    pub sigma_r: Option<f64>,
    /// sigma_p |d rho|_inf
    pub position_bound: Option<f64>,
    /// sigma_r |d rho|_inf
    pub rotation_bound: Option<f64>,
    /// position_error / position_bound
    pub position_ratio: Option<f64>,
    /// rotation_angle / rotation_bound
    pub rotation_ratio: Option<f64>,
    /// the singularity of the commanded pose, if any
    pub singularity: Option<Singularity>,
}

impl RowReport {
    /// The report entry of an analysed row.
    pub fn new(r: &RowAnalysis) -> Self {
        let c = r.commanded.converged().then_some(&r.commanded);
        let m = r.measured.converged().then_some(&r.measured);
        RowReport {
            t: r.t,
            status: r.status,
            commanded_position: c.map(|s| s.position.into()),
            commanded_rotation_angle: c.map(|s| s.rotation_vector().norm()),
            measured_position: m.filter(|_| c.is_some()).map(|s| s.position.into()),
            length_error: r.d_rho_inf,
            position_error: r.position_error,
            rotation_angle: r.rotation_angle,
            sigma_p: r.sigma_p,
            sigma_r: r.sigma_r,
            position_bound: r.position_bound(),
            rotation_bound: r.rotation_bound(),
            position_ratio: r.position_ratio(),
            rotation_ratio: r.rotation_ratio(),
            singularity: r.singularity,
        }
    }
}

/// `cspr trajectory`'s report.
#[derive(Debug, Clone, Serialize, serde::Deserialize, schemars::JsonSchema)]
pub struct TrajectoryReport {
    /// Design, unit, format version and units.
    #[serde(flatten)]
    pub header: Header<TrajectoryUnits>,
    /// the log file, as given
    pub log: String,
    /// the worst values and the counts
    pub summary: TrajectorySummary,
    /// one entry per log row, in order
    pub rows: Vec<RowReport>,
}

impl TrajectoryReport {
    /// The report of the analysis of the log `log`.
    pub fn new(design: &Design, log: &str, a: &TrajectoryAnalysis) -> Self {
        let u = design.unit();
        TrajectoryReport {
            header: Header::with_units(
                design,
                TrajectoryUnits {
                    time: "s".into(),
                    length: u.symbol().to_string(),
                    rotation: "rad".into(),
                    sigma_p: "1 (unit/unit, dimensionless)".into(),
                    sigma_r: format!("rad/{u}"),
                    ratio: "1 (dimensionless)".into(),
                },
            ),
            log: log.to_string(),
            summary: a.summary,
            rows: a.rows.iter().map(RowReport::new).collect(),
        }
    }
}
