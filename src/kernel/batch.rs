//! Batch evaluation of the sensitivity kernels: one SIMD register of poses at
//! a time (8 with AVX-512, 4 with AVX2), run-time dispatch on CPU features
//! through `pulp`, rayon across chunks.
//!
//! (Why `pulp` and not `multiversion`: docs/performance.md.)

use std::sync::OnceLock;

use rayon::prelude::*;
use serde::Serialize;

use super::lanes::{Lane, Lanes, Lanes2, V3};
use super::sensitivity::{general, midpoint, KernelDesign, KernelOut};
use crate::design::{Design, Vec3, PAIRS};
use crate::pose::SingularFlags;

/// sigma_p and sigma_r of one pose, from the batch kernels. Infinite indices
/// are `f64::INFINITY`, and `singular` says which singularity made them so.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct Sensitivity {
    /// sigma_p = |J_p|_(inf,2), dimensionless
    pub sigma_p: f64,
    /// sigma_r = |J_r|_(inf,2), rad per design unit
    pub sigma_r: f64,
    /// which singularities hold at the pose
    pub singular: SingularFlags,
}

/// The instruction set a batch runs on.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, serde::Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum SimdLevel {
    /// AVX-512F/VL/DQ: one lane-set per register
    Avx512,
    /// AVX2 + FMA: two registers per lane-set
    Avx2,
    /// whatever the build targets (SSE2 on x86_64)
    Portable,
}

/// The best level this CPU supports, detected once.
pub fn detected_level() -> SimdLevel {
    static LEVEL: OnceLock<SimdLevel> = OnceLock::new();
    *LEVEL.get_or_init(|| {
        #[cfg(target_arch = "x86_64")]
        {
            if pulp::x86::V4::try_new().is_some() {
                return SimdLevel::Avx512;
            }
            if pulp::x86::V3::try_new().is_some() {
                return SimdLevel::Avx2;
            }
        }
        SimdLevel::Portable
    })
}

/// How a batch runs: at which instruction set, and on the calling thread or
/// across the rayon pool (in chunks of 4096 poses). Both kernels take it
/// ([`SensitivityKernel::eval_batch`], and the workspace kernel inside the
/// crate); the pool only splits the batch, so a parallel run gives the serial
/// run's results at the same level, bit for bit.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub struct Exec {
    /// the instruction set, downgraded to the best one the CPU has; `None`:
    /// the best one ([`detected_level`])
    pub level: Option<SimdLevel>,
    /// across the rayon pool (false: on the calling thread)
    pub parallel: bool,
}

impl Exec {
    /// The calling thread at the best level (the default).
    pub const SERIAL: Exec = Exec {
        level: None,
        parallel: false,
    };

    /// The rayon pool at the best level.
    pub const PARALLEL: Exec = Exec {
        level: None,
        parallel: true,
    };

    /// The calling thread at `level`.
    pub fn serial_at(level: SimdLevel) -> Self {
        Exec {
            level: Some(level),
            parallel: false,
        }
    }

    /// The level asked for (run on the best level the CPU has at or below it).
    pub fn simd_level(self) -> SimdLevel {
        self.level.unwrap_or_else(detected_level)
    }
}

/// Positions in structure-of-arrays layout (the fast input of the batch
/// path): `x[i], y[i], z[i]` is pose i, design unit. All three the same length.
#[derive(Debug, Clone, Copy)]
pub struct Positions<'a> {
    /// x coordinates
    pub x: &'a [f64],
    /// y coordinates
    pub y: &'a [f64],
    /// z coordinates
    pub z: &'a [f64],
}

impl<'a> Positions<'a> {
    /// A view of three coordinate slices; panics if their lengths differ.
    pub fn new(x: &'a [f64], y: &'a [f64], z: &'a [f64]) -> Self {
        assert!(
            x.len() == y.len() && y.len() == z.len(),
            "x, y, z must have the same length"
        );
        Positions { x, y, z }
    }

    /// Number of poses.
    pub fn len(&self) -> usize {
        self.x.len()
    }

    /// True when there are no poses.
    pub fn is_empty(&self) -> bool {
        self.x.is_empty()
    }
}

/// Owned structure-of-arrays positions.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct PositionBuffer {
    /// x coordinates
    pub x: Vec<f64>,
    /// y coordinates
    pub y: Vec<f64>,
    /// z coordinates
    pub z: Vec<f64>,
}

impl PositionBuffer {
    /// Transpose a list of points.
    pub fn from_points(points: &[Vec3]) -> Self {
        PositionBuffer {
            x: points.iter().map(|p| p.x).collect(),
            y: points.iter().map(|p| p.y).collect(),
            z: points.iter().map(|p| p.z).collect(),
        }
    }

    /// A borrowed view.
    pub fn view(&self) -> Positions<'_> {
        Positions::new(&self.x, &self.y, &self.z)
    }
}

/// The poses of a sensitivity batch and where their results go, in either
/// layout; every output as long as its input.
#[derive(Debug)]
pub enum BatchIo<'a> {
    /// structure of arrays (the fast path)
    Soa(Positions<'a>, SensitivityColumns<'a>),
    /// array of structs: transposed in blocks of poses through stack buffers
    /// (no heap) onto the structure-of-arrays path
    Aos(&'a [Vec3], &'a mut [Sensitivity]),
}

/// Where the batch path writes, structure of arrays; every slice as long as
/// the positions.
#[derive(Debug)]
pub struct SensitivityColumns<'a> {
    /// sigma_p per pose (+inf where infinite)
    pub sigma_p: &'a mut [f64],
    /// sigma_r per pose (+inf where infinite)
    pub sigma_r: &'a mut [f64],
    /// singularity flags per pose
    pub singular: &'a mut [SingularFlags],
}

impl SensitivityColumns<'_> {
    fn check(&self, n: usize) {
        assert!(
            self.sigma_p.len() == n && self.sigma_r.len() == n && self.singular.len() == n,
            "output columns must have one entry per pose"
        );
    }
}

/// Owned batch results, structure of arrays.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct SensitivityBatch {
    /// sigma_p per pose (+inf where infinite)
    pub sigma_p: Vec<f64>,
    /// sigma_r per pose (+inf where infinite)
    pub sigma_r: Vec<f64>,
    /// singularity flags per pose
    pub singular: Vec<SingularFlags>,
}

impl SensitivityBatch {
    /// Room for `n` poses.
    pub fn with_len(n: usize) -> Self {
        SensitivityBatch {
            sigma_p: vec![0.0; n],
            sigma_r: vec![0.0; n],
            singular: vec![SingularFlags::default(); n],
        }
    }

    /// Mutable columns for the kernels.
    pub fn columns(&mut self) -> SensitivityColumns<'_> {
        SensitivityColumns {
            sigma_p: &mut self.sigma_p,
            sigma_r: &mut self.sigma_r,
            singular: &mut self.singular,
        }
    }

    /// Pose i.
    pub fn get(&self, i: usize) -> Sensitivity {
        Sensitivity {
            sigma_p: self.sigma_p[i],
            sigma_r: self.sigma_r[i],
            singular: self.singular[i],
        }
    }
}

/// A batch operation that runs at any SIMD level: pulp's [`pulp::WithSimd`]
/// for the vector levels, and a plain-f64 loop for the portable one.
pub(crate) trait BatchOp: pulp::WithSimd<Output = ()> {
    /// The portable path (one pose at a time in f64).
    fn run_portable(self);
}

/// Run `op` at `level`, downgraded to the best level this CPU has.
pub(crate) fn run_at<Op: BatchOp>(level: SimdLevel, op: Op) {
    #[cfg(target_arch = "x86_64")]
    {
        if level == SimdLevel::Avx512 {
            if let Some(simd) = pulp::x86::V4::try_new() {
                return pulp::Simd::vectorize(simd, op);
            }
        }
        if matches!(level, SimdLevel::Avx512 | SimdLevel::Avx2) {
            if let Some(simd) = pulp::x86::V3::try_new() {
                return pulp::Simd::vectorize(simd, op);
            }
        }
    }
    let _ = level;
    op.run_portable()
}

/// The per-design precomputation of the batch path: build once per design,
/// evaluate any number of poses.
#[derive(Debug, Clone, Copy)]
pub struct SensitivityKernel {
    consts: KernelDesign,
    midpoint: bool,
}

/// Poses per rayon task of a parallel batch ([`Exec::parallel`]): large
/// enough to amortise scheduling, small enough to balance two to a few dozen
/// threads.
pub(crate) const CHUNK: usize = 4096;

/// Poses per stack buffer when the array-of-structs API transposes.
const AOS_BLOCK: usize = 256;

impl SensitivityKernel {
    /// Precompute a design's constants. Midpoint designs get the 3 x 3
    /// closed forms of eq. (15).
    pub fn new(design: &Design) -> Self {
        Self::with_form(design, design.midpoint())
    }

    /// Precompute, choosing the form: `midpoint = false` forces the general
    /// form even on a midpoint design (for checks and benchmarks).
    /// Panics if `midpoint` is requested for a design that is not midpoint.
    pub fn with_form(design: &Design, midpoint: bool) -> Self {
        assert!(
            !midpoint || design.midpoint(),
            "midpoint form requested for a non-midpoint design"
        );
        // in units of the design size (see KernelDesign), rounded to a power
        // of two so that every scaling is exact
        let size = power_of_two_near(design.scale());
        let v = |x: &Vec3| [x.x / size, x.y / size, x.z / size];
        // |d_12||d_34||d_56| from the scaled d (the unscaled product can
        // underflow for a tiny design)
        let d_norm_product: f64 = design.d().iter().map(|d| (d / size).norm()).product();
        SensitivityKernel {
            consts: KernelDesign {
                inv_size: 1.0 / size,
                a_star: design.a_star().each_ref().map(v),
                d: design.d().each_ref().map(v),
                segment_mid: PAIRS.map(|(i, j)| v(&(0.5 * (design.b()[i] + design.b()[j])))),
                b_first: PAIRS.map(|(i, _)| v(&design.b()[i])),
                tol_actuation: design.tol().actuation,
                tol_constraint_pi_a: design.tol().constraint * d_norm_product,
                zero_length: design.zero_length() / size,
                inv_d_norm_product: 1.0 / d_norm_product,
            },
            midpoint,
        }
    }

    /// True when this kernel uses the midpoint closed forms.
    pub fn is_midpoint(&self) -> bool {
        self.midpoint
    }

    /// The per-design constants (for kernels built on this one).
    pub(crate) fn consts(&self) -> &KernelDesign {
        &self.consts
    }

    /// One pose, scalar arithmetic (agrees with the batch path to rounding).
    pub fn eval(&self, p: &Vec3) -> Sensitivity {
        let o = self.lanes(V3 { x: p.x, y: p.y, z: p.z });
        finish(o.sigma_p, o.sigma_r, o.actuation, o.constraint)
    }

    #[inline(always)]
    fn lanes<T: Lane>(&self, p: V3<T>) -> KernelOut<T> {
        if self.midpoint {
            midpoint(&self.consts, p)
        } else {
            general(&self.consts, p)
        }
    }

    /// A batch of poses in either layout, run as `exec` says: at its level
    /// (downgraded to one the CPU has), on the calling thread or across the
    /// rayon pool. Panics when an output's length is not its input's.
    pub fn eval_batch(&self, exec: Exec, io: BatchIo<'_>) {
        let level = exec.simd_level();
        match io {
            BatchIo::Soa(pos, out) if exec.parallel => self.soa_parallel(level, pos, out),
            BatchIo::Soa(pos, out) => self.soa(level, pos, out),
            BatchIo::Aos(points, out) if exec.parallel => {
                assert_eq!(points.len(), out.len(), "points and output must have the same length");
                points
                    .par_chunks(CHUNK)
                    .zip(out.par_chunks_mut(CHUNK))
                    .for_each(|(p, o)| self.aos(level, p, o));
            }
            BatchIo::Aos(points, out) => self.aos(level, points, out),
        }
    }

    /// Structure of arrays on the calling thread: the register loop.
    fn soa(&self, level: SimdLevel, pos: Positions<'_>, out: SensitivityColumns<'_>) {
        out.check(pos.len());
        run_at(level, SoaOp { kernel: self, pos, out })
    }

    /// Structure of arrays across the rayon pool, in chunks of [`CHUNK`].
    fn soa_parallel(&self, level: SimdLevel, pos: Positions<'_>, out: SensitivityColumns<'_>) {
        out.check(pos.len());
        (
            pos.x.par_chunks(CHUNK),
            pos.y.par_chunks(CHUNK),
            pos.z.par_chunks(CHUNK),
            out.sigma_p.par_chunks_mut(CHUNK),
            out.sigma_r.par_chunks_mut(CHUNK),
            out.singular.par_chunks_mut(CHUNK),
        )
            .into_par_iter()
            .for_each(|(x, y, z, sigma_p, sigma_r, singular)| {
                let cols = SensitivityColumns {
                    sigma_p,
                    sigma_r,
                    singular,
                };
                self.soa(level, Positions { x, y, z }, cols)
            });
    }

    /// Array of structs on the calling thread: transposes blocks of poses
    /// through stack buffers (no heap) and runs the structure-of-arrays path.
    fn aos(&self, level: SimdLevel, points: &[Vec3], out: &mut [Sensitivity]) {
        assert_eq!(points.len(), out.len(), "points and output must have the same length");
        let mut c = [[0.0f64; AOS_BLOCK]; 5];
        let mut flags = [SingularFlags::default(); AOS_BLOCK];
        for (p, o) in points.chunks(AOS_BLOCK).zip(out.chunks_mut(AOS_BLOCK)) {
            let n = p.len();
            for (i, q) in p.iter().enumerate() {
                c[0][i] = q.x;
                c[1][i] = q.y;
                c[2][i] = q.z;
            }
            let [x, y, z, sp, sr] = &mut c;
            let pos = Positions::new(&x[..n], &y[..n], &z[..n]);
            let cols = SensitivityColumns {
                sigma_p: &mut sp[..n],
                sigma_r: &mut sr[..n],
                singular: &mut flags[..n],
            };
            self.soa(level, pos, cols);
            for (i, r) in o.iter_mut().enumerate() {
                *r = Sensitivity {
                    sigma_p: sp[i],
                    sigma_r: sr[i],
                    singular: flags[i],
                };
            }
        }
    }
}

/// The power of two nearest to `x` (> 0) in log scale, built from its
/// exponent bits (exact, and kept within the normal range).
fn power_of_two_near(x: f64) -> f64 {
    let e = (x.log2().round() as i64).clamp(-1022, 1023);
    f64::from_bits(((e + 1023) as u64) << 52)
}

#[inline(always)]
fn finish(sigma_p: f64, sigma_r: f64, actuation: f64, constraint: f64) -> Sensitivity {
    Sensitivity {
        sigma_p,
        sigma_r,
        singular: SingularFlags {
            actuation: actuation <= 0.0,
            constraint: constraint <= 0.0,
        },
    }
}

/// Singularity flags of one register of poses; the common all-regular case
/// costs one horizontal minimum.
#[inline(always)]
fn store_flags<S: pulp::Simd>(simd: S, flags: &mut [SingularFlags], actuation: Lanes<S>, constraint: Lanes<S>) {
    if simd.reduce_min_f64s(actuation.min(constraint).v) > 0.0 {
        flags.fill(SingularFlags::default());
        return;
    }
    let mut margins = [[0.0f64; MAX_LANES]; 2];
    simd.partial_store_f64s(&mut margins[0][..S::F64_LANES], actuation.v);
    simd.partial_store_f64s(&mut margins[1][..S::F64_LANES], constraint.v);
    for (l, f) in flags.iter_mut().enumerate() {
        *f = SingularFlags {
            actuation: margins[0][l] <= 0.0,
            constraint: margins[1][l] <= 0.0,
        };
    }
}

/// Largest register width of any level, in f64 lanes.
const MAX_LANES: usize = 8;

struct SoaOp<'a> {
    kernel: &'a SensitivityKernel,
    pos: Positions<'a>,
    out: SensitivityColumns<'a>,
}

impl BatchOp for SoaOp<'_> {
    /// One pose at a time in plain f64 (what the build targets).
    fn run_portable(self) {
        let out = self.out;
        for i in 0..self.pos.len() {
            let (x, y, z) = (self.pos.x[i], self.pos.y[i], self.pos.z[i]);
            let s = self.kernel.eval(&Vec3::new(x, y, z));
            out.sigma_p[i] = s.sigma_p;
            out.sigma_r[i] = s.sigma_r;
            out.singular[i] = s.singular;
        }
    }
}

impl pulp::WithSimd for SoaOp<'_> {
    type Output = ();

    /// The register loop, compiled once per instruction set: whole
    /// registers straight from and to the slices, a partial one at the end.
    #[inline(always)]
    fn with_simd<S: pulp::Simd>(self, simd: S) {
        let w = S::F64_LANES;
        assert!(w <= MAX_LANES);
        let (pos, out) = (self.pos, self.out);
        let (xh, xt) = S::as_simd_f64s(pos.x);
        let (yh, yt) = S::as_simd_f64s(pos.y);
        let (zh, zt) = S::as_simd_f64s(pos.z);
        let (ph, pt) = S::as_mut_simd_f64s(out.sigma_p);
        let (rh, rt) = S::as_mut_simd_f64s(out.sigma_r);
        let (fh, ft) = out.singular.split_at_mut(xh.len() * w);
        // midpoint: pairs of registers first (two interleaved chains hide the
        // latency of its long dependency chains, square roots included; this
        // measured faster than one register at a time); the general kernel has
        // too many live values for that (it spills) and runs one register at a time
        let pairs = if self.kernel.midpoint { xh.len() / 2 } else { 0 };
        for r in 0..pairs {
            let (a, c) = (2 * r, 2 * r + 1);
            let lanes = |h: &[S::f64s]| Lanes2 { simd, v: [h[a], h[c]] };
            let o = self.kernel.lanes(V3 {
                x: lanes(xh),
                y: lanes(yh),
                z: lanes(zh),
            });
            ph[a] = o.sigma_p.v[0];
            ph[c] = o.sigma_p.v[1];
            rh[a] = o.sigma_r.v[0];
            rh[c] = o.sigma_r.v[1];
            let half = |x: Lanes2<S>, k: usize| Lanes { simd, v: x.v[k] };
            for (k, reg) in [a, c].into_iter().enumerate() {
                let flags = &mut fh[reg * w..(reg + 1) * w];
                store_flags(simd, flags, half(o.actuation, k), half(o.constraint, k));
            }
        }
        for (r, flags) in fh.chunks_exact_mut(w).enumerate().skip(2 * pairs) {
            let lanes = |v| Lanes { simd, v };
            let o = self.kernel.lanes(V3 {
                x: lanes(xh[r]),
                y: lanes(yh[r]),
                z: lanes(zh[r]),
            });
            ph[r] = o.sigma_p.v;
            rh[r] = o.sigma_r.v;
            store_flags(simd, flags, o.actuation, o.constraint);
        }
        if !xt.is_empty() {
            let load = |s: &[f64]| Lanes {
                simd,
                v: simd.partial_load_f64s(s),
            };
            let o = self.kernel.lanes(V3 {
                x: load(xt),
                y: load(yt),
                z: load(zt),
            });
            simd.partial_store_f64s(pt, o.sigma_p.v);
            simd.partial_store_f64s(rt, o.sigma_r.v);
            store_flags(simd, ft, o.actuation, o.constraint);
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::fixtures::{bench_points, reference_design};
    use crate::pose::evaluate;

    /// sigma equal to rel, or both infinite.
    fn same(a: f64, b: f64) -> bool {
        (a.is_infinite() && b.is_infinite()) || (a - b).abs() <= 1e-11 * b
    }

    fn check(design: &Design, kernel: &SensitivityKernel) {
        let mut points = bench_points(1000);
        // singular poses too: on plane Pi (through the three A*_k) and at one
        let s = &design.a_star();
        points.extend([(s[0] + s[1] + s[2]) / 3.0, 0.3 * s[0] + 0.7 * s[2], s[1]]);
        let mut singular = 0;
        for level in [SimdLevel::Avx512, SimdLevel::Avx2, SimdLevel::Portable] {
            let mut out = vec![Sensitivity::default(); points.len() - 3];
            kernel.eval_batch(Exec::serial_at(level), BatchIo::Aos(&points[3..], &mut out));
            for (p, s) in points[3..].iter().zip(&out) {
                let r = evaluate(design, p);
                assert_eq!(s.singular, r.singular, "{level:?} {p:?}");
                singular += r.singular.any() as usize;
                let sp = r.position_indices.map_or(f64::INFINITY, |x| x.sigma);
                let sr = r.rotation_indices.map_or(f64::INFINITY, |x| x.sigma);
                assert!(same(s.sigma_p, sp), "{level:?} {p:?}: {} vs {sp}", s.sigma_p);
                assert!(same(s.sigma_r, sr), "{level:?} {p:?}: {} vs {sr}", s.sigma_r);
                let one = kernel.eval(p);
                assert!(same(one.sigma_p, sp) && same(one.sigma_r, sr), "{p:?}");
            }
        }
        assert!(singular >= 9, "the singular poses must be exercised ({singular})");
    }

    /// The design scaled by `f` (every point, so the unit stays).
    fn scaled(d: &Design, f: f64) -> Design {
        Design::new(
            "scaled",
            d.unit(),
            d.a().map(|x| x * f),
            d.b().map(|x| x * f),
            d.mass(),
            d.gravity(),
            d.tol(),
        )
        .unwrap()
    }

    /// The kernels work in units of the design size, so tiny and huge robots
    /// (and poses far away) stay within f64's range: before that, a midpoint
    /// design 1e-14 units across lost sigma_r on AVX-512 and a general one
    /// 1e-18 across had sigma_p = 0 at every level. (`Design::new` rejects
    /// designs below `MIN_DESIGN_SIZE`.)
    #[test]
    fn batch_matches_reference_path_at_extreme_sizes() {
        for f in [1e-29, 1e-14, 1e-6, 1e5] {
            for d in [
                reference_design(Vec3::zeros()),
                reference_design(Vec3::new(0.013, -0.021, 0.008)),
            ] {
                let d = scaled(&d, f);
                let k = SensitivityKernel::new(&d);
                let mut points: Vec<Vec3> = bench_points(200).iter().map(|p| p * f).collect();
                // far away: 1e6 units (the spec's limit: singular for the small
                // designs, whose cables are then parallel), ~40 and ~110 design
                // sizes (farther, |det M_sup| falls below the singularity
                // threshold: the cables are nearly parallel)
                points.extend([
                    Vec3::new(3e5, -2e5, -1e6),
                    Vec3::new(12.0 * f, -8.0 * f, -36.0 * f),
                    Vec3::new(30.0 * f, 60.0 * f, -90.0 * f),
                ]);
                let mut far_regular = 0;
                for level in [SimdLevel::Avx512, SimdLevel::Avx2, SimdLevel::Portable] {
                    let mut out = vec![Sensitivity::default(); points.len()];
                    k.eval_batch(Exec::serial_at(level), BatchIo::Aos(&points, &mut out));
                    for (p, s) in points.iter().zip(&out) {
                        let r = evaluate(&d, p);
                        let n = p.norm() / d.scale();
                        far_regular += (n > 30.0 && n < 1e5 && !r.singular.any()) as usize;
                        assert_eq!(s.singular, r.singular, "{f:e} {level:?} {p:?}");
                        let sp = r.position_indices.map_or(f64::INFINITY, |x| x.sigma);
                        let sr = r.rotation_indices.map_or(f64::INFINITY, |x| x.sigma);
                        let far = p.norm() > 30.0 * d.scale();
                        let rel = if far { 1e-6 } else { 1e-11 };
                        let near = |a: f64, b: f64| (a.is_infinite() && b.is_infinite()) || (a - b).abs() <= rel * b;
                        assert!(
                            near(s.sigma_p, sp),
                            "{f:e} {level:?} {p:?}: sigma_p {} vs {sp}",
                            s.sigma_p
                        );
                        assert!(
                            near(s.sigma_r, sr),
                            "{f:e} {level:?} {p:?}: sigma_r {} vs {sr}",
                            s.sigma_r
                        );
                    }
                }
                // the poses ~40 and ~110 sizes away are regular, and checked at every level
                assert_eq!(far_regular, 2 * 3, "{f:e}");
            }
        }
    }

    /// The one batch entry gives the same results for every execution
    /// option on the same poses: at each SIMD level, serial and parallel,
    /// structure of arrays and array of structs agree bit for bit (the pool
    /// and the transposition only move poses around); `level: None` is the
    /// detected level; and every level agrees with the portable one to
    /// rounding, singularity flags exactly. More poses than two parallel
    /// chunks, neither a whole number of registers nor of transposition
    /// blocks, singular poses among them.
    #[test]
    fn every_execution_option_gives_the_same_results() {
        let general = reference_design(Vec3::new(0.013, -0.021, 0.008));
        let midpoint = reference_design(Vec3::zeros());
        let kernels = [
            (&general, SensitivityKernel::new(&general)),
            (&midpoint, SensitivityKernel::new(&midpoint)),
            (&midpoint, SensitivityKernel::with_form(&midpoint, false)),
        ];
        let bits = |s: &Sensitivity| (s.sigma_p.to_bits(), s.sigma_r.to_bits(), s.singular);
        for (design, k) in kernels {
            let mut points = bench_points(2 * CHUNK + 37);
            let s = design.a_star();
            // on plane Pi, and at an exit point of a pair
            points[5] = (s[0] + s[1] + s[2]) / 3.0;
            points[CHUNK + 1] = s[1];
            points[2 * CHUNK + 36] = 0.3 * s[0] + 0.7 * s[2];
            let soa = PositionBuffer::from_points(&points);
            let n = points.len();
            let run = |exec: Exec, aos: bool| -> Vec<Sensitivity> {
                if aos {
                    let mut out = vec![Sensitivity::default(); n];
                    k.eval_batch(exec, BatchIo::Aos(&points, &mut out));
                    out
                } else {
                    let mut out = SensitivityBatch::with_len(n);
                    k.eval_batch(exec, BatchIo::Soa(soa.view(), out.columns()));
                    (0..n).map(|i| out.get(i)).collect()
                }
            };
            let portable = run(Exec::serial_at(SimdLevel::Portable), false);
            let singular = portable.iter().filter(|s| s.singular.any()).count();
            assert!(singular >= 3, "the singular poses are exercised ({singular})");
            for level in [
                Some(SimdLevel::Avx512),
                Some(SimdLevel::Avx2),
                Some(SimdLevel::Portable),
                None,
            ] {
                let serial = run(Exec { level, parallel: false }, false);
                for parallel in [false, true] {
                    for aos in [false, true] {
                        let got = run(Exec { level, parallel }, aos);
                        for (i, (a, b)) in got.iter().zip(&serial).enumerate() {
                            assert_eq!(bits(a), bits(b), "{level:?} parallel {parallel} aos {aos}, pose {i}");
                        }
                    }
                }
                for (i, (a, b)) in serial.iter().zip(&portable).enumerate() {
                    assert_eq!(a.singular, b.singular, "{level:?} pose {i}");
                    assert!(
                        same(a.sigma_p, b.sigma_p) && same(a.sigma_r, b.sigma_r),
                        "{level:?} pose {i}: {a:?} vs portable {b:?}"
                    );
                }
            }
            let detected = run(Exec::serial_at(detected_level()), false);
            let best = run(Exec::SERIAL, false);
            assert!(detected.iter().zip(&best).all(|(a, b)| bits(a) == bits(b)));
        }
    }

    #[test]
    fn batch_matches_reference_path_general_and_midpoint() {
        let g = reference_design(Vec3::new(0.013, -0.021, 0.008));
        check(&g, &SensitivityKernel::new(&g));
        let m = reference_design(Vec3::zeros());
        check(&m, &SensitivityKernel::new(&m));
        check(&m, &SensitivityKernel::with_form(&m, false));
    }
}
