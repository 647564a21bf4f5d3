//! The platform body over a grid: the smallest cable-body clearance
//! ([`crate::pose::body`]) over the grid's points, where it occurs, and the
//! shortfall against a bound, for the workspace report and the optimiser's
//! `body_clearance` constraint.

use crate::design::{Design, Vec3};
use crate::pose::body::{body_clearance, PlatformBody};
use crate::workspace::grid::Grid;

/// The cable-body clearance over a grid's points.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct BodyMetrics {
    /// the smallest clearance of any cable from the body, design unit (0: a
    /// cable enters it)
    pub min: f64,
    /// the first grid point where it occurs, design unit
    pub at: Vec3,
    /// the cable there, 0-based
    pub cable: usize,
    /// sum over points of max(0, 1 - clearance / bound) (bound > 0), or the
    /// number of points where a cable enters the body (bound 0)
    pub shortfall: f64,
}

/// The clearance of the cables from `body` at every point of `grid`, with
/// the shortfall against `bound` (design unit, >= 0).
pub fn body_metrics(design: &Design, body: &PlatformBody, grid: &Grid, bound: f64) -> BodyMetrics {
    let mut m = BodyMetrics {
        min: f64::INFINITY,
        at: Vec3::zeros(),
        cable: 0,
        shortfall: 0.0,
    };
    for i in 0..grid.len() {
        let p = grid.point(i);
        let c = body_clearance(design, body, &p);
        if c.distance < m.min {
            m = BodyMetrics {
                min: c.distance,
                at: p,
                cable: c.cable,
                ..m
            };
        }
        m.shortfall += if bound > 0.0 {
            (1.0 - c.distance / bound).max(0.0)
        } else if c.distance <= 0.0 {
            1.0
        } else {
            0.0
        };
    }
    m
}

/// Whether a body's clearance meets its bound: no cable enters the body and
/// the smallest clearance is at least `bound`.
pub fn body_holds(min: f64, bound: f64) -> bool {
    min > 0.0 && min >= bound
}

#[cfg(test)]
mod tests {
    use super::*;

    fn cube(h: f64, z: f64) -> Vec<Vec3> {
        (0..8)
            .map(|k| {
                Vec3::new(
                    if k & 1 == 0 { -h } else { h },
                    if k & 2 == 0 { -h } else { h },
                    z + if k & 4 == 0 { 0.0 } else { 2.0 * h },
                )
            })
            .collect()
    }

    /// The grid statistic against the pose function at every point: the
    /// minimum, its first point and cable, and both shortfall rules.
    #[test]
    fn grid_clearance_matches_the_pose_function() {
        let design = crate::fixtures::clear_design(Vec3::zeros());
        let grid = Grid {
            min: [-0.4, -0.3, -1.2],
            max: [0.3, 0.4, -0.4],
            n: [4, 3, 5],
        };
        // a cube standing on the platform, 0.06 high: clear of the cables
        // at some points, entered at none
        let body = PlatformBody::new(&cube(0.03, 0.0)).unwrap();
        let all: Vec<_> = (0..grid.len())
            .map(|i| body_clearance(&design, &body, &grid.point(i)))
            .collect();
        let k = (0..all.len())
            .min_by(|&a, &b| all[a].distance.total_cmp(&all[b].distance))
            .unwrap();
        let bound = 2.0 * all[k].distance;
        let m = body_metrics(&design, &body, &grid, bound);
        assert_eq!(m.min, all[k].distance);
        assert_eq!((m.at, m.cable), (grid.point(k), all[k].cable));
        let want: f64 = all.iter().map(|c| (1.0 - c.distance / bound).max(0.0)).sum();
        assert!(
            want > 0.0 && (m.shortfall - want).abs() <= 1e-12 * want,
            "{} {want}",
            m.shortfall
        );
        assert!(body_holds(m.min, 0.5 * bound) && !body_holds(m.min, bound));
        assert_eq!(body_metrics(&design, &body, &grid, 0.0).shortfall, 0.0);
        // a tall body the cables pass through: bound 0 counts the points
        let tall = PlatformBody::new(&cube(0.25, -0.1)).unwrap();
        let entered = (0..grid.len())
            .filter(|&i| body_clearance(&design, &tall, &grid.point(i)).distance <= 0.0)
            .count();
        let m = body_metrics(&design, &tall, &grid, 0.0);
        assert!(entered > 0 && m.min == 0.0, "{entered} {}", m.min);
        assert_eq!(m.shortfall, entered as f64);
        assert!(!body_holds(m.min, 0.0));
        assert!(body_holds(f64::INFINITY, 0.0));
    }
}
