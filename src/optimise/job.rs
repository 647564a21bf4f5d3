//! One optimisation job, spec to report: build the objective, search, then
//! summarise the optimum and the initial design over the task grid (the
//! `cspr workspace` summary), report their constraints, recheck the
//! optimum's margins with Clarabel, and assemble the report. Files are the
//! caller's business (the CLI writes the report and the plots).

use std::sync::atomic::AtomicBool;
use std::time::Instant;

use rayon::prelude::*;
use sha2::{Digest, Sha256};

use crate::defaults::{CONSTRAINT_BACKOFF, PENALTY_WEIGHT};
use crate::design::Design;
use crate::kernel::detected_level;
use crate::optimise::constraints;
use crate::optimise::objective::{Evaluation, Objective};
use crate::optimise::solvers::SolverSettings;
use crate::optimise::{optimise, Outcome};
use crate::report::optimise::{
    ClarabelCheck, FreeParameter, NamedValues, ObjectiveReport, ObjectiveTerms, OptimiseReport, SpecInfo, ToolInfo,
    SCHEMA_VERSION,
};
use crate::report::{WorkspaceMetrics, WorkspaceUnits};
use crate::spec::optimise::OptimiseSpec;
use crate::spec::{DesignSpec, SpecError};
use crate::workspace::feasibility::{ClarabelSolver, TensionSolver};
use crate::workspace::grid::Grid;
use crate::workspace::kernel::WorkspaceKernel;
use crate::workspace::summary::summarise;
use crate::workspace::task::Requirement;

/// Grid points per Clarabel solver in the recheck: a fixed split (not one
/// per thread), so the LP's results do not depend on the thread count.
const RECHECK_CHUNK: usize = 64;

/// What a job produced: the report and the designs the plots draw.
#[derive(Debug, Clone)]
pub struct Job {
    /// the report (timing fields aside, the same for the same spec and seed)
    pub report: OptimiseReport,
    /// the optimum
    pub design: Design,
    /// the initial design
    pub initial: Design,
    /// the task grid
    pub grid: Grid,
    /// the requirement at every grid point
    pub requirement: Requirement,
    /// the installation space (min, max corners), if the spec has one
    pub installation: Option<(crate::design::Vec3, crate::design::Vec3)>,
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

/// Run the whole job. `progress` gets the evaluation count now and then.
pub fn run(
    text: &str,
    origin: &str,
    seed: Option<u64>,
    interrupt: &AtomicBool,
    progress: impl Fn(u64) + Send + Sync + 'static,
) -> Result<Job, JobError> {
    let started = Instant::now();
    let spec = parse_spec(text, origin, seed)?;
    let objective = Objective::new(&spec, origin)?.with_progress(progress);
    let o = &spec.optimiser;
    let settings = SolverSettings {
        method: o.method,
        starts: o.starts,
        max_iterations: o.max_iterations,
        seed: o.seed,
        particles: o.particles,
        tolerance: o.tolerance,
    };
    let outcome = optimise(&objective, &settings, interrupt).map_err(JobError::Failed)?;
    let named = |v: &[f64]| {
        objective
            .design(v, &spec.name)
            .map_err(|(f, m)| JobError::Failed(format!("internal error: the optimum is not a valid design: {f}: {m}")))
    };
    let design = named(&outcome.best)?;
    let initial = named(&outcome.initial)?;
    let report = assemble(
        &spec, text, origin, &objective, &settings, &outcome, &design, &initial, started,
    );
    Ok(Job {
        report,
        design,
        initial,
        grid: *objective.grid(),
        requirement: *objective.requirement(),
        installation: objective.installation(),
    })
}

/// The plain design spec of a design, with the spec's other sections.
pub fn design_spec(spec: &OptimiseSpec, d: &Design) -> DesignSpec {
    spec.design_spec(&d.a.map(|v| v.into()), &d.b.map(|v| v.into()))
}

/// The `cspr workspace` summary of a design over the task grid.
pub fn metrics(design: &Design, req: &Requirement, grid: &Grid) -> WorkspaceMetrics {
    let kernel = WorkspaceKernel::new(design, req);
    let s = summarise(&kernel, grid, detected_level(), None, &|_| {});
    WorkspaceMetrics::new(grid, &s, req.explicit)
}

/// The design's margins by the Clarabel LP at every non-singular grid
/// point, against the closed form's.
pub fn clarabel_check(design: &Design, req: &Requirement, grid: &Grid, min_margin: f64) -> ClarabelCheck {
    let kernel = WorkspaceKernel::new(design, req);
    let n = grid.len();
    let chunks: Vec<(f64, usize, usize, f64, bool)> = (0..n.div_ceil(RECHECK_CHUNK))
        .into_par_iter()
        .map(|c| {
            let mut lp = ClarabelSolver::new(&req.wrench, req.limits);
            let (mut min, mut at, mut unsolved, mut diff, mut any) = (f64::INFINITY, 0, 0, 0.0f64, false);
            for i in c * RECHECK_CHUNK..((c + 1) * RECHECK_CHUNK).min(n) {
                let p = grid.point(i);
                let closed = kernel.eval(p.x, p.y, p.z);
                if closed.singular.any() {
                    continue;
                }
                let g = crate::pose::PoseGeometry::at(design, &p);
                match lp.margin(&crate::pose::m_matrix_pairs(design, &g.cables)) {
                    Ok(t) => {
                        any = true;
                        diff = diff.max((t - closed.margin).abs());
                        if t < min {
                            (min, at) = (t, i);
                        }
                    }
                    Err(_) => unsolved += 1,
                }
            }
            (min, at, unsolved, diff, any)
        })
        .collect();
    let mut best: Option<(f64, usize)> = None;
    let (mut unsolved, mut diff) = (0, 0.0f64);
    for &(min, at, u, d, any) in &chunks {
        unsolved += u;
        diff = diff.max(d);
        if any && best.is_none_or(|(b, _)| min < b) {
            best = Some((min, at));
        }
    }
    let holds =
        unsolved == 0 && best.is_some_and(|(m, _)| m >= min_margin && (req.explicit || min_margin > 0.0 || m > 0.0));
    ClarabelCheck {
        min_tension_margin: best.map(|b| b.0),
        min_tension_margin_at: best.map(|b| grid.point(b.1).into()),
        unsolved,
        largest_difference: diff,
        holds,
    }
}

fn constraints_of(objective: &Objective, e: &Evaluation, bounds_excess: f64) -> constraints::ConstraintsReport {
    constraints::report(
        &e.task,
        objective.criteria(),
        objective.requirement().explicit,
        objective.family().unit(),
        objective.installation().map(|_| e.installation_excess),
        bounds_excess,
    )
}

#[allow(clippy::too_many_arguments)]
fn assemble(
    spec: &OptimiseSpec,
    text: &str,
    origin: &str,
    objective: &Objective,
    settings: &SolverSettings,
    outcome: &Outcome,
    design: &Design,
    initial: &Design,
    started: Instant,
) -> OptimiseReport {
    let family = objective.family();
    let grid = objective.grid();
    let req = objective.requirement();
    let names = |v: &[f64]| {
        NamedValues(
            family
                .parameters()
                .iter()
                .zip(v)
                .map(|(p, &x)| (p.name.clone(), x))
                .collect(),
        )
    };
    let free_parameters = family
        .free()
        .iter()
        .map(|&i| {
            let p = &family.parameters()[i];
            let (min, max, value) = (p.spec.lowest(), p.spec.highest(), outcome.best[i]);
            let near = 1e-6 * (max - min);
            FreeParameter {
                name: p.name.clone(),
                min,
                max,
                init: p.spec.init(),
                value,
                at_bound: if value - min <= near {
                    Some("min".into())
                } else if max - value <= near {
                    Some("max".into())
                } else {
                    None
                },
            }
        })
        .collect();
    let constraints = constraints_of(objective, &outcome.best_evaluation, outcome.bounds_excess);
    let clarabel = clarabel_check(design, req, grid, spec.constraints.min_tension_margin);
    let feasible = constraints.all_hold() && clarabel.holds;
    OptimiseReport {
        schema_version: SCHEMA_VERSION,
        tool: ToolInfo::this(),
        name: spec.name.clone(),
        unit: spec.unit,
        spec: SpecInfo {
            path: origin.to_string(),
            sha256: format!("{:x}", Sha256::digest(text.as_bytes())),
        },
        seed: settings.seed,
        solver: settings.clone(),
        tension_solver: spec.constraints.tension_solver,
        family: spec.family.kind().into(),
        interrupted: outcome.interrupted,
        feasible,
        evaluations: outcome.evaluations,
        elapsed_s: 0.0,
        search_s: outcome.search_s,
        objective_evaluations_per_second: outcome.evaluations as f64 / outcome.search_s.max(1e-9),
        design: design_spec(spec, design),
        initial_design: design_spec(spec, initial),
        parameters: names(&outcome.best),
        initial_parameters: names(&outcome.initial),
        free_parameters,
        objective: ObjectiveReport {
            statistic: objective.statistic(),
            weights: spec.objective.weights.clone(),
            scales: objective.scales(),
            penalty_weight: PENALTY_WEIGHT,
            constraint_backoff: CONSTRAINT_BACKOFF,
            initial: ObjectiveTerms::new(&outcome.initial_evaluation),
            optimum: ObjectiveTerms::new(&outcome.best_evaluation),
        },
        metrics: metrics(design, req, grid),
        initial_metrics: metrics(initial, req, grid),
        constraints,
        initial_constraints: constraints_of(objective, &outcome.initial_evaluation, 0.0),
        clarabel_check: clarabel,
        best_start: outcome.best_start,
        trace: outcome.starts.clone(),
        units: WorkspaceUnits::for_unit(spec.unit),
        plots: None,
    }
    .with_elapsed(started)
}

impl OptimiseReport {
    /// Set `elapsed_s` from `started`.
    fn with_elapsed(mut self, started: Instant) -> Self {
        self.elapsed_s = started.elapsed().as_secs_f64();
        self
    }
}
