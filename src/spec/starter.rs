//! The starter optimisation spec of `cspr init` (issue 20, item 9): from a
//! rectangular room, a task box and the platform's mass, a spec with every
//! section a build needs filled, which optimises as written.
//!
//! The room is the installation space, z up (the floor at its z min, the
//! ceiling at its z max); the task box is the task grid. The family is the
//! free one (a symmetric triangle seldom fits a rectangle), fitted to the
//! room: the three pair points A*_k free in x and y, each in its own part of
//! the room (starting on the +y wall, on the +x wall and in the -x, -y
//! corner: the largest triangle around a box touches three walls), all under
//! the ceiling at one free height, each pair's segment free in direction (a
//! half turn, from the radial direction seen from the box centre) and in half
//! length. Every
//! fraction below is in [`crate::defaults`] (`STARTER_*`); the guide explains
//! each key and what to change first (the tension limits: your motors).

use super::optimise::{
    ConstraintsSpec, FamilySpec, FreeFamilySpec, MethodSpec, ObjectiveSpec, OptimiseSpec, OptimiserSpec, PairSpec,
    ParamSpec, TensionSolverSpec, WeightsSpec,
};
use super::{fmt_num, AccuracySpec, BoxSpec, TensionLimitsSpec, Unit, WorkspaceSpec, WrenchSetSpec};
use crate::defaults::{
    STARTER_ACCELERATION, STARTER_ACCURACY_M, STARTER_ACTUATOR_ERROR_M, STARTER_APEX, STARTER_CABLE_DIAMETER_M,
    STARTER_CABLE_DISTANCE, STARTER_CEILING_GAP, STARTER_GRID_POINTS, STARTER_HALF_LENGTH, STARTER_MARGIN,
    STARTER_MAX_TENSION, STARTER_MIN_TENSION, STARTER_OPTIMISER, STARTER_ROTATION_RAD, STARTER_WALL_GAP,
};
use crate::task::Statistic;

/// Standard gravity, m/s^2 (the spec's `gravity`).
const GRAVITY: f64 = 9.81;

/// What `cspr init` is told: the flags, as numbers in the design unit.
#[derive(Debug, Clone, PartialEq)]
pub struct StarterRequest {
    /// the spec's `name`
    pub name: String,
    /// the design unit of every length
    pub unit: Unit,
    /// the room: [xmin, ymin, zmin, xmax, ymax, zmax], z up
    pub room: [f64; 6],
    /// the task box: [xmin, ymin, zmin, xmax, ymax, zmax]
    pub task: [f64; 6],
    /// the platform's mass, kg
    pub mass: f64,
    /// the largest payload carried, kg (0: none)
    pub payload: f64,
}

/// A request `cspr init` cannot turn into a spec: the flag and why.
#[derive(Debug, Clone, PartialEq)]
pub struct StarterError {
    /// the flag at fault, e.g. `--box`
    pub flag: &'static str,
    /// what is wrong, with the values
    pub message: String,
}

impl std::fmt::Display for StarterError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "{}: {}", self.flag, self.message)
    }
}

const AXES: [&str; 3] = ["x", "y", "z"];

/// `x` to three significant digits, as the nearest double (so the JSON
/// shows the short decimal).
fn round3(x: f64) -> f64 {
    format!("{x:.2e}").parse().unwrap_or(x)
}

/// An angle to a tenth of a degree.
fn round_deg(x: f64) -> f64 {
    format!("{x:.1}").parse().unwrap_or(x)
}

fn free(min: f64, max: f64, init: f64) -> ParamSpec {
    ParamSpec::Free { min, max, init }
}

fn check_box(flag: &'static str, b: &[f64; 6]) -> Result<(), StarterError> {
    let err = |message: String| Err(StarterError { flag, message });
    if let Some(v) = b.iter().find(|v| !v.is_finite()) {
        return err(format!(
            "{}: expected finite numbers xmin,ymin,zmin,xmax,ymax,zmax",
            fmt_num(*v)
        ));
    }
    for (k, axis) in AXES.iter().enumerate() {
        if b[k] >= b[k + 3] {
            return err(format!(
                "{axis} min = {} is not below {axis} max = {}: expected xmin,ymin,zmin,xmax,ymax,zmax",
                fmt_num(b[k]),
                fmt_num(b[k + 3])
            ));
        }
    }
    Ok(())
}

/// Check the request: boxes ordered, the task box inside the room with
/// headroom for the exit points under the ceiling, masses that make sense.
fn check(r: &StarterRequest) -> Result<(), StarterError> {
    check_box("--room", &r.room)?;
    check_box("--box", &r.task)?;
    if !(r.mass.is_finite() && r.mass > 0.0) {
        return Err(StarterError {
            flag: "--mass",
            message: format!("{}: expected the platform's mass in kg, > 0", fmt_num(r.mass)),
        });
    }
    if !(r.payload.is_finite() && r.payload >= 0.0) {
        return Err(StarterError {
            flag: "--payload",
            message: format!("{}: expected the largest payload in kg, >= 0", fmt_num(r.payload)),
        });
    }
    let u = r.unit.symbol();
    for (k, axis) in AXES.iter().enumerate() {
        let (lo, hi) = (r.task[k], r.task[k + 3]);
        let (rlo, rhi) = (r.room[k], r.room[k + 3]);
        if lo < rlo || hi > rhi {
            return Err(StarterError {
                flag: "--box",
                message: format!(
                    "{axis} from {} to {} {u} leaves the room ({axis} from {} to {} {u}): the task box must lie inside the room",
                    fmt_num(lo),
                    fmt_num(hi),
                    fmt_num(rlo),
                    fmt_num(rhi)
                ),
            });
        }
    }
    let ceiling = exit_height_max(r);
    if r.task[5] >= ceiling {
        return Err(StarterError {
            flag: "--box",
            message: format!(
                "its top, z = {} {u}, leaves no height for the exit points under the ceiling (z = {} {u}; they hang at most at z = {} {u}): lower the box or give the room's real height (z up, the floor at z min)",
                fmt_num(r.task[5]),
                fmt_num(r.room[5]),
                fmt_num(ceiling)
            ),
        });
    }
    Ok(())
}

/// The highest the exit points may hang: the ceiling less its gap.
fn exit_height_max(r: &StarterRequest) -> f64 {
    round3(r.room[5] - STARTER_CEILING_GAP * (r.room[5] - r.room[2]))
}

/// The starter spec for a request (checked: every error names its flag).
pub fn starter_spec(r: &StarterRequest) -> Result<OptimiseSpec, StarterError> {
    check(r)?;
    let metre = 1.0 / r.unit.metres();
    let [xmin, ymin, _, xmax, ymax, _] = r.room;
    let span = (xmax - xmin).min(ymax - ymin);
    let (h_min, h_init, h_max) = (
        round3(STARTER_HALF_LENGTH[0] * span),
        round3(STARTER_HALF_LENGTH[1] * span),
        round3(STARTER_HALF_LENGTH[2] * span),
    );
    // the exit points lie within h_max of A*_k in x-y: inset that and a gap
    let inset = round3(h_max + STARTER_WALL_GAP * span);
    let z_max = exit_height_max(r);
    let z_min = round3(0.5 * (r.task[5] + z_max));
    let z_init = round3(z_min + 0.75 * (z_max - z_min));
    let height = free(z_min, z_max, z_init);
    // the box centre, kept off the walls so that every region below is wide
    let centre = [
        (0.5 * (r.task[0] + r.task[3])).clamp(xmin + 2.0 * inset, xmax - 2.0 * inset),
        (0.5 * (r.task[1] + r.task[4])).clamp(ymin + 2.0 * inset, ymax - 2.0 * inset),
    ];
    let (x0, x1, y0, y1) = (
        round3(xmin + inset),
        round3(xmax - inset),
        round3(ymin + inset),
        round3(ymax - inset),
    );
    let (cx, cy) = (round3(centre[0]), round3(centre[1]));
    // A*_1 in the +y half, A*_2 in the +x half, A*_3 in the -x, -y
    // quarter, starting where the largest triangle around a centred box
    // touches three walls: the +y wall, the +x wall and the corner
    let at = |lo: f64, hi: f64, f: f64| round3(lo + f * (hi - lo));
    let anchors = [
        [free(x0, x1, at(x0, x1, STARTER_APEX[0])), free(cy, y1, y1)],
        [free(cx, x1, x1), free(y0, y1, at(y0, y1, STARTER_APEX[1]))],
        [free(x0, cx, x0), free(y0, cy, y0)],
    ];
    let pairs = anchors
        .iter()
        .map(|[x, y]| {
            // the radial direction of A*_k seen from the box centre
            let phi = (y.init() - centre[1]).atan2(x.init() - centre[0]).to_degrees();
            let phi = round_deg(phi);
            PairSpec {
                anchor: vec![*x, *y, height],
                azimuth: free(phi, round_deg(phi + 180.0), round_deg(phi + 60.0)),
                elevation: ParamSpec::Fixed(0.0),
                half_length: free(h_min, h_max, h_init),
                offset: None,
            }
        })
        .collect();
    let points_per_axis = {
        let size: Vec<f64> = (0..3).map(|k| r.task[k + 3] - r.task[k]).collect();
        let largest = size.iter().cloned().fold(0.0, f64::max);
        size.iter()
            .map(|s| ((STARTER_GRID_POINTS as f64 * s / largest).round() as usize).clamp(3, STARTER_GRID_POINTS))
            .collect()
    };
    let weight = r.mass * GRAVITY;
    let carried = (r.mass + r.payload) * GRAVITY;
    let cable = round3(STARTER_CABLE_DIAMETER_M * metre);
    Ok(OptimiseSpec {
        name: r.name.clone(),
        unit: r.unit,
        mass: r.mass,
        gravity: Some(GRAVITY),
        family: FamilySpec::Free(FreeFamilySpec { midpoint: true, pairs }),
        workspace: WorkspaceSpec {
            bounds: BoxSpec {
                min: r.task[..3].to_vec(),
                max: r.task[3..].to_vec(),
            },
            points_per_axis,
        },
        tension_limits: Some(TensionLimitsSpec {
            min: round3(STARTER_MIN_TENSION * weight),
            max: Some(round3(STARTER_MAX_TENSION * carried)),
        }),
        wrench_set: Some(WrenchSetSpec {
            payload: vec![0.0, r.payload],
            acceleration: STARTER_ACCELERATION.to_vec(),
        }),
        installation_space: Some(BoxSpec {
            min: r.room[..3].to_vec(),
            max: r.room[3..].to_vec(),
        }),
        cable_diameter: Some(cable),
        platform_body: None,
        objective: ObjectiveSpec {
            statistic: Statistic::Mean,
            weights: WeightsSpec {
                sigma_r: 1.0,
                sigma_p: 1.0,
            },
        },
        constraints: ConstraintsSpec {
            min_tension_margin: round3(STARTER_MARGIN * weight),
            min_det_m_sup: 1e-3,
            min_pi_a_ratio: 1e-3,
            tension_solver: TensionSolverSpec::ClosedForm,
            min_cable_distance: Some(round3(STARTER_CABLE_DISTANCE * cable)),
            min_body_clearance: None,
        },
        optimiser: OptimiserSpec {
            method: MethodSpec::ParticleSwarm,
            starts: STARTER_OPTIMISER.0,
            max_iterations: STARTER_OPTIMISER.1,
            seed: 1,
            particles: Some(STARTER_OPTIMISER.2),
            ..OptimiserSpec::default()
        },
        robustness: None,
        pareto: None,
        accuracy: Some(AccuracySpec {
            position: Some(round3(STARTER_ACCURACY_M * metre)),
            rotation: Some(STARTER_ROTATION_RAD),
            actuator_error: Some(round3(STARTER_ACTUATOR_ERROR_M * metre)),
        }),
    })
}
