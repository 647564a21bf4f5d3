//! The build sheet: what the workshop sizes the hardware from. Per cable,
//! its exit point a_i and attachment point b_i, the range of its length rho_i
//! = |a_i - p - b_i| over the task grid (drum and cable length, stroke) and
//! the range of its tension over the grid and every load case of the wrench
//! set (motor and cable rating); per pair, the range of the pair total
//! tau_tot (eq. 4). Each extreme comes with the grid point (and load case)
//! where it is reached.
//!
//! Tensions are tau = J^T W (eq. 2) with W = [f_k; 0] at each vertex f_k of
//! the wrench set (gravity alone without one), taken over the grid points
//! that are not singular (at a singular point the tensions are undefined;
//! `tension_points` counts the others). A negative tension_min means the
//! cable goes slack somewhere in the box under some load: the point is
//! outside the wrench-feasible workspace.
//!
//! One parallel pass over the grid, reduced by min / max with ties to the
//! lowest grid index and load case, so the sheet does not depend on the
//! number of threads.

use nalgebra::Vector6;
use rayon::prelude::*;
use serde::{Deserialize, Serialize};

use crate::design::{Design, Vec3, PAIRS};
use crate::pose::cables::cable_lengths;
use crate::pose::statics;
use crate::pose::PoseGeometry;
use crate::task::{Load, Requirement};
use crate::workspace::grid::Grid;

/// One cable of the build sheet.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, schemars::JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct CableBuild {
    /// the cable, 1 to 6
    pub cable: usize,
    /// its pair, 1 to 3
    pub pair: usize,
    /// exit point a_i, frame coordinates, design unit
    pub exit_point: [f64; 3],
    /// attachment point b_i, platform frame (relative to P), design unit
    pub attachment_point: [f64; 3],
    /// shortest length over the task grid, design unit
    pub length_min: f64,
    /// where (P), design unit
    pub length_min_at: [f64; 3],
    /// longest length over the task grid, design unit
    pub length_max: f64,
    /// where (P), design unit
    pub length_max_at: [f64; 3],
    /// length_max - length_min: what the drum must reel, design unit
    pub stroke: f64,
    /// smallest tension over the non-singular grid points and every load
    /// case, N (negative: the cable goes slack there; null when every point
    /// is singular)
    pub tension_min: Option<f64>,
    /// where (P), design unit
    pub tension_min_at: Option<[f64; 3]>,
    /// under which load case
    pub tension_min_load: Option<Load>,
    /// largest tension, N: what the motor must hold
    pub tension_max: Option<f64>,
    /// where (P), design unit
    pub tension_max_at: Option<[f64; 3]>,
    /// under which load case
    pub tension_max_load: Option<Load>,
}

/// One pair of the build sheet: its total tension tau_tot (eq. 4).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, schemars::JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct PairBuild {
    /// the pair, 1 to 3
    pub pair: usize,
    /// its cables, 1 to 6
    pub cables: [usize; 2],
    /// smallest pair total over the grid points off plane Pi and every load
    /// case, N (null when every point is on Pi)
    pub tension_min: Option<f64>,
    /// where (P), design unit
    pub tension_min_at: Option<[f64; 3]>,
    /// under which load case
    pub tension_min_load: Option<Load>,
    /// largest pair total, N
    pub tension_max: Option<f64>,
    /// where (P), design unit
    pub tension_max_at: Option<[f64; 3]>,
    /// under which load case
    pub tension_max_load: Option<Load>,
}

/// The build sheet of a design over a task grid.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, schemars::JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct BuildSheet {
    /// grid points the lengths are taken over
    pub points: usize,
    /// grid points the cable tensions are taken over (the non-singular ones)
    pub tension_points: usize,
    /// load cases (vertices of the wrench set; 1: gravity alone)
    pub loads: usize,
    /// cables 1 to 6
    pub cables: Vec<CableBuild>,
    /// pairs 1 to 3
    pub pairs: Vec<PairBuild>,
}

/// An extreme so far: its value and where (grid index, load case); ties go
/// to the lower (index, load), so merging in any order gives the same.
#[derive(Debug, Clone, Copy)]
struct Extreme {
    value: f64,
    index: usize,
    load: usize,
}

impl Extreme {
    const NONE_MIN: Extreme = Extreme {
        value: f64::INFINITY,
        index: usize::MAX,
        load: usize::MAX,
    };
    const NONE_MAX: Extreme = Extreme {
        value: f64::NEG_INFINITY,
        index: usize::MAX,
        load: usize::MAX,
    };

    fn found(&self) -> bool {
        self.index != usize::MAX
    }

    /// Keep the smaller of two (ties: the lower index and load).
    fn min(self, o: Extreme) -> Extreme {
        if o.value < self.value || (o.value == self.value && (o.index, o.load) < (self.index, self.load)) {
            o
        } else {
            self
        }
    }

    /// Keep the larger of two (ties: the lower index and load).
    fn max(self, o: Extreme) -> Extreme {
        if o.value > self.value || (o.value == self.value && (o.index, o.load) < (self.index, self.load)) {
            o
        } else {
            self
        }
    }
}

/// The running extremes of one stretch of the grid.
#[derive(Debug, Clone, Copy)]
struct Acc {
    length: [(Extreme, Extreme); 6],
    tension: [(Extreme, Extreme); 6],
    pair: [(Extreme, Extreme); 3],
    tension_points: usize,
}

impl Acc {
    fn new() -> Self {
        let e = (Extreme::NONE_MIN, Extreme::NONE_MAX);
        Acc {
            length: [e; 6],
            tension: [e; 6],
            pair: [e; 3],
            tension_points: 0,
        }
    }

    fn note(slot: &mut (Extreme, Extreme), value: f64, index: usize, load: usize) {
        let e = Extreme { value, index, load };
        *slot = (slot.0.min(e), slot.1.max(e));
    }

    /// Add grid point `index` at `p`, under the load forces `forces`.
    fn add(mut self, design: &Design, index: usize, p: &Vec3, forces: &[nalgebra::Vector3<f64>]) -> Self {
        for (i, rho) in cable_lengths(design, p).into_iter().enumerate() {
            Self::note(&mut self.length[i], rho, index, 0);
        }
        let g = PoseGeometry::at(design, p);
        if !g.singular.actuation {
            for (k, f) in forces.iter().enumerate() {
                let tot = statics::pair_tensions(&g.cables.e, g.det_m_sup, f);
                for (j, t) in tot.into_iter().enumerate() {
                    Self::note(&mut self.pair[j], t, index, k);
                }
            }
        }
        if g.singular.any() {
            return self;
        }
        let jac = if design.midpoint() {
            g.jacobian_midpoint()
        } else {
            g.jacobian_general()
        };
        let (Some(jp), Some(jr)) = (jac.j_p, jac.j_r) else {
            return self;
        };
        self.tension_points += 1;
        for (k, f) in forces.iter().enumerate() {
            let tau = statics::tensions(&jp, &jr, &Vector6::new(f.x, f.y, f.z, 0.0, 0.0, 0.0));
            for (i, t) in tau.into_iter().enumerate() {
                Self::note(&mut self.tension[i], t, index, k);
            }
        }
        self
    }

    fn merge(mut self, o: Acc) -> Self {
        let both = |a: &mut (Extreme, Extreme), b: (Extreme, Extreme)| *a = (a.0.min(b.0), a.1.max(b.1));
        for i in 0..6 {
            both(&mut self.length[i], o.length[i]);
            both(&mut self.tension[i], o.tension[i]);
        }
        for j in 0..3 {
            both(&mut self.pair[j], o.pair[j]);
        }
        self.tension_points += o.tension_points;
        self
    }
}

/// The build sheet of `design` over `grid` under the requirement's wrench
/// set (its tension limits play no part: the sheet says what the cables
/// carry, the constraints whether that is allowed).
pub fn build_sheet(design: &Design, grid: &Grid, req: &Requirement) -> BuildSheet {
    let loads = req.wrench.vertex_loads();
    let forces: Vec<_> = loads.iter().map(|(_, f)| *f).collect();
    let acc = (0..grid.len())
        .into_par_iter()
        .fold(Acc::new, |acc, i| acc.add(design, i, &grid.point(i), &forces))
        .reduce(Acc::new, Acc::merge);
    let at = |e: &Extreme| <[f64; 3]>::from(grid.point(e.index));
    let value = |e: &Extreme| e.found().then_some(e.value);
    let where_ = |e: &Extreme| e.found().then(|| at(e));
    let load = |e: &Extreme| e.found().then(|| loads[e.load].0);
    let cables = (0..6)
        .map(|i| {
            let (lo, hi) = acc.length[i];
            let (tlo, thi) = acc.tension[i];
            CableBuild {
                cable: i + 1,
                pair: PAIRS.iter().position(|&(p, q)| p == i || q == i).map_or(0, |k| k + 1),
                exit_point: design.a()[i].into(),
                attachment_point: design.b()[i].into(),
                length_min: lo.value,
                length_min_at: at(&lo),
                length_max: hi.value,
                length_max_at: at(&hi),
                stroke: hi.value - lo.value,
                tension_min: value(&tlo),
                tension_min_at: where_(&tlo),
                tension_min_load: load(&tlo),
                tension_max: value(&thi),
                tension_max_at: where_(&thi),
                tension_max_load: load(&thi),
            }
        })
        .collect();
    let pairs = (0..3)
        .map(|j| {
            let (lo, hi) = acc.pair[j];
            PairBuild {
                pair: j + 1,
                cables: [PAIRS[j].0 + 1, PAIRS[j].1 + 1],
                tension_min: value(&lo),
                tension_min_at: where_(&lo),
                tension_min_load: load(&lo),
                tension_max: value(&hi),
                tension_max_at: where_(&hi),
                tension_max_load: load(&hi),
            }
        })
        .collect();
    BuildSheet {
        points: grid.len(),
        tension_points: acc.tension_points,
        loads: loads.len(),
        cables,
        pairs,
    }
}
