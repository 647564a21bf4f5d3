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
use crate::spec::{CheckedSpec, DesignSpec, SpecError, Unit};

/// A 3-vector of f64: positions, directions, cross products.
pub type Vec3 = Vector3<f64>;

/// Cable index pairs (paper numbering minus one).
pub const PAIRS: [(usize, usize); 3] = [(0, 1), (2, 3), (4, 5)];

/// Why points do not make a design: the spec field at fault (e.g.
/// `exit_points[3]`) and what is wrong, in words.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
#[error("{field}: {message}")]
pub struct DesignError {
    /// the spec field at fault
    pub field: String,
    /// what is wrong with it and what is expected
    pub message: String,
}

impl DesignError {
    /// An error of `field`.
    pub fn new(field: impl Into<String>, message: impl Into<String>) -> Self {
        DesignError {
            field: field.into(),
            message: message.into(),
        }
    }
}

/// A validated, immutable cable-robot design. Its fields are private (read
/// them through the methods of the same name), so that everything derived
/// from the points (A*_k, d_k, the midpoint flag, the scale) stays true to
/// them; a changed design is a new [`Design::new`]:
///
/// ```
/// use cspr::design::{Design, Vec3};
/// let d = cspr::fixtures::reference_design(Vec3::zeros());
/// let mut b = *d.b();
/// b[1] += Vec3::new(0.0, 0.0, 0.01); // breaks the parallelogram of pair (1,2)
/// let err = Design::new("moved", d.unit(), *d.a(), b, d.mass(), d.gravity(), d.tol()).unwrap_err();
/// assert_eq!(err.field, "exit_points[1]");
/// ```
///
/// ```compile_fail
/// let mut d = cspr::fixtures::reference_design(cspr::design::Vec3::zeros());
/// d.b[1].z += 0.01; // private: A*_k, d_k and the scale would go stale
/// ```
#[derive(Debug, Clone)]
pub struct Design {
    /// Name from the spec.
    name: String,
    /// Length unit of every length.
    unit: Unit,
    /// Platform mass, kg.
    mass: f64,
    /// Gravity, m/s^2 along -z.
    gravity: f64,
    /// Exit points a_i, as given.
    a: [Vec3; 6],
    /// Attachment points b_i relative to P, as given.
    b: [Vec3; 6],
    /// A*_k: the pair's common a_i - b_i (mean of the pair's two values, which
    /// agree within the parallelogram tolerance). Section II.
    a_star: [Vec3; 3],
    /// d_k = b_i - b_j for pair k (eq. 5).
    d: [Vec3; 3],
    /// |d_0| |d_1| |d_2|: the bound of |pi_A| (|pi_ij| <= |d_ij|), used to make
    /// pi_A dimensionless.
    d_norm_product: f64,
    /// True when P is the midpoint of every segment B_iB_j (b_j = -b_i), so
    /// the closed forms (15), (17), (18) apply.
    midpoint: bool,
    /// Design size: the largest distance from the exit points' centroid to
    /// an exit point or from P to an attachment point, in the design unit.
    scale: f64,
    /// Largest parallelogram mismatch |(a_j - a_i) - (b_j - b_i)| found, in the
    /// design unit (zero for an exact design).
    parallelogram_mismatch: f64,
    /// Tolerances this design was built and is classified with.
    tol: Tolerances,
}

impl Design {
    /// Name from the spec.
    #[inline]
    pub fn name(&self) -> &str {
        &self.name
    }
    /// Length unit of every length.
    #[inline]
    pub fn unit(&self) -> Unit {
        self.unit
    }
    /// Platform mass, kg.
    #[inline]
    pub fn mass(&self) -> f64 {
        self.mass
    }
    /// Gravity, m/s^2 along -z.
    #[inline]
    pub fn gravity(&self) -> f64 {
        self.gravity
    }
    /// Exit points a_i, as given.
    #[inline]
    pub fn a(&self) -> &[Vec3; 6] {
        &self.a
    }
    /// Attachment points b_i relative to P, as given.
    #[inline]
    pub fn b(&self) -> &[Vec3; 6] {
        &self.b
    }
    /// A*_k = a_i - b_i of pair k (Section II).
    #[inline]
    pub fn a_star(&self) -> &[Vec3; 3] {
        &self.a_star
    }
    /// d_k = b_i - b_j of pair k (eq. 5).
    #[inline]
    pub fn d(&self) -> &[Vec3; 3] {
        &self.d
    }
    /// |d_0| |d_1| |d_2|: the bound of |pi_A| that makes it dimensionless.
    #[inline]
    pub fn d_norm_product(&self) -> f64 {
        self.d_norm_product
    }
    /// P is the midpoint of every segment B_iB_j: closed forms (15), (17), (18).
    #[inline]
    pub fn midpoint(&self) -> bool {
        self.midpoint
    }
    /// Design size in the design unit (see the field).
    #[inline]
    pub fn scale(&self) -> f64 {
        self.scale
    }
    /// Largest parallelogram mismatch found, design unit.
    #[inline]
    pub fn parallelogram_mismatch(&self) -> f64 {
        self.parallelogram_mismatch
    }
    /// Tolerances this design was built and is classified with.
    #[inline]
    pub fn tol(&self) -> Tolerances {
        self.tol
    }

    /// Build a design from a spec with the default tolerances. `origin` names
    /// the spec (a file path) in error messages.
    pub fn from_spec(spec: &DesignSpec, origin: &str) -> Result<Self, SpecError> {
        Self::from_spec_with(spec, origin, Tolerances::default())
    }

    /// Build a design from a spec with the given tolerances.
    ///
    /// A design that is singular at every pose is refused here (with the
    /// reason, see [`Design::singular_everywhere`]): no spec means that. The
    /// optimiser's families build designs with [`Design::new`], which takes
    /// them, so that a search can grade and leave them.
    pub fn from_spec_with(spec: &DesignSpec, origin: &str, tol: Tolerances) -> Result<Self, SpecError> {
        Self::from_checked(&spec.validate(origin)?, origin, tol)
    }

    /// Build a design from a spec checked by [`DesignSpec::validate`] (as
    /// [`Design::from_spec_with`], without checking the spec again).
    pub fn from_checked(spec: &CheckedSpec, origin: &str, tol: Tolerances) -> Result<Self, SpecError> {
        let d = Self::new(
            &spec.name,
            spec.unit,
            spec.exit_points,
            spec.attachment_points,
            spec.mass,
            spec.gravity,
            tol,
        )
        .map_err(|e| SpecError::invalid(origin, e.field, e.message))?;
        match d.singular_everywhere() {
            Some(e) => Err(SpecError::invalid(origin, e.field, e.message)),
            None => Ok(d),
        }
    }

    /// Why the design is singular at every pose, if it is: the three pair
    /// exit points A*_k collinear or coincident (P is always on plane Pi with
    /// them: actuation-singular, eq. 7a), or the three segment lines
    /// A*_k + t d_k concurrent or all parallel (every parallelogram plane
    /// contains P and the common point, so the normals n_k are coplanar:
    /// constraint-singular, eq. 7b; radial segments of a symmetric design
    /// are the usual case). Tolerance: the pose classifier's, relative to the
    /// design size.
    pub fn singular_everywhere(&self) -> Option<DesignError> {
        let s = self.scale;
        let [p0, p1, p2] = self.a_star;
        let area = (p1 - p0).cross(&(p2 - p0)).norm();
        if area <= self.tol.actuation * s * s {
            return Some(DesignError::new(
                "exit_points",
                format!(
                    "the pair exit points A*_k = a_i - b_i ({}, {}, {}) are collinear or coincide, so P is on \
                     their plane Pi at every pose: the design is actuation-singular everywhere (det M_sup = 0); \
                     expected a triangle",
                    fmt_vec(&p0),
                    fmt_vec(&p1),
                    fmt_vec(&p2)
                ),
            ));
        }
        let u = self.d.map(|d| d.normalize());
        let tol = self.tol.constraint.max(1e-12);
        let parallel = |i: usize, j: usize| u[i].cross(&u[j]).norm() <= tol;
        let all_parallel = parallel(0, 1) && parallel(0, 2) && parallel(1, 2);
        // the common point of two non-parallel lines, if they meet
        let meet = || {
            let (i, j) = [(0, 1), (0, 2), (1, 2)].into_iter().find(|&(i, j)| !parallel(i, j))?;
            let (a, b) = (self.a_star[i], self.a_star[j]);
            let (ui, uj) = (u[i], u[j]);
            let w = a - b;
            let (c, d, e) = (ui.dot(&uj), ui.dot(&w), uj.dot(&w));
            let den = 1.0 - c * c;
            let (ti, tj) = ((c * e - d) / den, (e - c * d) / den);
            let (xi, xj) = (a + ti * ui, b + tj * uj);
            ((xi - xj).norm() <= tol * s).then_some(0.5 * (xi + xj))
        };
        let concurrent = !all_parallel
            && meet().is_some_and(|x| {
                (0..3).all(|k| {
                    let r = x - self.a_star[k];
                    (r - r.dot(&u[k]) * u[k]).norm() <= tol * s
                })
            });
        if all_parallel || concurrent {
            let how = if all_parallel {
                "are all parallel"
            } else {
                "meet in one point (radial segments, say)"
            };
            return Some(DesignError::new(
                "attachment_points",
                format!(
                    "the lines of the three segments B_iB_j (through A*_k along b_i - b_j) {how}, so every \
                     parallelogram plane contains P and that point (or direction): the design is \
                     constraint-singular everywhere (pi_A = 0) and the platform can rotate; turn the segments \
                     (tangential to the triangle of the A*_k is best)"
                ),
            ));
        }
        None
    }

    /// Build a design from points, checking the parallelogram condition and
    /// that no pair is degenerate.
    pub fn new(
        name: &str,
        unit: Unit,
        a: [Vec3; 6],
        b: [Vec3; 6],
        mass: f64,
        gravity: f64,
        tol: Tolerances,
    ) -> Result<Self, DesignError> {
        // the spec's own checks (a spec's mass and gravity pass them already)
        crate::spec::check_mass(mass).map_err(|m| DesignError::new("mass", m))?;
        crate::spec::check_gravity(gravity).map_err(|m| DesignError::new("gravity", m))?;
        let centroid = a.iter().sum::<Vec3>() / 6.0;
        let frame = a.iter().map(|ai| (ai - centroid).norm()).fold(0.0, f64::max);
        let platform = b.iter().map(|bi| bi.norm()).fold(0.0, f64::max);
        let scale = frame.max(platform);
        if scale == 0.0 {
            return Err(DesignError::new(
                "exit_points",
                "all exit and attachment points coincide",
            ));
        }
        if scale < MIN_DESIGN_SIZE {
            return Err(DesignError::new(
                "exit_points",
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
                return Err(DesignError::new(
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
                return Err(DesignError::new(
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

    /// A warning when the design's size is implausible for its unit (outside
    /// [`crate::defaults::PLAUSIBLE_EXTENT_M`] across): most likely a unit
    /// mistake, e.g. a robot measured in metres written with `"unit": "mm"`.
    pub fn unit_warning(&self) -> Option<String> {
        let (lo, hi) = crate::defaults::PLAUSIBLE_EXTENT_M;
        let across = 2.0 * self.scale * self.unit.metres();
        (!(lo..=hi).contains(&across)).then(|| {
            format!(
                "design {}: it is {} {} across ({} m): implausible for a cable robot (expected {lo} m to {hi} m); \
                 is \"unit\": \"{}\" right?",
                self.name,
                crate::spec::fmt_num(2.0 * self.scale),
                self.unit,
                crate::spec::fmt_num(across),
                self.unit
            )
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
    pub fn with_reference_point_moved(&self, offset: Vec3) -> Result<Self, DesignError> {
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
        let DesignError { field, message: msg } =
            Design::new("t", Unit::M, a, b, 1.0, 9.81, Tolerances::default()).unwrap_err();
        assert_eq!(field, "exit_points[3]");
        assert!(
            msg.contains("pair (3,4)") && msg.contains("mismatch 1.000e-3 m"),
            "{msg}"
        );
    }

    /// Designs singular at every pose are refused by the spec path (and
    /// really are singular at random poses), not by `Design::new`.
    #[test]
    fn singular_everywhere_designs_are_named() {
        let (a, b) = midpoint_points();
        let d = Design::new("t", Unit::M, a, b, 1.0, 9.81, Tolerances::default()).unwrap();
        assert!(d.singular_everywhere().is_none());
        // radial segments: the three segment lines meet at the centre
        let mut ar = [Vec3::zeros(); 6];
        let mut br = [Vec3::zeros(); 6];
        for k in 0..3 {
            let th = 2.0 * std::f64::consts::PI * k as f64 / 3.0;
            let c = Vec3::new(th.cos(), th.sin(), 0.0);
            br[2 * k] = 0.1 * c;
            br[2 * k + 1] = -0.1 * c;
            ar[2 * k] = c + br[2 * k];
            ar[2 * k + 1] = c + br[2 * k + 1];
        }
        let radial = Design::new("t", Unit::M, ar, br, 1.0, 9.81, Tolerances::default()).unwrap();
        let DesignError { field, message: msg } = radial.singular_everywhere().unwrap();
        assert_eq!(field, "attachment_points");
        assert!(msg.contains("meet in one point"), "{msg}");
        for p in [Vec3::new(0.1, -0.2, -0.7), Vec3::new(-0.3, 0.05, -1.4)] {
            assert!(crate::pose::evaluate(&radial, &p).singular.constraint);
        }
        // all segments parallel
        let mut ap = a;
        let mut bp = b;
        for k in 0..3 {
            let t = Vec3::new(0.0, 0.1, 0.0);
            let centre = 0.5 * (a[2 * k] + a[2 * k + 1]);
            bp[2 * k] = t;
            bp[2 * k + 1] = -t;
            ap[2 * k] = centre + t;
            ap[2 * k + 1] = centre - t;
        }
        let par = Design::new("t", Unit::M, ap, bp, 1.0, 9.81, Tolerances::default()).unwrap();
        assert!(par.singular_everywhere().unwrap().message.contains("all parallel"));
        assert!(
            crate::pose::evaluate(&par, &Vec3::new(0.2, 0.1, -0.8))
                .singular
                .constraint
        );
        // collinear pair exit points
        let mut ac = a;
        for k in 0..3 {
            let shift = Vec3::new(0.0, 0.0, 0.0) - 0.5 * (a[2 * k] + a[2 * k + 1]) + Vec3::new(k as f64, 0.0, 0.0);
            ac[2 * k] = a[2 * k] + shift;
            ac[2 * k + 1] = a[2 * k + 1] + shift;
        }
        let col = Design::new("t", Unit::M, ac, b, 1.0, 9.81, Tolerances::default()).unwrap();
        let DesignError { field, message: msg } = col.singular_everywhere().unwrap();
        assert!(field == "exit_points" && msg.contains("collinear"), "{msg}");
        assert!(
            crate::pose::evaluate(&col, &Vec3::new(0.7, 0.3, -0.8))
                .singular
                .actuation
        );
    }

    #[test]
    fn rejects_degenerate_pair() {
        let (mut a, mut b) = midpoint_points();
        b[5] = b[4];
        a[5] = a[4];
        let DesignError { field, message: msg } =
            Design::new("t", Unit::M, a, b, 1.0, 9.81, Tolerances::default()).unwrap_err();
        assert_eq!(field, "attachment_points[5]");
        assert!(msg.contains("pair (5,6) is degenerate"), "{msg}");
    }
}
