//! The solvers: argmin's Nelder-Mead and particle swarm on the objective,
//! with the bounds kept by a transformation (Nelder-Mead) or by the swarm's
//! clamping to the unit cube (particle swarm), seeded start points, and a
//! supervisor that adds the stop conditions argmin's solvers lack (an
//! interrupt shared by parallel starts, stagnation). Observers record the
//! trace; they never steer.

use std::sync::atomic::{AtomicBool, AtomicU64, Ordering};
use std::sync::{Arc, Mutex};

use argmin::core::observers::{Observe, ObserverMode};
use argmin::core::{CostFunction, Error, Executor, Problem, Solver, State, TerminationReason, TerminationStatus, KV};
use argmin::solver::neldermead::NelderMead;
use argmin::solver::particleswarm::{Particle, ParticleSwarm};
use rand::{Rng, SeedableRng};
use rand_xoshiro::Xoshiro256PlusPlus;
use rayon::prelude::*;
use serde::Serialize;

use crate::design::family::MAX_PARAMETERS;
use crate::optimise::objective::Objective;
use crate::spec::optimise::MethodSpec;

/// Step of the initial Nelder-Mead simplex in the transformed coordinates
/// (radians of the sine map: about 12 % of a parameter's range at the middle
/// of its bounds).
const SIMPLEX_STEP: f64 = 0.25;

/// Nelder-Mead restarts from its own result (a fresh simplex) while that
/// improves the cost by more than the tolerance, at most this many times.
const MAX_RESTARTS: usize = 50;

/// Most trace entries a start keeps: longer traces keep every k-th
/// iteration (and the last), k = `trace_stride`, so a report stays small.
const MAX_TRACE: usize = 10_000;

/// A swarm stops when its best cost has improved by less than the
/// tolerance over this many iterations.
const STAGNATION_WINDOW: usize = 60;

/// The most objective evaluations a search with settings `s` over `free`
/// free parameters can make (every start to its iteration cap):
/// Nelder-Mead at most free + 2 per iteration plus a fresh simplex per
/// restart, a swarm its particles per iteration plus the first swarm. An
/// upper bound for the work estimate, saturating.
pub fn evaluation_bound(s: &SolverSettings, free: usize) -> u64 {
    let n = free as u64;
    let iterations = s.max_iterations as u64;
    let per_start = match s.method {
        MethodSpec::NelderMead => iterations
            .saturating_mul(n + 2)
            .saturating_add((MAX_RESTARTS as u64 + 1).saturating_mul(n + 1)),
        MethodSpec::ParticleSwarm => {
            let particles = s.particles.unwrap_or((4 * free).max(20)) as u64;
            particles.saturating_mul(iterations.saturating_add(1))
        }
    };
    per_start.saturating_mul((s.starts + s.warm_starts.len()) as u64)
}

/// The search settings (the spec's `optimiser` section, seed resolved).
#[derive(Debug, Clone, PartialEq, Serialize, serde::Deserialize, schemars::JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct SolverSettings {
    /// `nelder-mead` or `particle-swarm`
    pub method: MethodSpec,
    /// independent starts
    pub starts: usize,
    /// iterations per start (Nelder-Mead: over its restarts)
    pub max_iterations: usize,
    /// seed of the start points and the swarms
    pub seed: u64,
    /// particles per swarm (particle-swarm only)
    pub particles: Option<usize>,
    /// a start ends when the cost improves by less than this
    pub tolerance: f64,
    /// more start points (free values), run after the spec's: the optima of
    /// neighbouring problems, for a chain of related searches (`cspr
    /// pareto`); empty for `cspr optimise`
    #[serde(skip)]
    #[schemars(skip)]
    pub warm_starts: Vec<Vec<f64>>,
}

impl SolverSettings {
    /// The settings of a spec's `optimiser` section (no warm starts).
    pub fn of(spec: &crate::spec::optimise::OptimiseSpec) -> Self {
        let o = &spec.optimiser;
        SolverSettings {
            method: o.method,
            starts: o.starts,
            max_iterations: o.max_iterations,
            seed: o.seed,
            particles: o.particles,
            tolerance: o.tolerance,
            warm_starts: Vec::new(),
        }
    }
}

/// The bounds of the free parameters, and the maps between the solvers'
/// coordinates and parameter values.
#[derive(Debug, Clone)]
pub struct Bounds {
    lo: Vec<f64>,
    hi: Vec<f64>,
}

impl Bounds {
    /// From (min, max) pairs.
    pub fn new(bounds: &[(f64, f64)]) -> Self {
        Bounds {
            lo: bounds.iter().map(|b| b.0).collect(),
            hi: bounds.iter().map(|b| b.1).collect(),
        }
    }

    /// Number of free parameters.
    pub fn len(&self) -> usize {
        self.lo.len()
    }

    /// True with no free parameter (never, for a validated spec).
    pub fn is_empty(&self) -> bool {
        self.lo.is_empty()
    }

    /// Value of parameter k at unit coordinate u in [0, 1].
    pub fn from_unit(&self, k: usize, u: f64) -> f64 {
        let v = self.lo[k] + (self.hi[k] - self.lo[k]) * u.clamp(0.0, 1.0);
        v.clamp(self.lo[k], self.hi[k])
    }

    /// Unit coordinate of value x of parameter k.
    pub fn to_unit(&self, k: usize, x: f64) -> f64 {
        ((x - self.lo[k]) / (self.hi[k] - self.lo[k])).clamp(0.0, 1.0)
    }

    /// Value of parameter k at the sine-map coordinate y: every real y maps
    /// into [min, max] (bounds reached at y = -pi/2, pi/2), which keeps the
    /// unbounded Nelder-Mead inside the bounds.
    pub fn from_sine(&self, k: usize, y: f64) -> f64 {
        self.from_unit(k, 0.5 * (1.0 + y.sin()))
    }

    /// The sine-map coordinate in [-pi/2, pi/2] of value x.
    pub fn to_sine(&self, k: usize, x: f64) -> f64 {
        (2.0 * self.to_unit(k, x) - 1.0).clamp(-1.0, 1.0).asin()
    }

    /// Largest distance of `x` outside the bounds (0 inside).
    pub fn excess(&self, x: &[f64]) -> f64 {
        x.iter()
            .enumerate()
            .map(|(k, &v)| (self.lo[k] - v).max(v - self.hi[k]).max(0.0))
            .fold(0.0, f64::max)
    }
}

/// The start points (free values): the spec's init first, then a Latin
/// hypercube of `count - 1` points in the bounds drawn with `seed`.
pub fn start_points(init: &[f64], bounds: &Bounds, count: usize, seed: u64) -> Vec<Vec<f64>> {
    let mut rng = Xoshiro256PlusPlus::seed_from_u64(seed);
    let m = count.saturating_sub(1);
    let n = bounds.len();
    // per dimension, one random permutation of the m strata, jittered
    let columns: Vec<Vec<f64>> = (0..n)
        .map(|k| {
            let mut p: Vec<usize> = (0..m).collect();
            for i in (1..m).rev() {
                p.swap(i, rng.random_range(0..=i));
            }
            p.iter()
                .map(|&stratum| bounds.from_unit(k, (stratum as f64 + rng.random::<f64>()) / m as f64))
                .collect()
        })
        .collect();
    let mut out = vec![init.to_vec()];
    out.extend((0..m).map(|j| columns.iter().map(|c| c[j]).collect()));
    out
}

/// How a start ended.
#[derive(Debug, Clone, PartialEq, Serialize, serde::Deserialize, schemars::JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct StartRecord {
    /// 0 is the spec's init, then the Latin hypercube points
    pub start: usize,
    /// free parameters it started from
    pub initial: Vec<f64>,
    /// the best free parameters it found
    pub best: Vec<f64>,
    /// the cost there
    pub cost: f64,
    /// iterations done (Nelder-Mead: over all restarts)
    pub iterations: usize,
    /// Nelder-Mead restarts from its own result
    pub restarts: usize,
    /// cost evaluations of this start
    pub evaluations: u64,
    /// why it stopped
    pub termination: String,
    /// the best cost so far after each iteration (entry 0: the best of the
    /// initial simplex or swarm), every `trace_stride`-th iteration when there are more than
    /// 10 000 (the last one always)
    pub trace: Vec<f64>,
    /// iterations between trace entries (1: every iteration)
    pub trace_stride: usize,
}

/// Keep at most [`MAX_TRACE`] entries of a trace: every k-th and the last.
fn thin(trace: Vec<f64>) -> (Vec<f64>, usize) {
    if trace.len() <= MAX_TRACE {
        return (trace, 1);
    }
    let stride = (trace.len() - 1).div_ceil(MAX_TRACE - 1);
    let mut out: Vec<f64> = trace.iter().copied().step_by(stride).collect();
    if !(trace.len() - 1).is_multiple_of(stride) {
        out.push(trace[trace.len() - 1]);
    }
    (out, stride)
}

/// The problem as argmin sees it: solver coordinates -> free values -> cost.
/// Once `interrupt` is set, a cost is not evaluated but returned as +inf
/// (never a best) and counted in `skipped`: the rest of a swarm, an
/// iteration or a queued start costs nothing, so a stop takes at most one
/// evaluation per thread.
#[derive(Clone, Copy)]
struct Mapped<'a> {
    objective: &'a Objective,
    bounds: &'a Bounds,
    sine: bool,
    interrupt: &'a AtomicBool,
    skipped: &'a AtomicU64,
}

impl Mapped<'_> {
    fn values(&self, y: &[f64], out: &mut [f64]) {
        for (k, (o, &v)) in out.iter_mut().zip(y).enumerate() {
            *o = if self.sine {
                self.bounds.from_sine(k, v)
            } else {
                self.bounds.from_unit(k, v)
            };
        }
    }

    fn free(&self, y: &[f64]) -> Vec<f64> {
        let mut x = vec![0.0; y.len()];
        self.values(y, &mut x);
        x
    }
}

impl CostFunction for Mapped<'_> {
    type Param = Vec<f64>;
    type Output = f64;

    fn cost(&self, y: &Vec<f64>) -> Result<f64, Error> {
        if self.interrupt.load(Ordering::Relaxed) {
            self.skipped.fetch_add(1, Ordering::Relaxed);
            return Ok(f64::INFINITY);
        }
        let mut x = [0.0; MAX_PARAMETERS];
        let x = &mut x[..y.len()];
        self.values(y, x);
        Ok(self.objective.cost(x))
    }
}

impl Mapped<'_> {
    /// Cost evaluations made, out of argmin's `counted` calls.
    fn evaluated(&self, counted: u64) -> u64 {
        counted.saturating_sub(self.skipped.load(Ordering::Relaxed))
    }

    /// The start point and its cost, for a start stopped before any of its
    /// costs was evaluated (the interrupt came first): evaluated here, once,
    /// so that every start reports a finite cost at a real design.
    fn start_point(&self, x0: &[f64]) -> f64 {
        self.objective.cost(x0)
    }
}

/// An argmin solver with two more stop conditions: the shared interrupt
/// flag (Ctrl-C / SIGTERM, checked before every iteration) and, when
/// `window` > 0, stagnation of the best cost.
struct Supervised<'a, S> {
    inner: S,
    interrupt: &'a AtomicBool,
    tolerance: f64,
    window: usize,
    history: Vec<f64>,
}

impl<O, I: State<Float = f64>, S: Solver<O, I>> Solver<O, I> for Supervised<'_, S> {
    fn name(&self) -> &str {
        self.inner.name()
    }

    fn init(&mut self, problem: &mut Problem<O>, state: I) -> Result<(I, Option<KV>), Error> {
        self.inner.init(problem, state)
    }

    fn next_iter(&mut self, problem: &mut Problem<O>, state: I) -> Result<(I, Option<KV>), Error> {
        self.inner.next_iter(problem, state)
    }

    fn terminate_internal(&mut self, state: &I) -> TerminationStatus {
        if self.interrupt.load(Ordering::Relaxed) {
            return TerminationStatus::Terminated(TerminationReason::Interrupt);
        }
        if self.window > 0 {
            self.history.push(state.get_best_cost());
            let h = &self.history;
            if h.len() > self.window && h[h.len() - 1 - self.window] - h[h.len() - 1] < self.tolerance {
                return TerminationStatus::Terminated(TerminationReason::SolverConverged);
            }
        }
        self.inner.terminate_internal(state)
    }
}

/// Records the best cost after initialisation and after every iteration.
#[derive(Clone, Default)]
struct Trace(Arc<Mutex<Vec<f64>>>);

impl<I: State<Float = f64>> Observe<I> for Trace {
    fn observe_init(&mut self, _: &str, state: &I, _: &KV) -> Result<(), Error> {
        self.push(state.get_best_cost());
        Ok(())
    }
    fn observe_iter(&mut self, state: &I, _: &KV) -> Result<(), Error> {
        self.push(state.get_best_cost());
        Ok(())
    }
}

impl Trace {
    fn push(&self, v: f64) {
        if let Ok(mut t) = self.0.lock() {
            t.push(v);
        }
    }
    fn take(&self) -> Vec<f64> {
        self.0.lock().map(|mut t| std::mem::take(&mut *t)).unwrap_or_default()
    }
}

/// The termination text of a start whose cost settled to the tolerance.
pub const CONVERGED: &str = "converged (cost change below tolerance)";

/// How much a start's best cost still fell at its end.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Settling {
    /// it ended by the tolerance, or its best cost fell by at most
    /// tolerance x max(1, |cost|) over its last `window` iterations
    pub settled: bool,
    /// the iterations looked back over: a fifth of them, at least
    /// [`crate::defaults::SETTLE_MIN_ITERATIONS`]
    pub window: usize,
    /// the best cost's fall over them (infinite when the start ran fewer)
    pub change: f64,
}

/// Whether a start's cost settled (restarts included: the trace runs over
/// them all). A start that used up its iterations while its cost no longer
/// moved has converged as much as one the tolerance stopped; one whose cost
/// still fell at the end, or that was interrupted, has not.
pub fn settling(r: &StartRecord, tolerance: f64) -> Settling {
    let window = (r.iterations / 5).max(crate::defaults::SETTLE_MIN_ITERATIONS);
    let change = match r.trace.last() {
        Some(&last) if r.iterations > window => {
            let j = ((r.iterations - window) / r.trace_stride.max(1)).min(r.trace.len() - 1);
            r.trace[j] - last
        }
        _ => f64::INFINITY,
    };
    let settled =
        r.termination == CONVERGED || (r.termination != "interrupted" && change <= tolerance * r.cost.abs().max(1.0));
    Settling {
        settled,
        window,
        change,
    }
}

fn reason_text(r: Option<&TerminationReason>) -> String {
    match r {
        Some(TerminationReason::Interrupt) => "interrupted".into(),
        Some(TerminationReason::MaxItersReached) => "maximum iterations reached".into(),
        Some(TerminationReason::SolverConverged) => CONVERGED.into(),
        Some(other) => other.text().to_string(),
        None => "not terminated".into(),
    }
}

fn to_argmin(e: Error) -> String {
    format!("optimiser failed: {e}")
}

/// One Nelder-Mead start: restarts from its result while that improves.
fn nelder_mead(
    objective: &Objective,
    bounds: &Bounds,
    start: usize,
    x0: &[f64],
    s: &SolverSettings,
    interrupt: &AtomicBool,
) -> Result<StartRecord, String> {
    let skipped = AtomicU64::new(0);
    let problem = Mapped {
        objective,
        bounds,
        sine: true,
        interrupt,
        skipped: &skipped,
    };
    let n = bounds.len();
    let mut y: Vec<f64> = (0..n).map(|k| bounds.to_sine(k, x0[k])).collect();
    let mut best_cost = f64::INFINITY;
    let (mut iterations, mut restarts, mut evaluations) = (0usize, 0usize, 0u64);
    let mut trace: Vec<f64> = Vec::new();
    let mut termination;
    loop {
        // a simplex of y and one step along each axis, towards the interior
        let mut simplex = vec![y.clone()];
        for k in 0..n {
            let mut v = y.clone();
            v[k] += if y[k] >= 0.0 { -SIMPLEX_STEP } else { SIMPLEX_STEP };
            simplex.push(v);
        }
        // the adaptive expansion and shrink of Gao and Han (2012), which keep
        // the simplex from stalling as the dimension grows (the standard
        // 2 and 1/2 for n <= 2); argmin caps the contraction at 1/2, which is
        // also theirs for n <= 2
        let dim = n.max(2) as f64;
        let solver = NelderMead::new(simplex)
            .with_sd_tolerance(s.tolerance)
            .and_then(|nm| nm.with_alpha(1.0))
            .and_then(|nm| nm.with_gamma(1.0 + 2.0 / dim))
            .and_then(|nm| nm.with_rho((0.75 - 0.5 / dim).min(0.5)))
            .and_then(|nm| nm.with_sigma(1.0 - 1.0 / dim))
            .map_err(to_argmin)?;
        let recorder = Trace::default();
        let supervised = Supervised {
            inner: solver,
            interrupt,
            tolerance: s.tolerance,
            window: 0,
            history: Vec::new(),
        };
        let left = (s.max_iterations - iterations) as u64;
        let result = Executor::new(problem, supervised)
            .configure(|st| st.max_iters(left).counting(true))
            .add_observer(recorder.clone(), ObserverMode::Always)
            .run()
            .map_err(to_argmin)?;
        let state = result.state();
        let part = recorder.take();
        match (trace.last_mut(), part.split_first()) {
            // a restart's initial simplex belongs to the iteration it starts from
            (Some(last), Some((first, rest))) => {
                *last = last.min(*first);
                trace.extend_from_slice(rest);
            }
            _ => trace.extend(part),
        }
        iterations += state.get_iter() as usize;
        evaluations += state.get_func_counts().get("cost_count").copied().unwrap_or(0);
        evaluations = problem.evaluated(evaluations);
        skipped.store(0, Ordering::Relaxed);
        termination = reason_text(state.get_termination_reason());
        let cost = state.get_best_cost();
        let improved = best_cost - cost;
        if cost < best_cost {
            best_cost = cost;
            if let Some(p) = state.get_best_param() {
                y = p.clone();
            }
        }
        let interrupted = matches!(state.get_termination_reason(), Some(TerminationReason::Interrupt));
        if interrupted
            || iterations >= s.max_iterations
            || restarts >= MAX_RESTARTS
            || (restarts > 0 && (improved.is_nan() || improved <= s.tolerance))
        {
            break;
        }
        restarts += 1;
    }
    let mut best = problem.free(&y);
    if best_cost == f64::INFINITY {
        // interrupted before its first vertex
        best_cost = problem.start_point(x0);
        best = x0.to_vec();
        evaluations += 1;
        trace = vec![best_cost];
    }
    // keep the trace monotone (a restart's first vertices may be worse)
    for i in 1..trace.len() {
        trace[i] = trace[i].min(trace[i - 1]);
    }
    let (trace, trace_stride) = thin(trace);
    Ok(StartRecord {
        start,
        initial: x0.to_vec(),
        best,
        cost: best_cost,
        iterations,
        restarts,
        evaluations,
        termination,
        trace,
        trace_stride,
    })
}

/// One particle-swarm start: a swarm in the unit cube of the bounds, seeded,
/// its first particle at the start point.
fn particle_swarm(
    objective: &Objective,
    bounds: &Bounds,
    start: usize,
    x0: &[f64],
    s: &SolverSettings,
    interrupt: &AtomicBool,
) -> Result<StartRecord, String> {
    let n = bounds.len();
    let count = s.particles.unwrap_or((4 * n).max(20));
    let skipped = AtomicU64::new(0);
    let problem = Mapped {
        objective,
        bounds,
        sine: false,
        interrupt,
        skipped: &skipped,
    };
    let mut rng = Xoshiro256PlusPlus::seed_from_u64(mix(s.seed, start as u64 + 1));
    let mut positions: Vec<Vec<f64>> = vec![(0..n).map(|k| bounds.to_unit(k, x0[k])).collect()];
    while positions.len() < count {
        positions.push((0..n).map(|_| rng.random::<f64>()).collect());
    }
    let velocities: Vec<Vec<f64>> = (0..count)
        .map(|_| (0..n).map(|_| rng.random_range(-1.0..1.0)).collect())
        .collect();
    let costs: Vec<f64> = positions
        .par_iter()
        .map(|p| problem.cost(p).unwrap_or(f64::INFINITY))
        .collect();
    let population: Vec<Particle<Vec<f64>, f64>> = positions
        .into_iter()
        .zip(velocities)
        .zip(&costs)
        .map(|((p, v), &c)| Particle::new(p, c, v))
        .collect();
    let solver = ParticleSwarm::new((vec![0.0; n], vec![1.0; n]), count)
        .with_rng_generator(Xoshiro256PlusPlus::seed_from_u64(mix(s.seed, 1000 + start as u64)));
    let recorder = Trace::default();
    let supervised = Supervised {
        inner: solver,
        interrupt,
        tolerance: s.tolerance,
        window: STAGNATION_WINDOW,
        history: Vec::new(),
    };
    let result = Executor::new(problem, supervised)
        .configure(|st| {
            st.population(population)
                .max_iters(s.max_iterations as u64)
                .counting(true)
        })
        .add_observer(recorder.clone(), ObserverMode::Always)
        .run()
        .map_err(to_argmin)?;
    let state = result.state();
    let mut trace = recorder.take();
    let mut best = state
        .get_best_param()
        .map(|p| problem.free(&p.position))
        .ok_or_else(|| "optimiser failed: the swarm has no best particle".to_string())?;
    let mut cost = state.get_best_cost();
    let mut evaluations =
        problem.evaluated(count as u64 + state.get_func_counts().get("cost_count").copied().unwrap_or(0));
    if cost == f64::INFINITY {
        // interrupted before its first particle
        cost = problem.start_point(x0);
        best = x0.to_vec();
        evaluations += 1;
        trace = vec![cost];
    }
    let (trace, trace_stride) = thin(trace);
    Ok(StartRecord {
        start,
        initial: x0.to_vec(),
        best,
        cost,
        iterations: state.get_iter() as usize,
        restarts: 0,
        evaluations,
        termination: reason_text(state.get_termination_reason()),
        trace,
        trace_stride,
    })
}

/// A 64-bit mix of a seed and a stream number (SplitMix64's finaliser), so
/// that every start gets its own, reproducible random stream.
fn mix(seed: u64, stream: u64) -> u64 {
    let mut z = seed ^ stream.wrapping_mul(0x9E37_79B9_7F4A_7C15);
    z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
    z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
    z ^ (z >> 31)
}

/// Run every start (in parallel; each start's result depends only on its
/// inputs, so the outcome is the same on any number of threads) and return
/// their records in start order.
pub fn run_starts(
    objective: &Objective,
    settings: &SolverSettings,
    interrupt: &AtomicBool,
) -> Result<Vec<StartRecord>, String> {
    let bounds = Bounds::new(&objective.family().free_bounds());
    let init: Vec<f64> = objective
        .family()
        .free()
        .iter()
        .map(|&i| objective.family().parameters()[i].spec.init())
        .collect();
    let mut starts = start_points(&init, &bounds, settings.starts, settings.seed);
    starts.extend(settings.warm_starts.iter().cloned());
    starts
        .par_iter()
        .enumerate()
        .map(|(k, x0)| {
            let r = match settings.method {
                MethodSpec::NelderMead => nelder_mead(objective, &bounds, k, x0, settings, interrupt),
                MethodSpec::ParticleSwarm => particle_swarm(objective, &bounds, k, x0, settings, interrupt),
            };
            objective.start_done();
            r
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A start of `iterations` whose best cost falls by `fall` over its last
    /// `tail` iterations and is flat before, traced every `stride`.
    fn record(iterations: usize, tail: usize, fall: f64, stride: usize, termination: &str) -> StartRecord {
        let cost = |i: usize| {
            let into = (i + tail).saturating_sub(iterations) as f64;
            1.0 + fall - fall * into / tail as f64
        };
        let mut trace: Vec<f64> = (0..=iterations).step_by(stride).map(cost).collect();
        if !iterations.is_multiple_of(stride) {
            trace.push(cost(iterations));
        }
        StartRecord {
            start: 0,
            initial: vec![0.0],
            best: vec![0.0],
            cost: cost(iterations),
            iterations,
            restarts: 0,
            evaluations: 0,
            termination: termination.into(),
            trace,
            trace_stride: stride,
        }
    }

    #[test]
    fn a_start_settled_when_its_cost_stopped_falling_over_its_last_fifth() {
        let max = "maximum iterations reached";
        // flat over the last fifth (the fall is before it): settled
        let mut r = record(300, 100, 1e-3, 1, max);
        let last = r.cost;
        r.trace.extend([last; 100]);
        r.iterations = 400;
        let s = settling(&r, 1e-9);
        assert!(s.settled && s.window == 80 && s.change.abs() <= 1e-15, "{s:?}");
        // still falling in it by more than the tolerance: not
        for stride in [1, 3, 7] {
            let s = settling(&record(400, 40, 1e-6, stride, max), 1e-9);
            assert!(!s.settled, "stride {stride}: {s:?}");
            assert!((s.change - 1e-6).abs() < 1e-9, "stride {stride}: {s:?}");
        }
        // by less than the tolerance (x max(1, |cost|)): settled
        assert!(settling(&record(400, 40, 5e-10, 1, max), 1e-9).settled);
        assert!(!settling(&record(400, 40, 5e-10, 1, max), 1e-10).settled);
        // too short to tell, or interrupted: not; the tolerance's own stop: yes
        assert!(!settling(&record(15, 5, 0.0, 1, max), 1e-9).settled);
        assert!(!settling(&record(400, 40, 0.0, 1, "interrupted"), 1e-9).settled);
        assert!(settling(&record(15, 5, 1.0, 1, CONVERGED), 1e-9).settled);
    }

    /// The shipped optimisation spec on a 3^3 grid, and the settings of a
    /// long search: 100 starts, 10^4 particles, no iteration or tolerance
    /// stop (only an interrupt ends it).
    fn long_search(method: MethodSpec) -> (crate::spec::optimise::OptimiseSpec, SolverSettings) {
        let text = include_str!("../../designs/prototype-mm-opt.json");
        let mut spec = crate::optimise::job::parse_spec(text, "p.json", None).unwrap();
        spec.workspace.points_per_axis = vec![3, 3, 3];
        let settings = SolverSettings {
            method,
            starts: 100,
            max_iterations: 1_000_000,
            particles: Some(10_000),
            tolerance: 0.0,
            ..SolverSettings::of(&spec)
        };
        (spec, settings)
    }

    /// A stop requested before the search: every start, however large its
    /// first swarm, evaluates its start point once and reports it (the
    /// design and its cost), interrupted, with no iteration.
    #[test]
    fn an_interrupt_before_the_search_leaves_each_start_one_evaluation() {
        for method in [MethodSpec::ParticleSwarm, MethodSpec::NelderMead] {
            let (spec, settings) = long_search(method);
            let objective = Objective::new(&spec, "p.json").unwrap();
            let records = run_starts(&objective, &settings, &AtomicBool::new(true)).unwrap();
            assert_eq!(records.len(), 100);
            for r in &records {
                let what = format!("{method:?} start {}", r.start);
                assert_eq!((r.evaluations, r.iterations), (1, 0), "{what}");
                assert_eq!(r.termination, "interrupted", "{what}");
                assert_eq!(r.best, r.initial, "{what}");
                assert_eq!(r.cost, objective.cost(&r.initial), "{what}");
                assert_eq!(r.trace, vec![r.cost], "{what}");
            }
            // 100 evaluations in the records, and 100 in the tests' costs
            assert_eq!(objective.evaluations(), 200, "{method:?}");
        }
    }

    /// A stop requested inside the first swarms (after 1024 evaluations,
    /// from the objective's own progress callback): the work after it is at
    /// most one evaluation per thread plus each queued start's start point;
    /// the records count exactly the evaluations made, and every start
    /// reports a finite cost at a design it evaluated.
    #[test]
    fn an_interrupt_inside_a_swarm_stops_it_within_one_evaluation_per_thread() {
        const AT: u64 = 1024;
        for method in [MethodSpec::ParticleSwarm, MethodSpec::NelderMead] {
            let (spec, settings) = long_search(method);
            let stop = Arc::new(AtomicBool::new(false));
            let flag = stop.clone();
            let objective = Objective::new(&spec, "p.json").unwrap().with_progress(move |b| {
                if b.evaluations >= AT {
                    flag.store(true, Ordering::Relaxed);
                }
            });
            let records = run_starts(&objective, &settings, &stop).unwrap();
            let made = objective.evaluations();
            let threads = rayon::current_num_threads() as u64;
            assert!(
                (AT..=AT + threads + settings.starts as u64).contains(&made),
                "{method:?}: {made} evaluations for a stop at {AT} on {threads} threads"
            );
            assert_eq!(records.iter().map(|r| r.evaluations).sum::<u64>(), made, "{method:?}");
            for r in &records {
                assert_eq!(r.termination, "interrupted", "{method:?} start {}", r.start);
                assert_eq!(r.cost, objective.cost(&r.best), "{method:?} start {}", r.start);
            }
        }
    }

    #[test]
    fn maps_keep_the_bounds() {
        let b = Bounds::new(&[(40.0, 150.0), (-80.0, 80.0)]);
        for y in [-10.0, -1.6, -0.3, 0.0, 0.7, 1.58, 3.0, 100.0] {
            for k in 0..2 {
                let x = b.from_sine(k, y);
                assert!((b.lo[k]..=b.hi[k]).contains(&x), "{y} -> {x}");
            }
        }
        assert_eq!(b.from_sine(0, std::f64::consts::FRAC_PI_2), 150.0);
        assert_eq!(b.from_sine(0, -std::f64::consts::FRAC_PI_2), 40.0);
        for x in [40.0, 63.5, 150.0] {
            assert!((b.from_sine(0, b.to_sine(0, x)) - x).abs() < 1e-12);
        }
        assert_eq!(b.excess(&[39.0, 0.0]), 1.0);
        assert_eq!(b.excess(&[100.0, 81.5]), 1.5);
    }

    #[test]
    fn long_traces_are_thinned() {
        let short: Vec<f64> = (0..=100).map(f64::from).collect();
        assert_eq!(thin(short.clone()), (short, 1));
        let long: Vec<f64> = (0..=25_000).map(f64::from).collect();
        let (t, k) = thin(long);
        assert!(t.len() <= MAX_TRACE && k == 3, "{} {k}", t.len());
        assert_eq!((t[0], t[1], *t.last().unwrap()), (0.0, 3.0, 25_000.0));
    }

    #[test]
    fn start_points_are_a_seeded_latin_hypercube() {
        let b = Bounds::new(&[(0.0, 10.0), (-1.0, 1.0)]);
        let s = start_points(&[5.0, 0.0], &b, 5, 7);
        assert_eq!(s.len(), 5);
        assert_eq!(s[0], vec![5.0, 0.0]);
        assert_eq!(s, start_points(&[5.0, 0.0], &b, 5, 7));
        assert_ne!(s, start_points(&[5.0, 0.0], &b, 5, 8));
        // one point per stratum on every axis
        for k in 0..2 {
            let mut strata: Vec<usize> = s[1..].iter().map(|p| (b.to_unit(k, p[k]) * 4.0) as usize).collect();
            strata.sort();
            assert_eq!(strata, vec![0, 1, 2, 3]);
        }
        assert_eq!(start_points(&[1.0, 0.5], &b, 1, 3), vec![vec![1.0, 0.5]]);
    }
}
