//! Coupled-actuation indices over a workspace grid (see
//! [`crate::pose::coupled`]): statistics of sigma_p_common, sigma_p_mismatch
//! and sigma_r_mismatch over the points of the static equilibrium workspace,
//! with the worst point of each, points in parallel with rayon.

use rayon::prelude::*;

use crate::design::Design;
use crate::pose::coupled::{coupled_indices, CoupledIndices};
use crate::workspace::grid::Grid;
use crate::workspace::summary::{stats, Located, Stats};

/// One coupled index over the SEW points of a grid.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize, serde::Deserialize, schemars::JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct CoupledStat {
    /// mean, p95 and max over the SEW points
    #[serde(flatten)]
    pub stats: Stats,
    /// where the maximum is (the first such grid point; null when the index
    /// is 0 everywhere, e.g. sigma_p_mismatch of a midpoint design)
    pub worst_at: Option<[f64; 3]>,
}

/// The coupled-actuation indices over a grid (None: no point in the SEW).
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize, serde::Deserialize, schemars::JsonSchema)]
pub struct CoupledSummary {
    /// SEW points the statistics are over
    pub in_sew: usize,
    /// worst |dp| per unit common-mode (motor) error, unit/unit
    pub sigma_p_common: CoupledStat,
    /// worst |dp| per unit in-pair mismatch, unit/unit (0 for midpoint designs)
    pub sigma_p_mismatch: CoupledStat,
    /// worst |dphi| per unit in-pair mismatch, rad/unit
    pub sigma_r_mismatch: CoupledStat,
    /// the largest sigma_r_common over the SEW (rad/unit): 0 up to rounding,
    /// since common-mode errors only translate the platform
    pub max_sigma_r_common: f64,
}

/// Evaluate the coupled indices at every grid point (pose by pose, the exact
/// reference path) and summarise them over the SEW points.
pub fn coupled_summary(design: &Design, grid: &Grid) -> Option<CoupledSummary> {
    let found: Vec<(usize, CoupledIndices)> = (0..grid.len())
        .into_par_iter()
        .filter_map(|i| {
            let r = crate::pose::evaluate(design, &grid.point(i));
            if !r.in_sew {
                return None;
            }
            coupled_indices(&r.jacobian).map(|c| (i, c))
        })
        .collect();
    if found.is_empty() {
        return None;
    }
    let stat = |f: fn(&CoupledIndices) -> f64| -> CoupledStat {
        let mut values: Vec<f64> = found.iter().map(|(_, c)| f(c)).collect();
        // the first point of the largest value (grid order: deterministic)
        let worst = found
            .iter()
            .fold(None::<Located>, |best, (i, c)| match best {
                Some(b) if f(c) <= b.value => Some(b),
                _ => Some(Located {
                    value: f(c),
                    position: grid.point(*i).into(),
                }),
            })
            .expect("non-empty");
        CoupledStat {
            stats: stats(&mut values).expect("non-empty"),
            worst_at: (worst.value > 0.0).then_some(worst.position),
        }
    };
    Some(CoupledSummary {
        in_sew: found.len(),
        sigma_p_common: stat(|c| c.sigma_p_common),
        sigma_p_mismatch: stat(|c| c.sigma_p_mismatch),
        sigma_r_mismatch: stat(|c| c.sigma_r_mismatch),
        max_sigma_r_common: found.iter().map(|(_, c)| c.sigma_r_common).fold(0.0, f64::max),
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::design::Vec3;

    /// The statistics against a plain loop over the grid, and the midpoint
    /// facts over a whole workspace.
    #[test]
    fn summary_matches_a_plain_loop() {
        for offset in [Vec3::zeros(), Vec3::new(0.013, -0.021, 0.008)] {
            let d = crate::fixtures::reference_design(offset);
            let grid = Grid {
                min: [-0.4, -0.4, -1.5],
                max: [0.4, 0.4, -0.3],
                n: [7, 6, 9],
            };
            let s = coupled_summary(&d, &grid).unwrap();
            let mut values = Vec::new();
            let mut worst = (0.0f64, [0.0; 3]);
            for i in 0..grid.len() {
                let r = crate::pose::evaluate(&d, &grid.point(i));
                if r.in_sew {
                    let c = coupled_indices(&r.jacobian).unwrap();
                    values.push(c.sigma_r_mismatch);
                    if c.sigma_r_mismatch > worst.0 {
                        worst = (c.sigma_r_mismatch, grid.point(i).into());
                    }
                }
            }
            assert!(values.len() > 100 && values.len() < grid.len(), "{}", values.len());
            assert_eq!(s.in_sew, values.len());
            let mean = values.iter().sum::<f64>() / values.len() as f64;
            assert!((s.sigma_r_mismatch.stats.mean - mean).abs() <= 1e-12 * mean);
            assert_eq!(
                (s.sigma_r_mismatch.stats.max, s.sigma_r_mismatch.worst_at),
                (worst.0, Some(worst.1))
            );
            assert!(s.max_sigma_r_common <= 1e-12 * s.sigma_r_mismatch.stats.max);
            if d.midpoint() {
                assert!(s.sigma_p_mismatch.stats.max <= 1e-12 * s.sigma_p_common.stats.max);
            } else {
                assert!(s.sigma_p_mismatch.stats.max >= 1e-3 * s.sigma_p_common.stats.max);
            }
        }
    }
}
