//! One optimisation job, spec to report: build the objective, search, then
//! summarise the optimum and the initial design over the task grid (the
//! `cspr workspace` summary), report their constraints, recheck the
//! optimum's margins with Clarabel, and assemble the report. Files are the
//! caller's business (the CLI writes the report and the plots).

use std::sync::atomic::{AtomicBool, AtomicU64, Ordering};
use std::time::Instant;

use rayon::prelude::*;
use sha2::{Digest, Sha256};

use crate::defaults::{CONSTRAINT_BACKOFF, PENALTY_WEIGHT};
use crate::design::Design;
use crate::kernel::detected_level;
use crate::kernel::WorkspaceKernel;
use crate::optimise::constraints;
use crate::optimise::objective::{Evaluation, Objective};
use crate::optimise::solvers::{SolverSettings, CONVERGED};
use crate::optimise::{optimise, Outcome};
use crate::report::optimise::{
    ClarabelCheck, FreeParameter, NamedValues, ObjectiveReport, ObjectiveTerms, OptimiseReport, RobustnessReport,
    SpecInfo, ToolInfo, SCHEMA_VERSION,
};
use crate::report::{WorkspaceMetrics, WorkspaceUnits};
use crate::spec::optimise::OptimiseSpec;
use crate::spec::{DesignSpec, SpecError};
use crate::task::Requirement;
use crate::workspace::feasibility::{margin_at, ClarabelSolver};
use crate::workspace::grid::Grid;
use crate::workspace::summary::summarise;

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

/// Where a job is, for a progress display.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Stage {
    /// searching: objective evaluations so far
    Search(u64),
    /// rechecking the optimum's margins with Clarabel: points done, of all
    Recheck(u64, u64),
}

/// Run the whole job on a parsed spec (`text` is the spec file's bytes, for
/// the report's hash). `interrupt`, once set, stops the search (see
/// [`optimise`]) and the Clarabel recheck; the report is marked interrupted.
/// `progress` is told where the job is now and then.
pub fn run(
    spec: &OptimiseSpec,
    text: &str,
    origin: &str,
    interrupt: &AtomicBool,
    progress: impl Fn(Stage) + Send + Sync + 'static,
) -> Result<Job, JobError> {
    let started = Instant::now();
    let progress = std::sync::Arc::new(progress);
    let search = progress.clone();
    let objective = Objective::new(spec, origin)?.with_progress(move |n| search(Stage::Search(n)));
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
    let mut report = assemble(
        spec, text, origin, &objective, &settings, &outcome, &design, &initial, recheck,
    );
    report.interrupted = outcome.interrupted || interrupt.load(Ordering::Relaxed);
    report.elapsed_s = started.elapsed().as_secs_f64();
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
    spec.design_spec(&d.a().map(|v| v.into()), &d.b().map(|v| v.into()))
}

/// The `cspr workspace` summary of a design over the task grid (with the
/// clearance from the platform body, when there is one).
pub fn metrics(
    design: &Design,
    req: &Requirement,
    grid: &Grid,
    body: Option<&crate::pose::body::PlatformBody>,
) -> WorkspaceMetrics {
    let kernel = WorkspaceKernel::new(design, req).with_interference();
    let s = summarise(&kernel, grid, detected_level(), None, &|_| {});
    let mut m = WorkspaceMetrics::new(design, grid, &s, req.explicit);
    if let Some(b) = body {
        m.measure_body(design, b, grid);
    }
    m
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

fn constraints_of(objective: &Objective, e: &Evaluation, bounds_excess: f64) -> constraints::ConstraintsReport {
    constraints::report(
        &e.task,
        objective.criteria(),
        objective.requirement().explicit,
        objective.family().unit(),
        e.installation_excess,
        bounds_excess,
    )
}

/// The robustness section of the report: both designs' statistics, each
/// checked nonlinearly at its worst grid point (seeded by the spec's seed).
pub fn robustness_of(
    spec: &OptimiseSpec,
    objective: &Objective,
    outcome: &Outcome,
    design: &Design,
    initial: &Design,
) -> Option<RobustnessReport> {
    let settings = spec.robustness.clone()?;
    let t = objective.criteria().tolerance?;
    let check = |d: &Design, e: &Evaluation| {
        crate::workspace::robustness::check(
            d,
            objective.requirement(),
            objective.grid(),
            &t,
            e.task.tolerance_rotation.unwrap_or(f64::INFINITY),
            crate::defaults::ROBUSTNESS_CHECK_SAMPLES,
            spec.optimiser.seed,
        )
    };
    Some(RobustnessReport {
        settings,
        optimum: check(design, &outcome.best_evaluation),
        initial: check(initial, &outcome.initial_evaluation),
    })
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
    clarabel: ClarabelCheck,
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
    let feasible = constraints.all_hold() && clarabel.holds == Some(true);
    let converged = outcome.starts[outcome.best_start].termination == CONVERGED;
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
        converged,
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
        metrics: metrics(design, req, grid, objective.body()),
        initial_metrics: metrics(initial, req, grid, objective.body()),
        constraints,
        initial_constraints: constraints_of(objective, &outcome.initial_evaluation, 0.0),
        clarabel_check: clarabel,
        robustness: robustness_of(spec, objective, outcome, design, initial),
        best_start: outcome.best_start,
        trace: outcome.starts.clone(),
        units: WorkspaceUnits::for_unit(spec.unit),
        plots: None,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// `feasible` needs every constraint and a complete recheck that holds:
    /// the same optimum, every closed-form constraint holding, is feasible
    /// with a recheck that holds, and not with one that fails or did not
    /// finish.
    #[test]
    fn feasible_needs_the_clarabel_recheck() {
        let text = include_str!("../../designs/prototype-mm-opt.json");
        let mut spec = parse_spec(text, "p.json", None).unwrap();
        spec.workspace.points_per_axis = vec![3, 3, 3];
        spec.optimiser.starts = 1;
        spec.optimiser.max_iterations = 5;
        spec.constraints.min_tension_margin = 0.0;
        let objective = Objective::new(&spec, "p.json").unwrap();
        let settings = SolverSettings::of(&spec);
        let outcome = optimise(&objective, &settings, &AtomicBool::new(false)).unwrap();
        let design = objective.design(&outcome.best, "p").unwrap();
        let initial = objective.design(&outcome.initial, "p").unwrap();
        let stop = AtomicBool::new(false);
        let real = clarabel_check(
            &design,
            objective.requirement(),
            objective.grid(),
            0.0,
            &stop,
            &|_, _| {},
        );
        assert_eq!(real.holds, Some(true), "{real:?}");
        let report = |check: ClarabelCheck| {
            assemble(
                &spec, text, "p.json", &objective, &settings, &outcome, &design, &initial, check,
            )
        };
        let r = report(real.clone());
        assert!(r.constraints.all_hold(), "the fixture meets every constraint");
        assert!(r.feasible);
        let failed = ClarabelCheck {
            holds: Some(false),
            ..real.clone()
        };
        assert!(!report(failed).feasible, "the recheck failed");
        let incomplete = ClarabelCheck {
            complete: false,
            holds: None,
            ..real
        };
        assert!(!report(incomplete).feasible, "the recheck did not finish");
    }
}
