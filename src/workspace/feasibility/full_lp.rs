//! The full tension LP over every vertex's tensions: what
//! [`super::ClarabelSolver`] falls back to when its restricted LP fails
//! numerically (near a singular pose), the formulation it is checked
//! against in the tests, and the LP it replaced (about six times slower).

use clarabel::algebra::CscMatrix;
use clarabel::solver::{DefaultSettings, IPSolver, SolverStatus, SupportedConeT};
use nalgebra::{Matrix6, Vector6};

use super::clarabel::Lp;
use super::{is_numerically_singular, lp_settings, FeasibilityError, TensionSolver};
use crate::task::{TensionLimits, WrenchSet};

/// The margin by the linear programme, solved by Clarabel:
///
/// maximise t over x = [tau_1, ..., tau_K, t] (6K + 1 values)
/// subject to M tau_k = w_k (zero cone, 6K rows),
/// tau_ki - t >= min (6K rows) and tau_ki + t <= max (6K rows, only when max
/// is finite) (nonnegative cone).
///
/// In Clarabel's form A x + s = b, s in the cones, minimise -t (P = 0): the
/// ">=" rows are negated (-tau_ki + t + s = -min). Only A's M blocks change
/// between poses; the CSC pattern keeps all 36 entries of every M block
/// (zeros included) so `update_A` accepts every pose, and one
/// [`DefaultSolver`] is built at the first pose and reused.
///
/// Statuses: `Solved` gives Ok(t). `AlmostSolved` (Clarabel's reduced
/// tolerances, ~1e-4) is rejected as `Solver("AlmostSolved")`: it is looser
/// than the closed form by orders of magnitude and never occurred on the
/// test grids nor in the near-singular sweep at [`LP_TOLERANCE`]. Primal infeasibility (near or not) proves M tau_k = w_k has no
/// solution for some k (t is free, so the inequalities alone are always
/// satisfiable) and dual infeasibility (unbounded t) needs a non-negative
/// null vector of M: both mean M is singular and map to
/// [`FeasibilityError::Singular`]. Every other status is
/// `Solver(status)`. By default M first goes through the same singularity
/// test as [`super::ClosedForm`] ([`crate::defaults::SINGULAR_PIVOT_TOL`]), so both solvers agree
/// on which poses are singular; [`ClarabelSolver::with_singularity_check`]
/// turns it off.
pub(super) struct FullLp {
    wrenches: Vec<Vector6<f64>>,
    lp: Lp,
    /// entries per tau column of A (6 of M, 1 lower row, 1 upper row if any)
    per_column: usize,
    check_singular: bool,
    /// every force of the LP (wrenches, limits) is divided by this, N (the
    /// largest of them): the LP is solved in units of its own forces, so its
    /// tolerances mean the same for a 1 kg and a 1000 t platform
    force_scale: f64,
}

impl FullLp {
    /// Set up the LP for the vertices of `set` and `limits` (the solver
    /// itself is built at the first pose).
    pub(super) fn new(set: &WrenchSet, limits: TensionLimits) -> Self {
        let wrenches = set.vertex_wrenches();
        let k = wrenches.len();
        let n_tau = 6 * k;
        let n = n_tau + 1;
        let upper = limits.max.is_finite();
        let n_ineq = if upper { 2 * n_tau } else { n_tau };
        let rows = n_tau + n_ineq;
        let per_column = if upper { 8 } else { 7 };

        let mut colptr = Vec::with_capacity(n + 1);
        let mut rowval = Vec::with_capacity(per_column * n_tau + n_ineq);
        let mut nzval = Vec::with_capacity(per_column * n_tau + n_ineq);
        for j in 0..n_tau {
            colptr.push(rowval.len());
            let block = j / 6;
            for r in 0..6 {
                rowval.push(6 * block + r);
                nzval.push(0.0); // M entry, filled per pose
            }
            rowval.push(n_tau + j); // -(tau_j) + t <= -min
            nzval.push(-1.0);
            if upper {
                rowval.push(2 * n_tau + j); // tau_j + t <= max
                nzval.push(1.0);
            }
        }
        colptr.push(rowval.len());
        for r in 0..n_ineq {
            rowval.push(n_tau + r);
            nzval.push(1.0);
        }
        colptr.push(rowval.len());
        let a = CscMatrix::new(rows, n, colptr, rowval, nzval);

        let mut b = Vec::with_capacity(rows);
        for w in &wrenches {
            b.extend(w.iter().copied());
        }
        b.extend(std::iter::repeat_n(-limits.min, n_tau));
        if upper {
            b.extend(std::iter::repeat_n(limits.max, n_tau));
        }
        let force_scale = b.iter().fold(0.0f64, |m, x| m.max(x.abs())).max(f64::MIN_POSITIVE);
        for x in b.iter_mut() {
            *x /= force_scale;
        }
        let mut q = vec![0.0; n];
        q[n_tau] = -1.0;
        let mut cones = vec![SupportedConeT::ZeroConeT(n_tau)];
        cones.push(SupportedConeT::NonnegativeConeT(n_ineq));

        FullLp {
            wrenches,
            lp: Lp::new(q, a, b, cones, lp_settings()),
            per_column,
            check_singular: true,
            force_scale,
        }
    }

    /// Turn the pre-solve singularity test on (default) or off. Off, a
    /// singular M is left to the LP (which reports it as infeasible, or
    /// fails): still an error, never a panic or NaN.
    pub(super) fn with_singularity_check(mut self, on: bool) -> Self {
        self.check_singular = on;
        self
    }

    /// Use other Clarabel settings than [`lp_settings`] (for experiments).
    /// Presolve and zero-dropping are forced off, as the solver reuse needs.
    pub(super) fn with_settings(mut self, settings: DefaultSettings<f64>) -> Self {
        self.lp.settings = DefaultSettings {
            presolve_enable: false,
            input_sparse_dropzeros: false,
            ..settings
        };
        self.lp.solver = None;
        self
    }

    fn write_m(&mut self, m: &Matrix6<f64>) {
        let k = self.wrenches.len();
        for block in 0..k {
            for i in 0..6 {
                let start = (6 * block + i) * self.per_column;
                for r in 0..6 {
                    self.lp.a.nzval[start + r] = m[(r, i)];
                }
            }
        }
    }
}

impl TensionSolver for FullLp {
    fn margin(&mut self, m: &Matrix6<f64>) -> Result<f64, FeasibilityError> {
        if self.check_singular {
            if is_numerically_singular(m) {
                return Err(FeasibilityError::Singular);
            }
        } else if !m.iter().all(|v| v.is_finite()) {
            return Err(FeasibilityError::Singular);
        }
        self.write_m(m);
        let solver = self.lp.solver(false)?;
        solver.solve();
        let status = solver.solution.status;
        match status {
            SolverStatus::Solved => {
                let t = solver.solution.x[6 * self.wrenches.len()] * self.force_scale;
                if t.is_finite() {
                    Ok(t)
                } else {
                    Err(FeasibilityError::Solver(format!("{status:?} with a non-finite margin")))
                }
            }
            SolverStatus::PrimalInfeasible
            | SolverStatus::AlmostPrimalInfeasible
            | SolverStatus::DualInfeasible
            | SolverStatus::AlmostDualInfeasible => Err(FeasibilityError::Singular),
            other => Err(FeasibilityError::Solver(format!("{other:?}"))),
        }
    }
}
