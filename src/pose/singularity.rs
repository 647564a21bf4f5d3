//! Singularity measures and classification (Section II).

use serde::Serialize;

use crate::design::{Design, Vec3};

/// The kind of singularity at a pose.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, serde::Deserialize, schemars::JsonSchema)]
#[serde(rename_all = "lowercase")]
pub enum Singularity {
    /// det(M_sup) = 0: P on the plane Pi through A*_12, A*_34, A*_56 (eq. 7a).
    /// J_p is infinite, J_r finite.
    Actuation,
    /// pi_A = 0: P on the quadric Sigma, the normals n_ij are coplanar (eq. 7b).
    /// J_r is infinite; J_p too unless the design is midpoint.
    Constraint,
}

/// det(M_sup) = e_1 x e_3 . e_5 (eq. 7a), dimensionless.
pub fn det_m_sup(e: &[Vec3; 3]) -> f64 {
    e[0].cross(&e[1]).dot(&e[2])
}

/// pi_A = pi_12 x pi_34 . pi_56 (eq. 7b), in unit^3.
pub fn pi_a(pi: &[Vec3; 6]) -> f64 {
    let p12 = pi[0] - pi[1];
    let p34 = pi[2] - pi[3];
    let p56 = pi[4] - pi[5];
    p12.cross(&p34).dot(&p56)
}

/// Which singularities hold at a pose.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub struct SingularFlags {
    /// |det M_sup| below tolerance (or a cable of zero length).
    pub actuation: bool,
    /// |pi_A| / (|d_12||d_34||d_56|) below tolerance.
    pub constraint: bool,
}

impl SingularFlags {
    /// Classify from det(M_sup) and pi_A with the design's tolerances.
    pub fn classify(design: &Design, det_m_sup: f64, pi_a: f64, rho: &[f64; 3]) -> Self {
        let zero_length = rho.iter().any(|&r| r <= design.zero_length());
        SingularFlags {
            actuation: zero_length || det_m_sup.abs() <= design.tol().actuation,
            constraint: zero_length || pi_a.abs() <= design.tol().constraint * design.d_norm_product(),
        }
    }

    /// The reported kind: actuation when P is on plane Pi (even if it is on
    /// Sigma as well), else constraint, else none.
    pub fn kind(self) -> Option<Singularity> {
        if self.actuation {
            Some(Singularity::Actuation)
        } else if self.constraint {
            Some(Singularity::Constraint)
        } else {
            None
        }
    }

    /// True when either singularity holds.
    pub fn any(self) -> bool {
        self.actuation || self.constraint
    }
}
