//! Exploring a family around its spec without optimising: the objective,
//! indices, margins and feasibility over chosen parameter values, for
//! pictures a designer reads at a glance.

pub mod sweep;
