//! Everything about one translational pose: pure functions of
//! (`&Design`, position) in files of their own, and the [`PoseResult`] that
//! [`evaluate`] assembles from them.
//!
//! This is the exact, readable reference path (used by `cspr analyse`); the
//! batch kernels in [`crate::kernel`] compute sigma_p and sigma_r for many
//! poses at once and are tested against it.

pub mod body;
pub mod cables;
pub mod coupled;
pub mod direct;
pub mod errors;
pub mod indices;
pub mod interference;
pub mod jacobian;
pub mod midpoint;
pub mod simulate;
pub mod singularity;
pub mod statics;
pub mod tolerance;
pub mod trajectory;

use nalgebra::Vector3;

use crate::design::{Design, Vec3};
pub use cables::{cable_lengths, pair_cables, pi_vectors, PairCables};
pub use coupled::{coupled_indices, CoupledIndices};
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
    /// The two closest cables and their distance (all 15 pairs).
    pub cables: interference::CableClearance,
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
    let g = PoseGeometry::at(design, p);
    let (cables, det, pa, singular) = (g.cables, g.det_m_sup, g.pi_a, g.singular);
    let jacobian = if design.midpoint() {
        g.jacobian_midpoint()
    } else {
        g.jacobian_general()
    };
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
        cables: interference::cable_clearance(design, p),
    }
}

/// The per-pose quantities every Jacobian form starts from (Section II):
/// pair cables, pi_i (eq. 6), det(M_sup) (7a), pi_A (7b), singular flags.
#[derive(Debug, Clone, Copy)]
pub struct PoseGeometry {
    /// l_k, rho_k, e_k of the three pairs
    pub cables: PairCables,
    /// pi_i = e_i x b_i
    pub pi: [Vec3; 6],
    /// det(M_sup)
    pub det_m_sup: f64,
    /// pi_A
    pub pi_a: f64,
    /// which singularities hold
    pub singular: SingularFlags,
}

impl PoseGeometry {
    /// Compute at position `p`.
    pub fn at(design: &Design, p: &Vec3) -> Self {
        let cables = pair_cables(design, p);
        let pi = pi_vectors(design, &cables);
        let det = det_m_sup(&cables.e);
        let pa = pi_a(&pi);
        PoseGeometry {
            cables,
            pi,
            det_m_sup: det,
            pi_a: pa,
            singular: SingularFlags::classify(design, det, pa, &cables.rho),
        }
    }

    /// J by the general eqs. (8)-(10) (valid for every design).
    pub fn jacobian_general(&self) -> JacobianBlocks {
        let s = self.singular;
        jacobian_general(
            &self.cables,
            &self.pi,
            self.det_m_sup,
            self.pi_a,
            !s.actuation,
            !s.constraint,
        )
    }

    /// J by the midpoint closed forms (15)-(18) (midpoint designs only).
    pub fn jacobian_midpoint(&self) -> JacobianBlocks {
        let s = self.singular;
        jacobian_midpoint(&self.cables, &self.pi, self.det_m_sup, !s.actuation, !s.constraint)
    }
}

/// J of a design at `p` by the general eqs. (8)-(10) even for a midpoint
/// design (to check the closed forms against each other).
pub fn jacobian_by_general_form(design: &Design, p: &Vec3) -> JacobianBlocks {
    PoseGeometry::at(design, p).jacobian_general()
}
