//! Coupled actuation: one motor drives both cables of a pair (as the paper's
//! robot allows). A pair's length errors then split into a common-mode part
//! c_k (the motor's error, the same on both cables) and an in-pair mismatch
//! m_k (spool, stretch or rigging differences):
//!
//!   d rho_i = c_k + m_k / 2,   d rho_j = c_k - m_k / 2,   (i, j) = pair k,
//!
//! i.e. d rho = T_c c + T_m m with T_c, T_m 6 x 3. The indices below are the
//! (inf,2) norms (eq. 13) of J_x T_c and J_x T_m: the worst error for
//! |c_k| <= 1 (no mismatch) and for |m_k| <= 1 (no common mode). They bound
//! separate error budgets C and D_m by sigma_x_common C + sigma_x_mismatch D_m
//! ([`CoupledIndices::bound`]); [`coupled_worst`] gives the exact worst.
//!
//! Two facts follow from the parallelograms (docs/paper-notes.md):
//! - for every design, common-mode errors keep each pair's two lengths equal,
//!   so the platform stays purely translational: J_r T_c = 0, sigma_r_common
//!   = 0 (to rounding), also for the nonlinear direct kinematics. Then J_r's
//!   two columns of a pair are opposite, and sigma_r_mismatch = sigma_r / 2;
//! - for the midpoint architecture (b_j = -b_i), a mismatch leaves every
//!   e_k . dp = 0, so P does not move to first order: J_p T_m = 0; then
//!   J_p's two columns of a pair are equal and sigma_p_common = sigma_p.

use nalgebra::{Matrix3, Matrix3x6};

use crate::design::PAIRS;
use crate::norms::norm_inf2;
use crate::pose::JacobianBlocks;

/// The sensitivities of a pose to common-mode and mismatch errors.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize, serde::Deserialize, schemars::JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct CoupledIndices {
    /// |J_p T_c|_(inf,2): worst |dp|_2 for common-mode errors |c_k| <= 1
    /// (unit/unit).
    pub sigma_p_common: f64,
    /// |J_p T_m|_(inf,2): worst |dp|_2 for mismatches |m_k| <= 1 (unit/unit;
    /// 0 for the midpoint architecture).
    pub sigma_p_mismatch: f64,
    /// |J_r T_c|_(inf,2) (rad/unit): 0 up to rounding for every design, since
    /// common-mode errors only translate the platform.
    pub sigma_r_common: f64,
    /// |J_r T_m|_(inf,2): worst |dphi|_2 for mismatches |m_k| <= 1 (rad/unit;
    /// sigma_r / 2 for every design).
    pub sigma_r_mismatch: f64,
}

impl CoupledIndices {
    /// Upper bounds (position, rotation) of the error for common-mode errors
    /// up to `common` and mismatches up to `mismatch` (design unit), by the
    /// triangle inequality.
    pub fn bound(&self, common: f64, mismatch: f64) -> (f64, f64) {
        (
            self.sigma_p_common * common + self.sigma_p_mismatch * mismatch,
            self.sigma_r_common * common + self.sigma_r_mismatch * mismatch,
        )
    }
}

/// J_x T_c and J_x T_m of one 3 x 6 block: columns J_i + J_j and
/// (J_i - J_j) / 2 per pair (i, j).
pub fn split_block(j: &Matrix3x6<f64>) -> (Matrix3<f64>, Matrix3<f64>) {
    let mut common = Matrix3::zeros();
    let mut mismatch = Matrix3::zeros();
    for (k, &(i, jj)) in PAIRS.iter().enumerate() {
        common.set_column(k, &(j.column(i) + j.column(jj)));
        mismatch.set_column(k, &((j.column(i) - j.column(jj)) * 0.5));
    }
    (common, mismatch)
}

/// The four coupled-actuation indices of a pose (None when J is infinite:
/// at a singular pose).
pub fn coupled_indices(j: &JacobianBlocks) -> Option<CoupledIndices> {
    let (pc, pm) = split_block(&j.j_p?);
    let (rc, rm) = split_block(&j.j_r?);
    Some(CoupledIndices {
        sigma_p_common: norm_inf2(&pc).value,
        sigma_p_mismatch: norm_inf2(&pm).value,
        sigma_r_common: norm_inf2(&rc).value,
        sigma_r_mismatch: norm_inf2(&rm).value,
    })
}

/// The exact worst |J_x d rho|_2 of one block over |c_k| <= `common`,
/// |m_k| <= `mismatch`: the (inf,2) norm of [J_x T_c C, J_x T_m D_m] (3 x 6).
pub fn coupled_worst(j: &Matrix3x6<f64>, common: f64, mismatch: f64) -> f64 {
    let (c, m) = split_block(j);
    let mut both = Matrix3x6::zeros();
    both.fixed_columns_mut::<3>(0).copy_from(&(c * common));
    both.fixed_columns_mut::<3>(3).copy_from(&(m * mismatch));
    norm_inf2(&both).value
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::design::Vec3;
    use crate::pose::direct::{self, DkOptions};
    use nalgebra::Vector6;

    fn poses() -> [Vec3; 4] {
        [
            Vec3::new(0.1, -0.05, -0.8),
            Vec3::new(-0.3, 0.2, -1.1),
            Vec3::new(0.0, 0.0, -0.6),
            Vec3::new(0.25, 0.25, -1.4),
        ]
    }

    /// The indices by brute force: the 6 x 6 Jacobian applied to every
    /// vertex of the common-mode (or mismatch) cube, built as cable errors.
    fn brute(j: &nalgebra::Matrix6<f64>, common: f64, mismatch: f64) -> (f64, f64) {
        let (mut p, mut r) = (0.0f64, 0.0f64);
        for bits in 0u32..64 {
            let sign = |b: usize| if bits >> b & 1 == 1 { -1.0 } else { 1.0 };
            let mut d = Vector6::zeros();
            for (k, &(i, jj)) in PAIRS.iter().enumerate() {
                let (c, m) = (common * sign(k), mismatch * sign(k + 3));
                d[i] = c + m / 2.0;
                d[jj] = c - m / 2.0;
            }
            let dx = j * d;
            p = p.max(dx.fixed_rows::<3>(0).norm());
            r = r.max(dx.fixed_rows::<3>(3).norm());
        }
        (p, r)
    }

    #[test]
    fn indices_match_brute_force_on_general_and_midpoint_designs() {
        for offset in [Vec3::zeros(), Vec3::new(0.013, -0.021, 0.008)] {
            let d = crate::fixtures::reference_design(offset);
            for p in poses() {
                let r = crate::pose::evaluate(&d, &p);
                let j = r.jacobian.full().unwrap();
                let c = coupled_indices(&r.jacobian).unwrap();
                let (pc, rc) = brute(&j, 1.0, 0.0);
                let (pm, rm) = brute(&j, 0.0, 1.0);
                let close = |a: f64, b: f64, s: f64| (a - b).abs() <= 1e-12 * s;
                let (sp, sr) = (r.position_indices.unwrap().sigma, r.rotation_indices.unwrap().sigma);
                assert!(
                    close(c.sigma_p_common, pc, sp) && close(c.sigma_p_mismatch, pm, sp),
                    "{c:?}"
                );
                assert!(
                    close(c.sigma_r_common, rc, sr) && close(c.sigma_r_mismatch, rm, sr),
                    "{c:?}"
                );
                // the exact joint worst against brute force and the bound
                for (cb, mb) in [(1e-3, 2e-4), (2e-4, 1e-3)] {
                    let (wp, wr) = brute(&j, cb, mb);
                    let (bp, br) = c.bound(cb, mb);
                    let jp = r.jacobian.j_p.unwrap();
                    let jr = r.jacobian.j_r.unwrap();
                    assert!(close(coupled_worst(&jp, cb, mb), wp, sp * cb.max(mb)));
                    assert!(close(coupled_worst(&jr, cb, mb), wr, sr * cb.max(mb)));
                    assert!(wp <= bp * (1.0 + 1e-12) && wr <= br * (1.0 + 1e-12));
                }
            }
        }
    }

    /// Common-mode errors never rotate the platform and sigma_r_mismatch =
    /// sigma_r / 2 (any design); for the midpoint architecture mismatches do
    /// not move P, and sigma_p_common = sigma_p.
    #[test]
    fn common_mode_translates_and_midpoint_mismatch_only_rotates() {
        for (offset, midpoint) in [(Vec3::zeros(), true), (Vec3::new(0.013, -0.021, 0.008), false)] {
            let d = crate::fixtures::reference_design(offset);
            assert_eq!(d.midpoint(), midpoint);
            for p in poses() {
                let r = crate::pose::evaluate(&d, &p);
                let c = coupled_indices(&r.jacobian).unwrap();
                let (sp, sr) = (r.position_indices.unwrap().sigma, r.rotation_indices.unwrap().sigma);
                assert!(c.sigma_r_common <= 1e-12 * sr, "{c:?}");
                assert!((c.sigma_r_mismatch - sr / 2.0).abs() <= 1e-12 * sr, "{c:?} vs {sr}");
                if midpoint {
                    assert!(c.sigma_p_mismatch <= 1e-12 * sp, "{c:?}");
                    assert!((c.sigma_p_common - sp).abs() <= 1e-12 * sp, "{c:?} vs {sp}");
                } else {
                    // an offset platform couples the mismatch into position
                    assert!(c.sigma_p_mismatch >= 1e-3 * sp, "{c:?}");
                }
            }
        }
    }

    /// The same facts for the nonlinear platform (direct kinematics), an
    /// independent route: common-mode length changes give a pose with no
    /// rotation (exactly: the parallelograms stay intact); a midpoint
    /// platform under a mismatch D moves P by O(D^2) only, while it turns
    /// by about sigma_r_mismatch-sized angles.
    #[test]
    fn nonlinear_platform_under_common_mode_and_mismatch_errors() {
        let opts = DkOptions::default();
        for (offset, midpoint) in [(Vec3::zeros(), true), (Vec3::new(0.013, -0.021, 0.008), false)] {
            let d = crate::fixtures::reference_design(offset);
            for p in poses() {
                let rho = crate::pose::cable_lengths(&d, &p);
                let r = crate::pose::evaluate(&d, &p);
                let c = coupled_indices(&r.jacobian).unwrap();
                let solve = |dl: [f64; 6]| {
                    let l: [f64; 6] = std::array::from_fn(|i| rho[i] + dl[i]);
                    let s = direct::solve(&d, &l, &p, &opts);
                    assert!(s.converged(), "{s:?}");
                    (s.position - p, s.rotation_vector())
                };
                let cable = |c: [f64; 3], m: [f64; 3]| -> [f64; 6] {
                    let mut dl = [0.0; 6];
                    for (k, &(i, j)) in PAIRS.iter().enumerate() {
                        dl[i] = c[k] + m[k] / 2.0;
                        dl[j] = c[k] - m[k] / 2.0;
                    }
                    dl
                };
                let size = d.scale();
                let delta = 1e-3 * size;
                let (dp, dphi) = solve(cable([delta, -0.6 * delta, 0.3 * delta], [0.0; 3]));
                assert!(dphi.norm() <= 1e-13, "common mode rotated by {dphi:?}");
                assert!(dp.norm() >= 0.1 * delta && dp.norm() <= c.sigma_p_common * delta * 1.01);
                if midpoint {
                    let mut ratios = Vec::new();
                    for rel in [1e-3, 1e-4] {
                        let delta = rel * size;
                        let (dp, dphi) = solve(cable([0.0; 3], [delta, -delta, 0.5 * delta]));
                        assert!(dphi.norm() >= 0.1 * c.sigma_r_mismatch * delta);
                        ratios.push(dp.norm() / (c.sigma_p_common * delta));
                    }
                    // second order: the ratio falls with D (10x, allow 5x)
                    assert!(ratios[0] <= 1e-2 && ratios[1] <= ratios[0] / 5.0, "{ratios:?}");
                }
            }
        }
    }
}
