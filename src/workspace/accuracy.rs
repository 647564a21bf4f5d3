//! The accuracy budget (the paper's practical reading of sigma_p and
//! sigma_r, eq. 13): with every actuator error |delta rho_i| <= delta, the
//! platform moves by at most sigma_p delta and turns by at most sigma_r
//! delta, and both bounds are reached by some error pattern. So over a task
//! grid:
//!
//! - to hold the position within `position` and the rotation within
//!   `rotation` everywhere, every actuator must be accurate to
//!   min over the points of min(position / sigma_p, rotation / sigma_r) =
//!   min(position / max sigma_p, rotation / max sigma_r);
//! - actuators accurate to `actuator_error` give at worst a position error of
//!   actuator_error x max sigma_p and a rotation of actuator_error x max
//!   sigma_r.
//!
//! The maxima are over every grid point (not only the feasible ones: the
//! task box is where the platform must go). At a singular point the indices
//! are infinite: no actuator accuracy suffices there, and the budget says so
//! (`singular_points`, the needed accuracy 0, the errors null).

use rayon::prelude::*;
use serde::{Deserialize, Serialize};

use crate::design::Design;
use crate::norms::norm_inf2;
use crate::pose::PoseGeometry;
use crate::task::Accuracy;
use crate::workspace::grid::Grid;

/// Which bound of the budget binds.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize, schemars::JsonSchema)]
#[serde(rename_all = "lowercase")]
pub enum Binding {
    /// the position bound (position / max sigma_p is the smaller)
    Position,
    /// the rotation bound
    Rotation,
}

/// The accuracy budget of a design over a task grid.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, schemars::JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct AccuracyBudget {
    /// the position error allowed, design unit (as given; null: not asked)
    pub position: Option<f64>,
    /// the rotation allowed, rad (as given; null: not asked)
    pub rotation: Option<f64>,
    /// the actuators' accuracy, design unit (as given; null: not given)
    pub actuator_error: Option<f64>,
    /// grid points
    pub points: usize,
    /// grid points where the design is singular (either kind): no actuator
    /// accuracy holds the platform there
    pub singular_points: usize,
    /// the largest sigma_p over the grid (dimensionless; null when a point is
    /// singular)
    pub sigma_p_max: Option<f64>,
    /// where (P), design unit (a singular point when there is one)
    pub sigma_p_max_at: [f64; 3],
    /// the largest sigma_r over the grid, rad per design unit (null when a
    /// point is singular)
    pub sigma_r_max: Option<f64>,
    /// where (P), design unit
    pub sigma_r_max_at: [f64; 3],
    /// the accuracy every actuator needs for the platform to hold `position`
    /// and `rotation` at every grid point, design unit (0 when a point is
    /// singular; null without position and rotation)
    pub required_actuator_error: Option<f64>,
    /// where it binds (P), design unit
    pub required_actuator_error_at: Option<[f64; 3]>,
    /// which bound binds there
    pub required_actuator_error_by: Option<Binding>,
    /// the worst position error of P with actuators accurate to
    /// `actuator_error`, design unit (null without it, or at a singular point)
    pub position_error: Option<f64>,
    /// where (P), design unit
    pub position_error_at: Option<[f64; 3]>,
    /// the worst platform rotation with actuators accurate to
    /// `actuator_error`, rad
    pub rotation_error: Option<f64>,
    /// where (P), design unit
    pub rotation_error_at: Option<[f64; 3]>,
}

/// The largest sigma_p and sigma_r so far (infinite at a singular point),
/// each with its grid index (ties to the lower index), and the singular
/// points counted.
#[derive(Debug, Clone, Copy)]
struct Worst {
    p: (f64, usize),
    r: (f64, usize),
    singular: usize,
}

impl Worst {
    const NONE: Worst = Worst {
        p: (f64::NEG_INFINITY, usize::MAX),
        r: (f64::NEG_INFINITY, usize::MAX),
        singular: 0,
    };

    fn larger(a: (f64, usize), b: (f64, usize)) -> (f64, usize) {
        if b.0 > a.0 || (b.0 == a.0 && b.1 < a.1) {
            b
        } else {
            a
        }
    }

    fn merge(self, o: Worst) -> Worst {
        Worst {
            p: Self::larger(self.p, o.p),
            r: Self::larger(self.r, o.r),
            singular: self.singular + o.singular,
        }
    }
}

/// sigma_p and sigma_r of `design` at `p` (eq. 13), infinite where the block
/// is (a singular pose), and whether the pose is singular.
fn indices_at(design: &Design, p: &crate::design::Vec3) -> (f64, f64, bool) {
    let g = PoseGeometry::at(design, p);
    let jac = if design.midpoint() {
        g.jacobian_midpoint()
    } else {
        g.jacobian_general()
    };
    let sigma = |j: Option<nalgebra::Matrix3x6<f64>>| j.map_or(f64::INFINITY, |j| norm_inf2(&j).value);
    (sigma(jac.j_p), sigma(jac.j_r), g.singular.any())
}

/// The accuracy budget of `design` over `grid` for the spec's `accuracy`
/// section.
pub fn accuracy_budget(design: &Design, grid: &Grid, asked: &Accuracy) -> AccuracyBudget {
    let w = (0..grid.len())
        .into_par_iter()
        .fold(
            || Worst::NONE,
            |w, i| {
                let (sp, sr, singular) = indices_at(design, &grid.point(i));
                Worst {
                    p: Worst::larger(w.p, (sp, i)),
                    r: Worst::larger(w.r, (sr, i)),
                    singular: w.singular + usize::from(singular),
                }
            },
        )
        .reduce(|| Worst::NONE, Worst::merge);
    let at = |i: usize| <[f64; 3]>::from(grid.point(i));
    let finite = |v: f64| v.is_finite().then_some(v);
    // the needed accuracy: each asked bound over its index's maximum (0
    // where it is infinite), the smaller binding (ties: position)
    let by_position = asked.position.map(|x| (x / w.p.0, w.p.1, Binding::Position));
    let by_rotation = asked.rotation.map(|x| (x / w.r.0, w.r.1, Binding::Rotation));
    let needed = match (by_position, by_rotation) {
        (Some(a), Some(b)) => Some(if b.0 < a.0 { b } else { a }),
        (a, b) => a.or(b),
    };
    let error = |sigma: (f64, usize)| {
        asked
            .actuator_error
            .and_then(|d| finite(d * sigma.0))
            .map(|e| (e, at(sigma.1)))
    };
    let (position_error, rotation_error) = (error(w.p), error(w.r));
    AccuracyBudget {
        position: asked.position,
        rotation: asked.rotation,
        actuator_error: asked.actuator_error,
        points: grid.len(),
        singular_points: w.singular,
        sigma_p_max: finite(w.p.0),
        sigma_p_max_at: at(w.p.1),
        sigma_r_max: finite(w.r.0),
        sigma_r_max_at: at(w.r.1),
        required_actuator_error: needed.map(|n| n.0),
        required_actuator_error_at: needed.map(|n| at(n.1)),
        required_actuator_error_by: needed.map(|n| n.2),
        position_error: position_error.map(|e| e.0),
        position_error_at: position_error.map(|e| e.1),
        rotation_error: rotation_error.map(|e| e.0),
        rotation_error_at: rotation_error.map(|e| e.1),
    }
}
