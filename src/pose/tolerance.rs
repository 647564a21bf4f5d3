//! Manufacturing tolerances (issue 8): a robot as built has its exit points
//! a_i and attachment points b_i off their nominal places by da_i and db_i,
//! every coordinate by at most E. Its pairs are then no exact
//! parallelograms, and with the nominal cable lengths rho_i = |a_i - p - b_i|
//! of the translational pose p the platform sits at p' and turns by R'. This
//! module finds p' and R' by the nonlinear direct kinematics
//! ([`direct::solve_geometry`] on the perturbed points, started at p) and
//! compares them with the first-order model.
//!
//! First order: rho_i(p + dp, exp(dw)) of the built robot is rho_i + g_i -
//! e_i.dp - (b_i x e_i).dw with g_i = e_i.(da_i - db_i); the lengths are
//! kept, so M^T [dp; dw] = g and [dp; dw] = J g, J = M^-T (the same J as
//! [`crate::pose::errors`]' dx = -J d rho: a placement error acts as the
//! length error d rho_i = -g_i). Each g_i ranges over |g_i| <= 2 E |e_i|_1,
//! independently of the others, so the first-order worst errors are
//! 2 E |J_p W|_(inf,2) and 2 E |J_r W|_(inf,2) with W = diag(|e_i|_1),
//! attained at a sign vector s by da_i = E s_i sign(e_i) (componentwise),
//! db_i = -da_i: the 64 "vertex" placements, solved nonlinearly here beside
//! N seeded uniform random placements of all 36 coordinates.
//!
//! Typical errors are reported as the mean and the root mean square (RMS) of
//! the converged samples. A solve that does not converge is counted and left
//! out, never taken as a pose. No allocation per solve; [`tolerance_batch`]
//! runs many poses in parallel (rayon), each with a seed derived from its
//! index ([`point_seed`]), so results do not depend on the thread count.

use nalgebra::{Matrix3x6, Vector6};
use rand::{Rng, SeedableRng};
use rand_xoshiro::Xoshiro256PlusPlus;
use rayon::prelude::*;

use crate::design::{Design, Vec3};
use crate::norms::norm_inf2;
use crate::pose::direct::{self, CableGeometry, DkOptions};
use crate::pose::Singularity;

/// What a tolerance analysis is asked for.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ToleranceOptions {
    /// E: the bound of every coordinate error of every a_i and b_i, design
    /// unit (> 0)
    pub placement: f64,
    /// uniform random placements besides the 64 vertices
    pub samples: usize,
    /// seed of the random placements (of the pose itself in
    /// [`analyse_tolerance`], of the batch in [`tolerance_batch`])
    pub seed: u64,
    /// the direct-kinematics solver's settings
    pub dk: DkOptions,
}

impl ToleranceOptions {
    /// E with the given samples and seed, the default solver.
    pub fn new(placement: f64, samples: usize, seed: u64) -> Self {
        ToleranceOptions {
            placement,
            samples,
            seed,
            dk: DkOptions::default(),
        }
    }
}

/// One set of placement errors: da_i of the exit points, db_i of the
/// attachment points (platform frame), design unit.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize, serde::Deserialize, schemars::JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct Placement {
    /// da_1..da_6
    pub a: [[f64; 3]; 6],
    /// db_1..db_6
    pub b: [[f64; 3]; 6],
}

impl Placement {
    /// No error.
    pub const ZERO: Placement = Placement {
        a: [[0.0; 3]; 6],
        b: [[0.0; 3]; 6],
    };

    /// From the twelve error vectors.
    pub fn new(da: &[Vec3; 6], db: &[Vec3; 6]) -> Self {
        Placement {
            a: da.map(Into::into),
            b: db.map(Into::into),
        }
    }

    /// The robot built with these errors: a_i + da_i, b_i + db_i.
    pub fn applied_to(&self, g: &CableGeometry) -> CableGeometry {
        CableGeometry {
            a: std::array::from_fn(|i| g.a[i] + Vec3::from(self.a[i])),
            b: std::array::from_fn(|i| g.b[i] + Vec3::from(self.b[i])),
            scale: g.scale,
        }
    }

    /// The largest |coordinate error|.
    pub fn max_abs(&self) -> f64 {
        self.a.iter().chain(&self.b).flatten().fold(0.0, |m, v| m.max(v.abs()))
    }

    /// The vertex placement of sign vector `s` for bound `e`: da_i = e s_i
    /// sign(e_i) componentwise (sign(0) = +1), db_i = -da_i, so that
    /// g_i = 2 e s_i |e_i|_1.
    pub fn vertex(dirs: &[Vec3; 6], s: &[f64; 6], e: f64) -> Self {
        let da: [Vec3; 6] = std::array::from_fn(|i| dirs[i].map(|c| if c < 0.0 { -e } else { e }) * s[i]);
        Placement::new(&da, &da.map(|v| -v))
    }
}

/// The first-order model of placement errors at a pose.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize, serde::Deserialize, schemars::JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct FirstOrder {
    /// 2 |J_p W|_(inf,2), W = diag(|e_i|_1): the worst position error per
    /// unit of E (dimensionless)
    pub position_sensitivity: f64,
    /// 2 |J_r W|_(inf,2): the worst rotation per unit of E (rad per unit)
    pub rotation_sensitivity: f64,
    /// position_sensitivity E: the first-order worst position error, design unit
    pub position: f64,
    /// rotation_sensitivity E: the first-order worst rotation angle, rad
    pub rotation: f64,
    /// the sign vector s of the worst position error (s_1 = +1)
    pub worst_position_signs: [f64; 6],
    /// the sign vector s of the worst rotation (s_1 = +1)
    pub worst_rotation_signs: [f64; 6],
}

/// The nonlinear errors of a set of placements.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize, serde::Deserialize, schemars::JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct ToleranceStats {
    /// placements solved
    pub samples: usize,
    /// of which the direct kinematics did not converge (left out of
    /// everything below, which is null when none converged)
    pub unconverged: usize,
    /// max |p' - p|, design unit
    pub max_position_error: Option<f64>,
    /// mean |p' - p|
    pub mean_position_error: Option<f64>,
    /// root mean square of |p' - p|
    pub rms_position_error: Option<f64>,
    /// max rotation angle |log R'|, rad
    pub max_rotation_error: Option<f64>,
    /// mean rotation angle
    pub mean_rotation_error: Option<f64>,
    /// root mean square of the rotation angle
    pub rms_rotation_error: Option<f64>,
    /// max_position_error over the first-order worst position error
    /// (null when that is 0)
    pub max_position_ratio: Option<f64>,
    /// max_rotation_error over the first-order worst rotation
    pub max_rotation_ratio: Option<f64>,
    /// max |dp - J_p g|: the first-order model's error, design unit
    pub position_linearisation_error: Option<f64>,
    /// max |dphi - J_r g|, rad
    pub rotation_linearisation_error: Option<f64>,
    /// the placement of the largest position error
    pub worst_position_placement: Option<Placement>,
    /// the placement of the largest rotation
    pub worst_rotation_placement: Option<Placement>,
}

/// The tolerance analysis of one pose.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ToleranceAnalysis {
    /// the first-order model
    pub first_order: FirstOrder,
    /// the 64 vertex placements (worst to first order)
    pub vertex: ToleranceStats,
    /// the uniform random placements (None for 0 samples)
    pub random: Option<ToleranceStats>,
}

impl ToleranceAnalysis {
    /// The worst position error found, vertices and samples together (None
    /// when no solve converged).
    pub fn worst_position_error(&self) -> Option<f64> {
        max_opt(
            self.vertex.max_position_error,
            self.random.and_then(|r| r.max_position_error),
        )
    }

    /// The worst rotation angle found, vertices and samples together.
    pub fn worst_rotation_error(&self) -> Option<f64> {
        max_opt(
            self.vertex.max_rotation_error,
            self.random.and_then(|r| r.max_rotation_error),
        )
    }

    /// Solves, and how many of them did not converge.
    pub fn solves(&self) -> (usize, usize) {
        let r = self.random.map_or((0, 0), |r| (r.samples, r.unconverged));
        (self.vertex.samples + r.0, self.vertex.unconverged + r.1)
    }
}

fn max_opt(a: Option<f64>, b: Option<f64>) -> Option<f64> {
    match (a, b) {
        (Some(a), Some(b)) => Some(a.max(b)),
        (a, b) => a.or(b),
    }
}

/// Why a pose has no tolerance analysis.
#[derive(Debug, Clone, Copy, PartialEq, Eq, thiserror::Error)]
pub enum ToleranceError {
    /// the nominal pose is singular: J, and so the first-order model, is
    /// infinite there, and the built robot's pose is not determined
    #[error(
        "the pose is {}-singular: the first-order sensitivity to placement errors is infinite there",
        match .0 { Singularity::Actuation => "actuation", Singularity::Constraint => "constraint" }
    )]
    Singular(Singularity),
}

/// The nominal pose's data the analysis needs: J_p, J_r, the cable
/// directions e_i, the nominal lengths.
#[derive(Debug, Clone, Copy)]
struct Nominal {
    jp: Matrix3x6<f64>,
    jr: Matrix3x6<f64>,
    e: [Vec3; 6],
    rho: [f64; 6],
}

impl Nominal {
    fn at(design: &Design, p: &Vec3) -> Result<Self, ToleranceError> {
        let r = crate::pose::evaluate(design, p);
        if let Some(kind) = r.singularity() {
            return Err(ToleranceError::Singular(kind));
        }
        let (Some(jp), Some(jr)) = (r.jacobian.j_p, r.jacobian.j_r) else {
            // a block is infinite only at a flagged singularity
            return Err(ToleranceError::Singular(Singularity::Actuation));
        };
        let (a, b) = (design.a(), design.b());
        let e = std::array::from_fn(|i| (a[i] - p - b[i]).normalize());
        Ok(Nominal {
            jp,
            jr,
            e,
            rho: r.lengths,
        })
    }

    /// 2 J_x W.
    fn weighted(&self, j: &Matrix3x6<f64>) -> Matrix3x6<f64> {
        let w = Vector6::from_fn(|i, _| 2.0 * self.e[i].abs().sum());
        Matrix3x6::from_fn(|r, c| j[(r, c)] * w[c])
    }

    fn first_order(&self, e: f64) -> FirstOrder {
        let (p, r) = (norm_inf2(&self.weighted(&self.jp)), norm_inf2(&self.weighted(&self.jr)));
        FirstOrder {
            position_sensitivity: p.value,
            rotation_sensitivity: r.value,
            position: p.value * e,
            rotation: r.value * e,
            worst_position_signs: p.maximiser,
            worst_rotation_signs: r.maximiser,
        }
    }

    /// g_i = e_i.(da_i - db_i).
    fn g(&self, pl: &Placement) -> Vector6<f64> {
        Vector6::from_fn(|i, _| self.e[i].dot(&(Vec3::from(pl.a[i]) - Vec3::from(pl.b[i]))))
    }

    /// The first-order response [J_p g, J_r g].
    fn linear(&self, pl: &Placement) -> (Vec3, Vec3) {
        let g = self.g(pl);
        (self.jp * g, self.jr * g)
    }
}

/// The first-order position and rotation (rotation vector) of the platform
/// under placement errors `pl` at the translational pose `p`: J g with
/// g_i = e_i.(da_i - db_i).
pub fn first_order_response(design: &Design, p: &Vec3, pl: &Placement) -> Result<(Vec3, Vec3), ToleranceError> {
    Ok(Nominal::at(design, p)?.linear(pl))
}

/// The first-order model alone at `p` for bound `e` (no direct kinematics:
/// cheap enough for an optimiser's objective).
pub fn first_order(design: &Design, p: &Vec3, e: f64) -> Result<FirstOrder, ToleranceError> {
    Ok(Nominal::at(design, p)?.first_order(e))
}

/// The built robot's pose error with the nominal lengths of `p`: (p' - p,
/// rotation vector of R'), or None when the solve did not converge.
pub fn placement_response(
    design: &Design,
    p: &Vec3,
    pl: &Placement,
    opts: &DkOptions,
) -> Result<Option<(Vec3, Vec3)>, ToleranceError> {
    let n = Nominal::at(design, p)?;
    Ok(respond(&CableGeometry::of(design), &n, p, pl, opts))
}

fn respond(nominal: &CableGeometry, n: &Nominal, p: &Vec3, pl: &Placement, opts: &DkOptions) -> Option<(Vec3, Vec3)> {
    let built = pl.applied_to(nominal);
    let s = direct::solve_geometry(&built, &n.rho, p, opts);
    s.converged().then(|| (s.position - p, s.rotation_vector()))
}

/// Running sums of a set of placements.
struct Accumulator {
    stats: ToleranceStats,
    converged: usize,
    sum: [f64; 2],
    sum_sq: [f64; 2],
    max: [f64; 2],
    lin: [f64; 2],
}

impl Accumulator {
    fn new() -> Self {
        Accumulator {
            stats: ToleranceStats {
                samples: 0,
                unconverged: 0,
                max_position_error: None,
                mean_position_error: None,
                rms_position_error: None,
                max_rotation_error: None,
                mean_rotation_error: None,
                rms_rotation_error: None,
                max_position_ratio: None,
                max_rotation_ratio: None,
                position_linearisation_error: None,
                rotation_linearisation_error: None,
                worst_position_placement: None,
                worst_rotation_placement: None,
            },
            converged: 0,
            sum: [0.0; 2],
            sum_sq: [0.0; 2],
            max: [-1.0; 2],
            lin: [0.0; 2],
        }
    }

    fn add(&mut self, pl: &Placement, response: Option<(Vec3, Vec3)>, linear: (Vec3, Vec3)) {
        self.stats.samples += 1;
        let Some((dp, dphi)) = response else {
            self.stats.unconverged += 1;
            return;
        };
        self.converged += 1;
        let err = [dp.norm(), dphi.norm()];
        for (k, &x) in err.iter().enumerate() {
            self.sum[k] += x;
            self.sum_sq[k] += x * x;
            if x > self.max[k] {
                self.max[k] = x;
                let worst = Some(*pl);
                if k == 0 {
                    self.stats.worst_position_placement = worst;
                } else {
                    self.stats.worst_rotation_placement = worst;
                }
            }
        }
        self.lin[0] = self.lin[0].max((dp - linear.0).norm());
        self.lin[1] = self.lin[1].max((dphi - linear.1).norm());
    }

    fn finish(self, fo: &FirstOrder) -> ToleranceStats {
        let mut s = self.stats;
        if self.converged == 0 {
            return s;
        }
        let n = self.converged as f64;
        let ratio = |v: f64, bound: f64| (bound > 0.0).then(|| v / bound);
        s.max_position_error = Some(self.max[0]);
        s.max_rotation_error = Some(self.max[1]);
        s.mean_position_error = Some(self.sum[0] / n);
        s.mean_rotation_error = Some(self.sum[1] / n);
        s.rms_position_error = Some((self.sum_sq[0] / n).sqrt());
        s.rms_rotation_error = Some((self.sum_sq[1] / n).sqrt());
        s.max_position_ratio = ratio(self.max[0], fo.position);
        s.max_rotation_ratio = ratio(self.max[1], fo.rotation);
        s.position_linearisation_error = Some(self.lin[0]);
        s.rotation_linearisation_error = Some(self.lin[1]);
        s
    }
}

/// The 64 sign vectors, bit i of k set for s_i = -1.
fn sign_vector(k: u32) -> [f64; 6] {
    std::array::from_fn(|i| if k >> i & 1 == 1 { -1.0 } else { 1.0 })
}

/// A uniform random placement: all 36 coordinates in [-e, e].
fn random_placement(rng: &mut Xoshiro256PlusPlus, e: f64) -> Placement {
    let mut draw = || -> [f64; 3] { std::array::from_fn(|_| rng.random_range(-e..=e)) };
    let a = std::array::from_fn(|_| draw());
    let b = std::array::from_fn(|_| draw());
    Placement { a, b }
}

/// Analyse the translational pose `p` for placement errors bounded by
/// `opts.placement`: the first-order model, the 64 vertex placements, then
/// `opts.samples` uniform random placements drawn with `opts.seed`.
pub fn analyse_tolerance(
    design: &Design,
    p: &Vec3,
    opts: &ToleranceOptions,
) -> Result<ToleranceAnalysis, ToleranceError> {
    let n = Nominal::at(design, p)?;
    let e = opts.placement;
    let fo = n.first_order(e);
    let nominal = CableGeometry::of(design);
    let run = |pl: &Placement, acc: &mut Accumulator| {
        acc.add(pl, respond(&nominal, &n, p, pl, &opts.dk), n.linear(pl));
    };
    let mut vertex = Accumulator::new();
    for k in 0..64 {
        run(&Placement::vertex(&n.e, &sign_vector(k), e), &mut vertex);
    }
    let random = (opts.samples > 0).then(|| {
        let mut rng = Xoshiro256PlusPlus::seed_from_u64(opts.seed);
        let mut acc = Accumulator::new();
        for _ in 0..opts.samples {
            run(&random_placement(&mut rng, e), &mut acc);
        }
        acc.finish(&fo)
    });
    Ok(ToleranceAnalysis {
        first_order: fo,
        vertex: vertex.finish(&fo),
        random,
    })
}

/// The seed of point `k` of a batch seeded `seed` (point 0 has `seed`
/// itself; the generator's seeding mixes the bits).
pub fn point_seed(seed: u64, k: usize) -> u64 {
    seed.wrapping_add((k as u64).wrapping_mul(0x9E37_79B9_7F4A_7C15))
}

/// [`analyse_tolerance`] at many poses in parallel (rayon): `out[k]` is the
/// analysis of `points[k]` with seed [`point_seed`]`(opts.seed, k)`, the
/// same for any number of threads. `out` as long as `points`.
pub fn tolerance_batch(
    design: &Design,
    points: &[Vec3],
    opts: &ToleranceOptions,
    out: &mut [Result<ToleranceAnalysis, ToleranceError>],
) {
    assert_eq!(points.len(), out.len(), "one analysis per point");
    out.par_iter_mut().enumerate().for_each(|(k, o)| {
        let o_k = ToleranceOptions {
            seed: point_seed(opts.seed, k),
            ..*opts
        };
        *o = analyse_tolerance(design, &points[k], &o_k);
    });
}

/// The worst of a quantity over a grid, its mean, and where it is worst.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize, serde::Deserialize, schemars::JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct GridExtreme {
    /// the largest value
    pub max: f64,
    /// the mean over the points that have one
    pub mean: f64,
    /// the point of the largest value
    pub at: [f64; 3],
}

/// Statistics of a tolerance batch over its points.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize, serde::Deserialize, schemars::JsonSchema)]
pub struct ToleranceSummary {
    /// points of the batch
    pub points: usize,
    /// of which singular (no analysis)
    pub singular_points: usize,
    /// direct-kinematics solves over all points
    pub solves: usize,
    /// of which unconverged (left out)
    pub unconverged: usize,
    /// the first-order worst position error per point, design unit
    pub first_order_position: Option<GridExtreme>,
    /// the first-order worst rotation per point, rad
    pub first_order_rotation: Option<GridExtreme>,
    /// the nonlinear worst position error per point (vertices and samples)
    pub position: Option<GridExtreme>,
    /// the nonlinear worst rotation per point
    pub rotation: Option<GridExtreme>,
    /// RMS position error over every converged random sample of every point
    pub rms_position_error: Option<f64>,
    /// RMS rotation angle over every converged random sample
    pub rms_rotation_error: Option<f64>,
}

/// Running max / mean / argmax.
#[derive(Default)]
struct Extreme {
    n: usize,
    sum: f64,
    max: f64,
    at: [f64; 3],
}

impl Extreme {
    fn add(&mut self, v: Option<f64>, p: &Vec3) {
        let Some(v) = v else { return };
        if self.n == 0 || v > self.max {
            (self.max, self.at) = (v, (*p).into());
        }
        self.n += 1;
        self.sum += v;
    }

    fn finish(&self) -> Option<GridExtreme> {
        (self.n > 0).then(|| GridExtreme {
            max: self.max,
            mean: self.sum / self.n as f64,
            at: self.at,
        })
    }
}

/// Summarise a batch (`results[k]` of `points[k]`).
pub fn summarise(points: &[Vec3], results: &[Result<ToleranceAnalysis, ToleranceError>]) -> ToleranceSummary {
    let mut x: [Extreme; 4] = Default::default();
    let (mut singular, mut solves, mut unconverged) = (0, 0, 0);
    let (mut sq, mut n) = ([0.0f64; 2], 0usize);
    for (p, r) in points.iter().zip(results) {
        let Ok(a) = r else {
            singular += 1;
            continue;
        };
        let (s, u) = a.solves();
        (solves, unconverged) = (solves + s, unconverged + u);
        x[0].add(Some(a.first_order.position), p);
        x[1].add(Some(a.first_order.rotation), p);
        x[2].add(a.worst_position_error(), p);
        x[3].add(a.worst_rotation_error(), p);
        if let Some(r) = &a.random {
            let c = r.samples - r.unconverged;
            if let (Some(rp), Some(rr)) = (r.rms_position_error, r.rms_rotation_error) {
                sq[0] += rp * rp * c as f64;
                sq[1] += rr * rr * c as f64;
                n += c;
            }
        }
    }
    let rms = |k: usize| (n > 0).then(|| (sq[k] / n as f64).sqrt());
    ToleranceSummary {
        points: points.len(),
        singular_points: singular,
        solves,
        unconverged,
        first_order_position: x[0].finish(),
        first_order_rotation: x[1].finish(),
        position: x[2].finish(),
        rotation: x[3].finish(),
        rms_position_error: rms(0),
        rms_rotation_error: rms(1),
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::fixtures::reference_design;

    /// The general reference design (P off the segment midpoints) and the
    /// midpoint one.
    fn general() -> Design {
        reference_design(Vec3::new(0.013, -0.021, 0.008))
    }

    fn opts() -> DkOptions {
        DkOptions::default()
    }

    fn solved(d: &Design, p: &Vec3, pl: &Placement) -> (Vec3, Vec3) {
        placement_response(d, p, pl, &opts()).unwrap().expect("converged")
    }

    /// The unit segment direction of pair k of the reference layout
    /// (b_2k - b_2k+1 = 2 tangent).
    fn segment(d: &Design, k: usize) -> Vec3 {
        (d.b()[2 * k] - d.b()[2 * k + 1]).normalize()
    }

    /// Every a_i moved by t: the same robot moved by t, so p' = p + t, R' = I
    /// exactly; every b_i moved by t: p' = p - t.
    #[test]
    fn a_common_shift_translates_the_platform_exactly() {
        let t = Vec3::new(0.004, -0.007, 0.003);
        for d in [general(), reference_design(Vec3::zeros())] {
            for p in [Vec3::new(0.1, -0.05, -0.8), Vec3::new(-0.3, 0.2, -1.2)] {
                let (dp, dphi) = solved(&d, &p, &Placement::new(&[t; 6], &[Vec3::zeros(); 6]));
                assert!((dp - t).norm() <= 1e-13 && dphi.norm() <= 1e-13, "{dp:?} {dphi:?}");
                let (dp, dphi) = solved(&d, &p, &Placement::new(&[Vec3::zeros(); 6], &[t; 6]));
                assert!((dp + t).norm() <= 1e-13 && dphi.norm() <= 1e-13, "{dp:?} {dphi:?}");
            }
        }
    }

    /// Midpoint layout, P on the axis at depth z0: each pair's exit points
    /// moved apart along the segment, a_2k by +E u_k and a_2k+1 by -E u_k.
    /// With R = I the cable vectors are c_k -/+ E u_k - p' (c_k the pair's
    /// exit point); u_k is tangential, so orthogonal to c_k and to the axis,
    /// and for p' = (0, 0, z) every length is sqrt(R^2 + z^2 + E^2), R the
    /// circumradius: equal to the nominal sqrt(R^2 + z0^2) at
    /// z = -sqrt(z0^2 - E^2). By the 3-fold symmetry and local uniqueness
    /// this is the pose: the platform rises by |z0| - sqrt(z0^2 - E^2) without
    /// turning. Its first-order error is 0 (g_i = e_i.(+/-E u_k) = 0).
    #[test]
    fn symmetric_exit_points_apart_raise_the_platform_by_the_closed_form() {
        let d = reference_design(Vec3::zeros());
        for z0 in [-0.5, -0.8, -1.3] {
            let p = Vec3::new(0.0, 0.0, z0);
            for e in [1e-2, 1e-3, 1e-4] {
                let da: [Vec3; 6] = std::array::from_fn(|i| {
                    let u = segment(&d, i / 2) * e;
                    if i % 2 == 0 {
                        u
                    } else {
                        -u
                    }
                });
                let pl = Placement::new(&da, &[Vec3::zeros(); 6]);
                let (dp, dphi) = solved(&d, &p, &pl);
                let rise = -z0 - (z0 * z0 - e * e).sqrt();
                assert!(
                    (dp - Vec3::new(0.0, 0.0, rise)).norm() <= 1e-14 && dphi.norm() <= 1e-14,
                    "z0 {z0}, E {e}: {dp:?} (closed form {rise}), {dphi:?}"
                );
                let (lp, lr) = first_order_response(&d, &p, &pl).unwrap();
                assert!(lp.norm() <= 1e-15 && lr.norm() <= 1e-15, "{lp:?} {lr:?}");
            }
        }
    }

    /// The case: one pair's exit points moved apart along the
    /// segment, off the axis where e.u != 0. For the midpoint architecture
    /// J_p = M_sup^-T S / 2 cancels the pair's +/- g: the first-order
    /// position error is 0 (exactly) and the platform only turns, by J_r g;
    /// the nonlinear angle / |J_r g| -> 1 at O(E) and the nonlinear position
    /// error is O(E^2).
    #[test]
    fn one_pair_apart_only_rotates_to_first_order() {
        let d = reference_design(Vec3::zeros());
        let p = Vec3::new(0.25, -0.15, -0.8);
        for k in 0..3 {
            let mut worst_c: f64 = 0.0;
            for e in [1e-3, 1e-4, 1e-5] {
                let mut da = [Vec3::zeros(); 6];
                (da[2 * k], da[2 * k + 1]) = (segment(&d, k) * e, -segment(&d, k) * e);
                let pl = Placement::new(&da, &[Vec3::zeros(); 6]);
                let (lp, lr) = first_order_response(&d, &p, &pl).unwrap();
                assert!(lp.norm() <= 1e-13 * e, "pair {k}: first-order position {lp:?}");
                assert!(
                    lr.norm() >= 1e-2 * e,
                    "pair {k}: first-order rotation {lr:?} should not vanish"
                );
                let (dp, dphi) = solved(&d, &p, &pl);
                let c = (dphi.norm() / lr.norm() - 1.0).abs() / e;
                worst_c = worst_c.max(c);
                // measured: C = 0.0-0.55 (rotation ratio), |dp| / E^2 = 0.38-0.47
                assert!(c <= 10.0, "pair {k}, E {e}: rotation ratio - 1 = {} E", c);
                assert!(
                    (dphi - lr).norm() <= 10.0 * e * lr.norm(),
                    "pair {k}: {dphi:?} vs {lr:?}"
                );
                assert!(dp.norm() <= 10.0 * e * e, "pair {k}, E {e}: |dp| = {:e}", dp.norm());
                eprintln!("pair {k}, E {e:e}: C = {c:.3}, |dp| / E^2 = {:.3}", dp.norm() / (e * e));
            }
            assert!(worst_c > 0.0);
        }
    }

    /// J g against central differences of the nonlinear direct kinematics
    /// along random placement directions (general design).
    #[test]
    fn first_order_is_the_derivative_of_the_direct_kinematics() {
        let d = general();
        let mut rng = Xoshiro256PlusPlus::seed_from_u64(3);
        for p in [
            Vec3::new(0.1, -0.05, -0.8),
            Vec3::new(-0.35, 0.3, -0.5),
            Vec3::new(0.0, 0.2, -1.4),
        ] {
            for _ in 0..5 {
                let dir = random_placement(&mut rng, 1.0);
                let h = 1e-6;
                let scaled = |f: f64| Placement {
                    a: dir.a.map(|v| v.map(|c| c * f)),
                    b: dir.b.map(|v| v.map(|c| c * f)),
                };
                let (pp, rp) = solved(&d, &p, &scaled(h));
                let (pm, rm) = solved(&d, &p, &scaled(-h));
                let (fd_p, fd_r) = ((pp - pm) / (2.0 * h), (rp - rm) / (2.0 * h));
                let (lp, lr) = first_order_response(&d, &p, &dir).unwrap();
                // central differences: O(h^2) plus rounding 1e-16 / h
                assert!(
                    (fd_p - lp).norm() <= 1e-7 * lp.norm().max(1.0),
                    "{p:?}: {fd_p:?} vs {lp:?}"
                );
                assert!(
                    (fd_r - lr).norm() <= 1e-7 * lr.norm().max(1.0),
                    "{p:?}: {fd_r:?} vs {lr:?}"
                );
            }
        }
    }

    /// The first-order worst case is the max of |J g| over the 64 vertex
    /// placements (brute force), and no random placement exceeds it.
    #[test]
    fn first_order_bound_is_attained_at_a_vertex() {
        let d = general();
        let p = Vec3::new(0.1, -0.05, -0.8);
        let e = 1e-3;
        let fo = first_order(&d, &p, e).unwrap();
        let n = Nominal::at(&d, &p).unwrap();
        let (mut bp, mut br) = (0.0f64, 0.0f64);
        for k in 0..64 {
            let pl = Placement::vertex(&n.e, &sign_vector(k), e);
            assert!((pl.max_abs() - e).abs() <= 1e-18);
            let (lp, lr) = n.linear(&pl);
            (bp, br) = (bp.max(lp.norm()), br.max(lr.norm()));
        }
        assert!((bp - fo.position).abs() <= 1e-12 * bp && (br - fo.rotation).abs() <= 1e-12 * br);
        let mut rng = Xoshiro256PlusPlus::seed_from_u64(5);
        for _ in 0..2000 {
            let (lp, lr) = n.linear(&random_placement(&mut rng, e));
            assert!(lp.norm() <= fo.position * (1.0 + 1e-12) && lr.norm() <= fo.rotation * (1.0 + 1e-12));
        }
    }

    /// The nonlinear vertex worst over the first-order worst is 1 + C E /
    /// size; the random worst stays at or below the vertex worst (+ O(E)).
    #[test]
    fn vertex_ratios_tend_to_one_and_bound_the_random_ones() {
        for (d, p) in [
            (general(), Vec3::new(0.1, -0.05, -0.8)),
            (reference_design(Vec3::zeros()), Vec3::new(-0.3, 0.2, -1.1)),
        ] {
            for rel in [1e-3, 1e-4, 1e-5] {
                let e = rel * d.scale();
                let a = analyse_tolerance(&d, &p, &ToleranceOptions::new(e, 500, 11)).unwrap();
                let (v, r) = (a.vertex, a.random.unwrap());
                assert_eq!((v.samples, v.unconverged, r.samples, r.unconverged), (64, 0, 500, 0));
                let (cp, cr) = (
                    (v.max_position_ratio.unwrap() - 1.0) / rel,
                    (v.max_rotation_ratio.unwrap() - 1.0) / rel,
                );
                let (lp, lr) = (
                    v.position_linearisation_error.unwrap() / (rel * a.first_order.position),
                    v.rotation_linearisation_error.unwrap() / (rel * a.first_order.rotation),
                );
                eprintln!(
                    "midpoint {} E = {rel:e} size: C_p = {cp:.3}, C_r = {cr:.3}; linearisation {lp:.3} / {lr:.3} \
                     (times E / size of the bound); random / vertex {:.3} / {:.3}",
                    d.midpoint(),
                    r.max_position_error.unwrap() / v.max_position_error.unwrap(),
                    r.max_rotation_error.unwrap() / v.max_rotation_error.unwrap()
                );
                // measured: C_p = 1.89-1.95, C_r = 2.3-3.8 (falling to ~2.3-2.8 as
                // E -> 0) on these poses; linearisation 4.4-11 (position) and
                // 20-23 (rotation) times E / size of the bound; random placements
                // reach only 0.31-0.38 of the vertex worst (a sum of 36 errors)
                assert!(cp.abs() <= 10.0 && cr.abs() <= 10.0, "C_p {cp}, C_r {cr}");
                assert!(r.max_position_error.unwrap() <= v.max_position_error.unwrap() * (1.0 + 10.0 * rel));
                assert!(r.max_rotation_error.unwrap() <= v.max_rotation_error.unwrap() * (1.0 + 10.0 * rel));
                let (mp, rp) = (r.mean_position_error.unwrap(), r.rms_position_error.unwrap());
                assert!(mp <= rp && rp <= r.max_position_error.unwrap());
                assert!(lp <= 100.0 && lr <= 100.0, "linearisation {lp} / {lr}");
            }
        }
    }

    /// Unconverged solves are counted and left out: with one iteration
    /// allowed none converges and no error is reported.
    #[test]
    fn unconverged_solves_are_counted_not_reported() {
        let d = general();
        let mut o = ToleranceOptions::new(1e-3, 20, 1);
        o.dk.max_iterations = 1;
        let a = analyse_tolerance(&d, &Vec3::new(0.1, -0.05, -0.8), &o).unwrap();
        let r = a.random.unwrap();
        assert_eq!((a.vertex.unconverged, r.unconverged), (64, 20));
        assert_eq!((a.worst_position_error(), a.worst_rotation_error()), (None, None));
        assert_eq!((r.mean_position_error, r.worst_position_placement), (None, None));
        let s = summarise(&[Vec3::new(0.1, -0.05, -0.8)], &[Ok(a)]);
        assert_eq!(
            (s.solves, s.unconverged, s.position, s.rms_position_error),
            (84, 84, None, None)
        );
        assert!(s.first_order_position.is_some());
    }

    #[test]
    fn singular_poses_are_refused() {
        let d = general();
        // A*_k = c_k + offset: P on their plane z = 0.008
        let r = analyse_tolerance(&d, &Vec3::new(0.0, 0.0, 0.008), &ToleranceOptions::new(1e-3, 0, 1));
        assert_eq!(r, Err(ToleranceError::Singular(Singularity::Actuation)));
        assert!(r.unwrap_err().to_string().contains("actuation-singular"));
    }

    /// The batch is the one-point route with the derived seeds, bit for
    /// bit, on 1 and on 2 threads.
    #[test]
    fn batch_is_the_one_point_route_on_any_thread_count() {
        let d = general();
        let points: Vec<Vec3> = (0..12)
            .map(|k| {
                let t = k as f64;
                Vec3::new(
                    0.3 * (0.7 * t).sin(),
                    0.3 * (1.3 * t).cos(),
                    -0.5 - 0.6 * (0.37 * t).sin().abs(),
                )
            })
            .chain([Vec3::new(0.0, 0.0, 0.008)])
            .collect();
        let o = ToleranceOptions::new(2e-3, 50, 42);
        let run = |threads: usize| {
            let pool = rayon::ThreadPoolBuilder::new().num_threads(threads).build().unwrap();
            let mut out = vec![Err(ToleranceError::Singular(Singularity::Constraint)); points.len()];
            pool.install(|| tolerance_batch(&d, &points, &o, &mut out));
            out
        };
        let one = run(1);
        assert_eq!(one, run(2));
        for (k, p) in points.iter().enumerate() {
            let single = analyse_tolerance(
                &d,
                p,
                &ToleranceOptions {
                    seed: point_seed(42, k),
                    ..o
                },
            );
            assert_eq!(single, one[k], "point {k}");
        }
        assert_eq!(point_seed(42, 0), 42);
        assert!(one[12].is_err() && one[..12].iter().all(|r| r.is_ok()));
        let s = summarise(&points, &one);
        assert_eq!(
            (s.points, s.singular_points, s.solves, s.unconverged),
            (13, 1, 12 * 114, 0)
        );
        let worst = one[..12]
            .iter()
            .map(|r| r.as_ref().unwrap().worst_position_error().unwrap())
            .fold(0.0, f64::max);
        assert_eq!(s.position.unwrap().max, worst);
    }
}
