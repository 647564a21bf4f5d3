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

use rayon::prelude::*;

use super::batch::{run_at, BatchOp, Exec, Positions, SensitivityKernel, CHUNK};
use super::interference::{min_cable_distance_sq, CableConsts};
use super::lanes::{Lane, Lanes, V3};
use super::sensitivity::{cable_vectors, general_with_columns, midpoint_with_columns, KernelDesign, PairColumns};
use crate::design::Design;
use crate::pose::SingularFlags;
use crate::task::Requirement;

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
    /// also compute the tolerance indices (else they are NaN)
    tolerance: bool,
    /// also compute the smallest cable-cable distance (else it is NaN)
    interference: bool,
    /// the cable-distance kernel's constants
    cables: CableConsts,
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
    /// |det M_sup| (eq. 7a): the clearance from plane Pi, dimensionless, in [0, 1]
    pub det_m_sup: f64,
    /// |pi_A| / (|d_12||d_34||d_56|) (eq. 7b): the clearance from quadric
    /// Sigma, dimensionless, in [0, 1]
    pub pi_a_ratio: f64,
    /// the smallest distance between two of the six cables, design unit
    /// (+inf unless the kernel is built [`WorkspaceKernel::with_interference`])
    pub cable_distance: f64,
}

impl PointResult {
    /// In the static equilibrium workspace: not singular, and every tension
    /// under gravity alone > 0.
    #[inline]
    pub fn in_sew(&self) -> bool {
        !self.singular.any() && self.min_tension > 0.0
    }

    /// Wrench-feasible: not singular, and the requirement's margin >= 0 (an
    /// unsolved, NaN, margin is not).
    #[inline]
    pub fn wrench_feasible(&self) -> bool {
        !self.singular.any() && self.margin >= 0.0
    }
}

/// Output columns of a batch of points (a grid row or a list of positions),
/// one slice per quantity, all as long as the batch.
pub(crate) struct Columns<'a> {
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
    /// |det M_sup|
    pub det_m_sup: &'a mut [f64],
    /// |pi_A| / (|d_12||d_34||d_56|)
    pub pi_a_ratio: &'a mut [f64],
    /// the smallest cable-cable distance
    pub cable_distance: &'a mut [f64],
    /// 2 |J_r W|_(inf,2)
    pub tolerance_worst: &'a mut [f64],
    /// sqrt(2/3) |J_r|_F
    pub tolerance_rms: &'a mut [f64],
}

/// How many columns [`Columns`] has (the kernel's outputs per point).
const OUTPUTS: usize = 11;

/// The columns written by every kernel; the optional ones (cable distance,
/// tolerance indices) follow in [`Columns`] order.
const ALWAYS: usize = 8;

impl<'a> Columns<'a> {
    /// The columns in kernel order (the order of [`WorkspaceKernel::lanes`]).
    fn into_array(self) -> [&'a mut [f64]; OUTPUTS] {
        [
            self.sigma_p,
            self.sigma_r,
            self.actuation,
            self.constraint,
            self.min_tension,
            self.margin,
            self.det_m_sup,
            self.pi_a_ratio,
            self.cable_distance,
            self.tolerance_worst,
            self.tolerance_rms,
        ]
    }

    /// The first `mid` points' columns and the rest's.
    fn split_at(self, mid: usize) -> (Self, Self) {
        let [a, b, c, d, e, f, g, h, x, i, j] = self.into_array().map(|col| col.split_at_mut(mid));
        (
            Columns {
                sigma_p: a.0,
                sigma_r: b.0,
                actuation: c.0,
                constraint: d.0,
                min_tension: e.0,
                margin: f.0,
                det_m_sup: g.0,
                pi_a_ratio: h.0,
                cable_distance: x.0,
                tolerance_worst: i.0,
                tolerance_rms: j.0,
            },
            Columns {
                sigma_p: a.1,
                sigma_r: b.1,
                actuation: c.1,
                constraint: d.1,
                min_tension: e.1,
                margin: f.1,
                det_m_sup: g.1,
                pi_a_ratio: h.1,
                cable_distance: x.1,
                tolerance_worst: i.1,
                tolerance_rms: j.1,
            },
        )
    }

    fn check(&self, n: usize) {
        let lens = [
            self.sigma_p.len(),
            self.sigma_r.len(),
            self.actuation.len(),
            self.constraint.len(),
            self.min_tension.len(),
            self.margin.len(),
            self.det_m_sup.len(),
            self.pi_a_ratio.len(),
            self.cable_distance.len(),
            self.tolerance_worst.len(),
            self.tolerance_rms.len(),
        ];
        assert!(
            lens.iter().all(|&l| l == n),
            "output columns must match the batch length"
        );
    }
}

/// The columns of [`ColumnBuffer::read`]: the kernel's outputs but the
/// tolerance indices, one slice per quantity, all of one length.
pub(crate) struct ReadColumns<'a> {
    /// sigma_p
    pub sigma_p: &'a [f64],
    /// sigma_r
    pub sigma_r: &'a [f64],
    /// <= 0 where actuation-singular
    pub actuation: &'a [f64],
    /// <= 0 where constraint-singular
    pub constraint: &'a [f64],
    /// gravity-only min tension, N
    pub min_tension: &'a [f64],
    /// requirement margin, N
    pub margin: &'a [f64],
    /// |det M_sup|
    pub det_m_sup: &'a [f64],
    /// |pi_A| / (|d_12||d_34||d_56|)
    pub pi_a_ratio: &'a [f64],
    /// the smallest cable-cable distance, design unit
    pub cable_distance: &'a [f64],
}

/// Owned output columns for batches of up to `len` points, allocated once
/// and reused (per thread) across batches and designs.
#[derive(Debug, Clone, Default)]
pub(crate) struct ColumnBuffer {
    cols: [Vec<f64>; OUTPUTS],
}

impl ColumnBuffer {
    /// Room for `n` points.
    pub fn with_len(n: usize) -> Self {
        ColumnBuffer {
            // the optional columns until a kernel writes them: no cable
            // distance (+inf), tolerance indices NaN
            cols: std::array::from_fn(|k| {
                vec![
                    match k {
                        _ if k < ALWAYS => 0.0,
                        ALWAYS => f64::INFINITY,
                        _ => f64::NAN,
                    };
                    n
                ]
            }),
        }
    }

    /// Points it holds.
    pub fn len(&self) -> usize {
        self.cols[0].len()
    }

    /// The first `n` entries of every column, for the kernel to write.
    pub fn columns(&mut self, n: usize) -> Columns<'_> {
        let [a, b, c, d, e, f, g, h, x, i, j] = &mut self.cols;
        Columns {
            sigma_p: &mut a[..n],
            sigma_r: &mut b[..n],
            actuation: &mut c[..n],
            constraint: &mut d[..n],
            min_tension: &mut e[..n],
            margin: &mut f[..n],
            det_m_sup: &mut g[..n],
            pi_a_ratio: &mut h[..n],
            cable_distance: &mut x[..n],
            tolerance_worst: &mut i[..n],
            tolerance_rms: &mut j[..n],
        }
    }

    /// Point `i` as written by the kernel.
    #[inline]
    pub fn point(&self, i: usize) -> PointResult {
        let c = &self.cols;
        PointResult {
            sigma_p: c[0][i],
            sigma_r: c[1][i],
            singular: SingularFlags {
                actuation: c[2][i] <= 0.0,
                constraint: c[3][i] <= 0.0,
            },
            min_tension: c[4][i],
            margin: c[5][i],
            det_m_sup: c[6][i],
            pi_a_ratio: c[7][i],
            cable_distance: c[ALWAYS][i],
        }
    }

    /// The first `n` entries of the columns every kernel writes, read-only.
    pub fn read(&self, n: usize) -> ReadColumns<'_> {
        let c = &self.cols;
        ReadColumns {
            sigma_p: &c[0][..n],
            sigma_r: &c[1][..n],
            actuation: &c[2][..n],
            constraint: &c[3][..n],
            min_tension: &c[4][..n],
            margin: &c[5][..n],
            det_m_sup: &c[6][..n],
            pi_a_ratio: &c[7][..n],
            cable_distance: &c[ALWAYS][..n],
        }
    }

    /// Store `p` as point `i`, as the kernel would have written it (a
    /// singularity as 0, else 1, in its column).
    pub fn set_point(&mut self, i: usize, p: &PointResult) {
        let flag = |singular: bool| if singular { 0.0 } else { 1.0 };
        let values = [
            p.sigma_p,
            p.sigma_r,
            flag(p.singular.actuation),
            flag(p.singular.constraint),
            p.min_tension,
            p.margin,
            p.det_m_sup,
            p.pi_a_ratio,
            p.cable_distance,
        ];
        for (col, v) in self.cols.iter_mut().zip(values) {
            col[i] = v;
        }
    }

    /// Replace point `i`'s requirement margin (by another solver's).
    #[inline]
    pub fn set_margin(&mut self, i: usize, margin: f64) {
        self.cols[5][i] = margin;
    }

    /// Point `i`'s tolerance indices: 2 |J_r W|_(inf,2), the first-order
    /// worst rotation per unit placement bound E, and sqrt(2/3) |J_r|_F, the
    /// RMS one over uniform placements (both rad per design unit, +inf where
    /// sigma_r is). Written only by a kernel built
    /// [`WorkspaceKernel::with_tolerance`]; NaN in a fresh buffer.
    #[inline]
    pub fn tolerance(&self, i: usize) -> (f64, f64) {
        (self.cols[9][i], self.cols[10][i])
    }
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
            tolerance: false,
            interference: false,
            cables: CableConsts::new(&design.b().map(|b| (b * s.consts().inv_size).into())),
        }
    }

    /// The same kernel computing the tolerance indices too (two more output
    /// columns; without them the batch entry leaves those columns alone).
    pub fn with_tolerance(mut self) -> Self {
        self.tolerance = true;
        self
    }

    /// True when built [`WorkspaceKernel::with_tolerance`].
    pub fn computes_tolerance(&self) -> bool {
        self.tolerance
    }

    /// The same kernel computing the smallest distance between two cables
    /// too (one more output column; without it the batch entry leaves that
    /// column alone).
    pub fn with_interference(mut self) -> Self {
        self.interference = true;
        self
    }

    /// True when built [`WorkspaceKernel::with_interference`].
    pub fn computes_interference(&self) -> bool {
        self.interference
    }

    /// Which of the [`OUTPUTS`] columns a batch writes.
    #[inline(always)]
    fn stored(&self) -> [bool; OUTPUTS] {
        let mut out = [true; OUTPUTS];
        out[ALWAYS] = self.interference;
        out[ALWAYS + 1] = self.tolerance;
        out[ALWAYS + 2] = self.tolerance;
        out
    }

    /// Every output of one register of poses, in [`Columns`] order.
    #[inline(always)]
    fn lanes<T: Lane>(&self, p: V3<T>) -> [T; OUTPUTS] {
        let (o, c) = if self.midpoint {
            midpoint_with_columns(&self.consts, p, self.tolerance)
        } else {
            general_with_columns(&self.consts, p, self.tolerance)
        };
        let (sew, margin) = self.margins(&c, p.x);
        let cable_distance = if self.interference {
            let l = cable_vectors(&self.consts, &p);
            min_cable_distance_sq(&self.cables, &l).sqrt() * p.x.splat_like(1.0 / self.consts.inv_size)
        } else {
            p.x.splat_like(f64::INFINITY)
        };
        [
            o.sigma_p,
            o.sigma_r,
            o.actuation,
            o.constraint,
            sew,
            margin,
            o.det_m_sup,
            o.pi_a_ratio,
            cable_distance,
            o.tolerance_worst,
            o.tolerance_rms,
        ]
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
    pub(crate) fn eval(&self, x: f64, y: f64, z: f64) -> PointResult {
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
            det_m_sup: r[6],
            pi_a_ratio: r[7],
            cable_distance: r[ALWAYS],
        }
    }

    /// A batch of points, run as `exec` says: at its level (downgraded to
    /// one the CPU has), on the calling thread or across the rayon pool. The
    /// summaries run one grid row per call on the calling thread (rows in
    /// parallel), the optimiser's task evaluator lists of points (designs in
    /// parallel). Panics when a column's length is not the batch's.
    pub(crate) fn eval_batch(&self, exec: Exec, points: Points<'_>, out: Columns<'_>) {
        out.check(points.len());
        let level = exec.simd_level();
        if !exec.parallel {
            return run_at(
                level,
                PointsOp {
                    kernel: self,
                    input: points,
                    out,
                },
            );
        }
        let (mut points, mut out) = (points, out);
        let mut chunks = Vec::with_capacity(points.len().div_ceil(CHUNK));
        while points.len() > CHUNK {
            let (p, rest) = points.split_at(CHUNK);
            let (o, rest_out) = out.split_at(CHUNK);
            chunks.push((p, o));
            (points, out) = (rest, rest_out);
        }
        chunks.push((points, out));
        chunks.into_par_iter().for_each(|(input, out)| {
            run_at(
                level,
                PointsOp {
                    kernel: self,
                    input,
                    out,
                },
            )
        });
    }
}

/// The points of a workspace batch: a grid row (x varying, y and z fixed) or
/// a list of positions.
#[derive(Debug, Clone, Copy)]
pub(crate) enum Points<'a> {
    /// the points `(xs[i], y, z)`
    Row {
        /// x of each point
        xs: &'a [f64],
        /// y of every point
        y: f64,
        /// z of every point
        z: f64,
    },
    /// positions in structure-of-arrays layout
    List(Positions<'a>),
}

impl Points<'_> {
    /// Number of points.
    pub fn len(&self) -> usize {
        match self {
            Points::Row { xs, .. } => xs.len(),
            Points::List(p) => p.len(),
        }
    }

    /// The first `mid` points and the rest.
    fn split_at(self, mid: usize) -> (Self, Self) {
        match self {
            Points::Row { xs, y, z } => {
                let (a, b) = xs.split_at(mid);
                (Points::Row { xs: a, y, z }, Points::Row { xs: b, y, z })
            }
            Points::List(p) => {
                let ((x0, x1), (y0, y1), (z0, z1)) = (p.x.split_at(mid), p.y.split_at(mid), p.z.split_at(mid));
                (
                    Points::List(Positions { x: x0, y: y0, z: z0 }),
                    Points::List(Positions { x: x1, y: y1, z: z1 }),
                )
            }
        }
    }
}

struct PointsOp<'a> {
    kernel: &'a WorkspaceKernel,
    input: Points<'a>,
    out: Columns<'a>,
}

impl BatchOp for PointsOp<'_> {
    fn run_portable(self) {
        let mut o = self.out.into_array();
        for i in 0..o[0].len() {
            let p = match self.input {
                Points::Row { xs, y, z } => V3 { x: xs[i], y, z },
                Points::List(pos) => V3 {
                    x: pos.x[i],
                    y: pos.y[i],
                    z: pos.z[i],
                },
            };
            let r = self.kernel.lanes(p);
            for ((col, v), keep) in o.iter_mut().zip(r).zip(self.kernel.stored()) {
                if keep {
                    col[i] = v;
                }
            }
        }
    }
}

/// Store one register of every output the kernel writes (`keep`) at
/// register index `r` of the heads.
#[inline(always)]
fn store_full<S: pulp::Simd>(
    heads: &mut [&mut [S::f64s]; OUTPUTS],
    r: usize,
    v: &[Lanes<S>; OUTPUTS],
    keep: &[bool; OUTPUTS],
) {
    for k in 0..OUTPUTS {
        if keep[k] {
            heads[k][r] = v[k].v;
        }
    }
}

impl pulp::WithSimd for PointsOp<'_> {
    type Output = ();

    #[inline(always)]
    fn with_simd<S: pulp::Simd>(self, simd: S) {
        let [c0, c1, c2, c3, c4, c5, c6, c7, c8, c9, c10] = self.out.into_array();
        let (h0, t0) = S::as_mut_simd_f64s(c0);
        let (h1, t1) = S::as_mut_simd_f64s(c1);
        let (h2, t2) = S::as_mut_simd_f64s(c2);
        let (h3, t3) = S::as_mut_simd_f64s(c3);
        let (h4, t4) = S::as_mut_simd_f64s(c4);
        let (h5, t5) = S::as_mut_simd_f64s(c5);
        let (h6, t6) = S::as_mut_simd_f64s(c6);
        let (h7, t7) = S::as_mut_simd_f64s(c7);
        let (h8, t8) = S::as_mut_simd_f64s(c8);
        let (h9, t9) = S::as_mut_simd_f64s(c9);
        let (h10, t10) = S::as_mut_simd_f64s(c10);
        let mut heads = [h0, h1, h2, h3, h4, h5, h6, h7, h8, h9, h10];
        let tails = [t0, t1, t2, t3, t4, t5, t6, t7, t8, t9, t10];
        let lanes = |v| Lanes { simd, v };
        let keep = self.kernel.stored();
        // the tail point (partial register), if any
        let tail = match self.input {
            Points::Row { xs, y, z } => {
                let (xh, xt) = S::as_simd_f64s(xs);
                let (y, z) = (lanes(simd.splat_f64s(y)), lanes(simd.splat_f64s(z)));
                for (r, &x) in xh.iter().enumerate() {
                    let v = self.kernel.lanes(V3 { x: lanes(x), y, z });
                    store_full(&mut heads, r, &v, &keep);
                }
                (!xt.is_empty()).then(|| V3 {
                    x: lanes(simd.partial_load_f64s(xt)),
                    y,
                    z,
                })
            }
            Points::List(pos) => {
                let (xh, xt) = S::as_simd_f64s(pos.x);
                let (yh, yt) = S::as_simd_f64s(pos.y);
                let (zh, zt) = S::as_simd_f64s(pos.z);
                for r in 0..xh.len() {
                    let p = V3 {
                        x: lanes(xh[r]),
                        y: lanes(yh[r]),
                        z: lanes(zh[r]),
                    };
                    let v = self.kernel.lanes(p);
                    store_full(&mut heads, r, &v, &keep);
                }
                (!xt.is_empty()).then(|| V3 {
                    x: lanes(simd.partial_load_f64s(xt)),
                    y: lanes(simd.partial_load_f64s(yt)),
                    z: lanes(simd.partial_load_f64s(zt)),
                })
            }
        };
        if let Some(p) = tail {
            let v = self.kernel.lanes(p);
            for ((t, x), keep) in tails.into_iter().zip(v).zip(keep) {
                if keep {
                    simd.partial_store_f64s(t, x.v);
                }
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::design::Vec3;
    use crate::fixtures::reference_design;
    use crate::kernel::SimdLevel;
    use crate::pose::evaluate;
    use crate::task::TensionLimits;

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

    /// Every field of a point, bit for bit (NaN included).
    fn bits((p, t): &(PointResult, (f64, f64, f64))) -> ([u64; 9], SingularFlags) {
        let f = [
            p.sigma_p,
            p.sigma_r,
            p.min_tension,
            p.margin,
            p.det_m_sup,
            p.pi_a_ratio,
            t.0,
            t.1,
            t.2,
        ];
        (f.map(f64::to_bits), p.singular)
    }

    /// The one batch entry gives the same results for every execution
    /// option on the same points: at each SIMD level, serial and parallel, a
    /// grid row and the same points as a list agree bit for bit (the pool
    /// only splits the batch); `level: None` is the detected level; every
    /// level agrees with the portable one to rounding, singularity flags
    /// exactly. Rows longer than two parallel chunks, not a whole number of
    /// registers: one below plane Pi (regular), one in it (singular), and a
    /// slanted line through it as a list.
    #[test]
    fn every_execution_option_gives_the_same_results() {
        use crate::kernel::batch::CHUNK;
        use crate::kernel::detected_level;
        let d = reference_design(Vec3::new(0.013, -0.021, 0.008));
        let mut req = Requirement::static_equilibrium(d.mass(), d.gravity());
        req.limits = TensionLimits { min: 0.5, max: 25.0 };
        req.wrench.payload = [0.0, 2.0];
        req.wrench.acceleration = [0.5, 0.4, 1.0];
        let k = WorkspaceKernel::new(&d, &req).with_tolerance().with_interference();
        let n = 2 * CHUNK + 37;
        let z_pi = d.a_star()[0].z;
        let xs: Vec<f64> = (0..n).map(|i| -0.9 + 1.8 * i as f64 / (n - 1) as f64).collect();
        let ys: Vec<f64> = xs.iter().map(|x| 0.1 - 0.2 * x).collect();
        let zs: Vec<f64> = xs.iter().map(|x| z_pi + 0.05 - 0.5 * (x + 0.9)).collect();
        for (y, z) in [(0.1, -0.8), (-0.2, z_pi)] {
            let list_ys = vec![y; n];
            let list_zs = vec![z; n];
            let inputs = [
                (Points::Row { xs: &xs, y, z }, "row"),
                (
                    Points::List(Positions::new(&xs, &list_ys, &list_zs)),
                    "the row as a list",
                ),
            ];
            // the point, then its tolerance indices and cable distance
            let run = |exec: Exec, points: Points<'_>| -> Vec<(PointResult, (f64, f64, f64))> {
                let mut buf = ColumnBuffer::with_len(points.len());
                k.eval_batch(exec, points, buf.columns(points.len()));
                (0..points.len())
                    .map(|i| {
                        let t = buf.tolerance(i);
                        (buf.point(i), (t.0, t.1, buf.point(i).cable_distance))
                    })
                    .collect()
            };
            let portable = run(Exec::serial_at(SimdLevel::Portable), inputs[0].0);
            let slanted = Points::List(Positions::new(&xs, &ys, &zs));
            let slanted_portable = run(Exec::serial_at(SimdLevel::Portable), slanted);
            for level in [
                Some(SimdLevel::Avx512),
                Some(SimdLevel::Avx2),
                Some(SimdLevel::Portable),
                None,
            ] {
                let serial = run(Exec { level, parallel: false }, inputs[0].0);
                for (points, what) in inputs {
                    for parallel in [false, true] {
                        let got = run(Exec { level, parallel }, points);
                        for (i, (a, b)) in got.iter().zip(&serial).enumerate() {
                            assert_eq!(bits(a), bits(b), "{level:?} parallel {parallel} {what}, point {i}");
                        }
                    }
                }
                let slanted_serial = run(Exec { level, parallel: false }, slanted);
                let slanted_parallel = run(Exec { level, parallel: true }, slanted);
                assert!(slanted_serial
                    .iter()
                    .zip(&slanted_parallel)
                    .all(|(a, b)| bits(a) == bits(b)));
                for ((a, ta), (b, tb)) in serial
                    .iter()
                    .zip(&portable)
                    .chain(slanted_serial.iter().zip(&slanted_portable))
                {
                    assert_eq!(a.singular, b.singular, "{level:?}");
                    let close = |u: f64, v: f64| u == v || (u - v).abs() <= 1e-9 * (1.0 + v.abs());
                    assert!(
                        close(a.sigma_p, b.sigma_p)
                            && close(a.sigma_r, b.sigma_r)
                            && (ta.2 - tb.2).abs() <= 1e-12
                            && close(ta.0, tb.0)
                            && close(ta.1, tb.1),
                        "{level:?} {a:?} {b:?}"
                    );
                    if !a.singular.any() {
                        assert!(
                            close(a.min_tension, b.min_tension) && close(a.margin, b.margin),
                            "{a:?} {b:?}"
                        );
                    }
                }
            }
            let best = run(Exec::SERIAL, inputs[0].0);
            let detected = run(Exec::serial_at(detected_level()), inputs[0].0);
            assert!(best.iter().zip(&detected).all(|(a, b)| bits(a) == bits(b)));
            let singular = portable
                .iter()
                .chain(&slanted_portable)
                .filter(|(p, _)| p.singular.any())
                .count();
            assert!(singular > 0 && singular < 2 * n, "{singular} singular points");
        }
    }

    /// The tolerance indices against the reference path: 2 |J_r W|_(inf,2)
    /// by the tolerance module's own sign enumeration over the full J_r, and
    /// sqrt(2/3) |J_r|_F from J_r's entries, on a midpoint and a general
    /// design, at every SIMD level; +inf exactly where sigma_r is.
    #[test]
    fn tolerance_indices_match_reference_path() {
        for offset in [Vec3::zeros(), Vec3::new(0.013, -0.021, 0.008)] {
            let d = reference_design(offset);
            let k = WorkspaceKernel::new(&d, &Requirement::static_equilibrium(d.mass(), d.gravity())).with_tolerance();
            let z_pi = d.a_star()[0].z;
            let xs: Vec<f64> = (0..29).map(|i| -0.7 + 0.05 * i as f64).collect();
            let mut checked = 0;
            for level in [SimdLevel::Avx512, SimdLevel::Avx2, SimdLevel::Portable] {
                for (y, z) in [(0.1, -0.3), (-0.25, -0.9), (0.0, z_pi)] {
                    let mut buf = ColumnBuffer::with_len(xs.len());
                    let row = Points::Row { xs: &xs, y, z };
                    k.eval_batch(Exec::serial_at(level), row, buf.columns(xs.len()));
                    // without the tolerance indices: the same points, and
                    // the tolerance columns left as they were
                    let mut plain = ColumnBuffer::with_len(xs.len());
                    let bare = WorkspaceKernel::new(&d, &Requirement::static_equilibrium(d.mass(), d.gravity()));
                    bare.eval_batch(Exec::serial_at(level), row, plain.columns(xs.len()));
                    for (i, &x) in xs.iter().enumerate() {
                        assert_eq!(format!("{:?}", plain.point(i)), format!("{:?}", buf.point(i)));
                        assert!(plain.tolerance(i).0.is_nan() && plain.tolerance(i).1.is_nan());
                        let p = Vec3::new(x, y, z);
                        let got = buf.point(i);
                        let (worst, rms_got) = buf.tolerance(i);
                        assert_eq!(worst.is_infinite(), got.sigma_r.is_infinite());
                        assert_eq!(rms_got.is_infinite(), got.sigma_r.is_infinite());
                        let Ok(first) = crate::pose::tolerance::first_order(&d, &p, 1.0) else {
                            continue;
                        };
                        let jr = evaluate(&d, &p).jacobian.j_r.unwrap();
                        let rms = (2.0f64 / 3.0).sqrt() * jr.norm();
                        let close = |a: f64, b: f64| (a - b).abs() <= 1e-9 * b;
                        assert!(close(worst, first.rotation_sensitivity), "{worst} {first:?}");
                        assert!(close(rms_got, rms), "{rms_got} {rms}");
                        // between the bounds of |J_r W| by sigma_r: 1 <= |e|_1 <= sqrt 3
                        assert!(worst >= 2.0 * got.sigma_r * (1.0 - 1e-12));
                        assert!(worst <= 2.0 * 3f64.sqrt() * got.sigma_r * (1.0 + 1e-12));
                        checked += 1;
                    }
                }
            }
            assert!(checked > 150, "{checked}");
        }
    }

    /// The smallest cable distance against the reference path (all 15
    /// segment pairs, each cable from its own points) at every SIMD level,
    /// on a midpoint and a general design, singular poses included; a kernel
    /// built without it leaves the column at +inf and every other one as it was.
    #[test]
    fn cable_distance_matches_reference_path() {
        for offset in [Vec3::zeros(), Vec3::new(0.013, -0.021, 0.008)] {
            let d = reference_design(offset);
            let req = Requirement::static_equilibrium(d.mass(), d.gravity());
            let (plain, k) = (
                WorkspaceKernel::new(&d, &req),
                WorkspaceKernel::new(&d, &req).with_interference(),
            );
            let xs: Vec<f64> = (0..41).map(|i| -1.0 + 0.05 * i as f64).collect();
            let mut close = 0;
            for level in [SimdLevel::Avx512, SimdLevel::Avx2, SimdLevel::Portable] {
                for (y, z) in [(0.1, -0.3), (-0.45, -1.1), (0.0, d.a_star()[0].z), (0.3, 0.4)] {
                    let row = Points::Row { xs: &xs, y, z };
                    let (mut with, mut without) = (ColumnBuffer::with_len(xs.len()), ColumnBuffer::with_len(xs.len()));
                    k.eval_batch(Exec::serial_at(level), row, with.columns(xs.len()));
                    plain.eval_batch(Exec::serial_at(level), row, without.columns(xs.len()));
                    for (i, &x) in xs.iter().enumerate() {
                        let want = crate::pose::interference::cable_clearance(&d, &Vec3::new(x, y, z)).distance;
                        let got = with.point(i).cable_distance;
                        assert!(
                            (got - want).abs() <= 1e-9 * d.scale(),
                            "{level:?} {x} {y} {z}: {got} vs {want}"
                        );
                        close += (want < 0.02) as usize;
                        let bare = without.point(i);
                        assert_eq!(bare.cable_distance, f64::INFINITY);
                        let same = PointResult {
                            cable_distance: got,
                            ..bare
                        };
                        assert_eq!(format!("{same:?}"), format!("{:?}", with.point(i)));
                    }
                }
            }
            assert!(close > 0, "no close approach checked");
        }
    }

    #[test]
    fn kernel_matches_reference_path_with_limits_and_wrench_set() {
        for offset in [Vec3::zeros(), Vec3::new(0.013, -0.021, 0.008)] {
            let d = reference_design(offset);
            let mut req = Requirement::static_equilibrium(d.mass(), d.gravity());
            req.limits = TensionLimits { min: 0.5, max: 25.0 };
            req.wrench.payload = [0.0, 2.0];
            req.wrench.acceleration = [0.5, 0.4, 1.0];
            let k = WorkspaceKernel::new(&d, &req);
            let xs: Vec<f64> = (0..37).map(|i| -0.9 + 0.05 * i as f64).collect();
            let (mut in_sew, mut feasible) = (0, 0);
            let mut clearance_range = (f64::INFINITY, 0.0f64);
            for level in [SimdLevel::Avx512, SimdLevel::Avx2, SimdLevel::Portable] {
                for z in [-0.2, -0.6, -1.3] {
                    let mut buf = ColumnBuffer::with_len(xs.len());
                    let row = Points::Row { xs: &xs, y: 0.1, z };
                    k.eval_batch(Exec::serial_at(level), row, buf.columns(xs.len()));
                    // the same points as a list of positions
                    let (ys, zs) = (vec![0.1; xs.len()], vec![z; xs.len()]);
                    let mut listed = ColumnBuffer::with_len(xs.len());
                    let list = Points::List(Positions::new(&xs, &ys, &zs));
                    k.eval_batch(Exec::serial_at(level), list, listed.columns(xs.len()));
                    let cols = &buf.cols;
                    for (i, &x) in xs.iter().enumerate() {
                        let r = evaluate(&d, &Vec3::new(x, 0.1, z));
                        let one = k.eval(x, 0.1, z);
                        assert_eq!(one.singular, r.singular);
                        assert_eq!(buf.point(i), listed.point(i));
                        let got = buf.point(i);
                        // clearances against the reference path's det(M_sup) and pi_A
                        let pi_ratio = r.pi_a.abs() / d.d_norm_product();
                        assert!((got.det_m_sup - r.det_m_sup.abs()).abs() <= 1e-12, "{got:?} {r:?}");
                        assert!((got.pi_a_ratio - pi_ratio).abs() <= 1e-12, "{got:?} {pi_ratio}");
                        clearance_range.0 = clearance_range.0.min(got.det_m_sup);
                        clearance_range.1 = clearance_range.1.max(got.pi_a_ratio);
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
            // the clearances compared above are not trivially 0 or 1
            assert!(
                clearance_range.0 < 0.5 && clearance_range.1 > 0.5,
                "{clearance_range:?}"
            );
        }
    }
}
