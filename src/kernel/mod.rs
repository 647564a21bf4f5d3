//! Batch kernels: sigma_p and sigma_r for many poses at once, exactly equal
//! to the reference path in [`crate::pose`] up to rounding, several times
//! faster; and the workspace kernel ([`WorkspaceKernel`]), the same with the
//! clearances and tension margins, over grid rows or lists of points. This is
//! what workspace grids and the optimiser call.
//!
//! Public is what benches, tests and library users need: the sensitivity
//! kernel with its one batch entry ([`SensitivityKernel::eval_batch`], run as
//! an [`Exec`] says), its inputs and outputs; the workspace kernel's
//! constructor and per-point results (it is evaluated through
//! [`crate::workspace`]: summaries, maps, the task evaluator). The lane types,
//! the register loops, the per-design constants and the workspace kernel's
//! batch entry are internal.

pub(crate) mod batch;
pub(crate) mod interference;
pub(crate) mod lanes;
pub(crate) mod reduce;
pub(crate) mod sensitivity;
pub(crate) mod workspace;

pub use batch::{
    detected_level, BatchIo, Exec, PositionBuffer, Positions, Sensitivity, SensitivityBatch, SensitivityColumns,
    SensitivityKernel, SimdLevel,
};
pub(crate) use workspace::{ColumnBuffer, Points, ReadColumns};
pub use workspace::{PointResult, WorkspaceKernel};
