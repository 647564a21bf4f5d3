//! The optimisation spec: a design spec whose exit and attachment points are
//! replaced by a parametric `family`, plus the objective, the constraints and
//! the optimiser settings (docs/guide/designing.md, "The optimisation spec").
//!
//! Like the design spec, parsing names the failing field; the semantic checks
//! ([`OptimiseSpec::validate`]) name the field and the value.

use std::fmt;

use schemars::JsonSchema;
use serde::de::{self, MapAccess, Visitor};
use serde::{Deserialize, Deserializer, Serialize, Serializer};

use nalgebra::Vector3;

use super::{
    brief, check_box, fmt_num, parse_json_with_sections, point3, read_text, BoxSpec, DesignSpec, GridSpec, SpecError,
    TensionLimitsSpec, Unit, WorkspaceSpec, WrenchSetSpec,
};
use crate::defaults::{
    MAX_OPTIMISER_ITERATIONS, MAX_OPTIMISER_PARTICLES, MAX_OPTIMISER_STARTS, MAX_TASK_GRID_POINTS, MIN_PAIR_RATIO,
    MIN_ROTATION_BOUND,
};
use crate::task::Requirement;
use crate::task::{Statistic, ToleranceMeasure};

/// One family parameter: a number (fixed) or `{"min", "max", "init"}` (free,
/// searched within [min, max] from init; init defaults to the middle).
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum ParamSpec {
    /// held at this value
    Fixed(f64),
    /// searched in [min, max], starting from init
    Free {
        /// lower bound
        min: f64,
        /// upper bound
        max: f64,
        /// starting value (min <= init <= max)
        init: f64,
    },
}

impl ParamSpec {
    /// The starting value (the fixed value, or init).
    pub fn init(&self) -> f64 {
        match *self {
            ParamSpec::Fixed(v) => v,
            ParamSpec::Free { init, .. } => init,
        }
    }

    /// The smallest value it can take.
    pub fn lowest(&self) -> f64 {
        match *self {
            ParamSpec::Fixed(v) => v,
            ParamSpec::Free { min, .. } => min,
        }
    }

    /// The largest value it can take.
    pub fn highest(&self) -> f64 {
        match *self {
            ParamSpec::Fixed(v) => v,
            ParamSpec::Free { max, .. } => max,
        }
    }

    /// True when free.
    pub fn is_free(&self) -> bool {
        matches!(self, ParamSpec::Free { .. })
    }
}

impl Serialize for ParamSpec {
    fn serialize<S: Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
        use serde::ser::SerializeMap;
        match *self {
            ParamSpec::Fixed(v) => s.serialize_f64(v),
            ParamSpec::Free { min, max, init } => {
                let mut m = s.serialize_map(Some(3))?;
                m.serialize_entry("min", &min)?;
                m.serialize_entry("max", &max)?;
                m.serialize_entry("init", &init)?;
                m.end()
            }
        }
    }
}

impl<'de> Deserialize<'de> for ParamSpec {
    fn deserialize<D: Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        struct V;
        const EXPECTED: &str = "a number (fixed) or {\"min\": .., \"max\": .., \"init\": ..} (free)";
        impl<'de> Visitor<'de> for V {
            type Value = ParamSpec;
            fn expecting(&self, f: &mut fmt::Formatter) -> fmt::Result {
                f.write_str(EXPECTED)
            }
            fn visit_f64<E: de::Error>(self, v: f64) -> Result<ParamSpec, E> {
                Ok(ParamSpec::Fixed(v))
            }
            fn visit_i64<E: de::Error>(self, v: i64) -> Result<ParamSpec, E> {
                Ok(ParamSpec::Fixed(v as f64))
            }
            fn visit_u64<E: de::Error>(self, v: u64) -> Result<ParamSpec, E> {
                Ok(ParamSpec::Fixed(v as f64))
            }
            fn visit_map<A: MapAccess<'de>>(self, mut map: A) -> Result<ParamSpec, A::Error> {
                let (mut min, mut max, mut init) = (None, None, None);
                while let Some(key) = map.next_key::<String>()? {
                    let slot = match key.as_str() {
                        "min" => &mut min,
                        "max" => &mut max,
                        "init" => &mut init,
                        other => return Err(de::Error::unknown_field(other, &["min", "max", "init"])),
                    };
                    if slot.is_some() {
                        return Err(de::Error::custom(format_args!("duplicate field `{key}`")));
                    }
                    *slot = Some(map.next_value::<f64>()?);
                }
                let min = min.ok_or_else(|| de::Error::missing_field("min"))?;
                let max = max.ok_or_else(|| de::Error::missing_field("max"))?;
                Ok(ParamSpec::Free {
                    min,
                    max,
                    init: init.unwrap_or(0.5 * (min + max)),
                })
            }
        }
        d.deserialize_any(V)
    }
}

impl JsonSchema for ParamSpec {
    fn schema_name() -> std::borrow::Cow<'static, str> {
        "Parameter".into()
    }
    fn json_schema(_: &mut schemars::SchemaGenerator) -> schemars::Schema {
        schemars::json_schema!({
            "description": "A family parameter: a number (held fixed) or {min, max, init} (searched in [min, max] from init; init defaults to the middle).",
            "oneOf": [
                {"type": "number"},
                {
                    "type": "object",
                    "properties": {
                        "min": {"type": "number", "description": "lower bound of the search, in the parameter's unit"},
                        "max": {"type": "number", "description": "upper bound of the search (> min)"},
                        "init": {"type": "number", "description": "where the first start begins (min <= init <= max; default the middle)"}
                    },
                    "required": ["min", "max"],
                    "additionalProperties": false
                }
            ]
        })
    }
}

/// The parametric layout of A_i and B_i.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, JsonSchema)]
#[serde(tag = "kind", rename_all = "lowercase")]
pub enum FamilySpec {
    /// three identical pairs at 120 deg on a circle, P at every segment's middle
    Symmetric(SymmetricFamilySpec),
    /// every pair placed on its own: asymmetric and non-midpoint layouts
    Free(FreeFamilySpec),
}

/// `"kind": "symmetric"`: vertex k of the A* triangle at angle
/// theta_k = frame_rotation + 120 k deg on the circle of radius frame_radius in
/// the plane z = frame_height; the pair's segment direction is
/// u_k = cos(segment_angle) t_k + sin(segment_angle) n_k (t_k tangential, n_k
/// radial), b_(2k+1) = +r u_k, b_(2k+2) = -r u_k, a_i = A*_k + b_i.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct SymmetricFamilySpec {
    /// R: circumradius of the triangle of A*_k = a_i - b_i, design unit (> 0)
    pub frame_radius: ParamSpec,
    /// z of that triangle's plane, design unit (default 0)
    #[serde(default = "zero_param")]
    pub frame_height: ParamSpec,
    /// angle of the first vertex from the x axis, counter-clockwise, deg (default 90)
    #[serde(default = "ninety_param")]
    pub frame_rotation: ParamSpec,
    /// r = |b_i|, design unit (> 0)
    pub platform_radius: ParamSpec,
    /// deg: 0 = segments tangential to the circle, 90 = radial (default 0)
    #[serde(default = "zero_param")]
    pub segment_angle: ParamSpec,
}

fn zero_param() -> ParamSpec {
    ParamSpec::Fixed(0.0)
}

fn ninety_param() -> ParamSpec {
    ParamSpec::Fixed(90.0)
}

fn yes() -> bool {
    true
}

/// `"kind": "free"`: three pairs, each placed on its own.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct FreeFamilySpec {
    /// P at the middle of every segment B_iB_j (default true); false: each
    /// pair needs an `offset`
    #[serde(default = "yes")]
    pub midpoint: bool,
    /// the pairs (1,2), (3,4), (5,6)
    pub pairs: Vec<PairSpec>,
}

/// One pair of the free family: b_i, b_j = offset +- half_length u with
/// u = (cos el cos az, cos el sin az, sin el), and a_i = anchor + b_i.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct PairSpec {
    /// A*_k = a_i - b_i: [x, y, z], design unit
    pub anchor: Vec<ParamSpec>,
    /// segment direction: azimuth from the x axis, counter-clockwise, deg
    pub azimuth: ParamSpec,
    /// segment direction: elevation above the xy plane, deg (default 0)
    #[serde(default = "zero_param")]
    pub elevation: ParamSpec,
    /// half the segment length |b_i - b_j| / 2, design unit (> 0)
    pub half_length: ParamSpec,
    /// the segment's middle relative to P: [x, y, z], design unit (only
    /// with `"midpoint": false`)
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub offset: Option<Vec<ParamSpec>>,
}

/// `"objective"`: what is minimised.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct ObjectiveSpec {
    /// `mean`, `p95` or `max` over all task grid points (default mean)
    #[serde(default = "default_statistic")]
    pub statistic: Statistic,
    /// weights of the two normalised terms (default 1 and 1)
    #[serde(default)]
    pub weights: WeightsSpec,
}

impl Default for ObjectiveSpec {
    fn default() -> Self {
        ObjectiveSpec {
            statistic: default_statistic(),
            weights: WeightsSpec::default(),
        }
    }
}

fn default_statistic() -> Statistic {
    Statistic::Mean
}

/// `"weights": {"sigma_r": 1.0, "sigma_p": 1.0}` (>= 0, not both 0).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct WeightsSpec {
    /// weight of the sigma_r term
    #[serde(default = "one")]
    pub sigma_r: f64,
    /// weight of the sigma_p term
    #[serde(default = "one")]
    pub sigma_p: f64,
}

impl Default for WeightsSpec {
    fn default() -> Self {
        WeightsSpec {
            sigma_r: 1.0,
            sigma_p: 1.0,
        }
    }
}

fn one() -> f64 {
    1.0
}

/// `"robustness"`: the platform rotation that fabrication errors cause at
/// the nominal cable lengths (the first-order tolerance model of
/// `cspr tolerance`), as a term of J, a constraint, or both.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct RobustnessSpec {
    /// E: every coordinate of every exit point a_i and attachment point b_i
    /// may be off by up to this, design unit (> 0, at most a tenth of the
    /// smallest segment half-length the family allows)
    pub placement_error: f64,
    /// per pose, over the placements: `worst-case` (the first-order worst
    /// rotation 2 E |J_r W|_(inf,2), W = diag(|e_i|_1); default) or `rms`
    /// (the first-order root mean square over uniform placements,
    /// E sqrt(2/3) |J_r|_F)
    #[serde(default = "default_measure")]
    pub rotation: ToleranceMeasure,
    /// over all task grid points: `mean`, `p95` or `max` (default max)
    #[serde(default = "max_statistic")]
    pub statistic: Statistic,
    /// weight of the term (its statistic over its value at the initial
    /// design) in J beside `objective.weights` (>= 0; default 0: a
    /// constraint only)
    #[serde(default)]
    pub weight: f64,
    /// the statistic must stay at or below this, rad (optional; 1e-9 to pi)
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub max_rotation: Option<f64>,
}

fn default_measure() -> ToleranceMeasure {
    ToleranceMeasure::WorstCase
}

fn max_statistic() -> Statistic {
    Statistic::Max
}

/// `"pareto"`: what `cspr pareto` adds to its two indices (`cspr optimise`
/// ignores it).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct ParetoSpec {
    /// the third axis: `min_tension_margin`, the smallest tension margin over
    /// the task grid (N), maximised
    pub third_axis: ThirdAxis,
    /// margin levels of the front, the spec's own bound included (2 to 10;
    /// default 3): each level is a sigma_r / sigma_p front with the margin
    /// bound raised, evenly between the two-index front's smallest margin and
    /// the largest the family reaches
    #[serde(default = "default_levels")]
    pub levels: usize,
}

fn default_levels() -> usize {
    3
}

/// A third axis of a Pareto front.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize, JsonSchema)]
#[serde(rename_all = "snake_case")]
pub enum ThirdAxis {
    /// the smallest tension margin over the task grid, N (larger is better)
    MinTensionMargin,
}

/// How tension margins are computed during the search.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize, JsonSchema)]
#[serde(rename_all = "kebab-case")]
pub enum TensionSolverSpec {
    /// the square system's closed form (fast default)
    ClosedForm,
    /// the linear programme solved by Clarabel (general, certifying, ~1000 times slower)
    Clarabel,
}

/// `"constraints"`: what every task grid point must satisfy.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct ConstraintsSpec {
    /// smallest tension margin, N (0 to 1e9; default 0): with tension limits
    /// or a wrench set the wrench-feasibility margin, else the smallest tension
    #[serde(default)]
    pub min_tension_margin: f64,
    /// smallest |det M_sup| (clearance from plane Pi, 0 to 1; default 1e-3)
    #[serde(default = "default_clearance")]
    pub min_det_m_sup: f64,
    /// smallest |pi_A| / (|d_12||d_34||d_56|) (clearance from quadric
    /// Sigma, 0 to 1; default 1e-3)
    #[serde(default = "default_clearance")]
    pub min_pi_a_ratio: f64,
    /// `closed-form` (default) or `clarabel` margins during the search (the
    /// final design is rechecked with Clarabel either way)
    #[serde(default = "default_tension_solver")]
    pub tension_solver: TensionSolverSpec,
    /// smallest distance between the axes of any two cables at every task
    /// grid point, design unit (>= 0; default `cable_diameter`)
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub min_cable_distance: Option<f64>,
    /// smallest clearance of every cable's axis from the `platform_body`
    /// at every task grid point, design unit (>= 0; default half the cable
    /// diameter; no cable may enter the body whatever the bound)
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub min_body_clearance: Option<f64>,
}

impl Default for ConstraintsSpec {
    fn default() -> Self {
        ConstraintsSpec {
            min_tension_margin: 0.0,
            min_det_m_sup: default_clearance(),
            min_pi_a_ratio: default_clearance(),
            tension_solver: default_tension_solver(),
            min_cable_distance: None,
            min_body_clearance: None,
        }
    }
}

fn default_clearance() -> f64 {
    crate::defaults::MIN_CLEARANCE
}

fn default_tension_solver() -> TensionSolverSpec {
    TensionSolverSpec::ClosedForm
}

/// The search method.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize, JsonSchema)]
#[serde(rename_all = "kebab-case")]
pub enum MethodSpec {
    /// Nelder-Mead simplex from each start (deterministic multi-start)
    NelderMead,
    /// particle swarm, one swarm per start, seeded
    ParticleSwarm,
}

/// `"optimiser"`: how the search runs.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct OptimiserSpec {
    /// `nelder-mead` (default) or `particle-swarm`
    #[serde(default = "default_method")]
    pub method: MethodSpec,
    /// independent starts: the init point, then a seeded Latin hypercube
    /// in the bounds (default 4)
    #[serde(default = "default_starts")]
    pub starts: usize,
    /// iterations per start (default 400)
    #[serde(default = "default_iterations")]
    pub max_iterations: usize,
    /// seed of every random choice (default 1); `--seed` overrides it
    #[serde(default = "default_seed")]
    pub seed: u64,
    /// particles per swarm (particle-swarm only; default max(20, 4 x free parameters))
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub particles: Option<usize>,
    /// a start ends when its objective improves by less than this (absolute;
    /// the objective is 1 at the initial design) (default 1e-9)
    #[serde(default = "default_tolerance")]
    pub tolerance: f64,
}

impl Default for OptimiserSpec {
    fn default() -> Self {
        OptimiserSpec {
            method: default_method(),
            starts: default_starts(),
            max_iterations: default_iterations(),
            seed: default_seed(),
            particles: None,
            tolerance: default_tolerance(),
        }
    }
}

fn default_method() -> MethodSpec {
    MethodSpec::NelderMead
}
fn default_starts() -> usize {
    4
}
fn default_iterations() -> usize {
    400
}
fn default_seed() -> u64 {
    1
}
fn default_tolerance() -> f64 {
    1e-9
}

/// An optimisation spec exactly as written in JSON.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct OptimiseSpec {
    /// Free-form name, copied into the report and its design.
    pub name: String,
    /// Length unit of every length in the spec and the report.
    pub unit: Unit,
    /// Platform mass in kg (> 0).
    pub mass: f64,
    /// Gravity in m/s^2 along -z (> 0); 9.81 when omitted.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub gravity: Option<f64>,
    /// The parametric layout searched.
    pub family: FamilySpec,
    /// The task workspace: a box and a grid over it (required).
    pub workspace: WorkspaceSpec,
    /// Per-cable tension limits in N (optional).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub tension_limits: Option<TensionLimitsSpec>,
    /// The wrenches the cables must be able to supply (optional).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub wrench_set: Option<WrenchSetSpec>,
    /// A box (the room) every exit point must stay inside (optional).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub installation_space: Option<BoxSpec>,
    /// Cable diameter, design unit (>= 0; 0 when omitted): the default of
    /// `constraints.min_cable_distance`.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub cable_diameter: Option<f64>,
    /// A convex body fixed to the platform (optional): no cable may enter it
    /// except at its own attachment point.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub platform_body: Option<crate::spec::PlatformBodySpec>,
    /// What is minimised (optional).
    #[serde(default)]
    pub objective: ObjectiveSpec,
    /// What every grid point must satisfy (optional).
    #[serde(default)]
    pub constraints: ConstraintsSpec,
    /// How the search runs (optional).
    #[serde(default)]
    pub optimiser: OptimiserSpec,
    /// Fabrication tolerance in the objective (optional).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub robustness: Option<RobustnessSpec>,
    /// A third axis for `cspr pareto` (optional).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub pareto: Option<ParetoSpec>,
    /// The accuracy asked of the platform over the task box (optional; as
    /// in a design spec): the report gives the actuator accuracy it needs.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub accuracy: Option<crate::spec::AccuracySpec>,
}

/// An optimisation spec checked by [`OptimiseSpec::validate`]: the values of
/// the sections it shares with a design spec, typed (the family, objective,
/// constraints and optimiser settings are read from the spec itself).
#[derive(Debug, Clone, PartialEq)]
pub struct CheckedOptimiseSpec {
    /// the task grid
    pub workspace: GridSpec,
    /// the `tension_limits` and `wrench_set` sections (no limits and
    /// gravity alone where they are omitted)
    pub requirement: Requirement,
    /// the installation space's (min, max) corners, design unit, if given
    pub installation_space: Option<(Vector3<f64>, Vector3<f64>)>,
    /// the cable diameter, design unit (0 when omitted)
    pub cable_diameter: f64,
    /// the smallest cable-cable distance at every task grid point, design
    /// unit (`constraints.min_cable_distance`, else the cable diameter)
    pub min_cable_distance: f64,
    /// the platform's body, if the spec has one
    pub platform_body: Option<crate::pose::body::PlatformBody>,
    /// the smallest cable-body clearance at every task grid point, design
    /// unit (`constraints.min_body_clearance`, else half the cable diameter)
    pub min_body_clearance: f64,
    /// the `accuracy` section, if given
    pub accuracy: Option<crate::task::Accuracy>,
}

/// The sections that must be JSON objects (serde's derived readers would
/// also take arrays of the fields in order).
const OBJECT_SECTIONS: &[&str] = &[
    "family",
    "workspace",
    "workspace.box",
    "tension_limits",
    "wrench_set",
    "installation_space",
    "objective",
    "objective.weights",
    "constraints",
    "optimiser",
    "robustness",
    "pareto",
    "accuracy",
];

impl OptimiseSpec {
    /// Read and parse an optimisation spec (see [`OptimiseSpec::validate`]
    /// for the semantic checks).
    pub fn from_file(path: &std::path::Path) -> Result<Self, SpecError> {
        let text = read_text(path)?;
        Self::from_json(&text, &path.display().to_string())
    }

    /// Parse from JSON text; `origin` names it in errors. A design spec (with
    /// exit and attachment points, no family) gets a message that says so.
    pub fn from_json(text: &str, origin: &str) -> Result<Self, SpecError> {
        if let Ok(value) = serde_json::from_str::<serde_json::Value>(text) {
            if value.get("schema_version").is_some() && value.get("design").is_some() {
                let spec = value.pointer("/spec/path").and_then(|p| p.as_str()).unwrap_or("?");
                return Err(SpecError::invalid(
                    origin,
                    "schema_version",
                    format!(
                        "this is a design report of cspr optimise, not an optimisation spec: it was made from {spec}; \
                         run cspr optimise on that spec (cspr analyse and cspr workspace read this report as it is)"
                    ),
                ));
            }
            if value.get("family").is_none() && value.get("exit_points").is_some() {
                return Err(SpecError::invalid(
                    origin,
                    "family",
                    "missing: this is a design spec (exit_points, attachment_points); an optimisation spec has a \
                     \"family\" section instead (docs/guide/designing.md, \"The optimisation spec\")",
                ));
            }
        }
        check_family(text, origin)?;
        parse_json_with_sections(text, origin, OBJECT_SECTIONS)
    }

    /// Gravity in m/s^2 (the default when omitted).
    pub fn gravity_or_default(&self) -> f64 {
        self.gravity.unwrap_or(crate::defaults::GRAVITY)
    }

    /// The plain design spec with these sections and the given points (what
    /// `cspr analyse` and `cspr workspace` read).
    pub fn design_spec(&self, exit_points: &[[f64; 3]; 6], attachment_points: &[[f64; 3]; 6]) -> DesignSpec {
        DesignSpec {
            name: self.name.clone(),
            unit: self.unit,
            exit_points: exit_points.iter().map(|p| p.to_vec()).collect(),
            attachment_points: attachment_points.iter().map(|p| p.to_vec()).collect(),
            mass: self.mass,
            gravity: Some(self.gravity_or_default()),
            workspace: Some(self.workspace.clone()),
            tension_limits: self.tension_limits.clone(),
            wrench_set: self.wrench_set.clone(),
            cable_diameter: self.cable_diameter,
            platform_body: self.platform_body.clone(),
            accuracy: self.accuracy.clone(),
        }
    }

    /// The semantic checks that need no geometry: the design spec's sections
    /// (name, mass, gravity, workspace, limits, wrench set), the task grid
    /// size, the installation space, the family's parameters (bounds, init,
    /// ranges, at least one free), the objective, the constraints and the
    /// optimiser settings. Every error names the field and the value. The
    /// sections it shares with a design spec come back typed.
    pub fn validate(&self, origin: &str) -> Result<CheckedOptimiseSpec, SpecError> {
        // the shared sections, through the design spec's own checks (the
        // points are placeholders of a valid shape)
        let placeholder = [[1.0, 0.0, 0.0]; 6];
        let shared = self.design_spec(&placeholder, &placeholder).validate(origin)?;
        let grid = shared
            .workspace
            .expect("an optimisation spec's workspace is required, so checked");
        let points: usize = grid.n.iter().product();
        if points > MAX_TASK_GRID_POINTS {
            return Err(SpecError::invalid(
                origin,
                "workspace.points_per_axis",
                format!(
                    "{:?} is {points} points; the optimiser evaluates the task grid thousands of times and takes \
                     at most {MAX_TASK_GRID_POINTS} (use a coarser grid, then check the optimum with cspr workspace \
                     on a fine one)",
                    self.workspace.points_per_axis
                ),
            ));
        }
        let installation_space = match &self.installation_space {
            Some(b) => {
                let min = point3(&b.min, "installation_space.min", origin)?;
                let max = point3(&b.max, "installation_space.max", origin)?;
                check_box(&min, &max, "installation_space", origin)?;
                Some((min, max))
            }
            None => None,
        };
        self.validate_family(origin)?;
        let w = &self.objective.weights;
        for (name, v) in [("sigma_r", w.sigma_r), ("sigma_p", w.sigma_p)] {
            if !(v.is_finite() && v >= 0.0) {
                return Err(SpecError::invalid(
                    origin,
                    format!("objective.weights.{name}"),
                    format!("{}: expected a finite weight >= 0", fmt_num(v)),
                ));
            }
        }
        if let Some(r) = &self.robustness {
            self.validate_robustness(r, origin)?;
        }
        if let Some(p) = &self.pareto {
            let most = crate::defaults::MAX_MARGIN_LEVELS;
            if !(2..=most).contains(&p.levels) {
                return Err(SpecError::invalid(
                    origin,
                    "pareto.levels",
                    format!("{}: expected 2 to {most} margin levels", p.levels),
                ));
            }
        }
        let robust_weight = self.robustness.as_ref().map_or(0.0, |r| r.weight);
        if w.sigma_r + w.sigma_p <= 0.0 && robust_weight <= 0.0 {
            return Err(SpecError::invalid(
                origin,
                "objective.weights",
                "both weights are 0: give sigma_r or sigma_p (or robustness.weight) a weight > 0",
            ));
        }
        let c = &self.constraints;
        // a margin above the largest tension limit a spec may give is no
        // constraint a cable can meet (and would overflow the penalty)
        let most = crate::defaults::TENSION.1;
        if !(c.min_tension_margin.is_finite() && (0.0..=most).contains(&c.min_tension_margin)) {
            return Err(SpecError::invalid(
                origin,
                "constraints.min_tension_margin",
                format!(
                    "{} N: expected a margin from 0 to {most:e} N",
                    fmt_num(c.min_tension_margin)
                ),
            ));
        }
        for (name, v) in [("min_det_m_sup", c.min_det_m_sup), ("min_pi_a_ratio", c.min_pi_a_ratio)] {
            if !(v.is_finite() && (0.0..1.0).contains(&v)) {
                return Err(SpecError::invalid(
                    origin,
                    format!("constraints.{name}"),
                    format!(
                        "{}: expected a clearance from 0 (none) to below 1 (dimensionless)",
                        fmt_num(v)
                    ),
                ));
            }
        }
        let min_cable_distance = match c.min_cable_distance {
            Some(d) => crate::spec::check_length(d, "constraints.min_cable_distance", origin)?,
            None => shared.cable_diameter,
        };
        let min_body_clearance = match c.min_body_clearance {
            Some(_) if shared.platform_body.is_none() => {
                return Err(SpecError::invalid(
                    origin,
                    "constraints.min_body_clearance",
                    "needs a \"platform_body\" to measure from",
                ))
            }
            Some(d) => crate::spec::check_length(d, "constraints.min_body_clearance", origin)?,
            None => 0.5 * shared.cable_diameter,
        };
        let o = &self.optimiser;
        let count = |v: usize, field: &str, max: usize| {
            if (1..=max).contains(&v) {
                Ok(())
            } else {
                Err(SpecError::invalid(
                    origin,
                    format!("optimiser.{field}"),
                    format!("{v}: expected 1 to {max}"),
                ))
            }
        };
        count(o.starts, "starts", MAX_OPTIMISER_STARTS)?;
        count(o.max_iterations, "max_iterations", MAX_OPTIMISER_ITERATIONS)?;
        if let Some(p) = o.particles {
            if o.method != MethodSpec::ParticleSwarm {
                return Err(SpecError::invalid(
                    origin,
                    "optimiser.particles",
                    "is only used by \"method\": \"particle-swarm\"",
                ));
            }
            if !(2..=MAX_OPTIMISER_PARTICLES).contains(&p) {
                return Err(SpecError::invalid(
                    origin,
                    "optimiser.particles",
                    format!("{p}: expected 2 to {MAX_OPTIMISER_PARTICLES}"),
                ));
            }
        }
        if !(o.tolerance.is_finite() && o.tolerance >= 0.0) {
            return Err(SpecError::invalid(
                origin,
                "optimiser.tolerance",
                format!("{}: expected a finite number >= 0", o.tolerance),
            ));
        }
        Ok(CheckedOptimiseSpec {
            workspace: grid,
            requirement: shared.requirement,
            installation_space,
            cable_diameter: shared.cable_diameter,
            min_cable_distance,
            platform_body: shared.platform_body,
            min_body_clearance,
            accuracy: shared.accuracy,
        })
    }

    fn validate_robustness(&self, r: &RobustnessSpec, origin: &str) -> Result<(), SpecError> {
        let u = self.unit;
        let e = r.placement_error;
        if !(e.is_finite() && e > 0.0) {
            return Err(SpecError::invalid(
                origin,
                "robustness.placement_error",
                format!("{} {u}: expected a placement error > 0", fmt_num(e)),
            ));
        }
        // the first-order model holds for errors small against the segments
        // (the platform's size): its relative error grows like E / size
        let smallest = self
            .family
            .parameters()
            .iter()
            .filter(|(n, _)| param_range(n).segment)
            .map(|(_, p)| p.lowest())
            .fold(f64::INFINITY, f64::min);
        let ratio = crate::defaults::MAX_ROBUST_PLACEMENT_RATIO;
        if smallest.is_finite() && e > ratio * smallest {
            return Err(SpecError::invalid(
                origin,
                "robustness.placement_error",
                format!(
                    "{} {u} is not small against the platform: the family allows segment half-lengths down to \
                     {} {u}, and the first-order tolerance model needs errors of at most {ratio} of that ({} {u})",
                    fmt_num(e),
                    fmt_num(smallest),
                    fmt_num(ratio * smallest)
                ),
            ));
        }
        if !(r.weight.is_finite() && r.weight >= 0.0) {
            return Err(SpecError::invalid(
                origin,
                "robustness.weight",
                format!("{}: expected a finite weight >= 0", fmt_num(r.weight)),
            ));
        }
        match r.max_rotation {
            Some(m) if !(m.is_finite() && (MIN_ROTATION_BOUND..=std::f64::consts::PI).contains(&m)) => {
                return Err(SpecError::invalid(
                    origin,
                    "robustness.max_rotation",
                    format!(
                        "{} rad: expected a rotation angle from {MIN_ROTATION_BOUND:e} to pi rad",
                        fmt_num(m)
                    ),
                ))
            }
            None if r.weight == 0.0 => {
                return Err(SpecError::invalid(
                    origin,
                    "robustness",
                    "has neither a weight > 0 nor a max_rotation, so it would change nothing: give \"weight\" (a term \
                     of the objective), \"max_rotation\" (rad, a constraint) or both",
                ))
            }
            _ => {}
        }
        Ok(())
    }

    fn validate_family(&self, origin: &str) -> Result<(), SpecError> {
        let params = self.family.parameters();
        if params.iter().all(|(_, p)| !p.is_free()) {
            return Err(SpecError::invalid(
                origin,
                "family",
                "every parameter is fixed: make at least one free with {\"min\": .., \"max\": .., \"init\": ..}",
            ));
        }
        for (name, p) in &params {
            check_param(p, &format!("family.{name}"), param_range(name), origin)?;
        }
        // a segment this short against the frame would make its pair
        // degenerate (its two cables coincide) somewhere in the bounds
        let frame = params
            .iter()
            .filter(|(n, _)| {
                let r = param_range(n);
                r.angle.is_none() && !r.segment
            })
            .map(|(_, p)| p.lowest().abs().max(p.highest().abs()))
            .fold(0.0, f64::max);
        for (name, p) in &params {
            if param_range(name).segment && p.lowest() < MIN_PAIR_RATIO * frame {
                return Err(SpecError::invalid(
                    origin,
                    format!("family.{name}"),
                    format!(
                        "{} {u}: a segment below {MIN_PAIR_RATIO:e} of the frame's size ({} {u}) makes its \
                         pair degenerate; expected a larger lowest value",
                        fmt_num(p.lowest()),
                        fmt_num(frame),
                        u = self.unit
                    ),
                ));
            }
        }
        if let FamilySpec::Free(f) = &self.family {
            if f.pairs.len() != 3 {
                return Err(SpecError::invalid(
                    origin,
                    "family.pairs",
                    format!("expected 3 pairs (cables (1,2), (3,4), (5,6)), found {}", f.pairs.len()),
                ));
            }
            for (k, pair) in f.pairs.iter().enumerate() {
                if pair.anchor.len() != 3 {
                    return Err(SpecError::invalid(
                        origin,
                        format!("family.pairs[{k}].anchor"),
                        format!("expected 3 coordinates [x, y, z], found {}", pair.anchor.len()),
                    ));
                }
                match (&pair.offset, f.midpoint) {
                    (Some(_), true) => {
                        return Err(SpecError::invalid(
                            origin,
                            format!("family.pairs[{k}].offset"),
                            "is only used with \"midpoint\": false (a midpoint pair has its segment's middle at P)",
                        ))
                    }
                    (None, false) => {
                        return Err(SpecError::invalid(
                            origin,
                            format!("family.pairs[{k}].offset"),
                            "missing: with \"midpoint\": false every pair needs the offset [x, y, z] of its \
                             segment's middle from P",
                        ))
                    }
                    (Some(o), false) if o.len() != 3 => {
                        return Err(SpecError::invalid(
                            origin,
                            format!("family.pairs[{k}].offset"),
                            format!("expected 3 coordinates [x, y, z], found {}", o.len()),
                        ))
                    }
                    _ => {}
                }
            }
        }
        Ok(())
    }
}

/// Parse the `family` section on its own, by its `kind`, so that an error
/// inside it names its full path (serde's tagged enums buffer the section
/// and lose it): `family.pairs[2].half_length: unknown field `inti``.
fn check_family(text: &str, origin: &str) -> Result<(), SpecError> {
    // Only the family is built as a JSON tree; the rest is skipped (without
    // serde_json's nesting limit), so that a value nested too deep elsewhere
    // does not hide the family's field paths.
    #[derive(Deserialize)]
    struct FamilyOnly {
        family: Option<serde_json::Value>,
    }
    if !text.trim_start().starts_with('{') {
        return Ok(()); // not an object: parse_json says why
    }
    let family = match serde_json::from_str::<FamilyOnly>(text) {
        Ok(FamilyOnly {
            family: Some(serde_json::Value::Object(family)),
        }) => family,
        Err(e)
            if e.to_string().starts_with("duplicate field `family`")
                && serde_json::from_str::<serde::de::IgnoredAny>(text).is_ok() =>
        {
            return Err(SpecError::invalid(
                origin,
                "family",
                "given twice: keep one (JSON readers differ on which one counts)",
            ));
        }
        // missing, not an object or not valid JSON: reported by the full parse
        _ => return Ok(()),
    };
    let family = &family;
    let fail = |field: String, message: String| Err(SpecError::invalid(origin, field, message));
    let kinds = "expected \"symmetric\" or \"free\"";
    let kind = match family.get("kind") {
        None => return fail("family.kind".into(), format!("missing: {kinds}")),
        Some(serde_json::Value::String(k)) => k.as_str(),
        Some(other) => return fail("family.kind".into(), format!("{}: {kinds}", brief(other))),
    };
    let mut body = family.clone();
    body.remove("kind");
    let inner = serde_json::Value::Object(body);
    let result = match kind {
        "symmetric" => serde_path_to_error::deserialize::<_, SymmetricFamilySpec>(&inner).map(|_| ()),
        "free" => serde_path_to_error::deserialize::<_, FreeFamilySpec>(&inner).map(|_| ()),
        other => {
            let other = brief(&serde_json::Value::String(other.to_string()));
            return fail("family.kind".into(), format!("unknown kind {other}: {kinds}"));
        }
    };
    result.or_else(|e| {
        let path = crate::spec::short_path(&e.path().to_string());
        let field = if path.is_empty() || path == "." {
            "family".to_string()
        } else {
            format!("family.{path}")
        };
        fail(field, e.into_inner().to_string())
    })
}

impl FamilySpec {
    /// Every parameter with its name (the JSON path inside `family`), in the
    /// order of the family's parameter vector.
    pub fn parameters(&self) -> Vec<(String, ParamSpec)> {
        match self {
            FamilySpec::Symmetric(s) => vec![
                ("frame_radius".into(), s.frame_radius),
                ("frame_height".into(), s.frame_height),
                ("frame_rotation".into(), s.frame_rotation),
                ("platform_radius".into(), s.platform_radius),
                ("segment_angle".into(), s.segment_angle),
            ],
            FamilySpec::Free(f) => {
                let mut out = Vec::new();
                for (k, p) in f.pairs.iter().enumerate() {
                    for (c, a) in p.anchor.iter().enumerate() {
                        out.push((format!("pairs[{k}].anchor[{c}]"), *a));
                    }
                    out.push((format!("pairs[{k}].azimuth"), p.azimuth));
                    out.push((format!("pairs[{k}].elevation"), p.elevation));
                    out.push((format!("pairs[{k}].half_length"), p.half_length));
                    if let Some(o) = &p.offset {
                        for (c, a) in o.iter().enumerate() {
                            out.push((format!("pairs[{k}].offset[{c}]"), *a));
                        }
                    }
                }
                out
            }
        }
    }

    /// `"symmetric"` or `"free"`.
    pub fn kind(&self) -> &'static str {
        match self {
            FamilySpec::Symmetric(_) => "symmetric",
            FamilySpec::Free(_) => "free",
        }
    }
}

/// What values a parameter may take, from its name.
#[derive(Debug, Clone, Copy)]
struct ParamRange {
    /// must be > 0 (a radius or half length)
    positive: bool,
    /// an angle, deg, within this magnitude
    angle: Option<f64>,
    /// a segment size (platform radius, half length): bounded below by the frame
    segment: bool,
}

fn param_range(name: &str) -> ParamRange {
    let positive = name.ends_with("radius") || name.ends_with("half_length");
    let angle = if name.ends_with("elevation") {
        Some(90.0)
    } else if name.ends_with("angle") || name.ends_with("rotation") || name.ends_with("azimuth") {
        Some(360.0)
    } else {
        None
    };
    ParamRange {
        positive,
        angle,
        segment: name == "platform_radius" || name.ends_with("half_length"),
    }
}

fn check_param(p: &ParamSpec, field: &str, range: ParamRange, origin: &str) -> Result<(), SpecError> {
    let bad = |f: String, m: String| Err(SpecError::invalid(origin, f, m));
    let values: Vec<(String, f64)> = match *p {
        ParamSpec::Fixed(v) => vec![(field.to_string(), v)],
        ParamSpec::Free { min, max, init } => {
            let all = [("min", min), ("max", max), ("init", init)];
            if let Some((k, v)) = all.iter().find(|(_, v)| !v.is_finite()) {
                return bad(
                    format!("{field}.{k}"),
                    format!("{}: expected a finite number", fmt_num(*v)),
                );
            }
            if min >= max {
                return bad(
                    field.to_string(),
                    format!(
                        "min = {} is not below max = {}: expected min < max (a fixed value is a plain number)",
                        fmt_num(min),
                        fmt_num(max)
                    ),
                );
            }
            if !(min..=max).contains(&init) {
                return bad(
                    format!("{field}.init"),
                    format!(
                        "{} is outside [min, max] = [{}, {}]",
                        fmt_num(init),
                        fmt_num(min),
                        fmt_num(max)
                    ),
                );
            }
            all.iter().map(|(k, v)| (format!("{field}.{k}"), *v)).collect()
        }
    };
    for (f, v) in values {
        if !v.is_finite() || v.abs() > crate::defaults::MAX_COORDINATE {
            return bad(
                f,
                format!(
                    "{}: expected a finite number of magnitude <= {:e}",
                    fmt_num(v),
                    crate::defaults::MAX_COORDINATE
                ),
            );
        }
        if range.positive && v <= 0.0 {
            return bad(f, format!("{}: expected a length > 0", fmt_num(v)));
        }
        if let Some(a) = range.angle {
            if v.abs() > a {
                return bad(f, format!("{} deg: expected an angle from -{a} to {a} deg", fmt_num(v)));
            }
        }
    }
    Ok(())
}
