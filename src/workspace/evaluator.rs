//! The task evaluator: one design over a fixed task grid, reduced to the few
//! numbers an objective needs, thousands of times per second.
//!
//! Built once per task ([`TaskGrid`]: the grid's positions in
//! structure-of-arrays layout), evaluated on the calling thread with a
//! reusable [`TaskScratch`] (one per thread), so that parallelism goes across
//! designs (optimiser starts, particles) instead of inside one small grid.
//! Nothing is allocated per evaluation. Means, maxima, minima and the
//! constraint shortfalls are accumulated on the fly; only the 95th
//! percentile keeps the values (in the scratch, by selection).

use serde::{Deserialize, Serialize};

use crate::design::Vec3;
use crate::kernel::{detected_level, ColumnBuffer, Exec, Points, Positions, SimdLevel, WorkspaceKernel};
use crate::workspace::grid::Grid;
use crate::workspace::summary::stats;

/// Points evaluated per kernel batch (the scratch columns stay in cache).
const BATCH: usize = 1024;

/// How an index is reduced over the task grid.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize, schemars::JsonSchema)]
#[serde(rename_all = "lowercase")]
pub enum Statistic {
    /// arithmetic mean over the points
    Mean,
    /// 95th percentile, nearest rank (the ceil(0.95 n)-th smallest value)
    P95,
    /// maximum
    Max,
}

impl Statistic {
    /// The name used in specs and reports.
    pub fn name(self) -> &'static str {
        match self {
            Statistic::Mean => "mean",
            Statistic::P95 => "p95",
            Statistic::Max => "max",
        }
    }
}

/// What the task asks of every grid point, and how values are capped for the
/// statistics (an index is infinite at a singular point).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct TaskCriteria {
    /// the statistic of sigma_p and sigma_r
    pub statistic: Statistic,
    /// sigma_p values above this (singular points included) count as this
    pub cap_sigma_p: f64,
    /// sigma_r values above this count as this, rad per design unit
    pub cap_sigma_r: f64,
    /// every point needs |det M_sup| >= this (eq. 7a)
    pub min_det_m_sup: f64,
    /// every point needs |pi_A| / (|d_12||d_34||d_56|) >= this (eq. 7b)
    pub min_pi_a_ratio: f64,
    /// every non-singular point needs a tension margin >= this, N
    pub min_margin: f64,
    /// the force that makes a margin shortfall dimensionless, N (> 0)
    pub margin_scale: f64,
}

/// One design over the task grid. Counts are exact; `sigma_*` use capped
/// values; every field is finite.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct TaskMetrics {
    /// grid points
    pub points: usize,
    /// singular points (either kind)
    pub singular: usize,
    /// non-singular points whose margin the override solver could not compute
    pub unsolved: usize,
    /// non-singular points with all six tensions > 0 under gravity (in the SEW)
    pub in_sew: usize,
    /// the statistic of sigma_p over all points, each capped at `cap_sigma_p`
    pub sigma_p: f64,
    /// the statistic of sigma_r over all points, each capped at `cap_sigma_r`
    pub sigma_r: f64,
    /// smallest |det M_sup| over all points
    pub min_det_m_sup: f64,
    /// smallest pi_A ratio over all points
    pub min_pi_a_ratio: f64,
    /// smallest tension margin over non-singular, solved points, N (+inf
    /// when there is none)
    pub min_margin: f64,
    /// sum over points of max(0, 1 - |det M_sup| / min_det_m_sup)
    pub det_shortfall: f64,
    /// sum over points of max(0, 1 - ratio / min_pi_a_ratio)
    pub pi_shortfall: f64,
    /// sum over non-singular points of max(0, min_margin - margin) /
    /// margin_scale, plus 1 per unsolved point
    pub margin_shortfall: f64,
}

/// The grid of a task, laid out for repeated evaluation.
#[derive(Debug, Clone)]
pub struct TaskGrid {
    grid: Grid,
    x: Vec<f64>,
    y: Vec<f64>,
    z: Vec<f64>,
    level: SimdLevel,
}

/// Per-thread buffers of [`TaskGrid::evaluate`], reused across calls.
#[derive(Debug, Clone, Default)]
pub struct TaskScratch {
    cols: ColumnBuffer,
    values_p: Vec<f64>,
    values_r: Vec<f64>,
}

/// A per-point tension-margin solver replacing the kernel's closed form
/// (e.g. the Clarabel LP): called at non-singular points, None where it
/// could not solve.
pub type MarginOverride<'a> = &'a mut dyn FnMut(&Vec3) -> Option<f64>;

impl TaskGrid {
    /// Lay out `grid` (x fastest, then y, then z, as [`Grid::point`]).
    pub fn new(grid: Grid) -> Self {
        let n = grid.len();
        let (mut x, mut y, mut z) = (Vec::with_capacity(n), Vec::with_capacity(n), Vec::with_capacity(n));
        for i in 0..n {
            let p = grid.point(i);
            x.push(p.x);
            y.push(p.y);
            z.push(p.z);
        }
        TaskGrid {
            grid,
            x,
            y,
            z,
            level: detected_level(),
        }
    }

    /// The grid.
    pub fn grid(&self) -> &Grid {
        &self.grid
    }

    /// Number of points.
    pub fn len(&self) -> usize {
        self.x.len()
    }

    /// True when the grid has no point (never, for a validated grid).
    pub fn is_empty(&self) -> bool {
        self.x.is_empty()
    }

    /// Buffers for [`TaskGrid::evaluate`] on this grid.
    pub fn scratch(&self) -> TaskScratch {
        TaskScratch {
            cols: ColumnBuffer::with_len(BATCH.min(self.len())),
            values_p: Vec::with_capacity(self.len()),
            values_r: Vec::with_capacity(self.len()),
        }
    }

    /// Evaluate one design (its kernel) over the grid on the calling thread.
    /// `margin`, when given, replaces the closed-form margin at non-singular
    /// points.
    pub fn evaluate(
        &self,
        kernel: &WorkspaceKernel,
        c: &TaskCriteria,
        scratch: &mut TaskScratch,
        mut margin: Option<MarginOverride<'_>>,
    ) -> TaskMetrics {
        let n = self.len();
        if scratch.cols.len() < BATCH.min(n) {
            *scratch = self.scratch();
        }
        let keep = c.statistic == Statistic::P95;
        scratch.values_p.clear();
        scratch.values_r.clear();
        let mut m = TaskMetrics {
            points: n,
            singular: 0,
            unsolved: 0,
            in_sew: 0,
            sigma_p: 0.0,
            sigma_r: 0.0,
            min_det_m_sup: f64::INFINITY,
            min_pi_a_ratio: f64::INFINITY,
            min_margin: f64::INFINITY,
            det_shortfall: 0.0,
            pi_shortfall: 0.0,
            margin_shortfall: 0.0,
        };
        let (mut sum_p, mut sum_r, mut max_p, mut max_r) = (0.0, 0.0, 0.0f64, 0.0f64);
        let inv_det = if c.min_det_m_sup > 0.0 {
            1.0 / c.min_det_m_sup
        } else {
            0.0
        };
        let inv_pi = if c.min_pi_a_ratio > 0.0 {
            1.0 / c.min_pi_a_ratio
        } else {
            0.0
        };
        let inv_scale = 1.0 / c.margin_scale;
        let mut start = 0;
        while start < n {
            let len = BATCH.min(n - start);
            let end = start + len;
            let pos = Positions::new(&self.x[start..end], &self.y[start..end], &self.z[start..end]);
            kernel.eval_batch(
                Exec::serial_at(self.level),
                Points::List(pos),
                scratch.cols.columns(len),
            );
            for i in 0..len {
                let r = scratch.cols.point(i);
                let sp = r.sigma_p.min(c.cap_sigma_p);
                let sr = r.sigma_r.min(c.cap_sigma_r);
                sum_p += sp;
                sum_r += sr;
                max_p = max_p.max(sp);
                max_r = max_r.max(sr);
                if keep {
                    scratch.values_p.push(sp);
                    scratch.values_r.push(sr);
                }
                m.min_det_m_sup = m.min_det_m_sup.min(r.det_m_sup);
                m.min_pi_a_ratio = m.min_pi_a_ratio.min(r.pi_a_ratio);
                if inv_det > 0.0 {
                    m.det_shortfall += (1.0 - r.det_m_sup * inv_det).max(0.0);
                }
                if inv_pi > 0.0 {
                    m.pi_shortfall += (1.0 - r.pi_a_ratio * inv_pi).max(0.0);
                }
                if r.singular.any() {
                    m.singular += 1;
                    continue;
                }
                let t = match margin.as_mut() {
                    None => Some(r.margin),
                    Some(f) => f(&Vec3::new(self.x[start + i], self.y[start + i], self.z[start + i])),
                };
                match t {
                    Some(t) if t.is_finite() => {
                        m.min_margin = m.min_margin.min(t);
                        m.margin_shortfall += ((c.min_margin - t) * inv_scale).max(0.0);
                    }
                    _ => {
                        m.unsolved += 1;
                        m.margin_shortfall += 1.0;
                    }
                }
                if r.in_sew() {
                    m.in_sew += 1;
                }
            }
            start = end;
        }
        (m.sigma_p, m.sigma_r) = match c.statistic {
            Statistic::Mean => (sum_p / n as f64, sum_r / n as f64),
            Statistic::Max => (max_p, max_r),
            Statistic::P95 => {
                let p95 = |v: &mut Vec<f64>| stats(v).map_or(0.0, |s| s.p95);
                (p95(&mut scratch.values_p), p95(&mut scratch.values_r))
            }
        };
        m
    }
}

impl TaskGrid {
    /// The statistic of sigma_p and of sigma_r over the points where each is
    /// finite, each with whether that is every point (None where it is
    /// finite nowhere): the scales of an objective whose initial design may
    /// be singular somewhere. Allocates; run once.
    pub fn index_statistics(
        &self,
        kernel: &WorkspaceKernel,
        statistic: Statistic,
    ) -> (Option<FiniteStatistic>, Option<FiniteStatistic>) {
        let n = self.len();
        let mut cols = ColumnBuffer::with_len(n);
        let pos = Positions::new(&self.x, &self.y, &self.z);
        kernel.eval_batch(Exec::serial_at(self.level), Points::List(pos), cols.columns(n));
        let (mut vp, mut vr) = (Vec::with_capacity(n), Vec::with_capacity(n));
        for i in 0..n {
            let r = cols.point(i);
            if r.sigma_p.is_finite() {
                vp.push(r.sigma_p);
            }
            if r.sigma_r.is_finite() {
                vr.push(r.sigma_r);
            }
        }
        let reduce = |v: &mut Vec<f64>| stats(v).map(|s| s.get(statistic));
        let (all_p, all_r) = (vp.len() == n, vr.len() == n);
        let with = |all_points| move |value| FiniteStatistic { value, all_points };
        (reduce(&mut vp).map(with(all_p)), reduce(&mut vr).map(with(all_r)))
    }
}

/// A statistic over the points where an index is finite.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct FiniteStatistic {
    /// the statistic
    pub value: f64,
    /// the index is finite at every point
    pub all_points: bool,
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::fixtures::{bench_requirement, reference_design};
    use crate::pose::evaluate;

    fn criteria(statistic: Statistic) -> TaskCriteria {
        TaskCriteria {
            statistic,
            cap_sigma_p: 50.0,
            cap_sigma_r: 400.0,
            min_det_m_sup: 0.2,
            min_pi_a_ratio: 0.05,
            min_margin: 2.0,
            margin_scale: 9.81,
        }
    }

    /// Every field against a brute-force pass over the reference path
    /// (`pose::evaluate` per point) and the kernel's own margins, on a grid
    /// that holds singular points (its top face is plane Pi), infeasible
    /// ones and points below the clearance minima; more points than a batch.
    #[test]
    fn evaluation_matches_brute_force() {
        let design = reference_design(Vec3::new(0.013, -0.021, 0.008));
        let req = bench_requirement(&design);
        let kernel = WorkspaceKernel::new(&design, &req);
        let z_pi = design.a_star()[0].z;
        let grid = Grid {
            min: [-0.7, -0.6, z_pi - 1.4],
            max: [0.6, 0.7, z_pi],
            n: [17, 13, 11],
        };
        let task = TaskGrid::new(grid);
        let mut scratch = TaskScratch::default();
        for statistic in [Statistic::Mean, Statistic::P95, Statistic::Max] {
            let c = criteria(statistic);
            let m = task.evaluate(&kernel, &c, &mut scratch, None);
            let (mut vp, mut vr) = (Vec::new(), Vec::new());
            let (mut singular, mut in_sew, mut min_margin) = (0, 0, f64::INFINITY);
            let (mut det_s, mut pi_s, mut margin_s) = (0.0, 0.0, 0.0);
            let (mut min_det, mut min_pi) = (f64::INFINITY, f64::INFINITY);
            for i in 0..grid.len() {
                let p = grid.point(i);
                let r = evaluate(&design, &p);
                let det = r.det_m_sup.abs();
                let pi = r.pi_a.abs() / design.d_norm_product();
                min_det = min_det.min(det);
                min_pi = min_pi.min(pi);
                det_s += (1.0 - det / c.min_det_m_sup).max(0.0);
                pi_s += (1.0 - pi / c.min_pi_a_ratio).max(0.0);
                let sp = r.position_indices.map_or(f64::INFINITY, |x| x.sigma);
                let sr = r.rotation_indices.map_or(f64::INFINITY, |x| x.sigma);
                vp.push(sp.min(c.cap_sigma_p));
                vr.push(sr.min(c.cap_sigma_r));
                if r.singular.any() {
                    singular += 1;
                    continue;
                }
                in_sew += r.in_sew as usize;
                let t = kernel.eval(p.x, p.y, p.z).margin;
                min_margin = min_margin.min(t);
                margin_s += ((c.min_margin - t) / c.margin_scale).max(0.0);
            }
            let pick = |s: crate::workspace::summary::Stats| match statistic {
                Statistic::Mean => s.mean,
                Statistic::P95 => s.p95,
                Statistic::Max => s.max,
            };
            let (ep, er) = (pick(stats(&mut vp).unwrap()), pick(stats(&mut vr).unwrap()));
            let close = |a: f64, b: f64| (a - b).abs() <= 1e-9 * b.abs().max(1.0);
            assert!(singular > 0 && in_sew > 0 && in_sew + singular < grid.len());
            assert!(margin_s > 0.0 && det_s > 0.0 && pi_s > 0.0, "{margin_s} {det_s} {pi_s}");
            assert_eq!(
                (m.points, m.singular, m.in_sew, m.unsolved),
                (grid.len(), singular, in_sew, 0)
            );
            assert!(close(m.sigma_p, ep) && close(m.sigma_r, er), "{m:?} {ep} {er}");
            assert!(close(m.min_margin, min_margin), "{} {min_margin}", m.min_margin);
            assert!((m.min_det_m_sup - min_det).abs() < 1e-12 && (m.min_pi_a_ratio - min_pi).abs() < 1e-12);
            assert!(close(m.det_shortfall, det_s) && close(m.pi_shortfall, pi_s), "{m:?}");
            assert!(close(m.margin_shortfall, margin_s), "{} {margin_s}", m.margin_shortfall);
        }
        // an override replaces the margins; None counts as unsolved
        let c = criteria(Statistic::Mean);
        let mut calls = 0;
        let mut odd = |p: &Vec3| {
            calls += 1;
            (p.x > 0.0).then_some(p.z)
        };
        let m = task.evaluate(&kernel, &c, &mut scratch, Some(&mut odd));
        assert_eq!(calls, grid.len() - m.singular);
        assert!(m.unsolved > 0 && m.min_margin < z_pi - 1.3);
    }
}
