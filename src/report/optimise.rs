//! The design report of `cspr optimise` (docs/guide/designing.md, "The design report"): the
//! optimum as a plain design spec, its parameters, metrics and constraints
//! beside the initial design's, the objective's terms, the solver settings
//! and the trace of every start. Its JSON Schema is `schemas/optimise-report.schema.json`.

use serde::{Serialize, Serializer};

pub use crate::optimise::job::ClarabelCheck;

use sha2::{Digest, Sha256};

use crate::defaults::{CONSTRAINT_BACKOFF, MARGIN_BACKOFF_N, PENALTY_WEIGHT};
use crate::design::Design;
use crate::kernel::{detected_level, WorkspaceKernel};
use crate::optimise::constraints::{self, ConstraintsReport};
use crate::optimise::job::Job;
use crate::optimise::objective::Objective;
use crate::optimise::objective::{Evaluation, Scales, Violation};
use crate::optimise::solvers::settling;
use crate::optimise::solvers::{SolverSettings, StartRecord};
use crate::optimise::Outcome;
use crate::report::{WorkspaceMetrics, WorkspaceUnits};
use crate::spec::optimise::{OptimiseSpec, RobustnessSpec, TensionSolverSpec, WeightsSpec};
use crate::spec::{DesignSpec, Unit};
use crate::task::Requirement;
use crate::workspace::evaluator::Statistic;
use crate::workspace::grid::Grid;
use crate::workspace::robustness::RobustnessCheck;
use crate::workspace::summary::summarise;

/// Version of the report format, bumped on any incompatible change (the
/// design spec parser reads the `design` section of this version only).
pub const SCHEMA_VERSION: u32 = crate::spec::OPTIMISE_REPORT_VERSION;

/// The report.
#[derive(Debug, Clone, Serialize, serde::Deserialize, schemars::JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct OptimiseReport {
    /// version of this format (see [`SCHEMA_VERSION`])
    pub schema_version: u32,
    /// the program that wrote it
    pub tool: ToolInfo,
    /// the spec's name
    pub name: String,
    /// length unit of every length in the report
    pub unit: Unit,
    /// the spec it was made from
    pub spec: SpecInfo,
    /// the seed of every random choice (the spec's, or `--seed`)
    pub seed: u64,
    /// the search settings
    pub solver: SolverSettings,
    /// how tension margins were computed during the search
    pub tension_solver: TensionSolverSpec,
    /// `symmetric` or `free`
    pub family: String,
    /// the search was stopped by Ctrl-C / SIGTERM: the design is the best found so far
    pub interrupted: bool,
    /// every constraint holds at the optimum and Clarabel's recheck is
    /// complete and agrees (false when an interrupt cut the recheck short)
    pub feasible: bool,
    /// the best start's cost settled: it ended by `solver.tolerance`, or it
    /// reached `solver.max_iterations` with its best cost falling by at most
    /// the tolerance x max(1, |cost|) over its last fifth of iterations (at
    /// least 20); false after an interrupt
    pub converged: bool,
    /// objective evaluations of the search
    pub evaluations: u64,
    /// wall-clock time of the whole run, s (timing: differs between runs)
    pub elapsed_s: f64,
    /// wall-clock time of the search alone, s (timing)
    pub search_s: f64,
    /// evaluations / search_s, all threads (timing)
    pub objective_evaluations_per_second: f64,
    /// the optimum as a plain design spec: `cspr analyse`, `cspr workspace`
    /// (and CAD scripts) read it as it is
    pub design: DesignSpec,
    /// the initial design (the family at the spec's init values)
    pub initial_design: DesignSpec,
    /// every family parameter at the optimum, name -> value (fixed ones too)
    pub parameters: NamedValues,
    /// every family parameter of the initial design
    pub initial_parameters: NamedValues,
    /// the free parameters: bounds, init, optimum
    pub free_parameters: Vec<FreeParameter>,
    /// the objective and its terms at both designs
    pub objective: ObjectiveReport,
    /// the workspace summary of the optimum over the task grid, with the keys
    /// and meaning of `cspr workspace` (statistics over in-SEW points)
    pub metrics: WorkspaceMetrics,
    /// the same for the initial design
    pub initial_metrics: WorkspaceMetrics,
    /// the constraints at the optimum
    pub constraints: ConstraintsReport,
    /// the constraints at the initial design
    pub initial_constraints: ConstraintsReport,
    /// the optimum's tension margins recomputed by the Clarabel LP
    pub clarabel_check: ClarabelCheck,
    /// the placement-tolerance rotation of both designs, first order and
    /// checked nonlinearly at the worst grid point (null without a
    /// `robustness` section)
    pub robustness: Option<RobustnessReport>,
    /// the start whose result was taken
    pub best_start: usize,
    /// every start: where it began and ended, and its best cost after each iteration
    pub trace: Vec<StartRecord>,
    /// units of the reported quantities
    pub units: WorkspaceUnits,
    /// the plots written beside the report (paths relative to the report's folder)
    pub plots: Option<PlotFiles>,
    /// what to build, for the optimum over the task grid: per cable its
    /// points, length range and stroke, tension range over the grid and every
    /// load case; per pair its total's range (absent from reports of cspr
    /// before 0.1.0's build sheet)
    #[serde(default)]
    pub build: Option<crate::workspace::build::BuildSheet>,
    /// the spec's `accuracy` section for the optimum over the task grid: the
    /// actuator accuracy it needs, the platform errors of a given one (null
    /// without the section)
    #[serde(default)]
    pub accuracy: Option<crate::workspace::accuracy::AccuracyBudget>,
    /// why the optimum is infeasible: each failing constraint (and a
    /// Clarabel recheck that disagrees) with its worst point, cable(s), load
    /// case and limit; empty when it is feasible
    #[serde(default)]
    pub failures: Vec<crate::report::failures::Failure>,
    /// what looked impossible before the search (a task box above the exit
    /// points, a load the tension limits cannot carry, ...); empty when
    /// nothing did
    #[serde(default)]
    pub hints: Vec<crate::optimise::hints::Hint>,
}

/// The program that wrote a report.
#[derive(Debug, Clone, Serialize, serde::Deserialize, schemars::JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct ToolInfo {
    /// `cspr`
    pub name: String,
    /// its version
    pub version: String,
}

impl ToolInfo {
    /// This program.
    pub fn this() -> Self {
        ToolInfo {
            name: env!("CARGO_PKG_NAME").into(),
            version: env!("CARGO_PKG_VERSION").into(),
        }
    }
}

/// The input spec of a report.
#[derive(Debug, Clone, Serialize, serde::Deserialize, schemars::JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct SpecInfo {
    /// as given on the command line
    pub path: String,
    /// SHA-256 of the file's bytes, hex
    pub sha256: String,
}

impl SpecInfo {
    /// The spec file at `origin` whose bytes are `text`.
    pub fn of(origin: &str, text: &str) -> Self {
        SpecInfo {
            path: origin.to_string(),
            sha256: format!("{:x}", Sha256::digest(text.as_bytes())),
        }
    }
}

/// Names and values in a fixed order, written as a JSON object.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct NamedValues(pub Vec<(String, f64)>);

impl Serialize for NamedValues {
    fn serialize<S: Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
        use serde::ser::SerializeMap;
        let mut m = s.serialize_map(Some(self.0.len()))?;
        for (k, v) in &self.0 {
            m.serialize_entry(k, v)?;
        }
        m.end()
    }
}

impl<'de> serde::Deserialize<'de> for NamedValues {
    fn deserialize<D: serde::Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        <indexmap::IndexMap<String, f64> as serde::Deserialize>::deserialize(d)
            .map(|m| NamedValues(m.into_iter().collect()))
    }
}

impl schemars::JsonSchema for NamedValues {
    fn schema_name() -> std::borrow::Cow<'static, str> {
        "NamedValues".into()
    }
    fn json_schema(_: &mut schemars::SchemaGenerator) -> schemars::Schema {
        schemars::json_schema!({
            "description": "parameter name (its JSON path inside the spec's family) -> value",
            "type": "object",
            "additionalProperties": {"type": "number"}
        })
    }
}

/// A free parameter of the search.
#[derive(Debug, Clone, Serialize, serde::Deserialize, schemars::JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct FreeParameter {
    /// its name (JSON path inside `family`)
    pub name: String,
    /// lower bound
    pub min: f64,
    /// upper bound
    pub max: f64,
    /// start value
    pub init: f64,
    /// at the optimum
    pub value: f64,
    /// `"min"` or `"max"` when the optimum is at a bound (within 1e-6 of the range)
    pub at_bound: Option<String>,
}

/// The objective and its terms.
#[derive(Debug, Clone, Serialize, serde::Deserialize, schemars::JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct ObjectiveReport {
    /// the statistic over all task grid points
    pub statistic: Statistic,
    /// the weights as given
    pub weights: WeightsSpec,
    /// the scales s_r, s_p that make the terms dimensionless
    pub scales: Scales,
    /// cost = objective + penalty_weight x violation
    pub penalty_weight: f64,
    /// how far inside every geometric bound the penalty aims (relative to
    /// the bound; the installation space: to the design size)
    pub constraint_backoff: f64,
    /// how far above the tension margin bound the penalty aims, N (absent
    /// from the reports of earlier builds, which aimed 10^-6 m g above it)
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub margin_backoff_n: Option<f64>,
    /// at the initial design
    pub initial: ObjectiveTerms,
    /// at the optimum
    pub optimum: ObjectiveTerms,
}

/// The objective's terms at one design.
#[derive(Debug, Clone, Serialize, serde::Deserialize, schemars::JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct ObjectiveTerms {
    /// what the solvers minimise: objective + penalty_weight x violation
    pub cost: f64,
    /// (w_r sigma_r_ratio + w_p sigma_p_ratio + w_t tolerance_rotation_ratio)
    /// / (w_r + w_p + w_t): 1 at the initial design where its indices are
    /// finite at every grid point (the scales' sources say "all points"),
    /// more where it is singular somewhere
    pub objective: f64,
    /// the statistic of sigma_r over all grid points, rad per unit (capped
    /// at SIGMA_CAP scales where infinite)
    pub sigma_r: f64,
    /// the statistic of sigma_p over all grid points
    pub sigma_p: f64,
    /// sigma_r / its scale
    pub sigma_r_ratio: f64,
    /// sigma_p / its scale
    pub sigma_p_ratio: f64,
    /// the `robustness` statistic of the first-order placement-tolerance
    /// rotation over all grid points, rad (null without the section)
    pub tolerance_rotation: Option<f64>,
    /// tolerance_rotation / its scale
    pub tolerance_rotation_ratio: Option<f64>,
    /// the constraint violation by term
    pub violation: Violation,
}

impl ObjectiveTerms {
    /// From an evaluation.
    pub fn new(e: &Evaluation) -> Self {
        ObjectiveTerms {
            cost: e.cost,
            objective: e.objective,
            sigma_r: e.task.sigma_r,
            sigma_p: e.task.sigma_p,
            sigma_r_ratio: e.sigma_r_ratio,
            sigma_p_ratio: e.sigma_p_ratio,
            tolerance_rotation: e.task.tolerance_rotation,
            tolerance_rotation_ratio: e.tolerance_ratio,
            violation: e.violation,
        }
    }
}

/// The `robustness` section's rotation at both designs.
#[derive(Debug, Clone, Serialize, serde::Deserialize, schemars::JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct RobustnessReport {
    /// the spec's section, defaults filled in
    pub settings: RobustnessSpec,
    /// at the optimum
    pub optimum: RobustnessCheck,
    /// at the initial design
    pub initial: RobustnessCheck,
}

/// The plots beside a report (relative paths).
#[derive(Debug, Clone, Serialize, serde::Deserialize, schemars::JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct PlotFiles {
    /// best cost per iteration of every start (SVG)
    pub convergence: String,
    /// top and side views of the optimum over the initial design (SVG)
    pub layout: String,
    /// sigma_r map at mid-height of the task box (PNG)
    pub sigma_r_map: String,
    /// sigma_p map at mid-height of the task box (PNG)
    pub sigma_p_map: String,
    /// sigma_p, sigma_r along the vertical line through the box centre (SVG)
    pub profile: String,
    /// the slice maps of the optimum (PNG): sigma_r, sigma_p, the tension
    /// margin and the smallest cable distance at the bottom, middle and top
    /// of the task box (the middle's sigma maps are `sigma_r_map` and
    /// `sigma_p_map`); empty in reports written before they were drawn
    #[serde(default)]
    pub maps: Vec<MapFile>,
}

/// One slice map beside a report.
#[derive(Debug, Clone, PartialEq, Serialize, serde::Deserialize, schemars::JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct MapFile {
    /// what is mapped: `sigma_r` (rad/unit), `sigma_p` (1),
    /// `tension_margin` (N) or `cable_distance` (design unit)
    pub quantity: String,
    /// `bottom`, `middle` or `top` of the task box
    pub height: String,
    /// the slice's height, design unit
    pub z: f64,
    /// the file (relative path)
    pub file: String,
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

/// The report of a job on `spec` (`text`: the spec file's bytes, for the
/// report's hash; `origin`: its path): both designs summarised over the task
/// grid (the `cspr workspace` summary), their constraints, the recheck, and
/// `feasible` (every constraint and a complete recheck that holds).
pub fn report_of(spec: &OptimiseSpec, text: &str, origin: &str, job: &Job) -> OptimiseReport {
    let mut report = assemble(spec, text, origin, job, job.recheck.clone());
    report.interrupted = job.interrupted;
    report.elapsed_s = job.started.elapsed().as_secs_f64();
    report
}

/// [`report_of`] with the recheck given (the tests swap it).
fn assemble(spec: &OptimiseSpec, text: &str, origin: &str, job: &Job, clarabel: ClarabelCheck) -> OptimiseReport {
    let (objective, settings, outcome) = (&job.objective, &job.settings, &job.outcome);
    let (design, initial) = (&job.design, &job.initial);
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
    let converged = settling(&outcome.starts[outcome.best_start], settings.tolerance).settled;
    let mut report = OptimiseReport {
        schema_version: SCHEMA_VERSION,
        tool: ToolInfo::this(),
        name: spec.name.clone(),
        unit: spec.unit,
        spec: SpecInfo::of(origin, text),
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
            margin_backoff_n: Some(MARGIN_BACKOFF_N),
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
        build: Some(crate::workspace::build::build_sheet(design, grid, req)),
        accuracy: spec
            .accuracy
            .as_ref()
            .and_then(|a| a.validate(origin).ok())
            .map(|a| crate::workspace::accuracy::accuracy_budget(design, grid, &a)),
        failures: Vec::new(),
        hints: job.hints.clone(),
    };
    let evidence = crate::report::failures::Evidence {
        unit: report.unit,
        metrics: &report.metrics,
        constraints: &report.constraints,
        clarabel_check: &report.clarabel_check,
        robustness_worst_at: report.robustness.as_ref().and_then(|r| r.optimum.worst_at),
    };
    report.failures = crate::report::failures::failures_of(&evidence, design, req, objective.installation());
    report
}

#[cfg(test)]
mod tests {
    use std::sync::atomic::AtomicBool;

    use super::*;
    use crate::optimise::job::{clarabel_check, parse_spec};
    use crate::optimise::optimise;
    use crate::optimise::solvers::SolverSettings;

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
        let job = Job {
            name: spec.name.clone(),
            objective,
            settings,
            outcome,
            recheck: real.clone(),
            interrupted: false,
            started: std::time::Instant::now(),
            design,
            initial,
            hints: Vec::new(),
        };
        let report = |check: ClarabelCheck| assemble(&spec, text, "p.json", &job, check);
        let r = report(real.clone());
        assert!(r.constraints.all_hold(), "the fixture meets every constraint");
        assert!(r.feasible);
        assert!(report_of(&spec, text, "p.json", &job).feasible, "the job's own recheck");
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
