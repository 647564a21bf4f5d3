//! Every numerical default and tolerance of cspr, in one place.
//!
//! Algorithms take these as values (through [`Tolerances`]) rather than
//! reading globals, so a caller can tighten or loosen them per design.

/// Standard gravity in m/s^2, used when a design spec omits `gravity`.
pub const GRAVITY: f64 = 9.81;

/// Largest accepted magnitude of any coordinate, in the design's own unit
/// (1e6 m or 1e6 mm). Larger values are almost certainly unit mistakes and
/// would overflow squared lengths far sooner than f64 does.
pub const MAX_COORDINATE: f64 = 1e6;

/// Tolerances used to build a [`crate::design::Design`] and classify poses.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Tolerances {
    /// Parallelogram condition a_j - a_i = b_j - b_i, relative to the design size.
    pub parallelogram: f64,
    /// A pair whose attachment points are closer than this (relative to the
    /// design size) is degenerate: its two cables coincide.
    pub degenerate_pair: f64,
    /// The design is "midpoint" (P at the middle of every B_iB_j) when
    /// |b_i + b_j| is below this, relative to the design size. Kept tight: the
    /// general path is exact anyway, the midpoint path is only faster.
    pub midpoint: f64,
    /// A pose is actuation-singular when |det M_sup| (dimensionless, eq. 7a)
    /// is below this.
    pub actuation: f64,
    /// A pose is constraint-singular when |pi_A| / (|d_12| |d_34| |d_56|)
    /// (dimensionless, in [0, 1], eq. 7b) is below this.
    pub constraint: f64,
    /// A cable shorter than this, relative to the design size, is
    /// zero-length: its direction is undefined and the pose singular.
    pub zero_length: f64,
}

impl Default for Tolerances {
    fn default() -> Self {
        Tolerances {
            parallelogram: 1e-6,
            degenerate_pair: 1e-6,
            midpoint: 1e-12,
            actuation: 1e-9,
            constraint: 1e-9,
            zero_length: 1e-9,
        }
    }
}
