//! What the robot must do over its workspace: the grid, the tension limits
//! and the wrench set, from the optional spec sections (Section III-B; the
//! static equilibrium workspace when none is given).

use crate::design::Design;
use crate::spec::{DesignSpec, SpecError};
use crate::workspace::feasibility::{TensionLimits, WrenchSet};
use crate::workspace::grid::Grid;

/// The feasibility requirement at every pose.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Requirement {
    /// per-cable tension limits, N (default: min 0, no max)
    pub limits: TensionLimits,
    /// the wrenches to supply (default: gravity alone)
    pub wrench: WrenchSet,
    /// true when the spec gave tension limits or a wrench set, so the
    /// wrench-feasible workspace differs from the static one
    pub explicit: bool,
}

impl Requirement {
    /// Gravity alone and no limits: feasibility is the static equilibrium
    /// workspace (all tensions > 0).
    pub fn static_equilibrium(design: &Design) -> Self {
        Requirement {
            limits: TensionLimits::default(),
            wrench: WrenchSet::gravity_only(design.mass(), design.gravity()),
            explicit: false,
        }
    }

    /// From the spec's optional `tension_limits` and `wrench_set` sections.
    pub fn from_spec(spec: &DesignSpec, design: &Design, origin: &str) -> Result<Self, SpecError> {
        let mut r = Requirement::static_equilibrium(design);
        if let Some(t) = &spec.tension_limits {
            let (min, max) = t.validate(origin)?;
            r.limits = TensionLimits { min, max };
            r.explicit = true;
        }
        if let Some(w) = &spec.wrench_set {
            let (payload, acceleration) = w.validate(origin)?;
            r.wrench.payload = payload;
            r.wrench.acceleration = acceleration;
            r.explicit = true;
        }
        Ok(r)
    }
}

/// The spec's workspace grid, if it has one.
pub fn grid_from_spec(spec: &DesignSpec, origin: &str) -> Result<Option<Grid>, SpecError> {
    spec.workspace
        .as_ref()
        .map(|w| w.validate(origin).map(Grid::from))
        .transpose()
}
