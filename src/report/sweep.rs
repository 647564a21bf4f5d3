//! The output of `cspr sweep`: the objective J, both indices, the margins,
//! the clearances and feasibility of every design of a 1-D or 2-D sweep of
//! family parameters ([`crate::explore::sweep`]).

use serde::Serialize;

use super::optimise::{NamedValues, SpecInfo};
use super::Header;
use crate::design::Design;
use crate::explore::sweep::{Axis, SweepPoint, SweepResult};
use crate::optimise::objective::{Objective, Scales};
use crate::spec::optimise::{ConstraintsSpec, OptimiseSpec, TensionSolverSpec};
use crate::workspace::evaluator::Statistic;

/// Units of a sweep report.
#[derive(Debug, Clone, PartialEq, Serialize, serde::Deserialize, schemars::JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct SweepUnits {
    /// the swept values: each axis states its own (`axes[k].unit`)
    pub parameters: crate::report::Text,
    /// J and the ratios
    pub objective: crate::report::Text,
    /// sigma_r statistics
    pub sigma_r: String,
    /// sigma_p statistics
    pub sigma_p: crate::report::Text,
    /// tension margins
    pub tension_margin: crate::report::Text,
    /// min_det_m_sup and min_pi_a_ratio
    pub clearance: crate::report::Text,
    /// installation_excess and min_cable_distance
    pub length: String,
}

impl SweepUnits {
    fn of(design: &Design) -> Self {
        let u = design.unit();
        SweepUnits {
            parameters: "per axis (axes[k].unit): the design unit for lengths, deg for angles".into(),
            objective: "1 (dimensionless, 1 at the initial design)".into(),
            sigma_r: format!("rad/{u}"),
            sigma_p: "1 (unit/unit, dimensionless)".into(),
            tension_margin: "N".into(),
            clearance: "1 (dimensionless, 0 to 1)".into(),
            length: u.symbol().to_string(),
        }
    }
}

/// One swept parameter.
#[derive(Debug, Clone, Serialize, serde::Deserialize, schemars::JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct SweepAxis {
    /// the parameter's name (its JSON path inside the spec's family)
    pub name: String,
    /// the unit of its values
    pub unit: String,
    /// free in the spec (searched by `cspr optimise`), else fixed
    pub free: bool,
    /// [min, max] in the spec when free (null when fixed)
    pub bounds: Option<[f64; 2]>,
    /// its value at the initial design
    pub initial: f64,
    /// the values swept, evenly spaced, ends included
    pub values: Vec<f64>,
}

impl From<&Axis> for SweepAxis {
    fn from(a: &Axis) -> Self {
        SweepAxis {
            name: a.name.clone(),
            unit: a.unit.clone(),
            free: a.bounds.is_some(),
            bounds: a.bounds.map(|(lo, hi)| [lo, hi]),
            initial: a.initial,
            values: a.values.clone(),
        }
    }
}

/// One design of the sweep.
#[derive(Debug, Clone, Serialize, serde::Deserialize, schemars::JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct SweepPointReport {
    /// the swept parameters' values (every other parameter is at its
    /// initial value, `initial_parameters`)
    pub parameters: NamedValues,
    /// J = (w_r sigma_r_ratio + w_p sigma_p_ratio + w_t tolerance_rotation
    /// / scales.tolerance_rotation) / (w_r + w_p + w_t), w_t the
    /// `robustness` weight (0 without the section)
    pub objective: f64,
    /// the statistic of sigma_r over all task grid points (each capped at
    /// SIGMA_CAP x its scale, reached only at singular points), rad/unit
    pub sigma_r: f64,
    /// the statistic of sigma_p over all task grid points (capped likewise)
    pub sigma_p: f64,
    /// sigma_r / scales.sigma_r
    pub sigma_r_ratio: f64,
    /// sigma_p / scales.sigma_p
    pub sigma_p_ratio: f64,
    /// the `robustness` statistic of the first-order placement-tolerance
    /// rotation over all task grid points, rad (null without the section)
    pub tolerance_rotation: Option<f64>,
    /// smallest tension margin over the non-singular grid points, N (null
    /// when every point is singular)
    pub min_tension_margin: Option<f64>,
    /// smallest |det M_sup| over the grid (clearance from plane Pi)
    pub min_det_m_sup: f64,
    /// smallest |pi_A| / (|d_12||d_34||d_56|) over the grid (clearance from
    /// quadric Sigma)
    pub min_pi_a_ratio: f64,
    /// smallest distance between the axes of two cables over the grid,
    /// design unit
    pub min_cable_distance: f64,
    /// the cable pairs (1-based) that cross somewhere in the task box (the
    /// exact check)
    pub crossing_cables: Vec<[usize; 2]>,
    /// singular grid points (either kind)
    pub singular: usize,
    /// grid points in the static equilibrium workspace
    pub in_sew: usize,
    /// how far the farthest exit point is outside the installation space,
    /// design unit (negative inside; null without one)
    pub installation_excess: Option<f64>,
    /// every constraint holds (as `cspr optimise` judges it during the
    /// search, with the spec's tension solver)
    pub feasible: bool,
    /// the constraints that fail: `non_singular`, `min_det_m_sup`,
    /// `min_pi_a_ratio`, `min_tension_margin`, `installation_space`,
    /// `robustness`, `cable_distance`, `cable_crossings`
    pub failing: Vec<crate::report::Text>,
    /// the swept parameters whose value lies outside their spec bounds
    /// (`cspr optimise` would not go there; not counted as infeasible)
    pub outside_bounds: Vec<String>,
}

impl SweepPointReport {
    /// From a sweep point and its axes.
    pub fn new(axes: &[Axis], p: &SweepPoint) -> Self {
        let e = &p.evaluation;
        let t = &e.task;
        SweepPointReport {
            parameters: NamedValues(
                axes.iter()
                    .map(|a| a.name.clone())
                    .zip(p.values.iter().copied())
                    .collect(),
            ),
            objective: e.objective,
            sigma_r: t.sigma_r,
            sigma_p: t.sigma_p,
            sigma_r_ratio: e.sigma_r_ratio,
            sigma_p_ratio: e.sigma_p_ratio,
            tolerance_rotation: e.task.tolerance_rotation,
            min_tension_margin: (t.points > t.singular && t.min_margin.is_finite()).then_some(t.min_margin),
            min_det_m_sup: t.min_det_m_sup,
            min_pi_a_ratio: t.min_pi_a_ratio,
            min_cable_distance: t.min_cable_distance,
            crossing_cables: crate::workspace::interference::pairs_of(t.crossings)
                .iter()
                .map(|&(i, j)| [i + 1, j + 1])
                .collect(),
            singular: t.singular,
            in_sew: t.in_sew,
            installation_excess: e.installation_excess,
            feasible: e.feasible,
            failing: p.failing().into_iter().map(Into::into).collect(),
            outside_bounds: p.outside_bounds.clone(),
        }
    }
}

/// The feasible design with the smallest J.
#[derive(Debug, Clone, Serialize, serde::Deserialize, schemars::JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct SweepBest {
    /// its index in `points`
    pub index: usize,
    /// its swept values
    pub parameters: NamedValues,
    /// its J
    pub objective: f64,
}

/// `cspr sweep`'s report.
#[derive(Debug, Clone, Serialize, serde::Deserialize, schemars::JsonSchema)]
pub struct SweepReport {
    /// Design (the spec's name), unit, format version and units.
    #[serde(flatten)]
    pub header: Header<SweepUnits>,
    /// the optimisation spec swept
    pub spec: SpecInfo,
    /// `"symmetric"` or `"free"`
    pub family: String,
    /// the statistic of sigma_r and sigma_p over the task grid
    pub statistic: Statistic,
    /// the scales that make J dimensionless (the initial design's statistics)
    pub scales: Scales,
    /// how the margins are computed (the spec's `constraints.tension_solver`)
    pub tension_solver: TensionSolverSpec,
    /// the bounds every task grid point must meet (the spec's `constraints`)
    pub constraints: ConstraintsSpec,
    /// task grid points per design
    pub grid_points: usize,
    /// every family parameter at the initial design
    pub initial_parameters: NamedValues,
    /// every family parameter where the sweep holds the unswept ones: the
    /// initial design, or the optimum of `around_optimum`
    pub held_at: NamedValues,
    /// the optimise report whose optimum the other parameters are held at
    /// (`--around-optimum`; null: at the spec's init values)
    pub around_optimum: Option<SpecInfo>,
    /// the swept parameters: one (a line) or two (a map)
    pub axes: Vec<SweepAxis>,
    /// how `points` is ordered
    pub order: crate::report::Text,
    /// the initial design's values
    pub initial: SweepPointReport,
    /// every design swept
    pub points: Vec<SweepPointReport>,
    /// how many of them are feasible
    pub feasible_points: usize,
    /// the constraints that fail first (the first of a design's `failing`)
    /// at some swept design, each once, in the order of `failing`: the
    /// figures mark each infeasible design by its first failing constraint,
    /// one hatch (maps) or shade (lines) per constraint, and their legend
    /// names these, as `infeasible: <constraint>`
    pub first_failing: Vec<crate::report::Text>,
    /// the feasible design with the smallest J (null when none is)
    pub best: Option<SweepBest>,
}

/// The constraints that fail first at some design of `points`, each once,
/// in the order of [`crate::explore::sweep::failing`].
pub fn first_failing(points: &[SweepPointReport]) -> Vec<crate::report::Text> {
    let none = crate::optimise::constraints::Holds {
        non_singular: false,
        min_det_m_sup: false,
        min_pi_a_ratio: false,
        min_tension_margin: false,
        installation_space: false,
        robustness: false,
        cable_distance: false,
        cable_crossings: false,
        body_clearance: false,
    };
    crate::explore::sweep::failing(&none)
        .into_iter()
        .filter(|&name| points.iter().any(|p| p.failing.first().is_some_and(|f| f == name)))
        .map(Into::into)
        .collect()
}

impl SweepReport {
    /// The report of a sweep of `spec` (`text` its file's bytes, `origin` its
    /// path) by `objective`; `initial` is the initial design, named after the
    /// spec.
    pub fn new(
        spec: &OptimiseSpec,
        text: &str,
        origin: &str,
        objective: &Objective,
        initial: &Design,
        r: &SweepResult,
        around_optimum: Option<SpecInfo>,
    ) -> Self {
        let family = objective.family();
        let points: Vec<SweepPointReport> = r.points.iter().map(|p| SweepPointReport::new(&r.axes, p)).collect();
        let best = r.best().map(|i| SweepBest {
            index: i,
            parameters: points[i].parameters.clone(),
            objective: points[i].objective,
        });
        SweepReport {
            header: Header::with_units(initial, SweepUnits::of(initial)),
            spec: SpecInfo::of(origin, text),
            family: spec.family.kind().into(),
            statistic: objective.statistic(),
            scales: objective.scales(),
            tension_solver: spec.constraints.tension_solver,
            constraints: spec.constraints.clone(),
            grid_points: objective.grid().len(),
            initial_parameters: NamedValues(
                family
                    .parameters()
                    .iter()
                    .map(|p| (p.name.clone(), p.spec.init()))
                    .collect(),
            ),
            held_at: NamedValues(
                family
                    .parameters()
                    .iter()
                    .zip(&r.base)
                    .map(|(p, &v)| (p.name.clone(), v))
                    .collect(),
            ),
            around_optimum,
            axes: r.axes.iter().map(SweepAxis::from).collect(),
            order: if r.axes.len() == 1 {
                "points[i] has axes[0].values[i]".into()
            } else {
                "the first axis varies fastest: points[i] has axes[0].values[i % n0] and axes[1].values[i / n0], \
                 n0 = the length of axes[0].values"
                    .into()
            },
            initial: SweepPointReport::new(&r.axes, &r.initial),
            feasible_points: points.iter().filter(|p| p.feasible).count(),
            first_failing: first_failing(&points),
            points,
            best,
        }
    }
}
