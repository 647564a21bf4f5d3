//! Sensitivity indices of one Jacobian block (Section III).

use nalgebra::{Matrix3x6, SMatrix};

use crate::norms::{inf_norm, norm_inf2, spectral_norm};

/// The indices of one 3 x 6 block J_x (x = p or r).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct BlockIndices {
    /// sigma_x = |J_x|_(inf,2) (eq. 13): worst |dx|_2 for |d rho_i| <= 1.
    pub sigma: f64,
    /// sigma_x,xy = |J_x,xy|_(inf,2), rows x and y (Section III-B).
    pub sigma_xy: f64,
    /// sigma_x,z = |J_x,z|_(inf,2), row z (Section III-B).
    pub sigma_z: f64,
    /// |J_x|_2, the largest singular value (bounds 14a).
    pub spectral: f64,
    /// |J_x|_inf, the largest absolute row sum (bounds 14b).
    pub inf: f64,
    /// A sign vector s (s_1 = +1) with |J_x s|_2 = sigma: the worst actuator
    /// error pattern.
    pub worst: [f64; 6],
}

/// Sensitivities, splits, norms and worst pattern of a block.
pub fn block_indices(j: &Matrix3x6<f64>) -> BlockIndices {
    let full = norm_inf2(j);
    let xy: SMatrix<f64, 2, 6> = j.fixed_rows::<2>(0).into_owned();
    let z: SMatrix<f64, 1, 6> = j.fixed_rows::<1>(2).into_owned();
    BlockIndices {
        sigma: full.value,
        sigma_xy: norm_inf2(&xy).value,
        sigma_z: z.abs().sum(),
        spectral: spectral_norm(j),
        inf: inf_norm(j),
        worst: full.maximiser,
    }
}
