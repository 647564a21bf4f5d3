//! cspr: design and check purely-translational cable-suspended parallel robots.
//!
//! Data flows one way, top to bottom (`tests/layers.rs` reads the imports:
//! no module refers back to one that refers to it, and no numerics module
//! refers to an output):
//!
//! - `task`: what the robot must do (tension limits, wrench set, the
//!   requirement), plain values below everything.
//! - `hull`: the platform body as a convex solid.
//! - `spec`: the JSON design and optimisation specs, parsed and validated.
//! - `design`: the immutable geometry (A_i, B_i); `design::family`: the
//!   parametric layouts the optimiser moves.
//! - `pose`: one pose (cables, Jacobian, singularities, sensitivities,
//!   statics, direct kinematics, interference).
//! - `kernel`: the per-pose quantities for batches of poses (SIMD lanes).
//! - `workspace`: grids, summaries and statistics, tension feasibility,
//!   profiles, slice maps, robustness.
//! - `optimise`: objective, constraints, solvers, and the job (a `Job`:
//!   outcome, recheck, designs); `explore`: sweeps and Pareto fronts.
//! - `report`, `figures`, `export`, `schemas`: the outputs (JSON reports built
//!   from the numerics' results, plots drawn with `plot`, which knows no
//!   robotics, CAD files and the page, JSON Schemas).
//! - `cli`: parse, call, print.
//!
//! Beside the stages: `norms`, `defaults` (every tolerance and default in one
//! place), `io` (atomic outputs), `bench`, `fixtures` (reference designs).
//!
//! Equation numbers refer to Mottola, Gosselin, Carricato, "Effect of
//! Actuation Errors on a Purely-Translational Spatial Cable-Driven Parallel
//! Robot" (see `docs/paper-notes.md` for the corrections used here).

pub mod bench;
pub mod cli;
pub mod defaults;
pub mod design;
pub mod explore;
pub mod export;
pub mod figures;
pub mod fixtures;
pub mod hull;
pub mod io;
pub mod kernel;
pub mod norms;
pub mod optimise;
pub mod plot;
pub mod pose;
pub mod report;
pub mod schemas;
pub mod spec;
pub mod task;
pub mod workspace;
