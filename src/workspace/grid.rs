//! Workspace grids: inclusive linspaces per axis, x varying fastest.

use serde::Serialize;

use crate::design::Vec3;
use crate::spec::GridSpec;

/// A box sampled by `n[k]` inclusive, evenly spaced values per axis
/// (`n = 1` means the min value only).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, schemars::JsonSchema)]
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

    /// Value `i` of axis `k`: min + (max - min) i / (n - 1), endpoints exact.
    pub fn value(&self, k: usize, i: usize) -> f64 {
        let n = self.n[k];
        if n == 1 {
            return self.min[k];
        }
        if i + 1 == n {
            return self.max[k];
        }
        self.min[k] + (self.max[k] - self.min[k]) * (i as f64 / (n - 1) as f64)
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
}
