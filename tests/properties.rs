//! Property tests of cspr over random valid designs and poses, in metres and in
//! millimetres (the same numbers times 1000).
//!
//! Designs. Three pair exit points A*_k around a triangle of circumradius R in
//! [0.5, 3] m: vertex angles jittered by up to 0.3 rad, radii by up to 15 %,
//! heights by up to 0.3 R, the whole frame translated by up to (R, R, R) from
//! (0, 0, 2 R). Segment vectors t_k = b_i - b_j of length 0.02 R..0.3 R,
//! within 1 rad of the triangle's tangent and tilted by up to 0.5 rad, either
//! sense (never radial: radial segments are constraint-singular everywhere,
//! see `docs/paper-notes.md`). Midpoint designs have b_i = t_k / 2,
//! b_j = -t_k / 2; general designs b_i = (1 - f_k) t_k + o, b_j = -f_k t_k + o
//! with f_k in (0.2, 0.8) and a common offset |o_x|, |o_y|, |o_z| < 0.1 R.
//! Always a_i = A*_k + b_i, so the parallelogram condition holds to rounding.
//!
//! Poses. Below the lowest exit point by 0.1 R..2 R, within 0.7 R
//! (horizontally) of the exit points' centroid. Properties that need a regular
//! pose reject (`prop_assume!`) poses with |det M_sup| < 1e-3 or
//! |pi_A| / (|d_12| |d_34| |d_56|) < 1e-3 (the dimensionless measures the
//! classifier uses, 1e6 times its thresholds). Every test counts its
//! rejections and fails if they exceed the fraction it states, so the screen
//! cannot silently hide a generator that drifted into singular designs.
//!
//! Tolerances. Two different backward-stable computations of J = M^-T (the
//! analytic eqs. vs LU), or one computation from inputs perturbed by
//! rounding (A* recomputed from a_i - b_i, a design times 1000), agree to about
//! eps kappa relative to the block's largest entry, where kappa is the 2-norm
//! condition number of the dimensionless M (moment rows divided by the design
//! size; the same in m and mm). Such comparisons use
//! `tol(kappa) = SAFETY eps kappa` with SAFETY = 1000 (the measured ratio
//! error / (eps kappa) has stayed below 12 over repeated runs, see the
//! `--nocapture` output). Norm identities that involve no conditioning use
//! fixed bounds derived where they are defined. The batch kernels must match
//! `evaluate` to 1e-10 relative at regular poses; the SIMD levels, which are
//! no longer bit-identical to `eval` (fused multiply-adds), must match it to
//! 1e-14 at well-conditioned poses and to 32 eps / |det M_sup| or
//! 32 eps / |pi_A| (normalised) nearer to singularities (see `simd_tol`).
//!
//! Run `cargo test --release --test properties -- --nocapture` to see the
//! largest observed errors and the rejection fractions.

use std::collections::BTreeMap;
use std::f64::consts::TAU;
use std::sync::Mutex;

use cspr::defaults::Tolerances;
use cspr::design::{Design, Vec3, PAIRS};
use cspr::fixtures::{bench_points, reference_design};
use cspr::kernel::{detected_level, BatchIo, Exec, Sensitivity, SensitivityKernel, SimdLevel};
use cspr::norms::{norm_inf2, norm_inf2_brute_force};
use cspr::pose::cables::cable_directions;
use cspr::pose::{
    self, block_indices, evaluate, jacobian_by_general_form, m_matrix, BlockIndices, PoseResult, Singularity,
};
use cspr::report::PoseReport;
use cspr::spec::Unit;
use nalgebra::{Matrix3, Matrix3x6, SMatrix, SVector, Vector3, Vector6};
use proptest::prelude::*;
use proptest::test_runner::TestCaseError;

// ---------------------------------------------------------------------------
// Tolerances and screens

const EPS: f64 = f64::EPSILON;

/// Factor over eps kappa allowed between two computations of a quantity whose
/// condition number is kappa.
const SAFETY: f64 = 1000.0;

/// Relative tolerance for a quantity with condition number `kappa`.
fn tol(kappa: f64) -> f64 {
    SAFETY * EPS * kappa.max(1.0)
}

/// `err <= tol(kappa)`, recording err / (eps kappa) for the running test.
fn within(err: f64, kappa: f64) -> bool {
    record(&format!("ratio {}", test_name()), err / (EPS * kappa.max(1.0)));
    err <= tol(kappa)
}

/// The running test's name (libtest names each test's thread after it).
fn test_name() -> String {
    std::thread::current().name().unwrap_or("?").to_string()
}

/// The Gray-code walk of `norm_inf2` accumulates 31 column updates: its
/// rounding is at most about 62 eps sum_i |c_i| <= 62 sqrt(6) eps sigma
/// (sigma^2 >= sum_i |c_i|^2, the mean of |M s|^2 over s), i.e. 3.4e-14 sigma.
const NORM_TOL: f64 = 1e-13;

/// Rounding slack of the inequalities (14a), (14b), (16a), (16b).
const SLACK: f64 = 1e-12;

/// The batch kernels must equal the reference path to this (the brief's bound).
const KERNEL_TOL: f64 = 1e-10;

/// Poses with |det M_sup| or |pi_A| / (|d||d||d|) below this are screened out
/// where a property needs a regular pose.
const SCREEN: f64 = 1e-3;

fn regular(d: &Design, r: &PoseResult) -> bool {
    !r.singular.any() && r.det_m_sup.abs() >= SCREEN && pi_a_normalised(d, r) >= SCREEN
}

fn pi_a_normalised(d: &Design, r: &PoseResult) -> f64 {
    r.pi_a.abs() / d.d_norm_product()
}

/// 2-norm condition number of the dimensionless M at `p` (each cable's own
/// direction; moment rows divided by the design size).
fn kappa(d: &Design, p: &Vec3) -> f64 {
    let mut m = m_matrix(d.b(), &cable_directions(d, p));
    for r in 3..6 {
        m.row_mut(r).scale_mut(1.0 / d.scale());
    }
    let sv = m.singular_values();
    sv.max() / sv.min()
}

/// M_sup = [e_1 e_3 e_5] at `p`.
fn m_sup(d: &Design, p: &Vec3) -> Matrix3<f64> {
    let c = pose::pair_cables(d, p);
    Matrix3::from_columns(&c.e)
}

fn kappa3(m: &Matrix3<f64>) -> f64 {
    let sv = m.singular_values();
    sv.max() / sv.min()
}

/// max |a - b| / max |b|.
fn rel_diff<const R: usize, const C: usize>(a: &SMatrix<f64, R, C>, b: &SMatrix<f64, R, C>) -> f64 {
    (a - b).amax() / b.amax()
}

fn rel(a: f64, b: f64) -> f64 {
    (a - b).abs() / b.abs()
}

/// Largest difference of two tension vectors relative to the largest tension.
fn rel_vec(a: &[f64], b: &[f64]) -> f64 {
    let scale = b.iter().fold(0.0f64, |m, x| m.max(x.abs()));
    a.iter().zip(b).fold(0.0f64, |m, (x, y)| m.max((x - y).abs())) / scale
}

fn finite(m: &Matrix3x6<f64>) -> bool {
    m.iter().all(|x| x.is_finite())
}

// ---------------------------------------------------------------------------
// Bookkeeping: largest observed errors and rejection fractions, per test

static MAXIMA: Mutex<BTreeMap<String, f64>> = Mutex::new(BTreeMap::new());
static SCREENS: Mutex<BTreeMap<String, [u64; 2]>> = Mutex::new(BTreeMap::new());
static TALLIES: Mutex<BTreeMap<String, u64>> = Mutex::new(BTreeMap::new());

/// Keep the largest `value` seen under `key`.
fn record(key: &str, value: f64) {
    let mut m = MAXIMA.lock().unwrap_or_else(|e| e.into_inner());
    let e = m.entry(key.to_string()).or_insert(0.0);
    if value > *e || value.is_nan() {
        *e = value;
    }
}

/// Count a screened case (kept or rejected) and pass `keep` through.
fn screen(key: &str, keep: bool) -> bool {
    let mut m = SCREENS.lock().unwrap_or_else(|e| e.into_inner());
    m.entry(key.to_string()).or_insert([0, 0])[usize::from(!keep)] += 1;
    keep
}

fn tally(key: &str) {
    *TALLIES
        .lock()
        .unwrap_or_else(|e| e.into_inner())
        .entry(key.to_string())
        .or_insert(0) += 1;
}

fn tally_of(key: &str) -> u64 {
    TALLIES
        .lock()
        .unwrap_or_else(|e| e.into_inner())
        .get(key)
        .copied()
        .unwrap_or(0)
}

/// Print what test `prefix` recorded; fail if a screen rejected more than
/// `max_rejected` of its cases.
fn summarise(prefix: &str, max_rejected: f64) {
    let prefix = format!("{prefix} ");
    let ratio = format!("ratio {}", test_name());
    for (k, v) in MAXIMA.lock().unwrap_or_else(|e| e.into_inner()).iter() {
        if k.starts_with(&prefix) || *k == ratio {
            eprintln!("[max] {k}: {v:.3e}");
        }
    }
    for (k, v) in TALLIES.lock().unwrap_or_else(|e| e.into_inner()).iter() {
        if k.starts_with(&prefix) {
            eprintln!("[count] {k}: {v}");
        }
    }
    for (k, [kept, rejected]) in SCREENS.lock().unwrap_or_else(|e| e.into_inner()).iter() {
        if k.starts_with(&prefix) {
            let frac = *rejected as f64 / (kept + rejected) as f64;
            eprintln!("[screen] {k}: kept {kept}, rejected {rejected} ({:.1} %)", 100.0 * frac);
            assert!(
                frac <= max_rejected,
                "screen {k} rejected {:.1} % of the cases (limit {:.1} %): the generator no longer \
                 produces enough regular poses",
                100.0 * frac,
                100.0 * max_rejected
            );
        }
    }
}

fn config(cases: u32) -> ProptestConfig {
    ProptestConfig {
        cases,
        // rejections are bounded by `summarise` instead
        max_global_rejects: 1_000_000,
        // the closure form cannot locate the crate root for a regressions file;
        // failing inputs are printed (shrunk) instead
        failure_persistence: None,
        ..ProptestConfig::default()
    }
}

// ---------------------------------------------------------------------------
// Random designs and poses

#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Kind {
    Midpoint,
    General,
}

fn any_kind() -> impl Strategy<Value = Kind> {
    prop_oneof![Just(Kind::Midpoint), Just(Kind::General)]
}

fn any_unit() -> impl Strategy<Value = Unit> {
    prop_oneof![Just(Unit::M), Just(Unit::Mm)]
}

/// Design-unit numbers per metre.
fn factor(u: Unit) -> f64 {
    match u {
        Unit::M => 1.0,
        Unit::Mm => 1000.0,
    }
}

/// A segment t_k: length (times R), angle from the tangent towards the radial
/// direction (|yaw| <= 1 rad, so never radial), tilt, sense.
#[derive(Debug, Clone, Copy)]
struct Seg {
    len: f64,
    yaw: f64,
    pitch: f64,
    flip: bool,
}

fn segs() -> impl Strategy<Value = [Seg; 3]> {
    prop::array::uniform3(
        (0.02f64..0.3, -1.0f64..1.0, -0.5f64..0.5, any::<bool>()).prop_map(|(len, yaw, pitch, flip)| Seg {
            len,
            yaw,
            pitch,
            flip,
        }),
    )
}

/// Everything that defines a random design, in metres (lengths relative to R
/// where noted).
#[derive(Debug, Clone)]
struct Geometry {
    /// circumradius of the A* triangle, m
    r: f64,
    /// frame centre (0, 0, 2) + centre, times R
    centre: [f64; 3],
    theta0: f64,
    jitter: [f64; 3],
    radius: [f64; 3],
    /// heights of the A*_k, times R
    height: [f64; 3],
    segs: [Seg; 3],
    /// f_k of a general design
    frac: [f64; 3],
    /// common offset o of a general design, times R
    offset: [f64; 3],
    kind: Kind,
    mass: f64,
}

fn geometry(kind: impl Strategy<Value = Kind>) -> impl Strategy<Value = Geometry> {
    (
        0.5f64..3.0,
        prop::array::uniform3(-1.0f64..1.0),
        0.0f64..TAU,
        prop::array::uniform3(-0.3f64..0.3),
        prop::array::uniform3(0.85f64..1.15),
        prop::array::uniform3(-0.3f64..0.3),
        segs(),
        prop::array::uniform3(0.2f64..0.8),
        prop::array::uniform3(-0.1f64..0.1),
        kind,
        0.1f64..50.0,
    )
        .prop_map(
            |(r, centre, theta0, jitter, radius, height, segs, frac, offset, kind, mass)| Geometry {
                r,
                centre,
                theta0,
                jitter,
                radius,
                height,
                segs,
                frac,
                offset,
                kind,
                mass,
            },
        )
}

/// A pose below the frame: horizontal radius 0.7 R sqrt(u) at angle phi from
/// the exit points' centroid, depth * R below the lowest exit point.
#[derive(Debug, Clone, Copy)]
struct Spot {
    u: f64,
    phi: f64,
    depth: f64,
}

fn spot() -> impl Strategy<Value = Spot> {
    (0.0f64..1.0, 0.0f64..TAU, 0.1f64..2.0).prop_map(|(u, phi, depth)| Spot { u, phi, depth })
}

fn unit_vector(az: f64, el: f64) -> Vec3 {
    Vec3::new(el.cos() * az.cos(), el.cos() * az.sin(), el.sin())
}

impl Geometry {
    fn theta(&self, k: usize) -> f64 {
        self.theta0 + TAU * k as f64 / 3.0 + self.jitter[k]
    }

    /// A*_k, m.
    fn a_star(&self) -> [Vec3; 3] {
        let c = Vec3::new(self.centre[0], self.centre[1], 2.0 + self.centre[2]) * self.r;
        std::array::from_fn(|k| {
            let th = self.theta(k);
            c + Vec3::new(self.radius[k] * th.cos(), self.radius[k] * th.sin(), self.height[k]) * self.r
        })
    }

    /// t_k = b_i - b_j, m.
    fn segment(&self, k: usize) -> Vec3 {
        let th = self.theta(k);
        let s = self.segs[k];
        let tangent = Vec3::new(-th.sin(), th.cos(), 0.0);
        let radial = Vec3::new(th.cos(), th.sin(), 0.0);
        let dir = (tangent * s.yaw.cos() + radial * s.yaw.sin()) * s.pitch.cos() + Vec3::z() * s.pitch.sin();
        dir * (s.len * self.r * if s.flip { -1.0 } else { 1.0 })
    }

    /// b_i, m.
    fn attachments(&self) -> [Vec3; 6] {
        let o = Vec3::from(self.offset) * self.r;
        let mut b = [Vec3::zeros(); 6];
        for (k, &(i, j)) in PAIRS.iter().enumerate() {
            let t = self.segment(k);
            match self.kind {
                Kind::Midpoint => {
                    b[i] = t * 0.5;
                    b[j] = -(t * 0.5);
                }
                Kind::General => {
                    b[i] = t * (1.0 - self.frac[k]) + o;
                    b[j] = -(t * self.frac[k]) + o;
                }
            }
        }
        b
    }

    fn design(&self, unit: Unit) -> Design {
        build(unit, &self.a_star(), &self.attachments(), self.mass)
    }

    fn position(&self, s: &Spot, unit: Unit) -> Vec3 {
        let a = self.a_star();
        let c = (a[0] + a[1] + a[2]) / 3.0;
        let zmin = a.iter().map(|v| v.z).fold(f64::INFINITY, f64::min);
        let rad = 0.7 * self.r * s.u.sqrt();
        Vec3::new(
            c.x + rad * s.phi.cos(),
            c.y + rad * s.phi.sin(),
            zmin - s.depth * self.r,
        ) * factor(unit)
    }

    /// An affine combination of the A*_k: a point of the plane Pi.
    fn on_plane(&self, w1: f64, w2: f64, unit: Unit) -> Vec3 {
        let a = self.a_star();
        (a[0] * (1.0 - w1 - w2) + a[1] * w1 + a[2] * w2) * factor(unit)
    }

    /// Unit normal of Pi.
    fn plane_normal(&self) -> Vec3 {
        let a = self.a_star();
        (a[1] - a[0]).cross(&(a[2] - a[0])).normalize()
    }
}

/// A design from A*_k and b_i given in metres, in `unit` (a_i = A*_k + b_i).
fn build(unit: Unit, a_star_m: &[Vec3; 3], b_m: &[Vec3; 6], mass: f64) -> Design {
    let f = factor(unit);
    let b = b_m.map(|v| v * f);
    let a = std::array::from_fn(|i| a_star_m[i / 2] * f + b[i]);
    Design::new("proptest", unit, a, b, mass, 9.81, Tolerances::default())
        .unwrap_or_else(|e| panic!("generated design is invalid: {e}"))
}

fn blocks(r: &PoseResult) -> Result<(Matrix3x6<f64>, Matrix3x6<f64>), TestCaseError> {
    match (r.jacobian.j_p, r.jacobian.j_r) {
        (Some(p), Some(q)) => Ok((p, q)),
        _ => Err(TestCaseError::fail(format!(
            "J missing at a regular pose: det {:e}, pi_A {:e}",
            r.det_m_sup, r.pi_a
        ))),
    }
}

fn indices(r: &PoseResult) -> Result<(BlockIndices, BlockIndices), TestCaseError> {
    match (r.position_indices, r.rotation_indices) {
        (Some(p), Some(q)) => Ok((p, q)),
        _ => Err(TestCaseError::fail("indices missing at a regular pose")),
    }
}

fn form(d: &Design) -> &'static str {
    if d.midpoint() {
        "midpoint"
    } else {
        "general"
    }
}

// ---------------------------------------------------------------------------
// 1. Analytic J equals inv(M)^T

#[test]
fn p1_analytic_jacobian_is_inverse_transpose_of_m() {
    proptest!(config(2048), |(g in geometry(any_kind()), s in spot(), unit in any_unit())| {
        let d = g.design(unit);
        prop_assert_eq!(d.midpoint(), g.kind == Kind::Midpoint);
        let p = g.position(&s, unit);
        let r = evaluate(&d, &p);
        prop_assume!(screen("p1 regular", regular(&d, &r)));
        let m = m_matrix(d.b(), &cable_directions(&d, &p));
        let inv = m.lu().try_inverse();
        prop_assert!(inv.is_some(), "M singular at a regular pose");
        let j_num = inv.unwrap().transpose();
        let jp_num: Matrix3x6<f64> = j_num.fixed_rows::<3>(0).into_owned();
        let jr_num: Matrix3x6<f64> = j_num.fixed_rows::<3>(3).into_owned();
        let (jp, jr) = blocks(&r)?;
        let k = kappa(&d, &p);
        let (ep, er) = (rel_diff(&jp, &jp_num), rel_diff(&jr, &jr_num));
        record(&format!("p1 J_p rel err ({})", form(&d)), ep);
        record(&format!("p1 J_r rel err ({})", form(&d)), er);
        record("p1 err / (eps kappa)", ep.max(er) / (EPS * k));
        record("p1 kappa", k);
        prop_assert!(within(ep, k), "J_p vs inv(M)^T: rel err {:e} > {:e} (kappa {:e})", ep, tol(k), k);
        prop_assert!(within(er, k), "J_r vs inv(M)^T: rel err {:e} > {:e} (kappa {:e})", er, tol(k), k);
        // the stacked J is the two blocks
        let full = r.jacobian.full();
        prop_assert!(full.is_some());
        let full = full.unwrap();
        prop_assert_eq!(full.fixed_rows::<3>(0).into_owned(), jp);
        prop_assert_eq!(full.fixed_rows::<3>(3).into_owned(), jr);
    });
    summarise("p1", 0.1);
}

// ---------------------------------------------------------------------------
// 2. Midpoint closed forms equal the general eqs.

#[test]
fn p2_midpoint_closed_forms_equal_general_equations() {
    proptest!(config(1024), |(g in geometry(Just(Kind::Midpoint)), s in spot(), unit in any_unit())| {
        let d = g.design(unit);
        prop_assert!(d.midpoint());
        let p = g.position(&s, unit);
        let r = evaluate(&d, &p);
        prop_assume!(screen("p2 regular", regular(&d, &r)));
        let (jp, jr) = blocks(&r)?;
        let gen = jacobian_by_general_form(&d, &p);
        prop_assert!(gen.j_p.is_some() && gen.j_r.is_some());
        let (gp, gr) = (gen.j_p.unwrap(), gen.j_r.unwrap());
        let k = kappa(&d, &p);
        let (ep, er) = (rel_diff(&jp, &gp), rel_diff(&jr, &gr));
        record("p2 J_p rel err", ep);
        record("p2 J_r rel err", er);
        prop_assert!(within(ep, k), "J_p (15a) vs (10a): {:e} > {:e}", ep, tol(k));
        prop_assert!(within(er, k), "J_r (15b) vs (10b): {:e} > {:e}", er, tol(k));
        // (17), (18): the general form has the pair structure of the closed forms
        for (i, j) in PAIRS {
            let sp = (gp.column(i) - gp.column(j)).amax() / gp.amax();
            let sr = (gr.column(i) + gr.column(j)).amax() / gr.amax();
            record("p2 pair structure", sp.max(sr));
            prop_assert!(within(sp, k) && sr <= tol(k), "pair structure broken: {:e} {:e}", sp, sr);
        }
    });
    summarise("p2", 0.1);
}

// ---------------------------------------------------------------------------
// 3. norm_inf2 equals the brute force; the maximiser attains it

/// Check `norm_inf2` of `m` against the brute force and its maximiser.
fn check_inf2<const R: usize>(m: &SMatrix<f64, R, 6>, key: &str) -> Result<(), TestCaseError> {
    let n = norm_inf2(m);
    let bf = norm_inf2_brute_force(m);
    prop_assert!(bf > 0.0 && bf.is_finite());
    let e = rel(n.value, bf);
    record(&format!("{key} value vs brute force"), e);
    prop_assert!(
        e <= NORM_TOL,
        "norm_inf2 {:e} vs brute force {:e}: rel {:e}",
        n.value,
        bf,
        e
    );
    prop_assert_eq!(n.maximiser[0], 1.0);
    prop_assert!(n.maximiser.iter().all(|&x| x == 1.0 || x == -1.0), "{:?}", n.maximiser);
    let attained = (m * SVector::<f64, 6>::from(n.maximiser)).norm();
    let ea = rel(attained, n.value);
    record(&format!("{key} maximiser attains"), ea);
    prop_assert!(
        ea <= NORM_TOL,
        "|M s| = {:e} at the maximiser, value {:e}",
        attained,
        n.value
    );
    Ok(())
}

/// Rows of a 3 x 6 block: the full block, rows x, y and row z.
fn check_inf2_rows(m: &Matrix3x6<f64>, key: &str) -> Result<(), TestCaseError> {
    check_inf2(m, &format!("{key} 3x6"))?;
    let xy: SMatrix<f64, 2, 6> = m.fixed_rows::<2>(0).into_owned();
    check_inf2(&xy, &format!("{key} 2x6"))?;
    let z: SMatrix<f64, 1, 6> = m.fixed_rows::<1>(2).into_owned();
    check_inf2(&z, &format!("{key} 1x6"))?;
    // a single row: the norm is its absolute sum
    let sum = z.abs().sum();
    prop_assert!(rel(norm_inf2(&z).value, sum) <= NORM_TOL);
    Ok(())
}

/// Random 3 x 6 matrices: entries in [-1, 1], columns scaled by 10^-3..10^3,
/// all by 10^-8..10^8, and up to three column pairs tied (equal or opposite,
/// as in midpoint Jacobians) so the maximiser is not unique.
fn random_block() -> impl Strategy<Value = Matrix3x6<f64>> {
    (
        prop::array::uniform18(-1.0f64..1.0),
        prop::array::uniform6(-3i32..=3),
        -8i32..=8,
        0usize..=3,
    )
        .prop_map(|(e, cs, ex, ties)| {
            let mut m = Matrix3x6::from_fn(|r, c| e[r * 6 + c] * 10f64.powi(cs[c] + ex));
            for k in 0..ties {
                let c = m.column(2 * k) * if k % 2 == 0 { 1.0 } else { -1.0 };
                m.set_column(2 * k + 1, &c);
            }
            m
        })
}

#[test]
fn p3_norm_inf2_equals_brute_force_on_random_matrices() {
    proptest!(config(2048), |(m in random_block())| {
        check_inf2_rows(&m, "p3 random")?;
    });
    summarise("p3", 0.0);
}

#[test]
fn p3_norm_inf2_equals_brute_force_on_jacobian_blocks() {
    proptest!(config(1024), |(g in geometry(any_kind()), s in spot(), unit in any_unit())| {
        let d = g.design(unit);
        let p = g.position(&s, unit);
        let r = evaluate(&d, &p);
        prop_assume!(screen("p3j regular", regular(&d, &r)));
        let (jp, jr) = blocks(&r)?;
        check_inf2_rows(&jp, "p3j J_p")?;
        check_inf2_rows(&jr, "p3j J_r")?;
    });
    summarise("p3j", 0.1);
}

// ---------------------------------------------------------------------------
// 4. Bounds (14a), (14b), (16a), (16b), and the indices are those of the block

fn check_bounds(j: &Matrix3x6<f64>, ix: &BlockIndices, key: &str) -> Result<(), TestCaseError> {
    // the indices belong to this block
    let xy: SMatrix<f64, 2, 6> = j.fixed_rows::<2>(0).into_owned();
    let z: SMatrix<f64, 1, 6> = j.fixed_rows::<1>(2).into_owned();
    prop_assert!(rel(ix.sigma, norm_inf2_brute_force(j)) <= NORM_TOL, "sigma");
    prop_assert!(rel(ix.sigma_xy, norm_inf2_brute_force(&xy)) <= NORM_TOL, "sigma_xy");
    prop_assert!(rel(ix.sigma_z, norm_inf2_brute_force(&z)) <= NORM_TOL, "sigma_z");
    let svd = j.svd(false, false).singular_values.max();
    let es = rel(ix.spectral, svd);
    record(&format!("{key} spectral vs SVD"), es);
    prop_assert!(es <= 1e-12, "spectral {:e} vs SVD {:e}", ix.spectral, svd);
    let rows = (0..3).map(|r| j.row(r).abs().sum()).fold(0.0, f64::max);
    prop_assert!(
        rel(ix.inf, rows) <= 1e-15,
        "inf norm {:e} vs max row sum {:e}",
        ix.inf,
        rows
    );
    let worst = (j * SVector::<f64, 6>::from(ix.worst)).norm();
    prop_assert!(
        rel(worst, ix.sigma) <= NORM_TOL,
        "worst pattern gives {:e}, sigma {:e}",
        worst,
        ix.sigma
    );

    let up = 1.0 + SLACK;
    let s = ix.sigma;
    prop_assert!(
        s / 6f64.sqrt() <= ix.spectral * up,
        "(14a) lower: {:e} > {:e}",
        s / 6f64.sqrt(),
        ix.spectral
    );
    prop_assert!(ix.spectral <= s * up, "(14a) upper: {:e} > {:e}", ix.spectral, s);
    prop_assert!(
        s / 3f64.sqrt() <= ix.inf * up,
        "(14b) lower: {:e} > {:e}",
        s / 3f64.sqrt(),
        ix.inf
    );
    prop_assert!(ix.inf <= s * up, "(14b) upper: {:e} > {:e}", ix.inf, s);
    prop_assert!(
        ix.sigma_xy.max(ix.sigma_z) <= s * up,
        "(16) lower: {:e} {:e} > {:e}",
        ix.sigma_xy,
        ix.sigma_z,
        s
    );
    prop_assert!(
        s <= ix.sigma_xy.hypot(ix.sigma_z) * up,
        "(16) upper: {:e} > hypot({:e}, {:e})",
        s,
        ix.sigma_xy,
        ix.sigma_z
    );
    // how close the bounds come (1 = tight)
    record(&format!("{key} tightness spectral/sigma"), ix.spectral / s);
    record(
        &format!("{key} tightness sqrt(6) spectral/sigma (inverted)"),
        s / (6f64.sqrt() * ix.spectral),
    );
    Ok(())
}

#[test]
fn p4_bounds_on_jacobian_blocks() {
    proptest!(config(1024), |(g in geometry(any_kind()), s in spot(), unit in any_unit())| {
        let d = g.design(unit);
        let p = g.position(&s, unit);
        let r = evaluate(&d, &p);
        prop_assume!(screen("p4 regular", regular(&d, &r)));
        let (jp, jr) = blocks(&r)?;
        let (ip, ir) = indices(&r)?;
        check_bounds(&jp, &ip, "p4 J_p")?;
        check_bounds(&jr, &ir, "p4 J_r")?;
    });
    summarise("p4", 0.1);
}

#[test]
fn p4_bounds_on_random_matrices() {
    proptest!(config(2048), |(m in random_block())| {
        check_bounds(&m, &block_indices(&m), "p4r random")?;
    });
    summarise("p4r", 0.0);
}

// ---------------------------------------------------------------------------
// 5. Paper claims

/// Midpoint designs: J_p (so sigma_p) does not depend on the b_i with the A*_k
/// held fixed.
#[test]
fn p5_midpoint_sigma_p_does_not_depend_on_b() {
    proptest!(config(1024), |(g in geometry(Just(Kind::Midpoint)), other in segs(), s in spot(), unit in any_unit())| {
        let mut g2 = g.clone();
        g2.segs = other;
        let (d1, d2) = (g.design(unit), g2.design(unit));
        prop_assert!(d1.midpoint() && d2.midpoint());
        let p = g.position(&s, unit);
        let (r1, r2) = (evaluate(&d1, &p), evaluate(&d2, &p));
        prop_assume!(screen("p5a regular", regular(&d1, &r1) && regular(&d2, &r2)));
        // J_p = M_sup^-T S / 2 depends on e_k only: condition number of M_sup,
        // inputs perturbed by the rounding of A* = a_i - b_i (eps |A*| / rho)
        let rho_min = pose::pair_cables(&d1, &p).rho.iter().copied().fold(f64::INFINITY, f64::min);
        let a_max = d1.a_star().iter().map(|a| a.norm()).fold(0.0, f64::max);
        let k = kappa3(&m_sup(&d1, &p)) * (a_max / rho_min).max(1.0);
        let (jp1, jp2) = (blocks(&r1)?.0, blocks(&r2)?.0);
        let (i1, i2) = (indices(&r1)?.0, indices(&r2)?.0);
        let e = rel_diff(&jp2, &jp1);
        record("p5a J_p rel change", e);
        prop_assert!(within(e, k), "J_p changed with b: {:e} > {:e}", e, tol(k));
        let pairs = [
            (i2.sigma, i1.sigma, "sigma_p"),
            (i2.sigma_xy, i1.sigma_xy, "sigma_p,xy"),
            (i2.sigma_z, i1.sigma_z, "sigma_p,z"),
        ];
        for (a, b, name) in pairs {
            let e = rel(a, b);
            record(&format!("p5a {name} rel change"), e);
            prop_assert!(within(e, k), "{} changed with b: {:e} vs {:e}", name, a, b);
        }
        // while J_r does change (a different platform)
        let jr_change = rel_diff(&blocks(&r2)?.1, &blocks(&r1)?.1);
        prop_assert!(jr_change > 1e-6, "J_r unchanged by a different platform: {:e}", jr_change);
    });
    summarise("p5a", 0.15);
}

/// Scaling every b_i by c with the A*_k fixed: J_r -> J_r / c, J_p unchanged
/// (midpoint and general designs: pi_i scale by c, pi_A by c^3 in (8)-(10)).
#[test]
fn p5_sigma_r_scales_as_one_over_size() {
    proptest!(config(1024), |(g in geometry(any_kind()), c in 0.25f64..3.0, s in spot(), unit in any_unit())| {
        let d1 = g.design(unit);
        let d2 = build(unit, &g.a_star(), &g.attachments().map(|b| b * c), g.mass);
        prop_assert_eq!(d1.midpoint(), d2.midpoint());
        let p = g.position(&s, unit);
        let (r1, r2) = (evaluate(&d1, &p), evaluate(&d2, &p));
        prop_assume!(screen("p5b regular", regular(&d1, &r1) && regular(&d2, &r2)));
        let k = kappa(&d1, &p).max(kappa(&d2, &p));
        let ((jp1, jr1), (jp2, jr2)) = (blocks(&r1)?, blocks(&r2)?);
        let ((ip1, ir1), (ip2, ir2)) = (indices(&r1)?, indices(&r2)?);
        let er = rel_diff(&(jr2 * c), &jr1);
        let ep = rel_diff(&jp2, &jp1);
        let esr = rel(ir2.sigma * c, ir1.sigma);
        let esp = rel(ip2.sigma, ip1.sigma);
        record(&format!("p5b c J_r(c) vs J_r ({})", form(&d1)), er);
        record(&format!("p5b J_p(c) vs J_p ({})", form(&d1)), ep);
        record("p5b c sigma_r(c) vs sigma_r", esr);
        record("p5b sigma_p(c) vs sigma_p", esp);
        prop_assert!(within(er, k), "c J_r(c) != J_r: {:e}", er);
        prop_assert!(within(ep, k), "J_p(c) != J_p: {:e}", ep);
        prop_assert!(within(esr, k), "sigma_r(c) = {:e}, sigma_r / c = {:e}", ir2.sigma, ir1.sigma / c);
        prop_assert!(within(esp, k), "sigma_p(c) = {:e}, sigma_p = {:e}", ip2.sigma, ip1.sigma);
    });
    summarise("p5b", 0.1);
}

/// Moving P by o in the platform frame (the same physical robot, evaluated at
/// p + o): J_r is unchanged and J_p' = J_p - [o]x J_r (velocity of the new
/// reference point), which differs from J_p for every o != 0.
#[test]
fn p5_j_r_does_not_depend_on_p_but_j_p_does() {
    proptest!(config(1024), |(
        g in geometry(any_kind()),
        (mag, az, el) in (0.05f64..0.3, 0.0f64..TAU, -1.2f64..1.2),
        s in spot(),
        unit in any_unit(),
    )| {
        let f = factor(unit);
        let d1 = g.design(unit);
        let o = unit_vector(az, el) * (mag * g.r * f);
        let d2 = d1.with_reference_point_moved(o);
        prop_assert!(d2.is_ok(), "{:?}", d2.err());
        let d2 = d2.unwrap();
        prop_assert!(!d2.midpoint());
        let p1 = g.position(&s, unit);
        let p2 = p1 + o;
        let (r1, r2) = (evaluate(&d1, &p1), evaluate(&d2, &p2));
        prop_assume!(screen("p5c regular", regular(&d1, &r1) && regular(&d2, &r2)));
        let k = kappa(&d1, &p1).max(kappa(&d2, &p2));
        let ((jp1, jr1), (jp2, jr2)) = (blocks(&r1)?, blocks(&r2)?);
        let er = rel_diff(&jr2, &jr1);
        record(&format!("p5c J_r moved vs J_r ({} -> general)", form(&d1)), er);
        prop_assert!(within(er, k), "J_r depends on P: {:e} > {:e}", er, tol(k));
        let esr = rel(r2.rotation_indices.unwrap().sigma, r1.rotation_indices.unwrap().sigma);
        prop_assert!(within(esr, k), "sigma_r depends on P: {:e}", esr);
        let shift = o.cross_matrix() * jr1;
        let expected = jp1 - shift;
        let ep = (jp2 - expected).amax() / jp1.amax().max(shift.amax());
        record("p5c J_p moved vs J_p - [o]x J_r", ep);
        prop_assert!(within(ep, k), "J_p' != J_p - [o]x J_r: {:e}", ep);
        let change = rel_diff(&jp2, &jp1);
        prop_assert!(change > 1e-6, "J_p did not change when P moved by {:?}: {:e}", o, change);
        let (s1, s2) = (r1.position_indices.unwrap().sigma, r2.position_indices.unwrap().sigma);
        if d1.midpoint() {
            // see p5_reference_point_example_on_reference_design
            prop_assert!(
                s2 >= s1 * (1.0 - tol(k)),
                "sigma_p decreased when P left the midpoints: {:e} -> {:e}",
                s1,
                s2
            );
        }
        let changed = if rel(s2, s1) > 1e-3 { "changed" } else { "did not change" };
        tally(&format!("p5c sigma_p {changed} by > 0.1 % ({})", form(&d1)));
    });
    summarise("p5c", 0.1);
}

/// A concrete case on the bench's reference design (midpoint) and the same
/// robot with P moved off the midpoints by o, over the bench grid: J_r never
/// changes, J_p always does. sigma_p changes at some poses and at none does it
/// decrease: the sign vectors with equal signs in each pair have D s = 0, so
/// J_r s = 0 and J_p' s = J_p s, and for a midpoint design they include the
/// maximiser (J_p s = M_sup^-T S s / 2).
#[test]
fn p5_reference_point_example_on_reference_design() {
    let o = Vec3::new(0.013, -0.021, 0.008);
    let mid = reference_design(Vec3::zeros());
    let moved = mid.with_reference_point_moved(o).unwrap();
    let general = reference_design(o);
    assert!(mid.midpoint() && !moved.midpoint() && !general.midpoint());
    assert_eq!(moved.b(), general.b());
    assert_eq!(moved.a(), general.a());
    let (mut poses, mut changed) = (0, 0);
    let (mut max_er, mut min_ep) = (0.0f64, f64::INFINITY);
    for p in bench_points(512) {
        let (r1, r2) = (evaluate(&mid, &p), evaluate(&moved, &(p + o)));
        if !(regular(&mid, &r1) && regular(&moved, &r2)) {
            continue;
        }
        let k = kappa(&mid, &p).max(kappa(&moved, &(p + o)));
        let (jp1, jr1) = (r1.jacobian.j_p.unwrap(), r1.jacobian.j_r.unwrap());
        let (jp2, jr2) = (r2.jacobian.j_p.unwrap(), r2.jacobian.j_r.unwrap());
        let er = rel_diff(&jr2, &jr1);
        let ep = rel_diff(&jp2, &jp1);
        assert!(within(er, k), "J_r changed at {p:?}: {er:e}");
        assert!(ep > 1e-3, "J_p barely changed at {p:?}: {ep:e}");
        let (s1, s2) = (r1.position_indices.unwrap().sigma, r2.position_indices.unwrap().sigma);
        assert!(
            s2 >= s1 * (1.0 - tol(k)),
            "sigma_p decreased when P left the midpoints: {s1:e} -> {s2:e} at {p:?}"
        );
        poses += 1;
        changed += usize::from(s2 > s1 * (1.0 + 1e-3));
        max_er = max_er.max(er);
        min_ep = min_ep.min(ep);
    }
    eprintln!(
        "[example] P moved by {o:?} on {poses} grid poses: J_r rel change <= {max_er:.3e}, \
         J_p rel change >= {min_ep:.3e}, sigma_p grew by > 0.1 % at {changed} poses"
    );
    assert!(poses > 400, "too few regular grid poses: {poses}");
    assert!(changed > 0, "sigma_p never changed when P moved");
}

// ---------------------------------------------------------------------------
// 6. Statics

#[test]
fn p6_tensions_solve_m_tau_equals_weight() {
    proptest!(config(1024), |(g in geometry(any_kind()), s in spot(), unit in any_unit())| {
        let d = g.design(unit);
        let p = g.position(&s, unit);
        let r = evaluate(&d, &p);
        prop_assume!(screen("p6 regular", regular(&d, &r)));
        let k = kappa(&d, &p);
        let weight = d.mass() * d.gravity();
        let m = m_matrix(d.b(), &cable_directions(&d, &p));
        let tau = m.lu().solve(&Vector6::new(0.0, 0.0, weight, 0.0, 0.0, 0.0));
        prop_assert!(tau.is_some());
        let tau: [f64; 6] = tau.unwrap().into();
        prop_assert!(r.tensions.is_some() && r.pair_tensions.is_some());
        let (t, pt) = (r.tensions.unwrap(), r.pair_tensions.unwrap());
        let e = rel_vec(&t, &tau);
        record(&format!("p6 tensions vs LU ({})", form(&d)), e);
        prop_assert!(within(e, k), "tensions {:?} vs LU {:?}: {:e}", t, tau, e);
        // pair totals: tau_i + tau_j, and M_sup^-1 (0, 0, m g) by LU
        let sums: [f64; 3] = PAIRS.map(|(i, j)| t[i] + t[j]);
        let scale = t.iter().fold(0.0f64, |a, x| a.max(x.abs()));
        let es = pt.iter().zip(&sums).fold(0.0f64, |a, (x, y)| a.max((x - y).abs())) / scale;
        record("p6 pair totals vs tau_i + tau_j", es);
        prop_assert!(within(es, k), "pair tensions {:?} vs sums {:?}", pt, sums);
        let ms = m_sup(&d, &p);
        let tot = ms.lu().solve(&Vector3::new(0.0, 0.0, weight));
        prop_assert!(tot.is_some());
        let tot: [f64; 3] = tot.unwrap().into();
        let et = rel_vec(&pt, &tot);
        record("p6 pair totals vs M_sup LU", et);
        prop_assert!(within(et, kappa3(&ms)), "pair tensions {:?} vs M_sup LU {:?}", pt, tot);
        // the SEW flag
        prop_assert_eq!(r.in_sew, t.iter().all(|&x| x > 0.0));
        let lu_scale = tau.iter().fold(0.0f64, |a, x| a.max(x.abs()));
        if tau.iter().all(|x| x.abs() > tol(k) * lu_scale) {
            prop_assert_eq!(r.in_sew, tau.iter().all(|&x| x > 0.0), "in_sew disagrees with the LU tensions {:?}", tau);
            tally(if r.in_sew { "p6 in SEW" } else { "p6 not in SEW" });
        } else {
            tally("p6 SEW undecided (a tension within rounding of 0)");
        }
        // midpoint designs: equal tensions in each pair
        if d.midpoint() {
            for (i, j) in PAIRS {
                let e = (t[i] - t[j]).abs() / scale;
                record("p6 midpoint |tau_i - tau_j|", e);
                prop_assert!(within(e, k), "midpoint tensions differ in pair ({}, {}): {:?}", i + 1, j + 1, t);
            }
        }
    });
    summarise("p6", 0.1);
    assert!(
        tally_of("p6 in SEW") > 0 && tally_of("p6 not in SEW") > 0,
        "both SEW outcomes must occur"
    );
}

// ---------------------------------------------------------------------------
// 7. Batch kernels equal the reference path

const LEVELS: [SimdLevel; 3] = [SimdLevel::Avx512, SimdLevel::Avx2, SimdLevel::Portable];

/// Allowed relative difference between a SIMD level and `eval` at a
/// well-conditioned pose. The levels were meant to be bit-identical; since
/// src/kernel started using fused multiply-adds on AVX2/AVX-512 (and plain
/// a * b + c on the scalar path) they agree to rounding only, and 1e-14 is the
/// bound the brief asks for in that case. Closer to singularities the two
/// roundings are amplified by the conditioning, see [`simd_tol`].
const SIMD_TOL: f64 = 1e-14;

/// Rounding amplification allowed per unit of 1 / |det M_sup| or 1 / |pi_A|
/// (normalised) between two roundings of the kernel: the measured
/// err |det| / eps and err |pi_A| / eps stay below 3.
const SIMD_COND: f64 = 32.0;

fn same_bits(a: &Sensitivity, b: &Sensitivity) -> bool {
    a.sigma_p.to_bits() == b.sigma_p.to_bits() && a.sigma_r.to_bits() == b.sigma_r.to_bits() && a.singular == b.singular
}

/// Allowed relative differences (sigma_p, sigma_r) between two roundings of
/// the kernel at pose `r`: SIMD_TOL at well-conditioned poses, growing like
/// SIMD_COND eps / |det M_sup| (sigma_p) and SIMD_COND eps / |pi_A| (sigma_p of
/// the general form, sigma_r) closer to singularities, whose cancellations
/// amplify rounding. Also returns the conditioning measures.
fn simd_tol(d: &Design, r: &PoseResult, midpoint_form: bool) -> ([f64; 2], [f64; 2]) {
    let pn = pi_a_normalised(d, r);
    let det = r.det_m_sup.abs();
    let near_p = if midpoint_form { det } else { det.min(pn) };
    let t = |near: f64| SIMD_TOL.max(SIMD_COND * EPS / near);
    ([t(near_p), t(pn)], [near_p, pn])
}

/// A SIMD result `a` against `eval`'s `b` at reference pose `r`.
fn compare_simd(
    a: &Sensitivity,
    b: &Sensitivity,
    d: &Design,
    r: &PoseResult,
    midpoint_form: bool,
    key: &str,
) -> Result<(), TestCaseError> {
    prop_assert_eq!(a.singular, b.singular, "{}: flags differ from eval", key);
    let ([tp, tr], [np, nr]) = simd_tol(d, r, midpoint_form);
    let reg = if regular(d, r) { "regular" } else { "near-singular" };
    for (x, y, t, near, name) in [
        (a.sigma_p, b.sigma_p, tp, np, "sigma_p"),
        (a.sigma_r, b.sigma_r, tr, nr, "sigma_r"),
    ] {
        prop_assert!(!x.is_nan(), "{}: {} is NaN", key, name);
        prop_assert_eq!(
            x.is_infinite(),
            y.is_infinite(),
            "{}: {} {:e} vs eval {:e}",
            key,
            name,
            x,
            y
        );
        if y.is_finite() {
            let e = rel(x, y);
            record(&format!("{key} {name} vs eval ({reg})"), e);
            record(
                &format!("{key} {name} vs eval, err * conditioning / eps"),
                e * near / EPS,
            );
            prop_assert!(
                e <= t,
                "{}: {} {:e} vs eval {:e}: rel {:e} > {:e}",
                key,
                name,
                x,
                y,
                e,
                t
            );
        }
    }
    tally(&format!(
        "{key} {} eval",
        if same_bits(a, b) {
            "bit-identical to"
        } else {
            "differs in the last bits from"
        }
    ));
    Ok(())
}

/// Kernel `k` of design `d` (either form) against `evaluate` at every point,
/// and every batch entry point against `k.eval`.
fn check_kernel(k: &SensitivityKernel, d: &Design, pts: &[Vec3], key: &str) -> Result<(), TestCaseError> {
    let single: Vec<Sensitivity> = pts.iter().map(|p| k.eval(p)).collect();
    let refs: Vec<PoseResult> = pts.iter().map(|p| evaluate(d, p)).collect();
    for ((p, s), r) in pts.iter().zip(&single).zip(&refs) {
        prop_assert_eq!(s.singular, r.singular, "singular flags at {:?}", p);
        prop_assert!(
            !s.sigma_p.is_nan() && !s.sigma_r.is_nan(),
            "NaN from the kernel at {:?}: {:?}",
            p,
            s
        );
        // which indices are infinite: the reference by its own form, the kernel by its form
        prop_assert_eq!(
            r.position_indices.is_none(),
            if d.midpoint() {
                r.singular.actuation
            } else {
                r.singular.any()
            }
        );
        prop_assert_eq!(r.rotation_indices.is_none(), r.singular.constraint);
        let p_inf = if k.is_midpoint() {
            r.singular.actuation
        } else {
            r.singular.any()
        };
        prop_assert_eq!(
            s.sigma_p == f64::INFINITY,
            p_inf,
            "sigma_p {:e} at {:?}, flags {:?}",
            s.sigma_p,
            p,
            r.singular
        );
        prop_assert_eq!(
            s.sigma_r == f64::INFINITY,
            r.singular.constraint,
            "sigma_r {:e} at {:?}",
            s.sigma_r,
            p
        );
        // values, where the reference is well conditioned (sigma_r needs pi_A only)
        if pi_a_normalised(d, r) >= SCREEN && !r.singular.constraint {
            let e = rel(s.sigma_r, r.rotation_indices.unwrap().sigma);
            record(&format!("{key} sigma_r vs evaluate"), e);
            prop_assert!(
                e <= KERNEL_TOL,
                "kernel sigma_r {:e} vs {:e} at {:?}",
                s.sigma_r,
                r.rotation_indices.unwrap().sigma,
                p
            );
        }
        if regular(d, r) {
            let e = rel(s.sigma_p, r.position_indices.unwrap().sigma);
            record(&format!("{key} sigma_p vs evaluate"), e);
            prop_assert!(
                e <= KERNEL_TOL,
                "kernel sigma_p {:e} vs {:e} at {:?}",
                s.sigma_p,
                r.position_indices.unwrap().sigma,
                p
            );
        }
    }
    // every level, each batch entry against eval
    let mut serial_at_detected = Vec::new();
    let mut by_level = Vec::new();
    for level in LEVELS {
        let mut out = vec![Sensitivity::default(); pts.len()];
        k.eval_batch(Exec::serial_at(level), BatchIo::Aos(pts, &mut out));
        for ((a, b), r) in out.iter().zip(&single).zip(&refs) {
            compare_simd(a, b, d, r, k.is_midpoint(), &format!("{key} {level:?}"))?;
        }
        if level == detected_level() {
            serial_at_detected = out.clone();
        }
        by_level.push(out);
    }
    let same = by_level[0].iter().zip(&by_level[1]).all(|(a, b)| same_bits(a, b));
    tally(&format!(
        "{key} batches with Avx512 {} Avx2",
        if same { "bit-identical to" } else { "differing from" }
    ));
    // the portable level runs the same scalar code as eval: bit for bit
    let mut out = vec![Sensitivity::default(); pts.len()];
    k.eval_batch(Exec::serial_at(SimdLevel::Portable), BatchIo::Aos(pts, &mut out));
    for (i, (a, b)) in out.iter().zip(&single).enumerate() {
        prop_assert!(
            same_bits(a, b),
            "Portable entry {} of {}: {:?} vs eval {:?}",
            i,
            pts.len(),
            a,
            b
        );
    }
    // serial and parallel at the best level are the detected level, bit for bit
    k.eval_batch(Exec::SERIAL, BatchIo::Aos(pts, &mut out));
    for (i, (a, b)) in out.iter().zip(&serial_at_detected).enumerate() {
        prop_assert!(same_bits(a, b), "Exec::SERIAL entry {}: {:?} vs {:?}", i, a, b);
    }
    let mut par = vec![Sensitivity::default(); pts.len()];
    k.eval_batch(Exec::PARALLEL, BatchIo::Aos(pts, &mut par));
    for (i, (a, b)) in par.iter().zip(&serial_at_detected).enumerate() {
        prop_assert!(same_bits(a, b), "Exec::PARALLEL entry {}: {:?} vs {:?}", i, a, b);
    }
    Ok(())
}

#[derive(Debug, Clone, Copy)]
enum PoseSpec {
    Free(Spot),
    /// affine weights w1, w2 of a point on Pi
    Plane(f64, f64),
}

fn pose_spec() -> impl Strategy<Value = PoseSpec> {
    prop_oneof![
        6 => spot().prop_map(PoseSpec::Free),
        1 => (-0.3f64..1.0, -0.3f64..1.0).prop_map(|(a, b)| PoseSpec::Plane(a, b)),
    ]
}

#[test]
fn p7_batch_kernels_equal_reference() {
    proptest!(config(1024), |(
        g in geometry(any_kind()),
        specs in prop::collection::vec(pose_spec(), 1..50),
        unit in any_unit(),
    )| {
        let d = g.design(unit);
        let pts: Vec<Vec3> = specs
            .iter()
            .map(|s| match s {
                PoseSpec::Free(sp) => g.position(sp, unit),
                PoseSpec::Plane(a, b) => g.on_plane(*a, *b, unit),
            })
            .collect();
        let k = SensitivityKernel::new(&d);
        prop_assert_eq!(k.is_midpoint(), d.midpoint());
        check_kernel(&k, &d, &pts, &format!("p7 kernel ({})", form(&d)))?;
        if d.midpoint() {
            let kg = SensitivityKernel::with_form(&d, false);
            prop_assert!(!kg.is_midpoint());
            check_kernel(&kg, &d, &pts, "p7 general form on midpoint design")?;
        }
        tally(&format!("p7 batches of length {} mod 8", pts.len() % 8));
    });
    summarise("p7", 0.0);
}

/// Batches longer than the rayon chunk (4096), on both built-in designs and
/// the general form on the midpoint one: everything `check_kernel` checks.
#[test]
fn p7_long_batches_across_chunks() {
    let pts = bench_points(2 * 4096 + 13);
    let mid = reference_design(Vec3::zeros());
    let general = reference_design(Vec3::new(0.013, -0.021, 0.008));
    let cases = [
        (SensitivityKernel::new(&mid), &mid, "p7l midpoint"),
        (
            SensitivityKernel::with_form(&mid, false),
            &mid,
            "p7l general form on midpoint design",
        ),
        (SensitivityKernel::new(&general), &general, "p7l general"),
    ];
    for (k, d, key) in cases {
        if let Err(e) = check_kernel(&k, d, &pts, key) {
            panic!("{key}: {e}");
        }
    }
    summarise("p7l", 0.0);
}

// ---------------------------------------------------------------------------
// 8. Singularities

/// On the plane Pi through the A*_k: actuation-singular for evaluate and the
/// kernels, J_p and sigma_p infinite, J_r finite (unless the pose also happens
/// to be on Sigma).
#[test]
fn p8_plane_pi_is_actuation_singular() {
    proptest!(config(1024), |(g in geometry(any_kind()), w1 in -0.3f64..1.0, w2 in -0.3f64..1.0, unit in any_unit())| {
        let d = g.design(unit);
        let p = g.on_plane(w1, w2, unit);
        let rho = pose::pair_cables(&d, &p).rho;
        prop_assume!(screen("p8 away from the exit points", rho.iter().all(|&x| x >= 0.05 * g.r * factor(unit))));
        let r = evaluate(&d, &p);
        record("p8 |det M_sup| on Pi", r.det_m_sup.abs());
        prop_assert!(r.singular.actuation, "det M_sup = {:e} on Pi", r.det_m_sup);
        prop_assert_eq!(r.singularity(), Some(Singularity::Actuation));
        prop_assert!(r.jacobian.j_p.is_none() && r.position_indices.is_none());
        prop_assert!(r.pair_tensions.is_none() && r.tensions.is_none() && !r.in_sew);
        prop_assert!(PoseReport::from_result(&r, &cspr::task::Requirement::static_equilibrium(d.mass(), d.gravity()), d.d_norm_product()).is_finite());
        let mut kernels = vec![SensitivityKernel::new(&d)];
        if d.midpoint() {
            kernels.push(SensitivityKernel::with_form(&d, false));
        }
        for k in &kernels {
            let ks = k.eval(&p);
            prop_assert!(ks.singular.actuation);
            prop_assert!(ks.sigma_p == f64::INFINITY, "kernel sigma_p {:e} on Pi", ks.sigma_p);
            prop_assert_eq!(ks.singular.constraint, r.singular.constraint);
        }
        if r.singular.constraint {
            tally("p8 on Pi and on Sigma");
        } else {
            tally(&format!("p8 on Pi only ({})", form(&d)));
            let jr = r.jacobian.j_r;
            prop_assert!(jr.is_some() && finite(&jr.unwrap()), "J_r not finite on Pi: {:?}", jr);
            prop_assert!(r.rotation_indices.is_some_and(|ix| ix.sigma.is_finite()));
            for k in &kernels {
                let ks = k.eval(&p);
                prop_assert!(ks.sigma_r.is_finite());
                if pi_a_normalised(&d, &r) >= SCREEN {
                    let e = rel(ks.sigma_r, r.rotation_indices.unwrap().sigma);
                    record("p8 kernel sigma_r on Pi", e);
                    prop_assert!(e <= KERNEL_TOL);
                }
            }
        }
    });
    summarise("p8", 0.1);
}

/// Off Pi by h (along its normal) sigma_p grows like 1/h and J_r is continuous
/// (docs/paper-notes.md: the paper's "sigma_p -> 0" at Pi is a typo for infinity). With
/// h = 1e-4 R (closer, |det M_sup|, of order h / R, would fall below the
/// singularity threshold 1e-6 at h / 10), sigma_p(h) h = |K| + O(h / R) (a
/// bounded sigma_p would miss by a factor 10), and 1e-9 R off Pi, inside the
/// singular band, J_r = J_r(0) + O(h / R) times the pose's conditioning.
#[test]
fn p8_sigma_p_grows_like_one_over_distance_to_pi() {
    proptest!(config(512), |(
        g in geometry(any_kind()),
        w1 in -0.3f64..1.0,
        w2 in -0.3f64..1.0,
        up in any::<bool>(),
        unit in any_unit(),
    )| {
        let d = g.design(unit);
        let f = factor(unit);
        let p0 = g.on_plane(w1, w2, unit);
        let rho = pose::pair_cables(&d, &p0).rho;
        let r0 = evaluate(&d, &p0);
        prop_assume!(screen(
            "p8b away from exit points and Sigma",
            rho.iter().all(|&x| x >= 0.05 * g.r * f) && pi_a_normalised(&d, &r0) >= SCREEN
        ));
        let n = g.plane_normal() * if up { 1.0 } else { -1.0 };
        // sigma_p = c0 / h + O(1), so c(h) = sigma_p(h) h = c0 + k h + O(h^2).
        // The O(1) part is the J_p of the platform's own size l = max |b_i|
        // and can be ~R / l times that of the frame, so no fixed h / R makes
        // k h negligible. Instead the law is checked as convergence of c(h)
        // at first order or faster (k may vanish) to a limit c0 > 0:
        // a 1 / h^q law with q != 1 fails the first check (d2 / d1 = 10^(q-1)),
        // a bounded sigma_p (c -> 0) the second.
        let l = d.b().iter().fold(0.0f64, |m, b| m.max(b.norm())).min(g.r * f);
        let hs = [1e-3 * l, 1e-4 * l, 1e-5 * l];
        let rs = hs.map(|h| evaluate(&d, &(p0 + n * h)));
        // where the cables meet Pi at a grazing angle |det M_sup| grows slowly
        // with h and is still below the singularity threshold at h / 100
        prop_assume!(screen("p8b regular at h / 100", rs.iter().all(|r| !r.singular.any())));
        let c = [0, 1, 2].map(|k| rs[k].position_indices.unwrap().sigma * hs[k]);
        let (d1, d2) = (c[0] - c[1], c[1] - c[2]);
        // sigma_p to ~1e-10 at a condition number ~1e5
        let floor = 1e-8 * c[2].abs();
        record("p8b (c(h/10) - c(h/100)) / (c(h) - c(h/10))", d2.abs() / (d1.abs() + floor));
        record("p8b sigma_p(h/10) h/10 vs sigma_p(h/100) h/100", rel(c[1], c[2]));
        // Richardson's limit; 0 for a bounded sigma_p (c = s h)
        let c0 = c[2] - d2 / 9.0;
        prop_assert!(
            d2.abs() <= 0.11 * d1.abs() + floor && c0 >= 0.5 * c[2] && c[2] > 0.0,
            "sigma_p h = {:?} at h = {:?}: not c0 + O(h)", c, hs
        );
        // J_r is continuous across Pi: 1e-9 R away (inside the actuation
        // singularity band, where J_r is still reported) it is J_r on Pi
        let jr0 = r0.jacobian.j_r.unwrap();
        let rc = evaluate(&d, &(p0 + n * (1e-9 * g.r * f)));
        prop_assert!(
            rc.singular.actuation && !rc.singular.constraint,
            "1e-9 R off Pi: det {:e}, pi_A ratio {:e}",
            rc.det_m_sup,
            pi_a_normalised(&d, &rc)
        );
        let ej = rel_diff(&rc.jacobian.j_r.unwrap(), &jr0);
        record("p8b J_r 1e-9 R off Pi vs J_r on Pi", ej);
        prop_assert!(ej <= 1e-3, "J_r jumps across Pi: {:e}", ej);
    });
    // 6.8 % of 20,000 cases are screened out (mostly the h / 100 point inside
    // the singular band near grazing cables): 15 % is > 5 sigma at 512 cases
    summarise("p8b", 0.15);
}

/// A point of Sigma (pi_A = 0) on the segment p0 + t dir, t in [0, len], by
/// scanning for a sign change of pi_A and bisecting.
fn find_on_sigma(d: &Design, p0: &Vec3, dirs: &[Vec3], len: f64) -> Option<Vec3> {
    let f = |p: &Vec3| {
        let c = pose::pair_cables(d, p);
        pose::pi_a(&pose::pi_vectors(d, &c))
    };
    const STEPS: usize = 64;
    for dir in dirs {
        let at = |t: f64| p0 + dir * t;
        let mut lo = 0.0;
        let mut flo = f(&at(lo));
        for i in 1..=STEPS {
            let hi = len * i as f64 / STEPS as f64;
            let fhi = f(&at(hi));
            if flo * fhi < 0.0 {
                let (mut a, mut b, mut fa) = (lo, hi, flo);
                loop {
                    let m = 0.5 * (a + b);
                    if m <= a || m >= b {
                        break;
                    }
                    let fm = f(&at(m));
                    if fm == 0.0 {
                        return Some(at(m));
                    }
                    if fa * fm < 0.0 {
                        b = m;
                    } else {
                        a = m;
                        fa = fm;
                    }
                }
                let (pa, pb) = (at(a), at(b));
                return Some(if f(&pa).abs() <= f(&pb).abs() { pa } else { pb });
            }
            lo = hi;
            flo = fhi;
        }
    }
    None
}

/// On Sigma (pi_A = 0): constraint-singular; J_r and sigma_r infinite; J_p
/// finite for midpoint designs (the singularities decouple, Sec. III-B) and
/// infinite for general ones (eq. 10a divides by pi_A).
#[test]
fn p8_sigma_is_constraint_singular() {
    proptest!(config(512), |(
        g in geometry(any_kind()),
        s in spot(),
        dirs in prop::array::uniform8((0.0f64..TAU, -1.5f64..1.5)),
        unit in any_unit(),
    )| {
        let d = g.design(unit);
        let f = factor(unit);
        let p0 = g.position(&s, unit);
        let dirs = dirs.map(|(az, el)| unit_vector(az, el));
        let found = find_on_sigma(&d, &p0, &dirs, 4.0 * g.r * f);
        prop_assume!(screen("p8c Sigma found", found.is_some()));
        let p = found.unwrap();
        let r = evaluate(&d, &p);
        let rho = pose::pair_cables(&d, &p).rho;
        let away = r.det_m_sup.abs() >= SCREEN && rho.iter().all(|&x| x >= 0.05 * g.r * f);
        prop_assume!(screen("p8c found point away from Pi and the exit points", away));
        record("p8c |pi_A| / |d||d||d| on Sigma", pi_a_normalised(&d, &r));
        prop_assert!(r.singular.constraint, "pi_A / |d|^3 = {:e} on Sigma", pi_a_normalised(&d, &r));
        prop_assert_eq!(r.singularity(), Some(Singularity::Constraint));
        prop_assert!(r.jacobian.j_r.is_none() && r.rotation_indices.is_none());
        prop_assert!(r.tensions.is_none() && !r.in_sew);
        prop_assert!(r.pair_tensions.is_some_and(|t| t.iter().all(|x| x.is_finite())));
        prop_assert!(PoseReport::from_result(&r, &cspr::task::Requirement::static_equilibrium(d.mass(), d.gravity()), d.d_norm_product()).is_finite());
        let ks = SensitivityKernel::new(&d).eval(&p);
        prop_assert!(ks.singular.constraint && !ks.singular.actuation);
        prop_assert!(ks.sigma_r == f64::INFINITY);
        if d.midpoint() {
            tally("p8c midpoint");
            let jp = r.jacobian.j_p;
            prop_assert!(jp.is_some_and(|j| finite(&j)), "midpoint J_p not finite on Sigma");
            let sp = r.position_indices.unwrap().sigma;
            prop_assert!(sp.is_finite() && ks.sigma_p.is_finite());
            let e = rel(ks.sigma_p, sp);
            record("p8c midpoint kernel sigma_p on Sigma", e);
            prop_assert!(e <= KERNEL_TOL, "kernel sigma_p {:e} vs {:e} on Sigma", ks.sigma_p, sp);
            // J_p equals M_sup^-T S / 2 by LU
            let inv = m_sup(&d, &p).lu().try_inverse().unwrap().transpose();
            let mut expected = Matrix3x6::zeros();
            for (k, (i, j)) in PAIRS.into_iter().enumerate() {
                expected.set_column(i, &(inv.column(k) * 0.5));
                expected.set_column(j, &(inv.column(k) * 0.5));
            }
            let ej = rel_diff(&jp.unwrap(), &expected);
            record("p8c midpoint J_p vs M_sup^-T S / 2 on Sigma", ej);
            prop_assert!(within(ej, kappa3(&m_sup(&d, &p))));
            // the general form divides by pi_A: infinite there
            prop_assert!(SensitivityKernel::with_form(&d, false).eval(&p).sigma_p == f64::INFINITY);
        } else {
            tally("p8c general");
            prop_assert!(r.jacobian.j_p.is_none() && r.position_indices.is_none());
            prop_assert!(ks.sigma_p == f64::INFINITY);
        }
    });
    summarise("p8c", 0.1);
}

/// Poses near and on singularities, at and next to the exit points, far away.
#[derive(Debug, Clone, Copy)]
enum Near {
    Free(Spot),
    /// on Pi, moved along its normal by +-10^-k R (k = 17: not moved)
    Plane {
        w1: f64,
        w2: f64,
        k: i32,
        up: bool,
    },
    /// at A*_pair, moved by 10^-k R along a direction (k = 17: exactly there)
    Exit {
        pair: usize,
        k: i32,
        az: f64,
        el: f64,
    },
    /// 1000 R from the centroid
    Far {
        az: f64,
        el: f64,
    },
}

fn near() -> impl Strategy<Value = Near> {
    prop_oneof![
        spot().prop_map(Near::Free),
        (-0.3f64..1.0, -0.3f64..1.0, 0i32..=17, any::<bool>()).prop_map(|(w1, w2, k, up)| Near::Plane {
            w1,
            w2,
            k,
            up
        }),
        (0usize..3, 3i32..=17, 0.0f64..TAU, -1.5f64..1.5).prop_map(|(pair, k, az, el)| Near::Exit { pair, k, az, el }),
        (0.0f64..TAU, -1.5f64..1.5).prop_map(|(az, el)| Near::Far { az, el }),
    ]
}

impl Geometry {
    fn near(&self, n: &Near, d: &Design, unit: Unit) -> Vec3 {
        let rf = self.r * factor(unit);
        match *n {
            Near::Free(s) => self.position(&s, unit),
            Near::Plane { w1, w2, k, up } => {
                let h = if k == 17 { 0.0 } else { 10f64.powi(-k) * rf };
                self.on_plane(w1, w2, unit) + self.plane_normal() * if up { h } else { -h }
            }
            Near::Exit { pair, k, az, el } => {
                let h = if k == 17 { 0.0 } else { 10f64.powi(-k) * rf };
                d.a_star()[pair] + unit_vector(az, el) * h
            }
            Near::Far { az, el } => {
                let a = self.a_star();
                (a[0] + a[1] + a[2]) / 3.0 * factor(unit) + unit_vector(az, el) * (1000.0 * rf)
            }
        }
    }
}

#[test]
fn p8_reports_are_never_nan() {
    proptest!(config(1024), |(
        g in geometry(any_kind()),
        poses in prop::collection::vec(near(), 1..20),
        unit in any_unit(),
    )| {
        let d = g.design(unit);
        let pts: Vec<Vec3> = poses.iter().map(|n| g.near(n, &d, unit)).collect();
        for (n, p) in poses.iter().zip(&pts) {
            let r = evaluate(&d, p);
            let report = PoseReport::from_result(&r, &cspr::task::Requirement::static_equilibrium(d.mass(), d.gravity()), d.d_norm_product());
            prop_assert!(report.is_finite(), "NaN or infinity in the report at {:?} ({:?}): {:?}", p, n, report);
            if let Near::Exit { k: 17, .. } = n {
                prop_assert!(r.singular.actuation && r.singular.constraint, "zero-length cables not singular");
                tally("p8d exactly at an exit point");
            }
            if r.singular.any() {
                tally("p8d singular poses");
            }
        }
        // the kernels on the same poses: no NaN, same flags, bit-identical batches
        check_kernel(&SensitivityKernel::new(&d), &d, &pts, "p8d kernel")?;
        if d.midpoint() {
            check_kernel(&SensitivityKernel::with_form(&d, false), &d, &pts, "p8d general form on midpoint design")?;
        }
    });
    summarise("p8d", 0.0);
}

// ---------------------------------------------------------------------------
// 9. Millimetre invariance

#[test]
fn p9_millimetres_give_the_same_robot() {
    proptest!(config(1024), |(g in geometry(any_kind()), s in spot())| {
        let (dm, dmm) = (g.design(Unit::M), g.design(Unit::Mm));
        let (pm, pmm) = (g.position(&s, Unit::M), g.position(&s, Unit::Mm));
        let (rm, rmm) = (evaluate(&dm, &pm), evaluate(&dmm, &pmm));
        prop_assume!(screen("p9 regular", regular(&dm, &rm)));
        prop_assert_eq!(dm.midpoint(), dmm.midpoint());
        prop_assert_eq!(rm.singular, rmm.singular);
        let k = kappa(&dm, &pm).max(kappa(&dmm, &pmm));
        let t = tol(k);
        let checks = [
            ("det M_sup", rel(rmm.det_m_sup, rm.det_m_sup)),
            ("pi_A", rel(rmm.pi_a / 1e9, rm.pi_a)),
            ("lengths", rel_vec(&rmm.lengths.map(|x| x / 1000.0), &rm.lengths)),
        ];
        for (name, e) in checks {
            record(&format!("p9 {name}"), e);
            prop_assert!(within(e, k), "{}: {:e}", name, e);
        }
        let ((jp_m, jr_m), (jp_mm, jr_mm)) = (blocks(&rm)?, blocks(&rmm)?);
        let ((ip_m, ir_m), (ip_mm, ir_mm)) = (indices(&rm)?, indices(&rmm)?);
        let checks = [
            ("J_p", rel_diff(&jp_mm, &jp_m)),
            ("J_r", rel_diff(&(jr_mm * 1000.0), &jr_m)),
            ("sigma_p", rel(ip_mm.sigma, ip_m.sigma)),
            ("sigma_p,xy", rel(ip_mm.sigma_xy, ip_m.sigma_xy)),
            ("sigma_p,z", rel(ip_mm.sigma_z, ip_m.sigma_z)),
            ("spectral_p", rel(ip_mm.spectral, ip_m.spectral)),
            ("inf_p", rel(ip_mm.inf, ip_m.inf)),
            ("sigma_r", rel(ir_mm.sigma * 1000.0, ir_m.sigma)),
            ("sigma_r,xy", rel(ir_mm.sigma_xy * 1000.0, ir_m.sigma_xy)),
            ("sigma_r,z", rel(ir_mm.sigma_z * 1000.0, ir_m.sigma_z)),
            ("spectral_r", rel(ir_mm.spectral * 1000.0, ir_m.spectral)),
            ("inf_r", rel(ir_mm.inf * 1000.0, ir_m.inf)),
        ];
        for (name, e) in checks {
            record(&format!("p9 {name}"), e);
            prop_assert!(within(e, k), "{} differs in mm: {:e} > {:e}", name, e, t);
        }
        let (tm, tmm) = (rm.tensions.unwrap(), rmm.tensions.unwrap());
        let et = rel_vec(&tmm, &tm);
        let ep = rel_vec(&rmm.pair_tensions.unwrap(), &rm.pair_tensions.unwrap());
        record("p9 tensions", et);
        record("p9 pair tensions", ep);
        prop_assert!(within(et, k) && within(ep, k), "tensions differ in mm: {:?} vs {:?}", tmm, tm);
        let scale = tm.iter().fold(0.0f64, |a, x| a.max(x.abs()));
        if tm.iter().all(|x| x.abs() > t * scale) {
            prop_assert_eq!(rm.in_sew, rmm.in_sew);
        }
        // the kernels too
        let (km, kmm) = (SensitivityKernel::new(&dm).eval(&pm), SensitivityKernel::new(&dmm).eval(&pmm));
        prop_assert_eq!(km.singular, kmm.singular);
        let (e1, e2) = (rel(kmm.sigma_p, km.sigma_p), rel(kmm.sigma_r * 1000.0, km.sigma_r));
        record("p9 kernel sigma_p", e1);
        record("p9 kernel sigma_r", e2);
        prop_assert!(within(e1, k) && within(e2, k), "kernel differs in mm: {:e} {:e}", e1, e2);
    });
    summarise("p9", 0.1);
}
