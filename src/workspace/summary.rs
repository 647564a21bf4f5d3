//! Grid summaries: counts, volumes, index statistics and worst points over a
//! workspace grid, rows in parallel with rayon.

use std::sync::atomic::{AtomicU64, Ordering};

use rayon::prelude::*;
use serde::Serialize;

use crate::design::Vec3;
use crate::kernel::reduce::{point_values, reduce_segment, MAX_SEGMENT};
use crate::kernel::{ColumnBuffer, Exec, PointResult, Points, Positions, ReadColumns, SimdLevel, WorkspaceKernel};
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

/// The largest values of a stream, enough of them for the 95th percentile:
/// every value above `floor` is kept until twice `keep` are, then all but
/// the `keep` largest are dropped (selection, no sort) and `floor` rises to
/// the smallest kept. Dropping values equal to `floor` then leaves the
/// multiset of the `keep` largest unchanged, so the union of several
/// streams' buffers holds the `keep` largest of their union.
#[derive(Debug, Clone)]
struct Largest {
    keep: usize,
    values: Vec<f64>,
    floor: f64,
    /// the floor it started from: values at or below it were never kept
    prior: f64,
}

impl Largest {
    fn new(keep: usize, prior: f64) -> Self {
        Largest {
            keep: keep.max(1),
            values: Vec::new(),
            floor: prior,
            prior,
        }
    }

    /// True when the `j` largest values of the stream are all above the
    /// prior floor (then they are all here): at least `j` kept values are.
    fn covers(&self, j: usize) -> bool {
        self.prior == f64::NEG_INFINITY || self.values.iter().filter(|v| v.total_cmp(&self.prior).is_gt()).count() >= j
    }

    #[inline]
    fn push(&mut self, v: f64) {
        if v.total_cmp(&self.floor).is_gt() {
            self.values.push(v);
            if self.values.len() >= 2 * self.keep {
                self.compact();
            }
        }
    }

    fn compact(&mut self) {
        let drop = self.values.len().saturating_sub(self.keep);
        if drop == 0 {
            return;
        }
        // descending: the `keep` largest to the front, no move of the rest
        let (_, &mut smallest_kept, _) = self.values.select_nth_unstable_by(self.keep - 1, |a, b| b.total_cmp(a));
        self.floor = smallest_kept;
        self.values.truncate(self.keep);
    }

    fn merge(&mut self, mut o: Largest) {
        self.values.append(&mut o.values);
        if self.floor.total_cmp(&o.floor).is_lt() {
            self.floor = o.floor;
        }
        // values at or below the larger floor may stay: selection ignores them
        if self.values.len() >= 2 * self.keep {
            self.compact();
        }
    }

    /// The `j`-th largest value (1-based) of the stream, `j <= keep`, or of
    /// all of it when it had fewer than `keep` values.
    fn nth_largest(mut self, j: usize) -> Option<f64> {
        let n = self.values.len();
        if j == 0 || j > n {
            return None;
        }
        let (_, &mut v, _) = self.values.select_nth_unstable_by(n - j, f64::total_cmp);
        Some(v)
    }
}

/// Nearest-rank statistics from a stream's count, sum, maximum and largest
/// values; the same numbers as [`stats`] on all of its values (the sum in
/// the stream's order).
fn stats_of(n: usize, sum: f64, max: f64, largest: Largest) -> Option<Stats> {
    if n == 0 {
        return None;
    }
    let p95 = largest.nth_largest(p95_from_top(n))?;
    Some(Stats {
        mean: sum / n as f64,
        p95,
        max,
    })
}

/// A value and its point index; the smaller (`min`) or larger wins, ties go
/// to the lower index, NaN never wins: the result does not depend on the
/// order in which points are seen.
#[inline]
fn take(cur: &mut Option<(f64, usize)>, v: f64, i: usize, larger: bool) {
    match *cur {
        Some((c, ci)) => {
            let wins = if larger { v > c } else { v < c };
            if wins || (v == c && i < ci) {
                *cur = Some((v, i));
            }
        }
        None if !v.is_nan() => *cur = Some((v, i)),
        None => {}
    }
}

/// The part of a summary that any number of threads accumulate to the same
/// result in any order: counts, extreme values (ties to the lower index) and
/// the largest index values. The sums, which do depend on the order, go to
/// per-row slots instead (see [`RowSums`]).
#[derive(Debug, Clone)]
struct Acc {
    actuation: usize,
    constraint: usize,
    in_sew: usize,
    feasible: usize,
    unsolved: usize,
    worst_p: Option<(f64, usize)>,
    worst_r: Option<(f64, usize)>,
    min_margin: Option<(f64, usize)>,
    min_det: Option<(f64, usize)>,
    min_pi: Option<(f64, usize)>,
    min_cable: Option<(f64, usize)>,
    largest_p: Largest,
    largest_r: Largest,
}

/// One grid row's sums, x ascending: sigma_p and sigma_r over its in-SEW
/// points and their trapezoidal weights. Summed over rows in row order they
/// make the means and the SEW weight independent of the thread count.
type RowSums = [f64; 3];

impl Acc {
    /// For a grid of `points`: keeps the ceil(5 %) + 2 largest index values
    /// above the floors `prior` (sigma_p, sigma_r).
    fn new(points: usize, prior: [f64; 2]) -> Self {
        let keep = (0.05 * points as f64).ceil() as usize + 2;
        Acc {
            actuation: 0,
            constraint: 0,
            in_sew: 0,
            feasible: 0,
            unsolved: 0,
            worst_p: None,
            worst_r: None,
            min_margin: None,
            min_det: None,
            min_pi: None,
            min_cable: None,
            largest_p: Largest::new(keep, prior[0]),
            largest_r: Largest::new(keep, prior[1]),
        }
    }

    /// Points `x0..x0 + n` of grid row `row` from their columns, x weights
    /// `wx` (the whole row's), their sums added to `sums`: the SIMD
    /// reduction of [`reduce_segment`], then the extremes located (the
    /// first of equal values, only when they beat the accumulator's) and
    /// the values above the percentile floors pushed.
    #[allow(clippy::too_many_arguments)]
    fn add_segment(
        &mut self,
        level: SimdLevel,
        grid: &Grid,
        wx: &[f64],
        row: usize,
        x0: usize,
        c: &ReadColumns<'_>,
        sums: &mut RowSums,
    ) {
        let [nx, ny, _] = grid.n;
        let n = c.sigma_p.len();
        let w_yz = grid.trapezoid_weight(1, row % ny) * grid.trapezoid_weight(2, row / ny);
        let floors = [self.largest_p.floor, self.largest_r.floor];
        let seg = reduce_segment(level, c, &wx[x0..x0 + n], w_yz, floors);
        self.actuation += seg.counts[0] as usize;
        self.constraint += seg.counts[1] as usize;
        self.unsolved += seg.counts[2] as usize;
        self.feasible += seg.counts[3] as usize;
        self.in_sew += seg.counts[4] as usize;
        for (s, v) in sums.iter_mut().zip(seg.sums) {
            *s += v;
        }
        let first = row * nx + x0;
        let low_acc = [
            &mut self.min_det,
            &mut self.min_pi,
            &mut self.min_cable,
            &mut self.min_margin,
        ];
        for (q, (acc, best)) in low_acc.into_iter().zip(seg.low).enumerate() {
            if best < f64::INFINITY && acc.is_none_or(|(a, _)| best < a) {
                let k = (0..n)
                    .find(|&k| point_values(c, k).2[q] == best)
                    .expect("the minimum is a value");
                *acc = Some((best, first + k));
            }
        }
        let high_acc = [&mut self.worst_p, &mut self.worst_r];
        for (q, (acc, best)) in high_acc.into_iter().zip(seg.high).enumerate() {
            if best > f64::NEG_INFINITY && acc.is_none_or(|(a, _)| best > a) {
                let k = (0..n)
                    .find(|&k| point_values(c, k).3[q] == best)
                    .expect("the maximum is a value");
                *acc = Some((best, first + k));
            }
        }
        for (word, &bits) in seg.above.iter().enumerate() {
            let mut bits = bits;
            while bits != 0 {
                let r = 64 * word + bits.trailing_zeros() as usize;
                bits &= bits - 1;
                for k in r * seg.lanes..((r + 1) * seg.lanes).min(n) {
                    if point_values(c, k).1 {
                        self.largest_p.push(c.sigma_p[k]);
                        self.largest_r.push(c.sigma_r[k]);
                    }
                }
            }
        }
    }

    fn merge(mut self, o: Acc) -> Acc {
        self.actuation += o.actuation;
        self.constraint += o.constraint;
        self.in_sew += o.in_sew;
        self.feasible += o.feasible;
        self.unsolved += o.unsolved;
        for (mine, theirs, larger) in [
            (&mut self.worst_p, o.worst_p, true),
            (&mut self.worst_r, o.worst_r, true),
            (&mut self.min_margin, o.min_margin, false),
            (&mut self.min_det, o.min_det, false),
            (&mut self.min_pi, o.min_pi, false),
            (&mut self.min_cable, o.min_cable, false),
        ] {
            if let Some((v, i)) = theirs {
                take(mine, v, i, larger);
            }
        }
        self.largest_p.merge(o.largest_p);
        self.largest_r.merge(o.largest_r);
        self
    }
}

/// Points per kernel call: a row is evaluated in segments of at most this
/// many points, so the scratch columns (11 x 8 bytes per point) stay in the
/// L1/L2 cache whatever the row length.
const SEGMENT: usize = MAX_SEGMENT;

/// Grid points per rayon work item (whole rows): enough to make the task
/// and progress overhead negligible, few enough to balance two threads on a
/// 10^5-point grid.
const POINTS_PER_TASK: usize = 16_384;

/// How the requirement margin of a pose is computed when not by the kernel's
/// closed form (e.g. by the Clarabel LP): called per non-singular point with
/// its index and position, returns the margin (None: could not be solved).
pub type MarginFn<'a> = dyn Fn(usize, &Vec3) -> Option<f64> + Sync + 'a;

/// Evaluate points `x0..x0 + n` of grid row `row` into `cols` (margins
/// replaced by `margin_override` at non-singular points, NaN where it could
/// not solve).
#[allow(clippy::too_many_arguments)]
fn eval_segment(
    kernel: &WorkspaceKernel,
    grid: &Grid,
    xs: &[f64],
    level: SimdLevel,
    margin_override: Option<&MarginFn<'_>>,
    row: usize,
    x0: usize,
    cols: &mut ColumnBuffer,
) -> usize {
    let (nx, ny) = (grid.n[0], grid.n[1]);
    let n = (nx - x0).min(SEGMENT);
    let (y, z) = (grid.value(1, row % ny), grid.value(2, row / ny));
    let seg = &xs[x0..x0 + n];
    kernel.eval_batch(Exec::serial_at(level), Points::Row { xs: seg, y, z }, cols.columns(n));
    if let Some(f) = margin_override {
        for (k, &x) in seg.iter().enumerate() {
            if !cols.point(k).singular.any() {
                let m = f(row * nx + x0 + k, &Vec3::new(x, y, z)).unwrap_or(f64::NAN);
                cols.set_margin(k, m);
            }
        }
    }
    n
}

/// Rows of `grid` in parallel, `rows_per_task` whole rows per work item:
/// `f(acc, row, sums)` for each row with its sums slot, accumulators merged
/// (in any order: see [`Acc`]), the row sums added in row order. The
/// largest-values buffers start at the floors `prior`; when fewer values
/// than the percentile needs were above them, the grid is accumulated again
/// from no floor, so the result never depends on `prior`.
fn accumulate<S: Send>(
    grid: &Grid,
    prior: [f64; 2],
    scratch: impl Fn() -> S + Sync + Send,
    f: impl Fn(&mut Acc, &mut S, usize, &mut RowSums) + Sync + Send,
    progress: &(dyn Fn(u64) + Sync),
) -> Summary {
    let [nx, ny, nz] = grid.n;
    let rows_per_task = (POINTS_PER_TASK / nx.max(1)).max(1);
    let mut sums = vec![[0.0; 3]; ny * nz];
    let done = AtomicU64::new(0);
    let acc = sums
        .par_chunks_mut(rows_per_task)
        .enumerate()
        .fold(
            || (Acc::new(grid.len(), prior), scratch()),
            |(mut acc, mut s), (task, slots)| {
                for (k, slot) in slots.iter_mut().enumerate() {
                    f(&mut acc, &mut s, task * rows_per_task + k, slot);
                }
                let n = (slots.len() * nx) as u64;
                progress(done.fetch_add(n, Ordering::Relaxed) + n);
                (acc, s)
            },
        )
        .map(|(acc, _)| acc)
        .reduce(|| Acc::new(grid.len(), prior), Acc::merge);
    let j = p95_from_top(acc.in_sew);
    let (covers_p, covers_r) = rayon::join(|| acc.largest_p.covers(j), || acc.largest_r.covers(j));
    if !(covers_p && covers_r) {
        return accumulate(grid, [f64::NEG_INFINITY; 2], scratch, f, progress);
    }
    let total = sums
        .iter()
        .fold([0.0; 3], |t, s| [t[0] + s[0], t[1] + s[1], t[2] + s[2]]);
    finish(grid, acc, total)
}

/// The nearest-rank 95th percentile of `n` values as the j-th largest: j
/// (0 when n = 0).
fn p95_from_top(n: usize) -> usize {
    if n == 0 {
        return 0;
    }
    n - ((0.95 * n as f64).ceil() as usize).clamp(1, n) + 1
}

/// Grids smaller than this get no sampled floors (their buffers are small).
const SAMPLE_MIN_POINTS: usize = 1 << 16;

/// Points of the sample behind the floors, spread evenly over the grid.
const SAMPLE_POINTS: usize = 8192;

/// The floors are the sample's values at this nearest rank: about 7 % of
/// the grid's values lie above it, and the 95th percentile (5 % above)
/// lies above it unless the sample's rank errs by 2 % (over 4 standard
/// errors for a sample of 8192 in the SEW); if it does, the summary is
/// accumulated again without floors.
const SAMPLE_RANK: f64 = 0.93;

/// Floors for the largest-values buffers (sigma_p, sigma_r): the
/// [`SAMPLE_RANK`] values of in-SEW points of an even sample of the grid
/// (-inf for small grids or when no sampled point is in the SEW). A floor
/// only saves work: [`accumulate`] checks it.
fn sample_floors(kernel: &WorkspaceKernel, grid: &Grid, level: SimdLevel) -> [f64; 2] {
    let len = grid.len();
    if len < SAMPLE_MIN_POINTS {
        return [f64::NEG_INFINITY; 2];
    }
    let mut cols = ColumnBuffer::with_len(SEGMENT);
    let (mut px, mut py, mut pz) = ([0.0; SEGMENT], [0.0; SEGMENT], [0.0; SEGMENT]);
    let (mut vp, mut vr) = (Vec::with_capacity(SAMPLE_POINTS), Vec::with_capacity(SAMPLE_POINTS));
    for start in (0..SAMPLE_POINTS).step_by(SEGMENT) {
        let m = (SAMPLE_POINTS - start).min(SEGMENT);
        for j in 0..m {
            let p = grid.point((start + j) * len / SAMPLE_POINTS);
            (px[j], py[j], pz[j]) = (p.x, p.y, p.z);
        }
        let at = Positions::new(&px[..m], &py[..m], &pz[..m]);
        kernel.eval_batch(Exec::serial_at(level), Points::List(at), cols.columns(m));
        for j in 0..m {
            let r = cols.point(j);
            if r.in_sew() {
                vp.push(r.sigma_p);
                vr.push(r.sigma_r);
            }
        }
    }
    [&mut vp, &mut vr].map(|v| {
        if v.is_empty() {
            return f64::NEG_INFINITY;
        }
        let rank = ((SAMPLE_RANK * v.len() as f64).ceil() as usize).clamp(1, v.len());
        *v.select_nth_unstable_by(rank - 1, f64::total_cmp).1
    })
}

/// Summarise a grid. `margin_override`, when given, replaces the kernel's
/// closed-form requirement margin at every non-singular point. `progress`
/// is called with the number of points done so far (from any thread).
///
/// One pass: each row is evaluated in segments into per-thread scratch
/// columns and accumulated straight from them; nothing per point is stored
/// but the largest 5 % of each index (for the 95th percentile). Every field
/// is the same on any number of threads, bit for bit.
pub fn summarise(
    kernel: &WorkspaceKernel,
    grid: &Grid,
    level: SimdLevel,
    margin_override: Option<&MarginFn<'_>>,
    progress: &(dyn Fn(u64) + Sync),
) -> Summary {
    let floors = sample_floors(kernel, grid, level);
    summarise_from(kernel, grid, level, margin_override, progress, floors)
}

/// [`summarise`] with the largest-values buffers starting at `floors`.
fn summarise_from(
    kernel: &WorkspaceKernel,
    grid: &Grid,
    level: SimdLevel,
    margin_override: Option<&MarginFn<'_>>,
    progress: &(dyn Fn(u64) + Sync),
    floors: [f64; 2],
) -> Summary {
    let xs = grid.axis(0);
    let wx: Vec<f64> = (0..grid.n[0]).map(|i| grid.trapezoid_weight(0, i)).collect();
    let nx = grid.n[0];
    accumulate(
        grid,
        floors,
        || ColumnBuffer::with_len(nx.min(SEGMENT)),
        |acc, cols, row, sums| {
            let mut x0 = 0;
            while x0 < nx {
                let n = eval_segment(kernel, grid, &xs, level, margin_override, row, x0, cols);
                acc.add_segment(level, grid, &wx, row, x0, &cols.read(n), sums);
                x0 += n;
            }
        },
        progress,
    )
}

/// The summary of points already evaluated by [`evaluate_grid`]: the same
/// as [`summarise`], which streams the rows instead of storing them.
pub fn summarise_points(grid: &Grid, points: &[PointResult]) -> Summary {
    let nx = grid.n[0];
    assert_eq!(points.len(), grid.len(), "one result per grid point");
    let wx: Vec<f64> = (0..nx).map(|i| grid.trapezoid_weight(0, i)).collect();
    // the level the streamed route runs at when given the detected one
    let level = crate::kernel::detected_level();
    accumulate(
        grid,
        [f64::NEG_INFINITY; 2],
        || ColumnBuffer::with_len(nx.min(SEGMENT)),
        |acc, cols, row, sums| {
            // the same segments and passes as the streamed route
            let mut x0 = 0;
            while x0 < nx {
                let n = (nx - x0).min(SEGMENT);
                for (k, p) in points[row * nx + x0..][..n].iter().enumerate() {
                    cols.set_point(k, p);
                }
                acc.add_segment(level, grid, &wx, row, x0, &cols.read(n), sums);
                x0 += n;
            }
        },
        &|_| {},
    )
}

fn finish(grid: &Grid, acc: Acc, [sum_p, sum_r, sew_weight]: RowSums) -> Summary {
    let located = |o: Option<(f64, usize)>| {
        o.map(|(value, i)| Located {
            value,
            position: grid.point(i).into(),
        })
    };
    let n = acc.in_sew;
    // the two selections are the serial tail of the summary: side by side
    let (largest_p, largest_r) = (acc.largest_p, acc.largest_r);
    let (sigma_p, sigma_r) = rayon::join(
        || acc.worst_p.and_then(|(max, _)| stats_of(n, sum_p, max, largest_p)),
        || acc.worst_r.and_then(|(max, _)| stats_of(n, sum_r, max, largest_r)),
    );
    Summary {
        points: grid.len(),
        actuation_singular: acc.actuation,
        constraint_singular: acc.constraint,
        in_sew: n,
        sew_weight,
        feasible: acc.feasible,
        unsolved: acc.unsolved,
        sigma_p,
        sigma_r,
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
        || ColumnBuffer::with_len(nx.min(SEGMENT)),
        |cols, (row, dst)| {
            let mut x0 = 0;
            while x0 < nx {
                let n = eval_segment(kernel, grid, &xs, level, margin_override, row, x0, cols);
                for (k, d) in dst[x0..x0 + n].iter_mut().enumerate() {
                    *d = cols.point(k);
                }
                x0 += n;
            }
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

    /// The summary is the same bit for bit on 1, 2 and 3 threads and from
    /// any percentile floors (the sampled ones, none, ones too high, which
    /// force the second pass), and its statistics are those of all in-SEW
    /// values by [`stats`]: p95 and max exactly, the mean to rounding. The
    /// grid is large enough to be sampled, with singular, infeasible and
    /// unsolved points.
    #[test]
    fn summary_is_exact_on_any_threads_and_floors() {
        use crate::fixtures::{bench_requirement, reference_design};
        use crate::kernel::detected_level;
        let design = reference_design(Vec3::new(0.013, -0.021, 0.008));
        let kernel = WorkspaceKernel::new(&design, &bench_requirement(&design)).with_interference();
        let z_pi = design.a_star()[0].z;
        let grid = Grid {
            min: [-0.7, -0.6, z_pi - 1.6],
            max: [0.6, 0.7, z_pi],
            n: [67, 41, 29],
        };
        assert!(grid.len() >= SAMPLE_MIN_POINTS);
        let level = detected_level();
        let odd = |i: usize, p: &Vec3| (i % 11 != 5).then_some(p.z + 0.9);
        for margin in [None, Some(&odd as &MarginFn)] {
            let floors = sample_floors(&kernel, &grid, level);
            let reference = summarise(&kernel, &grid, level, margin, &|_| {});
            for threads in [1, 2, 3] {
                let pool = rayon::ThreadPoolBuilder::new().num_threads(threads).build().unwrap();
                for f in [
                    floors,
                    [f64::NEG_INFINITY; 2],
                    [1e300, f64::NEG_INFINITY],
                    [f64::NEG_INFINITY, 1e300],
                ] {
                    let got = pool.install(|| summarise_from(&kernel, &grid, level, margin, &|_| {}, f));
                    assert_eq!(got, reference, "{threads} threads, floors {f:?}");
                }
            }
            let points = evaluate_grid(&kernel, &grid, level, margin, &|_| {});
            let sew: Vec<&PointResult> = points.iter().filter(|p| p.in_sew()).collect();
            assert!(sew.len() > 1000 && sew.len() < grid.len() && (reference.unsolved > 0) == margin.is_some());
            assert!(reference.actuation_singular > 0);
            for (index, got, floor) in [
                (0, reference.sigma_p.unwrap(), floors[0]),
                (1, reference.sigma_r.unwrap(), floors[1]),
            ] {
                let mut v: Vec<f64> = sew
                    .iter()
                    .map(|p| if index == 0 { p.sigma_p } else { p.sigma_r })
                    .collect();
                let want = stats(&mut v).unwrap();
                assert_eq!((got.p95, got.max), (want.p95, want.max));
                assert!((got.mean - want.mean).abs() <= 1e-12 * want.mean);
                // the sampled floor was below the percentile: no second pass
                assert!(floor > f64::NEG_INFINITY && floor < got.p95, "{floor} {got:?}");
            }
        }
    }

    /// The nearest-rank 95th percentile as the j-th largest: the same
    /// element as [`stats`] for every n from 1 to 2000.
    #[test]
    fn p95_from_the_top_is_the_nearest_rank() {
        for n in 1..=2000usize {
            let mut v: Vec<f64> = (0..n).map(|i| ((i * 7919) % n) as f64).collect();
            let want = stats(&mut v).unwrap().p95;
            let j = p95_from_top(n);
            assert_eq!(want, (n - j) as f64, "{n}");
            let mut l = Largest::new((0.05 * n as f64).ceil() as usize + 2, f64::NEG_INFINITY);
            for i in 0..n {
                l.push(((i * 7919) % n) as f64);
            }
            assert_eq!(l.nth_largest(j), Some(want), "{n}");
        }
        assert_eq!(p95_from_top(0), 0);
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
