//! The platform body over a grid: the smallest cable-body clearance
//! ([`crate::pose::body`]) over the grid's points, where it occurs, and the
//! shortfall against a bound, for the workspace report and the optimiser's
//! `body_clearance` constraint.

use crate::design::{Design, Vec3};
use crate::pose::body::{cable_body_clearance, PlatformBody};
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
/// the shortfall against `bound` (design unit, >= 0). Exact throughout.
pub fn body_metrics(design: &Design, body: &PlatformBody, grid: &Grid, bound: f64) -> BodyMetrics {
    scan(design, body, grid, bound, true)
}

/// [`body_metrics`] for the optimiser's penalty: the shortfall is exact, and
/// so is `min` when it is below `bound` or 0; otherwise `min` is a value at
/// least `bound` (and above 0) and at most the true minimum: a cable whose
/// distance from the body's bounding sphere (centre P) already clears
/// `bound` counts with that distance, a lower bound of its clearance, and
/// is not measured further; `at` and `cable` name the smallest value.
pub fn body_penalty_metrics(design: &Design, body: &PlatformBody, grid: &Grid, bound: f64) -> BodyMetrics {
    scan(design, body, grid, bound, false)
}

fn scan(design: &Design, body: &PlatformBody, grid: &Grid, bound: f64, exact: bool) -> BodyMetrics {
    let mut m = BodyMetrics {
        min: f64::INFINITY,
        at: Vec3::zeros(),
        cable: 0,
        shortfall: 0.0,
    };
    let radius = body.size();
    for k in 0..grid.len() {
        let p = grid.point(k);
        for i in 0..6 {
            let d = if exact {
                cable_body_clearance(design, body, &p, i)
            } else {
                // the cable (body frame: from b_i to a_i - p) against the
                // sphere around P that holds the body
                let lower = origin_distance(&design.b()[i], &(design.a()[i] - p)) - radius;
                if lower > 0.0 && lower >= bound {
                    lower
                } else {
                    cable_body_clearance(design, body, &p, i)
                }
            };
            if d < m.min {
                m = BodyMetrics {
                    min: d,
                    at: p,
                    cable: i,
                    ..m
                };
            }
            m.shortfall += if bound > 0.0 {
                (1.0 - d / bound).max(0.0)
            } else if d <= 0.0 {
                1.0
            } else {
                0.0
            };
        }
    }
    m
}

/// The distance of the origin from the segment from `b` to `a`.
fn origin_distance(b: &Vec3, a: &Vec3) -> f64 {
    let ab = a - b;
    let l2 = ab.norm_squared();
    let t = if l2 > 0.0 {
        (-b.dot(&ab) / l2).clamp(0.0, 1.0)
    } else {
        0.0
    };
    (b + t * ab).norm()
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

    /// The grid statistic against the pose function at every point and
    /// cable: the minimum, its first point and cable, both shortfall rules;
    /// the penalty's version agrees wherever it promises to.
    #[test]
    fn grid_clearance_matches_the_pose_function() {
        let design = crate::fixtures::clear_design(Vec3::zeros());
        let grid = Grid {
            min: [-0.4, -0.3, -1.2],
            max: [0.3, 0.4, -0.4],
            n: [4, 3, 5],
        };
        let all = |body: &PlatformBody| -> Vec<(f64, Vec3, usize)> {
            (0..grid.len())
                .flat_map(|k| (0..6).map(move |i| (k, i)))
                .map(|(k, i)| (cable_body_clearance(&design, body, &grid.point(k), i), grid.point(k), i))
                .collect()
        };
        let least = |v: &[(f64, Vec3, usize)]| *v.iter().min_by(|a, b| a.0.total_cmp(&b.0)).unwrap();
        // a cube standing on the platform, 0.06 high: clear of the cables
        // at every point
        let body = PlatformBody::new(&cube(0.03, 0.0)).unwrap();
        let v = all(&body);
        let (min, at, cable) = least(&v);
        assert!(min > 0.0);
        for bound in [2.0 * min, 0.5 * min] {
            let m = body_metrics(&design, &body, &grid, bound);
            assert_eq!((m.min, m.at, m.cable), (min, at, cable));
            let want: f64 = v.iter().map(|c| (1.0 - c.0 / bound).max(0.0)).sum();
            assert!(
                (m.shortfall - want).abs() <= 1e-12 * want.max(1.0),
                "{} {want}",
                m.shortfall
            );
            let q = body_penalty_metrics(&design, &body, &grid, bound);
            assert!(
                (q.shortfall - want).abs() <= 1e-12 * want.max(1.0),
                "{} {want}",
                q.shortfall
            );
            assert!(q.min >= bound.min(min) && q.min <= min, "{} {min}", q.min);
            assert_eq!(body_holds(q.min, bound), body_holds(m.min, bound));
        }
        assert!(body_holds(min, 0.5 * min) && !body_holds(min, 2.0 * min));
        assert_eq!(body_metrics(&design, &body, &grid, 0.0).shortfall, 0.0);
        // a tall body the cables pass through: bound 0 counts the pairs
        let tall = PlatformBody::new(&cube(0.25, -0.1)).unwrap();
        let v = all(&tall);
        let entered = v.iter().filter(|c| c.0 <= 0.0).count();
        for m in [
            body_metrics(&design, &tall, &grid, 0.0),
            body_penalty_metrics(&design, &tall, &grid, 0.0),
        ] {
            assert!(entered > 0 && m.min == 0.0, "{entered} {}", m.min);
            assert_eq!(m.shortfall, entered as f64);
            assert!(!body_holds(m.min, 0.0));
        }
        assert!(body_holds(f64::INFINITY, 0.0));
    }
}
