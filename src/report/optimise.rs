//! The design report of `cspr optimise` (README, "The design report"): the
//! optimum as a plain design spec, its parameters, metrics and constraints
//! beside the initial design's, the objective's terms, the solver settings
//! and the trace of every start. Its JSON Schema is `schemas/optimise-report.schema.json`.

use serde::{Serialize, Serializer};

use crate::optimise::constraints::ConstraintsReport;
use crate::optimise::objective::{Evaluation, Scales, Violation};
use crate::optimise::solvers::{SolverSettings, StartRecord};
use crate::report::{WorkspaceMetrics, WorkspaceUnits};
use crate::spec::optimise::{RobustnessSpec, TensionSolverSpec, WeightsSpec};
use crate::spec::{DesignSpec, Unit};
use crate::workspace::evaluator::Statistic;
use crate::workspace::robustness::RobustnessCheck;

/// Version of the report format, bumped on any incompatible change.
pub const SCHEMA_VERSION: u32 = 1;

/// The report.
#[derive(Debug, Clone, Serialize, schemars::JsonSchema)]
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
    /// the best start ended because its cost settled (to `solver.tolerance`),
    /// not at `solver.max_iterations` or by an interrupt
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
}

/// The program that wrote a report.
#[derive(Debug, Clone, Serialize, schemars::JsonSchema)]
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
#[derive(Debug, Clone, Serialize, schemars::JsonSchema)]
pub struct SpecInfo {
    /// as given on the command line
    pub path: String,
    /// SHA-256 of the file's bytes, hex
    pub sha256: String,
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
#[derive(Debug, Clone, Serialize, schemars::JsonSchema)]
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
#[derive(Debug, Clone, Serialize, schemars::JsonSchema)]
pub struct ObjectiveReport {
    /// the statistic over all task grid points
    pub statistic: Statistic,
    /// the weights as given
    pub weights: WeightsSpec,
    /// the scales s_r, s_p that make the terms dimensionless
    pub scales: Scales,
    /// cost = objective + penalty_weight x violation
    pub penalty_weight: f64,
    /// how far inside every bound the penalty aims (relative)
    pub constraint_backoff: f64,
    /// at the initial design
    pub initial: ObjectiveTerms,
    /// at the optimum
    pub optimum: ObjectiveTerms,
}

/// The objective's terms at one design.
#[derive(Debug, Clone, Serialize, schemars::JsonSchema)]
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
#[derive(Debug, Clone, Serialize, schemars::JsonSchema)]
pub struct RobustnessReport {
    /// the spec's section, defaults filled in
    pub settings: RobustnessSpec,
    /// at the optimum
    pub optimum: RobustnessCheck,
    /// at the initial design
    pub initial: RobustnessCheck,
}

/// The optimum's tension margins by the Clarabel LP over the task grid.
#[derive(Debug, Clone, Serialize, schemars::JsonSchema)]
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

/// The plots beside a report (relative paths).
#[derive(Debug, Clone, Serialize, schemars::JsonSchema)]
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
}
