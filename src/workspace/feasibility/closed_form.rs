//! The closed-form margin: the square 6 x 6 statics make every vertex's
//! tensions unique, tau_k = M^-1 w_k, so the margin is a minimum over
//! vertices and cables (from one LU of M per pose, or from J_p alone as the
//! SIMD workspace kernel evaluates it).

use nalgebra::{Matrix3x6, Matrix6, Vector3, Vector6};

use super::{margin_from_tensions, FeasibilityError, ScaledLu, TensionSolver};
use crate::task::{TensionLimits, WrenchSet};

/// The closed-form margin from J_p alone, without enumerating the vertices
/// (the form the SIMD workspace kernel evaluates).
///
/// Derivation. Every vertex wrench has zero moment, W_k = [f_k; 0], so with
/// J = M^-T (see [`crate::pose::statics`]) the tensions are
/// tau_k = J_p^T f_k: tau_ki = c_i . f_k with c_i column i of J_p. The vertex
/// forces are f_k = (m + dm)(s_x a_x, s_y a_y, g + s_z a_z) for the payload
/// endpoints dm and every sign pattern s in {-1, +1}^3, so
///
/// tau_ki = (m + dm) (c_iz g + s_x c_ix a_x + s_y c_iy a_y + s_z c_iz a_z),
///
/// which is linear in each sign separately. Over the eight sign patterns its
/// extremes are therefore
///
/// (m + dm) c_iz g -+ |m + dm| (|c_ix| a_x + |c_iy| a_y + |c_iz| a_z)
///
/// (|m + dm| = m + dm for a physical payload), and, being linear in dm as
/// well, the extremes over the payload interval are at its two endpoints: the
/// smallest and largest tension of cable i over all vertices are the min and
/// max of those two numbers over dm in `set.payload`. The margin is then
/// min_i min(tau_i,lowest - min, max - tau_i,highest) (the max term only when
/// `max` is finite), equal to the vertex enumeration of [`ClosedForm`] (up to
/// rounding) wherever J_p is finite.
pub fn closed_form_margin_from_jp(j_p: &Matrix3x6<f64>, set: &WrenchSet, limits: &TensionLimits) -> f64 {
    let [ax, ay, az] = set.acceleration;
    let g = set.gravity;
    let mut t = f64::INFINITY;
    for i in 0..6 {
        let c = j_p.column(i);
        let along = c[2] * g;
        let spread = c[0].abs() * ax + c[1].abs() * ay + c[2].abs() * az;
        let (mut lo, mut hi) = (f64::INFINITY, f64::NEG_INFINITY);
        for &dm in &set.payload {
            let mass = set.mass + dm;
            lo = lo.min(mass * along - mass.abs() * spread);
            hi = hi.max(mass * along + mass.abs() * spread);
        }
        t = t.min(lo - limits.min);
        if limits.max.is_finite() {
            t = t.min(limits.max - hi);
        }
    }
    t
}

/// The closed-form margin: tau_k = M^-1 w_k for every vertex k from one LU
/// factorisation of M per pose (fixed-size, no heap allocation per pose),
/// t = min over k of [`margin_from_tensions`].
///
/// Every vertex wrench of a [`WrenchSet`] is [f_k; 0], so the factorisation
/// is used once, for X = M^-1 [I_3; 0] (three right-hand sides), and
/// tau_k = X f_k for each of the K vertices (by linearity the same as
/// solving M tau_k = w_k K times, at a fraction of the cost).
#[derive(Debug, Clone)]
pub struct ClosedForm {
    forces: Vec<Vector3<f64>>,
    limits: TensionLimits,
}

impl ClosedForm {
    /// Precompute the vertex forces (the vertex wrenches' force parts; their
    /// moments are zero) of `set`.
    pub fn new(set: &WrenchSet, limits: TensionLimits) -> Self {
        ClosedForm {
            forces: set.vertex_forces(),
            limits,
        }
    }
}

impl TensionSolver for ClosedForm {
    fn margin(&mut self, m: &Matrix6<f64>) -> Result<f64, FeasibilityError> {
        let x = ScaledLu::new(m)
            .and_then(|lu| lu.force_columns())
            .ok_or(FeasibilityError::Singular)?;
        let mut t = f64::INFINITY;
        for f in &self.forces {
            let tau: Vector6<f64> = x * f;
            t = t.min(margin_from_tensions(&tau.into(), &self.limits));
        }
        Ok(t)
    }
}
