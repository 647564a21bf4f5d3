//! Index maps on a horizontal slice (the paper's Figs. 2 and 4), with the
//! fields whose zero levels are the static-workspace boundary, the plane Pi
//! (det M_sup = 0) and the quadric Sigma (pi_A = 0).

use rayon::prelude::*;

use crate::design::{Design, Vec3};
use crate::kernel::WorkspaceKernel;
use crate::pose::PoseGeometry;

/// Values on an nx x ny grid over [x0, x1] x [y0, y1] at height z, row-major
/// (index iy * nx + ix). Infinite indices are +inf, undefined margins NaN.
#[derive(Debug, Clone, PartialEq)]
pub struct SliceMap {
    /// x range, design unit
    pub x: (f64, f64),
    /// y range, design unit
    pub y: (f64, f64),
    /// samples along x and y
    pub nx: usize,
    /// samples along y
    pub ny: usize,
    /// height, design unit
    pub z: f64,
    /// sigma_p
    pub sigma_p: Vec<f64>,
    /// sigma_r, rad per unit
    pub sigma_r: Vec<f64>,
    /// gravity-only minimum tension, N (NaN where singular)
    pub min_tension: Vec<f64>,
    /// the requirement's margin, N (NaN where singular)
    pub margin: Vec<f64>,
    /// det(M_sup): changes sign across Pi
    pub det_m_sup: Vec<f64>,
    /// pi_A: changes sign across Sigma
    pub pi_a: Vec<f64>,
    /// the smallest distance between the axes of two of the six cables,
    /// design unit (the kernel's, [`WorkspaceKernel::with_interference`])
    pub cable_distance: Vec<f64>,
    /// the cable pairs that cross somewhere on the slice (exact), with
    /// where
    pub crossings: Vec<SliceCrossing>,
}

/// Where two cables cross on a slice.
#[derive(Debug, Clone, PartialEq)]
pub struct SliceCrossing {
    /// the pair, 0-based
    pub cables: (usize, usize),
    /// at every position of the slice (a degenerate pair)
    pub everywhere: bool,
    /// the crossing locus, exactly: segments (a point is a segment of
    /// length 0) as ((x0, y0), (x1, y1)), design unit
    pub segments: Vec<[[f64; 2]; 2]>,
    /// per cell (as the index maps), the signed distance from the pair's
    /// crossing plane where its foot is a crossing, else NaN: the locus is
    /// its zero level (for drawing)
    pub field: Vec<f64>,
}

impl SliceMap {
    /// Sample value i of axis (0: x, 1: y), inclusive linspace.
    pub fn coord(&self, axis: usize, i: usize) -> f64 {
        let ((lo, hi), n) = if axis == 0 {
            (self.x, self.nx)
        } else {
            (self.y, self.ny)
        };
        crate::workspace::grid::linspace(lo, hi, n, i)
    }

    /// Points in the static equilibrium workspace (the rule of
    /// [`PointResult::in_sew`](crate::kernel::PointResult::in_sew) on the stored minimum tensions).
    pub fn in_sew(&self) -> Vec<bool> {
        self.min_tension.iter().map(|&m| m > 0.0).collect()
    }

    /// Wrench-feasible points (the rule of [`PointResult::wrench_feasible`](crate::kernel::PointResult::wrench_feasible)
    /// on the stored margins).
    pub fn wrench_feasible(&self) -> Vec<bool> {
        self.margin.iter().map(|&m| m >= 0.0).collect()
    }
}

/// Evaluate a slice with the workspace kernel (indices, margins) and the
/// reference path's singularity measures.
pub fn slice_map(
    design: &Design,
    kernel: &WorkspaceKernel,
    z: f64,
    x: (f64, f64),
    y: (f64, f64),
    n: (usize, usize),
) -> SliceMap {
    let mut m = SliceMap {
        x,
        y,
        nx: n.0,
        ny: n.1,
        z,
        sigma_p: Vec::new(),
        sigma_r: Vec::new(),
        min_tension: Vec::new(),
        margin: Vec::new(),
        det_m_sup: Vec::new(),
        pi_a: Vec::new(),
        cable_distance: Vec::new(),
        crossings: Vec::new(),
    };
    let kernel = kernel.with_interference();
    let cells: Vec<[f64; 7]> = (0..n.0 * n.1)
        .into_par_iter()
        .map(|i| {
            let (px, py) = (m.coord(0, i % n.0), m.coord(1, i / n.0));
            let r = kernel.eval(px, py, z);
            let g = PoseGeometry::at(design, &Vec3::new(px, py, z));
            let regular = !r.singular.any();
            [
                r.sigma_p,
                r.sigma_r,
                if regular { r.min_tension } else { f64::NAN },
                if regular { r.margin } else { f64::NAN },
                g.det_m_sup,
                g.pi_a,
                r.cable_distance,
            ]
        })
        .collect();
    for c in &cells {
        m.sigma_p.push(c[0]);
        m.sigma_r.push(c[1]);
        m.min_tension.push(c[2]);
        m.margin.push(c[3]);
        m.det_m_sup.push(c[4]);
        m.pi_a.push(c[5]);
        m.cable_distance.push(c[6]);
    }
    m.crossings = slice_crossings(design, &m);
    m
}

/// The crossings of every pair on the slice of `m`.
fn slice_crossings(design: &Design, m: &SliceMap) -> Vec<SliceCrossing> {
    use crate::workspace::interference::{crossing_offset, pair_crossing, Crossing, Region};
    let slice = Region::rectangle([m.x.0, m.x.1], [m.y.0, m.y.1], m.z);
    crate::pose::interference::CABLE_PAIRS
        .iter()
        .filter_map(|&(i, j)| {
            let (everywhere, segments) = match pair_crossing(design, i, j, &slice) {
                Crossing::Nowhere => return None,
                Crossing::Everywhere => (true, Vec::new()),
                Crossing::At(pieces) => (
                    false,
                    pieces
                        .iter()
                        .map(|piece| {
                            let (a, b) = (piece[0], piece[piece.len() - 1]);
                            [[a.x, a.y], [b.x, b.y]]
                        })
                        .collect(),
                ),
            };
            let field = (0..m.nx * m.ny)
                .into_par_iter()
                .map(|k| {
                    let p = Vec3::new(m.coord(0, k % m.nx), m.coord(1, k / m.nx), m.z);
                    crossing_offset(design, i, j, &p).unwrap_or(f64::NAN)
                })
                .collect();
            Some(SliceCrossing {
                cables: (i, j),
                everywhere,
                segments,
                field,
            })
        })
        .collect()
}
