//! The sigma_r / sigma_p Pareto front of an optimisation spec by the
//! epsilon-constraint method on top of the optimiser: the two
//! single-objective optima are the ends (each refined lexicographically, so
//! neither is weakly dominated), and each interior point minimises S_r / s_r
//! subject to S_p / s_p <= eps for eps evenly spaced between the ends, with
//! the spec's constraints. Unlike a sweep of the weights this also finds the
//! non-convex parts of a front. S is the spec's statistic over the task grid
//! and s its value at the initial design, as in [`crate::optimise::objective`].

use std::sync::atomic::AtomicBool;

use crate::optimise::objective::{Evaluation, Goal, Objective};
use crate::optimise::solvers::SolverSettings;
use crate::optimise::{optimise, Outcome};
use crate::spec::optimise::OptimiseSpec;
use crate::spec::SpecError;

/// How far an end is refined: the second optimisation keeps the first
/// index within this relative tolerance of its optimum.
pub const END_TOLERANCE: f64 = 1e-6;

/// Two front points whose ratios agree to this (relative) are one.
pub const DUPLICATE: f64 = 1e-6;

/// One optimised point of a front.
#[derive(Debug, Clone)]
pub struct FrontPoint {
    /// the full parameter vector
    pub parameters: Vec<f64>,
    /// its evaluation (ratios to the initial design's statistics)
    pub evaluation: Evaluation,
    /// the bound on S_p / s_p of an interior point, the eps it was optimised
    /// under (None: an end, whose refinement bound is its own index's
    /// optimum, or the weighted optimum)
    pub bound: Option<f64>,
    /// the raised tension margin bound it was optimised under, N (None: the
    /// spec's own)
    pub margin_floor: Option<f64>,
    /// the design of the largest-margin search (the third axis's end)
    pub largest_margin: bool,
    /// the lowest level whose searches found this design: -inf for the
    /// spec's own margin bound, the floor of a raised one, +inf for the
    /// largest-margin search alone
    pub level: f64,
    /// objective evaluations its search took
    pub evaluations: u64,
}

/// A computed front.
#[derive(Debug, Clone)]
pub struct Front {
    /// the non-dominated points, by increasing S_p
    pub points: Vec<FrontPoint>,
    /// optimised points left out as dominated by another (or infeasible)
    pub dropped: usize,
    /// index in `points` of the knee: the point farthest from the chord
    /// between the ends, in coordinates scaled by the front's extent
    pub knee: usize,
    /// the spec's weighted optimum (what `cspr optimise` finds)
    pub weighted: FrontPoint,
    /// the initial design's evaluation
    pub initial: Evaluation,
    /// objective evaluations of every search
    pub evaluations: u64,
    /// the search was interrupted (the front may be incomplete)
    pub interrupted: bool,
    /// the raised margin bounds of the third axis's levels, N (empty without one)
    pub margin_floors: Vec<f64>,
    /// the largest smallest tension margin the family reaches, N (None
    /// without a third axis, or when it is no larger than the front's)
    pub largest_margin: Option<f64>,
}

/// Why a front could not be computed.
#[derive(Debug, thiserror::Error)]
pub enum FrontError {
    /// the spec is invalid
    #[error(transparent)]
    Spec(#[from] SpecError),
    /// the optimiser failed
    #[error("{0}")]
    Failed(String),
    /// neither end has a feasible design
    #[error("no feasible design minimises {0}: the constraints cannot be met in this family (see `cspr optimise`)")]
    Infeasible(&'static str),
}

/// `a` dominates `b`: no worse in both ratios, better in one (to `tol`
/// relative).
pub fn dominates(a: &Evaluation, b: &Evaluation, tol: f64) -> bool {
    let (ap, ar, bp, br) = (a.sigma_p_ratio, a.sigma_r_ratio, b.sigma_p_ratio, b.sigma_r_ratio);
    let le = |x: f64, y: f64| x <= y * (1.0 + tol);
    let lt = |x: f64, y: f64| x < y * (1.0 - tol);
    le(ap, bp) && le(ar, br) && (lt(ap, bp) || lt(ar, br))
}

/// The knee of points sorted by S_p: the largest distance from the chord
/// between the first and the last, both axes scaled to the front's extent
/// (0 for fewer than three points).
pub fn knee(points: &[(f64, f64)]) -> usize {
    let (Some(&(p0, r0)), Some(&(p1, r1))) = (points.first(), points.last()) else {
        return 0;
    };
    let (dp, dr) = (
        (p1 - p0).abs().max(f64::MIN_POSITIVE),
        (r1 - r0).abs().max(f64::MIN_POSITIVE),
    );
    let scaled = |&(p, r): &(f64, f64)| ((p - p0) / dp, (r - r0) / dr);
    let (ex, ey) = scaled(&(p1, r1));
    let len = (ex * ex + ey * ey).sqrt();
    points
        .iter()
        .enumerate()
        .map(|(k, q)| {
            let (x, y) = scaled(q);
            (k, (x * ey - y * ex).abs() / len)
        })
        .fold((0, -1.0), |best, (k, d)| if d > best.1 { (k, d) } else { best })
        .0
}

/// The searches of a front: each also starts from the optima found before
/// it (warm starts), counts its evaluations and reports progress.
struct Searches<'a> {
    spec: &'a OptimiseSpec,
    origin: &'a str,
    base: SolverSettings,
    family: crate::design::family::Family,
    interrupt: &'a AtomicBool,
    progress: &'a (dyn Fn(usize, usize) + Sync),
    total: usize,
    done: usize,
    evaluations: u64,
    interrupted: bool,
    found: Vec<Vec<f64>>,
}

impl Searches<'_> {
    /// One search for `goal` with the tension margin bound raised to
    /// `floor` (None: the spec's).
    fn run(&mut self, goal: Goal, bound: Option<f64>, floor: Option<f64>) -> Result<FrontPoint, FrontError> {
        let mut objective = Objective::new(self.spec, self.origin)?.with_goal(goal);
        if let Some(f) = floor {
            objective = objective.with_margin_floor(f);
        }
        let settings = SolverSettings {
            warm_starts: self.found.clone(),
            ..self.base.clone()
        };
        let o: Outcome = optimise(&objective, &settings, self.interrupt).map_err(FrontError::Failed)?;
        self.done += 1;
        (self.progress)(self.done, self.total);
        self.evaluations += o.evaluations;
        self.interrupted |= o.interrupted;
        let free: Vec<f64> = self.family.free().iter().map(|&i| o.best[i]).collect();
        if !self.found.contains(&free) {
            self.found.push(free);
        }
        Ok(FrontPoint {
            parameters: o.best,
            evaluation: o.best_evaluation,
            bound,
            margin_floor: floor,
            largest_margin: goal == Goal::MaxMargin,
            level: match (goal, floor) {
                (Goal::MaxMargin, _) => f64::INFINITY,
                (_, Some(f)) => f,
                (_, None) => f64::NEG_INFINITY,
            },
            evaluations: o.evaluations,
        })
    }

    /// The candidates of one sigma_r / sigma_p front (ends refined, then
    /// `count - 2` interior points) with the margin bound at `floor`; None
    /// when an end has no feasible design (`which` names it).
    fn level(&mut self, count: usize, floor: Option<f64>) -> Result<Result<Vec<FrontPoint>, &'static str>, FrontError> {
        // the ends: one index alone, then the other under the first's optimum
        let start = self.done;
        // an end without a feasible design ends the level: its remaining
        // searches count as done
        let skip_rest = |s: &mut Self| {
            s.done = start + searches_per_level(count);
            (s.progress)(s.done, s.total);
        };
        let p_first = self.run(Goal::PositionWithRotationBound(f64::INFINITY), None, floor)?;
        if !p_first.evaluation.feasible {
            skip_rest(self);
            return Ok(Err("sigma_p"));
        }
        let p_end_bound = end_bound(p_first.evaluation.sigma_p_ratio);
        let p_end = self.run(Goal::RotationWithPositionBound(p_end_bound), None, floor)?;
        let r_first = self.run(Goal::RotationWithPositionBound(f64::INFINITY), None, floor)?;
        if !r_first.evaluation.feasible {
            skip_rest(self);
            return Ok(Err("sigma_r"));
        }
        let r_bound = end_bound(r_first.evaluation.sigma_r_ratio);
        let r_end = self.run(Goal::PositionWithRotationBound(r_bound), None, floor)?;
        let (lo_end, hi_end) = (refined_end(p_first, p_end), refined_end(r_first, r_end));
        let (p_lo, p_hi) = (lo_end.evaluation.sigma_p_ratio, hi_end.evaluation.sigma_p_ratio);
        let mut all = vec![lo_end];
        for k in 1..count - 1 {
            let eps = p_lo + (p_hi - p_lo) * k as f64 / (count - 1) as f64;
            all.push(self.run(Goal::RotationWithPositionBound(eps), Some(eps), floor)?);
        }
        all.push(hi_end);
        Ok(Ok(all))
    }
}

/// The bound of an end's refinement: the first stage's optimum of its own
/// index, relaxed by END_TOLERANCE (relative).
fn end_bound(optimum: f64) -> f64 {
    optimum * (1.0 + END_TOLERANCE)
}

/// The searches of one level: two per end (alone, then refined), and the
/// `count - 2` interior points.
fn searches_per_level(count: usize) -> usize {
    2 * 2 + (count - 2)
}

/// The end of a front from its two stages: the refined search's design
/// unless it is infeasible, or the first stage's feasible design dominates
/// it (the refinement may not improve).
fn refined_end(first: FrontPoint, refined: FrontPoint) -> FrontPoint {
    let keep_first = !refined.evaluation.feasible
        || (first.evaluation.feasible && dominates(&first.evaluation, &refined.evaluation, 0.0));
    if keep_first {
        first
    } else {
        refined
    }
}

/// `a` dominates `b` in sigma_p, sigma_r (lower is better) and the
/// smallest tension margin (higher is better; compared in units of the
/// weight m g `scale`, to `tol`).
pub fn dominates_with_margin(a: &Evaluation, b: &Evaluation, tol: f64, scale: f64) -> bool {
    let (am, bm) = (a.task.min_margin / scale, b.task.min_margin / scale);
    let ge = am >= bm - tol;
    let gt = am > bm + tol;
    let (ap, ar, bp, br) = (a.sigma_p_ratio, a.sigma_r_ratio, b.sigma_p_ratio, b.sigma_r_ratio);
    let le = |x: f64, y: f64| x <= y * (1.0 + tol);
    let lt = |x: f64, y: f64| x < y * (1.0 - tol);
    le(ap, bp) && le(ar, br) && ge && (lt(ap, bp) || lt(ar, br) || gt)
}

/// Compute the front of `spec` with `count` points (ends included, at least
/// 2) per margin level. With the spec's `pareto.third_axis` the front has
/// `pareto.levels` levels: the sigma_r / sigma_p front with the spec's
/// margin bound, then with the bound raised evenly towards the largest
/// margin the family reaches (a search of its own, whose design competes
/// too), all merged into the non-dominated set in three objectives.
/// `progress` hears the number of optimisations done, of all.
pub fn front(
    spec: &OptimiseSpec,
    origin: &str,
    count: usize,
    interrupt: &AtomicBool,
    progress: &(dyn Fn(usize, usize) + Sync),
) -> Result<Front, FrontError> {
    assert!(count >= 2, "a front has at least its two ends");
    let levels = spec.pareto.as_ref().map_or(1, |p| p.levels);
    let per_level = searches_per_level(count);
    let mut s = Searches {
        spec,
        origin,
        base: SolverSettings::of(spec),
        family: crate::design::family::Family::from_spec(spec),
        interrupt,
        progress,
        total: 1 + per_level * levels + usize::from(levels > 1),
        done: 0,
        evaluations: 0,
        interrupted: false,
        found: Vec::new(),
    };
    let weighted = s.run(Goal::Weighted, None, None)?;
    let mut all = s.level(count, None)?.map_err(FrontError::Infeasible)?;
    let mut margin_floors = Vec::new();
    let mut largest_margin = None;
    if levels > 1 && !s.interrupted {
        let widest = s.run(Goal::MaxMargin, None, None)?;
        let feasible_margins = || {
            all.iter()
                .chain(std::iter::once(&weighted))
                .filter(|a| a.evaluation.feasible)
                .map(|a| a.evaluation.task.min_margin)
        };
        let lowest = feasible_margins().fold(f64::INFINITY, f64::min);
        // the search's design, or (should it end infeasible) the widest
        // feasible design found before it
        let top = if widest.evaluation.feasible {
            widest.evaluation.task.min_margin
        } else {
            feasible_margins().fold(f64::NEG_INFINITY, f64::max)
        };
        let mut skipped = levels - 1;
        if top > lowest {
            largest_margin = Some(top);
            for l in 1..levels {
                if s.interrupted {
                    break;
                }
                skipped -= 1;
                // strictly inside (lowest, top): the top level would be the
                // widest design alone
                let floor = lowest + (top - lowest) * l as f64 / levels as f64;
                // a level whose ends have no feasible design adds nothing
                if let Ok(points) = s.level(count, Some(floor))? {
                    margin_floors.push(floor);
                    all.extend(points);
                }
            }
        }
        // the progress total counted every level
        s.done += skipped * per_level;
        all.push(widest);
    }
    // the weighted optimum competes too: a search that missed a design it
    // dominates is corrected by it
    all.push(weighted.clone());
    let objective = Objective::new(spec, origin)?;
    // one layout in another rotation of the symmetric family is one design:
    // its frame rotation reduced to one period (and evaluated there, so
    // that the entry's numbers are its parameters')
    let mut weighted = weighted;
    for a in all.iter_mut().chain(std::iter::once(&mut weighted)) {
        if s.family.one_period(&mut a.parameters) {
            a.evaluation = objective.evaluate(&a.parameters);
        }
    }
    let initial = objective.evaluate(&s.family.initial());
    // margins compare in units of the initial design's weight m g
    let scale = objective.criteria().margin_scale;
    let third = levels > 1;
    let beats = |a: &Evaluation, b: &Evaluation, tol: f64| {
        if third {
            dominates_with_margin(a, b, tol, scale)
        } else {
            dominates(a, b, tol)
        }
    };
    // one design found by several searches (to the optimiser's resolution:
    // every free parameter within 1e-5 of its range) counts once, as the
    // copy with the lower sigma ratios, and as a point of the lowest level
    // that found it
    let candidates = all.len();
    if third {
        dedup_searches(&mut all, &s.family);
    }
    // the non-dominated feasible points, by S_p (ties: the lower S_r first)
    let mut points: Vec<FrontPoint> = all
        .iter()
        .filter(|a| a.evaluation.feasible)
        .filter(|a| {
            !all.iter()
                .any(|b| b.evaluation.feasible && beats(&b.evaluation, &a.evaluation, 1e-9))
        })
        .cloned()
        .collect();
    points.sort_by(|a, b| {
        let (ea, eb) = (&a.evaluation, &b.evaluation);
        ea.sigma_p_ratio
            .total_cmp(&eb.sigma_p_ratio)
            .then(ea.sigma_r_ratio.total_cmp(&eb.sigma_r_ratio))
            .then(eb.task.min_margin.total_cmp(&ea.task.min_margin))
    });
    // equal points (bounds that found the same design, to the optimiser's
    // resolution) appear once
    points.dedup_by(|b, a| {
        let (ea, eb) = (&a.evaluation, &b.evaluation);
        (ea.sigma_p_ratio - eb.sigma_p_ratio).abs() <= DUPLICATE * ea.sigma_p_ratio
            && (ea.sigma_r_ratio - eb.sigma_r_ratio).abs() <= DUPLICATE * ea.sigma_r_ratio
            && (!third || (ea.task.min_margin - eb.task.min_margin).abs() <= DUPLICATE * scale)
    });
    // the knee of the spec's own level (of every point without a third axis)
    let own: Vec<usize> = (0..points.len())
        .filter(|&k| points[k].level == f64::NEG_INFINITY)
        .collect();
    let coords: Vec<(f64, f64)> = own
        .iter()
        .map(|&k| (points[k].evaluation.sigma_p_ratio, points[k].evaluation.sigma_r_ratio))
        .collect();
    let knee = own.get(knee(&coords)).copied().unwrap_or(0);
    Ok(Front {
        dropped: candidates - points.len(),
        knee,
        points,
        weighted,
        initial,
        evaluations: s.evaluations,
        interrupted: s.interrupted,
        margin_floors,
        largest_margin,
    })
}

/// Merge the feasible candidates that are one design to the optimiser's
/// resolution (see [`front`]).
fn dedup_searches(all: &mut Vec<FrontPoint>, family: &crate::design::family::Family) {
    let ranges: Vec<(usize, f64)> = family
        .free()
        .iter()
        .zip(family.free_bounds())
        .map(|(&i, (lo, hi))| (i, hi - lo))
        .collect();
    let same = |a: &FrontPoint, b: &FrontPoint| {
        ranges
            .iter()
            .all(|&(i, w)| (a.parameters[i] - b.parameters[i]).abs() <= SAME_DESIGN * w)
    };
    let mut k = 0;
    while k < all.len() {
        let twin = (0..k).find(|&j| all[j].evaluation.feasible && all[k].evaluation.feasible && same(&all[j], &all[k]));
        match twin {
            Some(j) => {
                let drop = all.remove(k);
                let keep = &mut all[j];
                let sum = |p: &FrontPoint| p.evaluation.sigma_p_ratio + p.evaluation.sigma_r_ratio;
                let level = keep.level.min(drop.level);
                let largest = keep.largest_margin || drop.largest_margin;
                if sum(&drop) < sum(keep) {
                    *keep = drop;
                }
                keep.level = level;
                keep.margin_floor = level.is_finite().then_some(level);
                keep.largest_margin = largest;
            }
            None => k += 1,
        }
    }
}

/// Two searches' designs with every free parameter this close (relative to
/// its range) are one design.
pub const SAME_DESIGN: f64 = 1e-5;

#[cfg(test)]
mod tests {
    use super::*;

    fn eval(p: f64, r: f64) -> Evaluation {
        let spec: OptimiseSpec =
            serde_json::from_str(include_str!("../../designs/prototype-mm-opt.json")).expect("the shipped spec");
        let o = Objective::new(&spec, "prototype-mm-opt.json").unwrap();
        let mut e = o.evaluate(&crate::design::family::Family::from_spec(&spec).initial());
        e.sigma_p_ratio = p;
        e.sigma_r_ratio = r;
        e
    }

    fn point(p: f64, r: f64, feasible: bool) -> FrontPoint {
        let mut evaluation = eval(p, r);
        evaluation.feasible = feasible;
        FrontPoint {
            parameters: vec![p, r],
            evaluation,
            bound: None,
            margin_floor: None,
            largest_margin: false,
            level: f64::NEG_INFINITY,
            evaluations: 0,
        }
    }

    /// The refined stage wins unless it is infeasible or dominated by the
    /// first stage's feasible design; a tie (neither dominates) keeps the
    /// refined one, an infeasible first stage never wins.
    #[test]
    fn an_end_keeps_the_refined_design_unless_it_is_worse() {
        // 1: the first stage, 2: the refined one
        let pick = |a: (f64, f64, bool), b: (f64, f64, bool)| {
            let mut first = point(a.0, a.1, a.2);
            first.evaluations = 1;
            let mut refined = point(b.0, b.1, b.2);
            refined.evaluations = 2;
            refined_end(first, refined).evaluations
        };
        assert_eq!(pick((1.0, 3.0, true), (1.0, 2.0, true)), 2);
        assert_eq!(pick((1.0, 2.0, true), (1.0, 3.0, true)), 1);
        assert_eq!(pick((1.0, 2.0, true), (1.0, 2.0, true)), 2);
        assert_eq!(pick((2.0, 1.0, true), (1.0, 2.0, true)), 2);
        assert_eq!(pick((1.0, 3.0, true), (0.5, 2.0, false)), 1);
        assert_eq!(pick((0.5, 2.0, false), (1.0, 3.0, true)), 2);
        // an infeasible first stage that would dominate still loses
        assert_eq!(pick((0.5, 0.5, false), (1.0, 2.0, true)), 2);
        // both infeasible: the first stage's
        assert_eq!(pick((1.0, 2.0, false), (0.5, 0.5, false)), 1);
    }

    #[test]
    fn an_end_bound_relaxes_the_optimum_by_its_tolerance() {
        assert_eq!(end_bound(2.0), 2.0 + 2.0 * END_TOLERANCE);
        assert!(end_bound(0.5) > 0.5 && end_bound(0.5) < 0.5 * (1.0 + 2.0 * END_TOLERANCE));
    }

    /// A front with no feasible design: every search of the level counts,
    /// the progress ends at its total and never passes it.
    #[test]
    fn progress_reaches_its_total_when_an_end_is_infeasible() {
        let mut spec: OptimiseSpec =
            serde_json::from_str(include_str!("../../designs/prototype-mm-opt.json")).expect("the shipped spec");
        let mut v = serde_json::to_value(&spec).unwrap();
        v["constraints"]["min_tension_margin"] = serde_json::json!(1e9);
        v["workspace"]["points_per_axis"] = serde_json::json!([3, 3, 3]);
        v["optimiser"]["starts"] = serde_json::json!(1);
        v["optimiser"]["max_iterations"] = serde_json::json!(30);
        spec = serde_json::from_value(v).unwrap();
        for count in [2, 5] {
            let calls = std::sync::Mutex::new(Vec::new());
            let record = |done: usize, total: usize| calls.lock().unwrap().push((done, total));
            let r = front(&spec, "t.json", count, &AtomicBool::new(false), &record);
            assert!(
                matches!(r, Err(FrontError::Infeasible("sigma_p"))),
                "{:?}",
                r.map(|f| f.points.len())
            );
            let calls = calls.into_inner().unwrap();
            let total = 1 + searches_per_level(count);
            assert_eq!(total, count + 3);
            assert!(calls.iter().all(|&(d, t)| t == total && d <= t), "{calls:?}");
            assert_eq!(calls.last(), Some(&(total, total)), "{calls:?}");
            assert!(calls.windows(2).all(|w| w[0].0 < w[1].0), "{calls:?}");
        }
    }

    #[test]
    fn domination_and_knee() {
        let (a, b, c) = (eval(1.0, 2.0), eval(1.0, 3.0), eval(2.0, 1.0));
        assert!(dominates(&a, &b, 0.0) && !dominates(&b, &a, 0.0));
        assert!(!dominates(&a, &c, 0.0) && !dominates(&c, &a, 0.0));
        assert!(!dominates(&a, &a, 0.0));
        // an L-shaped front: the corner is the knee
        let l = [(0.0, 10.0), (0.5, 2.0), (1.0, 1.0), (5.0, 0.8), (10.0, 0.5)];
        assert_eq!(knee(&l), 2);
        assert_eq!(knee(&[(0.0, 1.0), (1.0, 0.0)]), 0);
    }
}
