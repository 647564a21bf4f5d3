//! Parametric families of designs: a parameter vector -> a [`Design`].
//!
//! Like Pinocchio's model builders, a [`Family`] is built once from a
//! validated optimisation spec and never mutated; [`Family::points`] and
//! [`Family::design`] are pure functions of the parameter vector. The vector
//! holds every parameter (fixed and free) in the order of
//! [`FamilySpec::parameters`]; the optimiser only moves the free ones
//! ([`Family::fill`]).

use crate::defaults::Tolerances;
use crate::design::{Design, Vec3};
use crate::spec::optimise::{FamilySpec, OptimiseSpec, ParamSpec};
use crate::spec::{SpecError, Unit};

/// Most parameters a family has (the free family without midpoints: 3 pairs
/// of 9), so parameter vectors fit on the stack.
pub const MAX_PARAMETERS: usize = 27;

/// A parameter of a family: its name (the JSON path inside `family`) and its
/// value or bounds.
#[derive(Debug, Clone, PartialEq)]
pub struct Parameter {
    /// e.g. `platform_radius`, `pairs[1].azimuth`
    pub name: String,
    /// fixed value or bounds and init
    pub spec: ParamSpec,
}

#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Kind {
    Symmetric,
    Free,
}

/// A validated family: the parameters and what every design of it shares.
#[derive(Debug, Clone)]
pub struct Family {
    kind: Kind,
    params: Vec<Parameter>,
    free: Vec<usize>,
    unit: Unit,
    mass: f64,
    gravity: f64,
    tol: Tolerances,
}

impl Family {
    /// The family of a spec (run [`OptimiseSpec::validate`] first).
    pub fn from_spec(spec: &OptimiseSpec) -> Self {
        let params: Vec<Parameter> = spec
            .family
            .parameters()
            .into_iter()
            .map(|(name, spec)| Parameter { name, spec })
            .collect();
        assert!(
            params.len() <= MAX_PARAMETERS,
            "families have at most {MAX_PARAMETERS} parameters"
        );
        let free = (0..params.len()).filter(|&i| params[i].spec.is_free()).collect();
        Family {
            kind: match spec.family {
                FamilySpec::Symmetric(_) => Kind::Symmetric,
                FamilySpec::Free(_) => Kind::Free,
            },
            params,
            free,
            unit: spec.unit,
            mass: spec.mass,
            gravity: spec.gravity_or_default(),
            tol: Tolerances::default(),
        }
    }

    /// Every parameter, in vector order.
    pub fn parameters(&self) -> &[Parameter] {
        &self.params
    }

    /// Positions of the free parameters in the vector.
    pub fn free(&self) -> &[usize] {
        &self.free
    }

    /// The length unit.
    pub fn unit(&self) -> Unit {
        self.unit
    }

    /// The full vector at the spec's init values.
    pub fn initial(&self) -> Vec<f64> {
        self.params.iter().map(|p| p.spec.init()).collect()
    }

    /// Bounds (min, max) of each free parameter, in `free()` order.
    pub fn free_bounds(&self) -> Vec<(f64, f64)> {
        self.free
            .iter()
            .map(|&i| (self.params[i].spec.lowest(), self.params[i].spec.highest()))
            .collect()
    }

    /// Write the free values into a full vector (fixed entries set from the spec).
    pub fn fill(&self, free: &[f64], full: &mut [f64]) {
        debug_assert_eq!(free.len(), self.free.len());
        for (f, p) in full.iter_mut().zip(&self.params) {
            *f = p.spec.init();
        }
        for (&i, &v) in self.free.iter().zip(free) {
            full[i] = v;
        }
    }

    /// Exit points a_i and attachment points b_i of the design at `full`.
    pub fn points(&self, full: &[f64]) -> ([Vec3; 6], [Vec3; 6]) {
        match self.kind {
            Kind::Symmetric => symmetric_points(full),
            Kind::Free => free_points(full),
        }
    }

    /// The design at `full`, named `name` (an empty name allocates nothing).
    /// Errors as [`Design::new`]'s; a validated family does not produce them.
    pub fn design(&self, full: &[f64], name: &str) -> Result<Design, crate::design::DesignError> {
        let (a, b) = self.points(full);
        Design::new(name, self.unit, a, b, self.mass, self.gravity, self.tol)
    }
}

fn deg(v: f64) -> f64 {
    v.to_radians()
}

/// The symmetric family: [R, h, rotation, r, segment angle].
fn symmetric_points(v: &[f64]) -> ([Vec3; 6], [Vec3; 6]) {
    let (radius, height, rotation, r, angle) = (v[0], v[1], v[2], v[3], deg(v[4]));
    let mut a = [Vec3::zeros(); 6];
    let mut b = [Vec3::zeros(); 6];
    for k in 0..3 {
        let th = deg(rotation + 120.0 * k as f64);
        let (s, c) = th.sin_cos();
        let anchor = Vec3::new(radius * c, radius * s, height);
        let t = Vec3::new(-s, c, 0.0);
        let n = Vec3::new(c, s, 0.0);
        let u = angle.cos() * t + angle.sin() * n;
        b[2 * k] = r * u;
        b[2 * k + 1] = -r * u;
        a[2 * k] = anchor + b[2 * k];
        a[2 * k + 1] = anchor + b[2 * k + 1];
    }
    (a, b)
}

/// The free family: per pair [anchor x, y, z, azimuth, elevation, half
/// length] and, for non-midpoint layouts, [offset x, y, z].
fn free_points(v: &[f64]) -> ([Vec3; 6], [Vec3; 6]) {
    let per = v.len() / 3;
    let mut a = [Vec3::zeros(); 6];
    let mut b = [Vec3::zeros(); 6];
    for k in 0..3 {
        let p = &v[k * per..(k + 1) * per];
        let anchor = Vec3::new(p[0], p[1], p[2]);
        let (az, el, half) = (deg(p[3]), deg(p[4]), p[5]);
        let u = Vec3::new(el.cos() * az.cos(), el.cos() * az.sin(), el.sin());
        let mid = if per == 9 {
            Vec3::new(p[6], p[7], p[8])
        } else {
            Vec3::zeros()
        };
        b[2 * k] = mid + half * u;
        b[2 * k + 1] = mid - half * u;
        a[2 * k] = anchor + b[2 * k];
        a[2 * k + 1] = anchor + b[2 * k + 1];
    }
    (a, b)
}

impl Family {
    /// The symmetric family is the same robot every 120 deg of
    /// `frame_rotation` (the same six cables, the pairs renumbered): that
    /// parameter of `params` reduced into one period from its lowest value,
    /// [lo, lo + 120). True when it changed; the free family and the other
    /// parameters are left as they are.
    pub fn one_period(&self, params: &mut [f64]) -> bool {
        if self.kind != Kind::Symmetric {
            return false;
        }
        let Some(i) = self.params.iter().position(|p| p.name == "frame_rotation") else {
            return false;
        };
        let lo = self.params[i].spec.lowest();
        let reduced = lo + (params[i] - lo).rem_euclid(120.0);
        let changed = reduced != params[i];
        params[i] = reduced;
        changed
    }
}

/// Check that a spec's family builds a valid design at its init values
/// (the validated bounds keep every other parameter vector valid too).
pub fn check_initial(family: &Family, origin: &str) -> Result<Design, SpecError> {
    family
        .design(&family.initial(), "")
        .map_err(|e| SpecError::invalid(origin, format!("family (initial design): {}", e.field), e.message))
}

#[cfg(test)]
mod tests {
    use super::*;

    /// One period of the symmetric family's rotation: the design 120 deg
    /// on has the same six exit and attachment points (renumbered), and
    /// the rotation is reduced into [lo, lo + 120).
    #[test]
    fn the_symmetric_family_repeats_every_120_degrees() {
        let f = Family::from_spec(&spec(
            r#"{"kind": "symmetric", "frame_radius": 1200, "frame_rotation": {"min": 30, "max": 360, "init": 90},
                "platform_radius": 80, "segment_angle": 20}"#,
        ));
        let i = f.parameters().iter().position(|p| p.name == "frame_rotation").unwrap();
        let set = |x: &[f64]| {
            let (a, b) = f.points(x);
            let mut v: Vec<[i64; 6]> = (0..6)
                .map(|k| {
                    let r = |t: f64| (t * 1e6).round() as i64;
                    [r(a[k].x), r(a[k].y), r(a[k].z), r(b[k].x), r(b[k].y), r(b[k].z)]
                })
                .collect();
            v.sort();
            v
        };
        for (given, reduced) in [
            (90.0, 90.0),
            (215.0, 95.0),
            (350.0, 110.0),
            (149.5, 149.5),
            (150.0, 30.0),
        ] {
            let mut x = f.initial();
            x[i] = given;
            let before = set(&x);
            assert_eq!(f.one_period(&mut x), given != reduced, "{given}");
            assert!((x[i] - reduced).abs() < 1e-9, "{given} -> {}", x[i]);
            assert_eq!(set(&x), before, "{given}: another layout");
        }
        // the free family is left alone
        let pair = |x: f64| {
            format!(
                r#"{{"anchor": [{x}, 1000, 0], "azimuth": {{"min": 0, "max": 90, "init": 10}}, "half_length": 50}}"#
            )
        };
        let free = Family::from_spec(&spec(&format!(
            r#"{{"kind": "free", "pairs": [{}, {}, {}]}}"#,
            pair(0.0),
            pair(-900.0),
            pair(900.0)
        )));
        let mut x = free.initial();
        assert!(!free.one_period(&mut x));
    }
    use crate::spec::optimise::OptimiseSpec;

    fn spec(family: &str) -> OptimiseSpec {
        let text = format!(
            r#"{{"name": "t", "unit": "mm", "mass": 1.0, "family": {family},
                "workspace": {{"box": {{"min": [-1, -1, -2], "max": [1, 1, -1]}}, "points_per_axis": [2, 2, 2]}}}}"#
        );
        let s = OptimiseSpec::from_json(&text, "t.json").unwrap();
        s.validate("t.json").unwrap();
        s
    }

    /// The symmetric family as the issue defines it: A*_k on the circle at
    /// theta_k = rotation + 120 k, b = +-r u_k with u_k = cos(s) t_k + sin(s) n_k,
    /// a_i = A*_k + b_i; an exact midpoint design with |b_i| = r.
    #[test]
    fn symmetric_family_geometry() {
        let f = Family::from_spec(&spec(
            r#"{"kind": "symmetric", "frame_radius": 1200, "frame_height": 50, "frame_rotation": 90,
                "platform_radius": {"min": 40, "max": 150, "init": 80}, "segment_angle": 30}"#,
        ));
        assert_eq!(f.free(), &[3]);
        let v = f.initial();
        let d = f.design(&v, "x").unwrap();
        assert!(d.midpoint && d.parallelogram_mismatch < 1e-12);
        for k in 0..3 {
            let th = (90.0 + 120.0 * k as f64).to_radians();
            let anchor = Vec3::new(1200.0 * th.cos(), 1200.0 * th.sin(), 50.0);
            assert!((d.a_star[k] - anchor).norm() < 1e-9);
            let u = d.b[2 * k] / 80.0;
            // 30 deg from the tangent towards the outward radial direction
            let t = Vec3::new(-th.sin(), th.cos(), 0.0);
            let n = Vec3::new(th.cos(), th.sin(), 0.0);
            assert!((u.dot(&t) - 30f64.to_radians().cos()).abs() < 1e-12);
            assert!((u.dot(&n) - 30f64.to_radians().sin()).abs() < 1e-12);
            assert!((d.b[2 * k + 1] + d.b[2 * k]).norm() < 1e-12);
            assert!((d.a[2 * k] - d.a_star[k] - d.b[2 * k]).norm() < 1e-9);
        }
        let mut full = vec![0.0; 5];
        f.fill(&[120.0], &mut full);
        assert_eq!(full, vec![1200.0, 50.0, 90.0, 120.0, 30.0]);
    }

    /// The free family reproduces the symmetric one with anchors on the
    /// circle and azimuth = theta_k + 90 deg - segment angle.
    #[test]
    fn free_family_reproduces_the_symmetric_one() {
        let sym = Family::from_spec(&spec(
            r#"{"kind": "symmetric", "frame_radius": 1000, "frame_rotation": 10,
                "platform_radius": {"min": 40, "max": 150, "init": 70}, "segment_angle": 25}"#,
        ));
        let pairs: Vec<String> = (0..3)
            .map(|k| {
                let th = 10.0 + 120.0 * k as f64;
                let (s, c) = th.to_radians().sin_cos();
                format!(
                    r#"{{"anchor": [{}, {}, 0], "azimuth": {}, "half_length": {{"min": 10, "max": 100, "init": 70}}}}"#,
                    1000.0 * c,
                    1000.0 * s,
                    th + 90.0 - 25.0 - if th + 65.0 > 360.0 { 360.0 } else { 0.0 }
                )
            })
            .collect();
        let free = Family::from_spec(&spec(&format!(r#"{{"kind": "free", "pairs": [{}]}}"#, pairs.join(","))));
        assert_eq!(free.parameters().len(), 18);
        let (a1, b1) = sym.points(&sym.initial());
        let (a2, b2) = free.points(&free.initial());
        for i in 0..6 {
            assert!((a1[i] - a2[i]).norm() < 1e-9 && (b1[i] - b2[i]).norm() < 1e-12, "{i}");
        }
        assert!(free.design(&free.initial(), "").unwrap().midpoint);
    }

    #[test]
    fn non_midpoint_free_family_moves_the_segments() {
        let pair = |x: f64| {
            format!(
                r#"{{"anchor": [{x}, 500, 0], "azimuth": 90, "elevation": 10, "half_length": 60,
                     "offset": [{{"min": -20, "max": 20, "init": 5}}, 0, -3]}}"#
            )
        };
        let f = Family::from_spec(&spec(&format!(
            r#"{{"kind": "free", "midpoint": false, "pairs": [{}, {}, {}]}}"#,
            pair(800.0),
            pair(-700.0),
            pair(0.0)
        )));
        assert_eq!(f.parameters().len(), 27);
        assert_eq!(f.parameters()[6].name, "pairs[0].offset[0]");
        let (_, b) = f.points(&f.initial());
        let mid = 0.5 * (b[0] + b[1]);
        assert!((mid - Vec3::new(5.0, 0.0, -3.0)).norm() < 1e-12);
        assert!(((b[0] - b[1]).norm() - 120.0).abs() < 1e-9);
        assert!(((b[0] - b[1]).z - 120.0 * 10f64.to_radians().sin()).abs() < 1e-9);
    }
}
