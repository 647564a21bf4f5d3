//! Batch evaluation of the sensitivity kernels: eight poses per lane-set,
//! run-time dispatch on CPU features, rayon across chunks.
//!
//! Dispatch is written by hand (about 30 lines) rather than with the
//! `multiversion` crate: multiversion 0.9 silently adds Ice Lake extensions
//! (VBMI2, VNNI, GFNI, ...) to every AVX-512 target, so CPUs with plain
//! AVX-512F/VL/DQ, like the Xeon this was measured on, would fall back to AVX2.

use std::sync::OnceLock;

use rayon::prelude::*;
use serde::Serialize;

use super::lanes::{F8, V3, WIDTH};
use super::sensitivity::{general, midpoint, KernelDesign, KernelOut};
use crate::design::{Design, Vec3};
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
            if std::arch::is_x86_feature_detected!("avx512f")
                && std::arch::is_x86_feature_detected!("avx512vl")
                && std::arch::is_x86_feature_detected!("avx512dq")
            {
                return SimdLevel::Avx512;
            }
            if std::arch::is_x86_feature_detected!("avx2") && std::arch::is_x86_feature_detected!("fma") {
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
                tol_actuation: design.tol.actuation,
                tol_constraint_pi_a: design.tol.constraint * design.d_norm_product,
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
        let level = clamp_level(level);
        #[cfg(target_arch = "x86_64")]
        {
            match level {
                // SAFETY: `clamp_level` only returns levels whose features the CPU has.
                SimdLevel::Avx512 => return unsafe { run_avx512(&self.consts, self.midpoint, points, out) },
                // SAFETY: as above.
                SimdLevel::Avx2 => return unsafe { run_avx2(&self.consts, self.midpoint, points, out) },
                SimdLevel::Portable => {}
            }
        }
        let _ = level;
        run_lanes(&self.consts, self.midpoint, points, out)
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

fn clamp_level(level: SimdLevel) -> SimdLevel {
    let best = detected_level();
    match (level, best) {
        (SimdLevel::Avx512, SimdLevel::Avx512) => SimdLevel::Avx512,
        (SimdLevel::Avx512 | SimdLevel::Avx2, SimdLevel::Avx512 | SimdLevel::Avx2) => SimdLevel::Avx2,
        _ => SimdLevel::Portable,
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

#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx512f,avx512vl,avx512dq,avx2,fma")]
fn run_avx512(k: &KernelDesign, mid: bool, points: &[Vec3], out: &mut [Sensitivity]) {
    run_lanes(k, mid, points, out)
}

#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2,fma")]
fn run_avx2(k: &KernelDesign, mid: bool, points: &[Vec3], out: &mut [Sensitivity]) {
    run_lanes(k, mid, points, out)
}

/// The lane loop, inlined into each target-feature wrapper so that the F8
/// operations compile to that level's vector instructions.
#[inline(always)]
fn run_lanes(k: &KernelDesign, mid: bool, points: &[Vec3], out: &mut [Sensitivity]) {
    let mut i = 0;
    while i < points.len() {
        let n = (points.len() - i).min(WIDTH);
        // a short last chunk repeats its last point in the unused lanes
        let lane = |c: usize| F8(std::array::from_fn(|l| points[i + l.min(n - 1)][c]));
        let p = V3 {
            x: lane(0),
            y: lane(1),
            z: lane(2),
        };
        let o: KernelOut<F8> = if mid { midpoint(k, p) } else { general(k, p) };
        for l in 0..n {
            out[i + l] = finish(o.sigma_p.0[l], o.sigma_r.0[l], o.actuation.0[l], o.constraint.0[l]);
        }
        i += n;
    }
}
