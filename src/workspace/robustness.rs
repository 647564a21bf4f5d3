//! The nonlinear check of the robustness term: at the task grid point where
//! a design's first-order placement-tolerance rotation is largest, solve the
//! built robot's pose by the direct kinematics ([`analyse_tolerance`]: the 64
//! vertex placements and seeded uniform ones, nominal cable lengths) and
//! compare. The optimiser works with the first-order model (the kernel's
//! 2 |J_r W|_(inf,2) or sqrt(2/3) |J_r|_F); this says how far to trust it for
//! the design it returns.

use serde::Serialize;

use crate::design::Design;
use crate::kernel::WorkspaceKernel;
use crate::pose::tolerance::{analyse_tolerance, ToleranceOptions};
use crate::task::Requirement;
use crate::workspace::evaluator::{TaskGrid, ToleranceCriterion, ToleranceMeasure};
use crate::workspace::grid::Grid;

/// The first-order model against the nonlinear one at a design's worst grid
/// point.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, serde::Deserialize, schemars::JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct RobustnessCheck {
    /// the statistic of the first-order rotation over the task grid, rad
    /// (what the optimiser saw)
    pub rotation: f64,
    /// the grid point of the largest first-order rotation, design unit (null
    /// when it is infinite at every point)
    pub worst_at: Option<[f64; 3]>,
    /// the first-order rotation there, rad
    pub first_order: Option<f64>,
    /// the same by the nonlinear direct kinematics, rad: for `worst-case`
    /// the largest rotation over the 64 vertex placements and the uniform
    /// ones, for `rms` the root mean square over the uniform ones (null when
    /// nothing converged or the point is actuation-singular)
    pub nonlinear: Option<f64>,
    /// nonlinear / first_order
    pub ratio: Option<f64>,
    /// uniform random placements solved (besides the 64 vertices)
    pub samples: usize,
    /// solves that did not converge (left out)
    pub unconverged: usize,
}

/// Check `design` at the worst point of `grid` for criterion `t`; `rotation`
/// is the statistic the objective computed, `samples` and `seed` set the
/// uniform placements.
pub fn check(
    design: &Design,
    req: &Requirement,
    grid: &Grid,
    t: &ToleranceCriterion,
    rotation: f64,
    samples: usize,
    seed: u64,
) -> RobustnessCheck {
    let kernel = WorkspaceKernel::new(design, req).with_tolerance();
    let worst = TaskGrid::new(*grid).worst_tolerance_point(&kernel, t);
    let mut out = RobustnessCheck {
        rotation,
        worst_at: worst.map(|(p, _)| p.into()),
        first_order: worst.map(|(_, v)| v),
        nonlinear: None,
        ratio: None,
        samples,
        unconverged: 0,
    };
    let Some((p, first)) = worst else {
        return out;
    };
    let Ok(a) = analyse_tolerance(design, &p, &ToleranceOptions::new(t.placement, samples, seed)) else {
        return out;
    };
    out.unconverged = a.solves().1;
    out.nonlinear = match t.measure {
        ToleranceMeasure::WorstCase => a.worst_rotation_error(),
        ToleranceMeasure::Rms => a.random.and_then(|r| r.rms_rotation_error),
    };
    out.ratio = out.nonlinear.map(|v| v / first);
    out
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::design::Vec3;
    use crate::fixtures::reference_design;
    use crate::workspace::evaluator::Statistic;

    /// For a small E the nonlinear worst rotation is the first-order one to
    /// O(E / size) (the vertices attain it to first order, and the random
    /// placements stay below it); the RMS over random placements matches the
    /// closed form to sampling error; both on a general design.
    #[test]
    fn the_first_order_model_holds_at_the_worst_point() {
        let design = reference_design(Vec3::new(0.013, -0.021, 0.008));
        let req = Requirement::static_equilibrium(design.mass(), design.gravity());
        let z = design.a_star()[0].z;
        let grid = Grid {
            min: [-0.3, -0.3, z - 1.2],
            max: [0.3, 0.3, z - 0.4],
            n: [4, 4, 4],
        };
        for (measure, samples, tolerance) in [
            (ToleranceMeasure::WorstCase, 200, 0.01),
            (ToleranceMeasure::Rms, 4000, 0.05),
        ] {
            let t = ToleranceCriterion {
                placement: 1e-4,
                measure,
                statistic: Statistic::Max,
                cap: f64::INFINITY,
                max_rotation: None,
            };
            let c = check(&design, &req, &grid, &t, 0.0, samples, 5);
            let ratio = c.ratio.unwrap();
            assert!((ratio - 1.0).abs() < tolerance, "{measure:?}: {c:?}");
            assert_eq!(
                ratio,
                c.nonlinear.unwrap() / c.first_order.unwrap(),
                "nonlinear / first order"
            );
            assert_eq!(c.unconverged, 0);
            // the worst point is a grid point and its value the largest
            let at = Vec3::from(c.worst_at.unwrap());
            assert!((0..grid.len()).any(|i| (grid.point(i) - at).norm() == 0.0));
        }
    }
}
