//! Closed forms of the midpoint architecture (P at the middle of every
//! B_iB_j, so b_j = -b_i): eqs. (15), (17), (18), with 3 x 3 matrices only.
//!
//! (15b) as printed has a sign error (see `docs/paper-notes.md`); the form
//! used here is J_r = -A'^-T D / 2 with A' = [pi_1, pi_3, pi_5].

use nalgebra::{Matrix3, Matrix3x6};

use crate::design::Vec3;
use crate::pose::cables::PairCables;
use crate::pose::jacobian::JacobianBlocks;

/// M_sup^-T (eq. 4) by its adjugate: column k is e_(k+1) x e_(k+2) / det.
pub fn m_sup_inv_t(e: &[Vec3; 3], det_m_sup: f64) -> Matrix3<f64> {
    Matrix3::from_columns(&[e[1].cross(&e[2]), e[2].cross(&e[0]), e[0].cross(&e[1])]) / det_m_sup
}

/// A' = [pi_1, pi_3, pi_5] (Appendix), pi_i = e_i x b_i of the first cable
/// of each pair.
pub fn a_prime(pi: &[Vec3; 6]) -> Matrix3<f64> {
    Matrix3::from_columns(&[pi[0], pi[2], pi[4]])
}

/// A'^-T by its adjugate: column k is pi_(k+1) x pi_(k+2) / det A'
/// (pi_A = 8 det A', Appendix).
pub fn a_prime_inv_t(pi: &[Vec3; 6]) -> Matrix3<f64> {
    let (q1, q3, q5) = (pi[0], pi[2], pi[4]);
    let det = q1.cross(&q3).dot(&q5);
    Matrix3::from_columns(&[q3.cross(&q5), q5.cross(&q1), q1.cross(&q3)]) / det
}

/// J_p = M_sup^-T S / 2 (15a) and J_r = -A'^-T D / 2 (15b, sign corrected).
pub fn jacobian_midpoint(
    cables: &PairCables,
    pi: &[Vec3; 6],
    det_m_sup: f64,
    actuation_ok: bool,
    constraint_ok: bool,
) -> JacobianBlocks {
    let j_p = actuation_ok.then(|| spread(&m_sup_inv_t(&cables.e, det_m_sup), 0.5, 0.5));
    let j_r = constraint_ok.then(|| spread(&a_prime_inv_t(pi), -0.5, 0.5));
    JacobianBlocks { j_p, j_r }
}

/// X [S or D] for a 3 x 3 X: column k of X goes to columns 2k and 2k+1,
/// scaled by `first` and `second` (S: +1/2, +1/2; -D: -1/2, +1/2).
fn spread(x: &Matrix3<f64>, first: f64, second: f64) -> Matrix3x6<f64> {
    let mut j = Matrix3x6::zeros();
    for k in 0..3 {
        j.set_column(2 * k, &(x.column(k) * first));
        j.set_column(2 * k + 1, &(x.column(k) * second));
    }
    j
}
