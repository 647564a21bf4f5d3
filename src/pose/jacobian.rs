//! The analytic direct Jacobian J = M^-T of a general design, eqs. (6)-(10),
//! and the statics matrix M of eq. (3).

use nalgebra::{Matrix3x6, Matrix6};

use crate::design::{Design, Vec3, PAIRS};
use crate::pose::cables::PairCables;

/// The two 3 x 6 blocks of J = [J_p; J_r] = M^-T. `None` where a block is
/// infinite at a singular pose.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct JacobianBlocks {
    /// J_p: position rows (dimensionless).
    pub j_p: Option<Matrix3x6<f64>>,
    /// J_r: rotation rows (rad per unit length).
    pub j_r: Option<Matrix3x6<f64>>,
}

impl JacobianBlocks {
    /// Stack the blocks into J (6 x 6) when both are finite.
    pub fn full(&self) -> Option<Matrix6<f64>> {
        let (p, r) = (self.j_p?, self.j_r?);
        let mut j = Matrix6::zeros();
        j.fixed_rows_mut::<3>(0).copy_from(&p);
        j.fixed_rows_mut::<3>(3).copy_from(&r);
        Some(j)
    }
}

/// M (eq. 3): columns [e_i ; b_i x e_i], each with the cable's own direction
/// e_i as given (for checks; the analytic forms use the pair direction).
pub fn m_matrix(b: &[Vec3; 6], e: &[Vec3; 6]) -> Matrix6<f64> {
    let mut m = Matrix6::zeros();
    for i in 0..6 {
        let moment = b[i].cross(&e[i]);
        m.fixed_view_mut::<3, 1>(0, i).copy_from(&e[i]);
        m.fixed_view_mut::<3, 1>(3, i).copy_from(&moment);
    }
    m
}

/// M (eq. 3) with the pair directions e_1, e_3, e_5 (the model the analytic
/// Jacobian inverts).
pub fn m_matrix_pairs(design: &Design, cables: &PairCables) -> Matrix6<f64> {
    let mut e = [Vec3::zeros(); 6];
    for (k, &(i, j)) in PAIRS.iter().enumerate() {
        e[i] = cables.e[k];
        e[j] = cables.e[k];
    }
    m_matrix(design.b(), &e)
}

/// J_p and J_r of a general design by eqs. (8a)-(8f), (9a)-(9c), (10a),
/// (10b), from the pi_i of eq. (6) and lambda_e,ij = e_i x e_j.
/// `actuation_ok` / `constraint_ok` say whether det(M_sup) and pi_A may be
/// divided by.
pub fn jacobian_general(
    cables: &PairCables,
    pi: &[Vec3; 6],
    det_m_sup: f64,
    pi_a: f64,
    actuation_ok: bool,
    constraint_ok: bool,
) -> JacobianBlocks {
    if !constraint_ok {
        return JacobianBlocks { j_p: None, j_r: None };
    }
    let [e1, e3, e5] = cables.e;
    let (l51, l13, l35) = (e5.cross(&e1), e1.cross(&e3), e3.cross(&e5));
    let [p1, p2, p3, p4, p5, p6] = *pi;
    let (p12, p34, p56) = (p1 - p2, p3 - p4, p5 - p6);
    let triple = |a: &Vec3, b: &Vec3, c: &Vec3| a.dot(&b.cross(c));

    // (9a)-(9c)
    let jr1 = p56.cross(&p34);
    let jr3 = p12.cross(&p56);
    let jr5 = p34.cross(&p12);
    let inv_pa = 1.0 / pi_a;
    let j_r = Matrix3x6::from_columns(&[jr1, -jr1, jr3, -jr3, jr5, -jr5]) * inv_pa; // (10b)

    let j_p = actuation_ok.then(|| {
        // (8a)-(8f)
        let jp1 = l51 * triple(&p56, &p3, &p4) + l13 * triple(&p34, &p6, &p5) + l35 * triple(&p2, &p56, &p34);
        let jp2 = -jp1 - l35 * triple(&p12, &p56, &p34);
        let jp3 = l13 * triple(&p12, &p5, &p6) + l35 * triple(&p56, &p2, &p1) + l51 * triple(&p4, &p12, &p56);
        let jp4 = -jp3 - l51 * triple(&p34, &p12, &p56);
        let jp5 = l35 * triple(&p34, &p1, &p2) + l51 * triple(&p12, &p4, &p3) + l13 * triple(&p6, &p34, &p12);
        let jp6 = -jp5 - l13 * triple(&p56, &p34, &p12);
        Matrix3x6::from_columns(&[jp1, jp2, jp3, jp4, jp5, jp6]) * (inv_pa / det_m_sup)
        // (10a)
    });
    JacobianBlocks { j_p, j_r: Some(j_r) }
}
