//! The objective: one cost function over a family, a task and its
//! constraints, shared by `cspr optimise` and the exploration commands.
//!
//! cost = J + PENALTY_WEIGHT x V, where
//! - J = (w_r S_r / s_r + w_p S_p / s_p + w_t S_t / s_t) / (w_r + w_p + w_t),
//!   S the chosen statistic of sigma_r and sigma_p over ALL task grid points
//!   and s its value at the initial design (so J = 1 there): the two indices
//!   have different units and are never added raw. S_t, with the spec's
//!   `robustness` section, is its statistic of the placement-tolerance
//!   rotation (rad) and w_t its weight (else 0);
//! - V >= 0 the constraint violation, dimensionless and graded (0 exactly
//!   when every constraint holds), see [`Violation`].
//!
//! Evaluations run on the calling thread with per-thread buffers (nothing is
//! allocated per call with the closed-form margins), so starts and particles
//! run in parallel.

use std::borrow::Cow;
use std::cell::RefCell;
use std::sync::atomic::{AtomicU64, Ordering};

use serde::Serialize;
use thread_local::ThreadLocal;

use crate::defaults::{CONSTRAINT_BACKOFF, MARGIN_BACKOFF_N, PENALTY_WEIGHT, SIGMA_CAP};
use crate::design::family::{Family, MAX_PARAMETERS};
use crate::design::{Design, Vec3};
use crate::kernel::WorkspaceKernel;
use crate::pose::body::PlatformBody;
use crate::spec::optimise::{OptimiseSpec, TensionSolverSpec};
use crate::spec::SpecError;
use crate::task::Requirement;
use crate::workspace::body::{body_metrics, body_penalty_metrics};
use crate::workspace::evaluator::{
    FiniteStatistic, Statistic, TaskCriteria, TaskGrid, TaskMetrics, TaskScratch, ToleranceCriterion,
};
use crate::workspace::feasibility::{margin_at, ClarabelSolver};
use crate::workspace::grid::Grid;
use crate::workspace::interference::{crossing_mask, Region};

/// The scales that make the two terms of J dimensionless.
#[derive(Debug, Clone, PartialEq, Serialize, serde::Deserialize, schemars::JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct Scales {
    /// s_p: the statistic of sigma_p at the initial design (dimensionless)
    pub sigma_p: f64,
    /// s_r: the statistic of sigma_r at the initial design, rad per design unit
    pub sigma_r: f64,
    /// how s_p was found: `"initial design, all points"`, `"initial design,
    /// finite points"` (it is infinite somewhere) or `"fallback: 1"` (infinite
    /// everywhere)
    pub sigma_p_source: Cow<'static, str>,
    /// how s_r was found: as `sigma_p_source`, the fallback being
    /// `"fallback: 1 / largest |b_i|"`
    pub sigma_r_source: Cow<'static, str>,
    /// s_t: the robustness statistic at the initial design, rad (null
    /// without a `robustness` section)
    pub tolerance_rotation: Option<f64>,
    /// how s_t was found: as `sigma_p_source`, the fallback being
    /// `"fallback: 2 E s_r"` (null without a `robustness` section)
    pub tolerance_rotation_source: Option<Cow<'static, str>>,
}

/// The constraint violation of one design, term by term (all dimensionless,
/// >= 0, 0 where the constraint holds).
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, serde::Deserialize, schemars::JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct Violation {
    /// the fraction of grid points that are singular
    pub singular: f64,
    /// max(0, 1 - min |det M_sup| / bound) + the mean of the same per point
    pub det_m_sup: f64,
    /// the same for the pi_A ratio
    pub pi_a_ratio: f64,
    /// max(0, bound - min margin) / scale + the sum of the same over the
    /// non-singular points (an unsolved point counts 1) divided by all grid
    /// points, scale = the weight m g (N)
    pub tension_margin: f64,
    /// how far the farthest exit point is outside the installation space
    /// shrunk by the back-off, in design sizes
    pub installation_space: f64,
    /// max(0, ln(S_t (1 + back-off) / max_rotation)): the robustness
    /// statistic's excess over its bound on a log scale (0 without one)
    pub robustness: f64,
    /// the same as `det_m_sup` for the smallest cable-cable distance (0
    /// without a bound)
    pub cable_distance: f64,
    /// 1 per pair of cables that cross somewhere in the task box
    pub cable_crossings: f64,
    /// the mean over points of max(0, 1 - clearance / bound) for the
    /// cable-body clearance, or (bound 0) the fraction of points where a
    /// cable enters the body (0 without a body)
    pub body_clearance: f64,
}

impl Violation {
    /// The sum of the terms.
    pub fn total(&self) -> f64 {
        self.singular
            + self.det_m_sup
            + self.pi_a_ratio
            + self.tension_margin
            + self.installation_space
            + self.robustness
            + self.cable_distance
            + self.cable_crossings
            + self.body_clearance
    }
}

/// One evaluated design.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Evaluation {
    /// J + PENALTY_WEIGHT x V: what the solvers minimise
    pub cost: f64,
    /// J (1 at the initial design)
    pub objective: f64,
    /// S_r / s_r
    pub sigma_r_ratio: f64,
    /// S_p / s_p
    pub sigma_p_ratio: f64,
    /// S_t / s_t (None without a `robustness` section)
    pub tolerance_ratio: Option<f64>,
    /// V, by term
    pub violation: Violation,
    /// the task grid's numbers
    pub task: TaskMetrics,
    /// signed distance of the farthest exit point outside the installation
    /// space, design unit (negative inside; None without one)
    pub installation_excess: Option<f64>,
    /// every constraint holds
    pub feasible: bool,
}

/// What J is: the spec's weighted sum, or one index alone with a bound on
/// the other (the epsilon-constraint method of Pareto fronts).
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Goal {
    /// J = (w_r S_r / s_r + w_p S_p / s_p + w_t S_t / s_t) / (w_r + w_p +
    /// w_t), the spec's weights
    Weighted,
    /// J = S_r / s_r, with S_p / s_p <= the bound as one more constraint
    /// (infinite: no bound)
    RotationWithPositionBound(f64),
    /// J = S_p / s_p, with S_r / s_r <= the bound as one more constraint
    PositionWithRotationBound(f64),
    /// J = -(smallest tension margin) / (m g): the largest margin (the end
    /// of a Pareto front's third axis)
    MaxMargin,
}

impl Goal {
    /// J of the index ratios, and how far the bounded ratio is over its bound
    /// (aimed [`CONSTRAINT_BACKOFF`] inside it): the square root of the
    /// relative excess, >= 0. A lower-order penalty, exact where the plain
    /// excess is not: at the end of a Pareto front the bound sits at the
    /// bounded index's minimum, where the excess grows only quadratically
    /// with the parameters, so an L1 penalty of it lets the search cross the
    /// bound to lower the other index (seen: 3e-6 over, the refined end then
    /// infeasible and dropped); its square root grows linearly there.
    fn terms(
        &self,
        weights: [f64; 3],
        sigma_r_ratio: f64,
        sigma_p_ratio: f64,
        t_ratio: f64,
        margin_ratio: f64,
    ) -> (f64, f64, bool) {
        let over = |ratio: f64, bound: f64| {
            if bound.is_finite() {
                ((ratio * (1.0 + CONSTRAINT_BACKOFF) / bound) - 1.0).max(0.0).sqrt()
            } else {
                0.0
            }
        };
        match *self {
            Goal::Weighted => {
                let [wr, wp, wt] = weights;
                let t = if wt > 0.0 { wt * t_ratio } else { 0.0 };
                (
                    (wr * sigma_r_ratio + wp * sigma_p_ratio + t) / (wr + wp + wt),
                    0.0,
                    true,
                )
            }
            Goal::RotationWithPositionBound(b) => (sigma_r_ratio, over(sigma_p_ratio, b), sigma_p_ratio <= b),
            Goal::PositionWithRotationBound(b) => (sigma_p_ratio, over(sigma_r_ratio, b), sigma_r_ratio <= b),
            Goal::MaxMargin => (-margin_ratio, 0.0, true),
        }
    }
}

/// The cost function of a family over a task (see the module docs).
pub struct Objective {
    family: Family,
    task: TaskGrid,
    requirement: Requirement,
    criteria: TaskCriteria,
    /// `criteria` with every bound moved inside by [`CONSTRAINT_BACKOFF`]:
    /// what the penalty measures against
    aim: TaskCriteria,
    /// w_r, w_p, w_t
    weights: [f64; 3],
    goal: Goal,
    scales: Scales,
    installation: Option<(Vec3, Vec3)>,
    /// the platform body the cables must clear (from the spec)
    body: Option<PlatformBody>,
    tension_solver: TensionSolverSpec,
    /// the task box, for the exact crossing check of every design
    task_box: Region,
    /// compute the cable distances even without a bound on them (to report)
    distances: bool,
    scratch: ThreadLocal<RefCell<TaskScratch>>,
    evaluations: AtomicU64,
    progress: Option<Box<dyn Fn(BestSoFar) + Send + Sync>>,
    /// the lowest cost evaluated so far, and the lowest among feasible
    /// designs (as [`order_key`]s), for the progress display
    best_cost: AtomicU64,
    best_feasible: AtomicU64,
    /// starts of a search that have ended
    starts_done: AtomicU64,
}

/// A key whose unsigned order is the total order of f64 (negative costs
/// included: the largest-margin goal's), for an atomic minimum.
fn order_key(x: f64) -> u64 {
    let b = x.to_bits();
    if b >> 63 == 1 {
        !b
    } else {
        b | (1 << 63)
    }
}

fn from_order_key(k: u64) -> f64 {
    f64::from_bits(if k >> 63 == 1 { k & !(1 << 63) } else { !k })
}

/// Where a search stands: its best so far (from any thread).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct BestSoFar {
    /// objective evaluations so far
    pub evaluations: u64,
    /// starts that have ended
    pub starts_done: u64,
    /// the lowest cost evaluated (infinite before the first)
    pub cost: f64,
    /// the lowest cost of a design meeting every constraint (None: none yet)
    pub feasible: Option<f64>,
}

impl std::fmt::Debug for Objective {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("Objective")
            .field("family", &self.family)
            .field("grid", self.task.grid())
            .field("criteria", &self.criteria)
            .field("scales", &self.scales)
            .finish_non_exhaustive()
    }
}

impl Objective {
    /// Build from a spec (validated here): the family, the task grid laid out
    /// once, the requirement, and the scales from the initial design. The
    /// scales are the statistic at the initial design over all grid points;
    /// where the initial design is singular somewhere, over its non-singular
    /// points; where an index is infinite everywhere, 1 for sigma_p and
    /// 1 / (largest |b_i|) for sigma_r.
    pub fn new(spec: &OptimiseSpec, origin: &str) -> Result<Self, SpecError> {
        let checked = spec.validate(origin)?;
        let family = Family::from_spec(spec);
        let initial = crate::design::family::check_initial(&family, origin)?;
        let requirement = checked.requirement;
        let grid = Grid::from(checked.workspace);
        let task = TaskGrid::new(grid);
        let statistic = spec.objective.statistic;
        let kernel = WorkspaceKernel::new(&initial, &requirement).with_tolerance();
        let (sp, sr) = task.index_statistics(&kernel, statistic);
        let platform = initial.b().iter().map(|b| b.norm()).fold(0.0, f64::max);
        let source = |s: &Option<FiniteStatistic>, fallback| match s {
            Some(s) if s.all_points => "initial design, all points",
            Some(_) => "initial design, finite points",
            None => fallback,
        };
        let sigma_r_scale = sr.map_or(1.0 / platform, |s| s.value);
        // the robustness criterion, capped like the indices once its scale is known
        let tolerance = spec.robustness.as_ref().map(|r| ToleranceCriterion {
            placement: r.placement_error,
            measure: r.rotation,
            statistic: r.statistic,
            cap: f64::INFINITY,
            max_rotation: r.max_rotation,
        });
        let st = tolerance.map(|t| (task.tolerance_statistic(&kernel, &t), 2.0 * t.placement * sigma_r_scale));
        let scales = Scales {
            sigma_p: sp.map_or(1.0, |s| s.value),
            sigma_r: sigma_r_scale,
            sigma_p_source: source(&sp, "fallback: 1").into(),
            sigma_r_source: source(&sr, "fallback: 1 / largest |b_i|").into(),
            tolerance_rotation: st.map(|(s, fallback)| s.map_or(fallback, |s| s.value)),
            tolerance_rotation_source: st.map(|(s, _)| source(&s, "fallback: 2 E s_r").into()),
        };
        // a capped (singular) point must break any bound
        let tolerance = tolerance.map(|t| ToleranceCriterion {
            cap: (SIGMA_CAP * scales.tolerance_rotation.unwrap_or(1.0)).max(2.0 * t.max_rotation.unwrap_or(0.0)),
            ..t
        });
        let c = &spec.constraints;
        let criteria = TaskCriteria {
            statistic,
            cap_sigma_p: SIGMA_CAP * scales.sigma_p,
            cap_sigma_r: SIGMA_CAP * scales.sigma_r,
            min_det_m_sup: c.min_det_m_sup,
            min_pi_a_ratio: c.min_pi_a_ratio,
            min_margin: c.min_tension_margin,
            margin_scale: initial.weight(),
            tolerance,
            min_cable_distance: checked.min_cable_distance,
            min_body_clearance: checked.min_body_clearance,
        };
        let aim = TaskCriteria {
            min_det_m_sup: criteria.min_det_m_sup * (1.0 + CONSTRAINT_BACKOFF),
            min_pi_a_ratio: criteria.min_pi_a_ratio * (1.0 + CONSTRAINT_BACKOFF),
            min_cable_distance: criteria.min_cable_distance * (1.0 + CONSTRAINT_BACKOFF),
            min_body_clearance: criteria.min_body_clearance * (1.0 + CONSTRAINT_BACKOFF),
            min_margin: criteria.min_margin + MARGIN_BACKOFF_N,
            ..criteria
        };
        let w = &spec.objective.weights;
        let installation = checked.installation_space;
        Ok(Objective {
            family,
            task,
            requirement,
            criteria,
            aim,
            // only their ratio matters: scaled to at most 1, so that no finite
            // weight can overflow the objective
            weights: {
                let wt = spec.robustness.as_ref().map_or(0.0, |r| r.weight);
                let most = w.sigma_r.max(w.sigma_p).max(wt);
                [w.sigma_r / most, w.sigma_p / most, wt / most]
            },
            goal: Goal::Weighted,
            scales,
            installation,
            body: checked.platform_body.clone(),
            tension_solver: c.tension_solver,
            task_box: Region::cuboid(grid.min.into(), grid.max.into()),
            distances: false,
            scratch: ThreadLocal::new(),
            evaluations: AtomicU64::new(0),
            best_cost: AtomicU64::new(order_key(f64::INFINITY)),
            best_feasible: AtomicU64::new(order_key(f64::INFINITY)),
            starts_done: AtomicU64::new(0),
            progress: None,
        })
    }

    /// The same objective with another goal (the task, scales and
    /// constraints unchanged).
    pub fn with_goal(mut self, goal: Goal) -> Self {
        self.goal = goal;
        self
    }

    /// The same objective with the tension margin bound raised to `floor`
    /// N where that is above the spec's (the levels of a Pareto front's
    /// third axis).
    pub fn with_margin_floor(mut self, floor: f64) -> Self {
        if floor > self.criteria.min_margin {
            self.criteria.min_margin = floor;
            self.aim.min_margin = floor + MARGIN_BACKOFF_N;
        }
        self
    }

    /// The same objective computing the smallest cable distance over the
    /// grid at every evaluation, bound or none (for reports of it; slower
    /// where the spec sets no bound).
    pub fn with_cable_distances(mut self) -> Self {
        self.distances = true;
        self
    }

    /// What J is.
    pub fn goal(&self) -> Goal {
        self.goal
    }

    /// Call `f` with the evaluations so far and the best of them, every 64
    /// evaluations (from any thread): for a progress bar.
    pub fn with_progress(mut self, f: impl Fn(BestSoFar) + Send + Sync + 'static) -> Self {
        self.progress = Some(Box::new(f));
        self
    }

    /// The family searched.
    pub fn family(&self) -> &Family {
        &self.family
    }

    /// The task grid.
    pub fn grid(&self) -> &Grid {
        self.task.grid()
    }

    /// The requirement every grid point must meet.
    pub fn requirement(&self) -> &Requirement {
        &self.requirement
    }

    /// The statistic, caps and bounds used per evaluation.
    pub fn criteria(&self) -> &TaskCriteria {
        &self.criteria
    }

    /// The scales of J.
    pub fn scales(&self) -> Scales {
        self.scales.clone()
    }

    /// The platform body the cables must clear, if the spec has one.
    pub fn body(&self) -> Option<&PlatformBody> {
        self.body.as_ref()
    }

    /// The installation space (min, max corners), if the spec has one.
    pub fn installation(&self) -> Option<(Vec3, Vec3)> {
        self.installation
    }

    /// How margins are computed during the search.
    pub fn tension_solver(&self) -> TensionSolverSpec {
        self.tension_solver
    }

    /// Evaluations so far (all threads).
    pub fn evaluations(&self) -> u64 {
        self.evaluations.load(Ordering::Relaxed)
    }

    /// The best evaluated so far (all threads), for a progress display.
    pub fn best_so_far(&self) -> BestSoFar {
        let feasible = from_order_key(self.best_feasible.load(Ordering::Relaxed));
        BestSoFar {
            evaluations: self.evaluations(),
            starts_done: self.starts_done.load(Ordering::Relaxed),
            cost: from_order_key(self.best_cost.load(Ordering::Relaxed)),
            feasible: feasible.is_finite().then_some(feasible),
        }
    }

    /// Count one start of a search as ended (the solvers call it).
    pub fn start_done(&self) {
        self.starts_done.fetch_add(1, Ordering::Relaxed);
    }

    /// The design at a full parameter vector (named `name`).
    pub fn design(&self, full: &[f64], name: &str) -> Result<Design, crate::design::DesignError> {
        self.family.design(full, name)
    }

    /// Evaluate the design at a full parameter vector.
    pub fn evaluate(&self, full: &[f64]) -> Evaluation {
        self.evaluate_as(full, self.distances)
    }

    /// [`Objective::evaluate`] with the smallest cable distance computed
    /// whether or not the spec bounds it (for a report: the cost is the
    /// same).
    pub fn evaluate_reported(&self, full: &[f64]) -> Evaluation {
        self.evaluate_as(full, true)
    }

    fn evaluate_as(&self, full: &[f64], distances: bool) -> Evaluation {
        let n = self.evaluations.fetch_add(1, Ordering::Relaxed) + 1;
        if let Some(p) = &self.progress {
            if n.is_multiple_of(64) {
                p(BestSoFar {
                    evaluations: n,
                    ..self.best_so_far()
                });
            }
        }
        let design = match self.family.design(full, "") {
            Ok(d) => d,
            // a validated family keeps its designs valid; should one fail
            // anyway, it is as bad as a design singular everywhere
            Err(_) => return self.invalid(),
        };
        let mut kernel = WorkspaceKernel::new(&design, &self.requirement);
        if self.criteria.tolerance.is_some() {
            kernel = kernel.with_tolerance();
        }
        if distances || self.criteria.min_cable_distance > 0.0 {
            kernel = kernel.with_interference();
        }
        let cell = self.scratch.get_or(|| RefCell::new(self.task.scratch()));
        let mut scratch = cell.borrow_mut();
        let task = match self.tension_solver {
            TensionSolverSpec::ClosedForm => self.task.evaluate(&kernel, &self.aim, &mut scratch, None),
            TensionSolverSpec::Clarabel => {
                // a fresh solver per design: its scaling comes from the first
                // pose, so every evaluation is independent of the thread
                let mut lp = ClarabelSolver::new(&self.requirement.wrench, self.requirement.limits);
                let mut margin = |p: &Vec3| margin_at(&mut lp, &design, p).ok();
                self.task.evaluate(&kernel, &self.aim, &mut scratch, Some(&mut margin))
            }
        };
        let body = self.body.as_ref().map(|b| {
            let (grid, bound) = (self.task.grid(), self.aim.min_body_clearance);
            // a report needs the exact minimum, the penalty only below the bound
            if distances {
                body_metrics(&design, b, grid, bound)
            } else {
                body_penalty_metrics(&design, b, grid, bound)
            }
        });
        let task = TaskMetrics {
            crossings: crossing_mask(&design, &self.task_box),
            min_body_clearance: body.map_or(f64::INFINITY, |b| b.min),
            body_shortfall: body.map_or(0.0, |b| b.shortfall),
            ..task
        };
        let excess = self.installation_excess(&design);
        let e = self.assemble(task, excess, design.scale());
        if !e.cost.is_nan() {
            self.best_cost.fetch_min(order_key(e.cost), Ordering::Relaxed);
            if e.feasible {
                self.best_feasible.fetch_min(order_key(e.cost), Ordering::Relaxed);
            }
        }
        e
    }

    /// The cost at the free parameters (in `family().free()` order).
    pub fn cost(&self, free: &[f64]) -> f64 {
        let mut full = [0.0; MAX_PARAMETERS];
        let full = &mut full[..self.family.parameters().len()];
        self.family.fill(free, full);
        self.evaluate(full).cost
    }

    /// The signed distance of the farthest exit point outside the
    /// installation space (negative inside), design unit; None without one.
    fn installation_excess(&self, design: &Design) -> Option<f64> {
        let (lo, hi) = self.installation?;
        let mut worst = f64::NEG_INFINITY;
        for a in design.a() {
            for k in 0..3 {
                worst = worst.max(lo[k] - a[k]).max(a[k] - hi[k]);
            }
        }
        Some(worst)
    }

    fn assemble(&self, task: TaskMetrics, excess: Option<f64>, size: f64) -> Evaluation {
        let sigma_r_ratio = task.sigma_r / self.scales.sigma_r;
        let sigma_p_ratio = task.sigma_p / self.scales.sigma_p;
        let tolerance_ratio = task
            .tolerance_rotation
            .zip(self.scales.tolerance_rotation)
            .map(|(t, s)| t / s);
        let margin_ratio = if task.min_margin.is_finite() {
            task.min_margin / self.criteria.margin_scale
        } else {
            0.0
        };
        let (objective, over_bound, within_bound) = self.goal.terms(
            self.weights,
            sigma_r_ratio,
            sigma_p_ratio,
            tolerance_ratio.unwrap_or(0.0),
            margin_ratio,
        );
        // graded on a log scale: the slope of the other terms at the bound,
        // but of order 1 however far the bound is out of reach, so that an
        // unreachable bound does not swamp the other constraints
        let robustness = match (
            task.tolerance_rotation,
            self.criteria.tolerance.and_then(|t| t.max_rotation),
        ) {
            (Some(t), Some(bound)) => (t * (1.0 + CONSTRAINT_BACKOFF) / bound).ln().max(0.0),
            _ => 0.0,
        };
        let c = &self.aim;
        let n = task.points as f64;
        let shortfall = |min: f64, bound: f64, sum: f64| {
            if bound > 0.0 {
                (1.0 - min / bound).max(0.0) + sum / n
            } else {
                0.0
            }
        };
        let margin_worst = if task.min_margin.is_finite() {
            ((c.min_margin - task.min_margin) / c.margin_scale).max(0.0)
        } else {
            0.0
        };
        let violation = Violation {
            singular: task.singular as f64 / n,
            det_m_sup: shortfall(task.min_det_m_sup, c.min_det_m_sup, task.det_shortfall),
            pi_a_ratio: shortfall(task.min_pi_a_ratio, c.min_pi_a_ratio, task.pi_shortfall),
            tension_margin: margin_worst + task.margin_shortfall / n,
            installation_space: excess.map_or(0.0, |e| (e / size + CONSTRAINT_BACKOFF).max(0.0)),
            robustness,
            cable_distance: shortfall(task.min_cable_distance, c.min_cable_distance, task.cable_shortfall),
            cable_crossings: task.crossings.count_ones() as f64,
            // bound 0: the fraction of points where a cable enters the body
            body_clearance: if c.min_body_clearance > 0.0 {
                shortfall(task.min_body_clearance, c.min_body_clearance, task.body_shortfall)
            } else {
                task.body_shortfall / n
            },
        };
        let feasible = within_bound
            && crate::optimise::constraints::Holds::of(&task, &self.criteria, self.requirement.explicit, excess).all();
        Evaluation {
            cost: objective + PENALTY_WEIGHT * (violation.total() + over_bound),
            objective,
            sigma_r_ratio,
            sigma_p_ratio,
            tolerance_ratio,
            violation,
            task,
            installation_excess: excess,
            feasible,
        }
    }

    /// The evaluation of a design that could not be built: every point
    /// singular, nothing feasible.
    fn invalid(&self) -> Evaluation {
        let task = TaskMetrics {
            points: self.task.len(),
            singular: self.task.len(),
            unsolved: 0,
            in_sew: 0,
            sigma_p: self.criteria.cap_sigma_p,
            sigma_r: self.criteria.cap_sigma_r,
            min_det_m_sup: 0.0,
            min_pi_a_ratio: 0.0,
            min_margin: f64::INFINITY,
            det_shortfall: self.task.len() as f64,
            pi_shortfall: self.task.len() as f64,
            margin_shortfall: 0.0,
            tolerance_rotation: self.criteria.tolerance.map(|t| t.cap),
            min_cable_distance: 0.0,
            cable_shortfall: self.task.len() as f64,
            crossings: 0,
            min_body_clearance: if self.body.is_some() { 0.0 } else { f64::INFINITY },
            body_shortfall: if self.body.is_some() {
                self.task.len() as f64
            } else {
                0.0
            },
        };
        self.assemble(task, None, 1.0)
    }

    /// The statistic this objective uses.
    pub fn statistic(&self) -> Statistic {
        self.criteria.statistic
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The atomic minimum's key orders like f64 (negative costs of the
    /// largest-margin goal included) and reads back exactly; an objective
    /// tracks its lowest cost and its lowest feasible cost.
    #[test]
    fn the_best_so_far_is_the_lowest_cost_and_the_lowest_feasible_one() {
        let xs = [
            f64::NEG_INFINITY,
            -3.5,
            -1e-300,
            -0.0,
            0.0,
            1e-300,
            0.88,
            8.0,
            f64::INFINITY,
        ];
        for w in xs.windows(2) {
            assert!(order_key(w[0]) <= order_key(w[1]), "{w:?}");
        }
        for x in xs {
            assert_eq!(from_order_key(order_key(x)).to_bits(), x.to_bits());
        }
        let spec: OptimiseSpec =
            serde_json::from_str(include_str!("../../designs/prototype-mm-opt.json")).expect("the shipped spec");
        let o = Objective::new(&spec, "p.json").unwrap();
        assert_eq!(o.best_so_far().feasible, None);
        assert!(o.best_so_far().cost.is_infinite());
        let initial = o.evaluate(&o.family().initial());
        assert!(!initial.feasible);
        assert_eq!(o.best_so_far().cost, initial.cost);
        assert_eq!(o.best_so_far().feasible, None);
        // the default optimum, as the README gives it
        let mut x = o.family().initial();
        x[0] = 1652.3;
        x[3] = 150.0;
        x[4] = 4.86;
        let good = o.evaluate(&x);
        assert!(good.feasible && good.cost < initial.cost, "{good:?}");
        let b = o.best_so_far();
        assert_eq!((b.cost, b.feasible, b.evaluations), (good.cost, Some(good.cost), 2));
        o.evaluate(&o.family().initial());
        assert_eq!(o.best_so_far().cost, good.cost);
    }

    /// The shipped default spec's task with every family parameter free, the
    /// segments 30 deg off tangential at the initial design (tangential ones
    /// make cables 1-4, 2-5, 3-6 cross).
    fn objective(extra: &str) -> Objective {
        let text = format!(
            r#"{{"name": "t", "unit": "mm", "mass": 1.2,
                "family": {{"kind": "symmetric",
                    "frame_radius": {{"min": 500, "max": 3000, "init": 1700}},
                    "platform_radius": {{"min": 40, "max": 150, "init": 150}},
                    "segment_angle": {{"min": -90, "max": 90, "init": 30}}}},
                "workspace": {{"box": {{"min": [-250, -250, -1300], "max": [250, 250, -500]}},
                               "points_per_axis": [6, 6, 6]}},
                "tension_limits": {{"min": 1.0, "max": 60.0}},
                "wrench_set": {{"payload": [0.0, 0.5], "acceleration": [0.5, 0.5, 1.0]}},
                "constraints": {{"min_tension_margin": 0.5}}{extra}}}"#
        );
        let spec = OptimiseSpec::from_json(&text, "t.json").unwrap();
        Objective::new(&spec, "t.json").unwrap()
    }

    /// The weighted goal is the weighted mean of the ratios; a zero weight
    /// leaves its ratio out even when that ratio is not finite (a tension
    /// ratio with no tension limits).
    #[test]
    fn the_weighted_goal_is_the_weighted_mean_of_the_ratios() {
        let terms = |w, t| Goal::Weighted.terms(w, 0.5, 0.8, t, 7.0);
        assert_eq!(terms([1.0, 2.0, 3.0], 0.9), ((0.5 + 1.6 + 2.7) / 6.0, 0.0, true));
        assert_eq!(terms([1.0, 2.0, 0.0], f64::INFINITY), ((0.5 + 1.6) / 3.0, 0.0, true));
        assert_eq!(terms([0.0, 1.0, 0.0], f64::NAN), (0.8, 0.0, true));
    }

    fn at(o: &Objective, free: [f64; 3]) -> Evaluation {
        let mut full = vec![0.0; o.family().parameters().len()];
        o.family().fill(&free, &mut full);
        o.evaluate(&full)
    }

    /// The initial design has objective 1 exactly, whatever the statistic
    /// (the scales are its own statistics), and a feasible design pays no
    /// penalty.
    #[test]
    fn objective_is_one_at_the_initial_design() {
        for stat in ["mean", "p95", "max"] {
            let o = objective(&format!(r#", "objective": {{"statistic": "{stat}"}}"#));
            let e = at(&o, [1700.0, 150.0, 30.0]);
            assert_eq!(e.objective, 1.0, "{stat}");
            assert!(
                e.feasible && e.violation.total() == 0.0 && e.cost == 1.0,
                "{stat}: {e:?}"
            );
            assert_eq!(o.scales().sigma_p_source, "initial design, all points");
            assert_eq!(o.scales().sigma_r_source, "initial design, all points");
        }
    }

    /// Moving further into infeasibility always costs more, and the cost
    /// stays finite: shrinking the frame (tension margins fall below the
    /// bound, then points leave the static workspace) and turning the
    /// segments towards radial (the pi_A clearance falls, up to singular
    /// everywhere at 90 deg).
    #[test]
    fn infeasible_designs_get_a_graded_finite_penalty() {
        let o = objective("");
        let mut last = f64::NEG_INFINITY;
        let mut terms = Vec::new();
        for radius in [1700.0, 1500.0, 1300.0, 1100.0, 900.0, 700.0, 600.0, 500.0] {
            let e = at(&o, [radius, 150.0, 30.0]);
            assert!(e.cost.is_finite());
            assert!(e.cost > last, "R = {radius}: cost {} after {last}", e.cost);
            last = e.cost;
            terms.push((radius, e.violation.tension_margin, e.task.in_sew));
        }
        assert!(terms[1].1 > 0.0 && terms[7].2 < 216, "{terms:?}");
        let mut last = f64::NEG_INFINITY;
        for angle in [60.0, 80.0, 85.0, 88.0, 89.5, 89.99, 90.0] {
            let e = at(&o, [1700.0, 150.0, angle]);
            assert!(e.cost.is_finite() && e.objective.is_finite(), "{angle}: {e:?}");
            assert!(e.cost > last, "angle {angle}: cost {} after {last}", e.cost);
            last = e.cost;
        }
        let radial = at(&o, [1700.0, 150.0, 90.0]);
        assert_eq!(radial.task.singular, radial.task.points);
        assert!(!radial.feasible && radial.violation.singular == 1.0);
    }

    /// The robustness term: J = 1 at the initial design with it weighted
    /// alone (both index weights 0), its ratio there 1 and its scale the
    /// initial statistic; its bound graded: the tighter, the larger the
    /// penalty (ln of the excess), none once the bound is met; the worst-case rotation is at
    /// least twice sigma_r's statistic times E and at most 2 sqrt(3) times.
    #[test]
    fn robustness_term_and_bound() {
        let o = objective(
            r#", "objective": {"statistic": "max", "weights": {"sigma_r": 0, "sigma_p": 0}},
               "robustness": {"placement_error": 0.5, "weight": 2.0}"#,
        );
        let e = at(&o, [1700.0, 150.0, 30.0]);
        assert_eq!((e.objective, e.tolerance_ratio), (1.0, Some(1.0)));
        let (t, sr) = (o.scales().tolerance_rotation.unwrap(), o.scales().sigma_r);
        assert_eq!(
            o.scales().tolerance_rotation_source.as_deref(),
            Some("initial design, all points")
        );
        assert!(t >= 2.0 * 0.5 * sr && t <= 2.0 * 3f64.sqrt() * 0.5 * sr, "{t} {sr}");
        let other = at(&o, [1300.0, 150.0, 30.0]);
        assert_eq!(other.objective, other.tolerance_ratio.unwrap());
        let mut last = 0.0;
        for fraction in [1.01, 0.99, 0.9, 0.7] {
            let o = objective(&format!(
                r#", "robustness": {{"placement_error": 0.5, "max_rotation": {}}}"#,
                fraction * t
            ));
            let e = at(&o, [1700.0, 150.0, 30.0]);
            assert_eq!(e.feasible, fraction > 1.0, "{fraction}");
            assert!(e.violation.robustness >= last, "{fraction}: {e:?}");
            assert_eq!(e.objective, 1.0, "a bound alone leaves J as it was");
            last = e.violation.robustness;
        }
        // the log grading: ln(1 / 0.7) at the tightest bound
        assert!((last - (1.0f64 / 0.7).ln()).abs() < 1e-5, "{last}");
    }

    /// The installation space: the farther an exit point is outside, the
    /// higher the cost; inside, no penalty.
    #[test]
    fn installation_space_is_graded() {
        let o = objective(r#", "installation_space": {"min": [-2000, -2000, -10], "max": [2000, 2000, 10]}"#);
        assert!(at(&o, [1700.0, 150.0, 30.0]).feasible);
        let (a, b) = (at(&o, [2100.0, 150.0, 30.0]), at(&o, [2400.0, 150.0, 30.0]));
        let (ea, eb) = (a.installation_excess.unwrap(), b.installation_excess.unwrap());
        assert!(ea > 0.0 && eb > ea);
        assert!(!a.feasible && b.cost - b.objective > a.cost - a.objective && a.cost > a.objective);
    }

    /// With the initial design constraint-singular everywhere (radial
    /// segments) sigma_r's scale falls back to 1 / platform size, sigma_p's
    /// is still its own (a midpoint design's J_p stays finite on Sigma, and
    /// does not depend on the segments), and everything stays finite.
    #[test]
    fn singular_initial_design_gets_fallback_scales() {
        let spec = |angle: f64| {
            let text = format!(
                r#"{{"name": "t", "unit": "mm", "mass": 1.0,
                "family": {{"kind": "symmetric", "frame_radius": 1000,
                           "platform_radius": 80, "segment_angle": {{"min": 0, "max": 90, "init": {angle}}}}},
                "workspace": {{"box": {{"min": [-100, -100, -900], "max": [100, 100, -500]}}, "points_per_axis": [3, 3, 3]}}}}"#
            );
            Objective::new(&OptimiseSpec::from_json(&text, "t.json").unwrap(), "t.json").unwrap()
        };
        let (o, tangential) = (spec(90.0), spec(0.0));
        let s = o.scales();
        assert_eq!(s.sigma_r_source, "fallback: 1 / largest |b_i|");
        assert_eq!(s.sigma_p_source, "initial design, all points");
        assert!((s.sigma_r - 1.0 / 80.0).abs() < 1e-15);
        assert!((s.sigma_p - tangential.scales().sigma_p).abs() < 1e-12 * s.sigma_p);
        let e = o.evaluate(&o.family().initial());
        assert!(e.cost.is_finite() && !e.feasible);
        let mut full = o.family().initial();
        full[4] = 0.0;
        assert!(o.evaluate(&full).cost < e.cost);
    }
}
