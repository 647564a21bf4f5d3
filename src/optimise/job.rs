//! One optimisation job, spec to result: build the objective, search,
//! evaluate the optimum and the initial design again for the report, and
//! recheck the optimum's margins with Clarabel. The report is built from the
//! [`Job`] by [`crate::report::optimise::report_of`]; files are the caller's
//! business (the CLI writes the report and the plots).

use std::sync::atomic::{AtomicBool, AtomicU64, Ordering};
use std::time::Instant;

use rayon::prelude::*;
use serde::Serialize;

use crate::design::Design;
use crate::kernel::WorkspaceKernel;
use crate::optimise::constraints;
use crate::optimise::hints::{hints, Hint};
use crate::optimise::objective::Objective;
use crate::optimise::solvers::SolverSettings;
use crate::optimise::{optimise, Outcome};
use crate::spec::optimise::OptimiseSpec;
use crate::spec::SpecError;
use crate::task::Requirement;
use crate::workspace::feasibility::{margin_at, ClarabelSolver};
use crate::workspace::grid::Grid;

/// Grid points per Clarabel solver in the recheck: a fixed split (not one
/// per thread), so the LP's results do not depend on the thread count.
const RECHECK_CHUNK: usize = 64;

/// What a job produced: the search's outcome (both designs evaluated with
/// their cable distances), the Clarabel recheck, and the designs the
/// plots draw (the task grid, requirement and installation space are the
/// objective's).
pub struct Job {
    /// the design's name (the spec's)
    pub name: String,
    /// the cost function the search minimised
    pub objective: Objective,
    /// the search's settings
    pub settings: SolverSettings,
    /// what the search found
    pub outcome: Outcome,
    /// the optimum's margins by the Clarabel LP
    pub recheck: ClarabelCheck,
    /// the search or the recheck was stopped by the interrupt flag
    pub interrupted: bool,
    /// when the job started (the report's `elapsed_s` counts from here)
    pub started: Instant,
    /// the optimum
    pub design: Design,
    /// the initial design
    pub initial: Design,
    /// what looked impossible before the search (see [`crate::optimise::hints`])
    pub hints: Vec<Hint>,
}

/// A job ready to search: its objective built (the task grid laid out once)
/// and the geometric impossibilities of its spec found.
pub struct Prepared {
    spec: OptimiseSpec,
    started: Instant,
    objective: Objective,
    /// what looks impossible before any search: show it first
    pub hints: Vec<Hint>,
    /// the initial design's size warning (an implausible size for its
    /// unit: 3 km or 3 mm across), if any
    pub size_warning: Option<String>,
}

/// Build the objective of a parsed spec and look for impossibilities.
pub fn prepare(spec: &OptimiseSpec, origin: &str) -> Result<Prepared, JobError> {
    let started = Instant::now();
    let objective = Objective::new(spec, origin)?;
    let initial = objective
        .design(&objective.family().initial(), &spec.name)
        .map_err(|e| JobError::Failed(format!("internal error: the initial design is not valid: {e}")))?;
    let hints = hints(
        &initial,
        objective.requirement(),
        objective.grid(),
        objective.installation(),
    );
    let size_warning = initial.unit_warning();
    Ok(Prepared {
        spec: spec.clone(),
        started,
        objective,
        hints,
        size_warning,
    })
}

/// Why a job could not run.
#[derive(Debug, thiserror::Error)]
pub enum JobError {
    /// the spec is invalid
    #[error(transparent)]
    Spec(#[from] SpecError),
    /// the optimiser failed (not expected for a valid spec)
    #[error("{0}")]
    Failed(String),
}

/// Parse and validate a spec from its text.
pub fn parse_spec(text: &str, origin: &str, seed: Option<u64>) -> Result<OptimiseSpec, SpecError> {
    let mut spec = OptimiseSpec::from_json(text, origin)?;
    if let Some(s) = seed {
        spec.optimiser.seed = s;
    }
    spec.validate(origin)?;
    Ok(spec)
}

/// Where a job is, for a progress display.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Stage {
    /// searching: evaluations, starts ended and the best cost so far
    Search(crate::optimise::objective::BestSoFar),
    /// rechecking the optimum's margins with Clarabel: points done, of all
    Recheck(u64, u64),
}

/// Run the whole job on a parsed spec. `interrupt`, once set, stops the search (see
/// [`optimise`]) and the Clarabel recheck; the report is marked interrupted.
/// `progress` is told where the job is now and then.
pub fn run(
    spec: &OptimiseSpec,
    origin: &str,
    interrupt: &AtomicBool,
    progress: impl Fn(Stage) + Send + Sync + 'static,
) -> Result<Job, JobError> {
    prepare(spec, origin)?.run(interrupt, progress)
}

impl Prepared {
    /// Search, evaluate both designs again and recheck the optimum (see
    /// [`run`]).
    pub fn run(
        self,
        interrupt: &AtomicBool,
        progress: impl Fn(Stage) + Send + Sync + 'static,
    ) -> Result<Job, JobError> {
        search(self, interrupt, progress)
    }
}

fn search(
    prepared: Prepared,
    interrupt: &AtomicBool,
    progress: impl Fn(Stage) + Send + Sync + 'static,
) -> Result<Job, JobError> {
    let Prepared {
        spec,
        started,
        objective,
        hints,
        size_warning: _,
    } = prepared;
    let spec = &spec;
    let progress = std::sync::Arc::new(progress);
    let search = progress.clone();
    let objective = objective.with_progress(move |n| search(Stage::Search(n)));
    let settings = SolverSettings::of(spec);
    let mut outcome = optimise(&objective, &settings, interrupt).map_err(JobError::Failed)?;
    // both designs again with their cable distances, for the report (the
    // search computes them only when the spec bounds them)
    outcome.best_evaluation = objective.evaluate_reported(&outcome.best);
    outcome.initial_evaluation = objective.evaluate_reported(&outcome.initial);
    let named = |v: &[f64]| {
        objective
            .design(v, &spec.name)
            .map_err(|e| JobError::Failed(format!("internal error: the optimum is not a valid design: {e}")))
    };
    let design = named(&outcome.best)?;
    let initial = named(&outcome.initial)?;
    let recheck = clarabel_check(
        &design,
        objective.requirement(),
        objective.grid(),
        spec.constraints.min_tension_margin,
        interrupt,
        &|done, total| progress(Stage::Recheck(done, total)),
    );
    let interrupted = outcome.interrupted || interrupt.load(Ordering::Relaxed);
    Ok(Job {
        name: spec.name.clone(),
        objective,
        settings,
        outcome,
        recheck,
        interrupted,
        started,
        design,
        initial,
        hints,
    })
}

/// The design's margins by the Clarabel LP at every non-singular grid
/// point, against the closed form's, in fixed chunks of points (each with a
/// fresh solver, so the result does not depend on the thread count). Stops
/// early, marked incomplete, once `interrupt` is set; `progress` gets the
/// points done and the total.
pub fn clarabel_check(
    design: &Design,
    req: &Requirement,
    grid: &Grid,
    min_margin: f64,
    interrupt: &AtomicBool,
    progress: &(dyn Fn(u64, u64) + Sync),
) -> ClarabelCheck {
    let kernel = WorkspaceKernel::new(design, req);
    let n = grid.len();
    let done = AtomicU64::new(0);
    let chunks: Vec<Option<ChunkCheck>> = (0..n.div_ceil(RECHECK_CHUNK))
        .into_par_iter()
        .map(|c| {
            if interrupt.load(Ordering::Relaxed) {
                return None;
            }
            let mut lp = ClarabelSolver::new(&req.wrench, req.limits);
            let mut out = ChunkCheck::default();
            let points = c * RECHECK_CHUNK..((c + 1) * RECHECK_CHUNK).min(n);
            let count = points.len() as u64;
            for i in points {
                let p = grid.point(i);
                let closed = kernel.eval(p.x, p.y, p.z);
                if closed.singular.any() {
                    continue;
                }
                match margin_at(&mut lp, design, &p) {
                    Ok(t) => {
                        out.difference = out.difference.max((t - closed.margin).abs());
                        if out.min.is_none_or(|(m, _)| t < m) {
                            out.min = Some((t, i));
                        }
                    }
                    Err(_) => out.unsolved += 1,
                }
            }
            progress(done.fetch_add(count, Ordering::Relaxed) + count, n as u64);
            Some(out)
        })
        .collect();
    let complete = chunks.iter().all(Option::is_some);
    let mut all = ChunkCheck::default();
    for c in chunks.iter().flatten() {
        all.unsolved += c.unsolved;
        all.difference = all.difference.max(c.difference);
        if let Some((m, i)) = c.min {
            if all.min.is_none_or(|(b, _)| m < b) {
                all.min = Some((m, i));
            }
        }
    }
    ClarabelCheck {
        complete,
        min_tension_margin: all.min.map(|b| b.0),
        min_tension_margin_at: all.min.map(|b| grid.point(b.1).into()),
        unsolved: all.unsolved,
        largest_difference: all.min.map(|_| all.difference),
        holds: complete.then(|| constraints::margin_rule(all.min.map(|b| b.0), all.unsolved, min_margin, req.explicit)),
    }
}

/// What one chunk of the recheck found.
#[derive(Debug, Clone, Copy, Default)]
struct ChunkCheck {
    min: Option<(f64, usize)>,
    unsolved: usize,
    difference: f64,
}

/// The optimum's tension margins by the Clarabel LP over the task grid.
#[derive(Debug, Clone, Serialize, serde::Deserialize, schemars::JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct ClarabelCheck {
    /// every grid point was checked (false when Ctrl-C stopped the recheck)
    pub complete: bool,
    /// smallest margin over the solved non-singular points, N
    pub min_tension_margin: Option<f64>,
    /// where it occurs
    pub min_tension_margin_at: Option<[f64; 3]>,
    /// non-singular points the LP could not solve
    pub unsolved: usize,
    /// largest |Clarabel - closed form| margin difference over the solved
    /// points, N (null when no point was solved)
    pub largest_difference: Option<f64>,
    /// the tension constraint holds by the LP's margins too (null when the
    /// recheck is not complete)
    pub holds: Option<bool>,
}
