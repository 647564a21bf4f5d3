//! Design exploration on top of the optimiser (issue 10): trade-off fronts
//! of the two indices ([`pareto`]).

pub mod pareto;
