//! Every numerical default and tolerance of cspr, in one place.
//!
//! Algorithms take these as values (through [`Tolerances`]) rather than
//! reading globals, so a caller can tighten or loosen them per design.

/// Standard gravity in m/s^2, used when a design spec omits `gravity`.
pub const GRAVITY: f64 = 9.81;

/// Accepted platform mass, kg: 1 mg to 1000 t. With the other physical
/// bounds below every force cspr derives (weights, wrench-set vertices,
/// tensions of a non-singular pose) stays a normal, finite f64.
pub const MASS: (f64, f64) = (1e-6, 1e6);

/// Accepted gravity, m/s^2 (the Moon is 1.6, the Sun's surface 274).
pub const GRAVITY_RANGE: (f64, f64) = (1e-3, 1e3);

/// Largest payload of a wrench set, kg.
pub const PAYLOAD_MAX: f64 = 1e6;

/// Largest acceleration bound of a wrench set, m/s^2.
pub const ACCELERATION_MAX: f64 = 1e4;

/// Accepted tension limits, N (min from 0, max up to 1e9 N).
pub const TENSION: (f64, f64) = (0.0, 1e9);

/// Sizes across (twice the design size) a cable robot plausibly has, in
/// metres: outside, cspr warns of a likely unit mistake.
pub const PLAUSIBLE_EXTENT_M: (f64, f64) = (0.01, 1000.0);

/// Largest accepted magnitude of any coordinate, in the design's own unit
/// (1e6 m or 1e6 mm). Larger values are almost certainly unit mistakes and
/// would overflow squared lengths far sooner than f64 does.
pub const MAX_COORDINATE: f64 = 1e6;

/// Smallest accepted design size (the largest distance of an exit point from
/// their centroid, or of an attachment point from P), in the design's own
/// unit. A robot 1e-30 m or mm across is a mistake; far below it the exact
/// path's products of up to nine lengths (pi_A) underflow.
pub const MIN_DESIGN_SIZE: f64 = 1e-30;

/// Largest grid a spec or command line may ask for (points).
pub const MAX_GRID_POINTS: usize = 100_000_000;

/// Largest task grid an optimisation spec may ask for (points): the
/// optimiser evaluates it thousands of times (a 10^6-point grid takes ~20-50
/// ms per evaluation on 2 cores).
pub const MAX_TASK_GRID_POINTS: usize = 1_000_000;

/// Most designs a `cspr sweep` may evaluate (all axes' points multiplied):
/// each one is a full task-grid evaluation, like one optimiser step.
pub const MAX_SWEEP_POINTS: usize = 10_000;

/// Most `--param` axes of a `cspr sweep` (a line or a map).
pub const MAX_SWEEP_AXES: usize = 2;

/// Most optimiser starts a spec may ask for.
pub const MAX_OPTIMISER_STARTS: usize = 1000;

/// Most iterations per optimiser start.
pub const MAX_OPTIMISER_ITERATIONS: usize = 1_000_000;

/// Most particles per swarm.
pub const MAX_OPTIMISER_PARTICLES: usize = 10_000;

/// Default clearance minima of the optimiser's constraints: |det M_sup| and
/// the pi_A ratio (both dimensionless, 0 to 1) at every task grid point. A
/// pose at 1e-3 has sensitivities of order 1e3 times their typical values.
pub const MIN_CLEARANCE: f64 = 1e-3;

/// A family whose segment size (platform radius, half length) can fall below
/// this fraction of its frame size is rejected: at 1e-6 of the design size a
/// pair's two cables coincide ([`Tolerances::degenerate_pair`]).
pub const MIN_PAIR_RATIO: f64 = 1e-5;

/// Weight of the constraint violation in the penalised objective (exact L1
/// penalty): objective + PENALTY_WEIGHT x violation, where the objective is 1
/// at the initial design and every violation term is dimensionless (a
/// clearance or margin shortfall relative to its bound, a fraction of grid
/// points, an excursion relative to the design size). Larger than any
/// trade-off rate of the normalised objective against a normalised
/// constraint seen on the shipped specs, so optima are feasible where a
/// feasible design exists.
pub const PENALTY_WEIGHT: f64 = 100.0;

/// The penalty of the optimiser aims this far inside every geometric
/// constraint (relative to the bound: the clearance minima times 1 + this,
/// the installation space shrunk by this times the design size), so that
/// the optimum of the penalised objective, which an exact penalty puts on
/// the boundary it aims at, satisfies the constraints themselves and not
/// just to within the solver's precision.
pub const CONSTRAINT_BACKOFF: f64 = 1e-6;

/// The penalty aims this many newtons above the tension margin bound
/// (absolute: the Clarabel recheck passes with it on every shipped spec,
/// and it costs the objective nothing measurable).
pub const MARGIN_BACKOFF_N: f64 = 1e-6;

/// A start whose iterations ran out has still converged when its best cost
/// fell by at most the tolerance (times max(1, |cost|)) over the last fifth
/// of its iterations, and at least this many
/// ([`crate::optimise::solvers::settling`]).
pub const SETTLE_MIN_ITERATIONS: usize = 20;

/// Inside the optimiser's statistics an index counts at most this many times
/// its scale (its statistic at the initial design): infinite values at
/// singular points stay finite and graded (their count raises the mean).
pub const SIGMA_CAP: f64 = 1e4;

/// Direct kinematics: converged when every cable length matches to this
/// times the design size (Newton then polishes to rounding).
pub const DK_TOLERANCE: f64 = 1e-12;

/// Direct kinematics: iteration cap (Newton needs ~5 from the translational
/// guess; Levenberg-Marquardt damping far from a solution takes more).
pub const DK_MAX_ITERATIONS: usize = 100;

/// Smallest error bound `cspr errors --delta` and `cspr tolerance
/// --placement` take, and smallest non-zero `cspr simulate --quantisation`,
/// times the design size: the direct kinematics resolves lengths to
/// [`DK_TOLERANCE`] of the size, so below this its ratios to the first-order
/// bounds would carry more than 1e-4 of solver noise (and far below, none
/// of the error at all).
pub const MIN_ERROR_BOUND: f64 = 1e-8;

/// Most task-point evaluations (objective evaluations times task grid
/// points, at their caps) `cspr optimise` and `cspr pareto` start without
/// `--max-work`: about 3 hours at 10^8 points/s, the 2-core rate of the
/// default spec.
pub const MAX_WORK: f64 = 1e12;

/// Largest cable-length error bound `cspr errors --delta` takes, times the
/// design size: beyond a few per cent the first-order bounds say little.
pub const MAX_ERROR_BOUND: f64 = 0.1;

/// Most random samples of `cspr errors --samples`: 10^6 solves, ~10 s on
/// 2 cores when most of them do not converge (at the largest --delta),
/// ~1 s when they do; the statistics are streamed (a few MB whatever N).
pub const MAX_ERROR_SAMPLES: usize = 1_000_000;

/// Largest placement error bound `cspr tolerance --placement` takes, times
/// the design size: manufacturing tolerances are far below it, and beyond a
/// few per cent the first-order model says little.
pub const MAX_PLACEMENT_ERROR: f64 = 0.05;

/// Largest `robustness.placement_error` of an optimisation spec, times the
/// smallest segment half-length its family allows (the first-order model's
/// relative error grows like E / segment).
pub const MAX_ROBUST_PLACEMENT_RATIO: f64 = 0.1;

/// Smallest `robustness.max_rotation`, rad: far below any measurable tilt,
/// and it keeps the bound's relative excess (the penalty) finite.
pub const MIN_ROTATION_BOUND: f64 = 1e-9;

/// Most margin levels of a Pareto front's third axis (`pareto.levels`).
pub const MAX_MARGIN_LEVELS: usize = 10;

/// Uniform random placements (besides the 64 vertices) of the nonlinear
/// check of a robust optimum at its worst grid point.
pub const ROBUSTNESS_CHECK_SAMPLES: usize = 2000;

/// Most random placements per pose of `cspr tolerance --samples`.
pub const MAX_TOLERANCE_SAMPLES: usize = 1_000_000;

/// Most direct-kinematics solves of one `cspr tolerance` run, grid points
/// times (64 + samples): 2-6 us each (unconverged ones are the slow ones),
/// under a minute on 2 cores.
pub const MAX_TOLERANCE_SOLVES: usize = 10_000_000;

/// Most grid points of `cspr tolerance --box/--n` (each analysis is kept
/// until the summary, ~1.5 kB).
pub const MAX_TOLERANCE_GRID_POINTS: usize = 100_000;

/// Most samples of `cspr profile --n`.
pub const MAX_PROFILE_SAMPLES: usize = 1_000_000;

/// Most samples per axis of `cspr map --n`: a 2000 x 2000 slice, finer
/// than its plots show; ~0.5 GB and a few seconds with `--out` and
/// `--plot` (its JSON is ~310 MB).
pub const MAX_MAP_SAMPLES_PER_AXIS: usize = 2000;

/// Most data rows of a trajectory log (`cspr trajectory --log`) and most
/// samples `cspr simulate` writes: 10^6 rows (an hour at ~280 Hz). A row
/// costs two direct-kinematics solves (~10 us on one core) and ~0.6 kB of
/// report. A full-precision row is ~230 bytes: [`MAX_LOG_BYTES`] holds
/// them all.
pub const MAX_LOG_ROWS: usize = 1_000_000;

/// Largest trajectory log read, bytes: 320 MiB, room for [`MAX_LOG_ROWS`]
/// rows of full-precision numbers (what `cspr simulate` writes).
pub const MAX_LOG_BYTES: u64 = 320 << 20;

/// Largest sample rate of `cspr simulate --rate`, Hz.
pub const MAX_SIMULATE_RATE: f64 = 1e6;

/// Default duration of each rest-to-rest segment of `cspr simulate`, s.
pub const SIMULATE_SEGMENT_S: f64 = 4.0;

/// Default sample rate of `cspr simulate`, Hz.
pub const SIMULATE_RATE_HZ: f64 = 100.0;

/// `cspr workspace` shows a progress bar (on a terminal) from this many grid
/// points: about a second of work with the closed form, and with Clarabel.
pub const PROGRESS_MIN_POINTS: (usize, usize) = (5_000_000, 20_000);

/// Most worker threads `--threads` starts (a typo such as 10000 would
/// otherwise reserve gigabytes of stacks).
pub const MAX_THREADS: usize = 1024;

/// Most poses `cspr bench` takes (its buffers stay under about 2 GB).
pub const MAX_BENCH_POSES: usize = 20_000_000;

/// Largest input file (spec, points file) read, bytes: 64 MiB. Real specs
/// are a few kB; this keeps a wrong path (a log, /dev/zero) from filling the
/// memory.
pub const MAX_INPUT_BYTES: u64 = 64 << 20;

/// Most positions `cspr analyse` evaluates in one run (its full per-pose
/// report is ~3 kB each: ~3 GB at this cap).
pub const MAX_ANALYSE_POINTS: usize = 1_000_000;

/// Most grid points `--grid-out` writes (a CSV of about 2 GB).
pub const MAX_GRID_OUT_POINTS: usize = 20_000_000;

/// Golden-section search of `cspr profile` stops when its bracket is below
/// this, relative to max(|z|, 1e-3 design size).
pub const PROFILE_MINIMUM_TOL: f64 = 1e-9;

/// Pivot threshold of the singularity test shared by both solvers.
///
/// M is first scaled by blocks: the force rows (0..3) and the moment rows
/// (3..6) are each divided by their largest |entry|, so the test does not
/// depend on the length unit (the moment rows carry it) and the scaled matrix
/// has max-norm 1. M is declared singular when the LU factorisation with
/// partial pivoting of that scaled matrix has a pivot |U_ii| below this
/// value (or M is not finite, or a block is zero).
///
/// Why 1e-6: with pivots >= 1e-6 the LP always solved and agreed with the
/// closed form; below ~1e-7 it failed or was far off (measurements in
/// docs/performance.md). The pose classifier uses the same threshold.
pub const SINGULAR_PIVOT_TOL: f64 = 1e-6;

/// Termination tolerance of the tension LP (Clarabel's `tol_gap_abs`,
/// `tol_gap_rel`, `tol_feas`, `tol_infeas_abs`, `tol_infeas_rel`; the same
/// value as Clarabel's defaults, set explicitly so they cannot drift). The
/// solver stops when the duality gap is below this absolutely (N) or
/// relative to |t|, and the residuals are below it relative to the data
/// norms. Margins agree with the closed form to ~2e-9 relative; 1e-9 stalled
/// near singular poses (docs/performance.md).
pub const LP_TOLERANCE: f64 = 1e-8;

/// Iteration cap of the tension LP (Clarabel's default is 200; these LPs
/// take ~10 iterations on the test grids).
pub const LP_MAX_ITER: u32 = 100;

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
    /// is at or below this (1e-6: the LP's pivot threshold,
    /// [`SINGULAR_PIVOT_TOL`], so that one threshold decides).
    pub actuation: f64,
    /// A pose is constraint-singular when |pi_A| / (|d_12| |d_34| |d_56|)
    /// (dimensionless, in [0, 1], eq. 7b) is at or below this (1e-6).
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
            actuation: SINGULAR_PIVOT_TOL,
            constraint: SINGULAR_PIVOT_TOL,
            zero_length: 1e-9,
        }
    }
}

/// Random samples drawn in an error plot's cloud (`cspr errors --plot`; the
/// statistics use every sample).
pub const MAX_CLOUD_POINTS: usize = 5_000;

/// Below this clearance min(|det M_sup|, pi_A ratio) a pose given on the
/// command line gets a "close to a singularity" warning (the indices grow
/// like 1 / clearance).
pub const NEAR_SINGULAR_CLEARANCE: f64 = 1e-3;

/// Most points of a Pareto front (`cspr pareto --points`), each one
/// optimisation.
pub const MAX_FRONT_POINTS: usize = 50;

// The starter spec of `cspr init` (`spec::starter`): fractions of the room
// and of the weight, chosen so that the spec optimises as written to a
// feasible design for a room of a lab or a hall around a task box that
// leaves a third of the room's width and depth free (tests/init.rs).

/// Half length of each pair's segment (the platform's size): [min, init,
/// max] as fractions of the room's smaller horizontal side.
pub const STARTER_HALF_LENGTH: [f64; 3] = [0.01, 0.025, 0.05];
/// The pair points A*_k keep this fraction of the room's smaller horizontal
/// side from the walls, beyond the largest half length.
pub const STARTER_WALL_GAP: f64 = 0.02;
/// The exit points hang at most this fraction of the room's height below
/// the ceiling (and at least halfway between the task box top and there).
pub const STARTER_CEILING_GAP: f64 = 0.02;
/// Grid points along the task box's longest side (at least 3 on each).
pub const STARTER_GRID_POINTS: usize = 9;
/// The smallest cable tension, as a fraction of the platform's weight m g.
pub const STARTER_MIN_TENSION: f64 = 0.02;
/// The largest cable tension, as a multiple of the weight with the payload
/// (a placeholder for the motors' rating).
pub const STARTER_MAX_TENSION: f64 = 5.0;
/// The tension margin bound, as a fraction of the platform's weight m g.
pub const STARTER_MARGIN: f64 = 0.005;
/// Where A*_1 starts along the +y wall and A*_2 along the +x wall, as
/// fractions of the walls (inside the gaps): the largest triangle of pair
/// points around a box centred in a 4 m x 3 m room (a random search).
pub const STARTER_APEX: [f64; 2] = [0.45, 0.375];
/// The acceleration bounds of the wrench set, m/s^2 per axis.
pub const STARTER_ACCELERATION: [f64; 3] = [0.3, 0.3, 0.5];
/// The cable diameter, m (2 mm).
pub const STARTER_CABLE_DIAMETER_M: f64 = 0.002;
/// The smallest distance between cables, in cable diameters.
pub const STARTER_CABLE_DISTANCE: f64 = 2.5;
/// The accuracy budget's position target, m (1 mm).
pub const STARTER_ACCURACY_M: f64 = 0.001;
/// The accuracy budget's rotation target, rad.
pub const STARTER_ROTATION_RAD: f64 = 0.01;
/// The accuracy budget's actuator error, m (0.1 mm).
pub const STARTER_ACTUATOR_ERROR_M: f64 = 0.0001;
/// The optimiser: (starts, max_iterations, particles) of a particle swarm.
pub const STARTER_OPTIMISER: (usize, usize, usize) = (4, 3000, 80);
