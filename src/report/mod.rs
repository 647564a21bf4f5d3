//! JSON reports. Field names and units are part of the interface; a value
//! that is infinite at a singular pose is written as null, never NaN.

use nalgebra::Matrix3x6;
use serde::Serialize;

use crate::design::Design;
use crate::pose::{PoseResult, Singularity};
use crate::spec::Unit;

pub mod accuracy;
pub mod analyse;
pub mod compare;
pub mod direct;
pub mod errors;
pub mod failures;
pub mod finite;
pub mod optimise;
pub mod pareto;
pub mod sweep;
pub mod tolerance;
pub mod trajectory;

/// A fixed text of a report (a unit, a method's name): written from a
/// literal, read back owned.
pub type Text = std::borrow::Cow<'static, str>;

/// Report format version, bumped on any incompatible change.
pub const FORMAT_VERSION: u32 = 1;

/// What every report of a design begins with: the design's name, the unit
/// of its lengths, the format version and the unit of each quantity.
#[derive(Debug, Clone, PartialEq, Serialize, serde::Deserialize, schemars::JsonSchema)]
pub struct Header<U> {
    /// Design name.
    pub design: String,
    /// Length unit of every length in the report.
    pub unit: Unit,
    /// Report format version ([`FORMAT_VERSION`]).
    pub format_version: u32,
    /// The unit of each quantity, spelled out.
    pub units: U,
}

impl<U> Header<U> {
    /// The header of a report on `design` with units `units`.
    pub fn with_units(design: &Design, units: U) -> Self {
        Header {
            design: design.name().to_string(),
            unit: design.unit(),
            format_version: FORMAT_VERSION,
            units,
        }
    }
}

impl Header<Units> {
    /// The header of a per-pose report (analyse, profile, map).
    pub fn of(design: &Design) -> Self {
        Header::with_units(design, Units::for_unit(design.unit()))
    }
}

impl Header<WorkspaceUnits> {
    /// The header of a workspace report.
    pub fn of_workspace(design: &Design) -> Self {
        Header::with_units(design, WorkspaceUnits::for_unit(design.unit()))
    }
}

/// The output of `cspr analyse`.
#[derive(Debug, Clone, Serialize, serde::Deserialize, schemars::JsonSchema)]
pub struct AnalyseReport {
    /// Design, unit, format version and units.
    #[serde(flatten)]
    pub header: Header<Units>,
    /// One entry per requested position, in order.
    pub poses: Vec<PoseReport>,
}

/// Units of the reported quantities.
#[derive(Debug, Clone, Serialize, serde::Deserialize, schemars::JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct Units {
    /// positions and lengths
    pub length: String,
    /// J_p entries, sigma_p, spectral_p, inf_p
    pub position_sensitivity: crate::report::Text,
    /// J_r entries, sigma_r, spectral_r, inf_r
    pub rotation_sensitivity: String,
    /// det_m_sup
    pub det_m_sup: crate::report::Text,
    /// pi_a
    pub pi_a: String,
    /// pair_tensions, tensions
    pub tension: crate::report::Text,
}

impl Units {
    /// The units for a design unit.
    pub fn for_unit(u: Unit) -> Self {
        Units {
            length: u.symbol().to_string(),
            position_sensitivity: "1 (unit/unit, dimensionless)".into(),
            rotation_sensitivity: format!("rad/{u}"),
            det_m_sup: "1 (dimensionless)".into(),
            pi_a: format!("{u}^3"),
            tension: "N".into(),
        }
    }
}

/// The worst actuator-error patterns (sign vectors, s_1 = +1).
#[derive(Debug, Clone, Serialize, serde::Deserialize, schemars::JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct WorstErrors {
    /// maximises |J_p s|_2 (null when J_p is infinite)
    pub position: Option<[f64; 6]>,
    /// maximises |J_r s|_2 (null when J_r is infinite)
    pub rotation: Option<[f64; 6]>,
}

/// One pose of `cspr analyse`.
#[derive(Debug, Clone, Serialize, serde::Deserialize, schemars::JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct PoseReport {
    /// position of P
    pub position: [f64; 3],
    /// rho_1..rho_6
    pub lengths: [f64; 6],
    /// J = M^-T as six rows (x, y, z of J_p, then of J_r); a row is null
    /// where its block is infinite
    pub jacobian: [Option<[f64; 6]>; 6],
    /// |J_p|_(inf,2)
    pub sigma_p: Option<f64>,
    /// |J_r|_(inf,2)
    pub sigma_r: Option<f64>,
    /// |J_p,xy|_(inf,2)
    pub sigma_p_xy: Option<f64>,
    /// |J_p,z|_(inf,2)
    pub sigma_p_z: Option<f64>,
    /// |J_r,xy|_(inf,2)
    pub sigma_r_xy: Option<f64>,
    /// |J_r,z|_(inf,2)
    pub sigma_r_z: Option<f64>,
    /// |J_p|_2
    pub spectral_p: Option<f64>,
    /// |J_r|_2
    pub spectral_r: Option<f64>,
    /// |J_p|_inf
    pub inf_p: Option<f64>,
    /// |J_r|_inf
    pub inf_r: Option<f64>,
    /// det(M_sup)
    pub det_m_sup: f64,
    /// pi_A
    pub pi_a: f64,
    /// |pi_A| / (|d_12||d_34||d_56|): pi_A made dimensionless, 0 to 1
    pub pi_a_ratio: f64,
    /// min(|det M_sup|, pi_a_ratio): how far the pose is from either
    /// singularity, 0 to 1 (singular at or below the threshold 1e-6, about
    /// 1 / clearance the growth of the indices and tensions)
    pub clearance: f64,
    /// tau_tot of pairs (1,2), (3,4), (5,6)
    pub pair_tensions: Option<[f64; 3]>,
    /// tau_1..tau_6
    pub tensions: Option<[f64; 6]>,
    /// in the static equilibrium workspace
    pub in_sew: bool,
    /// the workspace engine's tension margin, N: with tension limits or a
    /// wrench set, the largest t with min + t <= tau <= max - t at every
    /// vertex; without, the smallest tension (null at a singular pose)
    pub tension_margin: Option<f64>,
    /// tension_margin >= 0 (null without tension limits or a wrench set, or
    /// at a singular pose)
    pub wrench_feasible: Option<bool>,
    /// null, "actuation" or "constraint"
    pub singularity: Option<Singularity>,
    /// worst actuator-error patterns
    pub worst_errors: WorstErrors,
    /// sensitivities to common-mode (per motor) and mismatch (per pair)
    /// errors when one motor drives both cables of a pair (null at a
    /// singular pose)
    pub coupled: Option<crate::pose::CoupledIndices>,
    /// the smallest distance between the axes of two of the six cables
    /// (all 15 pairs), design unit
    pub min_cable_distance: f64,
    /// the two cables at that distance, 1-based
    pub closest_cables: [usize; 2],
    /// the smallest clearance of a cable's axis from the platform body,
    /// design unit (0: a cable enters it; absent without a `platform_body`)
    #[serde(skip_serializing_if = "Option::is_none")]
    pub body_clearance: Option<f64>,
    /// that cable, 1-based
    #[serde(skip_serializing_if = "Option::is_none")]
    pub body_clearance_cable: Option<usize>,
}

fn rows(m: &Option<Matrix3x6<f64>>) -> [Option<[f64; 6]>; 3] {
    std::array::from_fn(|r| m.as_ref().map(|m| std::array::from_fn(|c| m[(r, c)])))
}

impl PoseReport {
    /// The report entry of an evaluated pose, with its tension margin under
    /// `req` (see [`crate::workspace::feasibility::closed_form_margin_from_jp`]).
    pub fn from_result(r: &PoseResult, req: &crate::task::Requirement, d_norm_product: f64) -> Self {
        let pi_a_ratio = (r.pi_a.abs() / d_norm_product).min(1.0);
        let margin = r
            .jacobian
            .j_p
            .as_ref()
            .filter(|_| !r.singular.any())
            .map(|jp| crate::workspace::feasibility::closed_form_margin_from_jp(jp, &req.wrench, &req.limits));
        let [p0, p1, p2] = rows(&r.jacobian.j_p);
        let [r0, r1, r2] = rows(&r.jacobian.j_r);
        let p = r.position_indices.as_ref();
        let q = r.rotation_indices.as_ref();
        PoseReport {
            position: r.position.into(),
            lengths: r.lengths,
            jacobian: [p0, p1, p2, r0, r1, r2],
            sigma_p: p.map(|x| x.sigma),
            sigma_r: q.map(|x| x.sigma),
            sigma_p_xy: p.map(|x| x.sigma_xy),
            sigma_p_z: p.map(|x| x.sigma_z),
            sigma_r_xy: q.map(|x| x.sigma_xy),
            sigma_r_z: q.map(|x| x.sigma_z),
            spectral_p: p.map(|x| x.spectral),
            spectral_r: q.map(|x| x.spectral),
            inf_p: p.map(|x| x.inf),
            inf_r: q.map(|x| x.inf),
            det_m_sup: r.det_m_sup,
            pi_a: r.pi_a,
            pi_a_ratio,
            clearance: r.det_m_sup.abs().min(pi_a_ratio),
            pair_tensions: r.pair_tensions,
            tensions: r.tensions,
            in_sew: r.in_sew,
            tension_margin: margin,
            wrench_feasible: margin.filter(|_| req.explicit).map(|t| t >= 0.0),
            singularity: r.singularity(),
            worst_errors: WorstErrors {
                position: p.map(|x| x.worst),
                rotation: q.map(|x| x.worst),
            },
            coupled: crate::pose::coupled_indices(&r.jacobian),
            min_cable_distance: r.cables.distance,
            closest_cables: [r.cables.cables.0 + 1, r.cables.cables.1 + 1],
            body_clearance: None,
            body_clearance_cable: None,
        }
    }
}

impl AnalyseReport {
    /// The report of a design at evaluated poses, with their margins under
    /// `req`.
    pub fn new(design: &Design, results: &[PoseResult], req: &crate::task::Requirement) -> Self {
        AnalyseReport {
            header: Header::of(design),
            poses: results
                .iter()
                .map(|r| PoseReport::from_result(r, req, design.d_norm_product()))
                .collect(),
        }
    }
}

/// [`to_json`] into a writer, byte for byte the same text, without holding
/// it in memory: for reports of up to 10^6 rows or 2000 x 2000 samples.
pub fn write_json<T: Serialize>(w: &mut dyn std::io::Write, report: &T) -> std::io::Result<()> {
    serde_json::to_writer_pretty(&mut *w, report)?;
    w.write_all(b"\n")
}

/// Serialise a report as pretty JSON with a trailing newline.
pub fn to_json<T: Serialize>(report: &T) -> String {
    let mut s = serde_json::to_string_pretty(report).expect("reports serialise");
    s.push('\n');
    s
}

impl PoseReport {
    /// Every number of the entry, for the "finite or null, never NaN" check
    /// that runs before a report is written.
    pub fn numbers(&self) -> impl Iterator<Item = f64> + '_ {
        let opt = [
            self.sigma_p,
            self.sigma_r,
            self.sigma_p_xy,
            self.sigma_p_z,
            self.sigma_r_xy,
            self.sigma_r_z,
            self.spectral_p,
            self.spectral_r,
            self.inf_p,
            self.inf_r,
        ];
        self.position
            .into_iter()
            .chain(self.lengths)
            .chain(self.jacobian.iter().flatten().flatten().copied())
            .chain(opt.into_iter().flatten())
            .chain([
                self.det_m_sup,
                self.pi_a,
                self.pi_a_ratio,
                self.clearance,
                self.min_cable_distance,
            ])
            .chain(self.pair_tensions.into_iter().flatten())
            .chain(self.tensions.into_iter().flatten())
            .chain(self.tension_margin)
            .chain(self.body_clearance)
            .chain(self.coupled.iter().flat_map(|c| {
                [
                    c.sigma_p_common,
                    c.sigma_p_mismatch,
                    c.sigma_r_common,
                    c.sigma_r_mismatch,
                ]
            }))
    }

    /// True when every number is finite (nulls stand for infinite values).
    pub fn is_finite(&self) -> bool {
        self.numbers().all(f64::is_finite)
    }
}

/// The output of `cspr workspace`.
#[derive(Debug, Clone, Serialize, serde::Deserialize, schemars::JsonSchema)]
pub struct WorkspaceReport {
    /// Design, unit, format version and units.
    #[serde(flatten)]
    pub header: Header<WorkspaceUnits>,
    /// The grid evaluated.
    pub grid: crate::workspace::grid::Grid,
    /// "closed-form" or "clarabel"
    pub tension_solver: crate::report::Text,
    /// Tension limits in force, N (max null: unbounded); null when none given.
    pub tension_limits: Option<LimitsReport>,
    /// The wrench set in force; null when none given (gravity alone).
    pub wrench_set: Option<WrenchReport>,
    /// What the grid holds: counts, volumes, index statistics, margins.
    #[serde(flatten)]
    pub metrics: WorkspaceMetrics,
    /// Coupled-actuation indices (one motor per pair: common-mode and
    /// mismatch errors) over the SEW points; null without `--coupled`.
    pub coupled: Option<crate::workspace::coupled::CoupledSummary>,
    /// What to build: per cable its points, length range and stroke over the
    /// grid, tension range over the grid and every load case; per pair its
    /// total's range.
    pub build: crate::workspace::build::BuildSheet,
    /// The spec's `accuracy` section over the grid: the actuator accuracy it
    /// needs, the platform errors of a given one (null without the section).
    pub accuracy: Option<crate::workspace::accuracy::AccuracyBudget>,
    /// Wall-clock time of the evaluation, s.
    pub elapsed_s: f64,
}

impl WorkspaceReport {
    /// The report of `summary` over `grid`; `given`: whether the spec had a
    /// `tension_limits` and a `wrench_set` section (echoed, null otherwise).
    pub fn new(
        design: &Design,
        grid: crate::workspace::grid::Grid,
        req: &crate::task::Requirement,
        given: (bool, bool),
        tension_solver: &'static str,
        summary: &crate::workspace::summary::Summary,
        elapsed_s: f64,
    ) -> Self {
        WorkspaceReport {
            header: Header::of_workspace(design),
            grid,
            tension_solver: tension_solver.into(),
            tension_limits: given.0.then(|| LimitsReport {
                min: req.limits.min,
                max: req.limits.max.is_finite().then_some(req.limits.max),
            }),
            wrench_set: given.1.then(|| WrenchReport {
                payload: req.wrench.payload,
                acceleration: req.wrench.acceleration,
                vertices: req.wrench.vertex_forces().len(),
            }),
            metrics: WorkspaceMetrics::new(design, &grid, summary, req.explicit),
            coupled: None,
            build: crate::workspace::build::build_sheet(design, &grid, req),
            accuracy: None,
            elapsed_s,
        }
    }
}

/// The summary of a design over a workspace grid, as `cspr workspace`
/// reports it (and the optimiser's `metrics`, with the same keys and meaning).
#[derive(Debug, Clone, PartialEq, Serialize, serde::Deserialize, schemars::JsonSchema)]
pub struct WorkspaceMetrics {
    /// Grid points.
    pub points: usize,
    /// Singular points by kind.
    pub singular: SingularCounts,
    /// Points in the static equilibrium workspace.
    pub in_sew: usize,
    /// in_sew / points.
    pub sew_fraction: f64,
    /// SEW volume inside the box by the trapezoidal rule over the grid,
    /// unit^3 (null for a grid with a single value on some axis).
    pub sew_volume: Option<f64>,
    /// Wrench-feasible points (margin >= 0); null without limits or wrench set.
    pub wrench_feasible: Option<usize>,
    /// Points whose margin the solver could not compute.
    pub unsolved: usize,
    /// sigma_p over in-SEW points.
    pub sigma_p: Option<crate::workspace::summary::Stats>,
    /// sigma_r over in-SEW points.
    pub sigma_r: Option<crate::workspace::summary::Stats>,
    /// Where sigma_p is largest among in-SEW points.
    pub worst_sigma_p: Option<crate::workspace::summary::Located>,
    /// Where sigma_r is largest among in-SEW points.
    pub worst_sigma_r: Option<crate::workspace::summary::Located>,
    /// Smallest pose margin over non-singular points, N (negative: some
    /// point is infeasible).
    pub min_tension_margin: Option<f64>,
    /// Where that margin occurs.
    pub min_tension_margin_at: Option<[f64; 3]>,
    /// Smallest |det M_sup| over all points (eq. 7a; the clearance from plane
    /// Pi, dimensionless, 0 to 1).
    pub min_det_m_sup: Option<f64>,
    /// Where that clearance occurs.
    pub min_det_m_sup_at: Option<[f64; 3]>,
    /// Smallest |pi_A| / (|d_12||d_34||d_56|) over all points (eq. 7b; the
    /// clearance from quadric Sigma, dimensionless, 0 to 1).
    pub min_pi_a_ratio: Option<f64>,
    /// Where that clearance occurs.
    pub min_pi_a_ratio_at: Option<[f64; 3]>,
    /// Smallest distance between the axes of two cables over all points,
    /// design unit (all 15 pairs; null when not computed).
    pub min_cable_distance: Option<f64>,
    /// Where that distance occurs.
    pub min_cable_distance_at: Option<[f64; 3]>,
    /// The two cables there, 1-based.
    pub min_cable_distance_cables: Option<[usize; 2]>,
    /// No two cables cross anywhere in the grid's box (the exact whole-box
    /// check, not the grid's points).
    pub interference_free: bool,
    /// The pairs of cables (1-based) that cross somewhere in the box.
    pub crossing_cables: Vec<[usize; 2]>,
    /// Smallest clearance of a cable's axis from the platform body over all
    /// points, design unit (0: a cable enters it; absent without a
    /// `platform_body`).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub min_body_clearance: Option<f64>,
    /// Where that clearance occurs.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub min_body_clearance_at: Option<[f64; 3]>,
    /// The cable there, 1-based.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub min_body_clearance_cable: Option<usize>,
}

impl WorkspaceMetrics {
    /// From a grid summary of `design`; `explicit`: the requirement has
    /// tension limits or a wrench set (so `wrench_feasible` is reported).
    /// The crossing pairs come from the exact check over the grid's box.
    pub fn new(
        design: &Design,
        grid: &crate::workspace::grid::Grid,
        s: &crate::workspace::summary::Summary,
        explicit: bool,
    ) -> Self {
        use crate::workspace::interference::{crossing_pairs, Region};
        let crossing: Vec<[usize; 2]> = crossing_pairs(design, &Region::cuboid(grid.min.into(), grid.max.into()))
            .iter()
            .map(|&(i, j)| [i + 1, j + 1])
            .collect();
        let closest = s.min_cable_distance.map(|m| {
            let c = crate::pose::interference::cable_clearance(design, &m.position.into()).cables;
            [c.0 + 1, c.1 + 1]
        });
        WorkspaceMetrics {
            points: s.points,
            singular: SingularCounts {
                actuation: s.actuation_singular,
                constraint: s.constraint_singular,
            },
            in_sew: s.in_sew,
            sew_fraction: s.in_sew as f64 / s.points as f64,
            sew_volume: grid.cell_volume().map(|v| v * s.sew_weight),
            wrench_feasible: explicit.then_some(s.feasible),
            unsolved: s.unsolved,
            sigma_p: s.sigma_p,
            sigma_r: s.sigma_r,
            worst_sigma_p: s.worst_sigma_p,
            worst_sigma_r: s.worst_sigma_r,
            min_tension_margin: s.min_margin.map(|m| m.value),
            min_tension_margin_at: s.min_margin.map(|m| m.position),
            min_det_m_sup: s.min_det_m_sup.map(|m| m.value),
            min_det_m_sup_at: s.min_det_m_sup.map(|m| m.position),
            min_pi_a_ratio: s.min_pi_a_ratio.map(|m| m.value),
            min_pi_a_ratio_at: s.min_pi_a_ratio.map(|m| m.position),
            min_cable_distance: s.min_cable_distance.map(|m| m.value),
            min_cable_distance_at: s.min_cable_distance.map(|m| m.position),
            min_cable_distance_cables: closest,
            interference_free: crossing.is_empty(),
            crossing_cables: crossing,
            min_body_clearance: None,
            min_body_clearance_at: None,
            min_body_clearance_cable: None,
        }
    }

    /// Fill the platform body's clearance over the grid's points.
    pub fn measure_body(
        &mut self,
        design: &Design,
        body: &crate::pose::body::PlatformBody,
        grid: &crate::workspace::grid::Grid,
    ) {
        let b = crate::workspace::body::body_metrics(design, body, grid, 0.0);
        self.min_body_clearance = Some(b.min);
        self.min_body_clearance_at = Some(b.at.into());
        self.min_body_clearance_cable = Some(b.cable + 1);
    }
}

/// Units of a workspace report.
#[derive(Debug, Clone, PartialEq, Serialize, serde::Deserialize, schemars::JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct WorkspaceUnits {
    /// positions
    pub length: String,
    /// sew_volume
    pub volume: String,
    /// sigma_p
    pub sigma_p: String,
    /// sigma_r
    pub sigma_r: String,
    /// margins, limits
    pub tension: String,
    /// payload
    pub payload: String,
    /// acceleration
    pub acceleration: String,
}

impl WorkspaceUnits {
    /// For a design unit.
    pub fn for_unit(u: Unit) -> Self {
        WorkspaceUnits {
            length: u.symbol().into(),
            volume: format!("{u}^3"),
            sigma_p: "1 (dimensionless)".into(),
            sigma_r: format!("rad/{u}"),
            tension: "N".into(),
            payload: "kg".into(),
            acceleration: "m/s^2".into(),
        }
    }
}

/// Tension limits as reported.
#[derive(Debug, Clone, Serialize, serde::Deserialize, schemars::JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct LimitsReport {
    /// N
    pub min: f64,
    /// N, null when unbounded
    pub max: Option<f64>,
}

/// Wrench set as reported.
#[derive(Debug, Clone, Serialize, serde::Deserialize, schemars::JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct WrenchReport {
    /// kg
    pub payload: [f64; 2],
    /// m/s^2
    pub acceleration: [f64; 3],
    /// number of distinct vertices
    pub vertices: usize,
}

/// Singular grid points by kind.
#[derive(Debug, Clone, PartialEq, Serialize, serde::Deserialize, schemars::JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct SingularCounts {
    /// on plane Pi
    pub actuation: usize,
    /// on quadric Sigma (and not on Pi)
    pub constraint: usize,
}

/// Per-point grid values as CSV (x fastest), units in the header; empty
/// fields where a value is infinite or undefined (singular points).
pub fn grid_csv(
    grid: &crate::workspace::grid::Grid,
    points: &[crate::kernel::PointResult],
    unit: Unit,
    with_margin: bool,
) -> String {
    use std::fmt::Write;
    let mut s = String::with_capacity(points.len() * 96);
    let _ = write!(
        s,
        "x_{unit},y_{unit},z_{unit},sigma_p,sigma_r_rad_per_{unit},singularity,in_sew,min_tension_N"
    );
    if with_margin {
        s.push_str(",margin_N,wrench_feasible");
    }
    s.push('\n');
    let num = |s: &mut String, v: f64| {
        if v.is_finite() {
            let _ = write!(s, ",{}", crate::spec::fmt_num(v));
        } else {
            s.push(',');
        }
    };
    for (i, r) in points.iter().enumerate() {
        let p = grid.point(i);
        let f = crate::spec::fmt_num;
        let _ = write!(s, "{},{},{}", f(p.x), f(p.y), f(p.z));
        num(&mut s, r.sigma_p);
        num(&mut s, r.sigma_r);
        let kind = match r.singular.kind() {
            Some(Singularity::Actuation) => "actuation",
            Some(Singularity::Constraint) => "constraint",
            None => "",
        };
        let regular = !r.singular.any();
        let _ = write!(s, ",{kind},{}", r.in_sew());
        num(&mut s, if regular { r.min_tension } else { f64::NAN });
        if with_margin {
            num(&mut s, if regular { r.margin } else { f64::NAN });
            let _ = write!(s, ",{}", r.wrench_feasible());
        }
        s.push('\n');
    }
    s
}

/// The output of `cspr profile`.
#[derive(Debug, Clone, Serialize, serde::Deserialize, schemars::JsonSchema)]
pub struct ProfileReport {
    /// Design, unit, format version and units.
    #[serde(flatten)]
    pub header: Header<Units>,
    /// The profile: samples and minima.
    #[serde(flatten)]
    pub profile: crate::workspace::profile::Profile,
}

impl ProfileReport {
    /// Wrap a profile.
    pub fn new(design: &Design, profile: crate::workspace::profile::Profile) -> Self {
        ProfileReport {
            header: Header::of(design),
            profile,
        }
    }
}

/// The output of `cspr map`: rows of values (y varying over rows, x within a
/// row), null where infinite or undefined.
#[derive(Debug, Clone, Serialize, serde::Deserialize, schemars::JsonSchema)]
pub struct MapReport {
    /// Design, unit, format version and units.
    #[serde(flatten)]
    pub header: Header<Units>,
    /// Height of the slice.
    pub z: f64,
    /// x samples.
    pub x: Vec<f64>,
    /// y samples.
    pub y: Vec<f64>,
    /// `sigma_p[iy][ix]`
    pub sigma_p: Vec<Vec<Option<f64>>>,
    /// `sigma_r[iy][ix]`, rad per unit
    pub sigma_r: Vec<Vec<Option<f64>>>,
    /// in the static equilibrium workspace
    pub in_sew: Vec<Vec<bool>>,
    /// wrench-feasible (null without limits or wrench set)
    pub wrench_feasible: Option<Vec<Vec<bool>>>,
    /// `tension_margin[iy][ix]`, N: the workspace engine's tension margin
    /// (with tension limits or a wrench set the wrench-feasibility margin,
    /// else the smallest tension; null at a singular pose), as
    /// `cspr analyse` reports it
    pub tension_margin: Vec<Vec<Option<f64>>>,
    /// `cable_distance[iy][ix]`: the smallest distance between the axes of
    /// two of the six cables, design unit
    pub cable_distance: Vec<Vec<Option<f64>>>,
    /// the cable pairs that cross somewhere on the slice, exactly (empty:
    /// none)
    pub crossings: Vec<SliceCrossingReport>,
}

/// Where two cables cross on a map's slice.
#[derive(Debug, Clone, Serialize, serde::Deserialize, schemars::JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct SliceCrossingReport {
    /// the pair, 1-based
    pub cables: [usize; 2],
    /// at every position of the slice
    pub everywhere: bool,
    /// the crossing locus: segments [[x0, y0], [x1, y1]] on the slice,
    /// design unit (empty when everywhere)
    pub segments: Vec<[[f64; 2]; 2]>,
}

impl MapReport {
    /// From a slice map.
    pub fn new(design: &Design, m: &crate::workspace::map::SliceMap, explicit: bool) -> Self {
        let rows = |v: &[f64]| -> Vec<Vec<Option<f64>>> {
            v.chunks(m.nx)
                .map(|r| r.iter().map(|&x| x.is_finite().then_some(x)).collect())
                .collect()
        };
        let flags = |v: Vec<bool>| -> Vec<Vec<bool>> { v.chunks(m.nx).map(<[bool]>::to_vec).collect() };
        MapReport {
            header: Header::of(design),
            z: m.z,
            x: (0..m.nx).map(|i| m.coord(0, i)).collect(),
            y: (0..m.ny).map(|i| m.coord(1, i)).collect(),
            sigma_p: rows(&m.sigma_p),
            sigma_r: rows(&m.sigma_r),
            in_sew: flags(m.in_sew()),
            wrench_feasible: explicit.then(|| flags(m.wrench_feasible())),
            tension_margin: rows(&m.margin),
            cable_distance: rows(&m.cable_distance),
            crossings: m
                .crossings
                .iter()
                .map(|c| SliceCrossingReport {
                    cables: [c.cables.0 + 1, c.cables.1 + 1],
                    everywhere: c.everywhere,
                    segments: c.segments.clone(),
                })
                .collect(),
        }
    }
}

#[cfg(test)]
mod tests {
    /// The streamed report (what every command writes) is the string
    /// report, byte for byte: nesting, nulls, escapes and numbers alike.
    #[test]
    fn write_json_writes_what_to_json_returns() {
        #[derive(serde::Serialize)]
        struct R {
            name: String,
            z: f64,
            rows: Vec<Vec<Option<f64>>>,
            flags: Vec<bool>,
            none: Option<u32>,
            empty: Vec<u8>,
        }
        let r = R {
            name: "a \"b\"\n\u{1} é 😀 \\".into(),
            z: -900.5,
            rows: vec![vec![Some(1.0), None, Some(1e-300), Some(0.1 + 0.2)], vec![]],
            flags: vec![true, false],
            none: None,
            empty: Vec::new(),
        };
        let mut out = Vec::new();
        super::write_json(&mut out, &r).unwrap();
        assert_eq!(String::from_utf8(out).unwrap(), super::to_json(&r));
    }
}
