//! Tension feasibility of one pose: the largest margin t such that, for every
//! vertex w_k of the wrench set, the tensions solving M tau_k = w_k satisfy
//! min + t <= tau_k <= max - t. A pose is wrench-feasible when t >= 0.
//!
//! Two solvers behind one trait: the closed form that the square 6 x 6 system
//! allows (tau_k = M^-1 w_k is unique, so t is a minimum over vertices and
//! cables), the fast default; and the linear programme solved by Clarabel, the
//! general and certifying path.

use crate::defaults::{LP_MAX_ITER, LP_TOLERANCE, SINGULAR_PIVOT_TOL};
use clarabel::algebra::CscMatrix;
use clarabel::solver::{
    DefaultSettings, DefaultSettingsBuilder, DefaultSolver, IPSolver, SolverStatus, SupportedConeT,
};
use nalgebra::{Matrix3x6, Matrix6, Matrix6x3, Vector3, Vector6, LU, U6};

use crate::workspace::requirement::{TensionLimits, WrenchSet};

/// The requirement margin by the Clarabel LP at any position of P (for
/// [`crate::workspace::summary::summarise`]'s override), None where the
/// solver reports the pose singular or fails. One solver per thread, rebuilt
/// whenever the point index enters a new run of `run` points: Clarabel's
/// scaling comes from the first pose a solver sees, so with `run` the grid's
/// row length (each row is evaluated in order on one thread) every margin is
/// the same on any number of threads.
pub fn clarabel_margin_fn<'a>(
    design: &'a crate::design::Design,
    set: &'a WrenchSet,
    limits: TensionLimits,
    run: usize,
) -> impl Fn(usize, &crate::design::Vec3) -> Option<f64> + Sync + 'a {
    let solvers = thread_local::ThreadLocal::new();
    let run = run.max(1);
    move |i: usize, p: &crate::design::Vec3| {
        let cell = solvers.get_or(|| std::cell::RefCell::new((usize::MAX, ClarabelSolver::new(set, limits))));
        let (current, solver) = &mut *cell.borrow_mut();
        if *current != i / run {
            *current = i / run;
            *solver = ClarabelSolver::new(set, limits);
        }
        margin_at(solver, design, p).ok()
    }
}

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

// ---------------------------------------------------------------------------
// Numerical singularity of M
// ---------------------------------------------------------------------------

/// M scaled by blocks and LU-factorised; `None` when M is numerically
/// singular (see [`SINGULAR_PIVOT_TOL`]) or not finite.
struct ScaledLu {
    lu: LU<f64, U6, U6>,
    /// 1 / largest |entry| of the force rows
    force_scale: f64,
    /// 1 / largest |entry| of the moment rows
    moment_scale: f64,
}

impl ScaledLu {
    fn new(m: &Matrix6<f64>) -> Option<Self> {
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
    fn force_columns(&self) -> Option<Matrix6x3<f64>> {
        let mut rhs = Matrix6x3::zeros();
        for r in 0..3 {
            rhs[(r, r)] = self.force_scale;
        }
        let x = self.lu.solve(&rhs)?;
        x.iter().all(|v| v.is_finite()).then_some(x)
    }

    /// tau with M tau = w (`None` if the solve fails or is not finite).
    fn solve(&self, w: &Vector6<f64>) -> Option<Vector6<f64>> {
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

// ---------------------------------------------------------------------------
// Closed form
// ---------------------------------------------------------------------------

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

// ---------------------------------------------------------------------------
// Clarabel LP
// ---------------------------------------------------------------------------

/// The Clarabel settings of the tension LP, all in one place: quiet; the
/// tolerances of [`LP_TOLERANCE`]; presolve off and structural zeros kept
/// so the solver can be reused across poses through `update_A`;
/// equilibration on (its scaling is computed from the first pose's M and
/// reapplied to later updates); the default direct KKT solver (QDLDL),
/// single-threaded.
pub fn lp_settings() -> DefaultSettings<f64> {
    DefaultSettingsBuilder::default()
        .verbose(false)
        .max_iter(LP_MAX_ITER)
        .tol_gap_abs(LP_TOLERANCE)
        .tol_gap_rel(LP_TOLERANCE)
        .tol_feas(LP_TOLERANCE)
        .tol_infeas_abs(LP_TOLERANCE)
        .tol_infeas_rel(LP_TOLERANCE)
        .presolve_enable(false)
        .input_sparse_dropzeros(false)
        .max_threads(1)
        .build()
        .expect("the tension LP settings are valid")
}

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
/// test as [`ClosedForm`] ([`SINGULAR_PIVOT_TOL`]), so both solvers agree
/// on which poses are singular; [`ClarabelSolver::with_singularity_check`]
/// turns it off.
pub struct ClarabelSolver {
    wrenches: Vec<Vector6<f64>>,
    limits: TensionLimits,
    p: CscMatrix<f64>,
    q: Vec<f64>,
    a: CscMatrix<f64>,
    b: Vec<f64>,
    cones: Vec<SupportedConeT<f64>>,
    /// built at the first pose, then updated
    solver: Option<DefaultSolver<f64>>,
    /// entries per tau column of A (6 of M, 1 lower row, 1 upper row if any)
    per_column: usize,
    check_singular: bool,
    settings: DefaultSettings<f64>,
    /// every force of the LP (wrenches, limits) is divided by this, N (the
    /// largest of them): the LP is solved in units of its own forces, so its
    /// tolerances mean the same for a 1 kg and a 1000 t platform
    force_scale: f64,
}

impl ClarabelSolver {
    /// Set up the LP for the vertices of `set` and `limits` (the solver
    /// itself is built at the first pose).
    pub fn new(set: &WrenchSet, limits: TensionLimits) -> Self {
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

        ClarabelSolver {
            wrenches,
            limits,
            p: CscMatrix::zeros((n, n)),
            q,
            a,
            b,
            cones,
            solver: None,
            per_column,
            check_singular: true,
            settings: lp_settings(),
            force_scale,
        }
    }

    /// Turn the pre-solve singularity test on (default) or off. Off, a
    /// singular M is left to the LP (which reports it as infeasible, or
    /// fails): still an error, never a panic or NaN.
    pub fn with_singularity_check(mut self, on: bool) -> Self {
        self.check_singular = on;
        self
    }

    /// Use other Clarabel settings than [`lp_settings`] (for experiments).
    /// Presolve and zero-dropping are forced off, as the solver reuse needs.
    pub fn with_settings(mut self, settings: DefaultSettings<f64>) -> Self {
        self.settings = DefaultSettings {
            presolve_enable: false,
            input_sparse_dropzeros: false,
            ..settings
        };
        self.solver = None;
        self
    }

    /// The vertex count K of the LP.
    pub fn vertices(&self) -> usize {
        self.wrenches.len()
    }

    /// The limits the LP was set up with.
    pub fn limits(&self) -> TensionLimits {
        self.limits
    }

    fn write_m(&mut self, m: &Matrix6<f64>) {
        let k = self.wrenches.len();
        for block in 0..k {
            for i in 0..6 {
                let start = (6 * block + i) * self.per_column;
                for r in 0..6 {
                    self.a.nzval[start + r] = m[(r, i)];
                }
            }
        }
    }
}

impl TensionSolver for ClarabelSolver {
    fn margin(&mut self, m: &Matrix6<f64>) -> Result<f64, FeasibilityError> {
        if self.check_singular {
            if is_numerically_singular(m) {
                return Err(FeasibilityError::Singular);
            }
        } else if !m.iter().all(|v| v.is_finite()) {
            return Err(FeasibilityError::Singular);
        }
        self.write_m(m);
        let solver = match &mut self.solver {
            Some(s) => {
                s.update_A(&self.a.nzval)
                    .map_err(|e| FeasibilityError::Solver(format!("update_A: {e}")))?;
                s
            }
            None => {
                let s = DefaultSolver::new(&self.p, &self.q, &self.a, &self.b, &self.cones, self.settings.clone())
                    .map_err(|e| FeasibilityError::Solver(format!("setup: {e}")))?;
                self.solver.insert(s)
            }
        };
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

#[cfg(test)]
mod tests {
    use super::*;
    use crate::bench::reference_design;
    use crate::design::{Design, Vec3};
    use crate::pose::{evaluate, m_matrix_pairs, pair_cables};
    use crate::spec::DesignSpec;

    /// Margin agreement between the two solvers, N: relative to max(1, |t|).
    const MARGIN_TOL: f64 = 1e-6;

    fn designs() -> Vec<(&'static str, Design)> {
        let path = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("designs/asymmetric-mm.json");
        let spec = DesignSpec::from_file(&path).expect("design spec reads");
        let mm = Design::from_spec(&spec, "asymmetric-mm.json").expect("design builds");
        vec![
            ("general", reference_design(Vec3::new(0.013, -0.021, 0.008))),
            ("midpoint", reference_design(Vec3::zeros())),
            ("asymmetric-mm", mm),
        ]
    }

    /// A 13 x 13 x 16 grid over x, y in [-0.6, 0.6] m, z in [-1.6, -0.1] m,
    /// each point jittered by up to +-30 % of the spacing (a fixed
    /// pseudo-random sequence), in the design's unit.
    fn grid(design: &Design) -> Vec<Vec3> {
        let mut state: u64 = 0x9E37_79B9_7F4A_7C15;
        let mut uniform = move || {
            state ^= state << 13;
            state ^= state >> 7;
            state ^= state << 17;
            (state >> 11) as f64 / (1u64 << 53) as f64 - 0.5
        };
        let per_metre = 1.0 / design.unit().metres();
        let (nx, nz) = (13, 16);
        let (dx, dz) = (1.2 / (nx - 1) as f64, 1.5 / (nz - 1) as f64);
        let mut out = Vec::with_capacity(nx * nx * nz);
        for iz in 0..nz {
            for iy in 0..nx {
                for ix in 0..nx {
                    let p = Vec3::new(
                        (-0.6 + dx * ix as f64 + 0.6 * dx * uniform()).clamp(-0.6, 0.6),
                        (-0.6 + dx * iy as f64 + 0.6 * dx * uniform()).clamp(-0.6, 0.6),
                        (-1.6 + dz * iz as f64 + 0.6 * dz * uniform()).clamp(-1.6, -0.1),
                    );
                    out.push(p * per_metre);
                }
            }
        }
        out
    }

    fn m_at(design: &Design, p: &Vec3) -> Matrix6<f64> {
        m_matrix_pairs(design, &pair_cables(design, p))
    }

    fn wrench_set(design: &Design) -> WrenchSet {
        WrenchSet {
            mass: design.mass(),
            gravity: design.gravity(),
            payload: [0.0, 2.0],
            acceleration: [2.0, 2.0, 3.0],
        }
    }

    /// A loose max that never binds where the min holds, and a tight one
    /// (below the largest tension of about half the poses that satisfy the
    /// min: 30 N would leave no feasible pose of the general design).
    const LIMITS: [TensionLimits; 2] = [
        TensionLimits { min: 1.0, max: 400.0 },
        TensionLimits { min: 1.0, max: 60.0 },
    ];

    #[test]
    fn margin_from_tensions_takes_both_slacks() {
        let tau = [5.0, 10.0, 2.0, 30.0, 7.0, 8.0];
        let limits = TensionLimits { min: 1.0, max: 31.0 };
        assert_eq!(margin_from_tensions(&tau, &limits), 1.0); // 2 - 1 and 31 - 30
        let limits = TensionLimits { min: 1.0, max: 30.5 };
        assert_eq!(margin_from_tensions(&tau, &limits), 0.5);
        assert_eq!(margin_from_tensions(&tau, &TensionLimits::default()), 2.0);
        let tau = [5.0, -3.0, 2.0, 30.0, 7.0, 8.0];
        assert_eq!(margin_from_tensions(&tau, &TensionLimits::default()), -3.0);
    }

    #[test]
    fn vertex_counts() {
        let design = reference_design(Vec3::zeros());
        let forces = wrench_set(&design).vertex_forces();
        assert_eq!(forces.len(), 16);
        for (i, a) in forces.iter().enumerate() {
            for b in &forces[i + 1..] {
                assert!((a - b).norm() > 1e-9, "duplicate vertex {a:?}");
            }
        }
        let g = WrenchSet::gravity_only(design.mass(), design.gravity());
        let forces = g.vertex_forces();
        assert_eq!(forces.len(), 1);
        assert_eq!(forces[0], Vector3::new(0.0, 0.0, design.weight()));
        assert_eq!(
            g.vertex_wrenches()[0],
            Vector6::new(0.0, 0.0, design.weight(), 0.0, 0.0, 0.0)
        );
    }

    /// (a) ClosedForm and the LP agree on verdict and margin over the grid.
    #[test]
    fn closed_form_and_clarabel_agree() {
        let mut worst: f64 = 0.0;
        for (name, design) in designs() {
            let points = grid(&design);
            let set = wrench_set(&design);
            for limits in LIMITS {
                let mut cf = ClosedForm::new(&set, limits);
                let mut cf_min_only = ClosedForm::new(
                    &set,
                    TensionLimits {
                        max: f64::INFINITY,
                        ..limits
                    },
                );
                let mut lp = ClarabelSolver::new(&set, limits);
                assert_eq!(lp.vertices(), 16);
                let (mut feasible, mut infeasible, mut near, mut singular, mut max_bound) = (0, 0, 0, 0, 0);
                for p in &points {
                    let m = m_at(&design, p);
                    let (t_cf, t_min_only) = (cf.margin(&m), cf_min_only.margin(&m));
                    if let (Ok(a), Ok(b)) = (&t_cf, &t_min_only) {
                        if *a < 0.0 && *b >= 0.0 {
                            max_bound += 1;
                        }
                    }
                    match (t_cf, lp.margin(&m)) {
                        (Ok(a), Ok(b)) => {
                            let scale = a.abs().max(1.0);
                            let diff = (a - b).abs() / scale;
                            worst = worst.max(diff);
                            assert!(
                                diff <= MARGIN_TOL,
                                "{name} {limits:?} at {p:?}: closed form {a} vs LP {b} (relative diff {diff:e})"
                            );
                            if a.abs() <= MARGIN_TOL * scale {
                                near += 1;
                            } else {
                                assert_eq!(a >= 0.0, b >= 0.0, "{name} {limits:?} at {p:?}: verdicts differ");
                                if a >= 0.0 {
                                    feasible += 1;
                                } else {
                                    infeasible += 1;
                                }
                            }
                        }
                        (Err(FeasibilityError::Singular), Err(FeasibilityError::Singular)) => singular += 1,
                        (a, b) => panic!("{name} {limits:?} at {p:?}: closed form {a:?} vs LP {b:?}"),
                    }
                }
                eprintln!(
                    "{name} {limits:?}: {feasible} feasible, {infeasible} infeasible ({max_bound} by the max \
                     alone), {near} near zero, {singular} singular of {}",
                    points.len()
                );
                if limits.max < 100.0 {
                    assert!(max_bound > 0, "{name} {limits:?}: the tight max must decide some poses");
                }
                assert!(
                    feasible > 0 && infeasible > 0,
                    "{name} {limits:?}: grid must hold both verdicts"
                );
                assert!(near <= 2, "{name} {limits:?}: {near} near-zero margins");
                assert_eq!(singular, 0, "{name} {limits:?}: the grid avoids singularities");
            }
        }
        eprintln!("largest relative margin difference closed form vs LP: {worst:e}");
    }

    /// ClosedForm's X f_k equals solving M tau_k = w_k vertex by vertex, and
    /// the tensions really solve the statics.
    #[test]
    fn closed_form_equals_per_vertex_solves() {
        for (name, design) in designs() {
            let set = wrench_set(&design);
            for limits in LIMITS {
                let mut cf = ClosedForm::new(&set, limits);
                for p in grid(&design).iter().step_by(7) {
                    let m = m_at(&design, p);
                    let mut t = f64::INFINITY;
                    for w in set.vertex_wrenches() {
                        let tau = solve_tensions(&m, &w).expect("non-singular");
                        let residual = (m * tau - w).norm();
                        assert!(residual <= 1e-9 * w.norm(), "{name} at {p:?}: residual {residual:e}");
                        t = t.min(margin_from_tensions(&tau.into(), &limits));
                    }
                    let a = cf.margin(&m).unwrap();
                    assert!((a - t).abs() <= 1e-10 * t.abs().max(1.0), "{name} at {p:?}: {a} vs {t}");
                }
            }
        }
    }

    /// (b) the |c_i| shortcut from J_p equals the vertex enumeration.
    #[test]
    fn margin_from_jp_matches_closed_form() {
        let mut worst: f64 = 0.0;
        for (name, design) in designs() {
            let set = wrench_set(&design);
            for limits in LIMITS.into_iter().chain([TensionLimits::default()]) {
                let mut cf = ClosedForm::new(&set, limits);
                for p in &grid(&design) {
                    let j_p = evaluate(&design, p).jacobian.j_p.expect("J_p finite on the grid");
                    let a = cf.margin(&m_at(&design, p)).expect("non-singular");
                    let b = closed_form_margin_from_jp(&j_p, &set, &limits);
                    let diff = (a - b).abs() / a.abs().max(1.0);
                    worst = worst.max(diff);
                    assert!(diff <= 1e-9, "{name} {limits:?} at {p:?}: {a} vs {b}");
                }
            }
        }
        eprintln!("largest relative difference, J_p shortcut vs closed form: {worst:e}");
    }

    /// (c) gravity only, default limits: t = min_i tau_i and t > 0 iff in_sew.
    #[test]
    fn gravity_only_margin_is_smallest_tension() {
        for (name, design) in designs() {
            let set = WrenchSet::gravity_only(design.mass(), design.gravity());
            let limits = TensionLimits::default();
            let mut cf = ClosedForm::new(&set, limits);
            let mut lp = ClarabelSolver::new(&set, limits);
            assert_eq!(lp.vertices(), 1);
            let (mut inside, mut outside, mut near) = (0, 0, 0);
            for p in &grid(&design) {
                let pose = evaluate(&design, p);
                let tau = pose.tensions.expect("non-singular on the grid");
                let smallest = tau.iter().copied().fold(f64::INFINITY, f64::min);
                let m = m_at(&design, p);
                let t = cf.margin(&m).expect("non-singular");
                let scale = t.abs().max(1.0);
                assert!(
                    (t - smallest).abs() <= 1e-9 * scale,
                    "{name} at {p:?}: {t} vs {smallest}"
                );
                let t_lp = lp.margin(&m).expect("LP solves");
                assert!(
                    (t - t_lp).abs() <= MARGIN_TOL * scale,
                    "{name} at {p:?}: {t} vs LP {t_lp}"
                );
                if t.abs() <= 1e-9 * scale {
                    near += 1;
                    continue;
                }
                assert_eq!(t > 0.0, pose.in_sew, "{name} at {p:?}: t = {t}");
                if pose.in_sew {
                    inside += 1;
                } else {
                    outside += 1;
                }
            }
            assert!(
                inside > 0 && outside > 0,
                "{name}: {inside} in the SEW, {outside} outside"
            );
            assert_eq!(near, 0, "{name}");
        }
    }

    /// (d) a singular M is an error from both solvers, never a panic or NaN.
    #[test]
    fn singular_m_is_an_error() {
        for (name, design) in designs() {
            let set = wrench_set(&design);
            // the centroid of A*_12, A*_34, A*_56 lies on the plane Pi
            let on_plane = design.a_star().iter().sum::<Vec3>() / 3.0;
            let m = m_at(&design, &on_plane);
            for limits in LIMITS.into_iter().chain([TensionLimits::default()]) {
                assert_eq!(
                    ClosedForm::new(&set, limits).margin(&m),
                    Err(FeasibilityError::Singular),
                    "{name}"
                );
                let mut lp = ClarabelSolver::new(&set, limits);
                assert_eq!(lp.margin(&m), Err(FeasibilityError::Singular), "{name}");
                // the solver still works at a regular pose afterwards
                let regular = m_at(&design, &(Vec3::new(0.0, 0.0, -0.8) / design.unit().metres()));
                let t = lp.margin(&regular).expect("regular pose");
                let t_cf = ClosedForm::new(&set, limits).margin(&regular).unwrap();
                assert!(
                    (t - t_cf).abs() <= MARGIN_TOL * t_cf.abs().max(1.0),
                    "{name}: {t} vs {t_cf}"
                );
            }
            assert!(is_numerically_singular(&m), "{name}");
            assert!(is_numerically_singular(&Matrix6::zeros()));
            let mut nan = m_at(&design, &(Vec3::new(0.0, 0.0, -0.8) / design.unit().metres()));
            nan[(2, 3)] = f64::NAN;
            assert!(is_numerically_singular(&nan));
            assert_eq!(
                ClarabelSolver::new(&set, LIMITS[0])
                    .with_singularity_check(false)
                    .margin(&nan),
                Err(FeasibilityError::Singular)
            );
        }
        // the LP itself, without the pre-check, at an exactly singular M
        // (midpoint reference design at p = 0: every cable horizontal, the z
        // row of M is zero, so M tau = (.., .., m g, 0, 0, 0) has no solution)
        let design = reference_design(Vec3::zeros());
        let m = m_at(&design, &Vec3::zeros());
        assert!(m.row(2).iter().all(|&v| v == 0.0));
        let set = wrench_set(&design);
        for limits in LIMITS.into_iter().chain([TensionLimits::default()]) {
            let mut lp = ClarabelSolver::new(&set, limits).with_singularity_check(false);
            match lp.margin(&m) {
                Err(_) => {}
                Ok(t) => panic!("singular M gave a margin {t}"),
            }
        }
    }

    /// Approaching the singular plane Pi (distance 1e-2 down to 1e-12 of the
    /// design size, from both sides): both solvers give Ok on the same poses
    /// and agree there, or both say Singular; never a panic or NaN.
    #[test]
    fn near_singular_poses_are_consistent() {
        let (mut ok, mut singular, mut worst) = (0, 0, 0.0_f64);
        for (name, design) in designs() {
            let set = wrench_set(&design);
            let s = 1.0 / design.unit().metres();
            let centre = design.a_star().iter().sum::<Vec3>() / 3.0;
            for limits in LIMITS.into_iter().chain([TensionLimits::default()]) {
                let mut cf = ClosedForm::new(&set, limits);
                let mut lp = ClarabelSolver::new(&set, limits);
                for k in 0..41 {
                    let eps = 10f64.powf(-2.0 - 0.25 * k as f64);
                    for (x, y) in [(0.1, 0.2), (-0.3, 0.05), (0.0, 0.0), (0.5, -0.5)] {
                        for side in [-1.0, 1.0] {
                            let p = centre + Vec3::new(x, y, side * eps) * s;
                            let m = m_at(&design, &p);
                            match (cf.margin(&m), lp.margin(&m)) {
                                (Ok(a), Ok(b)) => {
                                    assert!(a.is_finite() && b.is_finite());
                                    let diff = (a - b).abs() / a.abs().max(1.0);
                                    worst = worst.max(diff);
                                    assert!(diff <= MARGIN_TOL, "{name} {limits:?} at {p:?}: {a} vs {b}");
                                    ok += 1;
                                }
                                (Err(FeasibilityError::Singular), Err(FeasibilityError::Singular)) => singular += 1,
                                (a, b) => panic!("{name} {limits:?} at {p:?} (eps {eps:e}): {a:?} vs {b:?}"),
                            }
                        }
                    }
                }
            }
        }
        eprintln!("near plane Pi: {ok} solved, {singular} singular, largest relative difference {worst:e}");
        assert!(ok > 0 && singular > 0);
    }
}
