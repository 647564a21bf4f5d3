//! sigma_p and sigma_r of one lane-set of poses, without forming J.
//!
//! Both kernels work on the unnormalised cable vectors l_k = A*_k - p: every
//! column of J for pair k is the same expression in l_k scaled by rho_k
//! (eqs. 8-10 are homogeneous in each e_k), so no vector is normalised and
//! only three square roots and two reciprocals are taken per pose.
//!
//! The 32 sign vectors collapse by the pair structure: for pair k the two
//! columns enter J_p s as sigma_k (c_i + c_j) (equal signs) or
//! sigma_k (c_j - c_i) (opposite signs), so sigma_p^2 is the largest of 8
//! choices of |u_1 +- u_2 +- u_3|^2; J_r s = sum (s_i - s_j) r_k, so sigma_r is
//! twice the largest |r_1 +- r_2 +- r_3|. The last two signs are folded in
//! closed form by [`max_signed_sum_sq`].

use super::lanes::{Lane, V3};

/// Per-design constants of the kernels (reusable across all poses).
#[derive(Debug, Clone, Copy)]
pub struct KernelDesign {
    /// A*_k (pair exit points), design unit.
    pub a_star: [[f64; 3]; 3],
    /// b_i, design unit.
    pub b: [[f64; 3]; 6],
    /// actuation tolerance on |det M_sup|.
    pub tol_actuation: f64,
    /// constraint tolerance times |d_12||d_34||d_56| (threshold on |pi_A|).
    pub tol_constraint_pi_a: f64,
}

/// Kernel output for a lane-set: sigmas are +inf where infinite; `actuation`
/// and `constraint` are <= 0 where that singularity holds.
#[derive(Debug, Clone, Copy)]
pub struct KernelOut<T> {
    /// sigma_p = |J_p|_(inf,2), dimensionless
    pub sigma_p: T,
    /// sigma_r = |J_r|_(inf,2), rad per design unit
    pub sigma_r: T,
    /// |det L| - tol rho_1 rho_3 rho_5 (<= 0: actuation-singular)
    pub actuation: T,
    /// |pi_A~| - tol |d||d||d| rho_1 rho_3 rho_5 (<= 0: constraint-singular)
    pub constraint: T,
}

/// max over s2, s3 in {-1, 1} of |u1 + s2 u2 + s3 u3|^2, given
/// n = |u1|^2 + |u2|^2 + |u3|^2, a = u1.u2, b = u1.u3, c = u2.u3:
/// with s2 = +1 the best is a + |b + c|, with s2 = -1 it is -a + |b - c|.
#[inline(always)]
pub fn max_signed_sum_sq<T: Lane>(n: T, a: T, b: T, c: T) -> T {
    n + T::splat(2.0) * (a + (b + c).abs()).max(-a + (b - c).abs())
}

#[inline(always)]
fn cables<T: Lane>(k: &KernelDesign, p: &V3<T>) -> ([V3<T>; 3], [T; 3]) {
    let l = [0, 1, 2].map(|i| V3::<T>::splat(k.a_star[i]).sub(*p));
    let rho = l.map(|v| v.dot(v).sqrt());
    (l, rho)
}

/// lambda_e (eq. 6), unnormalised: [l_3 x l_5, l_5 x l_1, l_1 x l_3]
/// (the paper's lambda_35, lambda_51, lambda_13), and det L = l_1 . l_3 x l_5.
#[inline(always)]
fn lambdas<T: Lane>(l: &[V3<T>; 3]) -> ([V3<T>; 3], T) {
    let lam = [l[1].cross(l[2]), l[2].cross(l[0]), l[0].cross(l[1])];
    let det = l[0].dot(lam[0]);
    (lam, det)
}

#[inline(always)]
fn sigma_r_from<T: Lane>(v: &[V3<T>; 3]) -> T {
    max_signed_sum_sq(
        v[0].dot(v[0]) + v[1].dot(v[1]) + v[2].dot(v[2]),
        v[0].dot(v[1]),
        v[0].dot(v[2]),
        v[1].dot(v[2]),
    )
}

/// sigma_p, sigma_r of a general design by eqs. (8)-(10), unnormalised.
#[inline(always)]
pub fn general<T: Lane>(k: &KernelDesign, p: V3<T>) -> KernelOut<T> {
    let (l, rho) = cables(k, &p);
    let (lam, det_l) = lambdas(&l);
    // pi~_i = l_k x b_i = rho_k pi_i (eq. 6)
    let pt: [V3<T>; 6] = std::array::from_fn(|i| l[i / 2].cross(V3::splat(k.b[i])));
    let p12 = pt[0].sub(pt[1]);
    let p34 = pt[2].sub(pt[3]);
    let p56 = pt[4].sub(pt[5]);
    // (9a)-(9c)
    let jr = [p56.cross(p34), p12.cross(p56), p34.cross(p12)];
    let pa = -p12.dot(jr[0]); // pi_A~ = pi_12 . pi_34 x pi_56
    let c12 = pt[0].cross(pt[1]);
    let c34 = pt[2].cross(pt[3]);
    let c56 = pt[4].cross(pt[5]);
    // the scalar triple products of (8a), (8c), (8e)
    let t1 = p56.dot(c34);
    let t2 = -p34.dot(c56);
    let t3 = pt[1].dot(jr[0]);
    let t4 = p12.dot(c56);
    let t5 = -p56.dot(c12);
    let t6 = pt[3].dot(jr[1]);
    let t7 = p34.dot(c12);
    let t8 = -p12.dot(c34);
    let t9 = pt[5].dot(jr[2]);
    // J~_p of the first cable of each pair: (8a), (8c), (8e)
    let lin = |a: V3<T>, x: T, b: V3<T>, y: T, c: V3<T>, z: T| V3 {
        x: a.x * x + b.x * y + c.x * z,
        y: a.y * x + b.y * y + c.y * z,
        z: a.z * x + b.z * y + c.z * z,
    };
    let jp = [
        lin(lam[1], t1, lam[2], t2, lam[0], t3),
        lin(lam[2], t4, lam[0], t5, lam[1], t6),
        lin(lam[0], t7, lam[1], t8, lam[2], t9),
    ];
    let inv_pa = T::splat(1.0) / pa;
    let two_inv_pa = T::splat(2.0) * inv_pa;
    // candidates per pair, times det L: equal signs rho lambda, opposite signs
    // rho (lambda - 2 J~_p / pi_A~) (from 8b, 8d, 8f)
    let u: [[V3<T>; 2]; 3] =
        std::array::from_fn(|i| [lam[i].scale(rho[i]), lam[i].comb(rho[i], jp[i], rho[i] * two_inv_pa)]);
    let n: [[T; 2]; 3] = u.map(|ui| ui.map(|v| v.dot(v)));
    let mut best = T::splat(0.0);
    for c0 in 0..2 {
        for c1 in 0..2 {
            let g01 = u[0][c0].dot(u[1][c1]);
            for c2 in 0..2 {
                let s = max_signed_sum_sq(
                    n[0][c0] + n[1][c1] + n[2][c2],
                    g01,
                    u[0][c0].dot(u[2][c2]),
                    u[1][c1].dot(u[2][c2]),
                );
                best = best.max(s);
            }
        }
    }
    let rho3 = rho[0] * rho[1] * rho[2];
    let actuation = det_l.abs() - T::splat(k.tol_actuation) * rho3;
    let constraint = pa.abs() - T::splat(k.tol_constraint_pi_a) * rho3;
    let sigma_p = best.sqrt() / det_l.abs();
    let v = [0, 1, 2].map(|i| jr[i].scale(rho[i]));
    let sigma_r = T::splat(2.0) * sigma_r_from(&v).sqrt() * inv_pa.abs();
    let inf = T::splat(f64::INFINITY);
    let zero = T::splat(0.0);
    KernelOut {
        sigma_p: constraint.select_le(zero, inf, actuation.select_le(zero, inf, sigma_p)),
        sigma_r: constraint.select_le(zero, inf, sigma_r),
        actuation,
        constraint,
    }
}

/// sigma_p = |M_sup^-T|_(inf,2) and sigma_r = |A'^-T|_(inf,2) of a midpoint
/// design (eqs. 15, 17, 18), unnormalised.
#[inline(always)]
pub fn midpoint<T: Lane>(k: &KernelDesign, p: V3<T>) -> KernelOut<T> {
    let (l, rho) = cables(k, &p);
    let (lam, det_l) = lambdas(&l);
    let h = [0, 1, 2].map(|i| lam[i].scale(rho[i]));
    let sigma_p = sigma_r_from(&h).sqrt() / det_l.abs();
    // A'~ = [pi~_1, pi~_3, pi~_5]; row k of A'^-1 is rho_k q_k / det A'~
    let pt = [0, 1, 2].map(|i| l[i].cross(V3::splat(k.b[2 * i])));
    let q = [pt[1].cross(pt[2]), pt[2].cross(pt[0]), pt[0].cross(pt[1])];
    let det_a = pt[0].dot(q[0]);
    let v = [0, 1, 2].map(|i| q[i].scale(rho[i]));
    let sigma_r = sigma_r_from(&v).sqrt() / det_a.abs();
    let rho3 = rho[0] * rho[1] * rho[2];
    let actuation = det_l.abs() - T::splat(k.tol_actuation) * rho3;
    // pi_A = 8 det A' (Appendix)
    let constraint = T::splat(8.0) * det_a.abs() - T::splat(k.tol_constraint_pi_a) * rho3;
    let inf = T::splat(f64::INFINITY);
    let zero = T::splat(0.0);
    KernelOut {
        sigma_p: actuation.select_le(zero, inf, sigma_p),
        sigma_r: constraint.select_le(zero, inf, sigma_r),
        actuation,
        constraint,
    }
}
