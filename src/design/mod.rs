//! The immutable robot model: built once from a spec, read by every algorithm.
//!
//! Like Pinocchio's `Model`, a [`Design`] holds the geometry and whatever every
//! pose reuses (the pair exit points A*_k = a_i - b_i, the segment vectors
//! d_k = b_i - b_j, the midpoint flag, the scale that makes singularity
//! thresholds dimensionless); per-pose results live in [`crate::pose`].
//!
//! Indices: cables 0..5 in code are cables 1..6 of the paper; pair k (0..3)
//! holds cables 2k and 2k+1, i.e. the paper's (1,2), (3,4), (5,6).

use nalgebra::Vector3;

pub mod family;

use crate::defaults::{Tolerances, MIN_DESIGN_SIZE};
use crate::spec::{DesignSpec, SpecError, Unit};

/// A 3-vector of f64: positions, directions, cross products.
pub type Vec3 = Vector3<f64>;

/// Cable index pairs (paper numbering minus one).
pub const PAIRS: [(usize, usize); 3] = [(0, 1), (2, 3), (4, 5)];

/// A validated, immutable cable-robot design.
#[derive(Debug, Clone)]
pub struct Design {
    /// Name from the spec.
    pub name: String,
    /// Length unit of every length.
    pub unit: Unit,
    /// Platform mass, kg.
    pub mass: f64,
    /// Gravity, m/s^2 along -z.
    pub gravity: f64,
    /// Exit points a_i, as given.
    pub a: [Vec3; 6],
    /// Attachment points b_i relative to P, as given.
    pub b: [Vec3; 6],
    /// A*_k: the pair's common a_i - b_i (mean of the pair's two values, which
    /// agree within the parallelogram tolerance). Section II.
    pub a_star: [Vec3; 3],
    /// d_k = b_i - b_j for pair k (eq. 5).
    pub d: [Vec3; 3],
    /// |d_0| |d_1| |d_2|: the bound of |pi_A| (|pi_ij| <= |d_ij|), used to make
    /// pi_A dimensionless.
    pub d_norm_product: f64,
    /// True when P is the midpoint of every segment B_iB_j (b_j = -b_i), so
    /// the closed forms (15), (17), (18) apply.
    pub midpoint: bool,
    /// Design size: the largest distance from the exit points' centroid to
    /// an exit point or from P to an attachment point, in the design unit.
    pub scale: f64,
    /// Largest parallelogram mismatch |(a_j - a_i) - (b_j - b_i)| found, in the
    /// design unit (zero for an exact design).
    pub parallelogram_mismatch: f64,
    /// Tolerances this design was built and is classified with.
    pub tol: Tolerances,
}

impl Design {
    /// Build a design from a spec with the default tolerances. `origin` names
    /// the spec (a file path) in error messages.
    pub fn from_spec(spec: &DesignSpec, origin: &str) -> Result<Self, SpecError> {
        Self::from_spec_with(spec, origin, Tolerances::default())
    }

    /// Build a design from a spec with the given tolerances.
    pub fn from_spec_with(spec: &DesignSpec, origin: &str, tol: Tolerances) -> Result<Self, SpecError> {
        let (a, b) = spec.validate(origin)?;
        Self::new(&spec.name, spec.unit, a, b, spec.mass, spec.gravity_or_default(), tol)
            .map_err(|(field, message)| SpecError::invalid(origin, field, message))
    }

    /// Build a design from points, checking the parallelogram condition and
    /// that no pair is degenerate. Errors are `(field, message)`.
    pub fn new(
        name: &str,
        unit: Unit,
        a: [Vec3; 6],
        b: [Vec3; 6],
        mass: f64,
        gravity: f64,
        tol: Tolerances,
    ) -> Result<Self, (String, String)> {
        if !(mass.is_finite() && mass > 0.0) {
            return Err(("mass".into(), format!("{mass} kg: expected a finite number > 0")));
        }
        if !(gravity.is_finite() && gravity > 0.0) {
            return Err((
                "gravity".into(),
                format!("{gravity} m/s^2: expected a finite number > 0"),
            ));
        }
        let centroid = a.iter().sum::<Vec3>() / 6.0;
        let frame = a.iter().map(|ai| (ai - centroid).norm()).fold(0.0, f64::max);
        let platform = b.iter().map(|bi| bi.norm()).fold(0.0, f64::max);
        let scale = frame.max(platform);
        if scale == 0.0 {
            return Err(("exit_points".into(), "all exit and attachment points coincide".into()));
        }
        if scale < MIN_DESIGN_SIZE {
            return Err((
                "exit_points".into(),
                format!(
                    "the design is {scale:.3e} {} across (exit points around their centroid, attachment points \
                     around P); expected at least {MIN_DESIGN_SIZE:e} {}: check the unit",
                    unit.symbol(),
                    unit.symbol()
                ),
            ));
        }
        let u = unit.symbol();
        let mut a_star = [Vec3::zeros(); 3];
        let mut d = [Vec3::zeros(); 3];
        let mut mismatch: f64 = 0.0;
        for (k, &(i, j)) in PAIRS.iter().enumerate() {
            let (pi, pj) = (i + 1, j + 1);
            let da = a[j] - a[i];
            let db = b[j] - b[i];
            let err = (da - db).norm();
            if err > tol.parallelogram * scale {
                return Err((
                    format!("exit_points[{j}]"),
                    format!(
                        "pair ({pi},{pj}) is not a parallelogram: a_{pj} - a_{pi} = {} but b_{pj} - b_{pi} = {} \
                         (mismatch {err:.3e} {u}, tolerance {:.3e} {u}); expected a_{pj} - a_{pi} = b_{pj} - b_{pi}",
                        fmt_vec(&da),
                        fmt_vec(&db),
                        tol.parallelogram * scale
                    ),
                ));
            }
            if db.norm() <= tol.degenerate_pair * scale {
                return Err((
                    format!("attachment_points[{j}]"),
                    format!(
                        "pair ({pi},{pj}) is degenerate: b_{pi} = {} and b_{pj} = {} coincide, so its two cables \
                         coincide and cannot stop rotation; expected distinct attachment points",
                        fmt_vec(&b[i]),
                        fmt_vec(&b[j])
                    ),
                ));
            }
            mismatch = mismatch.max(err);
            a_star[k] = 0.5 * ((a[i] - b[i]) + (a[j] - b[j]));
            d[k] = -db;
        }
        let midpoint = PAIRS.iter().all(|&(i, j)| (b[i] + b[j]).norm() <= tol.midpoint * scale);
        Ok(Design {
            name: name.to_string(),
            unit,
            mass,
            gravity,
            a,
            b,
            a_star,
            d,
            d_norm_product: d[0].norm() * d[1].norm() * d[2].norm(),
            midpoint,
            scale,
            parallelogram_mismatch: mismatch,
            tol,
        })
    }

    /// Cables shorter than this (design unit) count as zero-length: their
    /// direction is rounding noise, so the pose is reported singular.
    pub fn zero_length(&self) -> f64 {
        self.tol.zero_length * self.scale
    }

    /// The weight the cables must carry, m g in N (W_e = [0, 0, m g, 0, 0, 0]).
    pub fn weight(&self) -> f64 {
        self.mass * self.gravity
    }

    /// The same design with P moved by `offset` in the platform frame
    /// (b_i -> b_i - offset, a_i unchanged). Used to check that J_r does not
    /// depend on the choice of P.
    pub fn with_reference_point_moved(&self, offset: Vec3) -> Result<Self, (String, String)> {
        let b = self.b.map(|bi| bi - offset);
        Design::new(&self.name, self.unit, self.a, b, self.mass, self.gravity, self.tol)
    }
}

/// `[x, y, z]` with enough digits to compare by eye.
pub fn fmt_vec(v: &Vec3) -> String {
    format!("[{:.6}, {:.6}, {:.6}]", v.x, v.y, v.z)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn midpoint_points() -> ([Vec3; 6], [Vec3; 6]) {
        let mut a = [Vec3::zeros(); 6];
        let mut b = [Vec3::zeros(); 6];
        for k in 0..3 {
            let th = 2.0 * std::f64::consts::PI * k as f64 / 3.0;
            let c = Vec3::new(th.cos(), th.sin(), 0.0);
            let t = Vec3::new(-th.sin(), th.cos(), 0.0) * 0.1;
            b[2 * k] = t;
            b[2 * k + 1] = -t;
            a[2 * k] = c + t;
            a[2 * k + 1] = c - t;
        }
        (a, b)
    }

    #[test]
    fn builds_and_detects_midpoint() {
        let (a, b) = midpoint_points();
        let d = Design::new("t", Unit::M, a, b, 1.0, 9.81, Tolerances::default()).unwrap();
        assert!(d.midpoint);
        assert!(d.parallelogram_mismatch < 1e-15);
        let moved = d.with_reference_point_moved(Vec3::new(0.01, 0.0, 0.0)).unwrap();
        assert!(!moved.midpoint);
    }

    #[test]
    fn rejects_broken_parallelogram_naming_the_pair() {
        let (mut a, b) = midpoint_points();
        a[3].x += 1e-3;
        let (field, msg) = Design::new("t", Unit::M, a, b, 1.0, 9.81, Tolerances::default()).unwrap_err();
        assert_eq!(field, "exit_points[3]");
        assert!(
            msg.contains("pair (3,4)") && msg.contains("mismatch 1.000e-3 m"),
            "{msg}"
        );
    }

    #[test]
    fn rejects_degenerate_pair() {
        let (mut a, mut b) = midpoint_points();
        b[5] = b[4];
        a[5] = a[4];
        let (field, msg) = Design::new("t", Unit::M, a, b, 1.0, 9.81, Tolerances::default()).unwrap_err();
        assert_eq!(field, "attachment_points[5]");
        assert!(msg.contains("pair (5,6) is degenerate"), "{msg}");
    }
}
