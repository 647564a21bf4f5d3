//! sigma_p and sigma_r of one register of poses, without forming J.
//!
//! Both kernels work on the unnormalised cable vectors l_k = A*_k - p: every
//! column of J for pair k is the same expression in l_k scaled by rho_k
//! (eqs. 8-10 are homogeneous in each e_k), so no vector is normalised.
//!
//! Square roots and divisions run on the divider, the scarce unit, so with
//! AVX-512 all square roots go through [`Lane::rsqrt`] (an estimate refined
//! on the FMA ports): the midpoint form needs no division and the general
//! form one; other instruction sets use correctly rounded roots. The
//! measurements behind this are in docs/performance.md.
//!
//! The 32 sign vectors collapse by the pair structure: for pair k the two
//! columns enter J_p s as sigma_k (c_i + c_j) (equal signs) or
//! sigma_k (c_j - c_i) (opposite signs), so sigma_p^2 is the largest of 8
//! choices of |u_1 +- u_2 +- u_3|^2; J_r s = sum (s_i - s_j) r_k, so sigma_r is
//! twice the largest |r_1 +- r_2 +- r_3|. The last two signs are folded in
//! closed form by [`max_signed_sum_sq`].
//!
//! The tolerance indices come from the same fold: a placement error acts as
//! the length error g_i = e_i.(da_i - db_i), |g_i| <= 2 E |e_i|_1, and both
//! cables of a pair share e_k, so J_r W has the pair columns +-|e_k|_1 r_k:
//! replacing rho_k by |l_k|_1 in sigma_r's vectors gives |J_r W|_(inf,2);
//! |J_r|_F^2 = 2 sum |r_k|^2 is the fold's own sum of squares.

use super::lanes::{Lane, V3};

/// Per-design constants of the kernels (reusable across all poses).
///
/// Lengths are in units of the design size (`Design::scale` rounded to a
/// power of two, so the scaling is exact: the results are those of the
/// unscaled arithmetic, bit for bit, wherever that does not over- or
/// underflow). The kernels scale each position by `inv_size` first, so every
/// intermediate quantity is a power of (distance / design size) whatever the
/// unit or the size of the robot, and f64's range holds out to ~1e25 design
/// sizes.
#[derive(Debug, Clone, Copy)]
pub(crate) struct KernelDesign {
    /// 1 / design size (a power of two), per design unit.
    pub inv_size: f64,
    /// A*_k (pair exit points), design sizes.
    pub a_star: [[f64; 3]; 3],
    /// b_i of the first cable of each pair (b_1, b_3, b_5), design sizes.
    pub b_first: [[f64; 3]; 3],
    /// d_k = b_i - b_j, design sizes.
    pub d: [[f64; 3]; 3],
    /// m_k = (b_i + b_j) / 2, the segment midpoints relative to P, design sizes.
    pub segment_mid: [[f64; 3]; 3],
    /// actuation tolerance on |det M_sup| (dimensionless).
    pub tol_actuation: f64,
    /// constraint tolerance times |d_12||d_34||d_56| (threshold on |pi_A|),
    /// cubed design sizes.
    pub tol_constraint_pi_a: f64,
    /// a cable shorter than this is zero-length (both singularities), design sizes.
    pub zero_length: f64,
    /// 1 / (|d_12||d_34||d_56|), per cubed design size (normalises pi_A, eq. 7b).
    pub inv_d_norm_product: f64,
}

/// Kernel output for a lane-set: sigmas are +inf where infinite; `actuation`
/// and `constraint` are <= 0 where that singularity holds.
#[derive(Debug, Clone, Copy)]
pub(crate) struct KernelOut<T> {
    /// sigma_p = |J_p|_(inf,2), dimensionless
    pub sigma_p: T,
    /// sigma_r = |J_r|_(inf,2), rad per design unit
    pub sigma_r: T,
    /// min(|det L| - tol rho_1 rho_3 rho_5, shortest rho - zero length), in
    /// (cubed) design sizes: only its sign is meaningful (<= 0: actuation-singular)
    pub actuation: T,
    /// the same with |pi_A~| - tol |d||d||d| rho_1 rho_3 rho_5: only its sign
    /// is meaningful (<= 0: constraint-singular)
    pub constraint: T,
    /// |det M_sup| (eq. 7a), dimensionless, in [0, 1]: the clearance from
    /// plane Pi (0 where a cable has zero length)
    pub det_m_sup: T,
    /// |pi_A| / (|d_12||d_34||d_56|) (eq. 7b), dimensionless, in [0, 1]: the
    /// clearance from quadric Sigma (0 where a cable has zero length)
    pub pi_a_ratio: T,
    /// 2 |J_r W|_(inf,2), W = diag(|e_i|_1): the first-order worst rotation
    /// per unit placement bound E of the tolerance model
    /// ([`crate::pose::tolerance`]), rad per design unit (+inf where sigma_r
    /// is; NaN unless asked for)
    pub tolerance_worst: T,
    /// sqrt(2/3) |J_r|_F: the first-order root-mean-square rotation per unit
    /// E over uniform placements, rad per design unit (+inf where sigma_r
    /// is; NaN unless asked for)
    pub tolerance_rms: T,
}

/// |v|_1 = |v_x| + |v_y| + |v_z|.
#[inline(always)]
fn norm1<T: Lane>(v: V3<T>) -> T {
    v.x.abs() + v.y.abs() + v.z.abs()
}

/// |v_1|^2 + |v_2|^2 + |v_3|^2.
#[inline(always)]
fn sum_sq<T: Lane>(v: &[V3<T>; 3]) -> T {
    v[0].dot(v[0]) + v[1].dot(v[1]) + v[2].dot(v[2])
}

/// The clearances of [`KernelOut`] from |det L|, |pi_A~| (both times
/// rho_1 rho_3 rho_5, design sizes cubed), rho_1 rho_3 rho_5 and the
/// zero-length test `short` (<= 0: a cable of zero length). One reciprocal
/// square root, no division where the lane type has an estimate; callers that
/// do not read the clearances get this optimised away.
#[inline(always)]
fn clearances<T: Lane>(k: &KernelDesign, det_l: T, pi_a: T, rho3: T, short: T) -> (T, T) {
    let r2 = (rho3 * rho3).max(rho3.splat_like(TINY));
    let inv = if r2.has_rsqrt_estimate() {
        r2.rsqrt()
    } else {
        rho3.splat_like(1.0) / r2.sqrt()
    };
    let zero = rho3.splat_like(0.0);
    let det = short.select_le(zero, zero, (det_l.abs() * inv).min(rho3.splat_like(1.0)));
    let pi = short.select_le(
        zero,
        zero,
        (pi_a.abs() * inv * rho3.splat_like(k.inv_d_norm_product)).min(rho3.splat_like(1.0)),
    );
    (det, pi)
}

/// max over s2, s3 in {-1, 1} of |u1 + s2 u2 + s3 u3|^2, given
/// n = |u1|^2 + |u2|^2 + |u3|^2, a = u1.u2, b = u1.u3, c = u2.u3:
/// with s2 = +1 the best is a + |b + c|, with s2 = -1 it is -a + |b - c|.
#[inline(always)]
pub(crate) fn max_signed_sum_sq<T: Lane>(n: T, a: T, b: T, c: T) -> T {
    n.splat_like(2.0)
        .mul_add((a + (b + c).abs()).max(-a + (b - c).abs()), n)
}

// The kernels avoid closures and `array::map`/`from_fn`: those are separate
// functions that LLVM may leave un-inlined, compiled without the caller's
// target features.

/// l_k = A*_k - p, in design sizes: one FMA per coordinate.
#[inline(always)]
pub(crate) fn cable_vectors<T: Lane>(k: &KernelDesign, p: &V3<T>) -> [V3<T>; 3] {
    let s = p.x.splat_like(-k.inv_size);
    let cable = |a: [f64; 3]| V3 {
        x: p.x.mul_add(s, p.x.splat_like(a[0])),
        y: p.y.mul_add(s, p.x.splat_like(a[1])),
        z: p.z.mul_add(s, p.x.splat_like(a[2])),
    };
    [cable(k.a_star[0]), cable(k.a_star[1]), cable(k.a_star[2])]
}

#[inline(always)]
fn cables<T: Lane>(k: &KernelDesign, p: &V3<T>) -> ([V3<T>; 3], [T; 3]) {
    let l = cable_vectors(k, p);
    let rho = [length(l[0]), length(l[1]), length(l[2])];
    (l, rho)
}

/// The smallest positive f64 (subnormal): the clamp that keeps 0 * rsqrt(0)
/// = 0 * inf away while leaving every positive input, subnormals included,
/// unchanged (the AVX-512 estimate handles subnormals).
const TINY: f64 = f64::from_bits(1);

/// |v| through [`root`].
#[inline(always)]
fn length<T: Lane>(v: V3<T>) -> T {
    root(v.dot(v))
}

/// sqrt(x) for x >= 0: x / sqrt(x) through the estimate of [`Lane::rsqrt`]
/// where the lane type has one (0 for x = 0), else the correctly rounded root.
#[inline(always)]
fn root<T: Lane>(x: T) -> T {
    if x.has_rsqrt_estimate() {
        x * x.max(x.splat_like(TINY)).rsqrt()
    } else {
        x.sqrt()
    }
}

/// (sqrt(x1) / d1, sqrt(x2) / d2) for x >= 0, d > 0. With an rsqrt estimate,
/// x / sqrt(x d^2) each (no division; x d^2 must stay within f64's range),
/// else two square roots and one shared division.
#[inline(always)]
fn roots_over<T: Lane>(x1: T, d1: T, x2: T, d2: T) -> (T, T) {
    if x1.has_rsqrt_estimate() {
        let tiny = x1.splat_like(TINY);
        (
            x1 * (x1 * (d1 * d1)).max(tiny).rsqrt(),
            x2 * (x2 * (d2 * d2)).max(tiny).rsqrt(),
        )
    } else {
        let inv = x1.splat_like(1.0) / (d1 * d2);
        (x1.sqrt() * (d2 * inv), x2.sqrt() * (d1 * inv))
    }
}

/// a x + b y + c z for vectors a, b, c and lane scalars x, y, z.
#[inline(always)]
fn lin3<T: Lane>(a: V3<T>, x: T, b: V3<T>, y: T, c: V3<T>, z: T) -> V3<T> {
    V3 {
        x: a.x.mul_add(x, b.x.mul_add(y, c.x * z)),
        y: a.y.mul_add(x, b.y.mul_add(y, c.y * z)),
        z: a.z.mul_add(x, b.z.mul_add(y, c.z * z)),
    }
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
    max_signed_sum_sq(sum_sq(v), v[0].dot(v[1]), v[0].dot(v[2]), v[1].dot(v[2]))
}

/// sigma_p, sigma_r of a general design, unnormalised.
///
/// Uses the pair structure of M (eq. 3) directly: with T_k = tau_i + tau_j
/// and x_k = tau_i, M tau = W splits into M_sup T = F (eq. 4) and
/// D x = M_e - C T, where D = [d_k x e_k] (eq. 5 without diag(tau_tot),
/// det D = -pi_A) and C = [b_j x e_k]. Writing b_i, b_j = m_k +- d_k / 2, the
/// columns of J_p for pair k give sigma_k (c_i + c_j) = sigma_k (M_sup^-1)_k
/// (equal signs) and sigma_k (c_j - c_i) = 2 sigma_k (D^-1 M_m M_sup^-1)_k
/// (opposite signs) with M_m = [m_k x e_k]; J_r's are +-(D^-1)_k. This is
/// eqs. (8)-(10) rearranged (the reference path evaluates those literally)
/// with two 3 x 3 adjugates and no 6 x 6 algebra.
#[inline(always)]
pub(crate) fn general<T: Lane>(k: &KernelDesign, p: V3<T>) -> KernelOut<T> {
    general_with_columns(k, p, false).0
}

/// J_p of one register of poses by pairs: for pair k the columns are
/// c_i = scale (same_k - opposite_k) / 2 and c_j = scale (same_k + opposite_k) / 2
/// (so c_i + c_j = scale same_k, c_j - c_i = scale opposite_k). Meaningless
/// where the pose is singular.
#[derive(Debug, Clone, Copy)]
pub(crate) struct PairColumns<T> {
    /// the equal-signs candidate of each pair, unscaled
    pub same: [V3<T>; 3],
    /// the opposite-signs candidate of each pair, unscaled
    pub opposite: [V3<T>; 3],
    /// the common factor (signed)
    pub scale: T,
}

/// [`general`] together with the columns of J_p (for tensions, eq. 2 with
/// J = M^-T: tau = J_p^T f for a zero-moment wrench).
#[inline(always)]
pub(crate) fn general_with_columns<T: Lane>(
    k: &KernelDesign,
    p: V3<T>,
    tolerance: bool,
) -> (KernelOut<T>, PairColumns<T>) {
    let (l, rho) = cables(k, &p);
    let (lam, det_l) = lambdas(&l); // adj(L) rows, det L
                                    // D~ = [d_k x l_k] and its adjugate
    let dl = [
        V3::splat(p.x, k.d[0]).cross(l[0]),
        V3::splat(p.x, k.d[1]).cross(l[1]),
        V3::splat(p.x, k.d[2]).cross(l[2]),
    ];
    let adj_d = [dl[1].cross(dl[2]), dl[2].cross(dl[0]), dl[0].cross(dl[1])];
    let det_d = dl[0].dot(adj_d[0]); // = -rho_1 rho_3 rho_5 pi_A
                                     // M~_m = [m_k x l_k]
    let ml = [
        V3::splat(p.x, k.segment_mid[0]).cross(l[0]),
        V3::splat(p.x, k.segment_mid[1]).cross(l[1]),
        V3::splat(p.x, k.segment_mid[2]).cross(l[2]),
    ];
    // rows of adj(D~) M~_m adj(L)
    let mut y = [lam[0]; 3];
    for r in 0..3 {
        let x0 = adj_d[r].dot(ml[0]);
        let x1 = adj_d[r].dot(ml[1]);
        let x2 = adj_d[r].dot(ml[2]);
        y[r] = lin3(lam[0], x0, lam[1], x1, lam[2], x2);
    }
    // candidates per pair, times det L det D~
    let two = p.x.splat_like(2.0);
    let u = [
        [lam[0].scale(rho[0] * det_d), y[0].scale(two * rho[0])],
        [lam[1].scale(rho[1] * det_d), y[1].scale(two * rho[1])],
        [lam[2].scale(rho[2] * det_d), y[2].scale(two * rho[2])],
    ];
    let n = [
        [u[0][0].dot(u[0][0]), u[0][1].dot(u[0][1])],
        [u[1][0].dot(u[1][0]), u[1][1].dot(u[1][1])],
        [u[2][0].dot(u[2][0]), u[2][1].dot(u[2][1])],
    ];
    let g02 = [
        [u[0][0].dot(u[2][0]), u[0][0].dot(u[2][1])],
        [u[0][1].dot(u[2][0]), u[0][1].dot(u[2][1])],
    ];
    let g12 = [
        [u[1][0].dot(u[2][0]), u[1][0].dot(u[2][1])],
        [u[1][1].dot(u[2][0]), u[1][1].dot(u[2][1])],
    ];
    let mut best = p.x.splat_like(0.0);
    for c0 in 0..2 {
        for c1 in 0..2 {
            let g01 = u[0][c0].dot(u[1][c1]);
            let n01 = n[0][c0] + n[1][c1];
            for c2 in 0..2 {
                let s = max_signed_sum_sq(n01 + n[2][c2], g01, g02[c0][c2], g12[c1][c2]);
                best = best.max(s);
            }
        }
    }
    let rho3 = rho[0] * rho[1] * rho[2];
    let short = rho[0].min(rho[1]).min(rho[2]) - p.x.splat_like(k.zero_length);
    let actuation = (det_l.abs() - p.x.splat_like(k.tol_actuation) * rho3).min(short);
    let constraint = (det_d.abs() - p.x.splat_like(k.tol_constraint_pi_a) * rho3).min(short);
    // one division for both indices: the determinants are clamped to their
    // singularity thresholds first, so a zero one cannot turn the other,
    // finite index into 0 * inf (a clamped index is replaced by +inf below).
    // best grows like (distance / size)^12, det_d det_l like its 6th power.
    let dd_c = det_d.abs().max(p.x.splat_like(k.tol_constraint_pi_a) * rho3);
    let dl_c = det_l.abs().max(p.x.splat_like(k.tol_actuation) * rho3);
    let inv = p.x.splat_like(1.0) / (dd_c * dl_c);
    let sigma_p = root(best) * inv;
    let v = [adj_d[0].scale(rho[0]), adj_d[1].scale(rho[1]), adj_d[2].scale(rho[2])];
    // 2 / size: sigma_r per design unit
    let to_unit = p.x.splat_like(2.0 * k.inv_size);
    let sigma_r = to_unit * root(sigma_r_from(&v)) * (dl_c * inv);
    let (tolerance_worst, tolerance_rms) = if tolerance {
        // the columns of pair k weighted by |e_k|_1 = |l_k|_1 / rho_k
        let w = [
            adj_d[0].scale(norm1(l[0])),
            adj_d[1].scale(norm1(l[1])),
            adj_d[2].scale(norm1(l[2])),
        ];
        (
            two * (to_unit * root(sigma_r_from(&w)) * (dl_c * inv)),
            to_unit * root(sum_sq(&v) * p.x.splat_like(1.0 / 3.0)) * (dl_c * inv),
        )
    } else {
        let nan = p.x.splat_like(f64::NAN);
        (nan, nan)
    };
    let inf = p.x.splat_like(f64::INFINITY);
    let zero = p.x.splat_like(0.0);
    let (det_m_sup, pi_a_ratio) = clearances(k, det_l, det_d, rho3, short);
    let out = KernelOut {
        sigma_p: constraint.select_le(zero, inf, actuation.select_le(zero, inf, sigma_p)),
        sigma_r: constraint.select_le(zero, inf, sigma_r),
        actuation,
        constraint,
        det_m_sup,
        pi_a_ratio,
        tolerance_worst: constraint.select_le(zero, inf, tolerance_worst),
        tolerance_rms: constraint.select_le(zero, inf, tolerance_rms),
    };
    let columns = PairColumns {
        same: [u[0][0], u[1][0], u[2][0]],
        opposite: [u[0][1], u[1][1], u[2][1]],
        // 1 / (det L det D~) where the pose is regular (inv with its sign)
        scale: (det_l * det_d).select_le(p.x.splat_like(0.0), -inv, inv),
    };
    (out, columns)
}

/// sigma_p = |M_sup^-T|_(inf,2) and sigma_r = |A'^-T|_(inf,2) of a midpoint
/// design (eqs. 15, 17, 18), unnormalised.
#[inline(always)]
pub(crate) fn midpoint<T: Lane>(k: &KernelDesign, p: V3<T>) -> KernelOut<T> {
    midpoint_with_columns(k, p, false).0
}

/// [`midpoint`] together with the columns of J_p = M_sup^-T S / 2 (15a).
#[inline(always)]
pub(crate) fn midpoint_with_columns<T: Lane>(
    k: &KernelDesign,
    p: V3<T>,
    tolerance: bool,
) -> (KernelOut<T>, PairColumns<T>) {
    let (l, rho) = cables(k, &p);
    let (lam, det_l) = lambdas(&l);
    let h = [lam[0].scale(rho[0]), lam[1].scale(rho[1]), lam[2].scale(rho[2])];
    // A'~ = [pi~_1, pi~_3, pi~_5]; row k of A'^-1 is rho_k q_k / det A'~
    let pt = [
        l[0].cross(V3::splat(p.x, k.b_first[0])),
        l[1].cross(V3::splat(p.x, k.b_first[1])),
        l[2].cross(V3::splat(p.x, k.b_first[2])),
    ];
    let q = [pt[1].cross(pt[2]), pt[2].cross(pt[0]), pt[0].cross(pt[1])];
    let det_a = pt[0].dot(q[0]);
    let v = [q[0].scale(rho[0]), q[1].scale(rho[1]), q[2].scale(rho[2])];
    let rho3 = rho[0] * rho[1] * rho[2];
    // with AVX-512, no division: sqrt(x) / d = x / sqrt(x d^2) on the FMA
    // ports (x d^2 grows like (distance / size)^12). The determinants are
    // clamped to their singularity thresholds first, so a zero one cannot
    // produce 0 * inf (the clamped index is replaced by +inf below)
    let dl = det_l.abs().max(p.x.splat_like(k.tol_actuation) * rho3);
    let da = det_a.abs().max(p.x.splat_like(k.tol_constraint_pi_a / 8.0) * rho3);
    let (sigma_p, sigma_r) = roots_over(sigma_r_from(&h), dl, sigma_r_from(&v), da);
    let sigma_r = sigma_r * p.x.splat_like(k.inv_size); // per design unit
    let (tolerance_worst, tolerance_rms) = if tolerance {
        // the columns of pair k weighted by |e_k|_1 = |l_k|_1 / rho_k
        let w = [
            q[0].scale(norm1(l[0])),
            q[1].scale(norm1(l[1])),
            q[2].scale(norm1(l[2])),
        ];
        let third = p.x.splat_like(1.0 / 3.0);
        let (worst, rms) = roots_over(sigma_r_from(&w), da, sum_sq(&v) * third, da);
        (
            worst * p.x.splat_like(2.0 * k.inv_size),
            rms * p.x.splat_like(k.inv_size),
        )
    } else {
        let nan = p.x.splat_like(f64::NAN);
        (nan, nan)
    };
    let short = rho[0].min(rho[1]).min(rho[2]) - p.x.splat_like(k.zero_length);
    let actuation = (det_l.abs() - p.x.splat_like(k.tol_actuation) * rho3).min(short);
    // pi_A = 8 det A' (Appendix)
    let constraint = (p.x.splat_like(8.0) * det_a.abs() - p.x.splat_like(k.tol_constraint_pi_a) * rho3).min(short);
    let inf = p.x.splat_like(f64::INFINITY);
    let zero = p.x.splat_like(0.0);
    let (det_m_sup, pi_a_ratio) = clearances(k, det_l, p.x.splat_like(8.0) * det_a, rho3, short);
    let out = KernelOut {
        sigma_p: actuation.select_le(zero, inf, sigma_p),
        sigma_r: constraint.select_le(zero, inf, sigma_r),
        actuation,
        constraint,
        det_m_sup,
        pi_a_ratio,
        tolerance_worst: constraint.select_le(zero, inf, tolerance_worst),
        tolerance_rms: constraint.select_le(zero, inf, tolerance_rms),
    };
    let z = V3 {
        x: zero,
        y: zero,
        z: zero,
    };
    let columns = PairColumns {
        same: h,
        opposite: [z, z, z],
        scale: p.x.splat_like(1.0) / det_l,
    };
    (out, columns)
}
