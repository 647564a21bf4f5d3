//! Geometric impossibilities found before any search: a task box at or above
//! the exit points (or a frame written z-down), a box wider than the room,
//! a downward acceleration no cable can give, a load the tension limits
//! cannot carry or cannot keep the cables taut under. Each is a hint on
//! stderr and in the report: the search still runs (its constraints say
//! what fails), but the hint says why, in terms of the spec.
//!
//! Cables only pull, towards their exit points: with tensions tau_i and
//! unit vectors e_i from the platform to a_i, the vertical balance is
//! sum_i tau_i e_iz = f_z, the vertical component of the load (m + payload)
//! (a_z + g) (eq. 1 with W = [f; 0]).

use serde::{Deserialize, Serialize};

use crate::design::{Design, Vec3};
use crate::spec::fmt_num;
use crate::task::Requirement;
use crate::workspace::grid::Grid;

/// A hint: which impossibility, and what it means for this spec.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, schemars::JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct Hint {
    /// `box_above_exit_points`, `box_outside_installation_space`,
    /// `box_outside_footprint`, `acceleration_beyond_gravity`,
    /// `load_over_max_tension` or `load_below_min_tension`
    pub kind: String,
    /// what is wrong and what to change, in a sentence
    pub message: String,
}

/// A computed number of a message, to 5 significant digits.
fn n(x: f64) -> String {
    fmt_num(format!("{x:.4e}").parse().unwrap_or(x))
}

fn hint(kind: &str, message: String) -> Hint {
    Hint {
        kind: kind.into(),
        message,
    }
}

/// Is `q` inside the convex polygon of the xy of `pts` (their hull)?
fn in_footprint(pts: &[Vec3; 6], q: (f64, f64)) -> bool {
    // the convex hull by gift wrapping on six points, then the side tests
    let p: Vec<(f64, f64)> = pts.iter().map(|a| (a.x, a.y)).collect();
    let cross = |o: (f64, f64), a: (f64, f64), b: (f64, f64)| (a.0 - o.0) * (b.1 - o.1) - (a.1 - o.1) * (b.0 - o.0);
    let start = (0..6)
        .min_by(|&i, &j| p[i].partial_cmp(&p[j]).unwrap_or(std::cmp::Ordering::Equal))
        .unwrap_or(0);
    let mut hull = vec![start];
    let mut cur = start;
    loop {
        let mut next = (cur + 1) % 6;
        for k in 0..6 {
            if cross(p[cur], p[next], p[k]) < 0.0 {
                next = k;
            }
        }
        if next == start || hull.len() > 6 {
            break;
        }
        hull.push(next);
        cur = next;
    }
    if hull.len() < 3 {
        return false;
    }
    (0..hull.len()).all(|k| cross(p[hull[k]], p[hull[(k + 1) % hull.len()]], q) >= 0.0)
}

/// The hints for a task `grid` under `req`, with the initial design
/// `initial` (its exit points stand for the family's) and the installation
/// space, if any.
pub fn hints(initial: &Design, req: &Requirement, grid: &Grid, installation: Option<(Vec3, Vec3)>) -> Vec<Hint> {
    let u = initial.unit();
    let mut out = Vec::new();
    let lowest = initial.a().iter().map(|a| a.z).fold(f64::INFINITY, f64::min);
    if grid.max[2] >= lowest {
        out.push(hint(
            "box_above_exit_points",
            format!(
                "the task box reaches z = {} {u}, at or above the lowest exit point of the initial design (z = {} \
                 {u}): cables only pull the platform up towards their exit points, so it must hang below them. \
                 cspr's frame has z up and gravity along -z; a frame measured with z down needs every z \
                 coordinate negated",
                fmt_num(grid.max[2]),
                n(lowest)
            ),
        ));
    }
    if let Some((lo, hi)) = installation {
        let outside = (0..2).any(|k| grid.min[k] < lo[k] || grid.max[k] > hi[k]);
        if outside {
            out.push(hint(
                "box_outside_installation_space",
                format!(
                    "the task box (x {} to {}, y {} to {} {u}) is wider than the installation space (x {} to {}, y \
                     {} to {} {u}): every exit point lies inside the room, and no cable pulls the platform outwards \
                     beyond them",
                    fmt_num(grid.min[0]),
                    fmt_num(grid.max[0]),
                    fmt_num(grid.min[1]),
                    fmt_num(grid.max[1]),
                    fmt_num(lo[0]),
                    fmt_num(hi[0]),
                    fmt_num(lo[1]),
                    fmt_num(hi[1])
                ),
            ));
        }
    }
    let corners = [
        (grid.min[0], grid.min[1]),
        (grid.max[0], grid.min[1]),
        (grid.max[0], grid.max[1]),
        (grid.min[0], grid.max[1]),
    ];
    if let Some(c) = corners.iter().find(|&&c| !in_footprint(initial.a(), c)) {
        out.push(hint(
            "box_outside_footprint",
            format!(
                "the task box's corner (x, y) = ({}, {}) {u} lies outside the footprint of the initial design's \
                 exit points (their hull seen from above): no cable pulls the platform outwards there, so the \
                 search must widen the frame",
                fmt_num(c.0),
                fmt_num(c.1)
            ),
        ));
    }
    let w = &req.wrench;
    if w.acceleration[2] >= w.gravity {
        out.push(hint(
            "acceleration_beyond_gravity",
            format!(
                "wrench_set.acceleration asks for |a_z| up to {} m/s^2, at least gravity ({} m/s^2): cables only \
                 pull up, so they cannot pull the platform down faster than it falls",
                fmt_num(w.acceleration[2]),
                fmt_num(w.gravity)
            ),
        ));
    }
    let forces = w.vertex_forces();
    let fz_max = forces.iter().map(|f| f.z).fold(f64::NEG_INFINITY, f64::max);
    let fz_min = forces.iter().map(|f| f.z).fold(f64::INFINITY, f64::min);
    let (tmin, tmax) = (req.limits.min, req.limits.max);
    if tmax.is_finite() && fz_max > 6.0 * tmax {
        out.push(hint(
            "load_over_max_tension",
            format!(
                "the heaviest load case needs {} N upwards, more than six cables at tension_limits.max = {} N can \
                 give ({} N even if they were vertical): raise the maximum tension or lower the payload and \
                 acceleration",
                n(fz_max),
                fmt_num(tmax),
                n(6.0 * tmax)
            ),
        ));
    }
    if tmin > 0.0 && fz_min > 0.0 {
        // at each grid point the six cables at the minimum tension already
        // pull up with tmin sum_i e_iz; the lightest load must be at least that
        let mut worst: Option<(f64, Vec3)> = None;
        for i in 0..grid.len() {
            let p = grid.point(i);
            let up: f64 = (0..6)
                .map(|k| {
                    let l = initial.a()[k] - p - initial.b()[k];
                    l.z / l.norm()
                })
                .sum();
            let need = tmin * up;
            if worst.is_none_or(|w| need > w.0) {
                worst = Some((need, p));
            }
        }
        if let Some((need, p)) = worst.filter(|w| w.0 > fz_min) {
            out.push(hint(
                "load_below_min_tension",
                format!(
                    "the lightest load case pulls the platform down with {} N, but at ({}, {}, {}) {u} six cables at \
                     tension_limits.min = {} N already pull it up with {} N (initial design): the weight cannot keep \
                     them taut; lower the minimum tension or carry more mass",
                    n(fz_min),
                    n(p.x),
                    n(p.y),
                    n(p.z),
                    fmt_num(tmin),
                    n(need)
                ),
            ));
        }
    }
    out
}
