//! Direct kinematics: the full pose (position p, rotation R = exp(phi)) that
//! six cable lengths give (the paper's Sec. IV). rho_i(p, R) = |a_i - p -
//! R b_i| is solved for rho = L by Newton's method with Levenberg-Marquardt
//! damping. Its Jacobian with respect to (dp, dw), a small rotation applied
//! as R <- exp(dw) R, is -M^T, M the statics matrix (eq. 3) of the rotated
//! platform: columns [e_i; (R b_i) x e_i].
//!
//! Everything is fixed-size (no allocation per solve); [`solve_batch`] runs
//! many length sets in parallel. The core, [`solve_geometry`], takes the
//! twelve points alone ([`CableGeometry`]), so a robot off its nominal
//! geometry (manufacturing tolerances, [`crate::pose::tolerance`]) is solved
//! the same way.

use nalgebra::{Matrix6, Rotation3, Vector6};
use rayon::prelude::*;

use crate::design::{Design, Vec3, PAIRS};
use crate::pose::jacobian::m_matrix;

/// How a solve ended.
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Serialize, serde::Deserialize, schemars::JsonSchema)]
#[serde(rename_all = "kebab-case")]
pub enum DkStatus {
    /// every length matched to the tolerance
    Converged,
    /// the search stalled at a least-squares minimum whose lengths differ
    /// from the given ones: no pose (near the guess) realises them
    NoPose,
    /// the iteration cap was reached first
    MaxIterations,
}

/// Settings of the solver (defaults in [`crate::defaults`]).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct DkOptions {
    /// iteration cap
    pub max_iterations: usize,
    /// converged when max_i |rho_i - L_i| <= this times the design size
    pub tolerance: f64,
}

impl Default for DkOptions {
    fn default() -> Self {
        DkOptions {
            max_iterations: crate::defaults::DK_MAX_ITERATIONS,
            tolerance: crate::defaults::DK_TOLERANCE,
        }
    }
}

/// The pose found for one length set.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct DkSolution {
    /// position of P, design unit
    pub position: Vec3,
    /// the platform's orientation
    pub rotation: Rotation3<f64>,
    /// max_i |rho_i(pose) - L_i|, design unit
    pub residual: f64,
    /// Newton / Levenberg-Marquardt iterations taken
    pub iterations: usize,
    /// how the solve ended
    pub status: DkStatus,
}

impl DkSolution {
    /// The rotation vector phi (axis times angle, rad): R = exp(phi).
    pub fn rotation_vector(&self) -> Vec3 {
        rotation_vector(&self.rotation)
    }

    /// True when every length matched.
    pub fn converged(&self) -> bool {
        self.status == DkStatus::Converged
    }
}

/// log R: the rotation vector, accurate for small angles too (the angle
/// from atan2 of the skew and symmetric parts, not from acos of the trace,
/// which loses half the digits near 0).
pub fn rotation_vector(r: &Rotation3<f64>) -> Vec3 {
    let m = r.matrix();
    let w = 0.5 * Vec3::new(m[(2, 1)] - m[(1, 2)], m[(0, 2)] - m[(2, 0)], m[(1, 0)] - m[(0, 1)]);
    let (sin, cos) = (w.norm(), 0.5 * (m.trace() - 1.0));
    if cos < 0.0 && sin < 0.5 {
        // near pi the skew part vanishes: the axis from the symmetric part
        return r.scaled_axis();
    }
    if sin == 0.0 {
        return Vec3::zeros();
    }
    w * (sin.atan2(cos) / sin)
}

/// The points the direct kinematics needs, and nothing else: the six exit
/// points a_i (frame), the six attachment points b_i (platform frame, from
/// P) and the size the tolerance is relative to. `Copy` and on the stack, so
/// a perturbed robot (a built one, off its nominal geometry: manufacturing
/// tolerances) is solved without building a [`Design`] and without
/// allocating; the pairs need not be parallelograms.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct CableGeometry {
    /// exit points a_1..a_6, design unit
    pub a: [Vec3; 6],
    /// attachment points b_1..b_6 in the platform frame, design unit
    pub b: [Vec3; 6],
    /// the design size ([`Design::scale`]): the solver's tolerance is
    /// relative to it
    pub scale: f64,
}

impl CableGeometry {
    /// The nominal geometry of a design.
    pub fn of(design: &Design) -> Self {
        CableGeometry {
            a: *design.a(),
            b: *design.b(),
            scale: design.scale(),
        }
    }
}

/// The cable vectors a_i - p - R b_i of a pose, and the R b_i.
#[inline]
fn cable_vectors(g: &CableGeometry, p: &Vec3, r: &Rotation3<f64>) -> ([Vec3; 6], [Vec3; 6]) {
    let rb: [Vec3; 6] = std::array::from_fn(|i| r * g.b[i]);
    (std::array::from_fn(|i| g.a[i] - p - rb[i]), rb)
}

/// The cable lengths of a pose with rotation `r` (the inverse kinematics).
pub fn lengths(design: &Design, p: &Vec3, r: &Rotation3<f64>) -> [f64; 6] {
    lengths_of(&CableGeometry::of(design), p, r)
}

/// [`lengths`] of any cable geometry (e.g. a perturbed one).
pub fn lengths_of(g: &CableGeometry, p: &Vec3, r: &Rotation3<f64>) -> [f64; 6] {
    cable_vectors(g, p, r).0.map(|v| v.norm())
}

/// The position whose purely translational lengths |A*_k - p| are closest
/// (least squares) to the given ones: trilateration on the three pairs' mean
/// lengths, the solution below the exit points (the platform hangs from
/// them), refined by Gauss-Newton on all six.
pub fn translational_guess(design: &Design, l: &[f64; 6]) -> Vec3 {
    let s = design.a_star();
    let r: [f64; 3] = std::array::from_fn(|k| 0.5 * (l[PAIRS[k].0] + l[PAIRS[k].1]));
    let ex = (s[1] - s[0]).normalize();
    let d = (s[1] - s[0]).norm();
    let w = s[2] - s[0];
    let i = ex.dot(&w);
    let ey = (w - ex * i).normalize();
    let ez = ex.cross(&ey);
    let j = ey.dot(&w);
    let x = (r[0] * r[0] - r[1] * r[1] + d * d) / (2.0 * d);
    let y = (r[0] * r[0] - r[2] * r[2] + i * i + j * j) / (2.0 * j) - i * x / j;
    let h = (r[0] * r[0] - x * x - y * y).max(0.0).sqrt();
    let base = s[0] + ex * x + ey * y;
    // of the two mirror solutions the one below the exit points (on their
    // plane, h = 0, a step below it, where the least squares has a side)
    let below = if ez.z > 0.0 { -ez } else { ez };
    let mut p = base + below * h.max(1e-3 * design.scale());
    // Gauss-Newton on |A*_k - p| = L_i for all six cables, a step taken
    // only as far as it lowers the squared residual (lengths no pose has
    // must not send the guess away)
    let a_star: [Vec3; 6] = std::array::from_fn(|c| s[c / 2]);
    let cost = |p: &Vec3| (0..6).map(|c| ((a_star[c] - p).norm() - l[c]).powi(2)).sum::<f64>();
    let mut current = cost(&p);
    for _ in 0..30 {
        let mut jtj = nalgebra::Matrix3::zeros();
        let mut jtr = Vec3::zeros();
        for c in 0..6 {
            let v = a_star[c] - p;
            let n = v.norm();
            if n == 0.0 {
                continue;
            }
            let g = -v / n;
            jtj += g * g.transpose();
            jtr += g * (n - l[c]);
        }
        let Some(mut step) = jtj.lu().solve(&(-jtr)).filter(|s| s.iter().all(|v| v.is_finite())) else {
            break;
        };
        let mut moved = false;
        for _ in 0..40 {
            let trial = p + step;
            let c = cost(&trial);
            if c < current {
                (p, current, moved) = (trial, c, true);
                break;
            }
            step *= 0.5;
        }
        if !moved || step.norm() <= 1e-15 * design.scale() {
            break;
        }
    }
    p
}

/// Solve the direct kinematics for lengths `l` (design unit), starting at
/// position `start` with no rotation.
pub fn solve(design: &Design, l: &[f64; 6], start: &Vec3, opts: &DkOptions) -> DkSolution {
    solve_geometry(&CableGeometry::of(design), l, start, opts)
}

/// [`solve`] for any cable geometry: the core solver (no allocation).
pub fn solve_geometry(g: &CableGeometry, l: &[f64; 6], start: &Vec3, opts: &DkOptions) -> DkSolution {
    let target = Vector6::from_row_slice(l);
    let tol = opts.tolerance * g.scale;
    let mut p = *start;
    let mut rot = Rotation3::identity();
    let residual_of = |p: &Vec3, rot: &Rotation3<f64>| -> (Vector6<f64>, [Vec3; 6], [Vec3; 6]) {
        let (v, rb) = cable_vectors(g, p, rot);
        let rho = Vector6::from_fn(|i, _| v[i].norm());
        (rho - target, v, rb)
    };
    let (mut r, mut v, mut rb) = residual_of(&p, &rot);
    let mut cost = r.norm_squared();
    let mut lambda = 0.0f64;
    let mut status = DkStatus::MaxIterations;
    let mut iterations = 0;
    // once within the tolerance, up to POLISH more Newton steps while they
    // still lower the residual (quadratic convergence: to rounding)
    const POLISH: usize = 2;
    let mut polished = 0;
    let mut slow = 0;
    while iterations < opts.max_iterations {
        if r.amax() <= tol {
            if polished == POLISH {
                status = DkStatus::Converged;
                break;
            }
            polished += 1;
        }
        iterations += 1;
        // the lengths rho = r + L are at hand: e_i = v_i / rho_i
        let rho = r + target;
        let e: [Vec3; 6] = std::array::from_fn(|i| v[i] / rho[i]);
        // J = -M^T; Newton: M^T dx = r
        let mt: Matrix6<f64> = m_matrix(&rb, &e).transpose();
        // the normal equations, formed once per iteration if damping is needed
        let mut normal: Option<(Matrix6<f64>, Vector6<f64>)> = None;
        let mut accepted = false;
        for _ in 0..40 {
            let step = if lambda == 0.0 {
                mt.lu().solve(&r)
            } else {
                // (J^T J + lambda diag(J^T J)) dx = -J^T r, with J = -M^T
                let (jtj, jtr) = *normal.get_or_insert_with(|| (mt.transpose() * mt, mt.transpose() * r));
                let mut a = jtj;
                for k in 0..6 {
                    a[(k, k)] += lambda * jtj[(k, k)].max(1e-30);
                }
                a.cholesky().map(|c| c.solve(&jtr))
            };
            let Some(dx) = step.filter(|dx| dx.iter().all(|x| x.is_finite())) else {
                lambda = if lambda == 0.0 { 1e-6 } else { lambda * 10.0 };
                continue;
            };
            let np = p + Vec3::new(dx[0], dx[1], dx[2]);
            let nrot = Rotation3::new(Vec3::new(dx[3], dx[4], dx[5])) * rot;
            let (nr, nv, nrb) = residual_of(&np, &nrot);
            let ncost = nr.norm_squared();
            if ncost < cost || (ncost == cost && nr.amax() <= tol) {
                // a least-squares minimum is approached with ever smaller gains
                slow = if ncost > (1.0 - 1e-9) * cost { slow + 1 } else { 0 };
                (p, rot, r, v, rb, cost) = (np, nrot, nr, nv, nrb, ncost);
                lambda = if lambda <= 1e-6 { 0.0 } else { lambda / 10.0 };
                accepted = true;
                break;
            }
            lambda = if lambda == 0.0 { 1e-6 } else { lambda * 10.0 };
            if lambda > 1e12 {
                break;
            }
        }
        if accepted && slow >= 5 && r.amax() > tol {
            status = DkStatus::NoPose;
            break;
        }
        if !accepted {
            // no step lowers the residual: a least-squares minimum (or
            // rounding at the solution)
            status = if r.amax() <= tol {
                DkStatus::Converged
            } else {
                DkStatus::NoPose
            };
            break;
        }
    }
    if status == DkStatus::MaxIterations && r.amax() <= tol {
        status = DkStatus::Converged;
    }
    DkSolution {
        position: p,
        rotation: rot,
        residual: r.amax(),
        iterations,
        status,
    }
}

/// [`solve`] for many length sets in parallel (`start`: None for each
/// set's [`translational_guess`]); `out` as long as `lengths`.
pub fn solve_batch(
    design: &Design,
    lengths: &[[f64; 6]],
    start: Option<&Vec3>,
    opts: &DkOptions,
    out: &mut [DkSolution],
) {
    assert_eq!(lengths.len(), out.len(), "one solution per length set");
    let g = CableGeometry::of(design);
    out.par_iter_mut().zip(lengths.par_iter()).for_each(|(o, l)| {
        let s = start.copied().unwrap_or_else(|| translational_guess(design, l));
        *o = solve_geometry(&g, l, &s, opts);
    });
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn rotation_vectors_of_small_and_large_angles() {
        for phi in [
            Vec3::new(1e-9, -2e-9, 3e-10),
            Vec3::new(0.3, -0.2, 0.1),
            Vec3::new(0.0, 0.0, 3.1),
            Vec3::new(2.0, 1.0, -1.5).normalize() * (std::f64::consts::PI - 1e-5),
        ] {
            let back = rotation_vector(&Rotation3::new(phi));
            assert!(
                (back - phi).norm() <= 1e-15 + 1e-8 * phi.norm() * f64::from(phi.norm() > 3.0),
                "{phi:?}: {back:?}"
            );
        }
    }

    /// The lengths of a known pose, translational or rotated, give it back.
    #[test]
    fn round_trip_from_the_translational_guess() {
        let d = crate::fixtures::reference_design(Vec3::new(0.013, -0.021, 0.008));
        let opts = DkOptions::default();
        let mut worst: (f64, f64, usize) = (0.0, 0.0, 0);
        for k in 0..200 {
            let t = k as f64;
            let p = Vec3::new(
                0.3 * (0.7 * t).sin(),
                0.3 * (1.3 * t).cos(),
                -0.5 - 0.6 * (0.37 * t).sin().abs(),
            );
            let phi = if k % 4 == 0 {
                Vec3::zeros()
            } else {
                Vec3::new(0.1 * (2.1 * t).sin(), 0.1 * (1.7 * t).cos(), 0.15 * (0.9 * t).sin())
            };
            let rot = Rotation3::new(phi);
            let l = lengths(&d, &p, &rot);
            let s = solve(&d, &l, &translational_guess(&d, &l), &opts);
            assert!(s.converged(), "pose {k}: {s:?}");
            let ep = (s.position - p).norm() / d.scale();
            let er = (s.rotation.matrix() - rot.matrix()).norm() / std::f64::consts::SQRT_2;
            worst = (worst.0.max(ep), worst.1.max(er), worst.2.max(s.iterations));
            assert!(ep <= 1e-12 && er <= 1e-12, "pose {k}: position {ep:e}, rotation {er:e}");
        }
        eprintln!(
            "worst position {:e}, rotation {:e}, iterations {}",
            worst.0, worst.1, worst.2
        );
    }

    /// Whatever the iteration cap, the status says what the residual says:
    /// a solve stopped by the cap with every length matched to the
    /// tolerance is converged (the cap may fall in the polish steps), one
    /// stopped before is not; the converged solutions agree; and a solve
    /// takes min(cap, uncapped iterations) iterations.
    #[test]
    fn the_status_follows_the_residual_at_every_iteration_cap() {
        let d = crate::fixtures::reference_design(Vec3::new(0.013, -0.021, 0.008));
        let tol = DkOptions::default().tolerance * d.scale();
        for (p, phi) in [
            (Vec3::new(0.2, -0.1, -0.9), Vec3::new(0.08, -0.05, 0.12)),
            (Vec3::new(-0.25, 0.15, -0.6), Vec3::zeros()),
        ] {
            let l = lengths(&d, &p, &Rotation3::new(phi));
            // off the translational guess, so that it takes some iterations
            let guess = translational_guess(&d, &l) + Vec3::new(0.05, -0.04, 0.06);
            let full = solve(&d, &l, &guess, &DkOptions::default());
            // Newton steps to the tolerance, then the polish steps
            assert!(full.converged() && full.iterations > 2, "{full:?}");
            let (mut converged, mut not) = (0, 0);
            for cap in 0..=full.iterations + 2 {
                let opts = DkOptions {
                    max_iterations: cap,
                    ..DkOptions::default()
                };
                let s = solve(&d, &l, &guess, &opts);
                assert_eq!(s.converged(), s.residual <= tol, "cap {cap}: {s:?}");
                // the cap only stops the same path: it counts every
                // iteration taken and is never passed
                assert_eq!(s.iterations, cap.min(full.iterations), "cap {cap}: {s:?}");
                if s.converged() {
                    converged += 1;
                    assert!((s.position - p).norm() <= 1e-9 * d.scale(), "cap {cap}: {s:?}");
                } else {
                    not += 1;
                    assert_eq!(s.status, DkStatus::MaxIterations, "cap {cap}: {s:?}");
                }
            }
            // both kinds occur: the caps below the solution (0 at least) and
            // those at or past it
            assert!(converged > 0 && not > 0, "{converged} converged, {not} not");
        }
    }
}
