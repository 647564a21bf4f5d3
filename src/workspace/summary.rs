//! Grid summaries: counts, volumes, index statistics and worst points over a
//! workspace grid, rows in parallel with rayon.

use std::sync::atomic::{AtomicU64, Ordering};

use rayon::prelude::*;
use serde::Serialize;

use crate::design::Vec3;
use crate::kernel::{ColumnBuffer, Exec, PointResult, Points, SimdLevel, WorkspaceKernel};
use crate::workspace::grid::Grid;

pub use crate::task::Statistic;

/// mean, 95th percentile (nearest rank) and maximum of an index.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, serde::Deserialize, schemars::JsonSchema)]
pub struct Stats {
    /// arithmetic mean
    pub mean: f64,
    /// 95th percentile, nearest-rank: the ceil(0.95 n)-th smallest value
    pub p95: f64,
    /// maximum
    pub max: f64,
}

/// A value and where it occurs.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, serde::Deserialize, schemars::JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct Located {
    /// the value
    pub value: f64,
    /// the grid point, design unit
    pub position: [f64; 3],
}

/// What a grid summary finds.
#[derive(Debug, Clone, PartialEq, Serialize, serde::Deserialize)]
pub struct Summary {
    /// grid points
    pub points: usize,
    /// actuation-singular points
    pub actuation_singular: usize,
    /// constraint-singular points (and not actuation-singular)
    pub constraint_singular: usize,
    /// points in the static equilibrium workspace (non-singular, all tensions > 0)
    pub in_sew: usize,
    /// in-SEW points weighted by the trapezoidal rule (1/2 per axis on which
    /// the point lies on a face of the box): times the cell volume, the SEW
    /// volume inside the box
    pub sew_weight: f64,
    /// non-singular points whose requirement margin is >= 0
    pub feasible: usize,
    /// non-singular points whose margin the override solver could not compute
    pub unsolved: usize,
    /// sigma_p over in-SEW points
    pub sigma_p: Option<Stats>,
    /// sigma_r over in-SEW points
    pub sigma_r: Option<Stats>,
    /// largest sigma_p over in-SEW points
    pub worst_sigma_p: Option<Located>,
    /// largest sigma_r over in-SEW points
    pub worst_sigma_r: Option<Located>,
    /// smallest requirement margin over non-singular points, N
    pub min_margin: Option<Located>,
    /// smallest |det M_sup| over all points (clearance from plane Pi)
    pub min_det_m_sup: Option<Located>,
    /// smallest |pi_A| / (|d_12||d_34||d_56|) over all points (clearance
    /// from quadric Sigma)
    pub min_pi_a_ratio: Option<Located>,
    /// smallest distance between two cables over all points, design unit
    /// (None unless the kernel is built
    /// [`WorkspaceKernel::with_interference`])
    pub min_cable_distance: Option<Located>,
}

impl Stats {
    /// The one a statistic names.
    pub fn get(&self, statistic: Statistic) -> f64 {
        match statistic {
            Statistic::Mean => self.mean,
            Statistic::P95 => self.p95,
            Statistic::Max => self.max,
        }
    }
}

/// Nearest-rank statistics by selection (no sort); `values` is reordered.
pub fn stats(values: &mut [f64]) -> Option<Stats> {
    if values.is_empty() {
        return None;
    }
    let n = values.len();
    let mean = values.iter().sum::<f64>() / n as f64;
    let rank = ((0.95 * n as f64).ceil() as usize).clamp(1, n);
    let (_, p95, above) = values.select_nth_unstable_by(rank - 1, f64::total_cmp);
    let p95 = *p95;
    let max = above.iter().copied().fold(p95, f64::max);
    Some(Stats { mean, p95, max })
}

#[derive(Debug, Clone, Default)]
struct Acc {
    actuation: usize,
    constraint: usize,
    in_sew: usize,
    sew_weight: f64,
    feasible: usize,
    unsolved: usize,
    sigma_p: Vec<f64>,
    sigma_r: Vec<f64>,
    worst_p: Option<(f64, usize)>,
    worst_r: Option<(f64, usize)>,
    min_margin: Option<(f64, usize)>,
    min_det: Option<(f64, usize)>,
    min_pi: Option<(f64, usize)>,
    min_cable: Option<(f64, usize)>,
}

fn better(cur: Option<(f64, usize)>, v: f64, i: usize, larger: bool) -> Option<(f64, usize)> {
    match cur {
        Some((c, ci)) if (larger && v <= c) || (!larger && v >= c) => Some((c, ci)),
        _ => Some((v, i)),
    }
}

impl Acc {
    fn add(&mut self, i: usize, weight: f64, r: &PointResult) {
        self.min_det = better(self.min_det, r.det_m_sup, i, false);
        self.min_pi = better(self.min_pi, r.pi_a_ratio, i, false);
        if r.cable_distance.is_finite() {
            self.min_cable = better(self.min_cable, r.cable_distance, i, false);
        }
        if r.singular.actuation {
            self.actuation += 1;
            return;
        }
        if r.singular.constraint {
            self.constraint += 1;
            return;
        }
        if r.margin.is_nan() {
            self.unsolved += 1;
        } else {
            self.min_margin = better(self.min_margin, r.margin, i, false);
            if r.wrench_feasible() {
                self.feasible += 1;
            }
        }
        if r.in_sew() {
            self.in_sew += 1;
            self.sew_weight += weight;
            self.sigma_p.push(r.sigma_p);
            self.sigma_r.push(r.sigma_r);
            self.worst_p = better(self.worst_p, r.sigma_p, i, true);
            self.worst_r = better(self.worst_r, r.sigma_r, i, true);
        }
    }

    /// The results of grid row `row`, weighted by the trapezoidal rule.
    fn add_row(&mut self, grid: &Grid, row: usize, results: &[PointResult]) {
        let [nx, ny, _] = grid.n;
        let w_yz = grid.trapezoid_weight(1, row % ny) * grid.trapezoid_weight(2, row / ny);
        for (ix, r) in results.iter().enumerate() {
            self.add(row * nx + ix, w_yz * grid.trapezoid_weight(0, ix), r);
        }
    }

    fn merge(mut self, mut o: Acc) -> Acc {
        self.actuation += o.actuation;
        self.constraint += o.constraint;
        self.in_sew += o.in_sew;
        self.sew_weight += o.sew_weight;
        self.feasible += o.feasible;
        self.unsolved += o.unsolved;
        self.sigma_p.append(&mut o.sigma_p);
        self.sigma_r.append(&mut o.sigma_r);
        for (mine, theirs, larger) in [
            (&mut self.worst_p, o.worst_p, true),
            (&mut self.worst_r, o.worst_r, true),
            (&mut self.min_margin, o.min_margin, false),
            (&mut self.min_det, o.min_det, false),
            (&mut self.min_pi, o.min_pi, false),
            (&mut self.min_cable, o.min_cable, false),
        ] {
            if let Some((v, i)) = theirs {
                *mine = better(*mine, v, i, larger);
            }
        }
        self
    }
}

/// Per-row scratch columns and results (one allocation per rayon task, not
/// per point).
struct Scratch {
    cols: ColumnBuffer,
    points: Vec<PointResult>,
}

impl Scratch {
    fn new(n: usize) -> Self {
        Scratch {
            cols: ColumnBuffer::with_len(n),
            points: vec![PointResult::default(); n],
        }
    }

    /// Grid row `row` (x varying) into `dst`, with the margin replaced by
    /// `margin_override` at non-singular points (NaN where it could not solve).
    #[allow(clippy::too_many_arguments)]
    fn eval_row(
        &mut self,
        kernel: &WorkspaceKernel,
        grid: &Grid,
        xs: &[f64],
        level: SimdLevel,
        margin_override: Option<&MarginFn<'_>>,
        row: usize,
        dst: &mut [PointResult],
    ) {
        let (nx, ny) = (grid.n[0], grid.n[1]);
        let (y, z) = (grid.value(1, row % ny), grid.value(2, row / ny));
        kernel.eval_batch(Exec::serial_at(level), Points::Row { xs, y, z }, self.cols.columns(nx));
        for (ix, d) in dst.iter_mut().enumerate() {
            *d = self.cols.point(ix);
            if let (Some(f), false) = (margin_override, d.singular.any()) {
                d.margin = f(row * nx + ix, &Vec3::new(xs[ix], y, z)).unwrap_or(f64::NAN);
            }
        }
    }
}

/// How the requirement margin of a pose is computed when not by the kernel's
/// closed form (e.g. by the Clarabel LP): called per non-singular point with
/// its index and position, returns the margin (None: could not be solved).
pub type MarginFn<'a> = dyn Fn(usize, &Vec3) -> Option<f64> + Sync + 'a;

/// Summarise a grid. `margin_override`, when given, replaces the kernel's
/// closed-form requirement margin at every non-singular point. `progress`
/// is called with the number of points done so far (from any thread).
pub fn summarise(
    kernel: &WorkspaceKernel,
    grid: &Grid,
    level: SimdLevel,
    margin_override: Option<&MarginFn<'_>>,
    progress: &(dyn Fn(u64) + Sync),
) -> Summary {
    let xs = grid.axis(0);
    let [nx, ny, nz] = grid.n;
    let done = AtomicU64::new(0);
    let acc = (0..ny * nz)
        .into_par_iter()
        .fold(
            || (Acc::default(), Scratch::new(nx)),
            |(mut acc, mut scratch), row| {
                let mut points = std::mem::take(&mut scratch.points);
                scratch.eval_row(kernel, grid, &xs, level, margin_override, row, &mut points);
                acc.add_row(grid, row, &points);
                scratch.points = points;
                progress(done.fetch_add(nx as u64, Ordering::Relaxed) + nx as u64);
                (acc, scratch)
            },
        )
        .map(|(acc, _)| acc)
        .reduce(Acc::default, Acc::merge);
    finish(grid, acc)
}

/// The summary of points already evaluated by [`evaluate_grid`]: the same
/// as [`summarise`], which streams the rows instead of storing them.
pub fn summarise_points(grid: &Grid, points: &[PointResult]) -> Summary {
    let nx = grid.n[0];
    assert_eq!(points.len(), grid.len(), "one result per grid point");
    let acc = points
        .par_chunks(nx)
        .enumerate()
        .fold(Acc::default, |mut acc, (row, results)| {
            acc.add_row(grid, row, results);
            acc
        })
        .reduce(Acc::default, Acc::merge);
    finish(grid, acc)
}

fn finish(grid: &Grid, mut acc: Acc) -> Summary {
    let located = |o: Option<(f64, usize)>| {
        o.map(|(value, i)| Located {
            value,
            position: grid.point(i).into(),
        })
    };
    Summary {
        points: grid.len(),
        actuation_singular: acc.actuation,
        constraint_singular: acc.constraint,
        in_sew: acc.in_sew,
        sew_weight: acc.sew_weight,
        feasible: acc.feasible,
        unsolved: acc.unsolved,
        sigma_p: stats(&mut acc.sigma_p),
        sigma_r: stats(&mut acc.sigma_r),
        worst_sigma_p: located(acc.worst_p),
        worst_sigma_r: located(acc.worst_r),
        min_margin: located(acc.min_margin),
        min_det_m_sup: located(acc.min_det),
        min_pi_a_ratio: located(acc.min_pi),
        min_cable_distance: located(acc.min_cable),
    }
}

/// Every grid point's result in grid order (x fastest), for `--grid-out`
/// (then [`summarise_points`]); `margin_override` and `progress` as in
/// [`summarise`] (the margin is NaN where the override could not solve).
pub fn evaluate_grid(
    kernel: &WorkspaceKernel,
    grid: &Grid,
    level: SimdLevel,
    margin_override: Option<&MarginFn<'_>>,
    progress: &(dyn Fn(u64) + Sync),
) -> Vec<PointResult> {
    let xs = grid.axis(0);
    let [nx, ny, nz] = grid.n;
    let done = AtomicU64::new(0);
    let mut out = vec![PointResult::default(); grid.len()];
    out.par_chunks_mut(nx).enumerate().for_each_init(
        || Scratch::new(nx),
        |scratch, (row, dst)| {
            scratch.eval_row(kernel, grid, &xs, level, margin_override, row, dst);
            progress(done.fetch_add(nx as u64, Ordering::Relaxed) + nx as u64);
        },
    );
    debug_assert_eq!(out.len(), nx * ny * nz);
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn nearest_rank_statistics() {
        let mut v: Vec<f64> = (1..=100).rev().map(f64::from).collect();
        let s = stats(&mut v).unwrap();
        assert_eq!(s.p95, 95.0);
        assert_eq!(s.max, 100.0);
        assert!((s.mean - 50.5).abs() < 1e-12);
        assert_eq!(stats(&mut [7.0]).unwrap().p95, 7.0);
        assert!(stats(&mut []).is_none());
    }

    /// The stored route (`evaluate_grid` + `summarise_points`, for
    /// `--grid-out`) and the streaming one agree, override and all.
    #[test]
    fn stored_and_streamed_summaries_agree() {
        use crate::fixtures::{bench_requirement, reference_design};
        use crate::kernel::detected_level;
        let design = reference_design(Vec3::new(0.013, -0.021, 0.008));
        let kernel = WorkspaceKernel::new(&design, &bench_requirement(&design));
        // the top face lies on plane Pi (through the A*_k), so singular
        // points are included
        let z_pi = design.a_star()[0].z;
        let grid = Grid {
            min: [-0.6, -0.5, z_pi - 1.5],
            max: [0.5, 0.6, z_pi],
            n: [23, 19, 31],
        };
        let level = detected_level();
        let odd = |i: usize, p: &Vec3| (i % 7 != 3).then_some(p.z + 0.5);
        for margin in [None, Some(&odd as &MarginFn)] {
            let streamed = summarise(&kernel, &grid, level, margin, &|_| {});
            let points = evaluate_grid(&kernel, &grid, level, margin, &|_| {});
            let stored = summarise_points(&grid, &points);
            assert!(streamed.actuation_singular + streamed.constraint_singular > 0);
            assert!(streamed.in_sew > 0 && streamed.in_sew < grid.len());
            assert_eq!(margin.is_some(), streamed.unsolved > 0);
            // exactly: the weights are multiples of 1/8 (exact sums) and the
            // index values are merged in grid order by both routes
            assert_eq!(stored, streamed);
        }
    }

    /// The summary against brute force over `pose::evaluate` (the reference
    /// path: J by the paper's equations, indices over all sign vectors,
    /// tensions, the closed-form margin from J_p), point by point, on a
    /// general design whose grid holds singular, infeasible and feasible
    /// points (issue 9, item 26: the summary's numerics at library level).
    #[test]
    fn summary_matches_brute_force_over_the_reference_path() {
        use crate::fixtures::{bench_requirement, reference_design};
        use crate::workspace::feasibility::closed_form_margin_from_jp;
        let design = reference_design(Vec3::new(0.013, -0.021, 0.008));
        let req = bench_requirement(&design);
        let kernel = WorkspaceKernel::new(&design, &req);
        let z_pi = design.a_star()[0].z;
        let grid = Grid {
            min: [-0.7, -0.6, z_pi - 1.6],
            max: [0.6, 0.7, z_pi],
            n: [17, 13, 21],
        };
        let s = summarise(&kernel, &grid, crate::kernel::detected_level(), None, &|_| {});
        let (mut act, mut con, mut sew, mut feasible) = (0, 0, 0, 0);
        let (mut sum_p, mut sum_r, mut max_p, mut max_r) = (0.0, 0.0, 0.0f64, 0.0f64);
        let mut min_margin = f64::INFINITY;
        for i in 0..grid.len() {
            let r = crate::pose::evaluate(&design, &grid.point(i));
            if r.singular.actuation {
                act += 1;
                continue;
            }
            if r.singular.constraint {
                con += 1;
                continue;
            }
            let m = closed_form_margin_from_jp(r.jacobian.j_p.as_ref().unwrap(), &req.wrench, &req.limits);
            min_margin = min_margin.min(m);
            feasible += usize::from(m >= 0.0);
            if r.in_sew {
                sew += 1;
                let (p, q) = (r.position_indices.unwrap().sigma, r.rotation_indices.unwrap().sigma);
                (sum_p, sum_r, max_p, max_r) = (sum_p + p, sum_r + q, max_p.max(p), max_r.max(q));
            }
        }
        assert!(
            act > 0 && sew > 0 && feasible > 0 && feasible < sew,
            "{act} {con} {sew} {feasible}"
        );
        assert_eq!(
            (s.actuation_singular, s.constraint_singular, s.in_sew, s.feasible),
            (act, con, sew, feasible)
        );
        let close = |a: f64, b: f64| (a - b).abs() <= 1e-9 * b.abs().max(1.0);
        let (sp, sr) = (s.sigma_p.unwrap(), s.sigma_r.unwrap());
        assert!(close(sp.mean, sum_p / sew as f64) && close(sr.mean, sum_r / sew as f64));
        assert!(close(sp.max, max_p) && close(sr.max, max_r));
        assert!(close(s.min_margin.unwrap().value, min_margin));
    }
}
