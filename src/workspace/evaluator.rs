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

use crate::design::Vec3;
use crate::kernel::{detected_level, ColumnBuffer, Exec, Points, Positions, SimdLevel, WorkspaceKernel};
use crate::workspace::grid::Grid;
use crate::workspace::summary::stats;
pub use crate::workspace::summary::Statistic;

/// Points evaluated per kernel batch (the scratch columns stay in cache).
const BATCH: usize = 1024;

pub use crate::task::ToleranceMeasure;

/// The placement-tolerance rotation over the task grid (the `robustness`
/// section of an optimisation spec).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ToleranceCriterion {
    /// E, design unit (> 0)
    pub placement: f64,
    /// the per-pose rotation
    pub measure: ToleranceMeasure,
    /// its reduction over the grid
    pub statistic: Statistic,
    /// per-pose values above this (singular points included) count as this, rad
    pub cap: f64,
    /// the statistic must be at most this, rad (None: no constraint)
    pub max_rotation: Option<f64>,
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
    /// the placement-tolerance rotation, when the task asks for it (the
    /// kernel must then be built [`WorkspaceKernel::with_tolerance`])
    pub tolerance: Option<ToleranceCriterion>,
    /// every point needs its two closest cables at least this far apart,
    /// design unit (0: no bound; above 0 the kernel must be built
    /// [`WorkspaceKernel::with_interference`])
    pub min_cable_distance: f64,
    /// every point needs each cable at least this far from the platform
    /// body, design unit (used only with a body, which the caller
    /// measures: [`crate::workspace::body`])
    pub min_body_clearance: f64,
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
    /// the tolerance criterion's statistic of the per-pose rotation (E times
    /// the index, each capped at its `cap`), rad; None when not asked for
    pub tolerance_rotation: Option<f64>,
    /// smallest distance between two cables over all points, design unit
    /// (+inf when the kernel does not compute it)
    pub min_cable_distance: f64,
    /// sum over points of max(0, 1 - distance / min_cable_distance)
    pub cable_shortfall: f64,
    /// the cable pairs that cross somewhere in the task box, a bit mask over
    /// [`crate::pose::interference::CABLE_PAIRS`]: not a grid statistic but
    /// the exact whole-box check of [`crate::workspace::interference`], which
    /// [`TaskGrid::evaluate`] leaves 0 for its caller to fill
    pub crossings: u16,
    /// smallest clearance of a cable from the platform body over all
    /// points, design unit (+inf without a body: [`TaskGrid::evaluate`]
    /// leaves it so for its caller to fill)
    pub min_body_clearance: f64,
    /// [`crate::workspace::body::BodyMetrics::shortfall`] (0 without a body)
    pub body_shortfall: f64,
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
    values_t: Vec<f64>,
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
            values_t: Vec::with_capacity(self.len()),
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
        assert!(
            c.tolerance.is_none() || kernel.computes_tolerance(),
            "a tolerance criterion needs a kernel built with_tolerance"
        );
        assert!(
            c.min_cable_distance <= 0.0 || kernel.computes_interference(),
            "a cable distance bound needs a kernel built with_interference"
        );
        let distances = kernel.computes_interference();
        let inv_cable = if c.min_cable_distance > 0.0 {
            1.0 / c.min_cable_distance
        } else {
            0.0
        };
        let keep = c.statistic == Statistic::P95;
        let keep_t = c.tolerance.is_some_and(|t| t.statistic == Statistic::P95);
        scratch.values_p.clear();
        scratch.values_r.clear();
        scratch.values_t.clear();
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
            tolerance_rotation: None,
            min_cable_distance: f64::INFINITY,
            cable_shortfall: 0.0,
            crossings: 0,
            min_body_clearance: f64::INFINITY,
            body_shortfall: 0.0,
        };
        let (mut sum_p, mut sum_r, mut max_p, mut max_r) = (0.0, 0.0, 0.0f64, 0.0f64);
        let (mut sum_t, mut max_t) = (0.0, 0.0f64);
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
                if let Some(t) = &c.tolerance {
                    let v = (t.placement * t.measure.pick(scratch.cols.tolerance(i))).min(t.cap);
                    sum_t += v;
                    max_t = max_t.max(v);
                    if keep_t {
                        scratch.values_t.push(v);
                    }
                }
                m.min_det_m_sup = m.min_det_m_sup.min(r.det_m_sup);
                m.min_pi_a_ratio = m.min_pi_a_ratio.min(r.pi_a_ratio);
                if distances {
                    let d = r.cable_distance;
                    m.min_cable_distance = m.min_cable_distance.min(d);
                    if inv_cable > 0.0 {
                        m.cable_shortfall += (1.0 - d * inv_cable).max(0.0);
                    }
                }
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
        m.tolerance_rotation = c.tolerance.map(|t| match t.statistic {
            Statistic::Mean => sum_t / n as f64,
            Statistic::Max => max_t,
            Statistic::P95 => stats(&mut scratch.values_t).map_or(0.0, |s| s.p95),
        });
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

impl TaskGrid {
    /// E times the tolerance index of `t` at every point, in grid order
    /// (+inf where sigma_r is); `kernel` must be built
    /// [`WorkspaceKernel::with_tolerance`]. Allocates; run once.
    fn tolerance_rotations(&self, kernel: &WorkspaceKernel, t: &ToleranceCriterion) -> Vec<f64> {
        assert!(
            kernel.computes_tolerance(),
            "the tolerance rotations need a kernel built with_tolerance"
        );
        let n = self.len();
        let mut cols = ColumnBuffer::with_len(n);
        let pos = Positions::new(&self.x, &self.y, &self.z);
        kernel.eval_batch(Exec::serial_at(self.level), Points::List(pos), cols.columns(n));
        (0..n)
            .map(|i| t.placement * t.measure.pick(cols.tolerance(i)))
            .collect()
    }

    /// The statistic of E times the tolerance index over the points where it
    /// is finite (None where it is finite nowhere): the scale of an
    /// objective's robustness term; `kernel` must be built
    /// [`WorkspaceKernel::with_tolerance`]. Allocates; run once.
    pub fn tolerance_statistic(&self, kernel: &WorkspaceKernel, t: &ToleranceCriterion) -> Option<FiniteStatistic> {
        let mut v = self.tolerance_rotations(kernel, t);
        v.retain(|v| v.is_finite());
        let all_points = v.len() == self.len();
        stats(&mut v).map(|s| FiniteStatistic {
            value: s.get(t.statistic),
            all_points,
        })
    }

    /// The grid point of the largest tolerance index and E times that index
    /// (None where it is finite nowhere); `kernel` must be built
    /// [`WorkspaceKernel::with_tolerance`].
    pub fn worst_tolerance_point(&self, kernel: &WorkspaceKernel, t: &ToleranceCriterion) -> Option<(Vec3, f64)> {
        let v = self.tolerance_rotations(kernel, t);
        let mut best: Option<(usize, f64)> = None;
        for (i, &v) in v.iter().enumerate() {
            if v.is_finite() && best.is_none_or(|(_, b)| v > b) {
                best = Some((i, v));
            }
        }
        best.map(|(i, v)| (Vec3::new(self.x[i], self.y[i], self.z[i]), v))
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
            tolerance: None,
            min_cable_distance: 0.0,
            min_body_clearance: 0.0,
        }
    }

    /// The smallest cable distance and its shortfall against the reference
    /// path's segment distances at every point; a kernel without the column
    /// reports +inf and no shortfall, and refuses a bound.
    #[test]
    fn cable_distances_match_the_reference_path() {
        let design = crate::fixtures::clear_design(Vec3::new(0.013, -0.021, 0.008));
        let req = bench_requirement(&design);
        let grid = Grid {
            min: [-0.7, -0.6, -1.5],
            max: [0.6, 0.7, -0.1],
            n: [17, 13, 11],
        };
        let task = TaskGrid::new(grid);
        let mut scratch = TaskScratch::default();
        let kernel = WorkspaceKernel::new(&design, &req).with_interference();
        let brute: Vec<f64> = (0..grid.len())
            .map(|i| crate::pose::interference::cable_clearance(&design, &grid.point(i)).distance)
            .collect();
        let least = brute.iter().copied().fold(f64::INFINITY, f64::min);
        let bound = 3.0 * least;
        let want: f64 = brute.iter().map(|d| (1.0 - d / bound).max(0.0)).sum();
        let c = TaskCriteria {
            min_cable_distance: bound,
            ..criteria(Statistic::Mean)
        };
        let m = task.evaluate(&kernel, &c, &mut scratch, None);
        assert!(
            (m.min_cable_distance - least).abs() <= 1e-12,
            "{} {least}",
            m.min_cable_distance
        );
        assert!(
            want > 1.0 && (m.cable_shortfall - want).abs() <= 1e-9 * want,
            "{} {want}",
            m.cable_shortfall
        );
        assert_eq!(m.crossings, 0, "the evaluator leaves the crossings to its caller");
        let plain = task.evaluate(
            &WorkspaceKernel::new(&design, &req),
            &criteria(Statistic::Mean),
            &mut scratch,
            None,
        );
        assert_eq!((plain.min_cable_distance, plain.cable_shortfall), (f64::INFINITY, 0.0));
        let refused = std::panic::catch_unwind(std::panic::AssertUnwindSafe(|| {
            task.evaluate(
                &WorkspaceKernel::new(&design, &req),
                &c,
                &mut TaskScratch::default(),
                None,
            )
        }));
        assert!(refused.is_err(), "a bound without the column");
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
        // the tolerance rotation, every measure and statistic, against the
        // brute-force norm of 2 J_r W over all 64 sign vectors (and the
        // Frobenius norm of J_r) of the reference path, capped where J_r is
        // infinite; a kernel with the tolerance indices changes nothing else
        let tol_kernel = WorkspaceKernel::new(&design, &req).with_tolerance();
        let plain = task.evaluate(&kernel, &criteria(Statistic::Mean), &mut scratch, None);
        assert_eq!(plain.tolerance_rotation, None);
        let e = 0.004;
        for measure in [ToleranceMeasure::WorstCase, ToleranceMeasure::Rms] {
            let (mut brute, mut raw) = (Vec::new(), Vec::new());
            for i in 0..grid.len() {
                let p = grid.point(i);
                let r = evaluate(&design, &p);
                let v = match r.jacobian.j_r {
                    Some(jr) if !r.singular.constraint => {
                        let (a, b) = (design.a(), design.b());
                        let w = nalgebra::Matrix3x6::from_fn(|row, c| {
                            jr[(row, c)] * 2.0 * (a[c] - p - b[c]).normalize().abs().sum()
                        });
                        match measure {
                            ToleranceMeasure::WorstCase => crate::norms::norm_inf2_brute_force(&w),
                            ToleranceMeasure::Rms => (2.0f64 / 3.0).sqrt() * jr.norm(),
                        }
                    }
                    _ => f64::INFINITY,
                };
                brute.push((e * v).min(0.5));
                raw.push(e * v);
            }
            assert!(brute.contains(&0.5) && brute.iter().any(|&v| v < 0.5));
            for statistic in [Statistic::Mean, Statistic::P95, Statistic::Max] {
                let tolerance = ToleranceCriterion {
                    placement: e,
                    measure,
                    statistic,
                    cap: 0.5,
                    max_rotation: None,
                };
                let c = TaskCriteria {
                    tolerance: Some(tolerance),
                    ..criteria(Statistic::Mean)
                };
                let m = task.evaluate(&tol_kernel, &c, &mut scratch, None);
                let mut v = brute.clone();
                let st = stats(&mut v).unwrap();
                let want = match statistic {
                    Statistic::Mean => st.mean,
                    Statistic::P95 => st.p95,
                    Statistic::Max => st.max,
                };
                let got = m.tolerance_rotation.unwrap();
                assert!(
                    (got - want).abs() <= 1e-9 * want,
                    "{measure:?} {statistic:?}: {got} {want}"
                );
                assert_eq!(
                    TaskMetrics {
                        tolerance_rotation: None,
                        ..m
                    },
                    plain
                );
                // the worst point: the largest finite value, uncapped
                let (at, worst) = task.worst_tolerance_point(&tol_kernel, &tolerance).unwrap();
                let most = raw.iter().copied().filter(|v| v.is_finite()).fold(0.0, f64::max);
                assert!((worst - most).abs() <= 1e-9 * most, "{worst} {most} {at:?}");
                let r = evaluate(&design, &at);
                assert!(!r.singular.constraint);
            }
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
