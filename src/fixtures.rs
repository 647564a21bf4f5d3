//! Reference designs, point sets, grids and requirements shared by the
//! benchmarks (`cspr bench`, `benches/`), the tests and the examples: one
//! place for the fixtures, so that a measured figure and a tested property
//! are about the same geometry. The designs have the geometry of the
//! `reference-m` case (exit-point triangle of circumradius 1 m, platform
//! circle 0.1 m).

use crate::defaults::Tolerances;
use crate::design::{Design, Vec3};
use crate::spec::Unit;
use crate::task::{Requirement, TensionLimits};
use crate::workspace::grid::Grid;

/// The requirement the workspace benchmark uses: limits 1..60 N, payload up
/// to 1 kg, accelerations up to (1, 1, 2) m/s^2.
pub fn bench_requirement(design: &Design) -> Requirement {
    let mut r = Requirement::static_equilibrium(design.mass(), design.gravity());
    r.limits = TensionLimits { min: 1.0, max: 60.0 };
    r.wrench.payload = [0.0, 1.0];
    r.wrench.acceleration = [1.0, 1.0, 2.0];
    r.explicit = true;
    r
}

/// The 10^6-point benchmark grid (100 x 100 x 100 over the bench box).
pub fn bench_grid() -> Grid {
    Grid {
        min: [-0.5, -0.5, -1.5],
        max: [0.5, 0.5, -0.2],
        n: [100, 100, 100],
    }
}

/// The reference geometry; `offset` moves P off the segment midpoints
/// (b_i -> b_i - offset), making the design general. Its segments are
/// tangential, so cables 1-4, 2-5 and 3-6 cross at every pose (see
/// [`crate::workspace::interference`]): the numerics of the paper's
/// formulas do not mind, a design check does ([`clear_design`]).
pub fn reference_design(offset: Vec3) -> Design {
    design_with_segments(offset, 0.0)
}

/// The reference geometry with every segment turned 30 deg off tangential
/// (towards the radial direction, as in the published prototype), so that
/// no two cables cross below the exit points; `offset` as in
/// [`reference_design`].
pub fn clear_design(offset: Vec3) -> Design {
    design_with_segments(offset, 30f64.to_radians())
}

fn design_with_segments(offset: Vec3, angle: f64) -> Design {
    let mut a = [Vec3::zeros(); 6];
    let mut b = [Vec3::zeros(); 6];
    for k in 0..3 {
        let th = std::f64::consts::FRAC_PI_2 + 2.0 * std::f64::consts::PI * k as f64 / 3.0;
        let centre = Vec3::new(th.cos(), th.sin(), 0.0);
        let tangential = Vec3::new(-th.sin(), th.cos(), 0.0);
        let radial = Vec3::new(th.cos(), th.sin(), 0.0);
        let segment = (tangential * angle.cos() + radial * angle.sin()) * 0.1;
        b[2 * k] = segment - offset;
        b[2 * k + 1] = -segment - offset;
        a[2 * k] = centre + segment;
        a[2 * k + 1] = centre - segment;
    }
    Design::new("bench", Unit::M, a, b, 1.0, 9.81, Tolerances::default()).expect("built-in design is valid")
}

/// `n` positions on a grid filling the box [-0.5, 0.5]^2 x [-1.5, -0.2] m.
pub fn bench_points(n: usize) -> Vec<Vec3> {
    let side = (n as f64).cbrt().ceil().max(1.0) as usize;
    let at = |i: usize, lo: f64, hi: f64| lo + (hi - lo) * (i as f64 + 0.5) / side as f64;
    (0..n)
        .map(|i| {
            Vec3::new(
                at(i % side, -0.5, 0.5),
                at(i / side % side, -0.5, 0.5),
                at(i / (side * side) % side, -1.5, -0.2),
            )
        })
        .collect()
}
