//! Statics: M tau = W_e (eq. 2), pair totals from M_sup (eq. 4).
//!
//! W_e is the wrench the cables exert on the platform, minus the external
//! load: under gravity alone W_e = [0, 0, m g, 0, 0, 0] (z up). Since
//! J = M^-T, the tensions are tau = M^-1 W_e = J^T W_e.

use nalgebra::{Matrix3x6, Vector3, Vector6};

use crate::design::Vec3;

/// The cables' wrench that holds the platform under gravity alone,
/// W_e = [0, 0, m g, 0, 0, 0] in N and N·unit.
pub fn gravity_wrench(weight: f64) -> Vector6<f64> {
    Vector6::new(0.0, 0.0, weight, 0.0, 0.0, 0.0)
}

/// Pair totals tau_tot = M_sup^-1 F_e (eq. 4), by the adjugate of
/// M_sup = [e_1 e_3 e_5]; row k of M_sup^-1 is e_(k+1) x e_(k+2) / det.
pub fn pair_tensions(e: &[Vec3; 3], det_m_sup: f64, force: &Vec3) -> [f64; 3] {
    let rows = [e[1].cross(&e[2]), e[2].cross(&e[0]), e[0].cross(&e[1])];
    rows.map(|r| r.dot(force) / det_m_sup)
}

/// The six tensions tau = J^T W (eq. 2 with J = M^-T), in N.
pub fn tensions(j_p: &Matrix3x6<f64>, j_r: &Matrix3x6<f64>, wrench: &Vector6<f64>) -> [f64; 6] {
    let f: Vector3<f64> = wrench.fixed_rows::<3>(0).into_owned();
    let m: Vector3<f64> = wrench.fixed_rows::<3>(3).into_owned();
    let tau: Vector6<f64> = j_p.transpose() * f + j_r.transpose() * m;
    tau.into()
}

/// Static equilibrium workspace membership: every tension strictly positive.
pub fn all_taut(tau: &[f64; 6]) -> bool {
    tau.iter().all(|&t| t > 0.0)
}
