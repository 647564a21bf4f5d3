//! The design optimiser, split the way argmin splits it: the problem (the
//! [`objective::Objective`] over a [`crate::design::family::Family`], a task
//! grid and its [`constraints`]), the solvers ([`solvers`]: argmin's
//! Nelder-Mead and particle swarm, bounded, multi-start, seeded) and the
//! executor ([`optimise`]: runs the starts, picks the best, records the
//! trace). The same objective serves Pareto fronts and parameter sweeps.

pub mod constraints;
pub mod hints;
pub mod job;
pub mod objective;
pub mod solvers;

use std::sync::atomic::AtomicBool;
use std::time::Instant;

use rayon::prelude::*;

use objective::{Evaluation, Objective};
use solvers::{run_starts, Bounds, SolverSettings, StartRecord};

/// What a search found.
#[derive(Debug, Clone)]
pub struct Outcome {
    /// every start, in start order
    pub starts: Vec<StartRecord>,
    /// the start whose result was taken (feasible first, then lowest cost,
    /// then lowest start number)
    pub best_start: usize,
    /// the full parameter vector of the result
    pub best: Vec<f64>,
    /// the full parameter vector of the initial design
    pub initial: Vec<f64>,
    /// the result, evaluated
    pub best_evaluation: Evaluation,
    /// the initial design, evaluated
    pub initial_evaluation: Evaluation,
    /// largest distance of a free parameter of the result outside its bounds
    pub bounds_excess: f64,
    /// cost evaluations of the search (all starts)
    pub evaluations: u64,
    /// the search was stopped by the interrupt flag
    pub interrupted: bool,
    /// wall-clock time of the search, s
    pub search_s: f64,
}

/// Run the search: every start of `settings` (in parallel), then the best
/// result. `interrupt`, once set (Ctrl-C), stops every start before its next
/// iteration; the best design so far is still returned, marked interrupted.
pub fn optimise(objective: &Objective, settings: &SolverSettings, interrupt: &AtomicBool) -> Result<Outcome, String> {
    let family = objective.family();
    let initial = family.initial();
    let before = objective.evaluations();
    let started = Instant::now();
    let starts = run_starts(objective, settings, interrupt)?;
    let search_s = started.elapsed().as_secs_f64();
    let evaluations = objective.evaluations() - before;
    let full = |free: &[f64]| {
        let mut v = vec![0.0; family.parameters().len()];
        family.fill(free, &mut v);
        v
    };
    // in parallel (each evaluation is independent, the order is kept)
    let evaluated: Vec<Evaluation> = starts.par_iter().map(|s| objective.evaluate(&full(&s.best))).collect();
    let best_start = (0..starts.len())
        .min_by(|&a, &b| {
            let (ea, eb) = (&evaluated[a], &evaluated[b]);
            eb.feasible
                .cmp(&ea.feasible)
                .then(ea.cost.total_cmp(&eb.cost))
                .then(a.cmp(&b))
        })
        .ok_or_else(|| "optimiser failed: no start ran".to_string())?;
    let bounds = Bounds::new(&family.free_bounds());
    let interrupted = starts.iter().any(|s| s.termination == "interrupted");
    Ok(Outcome {
        best_start,
        best: full(&starts[best_start].best),
        bounds_excess: bounds.excess(&starts[best_start].best),
        best_evaluation: evaluated[best_start],
        initial_evaluation: objective.evaluate(&initial),
        initial,
        starts,
        evaluations,
        interrupted,
        search_s,
    })
}
