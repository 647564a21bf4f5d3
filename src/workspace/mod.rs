//! The workspace layer: grids of poses, tension feasibility, statistics.

pub mod evaluator;
pub mod feasibility;
pub mod grid;
pub mod kernel;
pub mod map;
pub mod profile;
pub mod requirement;
pub mod summary;
