//! The margin by the linear programme, solved by Clarabel: the general and
//! certifying path (see [`ClarabelSolver`]).

use crate::defaults::{LP_MAX_ITER, LP_TOLERANCE};
use clarabel::algebra::CscMatrix;
use clarabel::solver::{
    DefaultSettings, DefaultSettingsBuilder, DefaultSolver, IPSolver, SolverStatus, SupportedConeT,
};
use nalgebra::{Matrix6, Vector6};

use super::FullLp;
use super::{margin_at, FeasibilityError, ScaledLu, TensionSolver};
use crate::task::{TensionLimits, WrenchSet};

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

/// A tension LP in Clarabel's form (P = 0) and its solver: built at the
/// first solve, then updated with the same CSC pattern (`update_A`, and
/// `update_b` when b changes between poses).
pub(super) struct Lp {
    pub p: CscMatrix<f64>,
    pub q: Vec<f64>,
    pub a: CscMatrix<f64>,
    pub b: Vec<f64>,
    pub cones: Vec<SupportedConeT<f64>>,
    pub settings: DefaultSettings<f64>,
    /// built at the first solve, then updated
    pub solver: Option<DefaultSolver<f64>>,
}

impl Lp {
    /// The LP of these data (P = 0), no solver yet.
    pub fn new(
        q: Vec<f64>,
        a: CscMatrix<f64>,
        b: Vec<f64>,
        cones: Vec<SupportedConeT<f64>>,
        settings: DefaultSettings<f64>,
    ) -> Self {
        let n = q.len();
        Lp {
            p: CscMatrix::zeros((n, n)),
            q,
            a,
            b,
            cones,
            settings,
            solver: None,
        }
    }

    /// The solver updated to the current A (and b when `b_changes`), or
    /// built from the data when there is none yet.
    pub fn solver(&mut self, b_changes: bool) -> Result<&mut DefaultSolver<f64>, FeasibilityError> {
        match &mut self.solver {
            Some(s) => {
                s.update_A(&self.a.nzval)
                    .map_err(|e| FeasibilityError::Solver(format!("update_A: {e}")))?;
                if b_changes {
                    s.update_b(&self.b)
                        .map_err(|e| FeasibilityError::Solver(format!("update_b: {e}")))?;
                }
            }
            None => {
                let s = DefaultSolver::new(&self.p, &self.q, &self.a, &self.b, &self.cones, self.settings.clone())
                    .map_err(|e| FeasibilityError::Solver(format!("setup: {e}")))?;
                self.solver = Some(s);
            }
        }
        Ok(self.solver.as_mut().expect("the solver was built above"))
    }
}

/// The small LP's settings from the full LP's: iterative refinement off
/// (its KKT system is 13 x 13; refinement took a third of the time, and
/// the margin must agree with the LU's to [`LP_TOLERANCE`] anyway or the
/// full LP decides).
pub fn small_lp_settings(full: DefaultSettings<f64>) -> DefaultSettings<f64> {
    DefaultSettings {
        iterative_refinement_enable: false,
        ..full
    }
}

/// The margin by the linear programme, solved by Clarabel. The full LP is
///
/// maximise t over x = [tau_1, ..., tau_K, t] (6K + 1 values)
/// subject to M tau_k = w_k (zero cone, 6K rows),
/// tau_ki - t >= min (6K rows) and tau_ki + t <= max (6K rows, only when max
/// is finite) (nonnegative cone).
///
/// M is square, so each vertex's tensions are fixed by M alone and t is the
/// smallest slack of one row (a vertex, a cable, a limit). Per pose, the
/// block-scaled LU of M (the singularity test's) gives every vertex's
/// tensions and so the row that binds; Clarabel then solves the full LP's
/// rows for that vertex and that one inequality:
///
/// maximise t over [tau_k, t] subject to M tau_k = w_k, tau_ki - t >= min
/// (or tau_ki + t <= max),
///
/// 7 values and 7 rows instead of 6K + 1 and 18K (~20x faster at K = 16).
/// The margin returned is Clarabel's, and only when it agrees with the LU's
/// to [`LP_TOLERANCE`] (relative, in the LP's force unit); otherwise, and
/// whenever the small LP fails or M has no LU, the full LP over every
/// vertex decides ([`ClarabelSolver::with_full_lp`] asks for it at every
/// pose). So the recheck keeps its independence from the kernel's closed
/// form: M from the reference path, every vertex's tensions by an LU instead
/// of the kernel's J_p, the worst of all 12K rows instead of its |c| a bound,
/// and the binding tension solved again by Clarabel's own KKT factorisation.
/// What it gives up against the full LP at every pose: a row the LU got
/// wrong and made look slack would go unseen (the tests compare the two
/// routes on every test grid).
///
/// In Clarabel's form A x + s = b, s in the cones, minimise -t (P = 0): a
/// ">=" row is negated (-tau_ki + t + s = -min). The row keeps all six tau
/// entries (zeros included) and M all 36, so the CSC pattern never changes:
/// one [`DefaultSolver`] is built at the first pose and then updated
/// (`update_A`, `update_b`).
///
/// Statuses: `Solved` gives Ok(t). `AlmostSolved` (Clarabel's reduced
/// tolerances, ~1e-4) is rejected as `Solver("AlmostSolved")`: it is looser
/// than the closed form by orders of magnitude and never occurred on the
/// test grids nor in the near-singular sweep at [`LP_TOLERANCE`]. Primal
/// infeasibility (near or not) proves M tau_k = w_k has no solution for some
/// k (t is bounded by a row, so the inequalities alone are satisfiable) and
/// dual infeasibility (unbounded t) needs a null vector of M: both mean M
/// is singular and map to [`FeasibilityError::Singular`]. Every other status
/// is `Solver(status)`. By default M first goes through the same
/// singularity test as [`super::ClosedForm`]
/// ([`crate::defaults::SINGULAR_PIVOT_TOL`]), so both solvers agree on which
/// poses are singular; [`ClarabelSolver::with_singularity_check`] turns it
/// off (a singular M then goes to the full LP, and is an error either way).
pub struct ClarabelSolver {
    /// the vertex wrenches divided by `force_scale`
    wrenches: Vec<Vector6<f64>>,
    limits: TensionLimits,
    /// the small LP (its settings: [`small_lp_settings`])
    lp: Lp,
    check_singular: bool,
    /// the full LP's
    full_settings: DefaultSettings<f64>,
    /// every force of the small LP (vertex wrenches, the lower limit) is
    /// divided by this, N (the largest of them): the LP is solved in units
    /// of its own forces, so its tolerances mean the same for a 1 kg and a
    /// 1000 t platform
    force_scale: f64,
    /// the set, for the full LP
    set: WrenchSet,
    /// the full LP, built at the first pose it decides
    full: Option<FullLp>,
    /// every pose by the full LP
    always_full: bool,
    /// poses the small LP decided
    small: u64,
    /// poses the full LP decided
    fallbacks: u64,
}

/// One inequality row of the full LP: cable `cable` at vertex `vertex`,
/// its lower limit (min + t <= tau) or its upper one (tau <= max - t).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
struct Row {
    vertex: usize,
    cable: usize,
    upper: bool,
}

/// Rows of the small LP: M tau = w (6), then the binding inequality.
const ROWS: usize = 7;

impl ClarabelSolver {
    /// Set up the LP for the vertices of `set` and `limits` (the solver
    /// itself is built at the first pose).
    pub fn new(set: &WrenchSet, limits: TensionLimits) -> Self {
        let wrenches = set.vertex_wrenches();
        let force_scale = wrenches
            .iter()
            .flat_map(|w| w.iter().copied())
            .chain([limits.min])
            .fold(0.0f64, |m, x| m.max(x.abs()))
            .max(f64::MIN_POSITIVE);
        // columns tau_1..tau_6 (rows 0..6 of M, then row 6), then t (row 6)
        let mut colptr = Vec::with_capacity(8);
        let mut rowval = Vec::with_capacity(6 * ROWS + 1);
        for _ in 0..6 {
            colptr.push(rowval.len());
            rowval.extend(0..ROWS);
        }
        colptr.push(rowval.len());
        rowval.push(ROWS - 1);
        colptr.push(rowval.len());
        let mut nzval = vec![0.0; rowval.len()];
        nzval[6 * ROWS] = 1.0; // + t
        let a = CscMatrix::new(ROWS, 7, colptr, rowval, nzval);
        let mut q = vec![0.0; 7];
        q[6] = -1.0;
        ClarabelSolver {
            wrenches: wrenches.iter().map(|w| w / force_scale).collect(),
            limits,
            lp: Lp::new(
                q,
                a,
                vec![0.0; ROWS],
                vec![SupportedConeT::ZeroConeT(6), SupportedConeT::NonnegativeConeT(1)],
                small_lp_settings(lp_settings()),
            ),
            check_singular: true,
            full_settings: lp_settings(),
            force_scale,
            set: *set,
            full: None,
            always_full: false,
            small: 0,
            fallbacks: 0,
        }
    }

    /// Turn the pre-solve singularity test on (default) or off. Off, a
    /// singular M is left to the full LP (which reports it as infeasible,
    /// or fails): still an error, never a panic or NaN.
    pub fn with_singularity_check(mut self, on: bool) -> Self {
        self.check_singular = on;
        self
    }

    /// Solve the full LP at every pose (6K + 1 values, ~20x slower): every
    /// vertex's tensions by Clarabel, none by the LU.
    pub fn with_full_lp(mut self) -> Self {
        self.always_full = true;
        self
    }

    /// Use other Clarabel settings than [`lp_settings`] (for experiments).
    /// Presolve and zero-dropping are forced off, as the solver reuse needs.
    /// They apply to the full LP; the small one also turns iterative
    /// refinement off (see [`small_lp_settings`]).
    pub fn with_settings(mut self, settings: DefaultSettings<f64>) -> Self {
        let settings = DefaultSettings {
            presolve_enable: false,
            input_sparse_dropzeros: false,
            ..settings
        };
        self.lp.settings = small_lp_settings(settings.clone());
        self.full_settings = settings;
        self.lp.solver = None;
        self.full = None;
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

    /// Poses decided by the small LP, and by the full one.
    pub fn decided(&self) -> (u64, u64) {
        (self.small, self.fallbacks)
    }

    /// The margin by the full LP (over every vertex's tensions).
    fn full_margin(&mut self, m: &Matrix6<f64>) -> Result<f64, FeasibilityError> {
        self.fallbacks += 1;
        let (set, limits, settings) = (self.set, self.limits, self.full_settings.clone());
        self.full
            .get_or_insert_with(|| {
                FullLp::new(&set, limits)
                    .with_singularity_check(false)
                    .with_settings(settings)
            })
            .margin(m)
    }

    /// The full LP's margin by the tensions `lu` gives at every vertex
    /// (scaled units) and the row that binds there (None if a solve fails).
    fn lu_margin(&self, lu: &ScaledLu) -> Option<(f64, Row)> {
        let (min, max) = (self.limits.min / self.force_scale, self.limits.max / self.force_scale);
        let mut worst: Option<(f64, Row)> = None;
        for (vertex, w) in self.wrenches.iter().enumerate() {
            let tau = lu.solve(w)?;
            for cable in 0..6 {
                let low = Row {
                    vertex,
                    cable,
                    upper: false,
                };
                let slacks = [(tau[cable] - min, low), (max - tau[cable], Row { upper: true, ..low })];
                for (slack, row) in slacks {
                    let counts = !row.upper || self.limits.max.is_finite();
                    if counts && worst.is_none_or(|(w, _)| slack < w) {
                        worst = Some((slack, row));
                    }
                }
            }
        }
        worst
    }

    /// The small LP for `row` at the M already written: Ok(t), scaled.
    fn solve_row(&mut self, row: Row) -> Result<f64, FeasibilityError> {
        self.lp.b[..6].copy_from_slice(self.wrenches[row.vertex].as_slice());
        let sign = if row.upper { 1.0 } else { -1.0 };
        for i in 0..6 {
            self.lp.a.nzval[i * ROWS + 6] = if i == row.cable { sign } else { 0.0 };
        }
        self.lp.b[6] = if row.upper {
            self.limits.max / self.force_scale
        } else {
            -self.limits.min / self.force_scale
        };
        let solver = self.lp.solver(true)?;
        solver.solve();
        match solver.solution.status {
            SolverStatus::Solved if solver.solution.x[6].is_finite() => Ok(solver.solution.x[6]),
            other => Err(FeasibilityError::Solver(format!("{other:?}"))),
        }
    }
}

impl TensionSolver for ClarabelSolver {
    fn margin(&mut self, m: &Matrix6<f64>) -> Result<f64, FeasibilityError> {
        if !m.iter().all(|v| v.is_finite()) {
            return Err(FeasibilityError::Singular);
        }
        let lu = ScaledLu::new(m);
        if self.check_singular && lu.is_none() {
            return Err(FeasibilityError::Singular);
        }
        let bound = lu.as_ref().and_then(|lu| self.lu_margin(lu));
        let (Some((bound, row)), false) = (bound, self.always_full) else {
            return self.full_margin(m);
        };
        for col in 0..6 {
            for r in 0..6 {
                self.lp.a.nzval[col * ROWS + r] = m[(r, col)];
            }
        }
        // M passed the LU's singularity test, so a failure is numerical
        // (near a singular pose), and so is a disagreement: the full LP
        // decides
        match self.solve_row(row) {
            Ok(t) if (t - bound).abs() <= LP_TOLERANCE * t.abs().max(1.0) => {
                self.small += 1;
                Ok(t * self.force_scale)
            }
            _ => self.full_margin(m),
        }
    }
}
