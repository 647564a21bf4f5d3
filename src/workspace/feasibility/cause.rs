//! What sets a pose's tension margin: the cable, the load case and the limit
//! (min or max) at which min + t <= tau_ik <= max - t is tightest, for the
//! message that explains an infeasible design ("cable 3 needs 62.1 N > max
//! 60 N at ... under payload 0.5 kg, acceleration (+0.5, +0.5, +1)").
//! Tensions are tau = J^T [f_k; 0] (eq. 2) at each load case's force.

use nalgebra::Vector6;
use serde::{Deserialize, Serialize};

use crate::design::{Design, Vec3};
use crate::pose::{statics, PoseGeometry};
use crate::task::{Load, Requirement};

/// Which limit binds.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize, schemars::JsonSchema)]
#[serde(rename_all = "lowercase")]
pub enum Limit {
    /// the tension is closest to (or below) the minimum
    Min,
    /// the tension is closest to (or above) the maximum
    Max,
}

/// The binding cable of a pose's margin.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct MarginCause {
    /// the cable, 0-based
    pub cable: usize,
    /// the load case
    pub load: Load,
    /// its tension there, N
    pub tension: f64,
    /// which limit binds
    pub limit: Limit,
    /// that limit's value, N (0 for the minimum without tension limits)
    pub bound: f64,
    /// the margin: tension - min, or max - tension, N
    pub margin: f64,
}

/// The binding cable, load and limit of the margin of `design` with P at
/// `p` under `req`; None at a singular pose (the tensions are undefined).
/// Ties go to the first load case, then the first cable, min before max.
pub fn margin_cause(design: &Design, req: &Requirement, p: &Vec3) -> Option<MarginCause> {
    let g = PoseGeometry::at(design, p);
    if g.singular.any() {
        return None;
    }
    let jac = if design.midpoint() {
        g.jacobian_midpoint()
    } else {
        g.jacobian_general()
    };
    let (jp, jr) = (jac.j_p?, jac.j_r?);
    let limits = req.limits;
    let mut best: Option<MarginCause> = None;
    for (load, f) in req.wrench.vertex_loads() {
        let tau = statics::tensions(&jp, &jr, &Vector6::new(f.x, f.y, f.z, 0.0, 0.0, 0.0));
        for (cable, &t) in tau.iter().enumerate() {
            let max = limits
                .max
                .is_finite()
                .then_some((Limit::Max, limits.max, limits.max - t));
            for (limit, bound, margin) in std::iter::once((Limit::Min, limits.min, t - limits.min)).chain(max) {
                if best.is_none_or(|b| margin < b.margin) {
                    best = Some(MarginCause {
                        cable,
                        load,
                        tension: t,
                        limit,
                        bound,
                        margin,
                    });
                }
            }
        }
    }
    best
}
