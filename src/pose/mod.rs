//! Everything about one translational pose: pure functions of
//! (`&Design`, position) in files of their own, and the [`PoseResult`] that
//! [`evaluate`] assembles from them.
//!
//! This is the exact, readable reference path (used by `cspr analyse`); the
//! batch kernels in [`crate::kernel`] compute sigma_p and sigma_r for many
//! poses at once and are tested against it.

pub mod cables;
pub mod indices;
pub mod jacobian;
pub mod midpoint;
pub mod singularity;
pub mod statics;

use nalgebra::Vector3;

use crate::design::{Design, Vec3};
pub use cables::{cable_lengths, pair_cables, pi_vectors, PairCables};
pub use indices::{block_indices, BlockIndices};
pub use jacobian::{jacobian_general, m_matrix, m_matrix_pairs, JacobianBlocks};
pub use midpoint::jacobian_midpoint;
pub use singularity::{det_m_sup, pi_a, SingularFlags, Singularity};

/// Everything known about a design at one position of P. `None` marks a
/// quantity that is infinite or undefined at a singular pose.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PoseResult {
    /// Position of P, design unit.
    pub position: Vec3,
    /// The six cable lengths rho_i = |a_i - p - b_i|, design unit.
    pub lengths: [f64; 6],
    /// det(M_sup) = e_1 x e_3 . e_5 (eq. 7a), dimensionless.
    pub det_m_sup: f64,
    /// pi_A = pi_12 x pi_34 . pi_56 (eq. 7b), unit^3.
    pub pi_a: f64,
    /// Which singularities hold.
    pub singular: SingularFlags,
    /// J = M^-T in two blocks.
    pub jacobian: JacobianBlocks,
    /// Indices of J_p (None when J_p is infinite).
    pub position_indices: Option<BlockIndices>,
    /// Indices of J_r (None when J_r is infinite).
    pub rotation_indices: Option<BlockIndices>,
    /// tau_tot of eq. (4), N (None at an actuation singularity).
    pub pair_tensions: Option<[f64; 3]>,
    /// The six tensions from M tau = W_e, N (None at any singularity, where
    /// they are not unique).
    pub tensions: Option<[f64; 6]>,
    /// In the static equilibrium workspace: non-singular and every tension > 0.
    pub in_sew: bool,
}

impl PoseResult {
    /// The reported singularity kind.
    pub fn singularity(&self) -> Option<Singularity> {
        self.singular.kind()
    }
}

/// Evaluate a design at position `p` (orientation identity): lengths, J by the
/// analytic form that fits the design (general eqs. 8-10 or midpoint eqs.
/// 15-18), singularities, indices, statics under gravity.
pub fn evaluate(design: &Design, p: &Vec3) -> PoseResult {
    let cables = pair_cables(design, p);
    let pi = pi_vectors(design, &cables);
    let det = det_m_sup(&cables.e);
    let pa = pi_a(&pi);
    let singular = SingularFlags::classify(design, det, pa, &cables.rho);
    let jacobian = jacobian_blocks(design, &cables, &pi, det, pa, singular);
    let position_indices = jacobian.j_p.as_ref().map(block_indices);
    let rotation_indices = jacobian.j_r.as_ref().map(block_indices);
    let weight = design.weight();
    let pair_tensions =
        (!singular.actuation).then(|| statics::pair_tensions(&cables.e, det, &Vector3::new(0.0, 0.0, weight)));
    let tensions = match (singular.any(), &jacobian.j_p, &jacobian.j_r) {
        (false, Some(jp), Some(jr)) => Some(statics::tensions(jp, jr, &statics::gravity_wrench(weight))),
        _ => None,
    };
    PoseResult {
        position: *p,
        lengths: cable_lengths(design, p),
        det_m_sup: det,
        pi_a: pa,
        singular,
        jacobian,
        position_indices,
        rotation_indices,
        pair_tensions,
        tensions,
        in_sew: tensions.as_ref().is_some_and(statics::all_taut),
    }
}

/// J by the closed form that fits the design: midpoint (15) or general (10).
pub fn jacobian_blocks(
    design: &Design,
    cables: &PairCables,
    pi: &[Vec3; 6],
    det: f64,
    pa: f64,
    singular: SingularFlags,
) -> JacobianBlocks {
    if design.midpoint {
        jacobian_midpoint(cables, pi, det, !singular.actuation, !singular.constraint)
    } else {
        jacobian_general(cables, pi, det, pa, !singular.actuation, !singular.constraint)
    }
}

/// J of a design at `p` by the general eqs. (8)-(10) even for a midpoint
/// design (to check the closed forms against each other).
pub fn jacobian_by_general_form(design: &Design, p: &Vec3) -> JacobianBlocks {
    let cables = pair_cables(design, p);
    let pi = pi_vectors(design, &cables);
    let det = det_m_sup(&cables.e);
    let pa = pi_a(&pi);
    let s = SingularFlags::classify(design, det, pa, &cables.rho);
    jacobian_general(&cables, &pi, det, pa, !s.actuation, !s.constraint)
}
