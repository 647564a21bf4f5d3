//! Batch evaluation of the sensitivity kernels: one SIMD register of poses at
//! a time (8 with AVX-512, 4 with AVX2), run-time dispatch on CPU features
//! through `pulp`, rayon across chunks.
//!
//! (`multiversion` 0.9 was tried first: it adds Ice Lake extensions such as
//! VBMI2 and VNNI to every AVX-512 target, so CPUs with plain AVX-512F/VL/DQ,
//! like the Xeon this was measured on, fell back to AVX2.)

use std::sync::OnceLock;

use rayon::prelude::*;
use serde::Serialize;

use super::lanes::{Lanes, V3};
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
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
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

/// The per-design precomputation of the batch path: build once per design,
/// evaluate any number of poses.
#[derive(Debug, Clone, Copy)]
pub struct SensitivityKernel {
    consts: KernelDesign,
    midpoint: bool,
}

/// Poses per rayon task: large enough to amortise scheduling, small enough
/// to balance two to a few dozen threads.
const CHUNK: usize = 4096;

impl SensitivityKernel {
    /// Precompute a design's constants. Midpoint designs get the 3 x 3
    /// closed forms of eq. (15).
    pub fn new(design: &Design) -> Self {
        Self::with_form(design, design.midpoint)
    }

    /// Precompute, choosing the form: `midpoint = false` forces the general
    /// eqs. (8)-(10) even on a midpoint design (for checks and benchmarks).
    /// Panics if `midpoint` is requested for a design that is not midpoint.
    pub fn with_form(design: &Design, midpoint: bool) -> Self {
        assert!(
            !midpoint || design.midpoint,
            "midpoint form requested for a non-midpoint design"
        );
        let v = |x: &Vec3| [x.x, x.y, x.z];
        SensitivityKernel {
            consts: KernelDesign {
                a_star: design.a_star.each_ref().map(v),
                b: design.b.each_ref().map(v),
                d: design.d.each_ref().map(v),
                m: PAIRS.map(|(i, j)| v(&(0.5 * (design.b[i] + design.b[j])))),
                tol_actuation: design.tol.actuation,
                tol_constraint_pi_a: design.tol.constraint * design.d_norm_product,
                zero_length: design.zero_length(),
            },
            midpoint,
        }
    }

    /// True when this kernel uses the midpoint closed forms.
    pub fn is_midpoint(&self) -> bool {
        self.midpoint
    }

    /// One pose, scalar arithmetic (identical results to the batch path).
    pub fn eval(&self, p: &Vec3) -> Sensitivity {
        let q = V3 { x: p.x, y: p.y, z: p.z };
        let o = if self.midpoint {
            midpoint(&self.consts, q)
        } else {
            general(&self.consts, q)
        };
        finish(o.sigma_p, o.sigma_r, o.actuation, o.constraint)
    }

    /// Many poses on the calling thread, vectorised at the detected level.
    /// `out.len()` must equal `points.len()`.
    pub fn eval_batch_serial(&self, points: &[Vec3], out: &mut [Sensitivity]) {
        self.eval_batch_serial_at(detected_level(), points, out)
    }

    /// As [`Self::eval_batch_serial`] at a chosen level (downgraded to one
    /// the CPU has).
    pub fn eval_batch_serial_at(&self, level: SimdLevel, points: &[Vec3], out: &mut [Sensitivity]) {
        assert_eq!(points.len(), out.len(), "points and output must have the same length");
        let op = BatchOp {
            k: &self.consts,
            midpoint: self.midpoint,
            points,
            out,
        };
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

    /// Many poses across the rayon pool, vectorised on each thread.
    pub fn eval_batch(&self, points: &[Vec3], out: &mut [Sensitivity]) {
        assert_eq!(points.len(), out.len(), "points and output must have the same length");
        let level = detected_level();
        points
            .par_chunks(CHUNK)
            .zip(out.par_chunks_mut(CHUNK))
            .for_each(|(p, o)| self.eval_batch_serial_at(level, p, o));
    }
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

/// Largest register width of any level, in f64 lanes.
const MAX_LANES: usize = 8;

struct BatchOp<'a> {
    k: &'a KernelDesign,
    midpoint: bool,
    points: &'a [Vec3],
    out: &'a mut [Sensitivity],
}

impl BatchOp<'_> {
    /// One pose at a time in plain f64 (what the build targets).
    fn run_portable(self) {
        for (p, o) in self.points.iter().zip(self.out.iter_mut()) {
            let q = V3 { x: p.x, y: p.y, z: p.z };
            let r = if self.midpoint {
                midpoint(self.k, q)
            } else {
                general(self.k, q)
            };
            *o = finish(r.sigma_p, r.sigma_r, r.actuation, r.constraint);
        }
    }
}

impl pulp::WithSimd for BatchOp<'_> {
    type Output = ();

    /// The lane loop, compiled once per instruction set.
    #[inline(always)]
    fn with_simd<S: pulp::Simd>(self, simd: S) {
        let w = S::F64_LANES;
        assert!(w <= MAX_LANES);
        let (points, out) = (self.points, self.out);
        let mut i = 0;
        while i < points.len() {
            let n = (points.len() - i).min(w);
            // a short last chunk repeats its last point in the unused lanes
            let mut buf = [[0.0f64; MAX_LANES]; 3];
            for l in 0..w {
                let q = &points[i + l.min(n - 1)];
                buf[0][l] = q.x;
                buf[1][l] = q.y;
                buf[2][l] = q.z;
            }
            let load = |c: &[f64; MAX_LANES]| Lanes {
                simd,
                v: simd.partial_load_f64s(&c[..w]),
            };
            let p = V3 {
                x: load(&buf[0]),
                y: load(&buf[1]),
                z: load(&buf[2]),
            };
            let o: KernelOut<Lanes<S>> = if self.midpoint {
                midpoint(self.k, p)
            } else {
                general(self.k, p)
            };
            let mut res = [[0.0f64; MAX_LANES]; 4];
            simd.partial_store_f64s(&mut res[0][..w], o.sigma_p.v);
            simd.partial_store_f64s(&mut res[1][..w], o.sigma_r.v);
            simd.partial_store_f64s(&mut res[2][..w], o.actuation.v);
            simd.partial_store_f64s(&mut res[3][..w], o.constraint.v);
            for l in 0..n {
                out[i + l] = finish(res[0][l], res[1][l], res[2][l], res[3][l]);
            }
            i += n;
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::bench::{bench_points, reference_design};
    use crate::pose::evaluate;

    fn check(design: &Design, kernel: &SensitivityKernel) {
        let points = bench_points(1000);
        for level in [SimdLevel::Avx512, SimdLevel::Avx2, SimdLevel::Portable] {
            let mut out = vec![Sensitivity::default(); points.len() - 3];
            kernel.eval_batch_serial_at(level, &points[3..], &mut out);
            for (p, s) in points[3..].iter().zip(&out) {
                let r = evaluate(design, p);
                assert_eq!(s.singular, r.singular, "{level:?} {p:?}");
                let sp = r.position_indices.map_or(f64::INFINITY, |x| x.sigma);
                let sr = r.rotation_indices.map_or(f64::INFINITY, |x| x.sigma);
                assert!(
                    (s.sigma_p - sp).abs() <= 1e-11 * sp,
                    "{level:?} {p:?}: {} vs {sp}",
                    s.sigma_p
                );
                assert!(
                    (s.sigma_r - sr).abs() <= 1e-11 * sr,
                    "{level:?} {p:?}: {} vs {sr}",
                    s.sigma_r
                );
                let one = kernel.eval(p);
                assert!((one.sigma_p - sp).abs() <= 1e-11 * sp);
            }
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
