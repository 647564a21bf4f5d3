//! Design exploration on top of the optimiser's objective (issue 10):
//! trade-off fronts of the two indices ([`pareto`]) and parameter studies
//! ([`sweep`]: the objective, indices, margins and feasibility over chosen
//! parameter values, for pictures a designer reads at a glance).

pub mod pareto;
pub mod sweep;
