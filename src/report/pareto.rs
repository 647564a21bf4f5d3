//! The output of `cspr pareto`: the sigma_r / sigma_p front of an
//! optimisation spec. `front` (ordered by sigma_p), each entry's
//! `parameters`, `metrics` and `design` are a fixed interface; `metrics`
//! has the keys and meaning of the optimise report's (and `cspr
//! workspace`'s).

use serde::Serialize;

use crate::explore::pareto::{Front, FrontPoint};
use crate::optimise::objective::{Objective, Scales};
use crate::optimise::solvers::SolverSettings;
use crate::report::optimise::{design_spec, metrics, NamedValues, SpecInfo, ToolInfo};
use crate::report::{WorkspaceMetrics, WorkspaceUnits};
use crate::spec::optimise::{OptimiseSpec, ParetoSpec};
use crate::spec::{DesignSpec, Unit};
use crate::workspace::evaluator::Statistic;

/// One design of the front (or the weighted optimum, or the initial design).
#[derive(Debug, Clone, Serialize, serde::Deserialize, schemars::JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct FrontEntry {
    /// every family parameter, name -> value
    pub parameters: NamedValues,
    /// the objective's statistic of sigma_p over all task grid points
    /// (dimensionless): the front's abscissa
    pub sigma_p: f64,
    /// the statistic of sigma_r over all task grid points, rad per unit: the
    /// front's ordinate
    pub sigma_r: f64,
    /// sigma_p / its value at the initial design
    pub sigma_p_ratio: f64,
    /// sigma_r / its value at the initial design
    pub sigma_r_ratio: f64,
    /// the bound on sigma_p_ratio this point was optimised under (null: an
    /// end, or not a front point)
    pub bound: Option<f64>,
    /// the `robustness` statistic of the first-order placement-tolerance
    /// rotation over all task grid points, rad (null without the section)
    pub tolerance_rotation: Option<f64>,
    /// the smallest tension margin over the non-singular task grid points,
    /// N (the third axis with `pareto.third_axis`; null when every point is
    /// singular)
    pub min_tension_margin: Option<f64>,
    /// the raised margin bound of the lowest level that found this design,
    /// N (null: the spec's own `constraints.min_tension_margin`, or the
    /// largest-margin search alone)
    pub margin_floor: Option<f64>,
    /// the design of the largest-margin search (the third axis's end; also
    /// when a level found the same design)
    pub largest_margin: bool,
    /// every constraint holds
    pub feasible: bool,
    /// the workspace summary over the task grid (`cspr workspace` on `design`
    /// reproduces it)
    pub metrics: WorkspaceMetrics,
    /// the design as a plain design spec
    pub design: DesignSpec,
}

/// `cspr pareto`'s report.
#[derive(Debug, Clone, Serialize, serde::Deserialize, schemars::JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct ParetoReport {
    /// the program that wrote it
    pub tool: ToolInfo,
    /// the spec's name
    pub name: String,
    /// length unit
    pub unit: Unit,
    /// the spec it was made from
    pub spec: SpecInfo,
    /// the seed of every search
    pub seed: u64,
    /// the search settings of every point
    pub solver: SolverSettings,
    /// the statistic of both indices over the task grid
    pub statistic: Statistic,
    /// the scales (the initial design's statistics) of the ratios
    pub scales: Scales,
    /// the points asked for (ends included)
    pub points: usize,
    /// the non-dominated designs, by increasing sigma_p
    pub front: Vec<FrontEntry>,
    /// index in `front` of the knee (the point farthest from the chord
    /// between the ends, both axes scaled to the front's extent)
    pub knee: usize,
    /// optimised points left out as dominated, duplicate or infeasible
    pub dropped: usize,
    /// the spec's weighted optimum (`cspr optimise`)
    pub weighted: FrontEntry,
    /// the initial design
    pub initial: FrontEntry,
    /// the third axis (null without the spec's `pareto` section)
    pub third_axis: Option<ThirdAxisReport>,
    /// a search was interrupted: the front may be incomplete
    pub interrupted: bool,
    /// objective evaluations of every search
    pub evaluations: u64,
    /// wall-clock time, s (timing: differs between runs)
    pub elapsed_s: f64,
    /// units of the reported quantities
    pub units: WorkspaceUnits,
}

/// The third axis of a front.
#[derive(Debug, Clone, Serialize, serde::Deserialize, schemars::JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct ThirdAxisReport {
    /// the spec's `pareto` section, defaults filled in
    pub settings: ParetoSpec,
    /// the raised margin bounds of the levels above the spec's own that found
    /// feasible designs, N
    pub margin_floors: Vec<f64>,
    /// the largest smallest tension margin found, N: the largest-margin
    /// search's (or, should it end infeasible, the widest feasible design
    /// found before it); null when it does not exceed the first level's
    /// margins
    pub largest_margin: Option<f64>,
}

impl ParetoReport {
    /// The report of a front of `spec` (`text`: the spec file's bytes, for
    /// the hash); metrics are computed here, per design, over the task grid.
    pub fn new(
        spec: &OptimiseSpec,
        text: &str,
        origin: &str,
        objective: &Objective,
        front: &Front,
        points: usize,
        elapsed_s: f64,
    ) -> Result<Self, String> {
        let family = objective.family();
        let entry = |full: &[f64],
                     e: &crate::optimise::objective::Evaluation,
                     bound: Option<f64>,
                     floor: Option<f64>,
                     largest_margin: bool| {
            let d = objective
                .design(full, &spec.name)
                .map_err(|e| format!("internal error: a front design is not valid: {e}"))?;
            Ok::<_, String>(FrontEntry {
                parameters: NamedValues(
                    family
                        .parameters()
                        .iter()
                        .zip(full)
                        .map(|(p, &x)| (p.name.clone(), x))
                        .collect(),
                ),
                sigma_p: e.task.sigma_p,
                sigma_r: e.task.sigma_r,
                sigma_p_ratio: e.sigma_p_ratio,
                sigma_r_ratio: e.sigma_r_ratio,
                bound,
                tolerance_rotation: e.task.tolerance_rotation,
                min_tension_margin: (e.task.min_margin.is_finite()).then_some(e.task.min_margin),
                margin_floor: floor,
                largest_margin,
                feasible: e.feasible,
                metrics: metrics(&d, objective.requirement(), objective.grid(), objective.body()),
                design: design_spec(spec, &d),
            })
        };
        let point = |q: &FrontPoint| entry(&q.parameters, &q.evaluation, q.bound, q.margin_floor, q.largest_margin);
        Ok(ParetoReport {
            tool: ToolInfo::this(),
            name: spec.name.clone(),
            unit: spec.unit,
            spec: SpecInfo::of(origin, text),
            seed: spec.optimiser.seed,
            solver: SolverSettings::of(spec),
            statistic: objective.statistic(),
            scales: objective.scales(),
            points,
            front: front.points.iter().map(point).collect::<Result<_, _>>()?,
            knee: front.knee,
            dropped: front.dropped,
            weighted: point(&front.weighted)?,
            initial: entry(&family.initial(), &front.initial, None, None, false)?,
            third_axis: spec.pareto.clone().map(|settings| ThirdAxisReport {
                settings,
                margin_floors: front.margin_floors.clone(),
                largest_margin: front.largest_margin,
            }),
            interrupted: front.interrupted,
            evaluations: front.evaluations,
            elapsed_s,
            units: WorkspaceUnits::for_unit(spec.unit),
        })
    }
}
