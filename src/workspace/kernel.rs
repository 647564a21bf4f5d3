//! The workspace kernel: sigma_p, sigma_r, singularities and both tension
//! margins for a row of grid points (x varying, y and z fixed), one SIMD
//! register of poses at a time.
//!
//! Tensions come from J_p alone: every wrench the cables must supply has zero
//! moment (centre of mass at P), so tau = J^T W = J_p^T f (eq. 2 with
//! J = M^-T). Over the wrench set's vertices f = (m + dm)(a + g z_hat) the
//! extreme tensions of cable i have a closed form (see
//! [`crate::workspace::feasibility::closed_form_margin_from_jp`]):
//! (m + dm)(c_iz g -+ (|c_ix| a_x + |c_iy| a_y + |c_iz| a_z)), extremised over
//! the two payload endpoints.

use crate::design::Design;
use crate::kernel::batch::{run_at, BatchOp};
use crate::kernel::lanes::{Lane, Lanes, V3};
use crate::kernel::sensitivity::{general_with_columns, midpoint_with_columns, KernelDesign, PairColumns};
use crate::kernel::{detected_level, SensitivityKernel, SimdLevel};
use crate::pose::SingularFlags;
use crate::workspace::task::Requirement;

/// Per-design, per-requirement constants of the workspace kernel.
#[derive(Debug, Clone, Copy)]
pub struct WorkspaceKernel {
    consts: KernelDesign,
    midpoint: bool,
    /// m g, N
    weight: f64,
    /// m + payload low / high, kg
    mass: [f64; 2],
    gravity: f64,
    acceleration: [f64; 3],
    t_min: f64,
    t_max: f64,
}

/// One grid point's results. Margins are meaningless where `singular.any()`.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct PointResult {
    /// sigma_p (+inf where infinite)
    pub sigma_p: f64,
    /// sigma_r (+inf where infinite), rad per design unit
    pub sigma_r: f64,
    /// singularities
    pub singular: SingularFlags,
    /// min_i tau_i under gravity alone, N (> 0: in the static equilibrium workspace)
    pub min_tension: f64,
    /// the requirement's margin t, N (>= 0: wrench-feasible)
    pub margin: f64,
}

/// Output columns of one row.
pub struct RowOut<'a> {
    /// sigma_p per point
    pub sigma_p: &'a mut [f64],
    /// sigma_r per point
    pub sigma_r: &'a mut [f64],
    /// <= 0 where actuation-singular (only the sign is meaningful, see
    /// [`crate::kernel::sensitivity::KernelOut`])
    pub actuation: &'a mut [f64],
    /// <= 0 where constraint-singular (only the sign is meaningful)
    pub constraint: &'a mut [f64],
    /// gravity-only min tension
    pub min_tension: &'a mut [f64],
    /// requirement margin
    pub margin: &'a mut [f64],
}

impl WorkspaceKernel {
    /// Precompute for a design and a requirement.
    pub fn new(design: &Design, req: &Requirement) -> Self {
        let s = SensitivityKernel::new(design);
        WorkspaceKernel {
            consts: *s.consts(),
            midpoint: s.is_midpoint(),
            weight: design.weight(),
            mass: [
                req.wrench.mass + req.wrench.payload[0],
                req.wrench.mass + req.wrench.payload[1],
            ],
            gravity: req.wrench.gravity,
            acceleration: req.wrench.acceleration,
            t_min: req.limits.min,
            t_max: req.limits.max,
        }
    }

    #[inline(always)]
    fn lanes<T: Lane>(&self, p: V3<T>) -> [T; 6] {
        let (o, c) = if self.midpoint {
            midpoint_with_columns(&self.consts, p)
        } else {
            general_with_columns(&self.consts, p)
        };
        let (sew, margin) = self.margins(&c, p.x);
        [o.sigma_p, o.sigma_r, o.actuation, o.constraint, sew, margin]
    }

    /// Gravity-only minimum tension and the requirement's margin.
    #[inline(always)]
    fn margins<T: Lane>(&self, c: &PairColumns<T>, like: T) -> (T, T) {
        let half = c.scale * like.splat_like(0.5);
        let weight = like.splat_like(self.weight);
        let g = like.splat_like(self.gravity);
        let ax = like.splat_like(self.acceleration[0]);
        let ay = like.splat_like(self.acceleration[1]);
        let az = like.splat_like(self.acceleration[2]);
        let (m0, m1) = (like.splat_like(self.mass[0]), like.splat_like(self.mass[1]));
        let (t_min, t_max) = (like.splat_like(self.t_min), like.splat_like(self.t_max));
        let mut sew = like.splat_like(f64::INFINITY);
        let mut margin = like.splat_like(f64::INFINITY);
        for k in 0..3 {
            let (s, o) = (c.same[k], c.opposite[k]);
            for col in [
                s - o,
                V3 {
                    x: s.x + o.x,
                    y: s.y + o.y,
                    z: s.z + o.z,
                },
            ] {
                let (cx, cy, cz) = (col.x * half, col.y * half, col.z * half);
                sew = sew.min(weight * cz);
                let spread = cx.abs() * ax + cy.abs() * ay + cz.abs() * az;
                let low = cz * g - spread;
                let high = cz * g + spread;
                let lo = (m0 * low).min(m1 * low);
                let hi = (m0 * high).max(m1 * high);
                margin = margin.min((lo - t_min).min(t_max - hi));
            }
        }
        (sew, margin)
    }

    /// One point, scalar arithmetic.
    pub fn eval(&self, x: f64, y: f64, z: f64) -> PointResult {
        let r = self.lanes(V3 { x, y, z });
        PointResult {
            sigma_p: r[0],
            sigma_r: r[1],
            singular: SingularFlags {
                actuation: r[2] <= 0.0,
                constraint: r[3] <= 0.0,
            },
            min_tension: r[4],
            margin: r[5],
        }
    }

    /// A row of points `(xs[i], y, z)` at the best SIMD level.
    pub fn eval_row(&self, xs: &[f64], y: f64, z: f64, out: RowOut<'_>) {
        self.eval_row_at(detected_level(), xs, y, z, out)
    }

    /// A row of points at a chosen level (downgraded to one the CPU has).
    pub fn eval_row_at(&self, level: SimdLevel, xs: &[f64], y: f64, z: f64, out: RowOut<'_>) {
        let n = xs.len();
        assert!(
            [
                out.sigma_p.len(),
                out.sigma_r.len(),
                out.actuation.len(),
                out.constraint.len()
            ]
            .iter()
            .chain([out.min_tension.len(), out.margin.len()].iter())
            .all(|&l| l == n),
            "row outputs must match the row length"
        );
        run_at(
            level,
            RowOp {
                kernel: self,
                xs,
                y,
                z,
                out,
            },
        )
    }
}

struct RowOp<'a> {
    kernel: &'a WorkspaceKernel,
    xs: &'a [f64],
    y: f64,
    z: f64,
    out: RowOut<'a>,
}

impl BatchOp for RowOp<'_> {
    fn run_portable(self) {
        let o = self.out;
        for (i, &x) in self.xs.iter().enumerate() {
            let r = self.kernel.lanes(V3 {
                x,
                y: self.y,
                z: self.z,
            });
            o.sigma_p[i] = r[0];
            o.sigma_r[i] = r[1];
            o.actuation[i] = r[2];
            o.constraint[i] = r[3];
            o.min_tension[i] = r[4];
            o.margin[i] = r[5];
        }
    }
}

impl pulp::WithSimd for RowOp<'_> {
    type Output = ();

    #[inline(always)]
    fn with_simd<S: pulp::Simd>(self, simd: S) {
        let (xh, xt) = S::as_simd_f64s(self.xs);
        let o = self.out;
        let cols: [&mut [f64]; 6] = [o.sigma_p, o.sigma_r, o.actuation, o.constraint, o.min_tension, o.margin];
        let [c0, c1, c2, c3, c4, c5] = cols.map(|c| S::as_mut_simd_f64s(c));
        let lanes = |v| Lanes { simd, v };
        let (y, z) = (lanes(simd.splat_f64s(self.y)), lanes(simd.splat_f64s(self.z)));
        for (r, &x) in xh.iter().enumerate() {
            let v = self.kernel.lanes(V3 { x: lanes(x), y, z });
            c0.0[r] = v[0].v;
            c1.0[r] = v[1].v;
            c2.0[r] = v[2].v;
            c3.0[r] = v[3].v;
            c4.0[r] = v[4].v;
            c5.0[r] = v[5].v;
        }
        if !xt.is_empty() {
            let v = self.kernel.lanes(V3 {
                x: lanes(simd.partial_load_f64s(xt)),
                y,
                z,
            });
            simd.partial_store_f64s(c0.1, v[0].v);
            simd.partial_store_f64s(c1.1, v[1].v);
            simd.partial_store_f64s(c2.1, v[2].v);
            simd.partial_store_f64s(c3.1, v[3].v);
            simd.partial_store_f64s(c4.1, v[4].v);
            simd.partial_store_f64s(c5.1, v[5].v);
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::bench::reference_design;
    use crate::design::Vec3;
    use crate::pose::evaluate;
    use crate::workspace::feasibility::TensionLimits;

    /// Margin by brute force: tau_k = J_p^T f_k at every vertex.
    fn brute_margin(jp: &nalgebra::Matrix3x6<f64>, req: &Requirement) -> f64 {
        let mut t = f64::INFINITY;
        for f in req.wrench.vertex_forces() {
            let tau = jp.transpose() * f;
            for &x in tau.iter() {
                t = t.min(x - req.limits.min).min(req.limits.max - x);
            }
        }
        t
    }

    #[test]
    fn kernel_matches_reference_path_with_limits_and_wrench_set() {
        for offset in [Vec3::zeros(), Vec3::new(0.013, -0.021, 0.008)] {
            let d = reference_design(offset);
            let mut req = Requirement::static_equilibrium(&d);
            req.limits = TensionLimits { min: 0.5, max: 25.0 };
            req.wrench.payload = [0.0, 2.0];
            req.wrench.acceleration = [0.5, 0.4, 1.0];
            let k = WorkspaceKernel::new(&d, &req);
            let xs: Vec<f64> = (0..37).map(|i| -0.9 + 0.05 * i as f64).collect();
            let (mut in_sew, mut feasible) = (0, 0);
            for level in [SimdLevel::Avx512, SimdLevel::Avx2, SimdLevel::Portable] {
                for z in [-0.2, -0.6, -1.3] {
                    let mut cols: [Vec<f64>; 6] = std::array::from_fn(|_| vec![0.0; xs.len()]);
                    let [a, b, c, e, f, g] = &mut cols;
                    k.eval_row_at(
                        level,
                        &xs,
                        0.1,
                        z,
                        RowOut {
                            sigma_p: a,
                            sigma_r: b,
                            actuation: c,
                            constraint: e,
                            min_tension: f,
                            margin: g,
                        },
                    );
                    for (i, &x) in xs.iter().enumerate() {
                        let r = evaluate(&d, &Vec3::new(x, 0.1, z));
                        let one = k.eval(x, 0.1, z);
                        assert_eq!(one.singular, r.singular);
                        assert!((cols[0][i] - one.sigma_p).abs() <= 1e-12 * one.sigma_p);
                        if r.singular.any() {
                            continue;
                        }
                        assert_eq!(cols[4][i] > 0.0, r.in_sew, "{x} {z}");
                        let tau = r.tensions.unwrap();
                        let min_tau = tau.iter().copied().fold(f64::INFINITY, f64::min);
                        assert!((cols[4][i] - min_tau).abs() <= 1e-9 * (1.0 + min_tau.abs()));
                        let bm = brute_margin(&r.jacobian.j_p.unwrap(), &req);
                        assert!(
                            (cols[5][i] - bm).abs() <= 1e-9 * (1.0 + bm.abs()),
                            "{} vs {bm}",
                            cols[5][i]
                        );
                        in_sew += r.in_sew as usize;
                        feasible += (bm >= 0.0) as usize;
                    }
                }
            }
            assert!(in_sew > 0 && feasible > 0 && feasible < in_sew, "{in_sew} {feasible}");
        }
    }
}
