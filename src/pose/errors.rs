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

/// The worst of a set of length-error samples; every statistic is over the
/// converged samples (None when none converged).
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize, serde::Deserialize, schemars::JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct ErrorStats {
    /// samples solved
    pub samples: usize,
    /// samples whose direct kinematics did not converge (left out: no pose
    /// has those lengths near the nominal one)
    pub unconverged: usize,
    /// max |dp|_2, design unit
    pub max_position_error: Option<f64>,
    /// max |dphi|_2, rad
    pub max_rotation_error: Option<f64>,
    /// max |dp|_2 / (sigma_p D)
    pub max_position_ratio: Option<f64>,
    /// max |dphi|_2 / (sigma_r D)
    pub max_rotation_ratio: Option<f64>,
    /// the length errors (design unit) of the largest |dp|
    pub worst_position_pattern: Option<[f64; 6]>,
    /// the length errors (design unit) of the largest |dphi|
    pub worst_rotation_pattern: Option<[f64; 6]>,
    /// max |dp - dp_lin| / (sigma_p D), dp_lin = -J_p d rho the first-order
    /// prediction
    pub position_linearisation_error: Option<f64>,
    /// max |dphi - dphi_lin| / (sigma_r D)
    pub rotation_linearisation_error: Option<f64>,
}

/// The running maxima behind [`ErrorStats`].
#[derive(Debug, Clone, Copy, Default)]
struct Worst {
    samples: usize,
    converged: usize,
    position: (f64, [f64; 6]),
    rotation: (f64, [f64; 6]),
    position_lin: f64,
    rotation_lin: f64,
}

impl Worst {
    fn stats(&self, bound_p: f64, bound_r: f64) -> ErrorStats {
        let some = |v: f64| (self.converged > 0).then_some(v);
        ErrorStats {
            samples: self.samples,
            unconverged: self.samples - self.converged,
            max_position_error: some(self.position.0),
            max_rotation_error: some(self.rotation.0),
            max_position_ratio: some(self.position.0 / bound_p),
            max_rotation_ratio: some(self.rotation.0 / bound_r),
            worst_position_pattern: (self.converged > 0).then_some(self.position.1),
            worst_rotation_pattern: (self.converged > 0).then_some(self.rotation.1),
            position_linearisation_error: some(self.position_lin / bound_p),
            rotation_linearisation_error: some(self.rotation_lin / bound_r),
        }
    }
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
    let (bound_p, bound_r) = (sp * delta, sr * delta);
    let stats = |errors: &mut dyn Iterator<Item = [f64; 6]>, mut keep: Option<&mut Vec<(Vec3, Vec3)>>| -> ErrorStats {
        let mut w = Worst::default();
        for e in errors {
            let l: [f64; 6] = std::array::from_fn(|i| rho[i] + e[i]);
            let sol = direct::solve(design, &l, p, &opts);
            w.samples += 1;
            if !sol.converged() {
                continue;
            }
            w.converged += 1;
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
            let (ep, er) = (dp.norm(), dphi.norm());
            if ep > w.position.0 {
                w.position = (ep, e);
            }
            if er > w.rotation.0 {
                w.rotation = (er, e);
            }
            w.position_lin = w.position_lin.max((dp - lin_p).norm());
            w.rotation_lin = w.rotation_lin.max((dphi - lin_r).norm());
        }
        w.stats(bound_p, bound_r)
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
            let (vp, vr) = (v.max_position_ratio.unwrap(), v.max_rotation_ratio.unwrap());
            let (rp, rr) = (r.max_position_ratio.unwrap(), r.max_rotation_ratio.unwrap());
            let (lp, lr) = (
                v.position_linearisation_error.unwrap(),
                v.rotation_linearisation_error.unwrap(),
            );
            eprintln!(
                "D = {rel:e} size: C_p = {:.3}, C_r = {:.3}, linearisation {:.3} / {:.3} (times D / size), random {rp:.4} / {rr:.4}",
                (vp - 1.0) / rel,
                (vr - 1.0) / rel,
                lp / rel,
                lr / rel,
            );
            assert_eq!((v.samples, v.unconverged, r.unconverged), (64, 0, 0));
            // measured: 1 + C D / size with C = 0.27 (position), 1.25-1.42
            // (rotation); asserted at about twice that
            assert!(
                (vp - 1.0).abs() <= 0.6 * rel,
                "D = {rel:e} size: vertex position ratio {vp}"
            );
            assert!(
                (vr - 1.0).abs() <= 3.0 * rel,
                "D = {rel:e} size: vertex rotation ratio {vr}"
            );
            assert!(rp <= vp + 10.0 * rel && rr <= vr + 10.0 * rel);
            // the absolute errors are the ratios times the bounds
            assert!((v.max_position_error.unwrap() - vp * a.sigma_p * delta).abs() <= 1e-15 * d.scale());
            // measured: 3.4 and 6.6-6.7 times D / size
            assert!(lp <= 7.0 * rel && lr <= 14.0 * rel, "linearisation {lp:e} / {lr:e}");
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
        assert_eq!(Some(max(&cloud.vertex, false)), a.vertex.max_position_error);
        assert_eq!(Some(max(&cloud.vertex, true)), a.vertex.max_rotation_error);
        assert_eq!(Some(max(&cloud.random, false)), r.max_position_error);
        assert_eq!(Some(max(&cloud.random, true)), r.max_rotation_error);
    }

    /// When no solve converges the statistics are null, not 0.
    #[test]
    fn no_converged_solve_gives_no_statistics() {
        let none = Worst {
            samples: 64,
            ..Worst::default()
        }
        .stats(1.0, 1.0);
        assert_eq!((none.samples, none.unconverged), (64, 64));
        assert_eq!((none.max_position_ratio, none.max_rotation_error), (None, None));
        assert_eq!(
            (none.worst_position_pattern, none.position_linearisation_error),
            (None, None)
        );
        let one = Worst {
            samples: 64,
            converged: 1,
            ..Worst::default()
        }
        .stats(1.0, 1.0);
        assert_eq!((one.unconverged, one.max_position_ratio), (63, Some(0.0)));
    }
}
