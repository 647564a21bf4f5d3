//! The output of `cspr dkp`: the pose that six cable lengths give.

use serde::Serialize;

use super::Header;
use crate::design::{Design, Vec3};
use crate::pose::direct::{DkSolution, DkStatus};
use crate::pose::Singularity;

/// Units of a direct-kinematics report.
#[derive(Debug, Clone, PartialEq, Serialize, serde::Deserialize, schemars::JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct DkUnits {
    /// lengths, guess, position, residual
    pub length: String,
    /// rotation_vector, rotation_angle
    pub rotation: crate::report::Text,
}

/// `cspr dkp`'s report. `position`, `rotation_vector`, `residual`,
/// `iterations` and `converged` are a fixed interface.
#[derive(Debug, Clone, Serialize, serde::Deserialize, schemars::JsonSchema)]
pub struct DkReport {
    /// Design, unit, format version and units.
    #[serde(flatten)]
    pub header: Header<DkUnits>,
    /// the cable lengths given, L_1..L_6
    pub lengths: [f64; 6],
    /// the start of the search (no rotation)
    pub guess: [f64; 3],
    /// position of P found
    pub position: [f64; 3],
    /// rotation vector phi of the platform (axis times angle), R = exp(phi)
    pub rotation_vector: [f64; 3],
    /// |phi|
    pub rotation_angle: f64,
    /// max_i |rho_i(pose) - L_i|
    pub residual: f64,
    /// iterations taken
    pub iterations: usize,
    /// every length matched (to 1e-12 of the design size)
    pub converged: bool,
    /// "converged", "no-pose" (a least-squares minimum: no pose near the
    /// guess has these lengths) or "max-iterations"
    pub status: DkStatus,
    /// the singularity of the translational pose at `position`, if any
    /// (the classifier of `cspr analyse`)
    pub singularity: Option<Singularity>,
    /// min(|det M_sup|, pi_A ratio) of that pose: the distance from either
    /// singularity, 0 to 1
    pub clearance: f64,
}

impl DkReport {
    /// The report of a solve of `lengths` from `guess`.
    pub fn new(design: &Design, lengths: [f64; 6], guess: Vec3, s: &DkSolution) -> Self {
        let at = crate::pose::evaluate(design, &s.position);
        let phi = s.rotation_vector();
        let pi_a_ratio = (at.pi_a.abs() / design.d_norm_product()).min(1.0);
        DkReport {
            header: Header::with_units(
                design,
                DkUnits {
                    length: design.unit().symbol().to_string(),
                    rotation: "rad".into(),
                },
            ),
            lengths,
            guess: guess.into(),
            position: s.position.into(),
            rotation_vector: phi.into(),
            rotation_angle: phi.norm(),
            residual: s.residual,
            iterations: s.iterations,
            converged: s.converged(),
            status: s.status,
            singularity: at.singularity(),
            clearance: at.det_m_sup.abs().min(pi_a_ratio),
        }
    }
}
