//! The workspace layer: grids of poses, tension feasibility, statistics
//! (the kernel that evaluates grid rows is [`crate::kernel::WorkspaceKernel`]).

pub mod accuracy;
pub mod body;
pub mod build;
pub mod coupled;
pub mod evaluator;
pub mod feasibility;
pub mod grid;
pub mod interference;
pub mod map;
pub mod profile;
pub mod robustness;
pub mod summary;
