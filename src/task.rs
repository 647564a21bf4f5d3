//! The task: what the robot must do at every pose of its workspace
//! (Section III-B), as plain validated values below the parser, the kernel
//! and the workspace (none of which it imports): the per-cable tension
//! limits and the set of wrenches the cables must supply, from the spec's
//! optional `tension_limits` and `wrench_set` sections (checked by
//! [`crate::spec::DesignSpec::validate`]; the static equilibrium workspace
//! when neither is given), and how the task's poses are judged together
//! (the statistic an index is reduced by, the tolerance measure). The
//! solvers that check a pose against it are in
//! [`crate::workspace::feasibility`].

use nalgebra::{Vector3, Vector6};
use serde::{Deserialize, Serialize};

/// How an index is reduced over the task grid.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize, schemars::JsonSchema)]
#[serde(rename_all = "lowercase")]
pub enum Statistic {
    /// arithmetic mean over the points
    Mean,
    /// 95th percentile, nearest rank (the ceil(0.95 n)-th smallest value)
    P95,
    /// maximum
    Max,
}

impl Statistic {
    /// The name used in specs and reports.
    pub fn name(self) -> &'static str {
        match self {
            Statistic::Mean => "mean",
            Statistic::P95 => "p95",
            Statistic::Max => "max",
        }
    }
}

/// The per-pose rotation of the tolerance model ([`crate::pose::tolerance`],
/// first order) under placement errors of every coordinate of every a_i and
/// b_i up to E.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize, schemars::JsonSchema)]
#[serde(rename_all = "kebab-case")]
pub enum ToleranceMeasure {
    /// the worst placement: 2 E |J_r W|_(inf,2), W = diag(|e_i|_1)
    WorstCase,
    /// the root mean square over uniform placements: E sqrt(2/3) |J_r|_F
    Rms,
}

impl ToleranceMeasure {
    /// The name used in specs and reports.
    pub fn name(self) -> &'static str {
        match self {
            ToleranceMeasure::WorstCase => "worst-case",
            ToleranceMeasure::Rms => "rms",
        }
    }

    /// The per-unit-E index of this measure from the kernel's pair
    /// (2 |J_r W|_(inf,2), sqrt(2/3) |J_r|_F).
    #[inline]
    pub fn pick(self, (worst, rms): (f64, f64)) -> f64 {
        match self {
            ToleranceMeasure::WorstCase => worst,
            ToleranceMeasure::Rms => rms,
        }
    }
}

/// Per-cable tension limits in N. Without limits: min 0, max +inf.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct TensionLimits {
    /// smallest allowed tension, N (>= 0)
    pub min: f64,
    /// largest allowed tension, N (> min; may be +inf)
    pub max: f64,
}

impl Default for TensionLimits {
    fn default() -> Self {
        TensionLimits {
            min: 0.0,
            max: f64::INFINITY,
        }
    }
}

/// The set of wrenches the cables must be able to supply. The platform's
/// centre of mass is at P, so every vertex has zero moment:
/// W = [(m + payload)(a + g z_hat); 0, 0, 0].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct WrenchSet {
    /// platform mass, kg
    pub mass: f64,
    /// gravity, m/s^2 along -z
    pub gravity: f64,
    /// extra mass carried, kg: [lowest, highest]
    pub payload: [f64; 2],
    /// bounds of the platform acceleration per axis, m/s^2: |a_k| <= bound
    pub acceleration: [f64; 3],
}

impl WrenchSet {
    /// Gravity alone (the static equilibrium workspace).
    pub fn gravity_only(mass: f64, gravity: f64) -> Self {
        WrenchSet {
            mass,
            gravity,
            payload: [0.0, 0.0],
            acceleration: [0.0; 3],
        }
    }

    /// The load cases at the vertices, with their forces f_k = (m +
    /// payload)(a + g z_hat), N: every payload endpoint times every sign
    /// pattern of the acceleration bounds (duplicate forces removed where a
    /// bound or the payload range is zero), in the order of
    /// [`WrenchSet::vertex_forces`].
    pub fn vertex_loads(&self) -> Vec<(Load, Vector3<f64>)> {
        let mut out: Vec<(Load, Vector3<f64>)> = Vec::with_capacity(16);
        for &dm in &self.payload {
            for sx in [-1.0, 1.0] {
                for sy in [-1.0, 1.0] {
                    for sz in [-1.0, 1.0] {
                        let acc = [
                            sx * self.acceleration[0],
                            sy * self.acceleration[1],
                            sz * self.acceleration[2],
                        ];
                        let a = Vector3::new(acc[0], acc[1], acc[2] + self.gravity);
                        let f = a * (self.mass + dm);
                        if !out.iter().any(|(_, g)| *g == f) {
                            out.push((
                                Load {
                                    payload: dm,
                                    // a zero bound is 0, not -0
                                    acceleration: acc.map(|x| x + 0.0),
                                },
                                f,
                            ));
                        }
                    }
                }
            }
        }
        out
    }

    /// The vertex forces f_k = (m + payload)(a + g z_hat), N (see
    /// [`WrenchSet::vertex_loads`]).
    pub fn vertex_forces(&self) -> Vec<Vector3<f64>> {
        self.vertex_loads().into_iter().map(|(_, f)| f).collect()
    }

    /// The vertex wrenches W_k = [f_k; 0], N and N·unit.
    pub fn vertex_wrenches(&self) -> Vec<Vector6<f64>> {
        self.vertex_forces()
            .into_iter()
            .map(|f| Vector6::new(f.x, f.y, f.z, 0.0, 0.0, 0.0))
            .collect()
    }
}

/// A load case of the wrench set: the payload carried and the platform's
/// acceleration (a vertex of the set; gravity comes on top).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize, schemars::JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct Load {
    /// payload beside the platform's own mass, kg
    pub payload: f64,
    /// platform acceleration, m/s^2 (x, y, z; gravity not included)
    pub acceleration: [f64; 3],
}

/// The accuracy asked of the platform (the spec's optional `accuracy`
/// section), checked: each given value > 0.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct Accuracy {
    /// the largest position error allowed, design unit
    pub position: Option<f64>,
    /// the largest rotation allowed, rad
    pub rotation: Option<f64>,
    /// the actuators' accuracy (largest error of any cable length), design
    /// unit: the platform errors it gives are reported
    pub actuator_error: Option<f64>,
}

/// The feasibility requirement at every pose.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Requirement {
    /// per-cable tension limits, N (default: min 0, no max)
    pub limits: TensionLimits,
    /// the wrenches to supply (default: gravity alone)
    pub wrench: WrenchSet,
    /// true when the spec gave tension limits or a wrench set, so the
    /// wrench-feasible workspace differs from the static one
    pub explicit: bool,
}

impl Requirement {
    /// Gravity alone and no limits, for a platform of `mass` kg under
    /// `gravity` m/s^2: feasibility is the static equilibrium workspace (all
    /// tensions > 0).
    pub fn static_equilibrium(mass: f64, gravity: f64) -> Self {
        Requirement {
            limits: TensionLimits::default(),
            wrench: WrenchSet::gravity_only(mass, gravity),
            explicit: false,
        }
    }

    /// The requirement of a spec's optional sections, checked: the limits
    /// (none: min 0, no max) and the wrench set (none: gravity alone on a
    /// platform of `mass` kg under `gravity` m/s^2).
    pub fn from_sections(mass: f64, gravity: f64, limits: Option<TensionLimits>, wrench: Option<WrenchSet>) -> Self {
        Requirement {
            limits: limits.unwrap_or_default(),
            wrench: wrench.unwrap_or(WrenchSet::gravity_only(mass, gravity)),
            explicit: limits.is_some() || wrench.is_some(),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::design::Vec3;
    use crate::fixtures::reference_design;

    #[test]
    fn vertex_counts() {
        let design = reference_design(Vec3::zeros());
        let set = WrenchSet {
            mass: design.mass(),
            gravity: design.gravity(),
            payload: [0.0, 2.0],
            acceleration: [2.0, 2.0, 3.0],
        };
        let forces = set.vertex_forces();
        assert_eq!(forces.len(), 16);
        for (i, a) in forces.iter().enumerate() {
            for b in &forces[i + 1..] {
                assert!((a - b).norm() > 1e-9, "duplicate vertex {a:?}");
            }
        }
        let g = WrenchSet::gravity_only(design.mass(), design.gravity());
        let forces = g.vertex_forces();
        assert_eq!(forces.len(), 1);
        assert_eq!(forces[0], Vector3::new(0.0, 0.0, design.weight()));
        assert_eq!(
            g.vertex_wrenches()[0],
            Vector6::new(0.0, 0.0, design.weight(), 0.0, 0.0, 0.0)
        );
    }
}
