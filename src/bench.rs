//! `cspr bench`: poses per second of the kernels on this machine.
//!
//! Two built-in designs ([`crate::fixtures`]) with the geometry of the `reference-m` case (exit-point
//! triangle of circumradius 1 m, platform circle 0.1 m): the midpoint design
//! itself, and a general one with P moved off the segments' midpoints.

use std::time::Instant;

use rayon::prelude::*;
use serde::Serialize;

use crate::design::{Design, Vec3};
use crate::kernel::batch::{run_at, BatchOp};
use crate::kernel::WorkspaceKernel;
use crate::kernel::{
    detected_level, BatchIo, Exec, PositionBuffer, Positions, Sensitivity, SensitivityBatch, SensitivityColumns,
    SensitivityKernel, SimdLevel,
};
use crate::workspace::feasibility::{ClarabelSolver, ClosedForm, TensionSolver};
use crate::workspace::summary::summarise;

use crate::fixtures::{bench_grid, bench_points, bench_requirement, reference_design};

/// What `cspr bench` prints.
#[derive(Debug, Clone, Serialize, serde::Deserialize)]
#[serde(deny_unknown_fields)]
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
    /// general design, all threads, on a cache-resident batch of 2^16 poses
    /// evaluated 16 times per timed run (no streaming from memory)
    pub sensitivity_poses_per_second_in_cache: f64,
    /// midpoint design, the same cache-resident measurement
    pub midpoint_poses_per_second_in_cache: f64,
    /// the same on one thread
    pub midpoint_poses_per_second_1_thread: f64,
    /// everything `cspr analyse` computes per pose (J, all indices, norms,
    /// worst patterns, tensions), general design, all threads
    pub full_poses_per_second: f64,
    /// f64 lanes per vector register at `simd_level`
    pub lanes: usize,
    /// vector fused multiply-adds per second on all threads (independent
    /// chains, registers only), measured in the same run: the machine's
    /// arithmetic peak as it was while the figures above were taken (a
    /// neighbour's load on a shared host shows up here too)
    pub fma_vectors_per_second_peak: f64,
    /// the same as GFlop/s (2 flops per lane per FMA)
    pub fma_peak_gflops: f64,
    /// seconds for a 10^6-point workspace summary (general design, tension
    /// limits and a wrench set, closed-form margins, both indices, statistics),
    /// all threads
    pub workspace_summary_1e6_points_s: f64,
    /// the same summary's points per second
    pub workspace_points_per_second: f64,
    /// the same summary on one thread
    pub workspace_points_per_second_1_thread: f64,
    /// the workspace kernel alone over the same grid (every output column
    /// written, rows in parallel, nothing accumulated): the ceiling of
    /// `workspace_points_per_second`
    pub workspace_kernel_points_per_second: f64,
    /// the same on one thread: with `workspace_kernel_points_per_second`,
    /// the thread scaling the summary can reach on this host
    pub workspace_kernel_points_per_second_1_thread: f64,
    /// tension margins by the Clarabel LP (16 wrench vertices: the small LP
    /// on the binding row, the full one where they disagree), all threads
    pub clarabel_poses_per_second: f64,
    /// the same margins by the closed form per pose (LU of M), all threads
    pub closed_form_lu_poses_per_second: f64,
    /// objective evaluations of the optimiser per second, all threads (one
    /// evaluation per design, designs in parallel): the shipped default spec
    /// (`designs/prototype-mm-opt.json`: symmetric family, 10^3-point task
    /// grid, tension limits, wrench set, clearances, installation space,
    /// the exact cable crossing check) without its cable distance bound,
    /// parameters from a Latin hypercube in its bounds
    pub objective_evaluations_per_second: f64,
    /// the same on one thread
    pub objective_evaluations_per_second_1_thread: f64,
    /// all threads, the default spec with a `robustness` section (E = 0.5
    /// mm, worst-case rotation, max over the grid, weight 1): the kernel's
    /// tolerance indices on top
    pub objective_evaluations_per_second_robust: f64,
    /// all threads, the default spec as shipped, with its cable diameter and
    /// cable distance bound: the kernel's smallest cable distance on top
    /// (`objective_evaluations_per_second` is the same spec without the
    /// bound; the exact crossing check runs in both)
    pub objective_evaluations_per_second_interference: f64,
    /// direct-kinematics solves (six lengths -> position and rotation,
    /// from the translational guess), all threads
    pub dkp_solves_per_second: f64,
    /// the same on one thread
    pub dkp_solves_per_second_1_thread: f64,
    /// timing rule
    pub method: crate::report::Text,
}

const REPEATS: usize = 7;

fn first(b: &mut SensitivityBatch, n: usize) -> SensitivityColumns<'_> {
    SensitivityColumns {
        sigma_p: &mut b.sigma_p[..n],
        sigma_r: &mut b.sigma_r[..n],
        singular: &mut b.singular[..n],
    }
}

/// Timed runs of the 10^6-point workspace figures (~10 ms each: more of
/// them cost little and make the best less hostage to a shared host).
const WORKSPACE_REPEATS: usize = 30;

/// Best poses per second of `f` over a few repeats (two warm-up runs first:
/// thread pool, page faults, clock frequency).
fn rate(n: usize, f: impl FnMut()) -> f64 {
    rate_of(REPEATS, n, f)
}

/// [`rate`] over `repeats` timed runs.
fn rate_of(repeats: usize, n: usize, mut f: impl FnMut()) -> f64 {
    f();
    f();
    let mut best = f64::INFINITY;
    for _ in 0..repeats {
        let t = Instant::now();
        f();
        best = best.min(t.elapsed().as_secs_f64());
    }
    n as f64 / best
}

/// f64 lanes per register at `level` (downgraded as [`run_at`] does).
fn lanes_at(level: SimdLevel) -> usize {
    struct Width(usize);
    impl pulp::WithSimd for &mut Width {
        type Output = ();
        fn with_simd<S: pulp::Simd>(self, _: S) {
            self.0 = S::F64_LANES;
        }
    }
    impl BatchOp for &mut Width {
        fn run_portable(self) {
            self.0 = 1;
        }
    }
    let mut l = Width(1);
    run_at(level, &mut l);
    l.0
}

/// Vector FMAs per second on every thread of the pool at once: 12
/// independent accumulator chains per thread (enough to cover the FMA
/// latency on both ports), best of a few repeats.
fn fma_peak(level: SimdLevel) -> f64 {
    const ITERS: u64 = 20_000_000;
    const CHAINS: usize = 12;
    struct Chains(f64);
    impl pulp::WithSimd for &mut Chains {
        type Output = ();
        #[inline(always)]
        fn with_simd<S: pulp::Simd>(self, simd: S) {
            let b = simd.splat_f64s(0.999_999);
            let c = simd.splat_f64s(1e-7);
            let mut acc = [simd.splat_f64s(1.0); CHAINS];
            for _ in 0..ITERS {
                for a in acc.iter_mut() {
                    *a = simd.mul_add_e_f64s(*a, b, c);
                }
            }
            let sum = acc.iter().fold(simd.splat_f64s(0.0), |s, a| simd.add_f64s(s, *a));
            self.0 = simd.reduce_sum_f64s(sum);
        }
    }
    impl BatchOp for &mut Chains {
        fn run_portable(self) {
            let mut acc = [1.0f64; CHAINS];
            for _ in 0..ITERS {
                // a multiply and an add (f64::mul_add would be a library
                // call without the FMA target feature)
                for a in acc.iter_mut() {
                    *a = *a * 0.999_999 + 1e-7;
                }
            }
            self.0 = acc.iter().sum();
        }
    }
    let threads = rayon::current_num_threads();
    let ops = (ITERS as usize * CHAINS * threads) as f64;
    let mut best = f64::INFINITY;
    for _ in 0..3 {
        let t = Instant::now();
        rayon::broadcast(|_| {
            let mut c = Chains(0.0);
            run_at(level, &mut c);
            std::hint::black_box(c.0);
        });
        best = best.min(t.elapsed().as_secs_f64());
    }
    ops / best
}

/// The shipped default optimisation spec (`make run`).
pub const DEFAULT_SPEC: &str = include_str!("../designs/prototype-mm-opt.json");

/// Objective evaluations per second of the default spec on `n / 50` designs
/// (all threads, then one), with the `robustness` section when `robust` (then
/// all threads only: the second figure is 0).
/// Which objective the bench times.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum ObjectiveVariant {
    /// the default spec without a cable distance bound (the crossing check,
    /// always on, included)
    Plain,
    /// the default spec as shipped: its cable diameter and distance bound
    Interference,
    /// `Plain` with a `robustness` section
    Robust,
}

fn objective_rates(n: usize, variant: ObjectiveVariant) -> (f64, f64) {
    use crate::optimise::objective::Objective;
    use crate::optimise::solvers::{start_points, Bounds};
    let mut spec =
        crate::spec::optimise::OptimiseSpec::from_json(DEFAULT_SPEC, "default spec").expect("the default spec parses");
    assert!(
        spec.cable_diameter.unwrap_or(0.0) > 0.0,
        "the default spec bounds the cable distance"
    );
    if variant != ObjectiveVariant::Interference {
        spec.cable_diameter = None;
        spec.constraints.min_cable_distance = None;
    }
    let robust = variant == ObjectiveVariant::Robust;
    if robust {
        spec.robustness = Some(crate::spec::optimise::RobustnessSpec {
            placement_error: 0.5,
            rotation: crate::workspace::evaluator::ToleranceMeasure::WorstCase,
            statistic: crate::workspace::evaluator::Statistic::Max,
            weight: 1.0,
            max_rotation: None,
        });
    }
    let objective = Objective::new(&spec, "default spec").expect("the default spec is valid");
    let family = objective.family();
    let init: Vec<f64> = family
        .free()
        .iter()
        .map(|&i| family.parameters()[i].spec.init())
        .collect();
    let designs = start_points(&init, &Bounds::new(&family.free_bounds()), (n / 50).max(64), 1);
    let all = rate(designs.len(), || {
        designs.par_iter().for_each(|x| {
            std::hint::black_box(objective.cost(x));
        })
    });
    if variant != ObjectiveVariant::Plain {
        return (all, 0.0);
    }
    let few = &designs[..(designs.len() / 2).max(32)];
    let one = rate(few.len(), || {
        for x in few {
            std::hint::black_box(objective.cost(x));
        }
    });
    (all, one)
}

/// Direct-kinematics solves per second on `n / 20` (1000 to 200,000) length
/// sets of rotated poses of `design` (all threads, then one on half of them).
fn dkp_rates(design: &Design, n: usize) -> (f64, f64) {
    use crate::pose::direct::{self, DkOptions};
    let m = (n / 20).clamp(1000, 200_000);
    let sets: Vec<[f64; 6]> = bench_points(m)
        .iter()
        .enumerate()
        .map(|(k, p)| {
            let t = k as f64;
            let phi = Vec3::new(0.05 * (1.3 * t).sin(), 0.05 * (0.7 * t).cos(), 0.1 * (0.3 * t).sin());
            direct::lengths(design, p, &nalgebra::Rotation3::new(phi))
        })
        .collect();
    let opts = DkOptions::default();
    let mut out = vec![direct::solve(design, &sets[0], &Vec3::new(0.0, 0.0, -1.0), &opts); m];
    let all = rate(m, || direct::solve_batch(design, &sets, None, &opts, &mut out));
    let half = m / 2;
    let one = rate(half, || {
        for (o, l) in out[..half].iter_mut().zip(&sets[..half]) {
            *o = direct::solve(design, l, &direct::translational_guess(design, l), &opts);
        }
    });
    (all, one)
}

/// The workspace kernel over every row of `grid`, rows in parallel, each
/// written into a per-thread column buffer and dropped: what the summary
/// costs without its statistics.
fn kernel_only(kernel: &WorkspaceKernel, grid: &crate::workspace::grid::Grid, level: SimdLevel) {
    use crate::kernel::{ColumnBuffer, Points};
    let xs = grid.axis(0);
    let [nx, ny, nz] = grid.n;
    (0..ny * nz).into_par_iter().for_each_init(
        || ColumnBuffer::with_len(nx),
        |cols, row| {
            let (y, z) = (grid.value(1, row % ny), grid.value(2, row / ny));
            wk_eval(kernel, level, &xs, y, z, cols);
            std::hint::black_box(cols.point(nx - 1));
        },
    );
    fn wk_eval(k: &WorkspaceKernel, level: SimdLevel, xs: &[f64], y: f64, z: f64, cols: &mut ColumnBuffer) {
        k.eval_batch(Exec::serial_at(level), Points::Row { xs, y, z }, cols.columns(xs.len()));
    }
}

/// Run all measurements on `n` poses; `stage` is told what is measured next
/// (for a progress display).
pub fn run(n: usize, stage: &dyn Fn(&str)) -> BenchReport {
    stage("sensitivity kernels");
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
    let soa_all = |k: &SensitivityKernel, b: &mut SensitivityBatch| {
        k.eval_batch(Exec::PARALLEL, BatchIo::Soa(soa.view(), b.columns()))
    };
    let soa_head = |k: &SensitivityKernel, exec, b: &mut SensitivityBatch| {
        k.eval_batch(exec, BatchIo::Soa(head, first(b, single)))
    };
    let sensitivity = rate(n, || soa_all(&kg, &mut batch));
    let sensitivity_1 = rate(single, || soa_head(&kg, Exec::SERIAL, &mut batch));
    let portable_1 = rate(single, || {
        soa_head(&kg, Exec::serial_at(SimdLevel::Portable), &mut batch)
    });
    let mut aos = vec![Sensitivity::default(); n];
    let aos_rate = rate(n, || kg.eval_batch(Exec::PARALLEL, BatchIo::Aos(&points, &mut aos)));
    let midpoint = rate(n, || soa_all(&km, &mut batch));
    let midpoint_1 = rate(single, || soa_head(&km, Exec::SERIAL, &mut batch));
    let small = n.min(1 << 16);
    let hot = Positions::new(&soa.x[..small], &soa.y[..small], &soa.z[..small]);
    let in_cache = |k: &SensitivityKernel, b: &mut SensitivityBatch| {
        rate(16 * small, || {
            for _ in 0..16 {
                k.eval_batch(Exec::PARALLEL, BatchIo::Soa(hot, first(b, small)));
            }
        })
    };
    let sensitivity_hot = in_cache(&kg, &mut batch);
    let midpoint_hot = in_cache(&km, &mut batch);
    stage("full per-pose path");
    let full_n = (n / 16).max(1);
    let mut full_out = Vec::with_capacity(full_n);
    let full = rate(full_n, || {
        full_out.clear();
        full_out.par_extend(points[..full_n].par_iter().map(|p| crate::pose::evaluate(&general, p)));
    });
    stage("workspace summary, 100^3 grid");
    let req = bench_requirement(&general);
    let wk = WorkspaceKernel::new(&general, &req);
    let grid = bench_grid();
    let ws = 1.0
        / rate_of(WORKSPACE_REPEATS, 1, || {
            std::hint::black_box(summarise(&wk, &grid, level, None, &|_| {}));
        });
    let one_thread = rayon::ThreadPoolBuilder::new()
        .num_threads(1)
        .build()
        .expect("a one-thread pool starts");
    let ws_1 = 1.0
        / one_thread.install(|| {
            rate_of(WORKSPACE_REPEATS, 1, || {
                std::hint::black_box(summarise(&wk, &grid, level, None, &|_| {}));
            })
        });
    let ws_kernel = rate_of(WORKSPACE_REPEATS, grid.len(), || kernel_only(&wk, &grid, level));
    let ws_kernel_1 = one_thread.install(|| rate_of(WORKSPACE_REPEATS, grid.len(), || kernel_only(&wk, &grid, level)));
    stage("tension margins: Clarabel and closed form");
    let lp_points = &points[..(n / 200).clamp(1, 4000)];
    let margins = |make: &(dyn Fn() -> Box<dyn TensionSolver> + Sync)| {
        rate(lp_points.len(), || {
            lp_points.par_iter().for_each_init(make, |s, p| {
                let g = crate::pose::PoseGeometry::at(&general, p);
                let m = crate::pose::m_matrix_pairs(&general, &g.cables);
                let _ = std::hint::black_box(s.margin(&m));
            })
        })
    };
    let clarabel = margins(&|| Box::new(ClarabelSolver::new(&req.wrench, req.limits)));
    let lu = margins(&|| Box::new(ClosedForm::new(&req.wrench, req.limits)));
    stage("direct kinematics");
    let (dkp, dkp_1) = dkp_rates(&general, n);
    stage("optimiser objective");
    let (objective, objective_1) = objective_rates(n, ObjectiveVariant::Plain);
    let (interference, _) = objective_rates(n, ObjectiveVariant::Interference);
    let (robust, _) = objective_rates(n, ObjectiveVariant::Robust);
    stage("FMA peak");
    let lanes = lanes_at(level);
    let fma = fma_peak(level);
    BenchReport {
        lanes,
        fma_vectors_per_second_peak: fma,
        fma_peak_gflops: fma * 2.0 * lanes as f64 / 1e9,
        workspace_summary_1e6_points_s: ws,
        workspace_points_per_second: grid.len() as f64 / ws,
        workspace_points_per_second_1_thread: grid.len() as f64 / ws_1,
        workspace_kernel_points_per_second: ws_kernel,
        workspace_kernel_points_per_second_1_thread: ws_kernel_1,
        clarabel_poses_per_second: clarabel,
        closed_form_lu_poses_per_second: lu,
        objective_evaluations_per_second: objective,
        objective_evaluations_per_second_1_thread: objective_1,
        objective_evaluations_per_second_robust: robust,
        objective_evaluations_per_second_interference: interference,
        dkp_solves_per_second: dkp,
        dkp_solves_per_second_1_thread: dkp_1,
        threads: rayon::current_num_threads(),
        simd_level: level,
        poses: n,
        sensitivity_poses_per_second: sensitivity,
        sensitivity_poses_per_second_1_thread: sensitivity_1,
        sensitivity_poses_per_second_portable_1_thread: portable_1,
        sensitivity_poses_per_second_array_of_structs: aos_rate,
        midpoint_poses_per_second: midpoint,
        sensitivity_poses_per_second_in_cache: sensitivity_hot,
        midpoint_poses_per_second_in_cache: midpoint_hot,
        midpoint_poses_per_second_1_thread: midpoint_1,
        full_poses_per_second: full,
        method: "best of 7 timed runs after two warm-ups; structure-of-arrays positions pre-generated on a grid; \
                 single-thread figures on min(poses, 2^20) poses, full path on poses/16, \
                 LP margins on poses/200 (at most 4000) poses, workspace summary and its kernel alone on a 100^3 grid \
                 (all threads, then one for the summary; best of 30), \
                 objective on poses/50 (at least 64) designs of the default spec; \
                 direct kinematics on poses/20 (1000 to 200000) rotated poses; \
                 FMA peak: 12 independent chains per thread on every thread at once, best of 3"
            .into(),
    }
}

#[cfg(test)]
mod tests {
    /// Every measurement is announced before it runs (the progress shown
    /// by `cspr bench` on a terminal), in order, once.
    #[test]
    fn every_stage_is_announced() {
        let seen = std::sync::Mutex::new(Vec::<String>::new());
        let report = super::run(2000, &|s| seen.lock().unwrap().push(s.to_string()));
        assert_eq!(
            seen.into_inner().unwrap(),
            [
                "sensitivity kernels",
                "full per-pose path",
                "workspace summary, 100^3 grid",
                "tension margins: Clarabel and closed form",
                "direct kinematics",
                "optimiser objective",
                "FMA peak"
            ]
        );
        assert!(report.objective_evaluations_per_second > 0.0);
    }
}
