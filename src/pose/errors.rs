//! Error analysis at a pose (the paper's Sec. IV): cable-length errors
//! bounded by D each move the real, nonlinear platform by dp and turn it by
//! dphi, found by the direct kinematics; sigma_p D and sigma_r D are their
//! first-order bounds. At the 64 sign vertices of the error box the bound is
//! tight to first order (the (inf,2) norm is attained at a vertex), so the
//! vertex ratios |dp| / (sigma_p D) and |dphi| / (sigma_r D) are 1 + O(D);
//! inside the box (random samples) they stay at or below the vertex ones.

use rand::{Rng, SeedableRng};
use rand_xoshiro::Xoshiro256PlusPlus;

use crate::design::{Design, Vec3};
use crate::pose::direct::{self, DkOptions};
use crate::pose::Singularity;

/// The worst of a set of length-error samples.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize, schemars::JsonSchema)]
pub struct ErrorStats {
    /// samples solved
    pub samples: usize,
    /// samples whose direct kinematics did not converge (left out)
    pub unconverged: usize,
    /// max |dp|_2 / (sigma_p D)
    pub max_position_ratio: f64,
    /// max |dphi|_2 / (sigma_r D)
    pub max_rotation_ratio: f64,
    /// the length errors (design unit) of the largest |dp|
    pub worst_position_pattern: [f64; 6],
    /// the length errors (design unit) of the largest |dphi|
    pub worst_rotation_pattern: [f64; 6],
    /// max |dp - dp_lin| / (sigma_p D), dp_lin = -J_p d rho the first-order
    /// prediction
    pub position_linearisation_error: f64,
    /// max |dphi - dphi_lin| / (sigma_r D)
    pub rotation_linearisation_error: f64,
}

/// The error analysis of one pose.
#[derive(Debug, Clone, PartialEq)]
pub struct ErrorAnalysis {
    /// sigma_p at the pose (unit/unit)
    pub sigma_p: f64,
    /// sigma_r at the pose (rad per unit)
    pub sigma_r: f64,
    /// the 64 sign vertices of the error box
    pub vertex: ErrorStats,
    /// uniform samples in the box (None for 0 samples)
    pub random: Option<ErrorStats>,
}

/// Why a pose has no error analysis.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
pub enum ErrorAnalysisError {
    /// the pose is singular: the bounds are infinite
    #[error(
        "the pose is {}-singular: sigma_p or sigma_r is infinite there, so there is no bound to compare with",
        match .0 { Singularity::Actuation => "actuation", Singularity::Constraint => "constraint" }
    )]
    Singular(Singularity),
}

/// The errors (dp, dphi) of the solved samples, for plotting: every vertex
/// and the first [`crate::defaults::MAX_CLOUD_POINTS`] random samples.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct ErrorCloud {
    /// (dp design unit, dphi rad) at the sign vertices
    pub vertex: Vec<(Vec3, Vec3)>,
    /// (dp, dphi) of the random samples
    pub random: Vec<(Vec3, Vec3)>,
}

/// Analyse the pose `p` for errors bounded by `delta` (design unit): the 64
/// vertices, then `samples` uniform samples drawn with `seed`.
pub fn analyse_errors(
    design: &Design,
    p: &Vec3,
    delta: f64,
    samples: usize,
    seed: u64,
) -> Result<ErrorAnalysis, ErrorAnalysisError> {
    analyse_errors_with_cloud(design, p, delta, samples, seed, None)
}

/// [`analyse_errors`], also collecting the errors into `cloud` when given.
pub fn analyse_errors_with_cloud(
    design: &Design,
    p: &Vec3,
    delta: f64,
    samples: usize,
    seed: u64,
    mut cloud: Option<&mut ErrorCloud>,
) -> Result<ErrorAnalysis, ErrorAnalysisError> {
    let r = crate::pose::evaluate(design, p);
    if let Some(kind) = r.singularity() {
        return Err(ErrorAnalysisError::Singular(kind));
    }
    let (jp, jr) = (r.jacobian.j_p.unwrap(), r.jacobian.j_r.unwrap());
    let (sp, sr) = (r.position_indices.unwrap().sigma, r.rotation_indices.unwrap().sigma);
    let rho = r.lengths;
    let opts = DkOptions::default();
    let stats = |errors: &mut dyn Iterator<Item = [f64; 6]>, mut keep: Option<&mut Vec<(Vec3, Vec3)>>| -> ErrorStats {
        let mut s = ErrorStats {
            samples: 0,
            unconverged: 0,
            max_position_ratio: 0.0,
            max_rotation_ratio: 0.0,
            worst_position_pattern: [0.0; 6],
            worst_rotation_pattern: [0.0; 6],
            position_linearisation_error: 0.0,
            rotation_linearisation_error: 0.0,
        };
        for e in errors {
            let l: [f64; 6] = std::array::from_fn(|i| rho[i] + e[i]);
            let sol = direct::solve(design, &l, p, &opts);
            s.samples += 1;
            if !sol.converged() {
                s.unconverged += 1;
                continue;
            }
            let de = nalgebra::Vector6::from_row_slice(&e);
            let (dp, dphi) = (sol.position - p, sol.rotation_vector());
            if let Some(k) = keep
                .as_deref_mut()
                .filter(|k| k.len() < crate::defaults::MAX_CLOUD_POINTS)
            {
                k.push((dp, dphi));
            }
            // rho + d rho = rho(x + dx) ~ rho - M^T dx, so dx ~ -J d rho
            let (lin_p, lin_r): (Vec3, Vec3) = (-(jp * de), -(jr * de));
            let (pr, rr) = (dp.norm() / (sp * delta), dphi.norm() / (sr * delta));
            if pr > s.max_position_ratio {
                (s.max_position_ratio, s.worst_position_pattern) = (pr, e);
            }
            if rr > s.max_rotation_ratio {
                (s.max_rotation_ratio, s.worst_rotation_pattern) = (rr, e);
            }
            s.position_linearisation_error = s.position_linearisation_error.max((dp - lin_p).norm() / (sp * delta));
            s.rotation_linearisation_error = s.rotation_linearisation_error.max((dphi - lin_r).norm() / (sr * delta));
        }
        s
    };
    let vertex = stats(
        &mut (0..64u32).map(|k| std::array::from_fn(|i| if k >> i & 1 == 1 { -delta } else { delta })),
        cloud.as_deref_mut().map(|c| &mut c.vertex),
    );
    let random = (samples > 0).then(|| {
        let mut rng = Xoshiro256PlusPlus::seed_from_u64(seed);
        stats(
            &mut (0..samples).map(|_| std::array::from_fn(|_| rng.random_range(-delta..=delta))),
            cloud.map(|c| &mut c.random),
        )
    });
    Ok(ErrorAnalysis {
        sigma_p: sp,
        sigma_r: sr,
        vertex,
        random,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The vertex ratios are 1 + O(D / size) (the first-order bound is
    /// tight at a vertex), the random ones at or below them (+ O(D)), and
    /// the linearisation error is O(D / size).
    #[test]
    fn vertex_ratios_tend_to_one_and_bound_the_random_ones() {
        let d = crate::fixtures::reference_design(Vec3::new(0.013, -0.021, 0.008));
        let p = Vec3::new(0.1, -0.05, -0.8);
        for rel in [1e-3, 1e-4, 1e-5] {
            let delta = rel * d.scale();
            let a = analyse_errors(&d, &p, delta, 500, 7).unwrap();
            let (v, r) = (a.vertex, a.random.unwrap());
            eprintln!(
                "D = {rel:e} size: C_p = {:.3}, C_r = {:.3}, linearisation {:.3} / {:.3} (times D / size), random {:.4} / {:.4}",
                (v.max_position_ratio - 1.0) / rel,
                (v.max_rotation_ratio - 1.0) / rel,
                v.position_linearisation_error / rel,
                v.rotation_linearisation_error / rel,
                r.max_position_ratio,
                r.max_rotation_ratio
            );
            assert_eq!((v.samples, v.unconverged, r.unconverged), (64, 0, 0));
            for (ratio, what) in [(v.max_position_ratio, "position"), (v.max_rotation_ratio, "rotation")] {
                // measured: 1 + C D / size with C = 0.27 (position), 1.25-1.42 (rotation)
                assert!(
                    (ratio - 1.0).abs() <= 10.0 * rel,
                    "D = {rel:e} size: vertex {what} ratio {ratio}"
                );
            }
            assert!(r.max_position_ratio <= v.max_position_ratio + 10.0 * rel);
            assert!(r.max_rotation_ratio <= v.max_rotation_ratio + 10.0 * rel);
            // measured: 3.4 and 6.6-6.7 times D / size
            assert!(v.position_linearisation_error <= 10.0 * rel && v.rotation_linearisation_error <= 10.0 * rel);
        }
    }

    /// The cloud holds the errors the statistics are taken over.
    #[test]
    fn the_cloud_is_the_data_of_the_statistics() {
        let d = crate::fixtures::reference_design(Vec3::new(0.013, -0.021, 0.008));
        let p = Vec3::new(0.1, -0.05, -0.8);
        let delta = 1e-3 * d.scale();
        let mut cloud = ErrorCloud::default();
        let a = analyse_errors_with_cloud(&d, &p, delta, 200, 3, Some(&mut cloud)).unwrap();
        assert_eq!(a, analyse_errors(&d, &p, delta, 200, 3).unwrap());
        assert_eq!((cloud.vertex.len(), cloud.random.len()), (64, 200));
        let max = |pts: &[(Vec3, Vec3)], rot: bool| {
            pts.iter()
                .map(|(dp, dphi)| if rot { dphi.norm() } else { dp.norm() })
                .fold(0.0, f64::max)
        };
        let r = a.random.unwrap();
        assert_eq!(
            max(&cloud.vertex, false) / (a.sigma_p * delta),
            a.vertex.max_position_ratio
        );
        assert_eq!(
            max(&cloud.vertex, true) / (a.sigma_r * delta),
            a.vertex.max_rotation_ratio
        );
        assert_eq!(max(&cloud.random, false) / (a.sigma_p * delta), r.max_position_ratio);
        assert_eq!(max(&cloud.random, true) / (a.sigma_r * delta), r.max_rotation_ratio);
    }
}
