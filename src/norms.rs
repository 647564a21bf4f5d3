//! Matrix norms of the Jacobian blocks: the induced (inf,2) norm that defines
//! the sensitivities (eq. 13), and the spectral and inf norms of the bounds (14).
//!
//! All functions take fixed-size nalgebra matrices and allocate nothing.

use nalgebra::{Matrix3, Matrix3x6, SMatrix, SVector};

/// An induced (inf,2) norm and one sign vector that attains it.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Inf2<const C: usize = 6> {
    /// max over s in {-1,1}^C of |M s|_2 (eq. 13).
    pub value: f64,
    /// A maximising sign vector, with s_1 = +1 (s and -s tie). Not unique in
    /// symmetric designs.
    pub maximiser: [f64; C],
}

/// |M|_(inf,2) of an R x C matrix (eq. 13; C = 6 cables, or C = 3 motors of
/// coupled pairs): the largest |M s|_2 over the 2^(C-1) sign vectors with
/// s_1 = +1, visited in Gray-code order so that each step adds or subtracts
/// one column (twice) instead of a full product.
pub fn norm_inf2<const R: usize, const C: usize>(m: &SMatrix<f64, R, C>) -> Inf2<C> {
    let mut s = [1.0f64; C];
    let mut v: SVector<f64, R> = m.column_sum();
    let mut best = v.norm_squared();
    let mut best_s = s;
    for step in 1u32..1 << (C - 1) {
        // Gray code: step t flips bit trailing_zeros(t); columns 1..C-1 flip.
        let c = step.trailing_zeros() as usize + 1;
        s[c] = -s[c];
        v += m.column(c) * (2.0 * s[c]);
        let n = v.norm_squared();
        if n > best {
            best = n;
            best_s = s;
        }
    }
    Inf2 {
        value: best.sqrt(),
        maximiser: best_s,
    }
}

/// |M|_(inf,2) by brute force over all 2^C sign vectors with a full product
/// each time. Independent check of [`norm_inf2`]; not for hot paths.
pub fn norm_inf2_brute_force<const R: usize, const C: usize>(m: &SMatrix<f64, R, C>) -> f64 {
    (0u32..1 << C)
        .map(|bits| {
            let s = SVector::<f64, C>::from_fn(|i, _| if bits >> i & 1 == 1 { -1.0 } else { 1.0 });
            (m * s).norm()
        })
        .fold(0.0, f64::max)
}

/// Largest singular value |M|_2 of a 3 x 6 block, from the eigenvalues of
/// the 3 x 3 Gram matrix M M^T (bounds 14a).
pub fn spectral_norm(m: &Matrix3x6<f64>) -> f64 {
    let g: Matrix3<f64> = m * m.transpose();
    let ev = g.symmetric_eigenvalues();
    ev.max().max(0.0).sqrt()
}

/// |M|_inf, the largest absolute row sum (bounds 14b).
pub fn inf_norm<const R: usize>(m: &SMatrix<f64, R, 6>) -> f64 {
    (0..R).map(|r| m.row(r).abs().sum()).fold(0.0, f64::max)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn sample() -> Matrix3x6<f64> {
        Matrix3x6::from_fn(|r, c| ((r * 7 + c * 3) as f64 * 0.37).sin() * (1.0 + c as f64))
    }

    #[test]
    fn gray_walk_matches_brute_force_and_maximiser_attains_it() {
        let m = sample();
        let n = norm_inf2(&m);
        assert!((n.value - norm_inf2_brute_force(&m)).abs() <= 1e-12 * n.value);
        let s = SVector::<f64, 6>::from(n.maximiser);
        assert!(((m * s).norm() - n.value).abs() <= 1e-12 * n.value);
        assert_eq!(n.maximiser[0], 1.0);
    }

    #[test]
    fn three_column_walk_matches_brute_force() {
        let m = sample();
        let m3: SMatrix<f64, 3, 3> = m.fixed_columns::<3>(2).into_owned();
        let n = norm_inf2(&m3);
        assert!((n.value - norm_inf2_brute_force(&m3)).abs() <= 1e-12 * n.value);
        assert!(((m3 * SVector::<f64, 3>::from(n.maximiser)).norm() - n.value).abs() <= 1e-12 * n.value);
    }

    #[test]
    fn single_row_norm_is_absolute_sum() {
        let m = sample();
        let row: SMatrix<f64, 1, 6> = m.fixed_rows::<1>(2).into_owned();
        let n = norm_inf2(&row).value;
        assert!((n - row.abs().sum()).abs() < 1e-12 * n);
    }

    #[test]
    fn spectral_matches_svd() {
        let m = sample();
        let svd = m.svd(false, false);
        let s = svd.singular_values.max();
        assert!((spectral_norm(&m) - s).abs() < 1e-12 * s);
    }
}
