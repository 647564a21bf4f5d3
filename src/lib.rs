//! cspr: design and check purely-translational cable-suspended parallel robots.
//!
//! Data flows one way, one module per stage:
//!
//! `task` (what the robot must do: tension limits, wrench set; plain values
//! below everything) -> `spec` (JSON) -> `design` (immutable geometry; `design::family`:
//! parametric layouts) -> `pose` (one pose: cables, Jacobian, singularities,
//! indices, statics; `kernel` for batches of poses) -> `workspace` (grids,
//! statistics, tension feasibility, profiles, slice maps;
//! `workspace::evaluator` for the optimiser) -> `optimise` (objective,
//! constraints, solvers, the job) -> `report` / `figures` / `export` /
//! `schemas` (JSON, plots, CAD files (DXF, OpenSCAD, CSV), JSON Schemas out;
//! `figures` draws with `plot`, which knows no robotics) -> `cli` (thin:
//! parse, call, print). Beside the stages: `norms`,
//! `defaults` (every tolerance), `io` (atomic outputs), `bench`.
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
