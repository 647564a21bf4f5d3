//! Both solvers behind the trait, against each other and against the
//! definitions (per-vertex solves, the J_p shortcut, the smallest tension).

use super::*;
use crate::design::{Design, Vec3};
use crate::fixtures::reference_design;
use crate::pose::{evaluate, m_matrix_pairs, pair_cables};
use crate::spec::DesignSpec;
use crate::task::WrenchSet;

/// Margin agreement between the two solvers, N: relative to max(1, |t|).
const MARGIN_TOL: f64 = 1e-6;

fn designs() -> Vec<(&'static str, Design)> {
    let path = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("designs/asymmetric-mm.json");
    let spec = DesignSpec::from_file(&path).expect("design spec reads");
    let mm = Design::from_spec(&spec, "asymmetric-mm.json").expect("design builds");
    vec![
        ("general", reference_design(Vec3::new(0.013, -0.021, 0.008))),
        ("midpoint", reference_design(Vec3::zeros())),
        ("asymmetric-mm", mm),
    ]
}

/// A 13 x 13 x 16 grid over x, y in [-0.6, 0.6] m, z in [-1.6, -0.1] m,
/// each point jittered by up to +-30 % of the spacing (a fixed
/// pseudo-random sequence), in the design's unit.
fn grid(design: &Design) -> Vec<Vec3> {
    let mut state: u64 = 0x9E37_79B9_7F4A_7C15;
    let mut uniform = move || {
        state ^= state << 13;
        state ^= state >> 7;
        state ^= state << 17;
        (state >> 11) as f64 / (1u64 << 53) as f64 - 0.5
    };
    let per_metre = 1.0 / design.unit().metres();
    let (nx, nz) = (13, 16);
    let (dx, dz) = (1.2 / (nx - 1) as f64, 1.5 / (nz - 1) as f64);
    let mut out = Vec::with_capacity(nx * nx * nz);
    for iz in 0..nz {
        for iy in 0..nx {
            for ix in 0..nx {
                let p = Vec3::new(
                    (-0.6 + dx * ix as f64 + 0.6 * dx * uniform()).clamp(-0.6, 0.6),
                    (-0.6 + dx * iy as f64 + 0.6 * dx * uniform()).clamp(-0.6, 0.6),
                    (-1.6 + dz * iz as f64 + 0.6 * dz * uniform()).clamp(-1.6, -0.1),
                );
                out.push(p * per_metre);
            }
        }
    }
    out
}

fn m_at(design: &Design, p: &Vec3) -> Matrix6<f64> {
    m_matrix_pairs(design, &pair_cables(design, p))
}

fn wrench_set(design: &Design) -> WrenchSet {
    WrenchSet {
        mass: design.mass(),
        gravity: design.gravity(),
        payload: [0.0, 2.0],
        acceleration: [2.0, 2.0, 3.0],
    }
}

/// A loose max that never binds where the min holds, and a tight one
/// (below the largest tension of about half the poses that satisfy the
/// min: 30 N would leave no feasible pose of the general design).
const LIMITS: [TensionLimits; 2] = [
    TensionLimits { min: 1.0, max: 400.0 },
    TensionLimits { min: 1.0, max: 60.0 },
];

#[test]
fn margin_from_tensions_takes_both_slacks() {
    let tau = [5.0, 10.0, 2.0, 30.0, 7.0, 8.0];
    let limits = TensionLimits { min: 1.0, max: 31.0 };
    assert_eq!(margin_from_tensions(&tau, &limits), 1.0); // 2 - 1 and 31 - 30
    let limits = TensionLimits { min: 1.0, max: 30.5 };
    assert_eq!(margin_from_tensions(&tau, &limits), 0.5);
    assert_eq!(margin_from_tensions(&tau, &TensionLimits::default()), 2.0);
    let tau = [5.0, -3.0, 2.0, 30.0, 7.0, 8.0];
    assert_eq!(margin_from_tensions(&tau, &TensionLimits::default()), -3.0);
}

/// (a) ClosedForm and the LP agree on verdict and margin over the grid.
#[test]
fn closed_form_and_clarabel_agree() {
    let mut worst: f64 = 0.0;
    for (name, design) in designs() {
        let points = grid(&design);
        let set = wrench_set(&design);
        for limits in LIMITS {
            let mut cf = ClosedForm::new(&set, limits);
            let mut cf_min_only = ClosedForm::new(
                &set,
                TensionLimits {
                    max: f64::INFINITY,
                    ..limits
                },
            );
            let mut lp = ClarabelSolver::new(&set, limits);
            assert_eq!(lp.vertices(), 16);
            let (mut feasible, mut infeasible, mut near, mut singular, mut max_bound) = (0, 0, 0, 0, 0);
            for p in &points {
                let m = m_at(&design, p);
                let (t_cf, t_min_only) = (cf.margin(&m), cf_min_only.margin(&m));
                if let (Ok(a), Ok(b)) = (&t_cf, &t_min_only) {
                    if *a < 0.0 && *b >= 0.0 {
                        max_bound += 1;
                    }
                }
                match (t_cf, lp.margin(&m)) {
                    (Ok(a), Ok(b)) => {
                        let scale = a.abs().max(1.0);
                        let diff = (a - b).abs() / scale;
                        worst = worst.max(diff);
                        assert!(
                            diff <= MARGIN_TOL,
                            "{name} {limits:?} at {p:?}: closed form {a} vs LP {b} (relative diff {diff:e})"
                        );
                        if a.abs() <= MARGIN_TOL * scale {
                            near += 1;
                        } else {
                            assert_eq!(a >= 0.0, b >= 0.0, "{name} {limits:?} at {p:?}: verdicts differ");
                            if a >= 0.0 {
                                feasible += 1;
                            } else {
                                infeasible += 1;
                            }
                        }
                    }
                    (Err(FeasibilityError::Singular), Err(FeasibilityError::Singular)) => singular += 1,
                    (a, b) => panic!("{name} {limits:?} at {p:?}: closed form {a:?} vs LP {b:?}"),
                }
            }
            eprintln!(
                "{name} {limits:?}: {feasible} feasible, {infeasible} infeasible ({max_bound} by the max \
                 alone), {near} near zero, {singular} singular of {}",
                points.len()
            );
            if limits.max < 100.0 {
                assert!(max_bound > 0, "{name} {limits:?}: the tight max must decide some poses");
            }
            assert!(
                feasible > 0 && infeasible > 0,
                "{name} {limits:?}: grid must hold both verdicts"
            );
            assert!(near <= 2, "{name} {limits:?}: {near} near-zero margins");
            assert_eq!(singular, 0, "{name} {limits:?}: the grid avoids singularities");
        }
    }
    eprintln!("largest relative margin difference closed form vs LP: {worst:e}");
}

/// The one boundary: both solvers as `dyn TensionSolver`, driven by the
/// same code (`margin_at` at positions of P, one solver reused across the
/// poses, as the workspace and the optimiser drive them), agree on every
/// pose of a set: the margin to the LP's tolerance, the verdict, and which
/// poses are singular (on plane Pi, first and last, so both must recover).
#[test]
fn both_solvers_behind_the_trait_agree() {
    for (name, design) in designs() {
        let set = wrench_set(&design);
        let on_plane = design.a_star().iter().sum::<Vec3>() / 3.0;
        let mut poses = vec![on_plane];
        poses.extend(grid(&design).into_iter().step_by(5));
        poses.push(on_plane);
        for limits in LIMITS.into_iter().chain([TensionLimits::default()]) {
            let mut solvers: [(&str, Box<dyn TensionSolver>); 2] = [
                ("closed form", Box::new(ClosedForm::new(&set, limits))),
                ("clarabel", Box::new(ClarabelSolver::new(&set, limits))),
            ];
            let (mut feasible, mut infeasible, mut singular) = (0, 0, 0);
            for p in &poses {
                let [a, b] = solvers.each_mut().map(|(_, s)| margin_at(s.as_mut(), &design, p));
                match (a, b) {
                    (Ok(a), Ok(b)) => {
                        let scale = a.abs().max(1.0);
                        assert!(
                            (a - b).abs() <= MARGIN_TOL * scale,
                            "{name} {limits:?} at {p:?}: {} {a} vs {} {b}",
                            solvers[0].0,
                            solvers[1].0
                        );
                        if a.abs() > MARGIN_TOL * scale {
                            assert_eq!(a >= 0.0, b >= 0.0, "{name} {limits:?} at {p:?}: verdicts differ");
                            if a >= 0.0 {
                                feasible += 1;
                            } else {
                                infeasible += 1;
                            }
                        }
                    }
                    (Err(FeasibilityError::Singular), Err(FeasibilityError::Singular)) => singular += 1,
                    (a, b) => panic!("{name} {limits:?} at {p:?}: {a:?} vs {b:?}"),
                }
            }
            assert_eq!(singular, 2, "{name} {limits:?}: the two poses on plane Pi");
            assert!(
                feasible > 0 && infeasible > 0,
                "{name} {limits:?}: {feasible} feasible, {infeasible} infeasible of {}",
                poses.len()
            );
        }
    }
}

/// ClosedForm's X f_k equals solving M tau_k = w_k vertex by vertex, and
/// the tensions really solve the statics.
#[test]
fn closed_form_equals_per_vertex_solves() {
    for (name, design) in designs() {
        let set = wrench_set(&design);
        for limits in LIMITS {
            let mut cf = ClosedForm::new(&set, limits);
            for p in grid(&design).iter().step_by(7) {
                let m = m_at(&design, p);
                let mut t = f64::INFINITY;
                for w in set.vertex_wrenches() {
                    let tau = solve_tensions(&m, &w).expect("non-singular");
                    let residual = (m * tau - w).norm();
                    assert!(residual <= 1e-9 * w.norm(), "{name} at {p:?}: residual {residual:e}");
                    t = t.min(margin_from_tensions(&tau.into(), &limits));
                }
                let a = cf.margin(&m).unwrap();
                assert!((a - t).abs() <= 1e-10 * t.abs().max(1.0), "{name} at {p:?}: {a} vs {t}");
            }
        }
    }
}

/// (b) the |c_i| shortcut from J_p equals the vertex enumeration.
#[test]
fn margin_from_jp_matches_closed_form() {
    let mut worst: f64 = 0.0;
    for (name, design) in designs() {
        let set = wrench_set(&design);
        for limits in LIMITS.into_iter().chain([TensionLimits::default()]) {
            let mut cf = ClosedForm::new(&set, limits);
            for p in &grid(&design) {
                let j_p = evaluate(&design, p).jacobian.j_p.expect("J_p finite on the grid");
                let a = cf.margin(&m_at(&design, p)).expect("non-singular");
                let b = closed_form_margin_from_jp(&j_p, &set, &limits);
                let diff = (a - b).abs() / a.abs().max(1.0);
                worst = worst.max(diff);
                assert!(diff <= 1e-9, "{name} {limits:?} at {p:?}: {a} vs {b}");
            }
        }
    }
    eprintln!("largest relative difference, J_p shortcut vs closed form: {worst:e}");
}

/// (c) gravity only, default limits: t = min_i tau_i and t > 0 iff in_sew.
#[test]
fn gravity_only_margin_is_smallest_tension() {
    for (name, design) in designs() {
        let set = WrenchSet::gravity_only(design.mass(), design.gravity());
        let limits = TensionLimits::default();
        let mut cf = ClosedForm::new(&set, limits);
        let mut lp = ClarabelSolver::new(&set, limits);
        assert_eq!(lp.vertices(), 1);
        let (mut inside, mut outside, mut near) = (0, 0, 0);
        for p in &grid(&design) {
            let pose = evaluate(&design, p);
            let tau = pose.tensions.expect("non-singular on the grid");
            let smallest = tau.iter().copied().fold(f64::INFINITY, f64::min);
            let m = m_at(&design, p);
            let t = cf.margin(&m).expect("non-singular");
            let scale = t.abs().max(1.0);
            assert!(
                (t - smallest).abs() <= 1e-9 * scale,
                "{name} at {p:?}: {t} vs {smallest}"
            );
            let t_lp = lp.margin(&m).expect("LP solves");
            assert!(
                (t - t_lp).abs() <= MARGIN_TOL * scale,
                "{name} at {p:?}: {t} vs LP {t_lp}"
            );
            if t.abs() <= 1e-9 * scale {
                near += 1;
                continue;
            }
            assert_eq!(t > 0.0, pose.in_sew, "{name} at {p:?}: t = {t}");
            if pose.in_sew {
                inside += 1;
            } else {
                outside += 1;
            }
        }
        assert!(
            inside > 0 && outside > 0,
            "{name}: {inside} in the SEW, {outside} outside"
        );
        assert_eq!(near, 0, "{name}");
    }
}

/// (d) a singular M is an error from both solvers, never a panic or NaN.
#[test]
fn singular_m_is_an_error() {
    for (name, design) in designs() {
        let set = wrench_set(&design);
        // the centroid of A*_12, A*_34, A*_56 lies on the plane Pi
        let on_plane = design.a_star().iter().sum::<Vec3>() / 3.0;
        let m = m_at(&design, &on_plane);
        for limits in LIMITS.into_iter().chain([TensionLimits::default()]) {
            assert_eq!(
                ClosedForm::new(&set, limits).margin(&m),
                Err(FeasibilityError::Singular),
                "{name}"
            );
            let mut lp = ClarabelSolver::new(&set, limits);
            assert_eq!(lp.margin(&m), Err(FeasibilityError::Singular), "{name}");
            // the solver still works at a regular pose afterwards
            let regular = m_at(&design, &(Vec3::new(0.0, 0.0, -0.8) / design.unit().metres()));
            let t = lp.margin(&regular).expect("regular pose");
            let t_cf = ClosedForm::new(&set, limits).margin(&regular).unwrap();
            assert!(
                (t - t_cf).abs() <= MARGIN_TOL * t_cf.abs().max(1.0),
                "{name}: {t} vs {t_cf}"
            );
        }
        assert!(is_numerically_singular(&m), "{name}");
        assert!(is_numerically_singular(&Matrix6::zeros()));
        let mut nan = m_at(&design, &(Vec3::new(0.0, 0.0, -0.8) / design.unit().metres()));
        nan[(2, 3)] = f64::NAN;
        assert!(is_numerically_singular(&nan));
        assert_eq!(
            ClarabelSolver::new(&set, LIMITS[0])
                .with_singularity_check(false)
                .margin(&nan),
            Err(FeasibilityError::Singular)
        );
    }
    // the LP itself, without the pre-check, at an exactly singular M
    // (midpoint reference design at p = 0: every cable horizontal, the z
    // row of M is zero, so M tau = (.., .., m g, 0, 0, 0) has no solution)
    let design = reference_design(Vec3::zeros());
    let m = m_at(&design, &Vec3::zeros());
    assert!(m.row(2).iter().all(|&v| v == 0.0));
    let set = wrench_set(&design);
    for limits in LIMITS.into_iter().chain([TensionLimits::default()]) {
        let mut lp = ClarabelSolver::new(&set, limits).with_singularity_check(false);
        match lp.margin(&m) {
            Err(_) => {}
            Ok(t) => panic!("singular M gave a margin {t}"),
        }
    }
}

/// Approaching the singular plane Pi (distance 1e-2 down to 1e-12 of the
/// design size, from both sides): both solvers give Ok on the same poses
/// and agree there, or both say Singular; never a panic or NaN.
#[test]
fn near_singular_poses_are_consistent() {
    let (mut ok, mut singular, mut worst) = (0, 0, 0.0_f64);
    for (name, design) in designs() {
        let set = wrench_set(&design);
        let s = 1.0 / design.unit().metres();
        let centre = design.a_star().iter().sum::<Vec3>() / 3.0;
        for limits in LIMITS.into_iter().chain([TensionLimits::default()]) {
            let mut cf = ClosedForm::new(&set, limits);
            let mut lp = ClarabelSolver::new(&set, limits);
            for k in 0..41 {
                let eps = 10f64.powf(-2.0 - 0.25 * k as f64);
                for (x, y) in [(0.1, 0.2), (-0.3, 0.05), (0.0, 0.0), (0.5, -0.5)] {
                    for side in [-1.0, 1.0] {
                        let p = centre + Vec3::new(x, y, side * eps) * s;
                        let m = m_at(&design, &p);
                        match (cf.margin(&m), lp.margin(&m)) {
                            (Ok(a), Ok(b)) => {
                                assert!(a.is_finite() && b.is_finite());
                                let diff = (a - b).abs() / a.abs().max(1.0);
                                worst = worst.max(diff);
                                assert!(diff <= MARGIN_TOL, "{name} {limits:?} at {p:?}: {a} vs {b}");
                                ok += 1;
                            }
                            (Err(FeasibilityError::Singular), Err(FeasibilityError::Singular)) => singular += 1,
                            (a, b) => panic!("{name} {limits:?} at {p:?} (eps {eps:e}): {a:?} vs {b:?}"),
                        }
                    }
                }
            }
        }
    }
    eprintln!("near plane Pi: {ok} solved, {singular} singular, largest relative difference {worst:e}");
    assert!(ok > 0 && singular > 0);
}

/// The LP's two routes agree on every test grid: the small LP on the row
/// the LU finds binding (the default) and the full LP over every vertex
/// (`with_full_lp`), to the LP's tolerance; the default decides almost
/// every pose with the small LP, `with_full_lp` none.
#[test]
fn small_and_full_lp_agree() {
    let mut worst: f64 = 0.0;
    for (name, design) in designs() {
        let points = grid(&design);
        let set = wrench_set(&design);
        for limits in LIMITS.into_iter().chain([TensionLimits::default()]) {
            let mut small = ClarabelSolver::new(&set, limits);
            let mut full = ClarabelSolver::new(&set, limits).with_full_lp();
            let mut solved = 0;
            // every third point: the full LP is the slow one
            for p in points.iter().step_by(3) {
                let m = m_at(&design, p);
                match (small.margin(&m), full.margin(&m)) {
                    (Ok(a), Ok(b)) => {
                        let diff = (a - b).abs() / b.abs().max(1.0);
                        worst = worst.max(diff);
                        assert!(diff <= MARGIN_TOL, "{name} {limits:?} at {p:?}: small {a} vs full {b}");
                        solved += 1;
                    }
                    (a, b) => assert_eq!(a, b, "{name} {limits:?} at {p:?}"),
                }
            }
            let (by_small, by_full) = small.decided();
            assert!(solved > 0 && by_small + by_full == solved as u64);
            assert!(
                by_full * 100 <= by_small,
                "{name} {limits:?}: {by_full} poses by the full LP"
            );
            assert_eq!(full.decided(), (0, solved as u64));
        }
    }
    eprintln!("largest relative difference small vs full LP: {worst:e}");
}
