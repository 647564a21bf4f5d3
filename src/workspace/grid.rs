//! Workspace grids: inclusive linspaces per axis, x varying fastest.

use serde::Serialize;

use crate::design::Vec3;
use crate::spec::GridSpec;

/// A box sampled by `n[k]` inclusive, evenly spaced values per axis
/// (`n = 1` means the min value only).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, serde::Deserialize, schemars::JsonSchema)]
pub struct Grid {
    /// lower corner, design unit
    pub min: [f64; 3],
    /// upper corner, design unit
    pub max: [f64; 3],
    /// points per axis
    pub n: [usize; 3],
}

impl From<GridSpec> for Grid {
    fn from(g: GridSpec) -> Self {
        Grid {
            min: g.min.into(),
            max: g.max.into(),
            n: g.n,
        }
    }
}

impl Grid {
    /// Number of grid points.
    pub fn len(&self) -> usize {
        self.n.iter().product()
    }

    /// True when the grid has no points (never, for a validated grid).
    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }

    /// Value `i` of axis `k` ([`linspace`]).
    pub fn value(&self, k: usize, i: usize) -> f64 {
        linspace(self.min[k], self.max[k], self.n[k], i)
    }

    /// All values of axis `k`.
    pub fn axis(&self, k: usize) -> Vec<f64> {
        (0..self.n[k]).map(|i| self.value(k, i)).collect()
    }

    /// Point number `i` (x fastest, then y, then z).
    pub fn point(&self, i: usize) -> Vec3 {
        let [nx, ny, _] = self.n;
        Vec3::new(
            self.value(0, i % nx),
            self.value(1, i / nx % ny),
            self.value(2, i / (nx * ny)),
        )
    }

    /// Trapezoidal-rule weight of value `i` on axis `k`: 1/2 at either end of
    /// an axis with several values (the point's cell is half inside the box),
    /// 1 elsewhere.
    pub fn trapezoid_weight(&self, k: usize, i: usize) -> f64 {
        if self.n[k] > 1 && (i == 0 || i + 1 == self.n[k]) {
            0.5
        } else {
            1.0
        }
    }

    /// Volume one grid point stands for, unit^3: the product of the spacings
    /// (max - min) / (n - 1). None when an axis has a single value (a slice
    /// or a line has no volume).
    pub fn cell_volume(&self) -> Option<f64> {
        (0..3)
            .map(|k| (self.n[k] > 1).then(|| (self.max[k] - self.min[k]) / (self.n[k] - 1) as f64))
            .product()
    }
}

/// Sample `i` of the inclusive linspace of `n` values from `lo` to `hi`:
/// lo + (hi - lo) (i / (n - 1)), with both ends exact (`lo` when n = 1). The
/// one linspace of every grid, map and profile.
#[inline]
pub fn linspace(lo: f64, hi: f64, n: usize, i: usize) -> f64 {
    if n <= 1 {
        lo
    } else if i + 1 == n {
        hi
    } else {
        lo + (hi - lo) * (i as f64 / (n - 1) as f64)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn inclusive_linspaces_and_order() {
        let g = Grid {
            min: [-1.0, 0.0, 2.0],
            max: [1.0, 3.0, 4.0],
            n: [3, 4, 1],
        };
        assert_eq!(g.len(), 12);
        assert_eq!(g.axis(0), vec![-1.0, 0.0, 1.0]);
        assert_eq!(g.axis(1), vec![0.0, 1.0, 2.0, 3.0]);
        assert_eq!(g.axis(2), vec![2.0]);
        assert_eq!(g.point(0), Vec3::new(-1.0, 0.0, 2.0));
        assert_eq!(g.point(4), Vec3::new(0.0, 1.0, 2.0));
        assert_eq!(g.point(11), Vec3::new(1.0, 3.0, 2.0));
        assert_eq!(g.cell_volume(), None);
        let g3 = Grid { n: [3, 4, 5], ..g };
        assert!((g3.cell_volume().unwrap() - 1.0 * 1.0 * 0.5).abs() < 1e-15);
    }

    /// Grids, maps and profiles sample one linspace: a profile's heights
    /// and a map's x / y are the grid's values on the same range, bit for bit.
    #[test]
    fn maps_and_profiles_sample_the_grids_linspace() {
        let d = crate::fixtures::reference_design(Vec3::new(0.013, -0.021, 0.008));
        let (lo, hi, n) = (-1.37, -0.11, 37);
        let g = Grid {
            min: [0.2, -0.3, lo],
            max: [0.7, 0.4, hi],
            n: [29, 31, n],
        };
        let p = crate::workspace::profile::profile(&d, 0.1, 0.0, lo, hi, n);
        let zs: Vec<f64> = p.points.iter().map(|q| q.z).collect();
        assert_eq!(zs, g.axis(2));
        let req = crate::task::Requirement::static_equilibrium(d.mass(), d.gravity());
        let k = crate::kernel::WorkspaceKernel::new(&d, &req);
        let m = crate::workspace::map::slice_map(&d, &k, -0.9, (0.2, 0.7), (-0.3, 0.4), (29, 31));
        assert_eq!((0..29).map(|i| m.coord(0, i)).collect::<Vec<_>>(), g.axis(0));
        assert_eq!((0..31).map(|i| m.coord(1, i)).collect::<Vec<_>>(), g.axis(1));
        assert!((1..n).all(|i| linspace(lo, hi, n, i) > linspace(lo, hi, n, i - 1)));
        assert_eq!((linspace(lo, hi, n, 0), linspace(lo, hi, n, n - 1)), (lo, hi));
        assert_eq!(linspace(lo, hi, 1, 0), lo);
    }
}
