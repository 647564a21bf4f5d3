//! `cspr bench`: poses per second of the kernels on this machine.
//!
//! Two built-in designs with the geometry of the `reference-m` case (exit-point
//! triangle of circumradius 1 m, platform circle 0.1 m): the midpoint design
//! itself, and a general one with P moved off the segments' midpoints.

use std::time::Instant;

use rayon::prelude::*;
use serde::Serialize;

use crate::defaults::Tolerances;
use crate::design::{Design, Vec3};
use crate::kernel::{
    detected_level, PositionBuffer, Positions, Sensitivity, SensitivityBatch, SensitivityColumns, SensitivityKernel,
    SimdLevel,
};
use crate::spec::Unit;

/// What `cspr bench` prints.
#[derive(Debug, Clone, Serialize)]
pub struct BenchReport {
    /// rayon threads used for the parallel figures
    pub threads: usize,
    /// instruction set the batch kernels ran on
    pub simd_level: SimdLevel,
    /// poses per timed batch
    pub poses: usize,
    /// sigma_p + sigma_r of a general (non-midpoint) design, all threads
    pub sensitivity_poses_per_second: f64,
    /// the same on one thread
    pub sensitivity_poses_per_second_1_thread: f64,
    /// the same on one thread without SIMD dispatch (portable build)
    pub sensitivity_poses_per_second_portable_1_thread: f64,
    /// all threads, through the array-of-structs API (`&[Vec3]` in, transposed
    /// in blocks) instead of structure-of-arrays positions
    pub sensitivity_poses_per_second_array_of_structs: f64,
    /// sigma_p + sigma_r of a midpoint design (eq. 15), all threads
    pub midpoint_poses_per_second: f64,
    /// the same on one thread
    pub midpoint_poses_per_second_1_thread: f64,
    /// everything `cspr analyse` computes per pose (J, all indices, norms,
    /// worst patterns, tensions), general design, all threads
    pub full_poses_per_second: f64,
    /// timing rule
    pub method: &'static str,
}

/// The reference geometry; `offset` moves P off the segment midpoints
/// (b_i -> b_i - offset), making the design general.
pub fn reference_design(offset: Vec3) -> Design {
    let mut a = [Vec3::zeros(); 6];
    let mut b = [Vec3::zeros(); 6];
    for k in 0..3 {
        let th = std::f64::consts::FRAC_PI_2 + 2.0 * std::f64::consts::PI * k as f64 / 3.0;
        let centre = Vec3::new(th.cos(), th.sin(), 0.0);
        let tangent = Vec3::new(-th.sin(), th.cos(), 0.0) * 0.1;
        b[2 * k] = tangent - offset;
        b[2 * k + 1] = -tangent - offset;
        a[2 * k] = centre + tangent;
        a[2 * k + 1] = centre - tangent;
    }
    Design::new("bench", Unit::M, a, b, 1.0, 9.81, Tolerances::default()).expect("built-in design is valid")
}

/// `n` positions on a grid filling the box [-0.5, 0.5]^2 x [-1.5, -0.2] m.
pub fn bench_points(n: usize) -> Vec<Vec3> {
    let side = (n as f64).cbrt().ceil().max(1.0) as usize;
    let at = |i: usize, lo: f64, hi: f64| lo + (hi - lo) * (i as f64 + 0.5) / side as f64;
    (0..n)
        .map(|i| {
            Vec3::new(
                at(i % side, -0.5, 0.5),
                at(i / side % side, -0.5, 0.5),
                at(i / (side * side) % side, -1.5, -0.2),
            )
        })
        .collect()
}

const REPEATS: usize = 7;

fn first(b: &mut SensitivityBatch, n: usize) -> SensitivityColumns<'_> {
    SensitivityColumns {
        sigma_p: &mut b.sigma_p[..n],
        sigma_r: &mut b.sigma_r[..n],
        singular: &mut b.singular[..n],
    }
}

/// Best poses per second of `f` over a few repeats (two warm-up runs first:
/// thread pool, page faults, clock frequency).
fn rate(n: usize, mut f: impl FnMut()) -> f64 {
    f();
    f();
    let mut best = f64::INFINITY;
    for _ in 0..REPEATS {
        let t = Instant::now();
        f();
        best = best.min(t.elapsed().as_secs_f64());
    }
    n as f64 / best
}

/// Run all measurements on `n` poses.
pub fn run(n: usize) -> BenchReport {
    let general = reference_design(Vec3::new(0.013, -0.021, 0.008));
    let mid = reference_design(Vec3::zeros());
    let points = bench_points(n);
    let soa = PositionBuffer::from_points(&points);
    let mut batch = SensitivityBatch::with_len(n);
    let kg = SensitivityKernel::new(&general);
    let km = SensitivityKernel::new(&mid);
    assert!(!kg.is_midpoint() && km.is_midpoint());
    let single = n.min(1 << 20);
    let level = detected_level();
    let head = Positions::new(&soa.x[..single], &soa.y[..single], &soa.z[..single]);
    let sensitivity = rate(n, || kg.eval_soa(soa.view(), batch.columns()));
    let sensitivity_1 = rate(single, || kg.eval_soa_serial(head, first(&mut batch, single)));
    let portable_1 = rate(single, || {
        kg.eval_soa_serial_at(SimdLevel::Portable, head, first(&mut batch, single))
    });
    let mut aos = vec![Sensitivity::default(); n];
    let aos_rate = rate(n, || kg.eval_batch(&points, &mut aos));
    let midpoint = rate(n, || km.eval_soa(soa.view(), batch.columns()));
    let midpoint_1 = rate(single, || km.eval_soa_serial(head, first(&mut batch, single)));
    let full_n = (n / 16).max(1);
    let mut full_out = Vec::with_capacity(full_n);
    let full = rate(full_n, || {
        full_out.clear();
        full_out.par_extend(points[..full_n].par_iter().map(|p| crate::pose::evaluate(&general, p)));
    });
    BenchReport {
        threads: rayon::current_num_threads(),
        simd_level: level,
        poses: n,
        sensitivity_poses_per_second: sensitivity,
        sensitivity_poses_per_second_1_thread: sensitivity_1,
        sensitivity_poses_per_second_portable_1_thread: portable_1,
        sensitivity_poses_per_second_array_of_structs: aos_rate,
        midpoint_poses_per_second: midpoint,
        midpoint_poses_per_second_1_thread: midpoint_1,
        full_poses_per_second: full,
        method: "best of 7 timed runs after two warm-ups; structure-of-arrays positions pre-generated on a grid; \
                 single-thread figures on min(poses, 2^20) poses, full path on poses/16",
    }
}
