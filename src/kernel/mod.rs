//! Batch kernels: sigma_p and sigma_r for many poses at once, exactly equal
//! to the reference path in [`crate::pose`] up to rounding, several times
//! faster; and the workspace kernel ([`WorkspaceKernel`]), the same with the
//! clearances and tension margins, over grid rows or lists of points. This is
//! what workspace grids and the optimiser call.

pub mod batch;
pub mod lanes;
pub mod sensitivity;
pub mod workspace;

pub use batch::{
    detected_level, BatchIo, Exec, PositionBuffer, Positions, Sensitivity, SensitivityBatch, SensitivityColumns,
    SensitivityKernel, SimdLevel,
};
pub use workspace::{ColumnBuffer, Columns, PointResult, Points, WorkspaceKernel};
