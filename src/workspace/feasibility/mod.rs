//! Tension feasibility of one pose: the largest margin t such that, for every
//! vertex w_k of the wrench set, the tensions solving M tau_k = w_k satisfy
//! min + t <= tau_k <= max - t. A pose is wrench-feasible when t >= 0.
//!
//! Two solvers behind one trait, [`TensionSolver`], one file each: the closed
//! form that the square 6 x 6 system allows (`closed_form.rs`: tau_k = M^-1
//! w_k is unique, so t is a minimum over vertices and cables), the fast
//! default; and the linear programme solved by Clarabel (`clarabel.rs`), the
//! general and certifying path. Both share this file's singularity test of M
//! and its margin of a tension vector.

use crate::defaults::SINGULAR_PIVOT_TOL;
use nalgebra::{Matrix6, Matrix6x3, Vector6, LU, U6};

use crate::task::TensionLimits;

mod cause;
mod clarabel;
mod closed_form;
mod full_lp;

pub use cause::{margin_cause, Limit, MarginCause};
pub use clarabel::{clarabel_margin_fn, lp_settings, small_lp_settings, ClarabelSolver};
pub use closed_form::{closed_form_margin_from_jp, ClosedForm};
use full_lp::FullLp;

/// The margin of `design` with P at `p` by `solver` (M of eq. 3 from the
/// pose's pair cables).
pub fn margin_at<S: TensionSolver + ?Sized>(
    solver: &mut S,
    design: &crate::design::Design,
    p: &crate::design::Vec3,
) -> Result<f64, FeasibilityError> {
    let g = crate::pose::PoseGeometry::at(design, p);
    solver.margin(&crate::pose::m_matrix_pairs(design, &g.cables))
}

/// Why a margin could not be computed.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum FeasibilityError {
    /// M is singular at this pose: tensions are not unique.
    #[error("M is singular at this pose")]
    Singular,
    /// the LP solver did not reach an optimal solution
    #[error("tension LP not solved: {0}")]
    Solver(String),
}

/// A tension-feasibility solver for one pose at a time. Implementations may
/// keep state (a reusable factorisation or LP solver); use one per thread.
pub trait TensionSolver {
    /// The margin t in N (negative: infeasible) at a pose with statics
    /// matrix `m` (eq. 3).
    fn margin(&mut self, m: &Matrix6<f64>) -> Result<f64, FeasibilityError>;
}

// ---------------------------------------------------------------------------
// Margins from tensions
// ---------------------------------------------------------------------------

/// The margin of one tension vector: min over cables i of
/// min(tau_i - min, max - tau_i), the second term only when `max` is finite.
/// Negative when some tension is outside [min, max].
#[inline]
pub fn margin_from_tensions(tau: &[f64; 6], limits: &TensionLimits) -> f64 {
    let lower = tau.iter().fold(f64::INFINITY, |t, &x| t.min(x - limits.min));
    if limits.max.is_finite() {
        tau.iter().fold(lower, |t, &x| t.min(limits.max - x))
    } else {
        lower
    }
}

// ---------------------------------------------------------------------------
// Numerical singularity of M
// ---------------------------------------------------------------------------

/// M scaled by blocks and LU-factorised; `None` when M is numerically
/// singular (see [`SINGULAR_PIVOT_TOL`]) or not finite.
pub(super) struct ScaledLu {
    lu: LU<f64, U6, U6>,
    /// 1 / largest |entry| of the force rows
    force_scale: f64,
    /// 1 / largest |entry| of the moment rows
    moment_scale: f64,
}

impl ScaledLu {
    pub(super) fn new(m: &Matrix6<f64>) -> Option<Self> {
        let mut force_max: f64 = 0.0;
        let mut moment_max: f64 = 0.0;
        for c in 0..6 {
            for r in 0..6 {
                let v = m[(r, c)];
                if !v.is_finite() {
                    return None;
                }
                if r < 3 {
                    force_max = force_max.max(v.abs());
                } else {
                    moment_max = moment_max.max(v.abs());
                }
            }
        }
        // a zero block leaves rank <= 3
        if force_max == 0.0 || moment_max == 0.0 {
            return None;
        }
        let (force_scale, moment_scale) = (1.0 / force_max, 1.0 / moment_max);
        let mut scaled = *m;
        for c in 0..6 {
            for r in 0..6 {
                scaled[(r, c)] *= if r < 3 { force_scale } else { moment_scale };
            }
        }
        let lu = scaled.lu();
        let u = lu.u();
        if (0..6).any(|i| u[(i, i)].is_nan() || u[(i, i)].abs() < SINGULAR_PIVOT_TOL) {
            return None;
        }
        Some(ScaledLu {
            lu,
            force_scale,
            moment_scale,
        })
    }

    /// X = M^-1 [I_3; 0] (6 x 3), so that M tau = [f; 0] is solved by
    /// tau = X f (`None` if the solve fails or is not finite).
    pub(super) fn force_columns(&self) -> Option<Matrix6x3<f64>> {
        let mut rhs = Matrix6x3::zeros();
        for r in 0..3 {
            rhs[(r, r)] = self.force_scale;
        }
        let x = self.lu.solve(&rhs)?;
        x.iter().all(|v| v.is_finite()).then_some(x)
    }

    /// tau with M tau = w (`None` if the solve fails or is not finite).
    pub(super) fn solve(&self, w: &Vector6<f64>) -> Option<Vector6<f64>> {
        let mut rhs = *w;
        for r in 0..6 {
            rhs[r] *= if r < 3 { self.force_scale } else { self.moment_scale };
        }
        let tau = self.lu.solve(&rhs)?;
        tau.iter().all(|x| x.is_finite()).then_some(tau)
    }
}

/// The tensions tau with M tau = w by the block-scaled LU of both solvers;
/// [`FeasibilityError::Singular`] when M fails their singularity test.
pub fn solve_tensions(m: &Matrix6<f64>, w: &Vector6<f64>) -> Result<Vector6<f64>, FeasibilityError> {
    ScaledLu::new(m)
        .and_then(|lu| lu.solve(w))
        .ok_or(FeasibilityError::Singular)
}

/// True when M fails the singularity test of both solvers
/// (see [`SINGULAR_PIVOT_TOL`]).
pub fn is_numerically_singular(m: &Matrix6<f64>) -> bool {
    ScaledLu::new(m).is_none()
}

#[cfg(test)]
mod tests;
