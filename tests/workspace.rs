//! End-to-end tests of the workspace layer (`cspr workspace`, `cspr profile`,
//! `cspr map`) against independent evaluations written here.
//!
//! Every reference value is computed in this file: by brute force with the
//! exact reference path `cspr::pose::evaluate` (never the workspace kernel or
//! the summary code), by closed forms derived in the comments, or by a
//! fixed-seed Monte-Carlo estimate. No expected number is hard-coded except
//! those closed forms.

mod common;
use common::{manifest, num, parse_report, read_json, run, show, text, write_json};

use std::ffi::OsStr;
use std::path::{Path, PathBuf};

use cspr::design::{Design, Vec3};
use cspr::pose::{evaluate, PoseResult};
use cspr::spec::DesignSpec;
use serde_json::{json, Value};
use tempfile::TempDir;

/// Relative tolerance of kernel-vs-reference comparisons (the workspace kernel
/// is a different formula from `evaluate`; they agree to ~1e-12).
const REL: f64 = 1e-9;

// ------------------------------------------------------------------ helpers

/// Run, require exit code 0 and an empty stderr, return stdout.
fn run_ok<S: AsRef<OsStr>>(args: &[S]) -> String {
    let out = run(args);
    assert_eq!(
        out.status.code(),
        Some(0),
        "cspr {} failed\nstderr: {}",
        show(args),
        text(&out.stderr)
    );
    // a design whose cables cross in the region analysed says so (tests of
    // that warning are in tests/interference.rs); nothing else is expected
    let stderr = text(&out.stderr);
    let rest: Vec<&str> = stderr
        .lines()
        .filter(|l| !(l.starts_with("warning: ") && l.contains(": cables ") && l.contains(" cross ")))
        .collect();
    assert!(rest.is_empty(), "cspr {}: stderr not empty: {stderr}", show(args));
    String::from_utf8(out.stdout).expect("stdout is UTF-8")
}

fn run_json<S: AsRef<OsStr>>(args: &[S]) -> Value {
    parse_report(&run_ok(args))
}

fn count(v: &Value, at: &str) -> usize {
    v.as_u64()
        .unwrap_or_else(|| panic!("{at}: expected a count, found {v}")) as usize
}

fn vec3(v: &Value, at: &str) -> [f64; 3] {
    let a = v
        .as_array()
        .unwrap_or_else(|| panic!("{at}: expected [x, y, z], found {v}"));
    assert_eq!(a.len(), 3, "{at}");
    [num(&a[0], at), num(&a[1], at), num(&a[2], at)]
}

/// |got - want| <= rel * max(|got|, |want|); returns the relative error.
fn assert_close(got: f64, want: f64, rel: f64, what: &str) -> f64 {
    let err = (got - want).abs();
    let tol = rel * got.abs().max(want.abs());
    assert!(
        err <= tol,
        "{what}: got {got:e}, want {want:e} (error {err:e} > {tol:e} = {rel:e} relative)"
    );
    if err == 0.0 {
        0.0
    } else {
        err / got.abs().max(want.abs())
    }
}

/// The library's view of a design file (validated exactly as the CLI does).
fn load(path: &Path) -> Design {
    let spec = DesignSpec::from_file(path).unwrap_or_else(|e| panic!("{e}"));
    Design::from_spec(&spec, &path.display().to_string()).unwrap_or_else(|e| panic!("{e}"))
}

fn smallest(tau: &[f64; 6]) -> f64 {
    tau.iter().copied().fold(f64::INFINITY, f64::min)
}

/// Nearest-rank 95th percentile, by sorting: the ceil(0.95 n)-th smallest.
fn p95_by_sorting(values: &[f64]) -> f64 {
    let mut v = values.to_vec();
    v.sort_by(f64::total_cmp);
    let rank = (0.95 * v.len() as f64).ceil() as usize;
    v[rank.max(1) - 1]
}

/// A box sampled by inclusive linspaces (n = 1: the min value), x fastest,
/// written here from the documented rule rather than taken from cspr.
/// The grid-size limit as the error message writes it.
fn max_points() -> &'static str {
    Box::leak(cspr::defaults::MAX_GRID_POINTS.to_string().into_boxed_str())
}

#[derive(Debug, Clone, Copy)]
struct BoxGrid {
    min: [f64; 3],
    max: [f64; 3],
    n: [usize; 3],
}

impl BoxGrid {
    fn len(&self) -> usize {
        self.n.iter().product()
    }

    fn value(&self, k: usize, i: usize) -> f64 {
        let n = self.n[k];
        if n == 1 {
            self.min[k]
        } else if i == n - 1 {
            self.max[k]
        } else {
            self.min[k] + (self.max[k] - self.min[k]) * i as f64 / (n - 1) as f64
        }
    }

    fn point(&self, i: usize) -> Vec3 {
        let [nx, ny, _] = self.n;
        Vec3::new(
            self.value(0, i % nx),
            self.value(1, (i / nx) % ny),
            self.value(2, i / (nx * ny)),
        )
    }

    fn spacing(&self, k: usize) -> f64 {
        (self.max[k] - self.min[k]) / (self.n[k] - 1) as f64
    }

    /// Trapezoidal weight of point i: 1/2 for each axis on which it lies on a
    /// face of the box (its cell is half inside), so that the weights times
    /// the cell volume add up to the box volume.
    fn weight(&self, i: usize) -> f64 {
        let [nx, ny, _] = self.n;
        let idx = [i % nx, (i / nx) % ny, i / (nx * ny)];
        (0..3)
            .map(|k| {
                if self.n[k] > 1 && (idx[k] == 0 || idx[k] + 1 == self.n[k]) {
                    0.5
                } else {
                    1.0
                }
            })
            .product()
    }

    fn volume(&self) -> f64 {
        (0..3).map(|k| self.max[k] - self.min[k]).product()
    }

    fn flag(&self) -> String {
        let [a, b, c] = self.min;
        let [d, e, f] = self.max;
        format!("--box={a},{b},{c},{d},{e},{f}")
    }

    fn n_flag(&self) -> String {
        format!("--n={},{},{}", self.n[0], self.n[1], self.n[2])
    }

    fn spec(&self) -> Value {
        json!({"box": {"min": self.min, "max": self.max}, "points_per_axis": self.n})
    }
}

/// Evaluate every grid point with the reference path (two threads).
fn evaluate_all(design: &Design, points: &[Vec3]) -> Vec<PoseResult> {
    let half = points.len() / 2;
    std::thread::scope(|s| {
        let a = s.spawn(|| points[..half].iter().map(|p| evaluate(design, p)).collect::<Vec<_>>());
        let mut b: Vec<PoseResult> = points[half..].iter().map(|p| evaluate(design, p)).collect();
        let mut out = a.join().unwrap();
        out.append(&mut b);
        out
    })
}

/// Offset of P inside the platform for the general design (mm): every b_i
/// moves by -OFFSET and every a_i stays, so a_i - b_i moves by +OFFSET, the
/// parallelograms (a_j - a_i = b_j - b_i) are untouched and P is no longer the
/// midpoint of any segment B_iB_j (b_i + b_j = -2 OFFSET != 0).
const OFFSET: [f64; 3] = [12.5, -17.25, 9.75];

/// The design of `file` without its optional workspace, tension_limits and
/// wrench_set sections (so the tests do not depend on what a shipped file
/// carries beyond the geometry).
fn geometry_only(file: &str) -> Value {
    let mut d = read_json(&manifest(file));
    for key in ["workspace", "tension_limits", "wrench_set"] {
        d.as_object_mut().unwrap().remove(key);
    }
    d
}

/// The prototype's geometry with known-good workspace, tension_limits and
/// wrench_set sections.
fn prototype_with_sections() -> Value {
    let mut d = geometry_only("designs/prototype-mm.json");
    d["workspace"] = json!({"box": {"min": [-700.0, -700.0, -1600.0], "max": [700.0, 700.0, -200.0]},
                            "points_per_axis": [15, 15, 8]});
    d["tension_limits"] = json!({"min": 1.0, "max": 60.0});
    d["wrench_set"] = json!({"payload": [0.0, 1.0], "acceleration": [1.0, 1.0, 2.0]});
    d
}

/// A GENERAL (non-midpoint) design in millimetres: the `asymmetric-mm` reference case
/// (a midpoint design) with P moved off the segment midpoints by OFFSET.
fn general_design_json() -> Value {
    let mut d = geometry_only("tests/cases/asymmetric-mm/design.json");
    let shifted: Vec<Value> = d["attachment_points"]
        .as_array()
        .unwrap()
        .iter()
        .map(|b| {
            let b = vec3(b, "attachment_points");
            json!([b[0] - OFFSET[0], b[1] - OFFSET[1], b[2] - OFFSET[2]])
        })
        .collect();
    d["attachment_points"] = Value::Array(shifted);
    d["name"] = json!("asymmetric_shifted_mm");
    d
}

/// The centroid of the pair exit points A*_k (it lies on plane Pi, so P there
/// is actuation-singular).
fn a_star_centroid(design: &Design) -> Vec3 {
    design.a_star().iter().sum::<Vec3>() / 3.0
}

/// Box around the general design: x, y centred on the A* centroid c with an
/// odd count (the middle node is c up to rounding), z from c_z - 1800 up to
/// c_z exactly (the top layer contains c: one actuation-singular node). The
/// SEW is partial: points outside the exit-point triangle are out.
fn general_box(design: &Design) -> BoxGrid {
    let c = a_star_centroid(design);
    BoxGrid {
        min: [c.x - 1300.0, c.y - 1300.0, c.z - 1800.0],
        max: [c.x + 1300.0, c.y + 1300.0, c.z],
        n: [27, 27, 19],
    }
}

/// The general design with its workspace section, written to `dir`.
fn write_general_design(dir: &Path) -> (PathBuf, Design, BoxGrid) {
    let plain = write_json(dir, "general-plain.json", &general_design_json());
    let design = load(&plain);
    assert!(!design.midpoint(), "the shifted design must be general");
    let grid = general_box(&design);
    let mut d = general_design_json();
    d["workspace"] = grid.spec();
    let path = write_json(dir, "general.json", &d);
    (path, design, grid)
}

fn stats_of(v: &Value, at: &str) -> [f64; 3] {
    [
        num(&v["mean"], &format!("{at}.mean")),
        num(&v["p95"], &format!("{at}.p95")),
        num(&v["max"], &format!("{at}.max")),
    ]
}

fn assert_position(got: &Value, want: &Vec3, scale: f64, what: &str) {
    let g = vec3(got, what);
    for k in 0..3 {
        assert!(
            (g[k] - want[k]).abs() <= 1e-12 * scale,
            "{what}: got {g:?}, want {want:?}"
        );
    }
}

// ------------------------------------------- 1. summary vs brute force

/// `cspr workspace` on a general design in mm with a partial SEW and one
/// actuation-singular node, against `evaluate` at every grid point.
#[test]
fn workspace_summary_matches_brute_force_on_a_general_design() {
    let dir = TempDir::new().unwrap();
    let (path, design, grid) = write_general_design(dir.path());
    let out = dir.path().join("summary.json");
    run_ok(&[
        OsStr::new("workspace"),
        path.as_os_str(),
        OsStr::new("--out"),
        out.as_os_str(),
    ]);
    let r = parse_report(&std::fs::read_to_string(&out).unwrap());

    // brute force with the reference path
    let points: Vec<Vec3> = (0..grid.len()).map(|i| grid.point(i)).collect();
    let results = evaluate_all(&design, &points);
    let (mut actuation, mut constraint) = (0, 0);
    let (mut sp, mut sr) = (Vec::new(), Vec::new());
    let mut worst_p: Option<(f64, usize)> = None;
    let mut worst_r: Option<(f64, usize)> = None;
    let mut min_margin: Option<(f64, usize)> = None;
    let mut near_zero = 0;
    let mut sew_weight = 0.0;
    for (i, res) in results.iter().enumerate() {
        if res.singular.actuation {
            actuation += 1;
            continue;
        }
        if res.singular.constraint {
            constraint += 1;
            continue;
        }
        let tau = res.tensions.expect("tensions at a regular pose");
        let t = smallest(&tau);
        if t.abs() <= 1e-9 * design.weight() {
            near_zero += 1;
        }
        if min_margin.is_none_or(|(m, _)| t < m) {
            min_margin = Some((t, i));
        }
        if res.in_sew {
            sew_weight += grid.weight(i);
            let p = res.position_indices.expect("finite J_p in the SEW").sigma;
            let q = res.rotation_indices.expect("finite J_r in the SEW").sigma;
            sp.push(p);
            sr.push(q);
            if worst_p.is_none_or(|(m, _)| p > m) {
                worst_p = Some((p, i));
            }
            if worst_r.is_none_or(|(m, _)| q > m) {
                worst_r = Some((q, i));
            }
        }
    }
    let in_sew = sp.len();
    let n = grid.len();
    // the comparison is only exact-count safe without borderline points
    assert_eq!(near_zero, 0, "grid has points with a tension within 1e-9 mg of 0");
    // the grid is a real test: partial SEW, at least one singular node
    assert!(
        in_sew > 0 && in_sew + actuation + constraint < n,
        "SEW not partial: {in_sew} of {n}"
    );
    assert!(actuation >= 1, "the A* centroid node should be actuation-singular");

    assert_eq!(count(&r["points"], "points"), n);
    assert_eq!(count(&r["in_sew"], "in_sew"), in_sew);
    assert_eq!(count(&r["singular"]["actuation"], "actuation"), actuation);
    assert_eq!(count(&r["singular"]["constraint"], "constraint"), constraint);
    assert_eq!(count(&r["unsolved"], "unsolved"), 0);
    assert!(r["wrench_feasible"].is_null(), "no limits / wrench set given");
    assert_close(
        num(&r["sew_fraction"], "sew_fraction"),
        in_sew as f64 / n as f64,
        1e-15,
        "sew_fraction",
    );
    let cell: f64 = (0..3).map(|k| grid.spacing(k)).product();
    let mut worst_rel = assert_close(
        num(&r["sew_volume"], "sew_volume"),
        sew_weight * cell,
        REL,
        "sew_volume",
    );

    let mean = |v: &[f64]| v.iter().sum::<f64>() / v.len() as f64;
    let max = |v: &[f64]| v.iter().copied().fold(f64::NEG_INFINITY, f64::max);
    for (key, values) in [("sigma_p", &sp), ("sigma_r", &sr)] {
        let [m, p, x] = stats_of(&r[key], key);
        worst_rel = worst_rel.max(assert_close(m, mean(values), REL, &format!("{key}.mean")));
        worst_rel = worst_rel.max(assert_close(p, p95_by_sorting(values), REL, &format!("{key}.p95")));
        worst_rel = worst_rel.max(assert_close(x, max(values), REL, &format!("{key}.max")));
    }
    let scale = grid.max.iter().chain(&grid.min).fold(0.0_f64, |m, v| m.max(v.abs()));
    for (key, worst) in [("worst_sigma_p", worst_p), ("worst_sigma_r", worst_r)] {
        let (v, i) = worst.unwrap();
        worst_rel = worst_rel.max(assert_close(num(&r[key]["value"], key), v, REL, key));
        assert_position(&r[key]["position"], &points[i], scale, key);
    }
    let (m, i) = min_margin.unwrap();
    worst_rel = worst_rel.max(assert_close(
        num(&r["min_tension_margin"], "min_tension_margin"),
        m,
        REL,
        "min_tension_margin",
    ));
    assert_position(&r["min_tension_margin_at"], &points[i], scale, "min_tension_margin_at");
    eprintln!(
        "summary: {n} points, {in_sew} in SEW, {actuation} actuation-singular, min margin {m:e} N at {:?}; \
         largest relative difference from the brute force {worst_rel:e}",
        points[i]
    );
}

// ------------------------------------------- 2. Clarabel vs closed form

/// Tension limits and wrench set of the Clarabel comparison on the general
/// design (2.5 kg): min 1 N, max 80 N, payload 0..1.5 kg, |a| <= (1.5, 1, 2).
const LIMITS: (f64, f64) = (1.0, 80.0);
const PAYLOAD: [f64; 2] = [0.0, 1.5];
const ACCELERATION: [f64; 3] = [1.5, 1.0, 2.0];

/// The margin t of a pose computed here: for every vertex of the wrench set
/// (payload endpoint dm, acceleration signs s) the force the cables supply is
/// f = (m + dm)(s_x a_x, s_y a_y, g + s_z a_z) with zero moment (centre of
/// mass at P), so the tensions are tau = M^-1 [f; 0] = J^T [f; 0] = J_p^T f
/// (J = M^-T from `evaluate`); t = min over vertices and cables of
/// min(tau_i - min, max - tau_i). None at a singular pose.
fn margin_by_vertices(
    design: &Design,
    res: &PoseResult,
    limits: (f64, f64),
    payload: [f64; 2],
    acc: [f64; 3],
) -> Option<f64> {
    if res.singular.any() {
        return None;
    }
    let jp = res.jacobian.j_p?;
    let mut t = f64::INFINITY;
    for dm in payload {
        for sx in [-1.0, 1.0] {
            for sy in [-1.0, 1.0] {
                for sz in [-1.0, 1.0] {
                    let f = nalgebra::Vector3::new(sx * acc[0], sy * acc[1], design.gravity() + sz * acc[2])
                        * (design.mass() + dm);
                    let tau = jp.transpose() * f;
                    for &x in tau.iter() {
                        t = t.min(x - limits.0).min(limits.1 - x);
                    }
                }
            }
        }
    }
    Some(t)
}

struct SolverCase {
    name: &'static str,
    path: PathBuf,
    grid: BoxGrid,
    limits: (f64, f64),
    payload: [f64; 2],
    acc: [f64; 3],
}

fn compare_solvers(case: &SolverCase) {
    let design = load(&case.path);
    let base = [
        case.path.as_os_str().to_owned(),
        case.grid.flag().into(),
        case.grid.n_flag().into(),
    ];
    let mut cf_args = vec!["workspace".into()];
    cf_args.extend(base.iter().cloned());
    let mut lp_args = cf_args.clone();
    lp_args.push("--tension-solver".into());
    lp_args.push("clarabel".into());
    let cf = run_json(&cf_args);
    let lp = run_json(&lp_args);
    assert_eq!(cf["tension_solver"], "closed-form");
    assert_eq!(lp["tension_solver"], "clarabel");
    assert_eq!(
        count(&lp["unsolved"], "unsolved"),
        0,
        "{}: Clarabel left points unsolved",
        case.name
    );

    // margins computed here, at every grid point
    let points: Vec<Vec3> = (0..case.grid.len()).map(|i| case.grid.point(i)).collect();
    let results = evaluate_all(&design, &points);
    let margins: Vec<f64> = results
        .iter()
        .filter_map(|r| margin_by_vertices(&design, r, case.limits, case.payload, case.acc))
        .collect();
    let feasible = margins.iter().filter(|&&t| t >= 0.0).count();
    let near = margins.iter().filter(|&&t| t.abs() < 1e-6).count();
    let lowest = margins.iter().copied().fold(f64::INFINITY, f64::min);
    assert!(
        feasible > 0 && feasible < margins.len(),
        "{}: need feasible and infeasible regular points: {feasible} of {}",
        case.name,
        margins.len()
    );
    let n_cf = count(&cf["wrench_feasible"], "wrench_feasible");
    let n_lp = count(&lp["wrench_feasible"], "wrench_feasible");
    assert!(
        n_cf.abs_diff(n_lp) <= near,
        "{}: closed form {n_cf} vs Clarabel {n_lp} feasible, only {near} points with |t| < 1e-6 N",
        case.name
    );
    assert!(
        n_cf.abs_diff(feasible) <= near,
        "{}: closed form {n_cf} vs vertex enumeration {feasible}",
        case.name
    );
    let (m_cf, m_lp) = (
        num(&cf["min_tension_margin"], "min_tension_margin"),
        num(&lp["min_tension_margin"], "min_tension_margin"),
    );
    assert!(
        (m_cf - m_lp).abs() <= 1e-6,
        "{}: min margin closed form {m_cf} vs Clarabel {m_lp}",
        case.name
    );
    assert_close(m_cf, lowest, REL, "min_tension_margin vs vertex enumeration");
    // everything that does not depend on the solver is identical
    for key in [
        "points",
        "in_sew",
        "singular",
        "sigma_p",
        "sigma_r",
        "worst_sigma_p",
        "worst_sigma_r",
    ] {
        assert_eq!(cf[key], lp[key], "{}: {key}", case.name);
    }
    eprintln!(
        "{}: {} points, {} regular, {feasible} feasible (closed form {n_cf}, Clarabel {n_lp}), {near} with |t| < 1e-6 N, \
         min margin {m_cf} vs {m_lp} (difference {:e} N)",
        case.name,
        points.len(),
        margins.len(),
        (m_cf - m_lp).abs()
    );
}

/// `--tension-solver clarabel` and the closed form agree on wrench-feasible
/// counts and the smallest margin, on a general and a midpoint design.
#[test]
fn clarabel_and_closed_form_agree_on_a_grid_with_limits_and_wrench_set() {
    let dir = TempDir::new().unwrap();
    let mut d = general_design_json();
    d["tension_limits"] = json!({"min": LIMITS.0, "max": LIMITS.1});
    d["wrench_set"] = json!({"payload": PAYLOAD, "acceleration": ACCELERATION});
    let general = write_json(dir.path(), "general-limits.json", &d);
    let c = a_star_centroid(&load(&general));
    // below plane Pi (away from its singularity), across the SEW boundary
    let grid = BoxGrid {
        min: [c.x - 1100.0, c.y - 1100.0, c.z - 1600.0],
        max: [c.x + 1100.0, c.y + 1100.0, c.z - 300.0],
        n: [12, 12, 10],
    };
    compare_solvers(&SolverCase {
        name: "general",
        path: general,
        grid,
        limits: LIMITS,
        payload: PAYLOAD,
        acc: ACCELERATION,
    });
    // the midpoint prototype with limits and a wrench set
    let spec = prototype_with_sections();
    let proto = write_json(dir.path(), "prototype.json", &spec);
    let lim = &spec["tension_limits"];
    let ws = &spec["wrench_set"];
    let payload = [num(&ws["payload"][0], "payload"), num(&ws["payload"][1], "payload")];
    compare_solvers(&SolverCase {
        name: "prototype",
        path: proto,
        grid: BoxGrid {
            min: [-700.0, -700.0, -1600.0],
            max: [700.0, 700.0, -200.0],
            n: [10, 10, 8],
        },
        limits: (num(&lim["min"], "min"), num(&lim["max"], "max")),
        payload,
        acc: vec3(&ws["acceleration"], "acceleration"),
    });
}

// ------------------------------------- 3. profile minima, closed form

// Closed form of sigma_p and sigma_r on the axis of the reference-m design.
//
// Geometry: A*_k = R (c_k, s_k, 0) with (c_k, s_k) = (cos t_k, sin t_k),
// t_k = 90, 210, 330 degrees, R = 1 m; b_(2k-1) = -b_(2k) = r T_k with the
// tangential unit vector T_k = (-s_k, c_k, 0), r = 0.1 m (midpoint design).
// P = (0, 0, -h), h > 0: l_k = A*_k - P = (R c_k, R s_k, h),
// rho = sqrt(R^2 + h^2) for every pair, e_k = l_k / rho.
//
// sigma_p. J_p = M_sup^-T S / 2 and (S s / 2) ranges over {-1, 0, 1}^3, so
// sigma_p = max |M_sup^-T u|_2 over the cube [-1, 1]^3, attained at a vertex
// (a convex function): u in {+-1}^3. v = M_sup^-T u solves M_sup^T v = u,
// i.e. e_k . v = u_k. u and -u tie; the 120-degree rotation about z maps pair
// k to pair k+1 and fixes P, so the three "one sign different" vectors tie:
// two branches.
//  (a) u = (1, 1, 1): v = (0, 0, v_z), h v_z / rho = 1, |v| = rho / h:
//      sigma_pa = sqrt(1 + R^2/h^2).
//  (b) u = (-1, 1, 1) (pair 1 at 90 degrees differs): the mirror x -> -x
//      swaps pairs 2 and 3 and fixes pair 1, so v_x = 0, and
//        R v_y + h v_z = -rho          (k = 1: c = 0, s = 1)
//       -R v_y / 2 + h v_z = rho       (k = 2, 3: s = -1/2)
//      give v_y = -4 rho / (3 R), v_z = rho / (3 h), |v| = (rho/3) sqrt(16/R^2 + 1/h^2):
//      sigma_pb = (1/3) sqrt(17 + R^2/h^2 + 16 h^2/R^2).
//  With q = h^2/R^2: sigma_pa^2 - sigma_pb^2 = -(8 / (9 q)) (2q - 1)(q + 1).
//  So sigma_p = sigma_pa (strictly decreasing in h) for h < R/sqrt2 and
//  sigma_pb for h > R/sqrt2, where sigma_pb increases (its own smooth minimum,
//  5/3 at h = R/2, lies where branch (a) is larger: sqrt5 > 5/3, hidden).
//  Minimum: a KINK at h = R/sqrt2 (z = -R/sqrt2), sigma_p = sqrt3.
//
// sigma_r. J_r = -A'^-T D / 2, A' = [pi_1, pi_3, pi_5], pi_k = e_k x b_k, and
// the same argument gives sigma_r = max |w|_2 over u in {+-1}^3 with
// pi_k . w = u_k. Here e_k x T_k = (-h c_k, -h s_k, R) / rho, so
// pi_k = (r / rho)(-h c_k, -h s_k, R).
//  (a) u = (1, 1, 1): w = (0, 0, w_z), (r/rho) R w_z = 1, |w| = rho / (r R):
//      sigma_ra = (1/r) sqrt(1 + h^2/R^2).
//  (b) u = (-1, 1, 1): w_x = 0, (r/rho)(-h w_y + R w_z) = -1 and
//      (r/rho)(h w_y / 2 + R w_z) = 1 give w_y = 4 rho / (3 r h),
//      w_z = rho / (3 r R), |w| = (rho / (3r)) sqrt(16/h^2 + 1/R^2):
//      sigma_rb = (1/(3r)) sqrt(17 + 16 R^2/h^2 + h^2/R^2).
//  sigma_ra^2 - sigma_rb^2 = (8 / (9 r^2 q)) (q - 2)(q + 1): sigma_r = sigma_rb
//  (decreasing for q < 4) below h = sqrt2 R and sigma_ra (increasing) above.
//  Minimum: a KINK at h = sqrt2 R (z = -sqrt2 R), sigma_r = sqrt3 / r (branch
//  (b)'s smooth minimum 5/(3r) at h = 2R is hidden under sqrt5 / r).
// (Duality: r sigma_r(h) = sigma_p(R^2 / h).)

fn sigma_p_branches(h: f64, big_r: f64) -> (f64, f64) {
    let (a, b) = (big_r * big_r / (h * h), h * h / (big_r * big_r));
    ((1.0 + a).sqrt(), (17.0 + a + 16.0 * b).sqrt() / 3.0)
}

fn sigma_r_branches(h: f64, big_r: f64, r: f64) -> (f64, f64) {
    let (a, b) = (big_r * big_r / (h * h), h * h / (big_r * big_r));
    ((1.0 + b).sqrt() / r, (17.0 + 16.0 * a + b).sqrt() / (3.0 * r))
}

/// Root of f on [lo, hi] (f(lo), f(hi) of opposite signs) by bisection to the
/// last bit.
fn bisect(f: impl Fn(f64) -> f64, mut lo: f64, mut hi: f64) -> f64 {
    let f_lo = f(lo);
    assert!(f_lo * f(hi) < 0.0, "no sign change on [{lo}, {hi}]");
    for _ in 0..200 {
        let mid = 0.5 * (lo + hi);
        if mid <= lo || mid >= hi {
            break;
        }
        if (f(mid) > 0.0) == (f_lo > 0.0) {
            lo = mid;
        } else {
            hi = mid;
        }
    }
    0.5 * (lo + hi)
}

/// R, r of the reference-m design, after checking the symmetry the closed
/// form assumes (equilateral A* triangle centred on the axis in z = 0,
/// midpoint pairs, horizontal tangential segments of equal length, all
/// oriented the same way round).
fn reference_radii(design: &Design) -> (f64, f64) {
    assert!(design.midpoint());
    let big_r = design.a_star().iter().map(|a| a.norm()).sum::<f64>() / 3.0;
    let r = design.b().iter().map(|b| b.norm()).sum::<f64>() / 6.0;
    let centroid = a_star_centroid(design);
    assert!(
        centroid.norm() <= 1e-14 * big_r,
        "A* centroid {centroid:?} off the axis"
    );
    for k in 0..3 {
        let a = design.a_star()[k];
        assert!((a.norm() - big_r).abs() <= 1e-14 * big_r && a.z.abs() <= 1e-15);
        let tangent = Vec3::z().cross(&a) / a.norm();
        let b = design.b()[2 * k];
        assert!((b - r * tangent).norm() <= 1e-14 * r, "pair {k}: b = {b:?}");
        assert!((design.b()[2 * k + 1] + b).norm() <= 1e-15);
        let next = design.a_star()[(k + 1) % 3];
        let angle = a.dot(&next) / (big_r * big_r);
        assert!((angle + 0.5).abs() <= 1e-14, "A* triangle not equilateral");
    }
    (big_r, r)
}

#[test]
fn profile_minima_match_closed_form_on_the_symmetric_axis() {
    let path = manifest("tests/cases/reference-m/design.json");
    let design = load(&path);
    let (big_r, r) = reference_radii(&design);
    let (z0, z1, n) = (-3.0, -0.05, 400);
    let p = run_json(&[
        "profile".as_ref(),
        path.as_os_str(),
        "--x".as_ref(),
        "0".as_ref(),
        "--y".as_ref(),
        "0".as_ref(),
        format!("--z-min={z0}").as_ref(),
        format!("--z-max={z1}").as_ref(),
        "--n".as_ref(),
        n.to_string().as_ref(),
    ]);
    let sp = |h: f64| {
        let (a, b) = sigma_p_branches(h, big_r);
        a.max(b)
    };
    let sr = |h: f64| {
        let (a, b) = sigma_r_branches(h, big_r, r);
        a.max(b)
    };

    // every sample against the closed form
    let samples = p["points"].as_array().expect("points");
    assert_eq!(samples.len(), n);
    let mut worst: f64 = 0.0;
    for (i, s) in samples.iter().enumerate() {
        let z = num(&s["z"], "z");
        let want_z = if i + 1 == n {
            z1
        } else {
            z0 + (z1 - z0) * i as f64 / (n - 1) as f64
        };
        assert!((z - want_z).abs() <= 1e-15, "sample {i}: z = {z}, want {want_z}");
        assert!(s["singularity"].is_null() && s["in_sew"] == true, "sample {i}: {s}");
        for (key, want) in [("sigma_p", sp(-z)), ("sigma_r", sr(-z))] {
            let got = num(&s[key], key);
            assert_close(got, want, 1e-12, &format!("{key} at z = {z}"));
            worst = worst.max((got - want).abs() / want);
        }
    }

    // the minima: kinks where the branches cross, found by bisection on the
    // difference of squares (independent of cspr's golden-section search)
    let h_p = bisect(
        |h| {
            let (a, b) = sigma_p_branches(h, big_r);
            a * a - b * b
        },
        0.2 * big_r,
        2.0 * big_r,
    );
    let h_r = bisect(
        |h| {
            let (a, b) = sigma_r_branches(h, big_r, r);
            a * a - b * b
        },
        0.2 * big_r,
        3.0 * big_r,
    );
    // ... and the algebra above: q = 1/2 and q = 2, values sqrt3 and sqrt3/r
    assert_close(h_p, big_r / 2f64.sqrt(), 1e-14, "sigma_p kink by bisection");
    assert_close(h_r, big_r * 2f64.sqrt(), 1e-14, "sigma_r kink by bisection");
    assert_close(sp(h_p), 3f64.sqrt(), 1e-14, "sigma_p at its kink");
    assert_close(sr(h_r), 3f64.sqrt() / r, 1e-14, "sigma_r at its kink");
    // kinks, not smooth minima: one branch falls into the point, the other
    // rises out of it, and each rising branch's smooth minimum is hidden
    let d = 1e-4 * big_r;
    assert!(sigma_p_branches(h_p - d, big_r).0 > sigma_p_branches(h_p, big_r).0);
    assert!(sigma_p_branches(h_p + d, big_r).1 > sigma_p_branches(h_p, big_r).1);
    assert!(sigma_p_branches(0.5 * big_r, big_r).0 > sigma_p_branches(0.5 * big_r, big_r).1);
    assert!(sigma_r_branches(h_r - d, big_r, r).1 > sigma_r_branches(h_r, big_r, r).1);
    assert!(sigma_r_branches(h_r + d, big_r, r).0 > sigma_r_branches(h_r, big_r, r).0);
    assert!(sigma_r_branches(2.0 * big_r, big_r, r).0 > sigma_r_branches(2.0 * big_r, big_r, r).1);

    let mp = &p["minimum_sigma_p"];
    let mr = &p["minimum_sigma_r"];
    let (zp, vp) = (
        num(&mp["z"], "minimum_sigma_p.z"),
        num(&mp["value"], "minimum_sigma_p.value"),
    );
    let (zr, vr) = (
        num(&mr["z"], "minimum_sigma_r.z"),
        num(&mr["value"], "minimum_sigma_r.value"),
    );
    eprintln!(
        "profile: samples within {worst:e}; sigma_p min z {zp} (want {}, rel {:e}) value {vp} (rel {:e}); \
         sigma_r min z {zr} (want {}, rel {:e}) value {vr} (rel {:e})",
        -h_p,
        (zp + h_p).abs() / h_p,
        (vp - sp(h_p)).abs() / sp(h_p),
        -h_r,
        (zr + h_r).abs() / h_r,
        (vr - sr(h_r)).abs() / sr(h_r)
    );
    assert_close(zp, -h_p, 1e-8, "minimum_sigma_p.z");
    assert_close(zr, -h_r, 1e-8, "minimum_sigma_r.z");
    // the reported value must be sigma_p at the reported z ...
    assert_close(vp, sp(-zp), 1e-12, "minimum_sigma_p.value vs closed form at its z");
    assert_close(vr, sr(-zr), 1e-12, "minimum_sigma_r.value vs closed form at its z");
    // ... and the minimum itself
    assert_close(vp, sp(h_p), 1e-10, "minimum_sigma_p.value");
    assert_close(vr, sr(h_r), 1e-10, "minimum_sigma_r.value");
}

// ------------------------------------------ 4. SEW volume convergence

/// SplitMix64: a small fixed-seed generator for the Monte-Carlo estimate.
struct SplitMix64(u64);

impl SplitMix64 {
    fn next_u64(&mut self) -> u64 {
        self.0 = self.0.wrapping_add(0x9E37_79B9_7F4A_7C15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        z ^ (z >> 31)
    }

    /// uniform in [0, 1)
    fn unit(&mut self) -> f64 {
        (self.next_u64() >> 11) as f64 / (1u64 << 53) as f64
    }
}

/// Monte-Carlo SEW volume of a box: (fraction of uniform points in the SEW by
/// `evaluate`) x box volume, and its standard error.
fn monte_carlo_sew_volume(design: &Design, grid: &BoxGrid, samples: usize, seed: u64) -> (f64, f64) {
    let mut rng = SplitMix64(seed);
    let points: Vec<Vec3> = (0..samples)
        .map(|_| {
            let u = [rng.unit(), rng.unit(), rng.unit()];
            Vec3::from_fn(|k, _| grid.min[k] + (grid.max[k] - grid.min[k]) * u[k])
        })
        .collect();
    let inside = evaluate_all(design, &points).iter().filter(|r| r.in_sew).count();
    let p = inside as f64 / samples as f64;
    let v = grid.volume();
    (p * v, v * (p * (1.0 - p) / samples as f64).sqrt())
}

/// The SEW volume of the grid's own per-node data with trapezoidal weights
/// (1/2 per axis for a node on a face of the box), from `--grid-out`: a
/// diagnostic printed when the volume checks fail.
fn trapezoid_volume(csv: &str, grid: &BoxGrid) -> f64 {
    let cell: f64 = (0..3).map(|k| grid.spacing(k)).product();
    let mut total = 0.0;
    for (i, line) in csv.lines().skip(1).enumerate() {
        if line.split(',').nth(6) != Some("true") {
            continue;
        }
        let idx = [i % grid.n[0], (i / grid.n[0]) % grid.n[1], i / (grid.n[0] * grid.n[1])];
        let w: f64 = (0..3)
            .map(|k| {
                if idx[k] == 0 || idx[k] + 1 == grid.n[k] {
                    0.5
                } else {
                    1.0
                }
            })
            .product();
        total += w * cell;
    }
    total
}

/// sew_volume at n = 9, 17, 33, 65 per axis over the prototype's own box
/// (the SEW crosses the box faces: 76 % of it is in the SEW) converges, and
/// its limit agrees with a Monte-Carlo estimate by `evaluate`.
///
/// The limit is taken as V_65 with the grid's error estimated by the last
/// refinement step |V_65 - V_33| (for a first-order method e_65 ~ e_33 / 2,
/// so e_65 ~ |V_65 - V_33|); the Monte-Carlo error is 3 standard errors.
#[test]
fn sew_volume_converges_to_the_monte_carlo_volume() {
    let dir = TempDir::new().unwrap();
    let path = manifest("designs/prototype-mm.json");
    let design = load(&path);
    let base = BoxGrid {
        min: [-700.0, -700.0, -1600.0],
        max: [700.0, 700.0, -200.0],
        n: [1, 1, 1],
    };
    let (mut volumes, mut trapezoid) = (Vec::new(), Vec::new());
    for n in [9, 17, 33, 65] {
        let grid = BoxGrid { n: [n, n, n], ..base };
        let csv = dir.path().join(format!("grid{n}.csv"));
        let mut grid_out = std::ffi::OsString::from("--grid-out=");
        grid_out.push(&csv);
        let r = run_json(&[
            "workspace".as_ref(),
            path.as_os_str(),
            grid.flag().as_ref(),
            grid.n_flag().as_ref(),
            grid_out.as_os_str(),
        ]);
        volumes.push(num(&r["sew_volume"], "sew_volume"));
        trapezoid.push(trapezoid_volume(&std::fs::read_to_string(&csv).unwrap(), &grid));
    }
    let (mc, se) = monte_carlo_sew_volume(&design, &base, 400_000, 0x5EED);
    let steps: Vec<f64> = volumes.windows(2).map(|w| (w[1] - w[0]).abs()).collect();
    let report = format!(
        "sew_volume at n = 9, 17, 33, 65: {volumes:?}, steps {steps:?}; Monte Carlo {mc:e} +- {se:e}; \
         the same grids with trapezoidal weights (half weight on box faces): {trapezoid:?}; box volume {:e}",
        base.volume()
    );
    eprintln!("{report}");
    assert!(mc > 0.0 && mc < base.volume(), "{report}");
    for w in steps.windows(2) {
        assert!(w[1] < w[0], "refinement steps do not shrink: {report}");
    }
    let (last, prev) = (volumes[3], volumes[2]);
    assert!(
        (last - prev).abs() < 0.03 * last,
        "last two differ by 3 % or more: {report}"
    );
    let grid_error = (last - prev).abs();
    assert!(
        (last - mc).abs() <= 3.0 * se + grid_error,
        "sew_volume limit {last:e} is {:e} from Monte Carlo {mc:e}, more than 3 SE ({:e}) + grid error ({grid_error:e}): {report}",
        (last - mc).abs(),
        3.0 * se
    );
}

/// A box entirely inside the SEW has SEW volume equal to the box volume, and
/// no grid may report more SEW volume than its box holds.
#[test]
fn sew_volume_of_a_box_inside_the_sew_is_the_box_volume() {
    let path = manifest("designs/prototype-mm.json");
    for n in [3, 5, 17] {
        let grid = BoxGrid {
            min: [-200.0, -200.0, -1200.0],
            max: [200.0, 200.0, -800.0],
            n: [n, n, n],
        };
        let r = run_json(&[
            "workspace".as_ref(),
            path.as_os_str(),
            grid.flag().as_ref(),
            grid.n_flag().as_ref(),
        ]);
        assert_eq!(
            count(&r["in_sew"], "in_sew"),
            grid.len(),
            "the box should be inside the SEW"
        );
        let v = num(&r["sew_volume"], "sew_volume");
        assert!(
            v <= grid.volume() * (1.0 + 1e-12),
            "n = {n}: sew_volume {v:e} exceeds the box volume {:e} ({:.3} x); in_sew x cell volume counts \
             every face node as a full cell",
            grid.volume(),
            v / grid.volume()
        );
        assert_close(v, grid.volume(), 1e-12, "sew_volume of a box inside the SEW");
    }
}

// ---------------------------------------------- 5. rejection paths

/// Run a command that must be rejected: exit code 1 (bad input data), nothing
/// on stdout, one message on stderr starting with "error:" and containing
/// every needle (the field and the value), and no output file (nor a
/// temporary one) left behind.
fn assert_rejected<S: AsRef<OsStr>>(args: &[S], out_dir: &Path, needles: &[&str]) {
    assert_rejected_with(args, out_dir, needles, 1)
}

/// [`assert_rejected`] for a usage error (a bad flag value, a missing
/// flag): exit code 2.
fn assert_usage_error<S: AsRef<OsStr>>(args: &[S], out_dir: &Path, needles: &[&str]) {
    assert_rejected_with(args, out_dir, needles, 2)
}

fn assert_rejected_with<S: AsRef<OsStr>>(args: &[S], out_dir: &Path, needles: &[&str], code: i32) {
    let before: Vec<_> = std::fs::read_dir(out_dir)
        .unwrap()
        .map(|e| e.unwrap().file_name())
        .collect();
    let out_file = out_dir.join("out.json");
    let mut full: Vec<std::ffi::OsString> = args.iter().map(|a| a.as_ref().to_owned()).collect();
    full.push("--out".into());
    full.push(out_file.clone().into());
    let o = run(&full);
    let err = text(&o.stderr);
    assert_eq!(
        o.status.code(),
        Some(code),
        "cspr {}: exit code\nstderr: {err}",
        show(&full)
    );
    assert!(
        o.stdout.is_empty(),
        "cspr {}: stdout not empty: {}",
        show(&full),
        text(&o.stdout)
    );
    assert!(err.starts_with("error:"), "cspr {}: stderr {err:?}", show(&full));
    assert_eq!(
        err.trim_end().lines().count(),
        1,
        "cspr {}: one line expected: {err}",
        show(&full)
    );
    for n in needles {
        assert!(
            err.contains(n),
            "cspr {}: message does not name {n:?}: {err}",
            show(&full)
        );
    }
    assert!(!out_file.exists(), "cspr {}: output file written", show(&full));
    let after: Vec<_> = std::fs::read_dir(out_dir)
        .unwrap()
        .map(|e| e.unwrap().file_name())
        .collect();
    assert_eq!(
        before,
        after,
        "cspr {}: files appeared in the output folder",
        show(&full)
    );
}

type Edit = fn(&mut Value);

/// Bad workspace / tension_limits / wrench_set sections, each applied to the
/// prototype with good sections ([`prototype_with_sections`]), with what the
/// message must name.
fn bad_sections() -> Vec<(&'static str, Edit, Vec<&'static str>)> {
    vec![
        (
            "box min = max in z",
            |d| d["workspace"]["box"]["max"] = json!([700.0, 700.0, -1600.0]),
            vec!["workspace.box", "-1600"],
        ),
        (
            "box min > max in x",
            |d| d["workspace"]["box"]["min"] = json!([800.0, -700.0, -1600.0]),
            vec!["workspace.box", "800", "700"],
        ),
        (
            "box with 2 coordinates",
            |d| d["workspace"]["box"]["min"] = json!([-700.0, -700.0]),
            vec!["workspace.box.min", "found 2"],
        ),
        (
            "points_per_axis with a 0",
            |d| d["workspace"]["points_per_axis"] = json!([5, 0, 5]),
            vec!["workspace.points_per_axis[1]", "0 points"],
        ),
        (
            "points_per_axis with 2 entries",
            |d| d["workspace"]["points_per_axis"] = json!([5, 5]),
            vec!["workspace.points_per_axis", "found 2"],
        ),
        (
            "points_per_axis negative",
            |d| d["workspace"]["points_per_axis"] = json!([5, -3, 5]),
            vec!["workspace.points_per_axis[1]", "-3"],
        ),
        (
            "points_per_axis fractional",
            |d| d["workspace"]["points_per_axis"] = json!([5, 5, 2.5]),
            vec!["workspace.points_per_axis[2]", "2.5"],
        ),
        (
            "points_per_axis product over the limit",
            |d| {
                // 1000 x 1000 x (MAX / 1e6 + 1) > MAX_GRID_POINTS
                let nz = cspr::defaults::MAX_GRID_POINTS / 1_000_000 + 1;
                d["workspace"]["points_per_axis"] = json!([1000, 1000, nz]);
            },
            vec!["workspace.points_per_axis", "1000", max_points()],
        ),
        (
            "points_per_axis product overflowing usize",
            |d| d["workspace"]["points_per_axis"] = json!([4294967296u64, 4294967296u64, 2]),
            vec!["workspace.points_per_axis", "4294967296"],
        ),
        (
            "typo points_per_axes",
            |d| {
                let n = d["workspace"]
                    .as_object_mut()
                    .unwrap()
                    .remove("points_per_axis")
                    .unwrap();
                d["workspace"]["points_per_axes"] = n;
            },
            vec!["workspace", "points_per_axes"],
        ),
        (
            "tension_limits min < 0",
            |d| d["tension_limits"]["min"] = json!(-1.0),
            vec!["tension_limits.min", "-1"],
        ),
        (
            "tension_limits max = min",
            |d| d["tension_limits"] = json!({"min": 5.0, "max": 5.0}),
            vec!["tension_limits.max", "5"],
        ),
        (
            "tension_limits max < min",
            |d| d["tension_limits"] = json!({"min": 5.0, "max": 2.0}),
            vec!["tension_limits.max", "2"],
        ),
        (
            "payload [2, 1]",
            |d| d["wrench_set"]["payload"] = json!([2.0, 1.0]),
            vec!["wrench_set.payload", "[2, 1]"],
        ),
        (
            "payload negative",
            |d| d["wrench_set"]["payload"] = json!([-1.0, 1.0]),
            vec!["wrench_set.payload", "-1"],
        ),
        (
            "acceleration with 2 entries",
            |d| d["wrench_set"]["acceleration"] = json!([1.0, 1.0]),
            vec!["wrench_set.acceleration", "found 2"],
        ),
        (
            "acceleration negative",
            |d| d["wrench_set"]["acceleration"] = json!([1.0, -2.0, 1.0]),
            vec!["wrench_set.acceleration[1]", "-2"],
        ),
    ]
}

#[test]
fn bad_workspace_sections_are_rejected_by_every_command() {
    let dir = TempDir::new().unwrap();
    let out_dir = dir.path().join("out");
    std::fs::create_dir(&out_dir).unwrap();
    let good = prototype_with_sections();
    for (i, (what, edit, needles)) in bad_sections().into_iter().enumerate() {
        let mut d = good.clone();
        edit(&mut d);
        let path = write_json(dir.path(), &format!("bad{i}.json"), &d);
        let name = path.display().to_string();
        let mut needles = needles;
        needles.push(&name);
        eprintln!("rejecting: {what}");
        let p = path.as_os_str();
        assert_rejected(&[OsStr::new("workspace"), p], &out_dir, &needles);
        assert_rejected(
            &[OsStr::new("map"), p, "--z=-900".as_ref(), "--n=3,3".as_ref()],
            &out_dir,
            &needles,
        );
        assert_rejected(
            &[
                OsStr::new("profile"),
                p,
                "--x=0".as_ref(),
                "--y=0".as_ref(),
                "--z-min=-1600".as_ref(),
                "--z-max=-200".as_ref(),
            ],
            &out_dir,
            &needles,
        );
    }
    // no box anywhere (neither a workspace section nor --box)
    let mut d = good.clone();
    d.as_object_mut().unwrap().remove("workspace");
    let path = write_json(dir.path(), "nobox.json", &d);
    let name = path.display().to_string();
    assert_usage_error(
        &[OsStr::new("workspace"), path.as_os_str()],
        &out_dir,
        &["no workspace box", &name],
    );
    // a box from the command line but no grid size anywhere
    assert_usage_error(
        &[
            OsStr::new("workspace"),
            path.as_os_str(),
            "--box=-1,-1,-2,1,1,-1".as_ref(),
        ],
        &out_dir,
        &["no grid size", &name],
    );
}

#[test]
fn bad_command_line_values_are_rejected() {
    let dir = TempDir::new().unwrap();
    let proto = manifest("designs/prototype-mm.json");
    let p = proto.as_os_str();
    let ws = |flag: &str, needles: &[&str]| {
        assert_usage_error(&[OsStr::new("workspace"), p, flag.as_ref()], dir.path(), needles);
    };
    ws("--box=1,2,3,4,5", &["--box", "1,2,3,4,5", "found 5"]);
    ws("--box=1,2,3,4,5,6,7", &["--box", "found 7"]);
    ws("--box=a,0,-2,1,1,-1", &["--box", "'a'"]);
    ws("--box=0,0,-2,1,1,inf", &["--box", "inf"]);
    ws("--box=0,0,-2,1e7,1,-1", &["--box", "1e7"]);
    ws("--box=0,0,-1,1,1,-1", &["--box", "min z = -1", "max z = -1"]);
    ws("--box=5,0,-2,1,1,-1", &["--box", "min x = 5", "max x = 1"]);
    ws("--n=0,2,2", &["--n[0]", "0 points"]);
    ws("--n=2,2", &["--n", "found 2"]);
    ws("--n=2,2,2,2", &["--n", "found 4"]);
    ws("--n=-1,2,2", &["--n", "'-1'"]);
    ws("--n=1.5,2,2", &["--n", "'1.5'"]);
    ws("--n=1000,1000,1000", &["--n", "[1000, 1000, 1000]", max_points()]);
    let prof = |extra: &[&str], needles: &[&str]| {
        let mut a: Vec<&OsStr> = vec!["profile".as_ref(), p, "--x=0".as_ref(), "--y=0".as_ref()];
        a.extend(extra.iter().map(|s| OsStr::new(*s)));
        assert_usage_error(&a, dir.path(), needles);
    };
    prof(&["--z-min=-500", "--z-max=-500"], &["--z-min", "-500"]);
    prof(&["--z-min=-400", "--z-max=-500"], &["--z-min", "-400", "-500"]);
    prof(&["--z-min=-600", "--z-max=-500", "--n=1"], &["--n", "1"]);
    let map = |box2d: &str, needles: &[&str]| {
        assert_usage_error(
            &[
                OsStr::new("map"),
                p,
                "--z=-900".as_ref(),
                box2d.as_ref(),
                "--n=3,3".as_ref(),
            ],
            dir.path(),
            needles,
        );
    };
    map("--box2d=1,0,1,5", &["--box2d", "1,0,1,5"]);
    map("--box2d=0,5,1,-5", &["--box2d", "0,5,1,-5"]);
    map("--box2d=0,0,1", &["--box2d", "found 3"]);
    map("--box2d=0,a,1,1", &["--box2d", "'a'"]);
    map("--box2d=0,0,1,nan", &["--box2d", "nan"]);
}

/// Normalise a workspace report for comparing two runs (drop the timing).
fn without_timing(mut v: Value) -> Value {
    v.as_object_mut().unwrap().remove("elapsed_s");
    v
}

/// Negative numbers work both as `--flag -v` and `--flag=-v`, with the same
/// result.
#[test]
fn numeric_flags_take_negative_values_in_both_forms() {
    let proto = manifest("designs/prototype-mm.json");
    let p = proto.as_os_str();
    let both = |joined: &[&str], split: &[&str]| -> (Value, Value) {
        let mut a: Vec<&OsStr> = vec![OsStr::new(joined[0]), p];
        a.extend(joined[1..].iter().map(|s| OsStr::new(*s)));
        let mut b: Vec<&OsStr> = vec![OsStr::new(split[0]), p];
        b.extend(split[1..].iter().map(|s| OsStr::new(*s)));
        (run_json(&a), run_json(&b))
    };
    let (a, b) = both(
        &["profile", "--x=-10", "--y=-20", "--z-min=-6", "--z-max=-1", "--n=7"],
        &[
            "profile", "--x", "-10", "--y", "-20", "--z-min", "-6", "--z-max", "-1", "--n", "7",
        ],
    );
    assert_eq!(a, b);
    assert_eq!((num(&a["x"], "x"), num(&a["y"], "y")), (-10.0, -20.0));
    assert_eq!(num(&a["points"][0]["z"], "z"), -6.0);
    assert_eq!(num(&a["points"][6]["z"], "z"), -1.0);

    let (a, b) = both(
        &["workspace", "--box=-1,-700,-1600,700,-2,-200", "--n=4,3,2"],
        &["workspace", "--box", "-1,-700,-1600,700,-2,-200", "--n", "4,3,2"],
    );
    assert_eq!(without_timing(a.clone()), without_timing(b));
    assert_eq!(a["grid"]["min"], json!([-1.0, -700.0, -1600.0]));
    assert_eq!(a["grid"]["max"], json!([700.0, -2.0, -200.0]));

    let (a, b) = both(
        &["map", "--z=-900", "--box2d=-700,-650,-10,-20", "--n=3,4"],
        &["map", "--z", "-900", "--box2d", "-700,-650,-10,-20", "--n", "3,4"],
    );
    assert_eq!(a, b);
    assert_eq!(num(&a["z"], "z"), -900.0);
    assert_eq!(a["x"], json!([-700.0, -355.0, -10.0]));
    assert_eq!(num(&a["y"][0], "y"), -650.0);
    assert_eq!(num(&a["y"][3], "y"), -20.0);
}

// ------------------------------------- 6. grid CSV, plots, map JSON

/// `--grid-out`: header with units, one row per grid point in grid order,
/// values and empty fields exactly where `evaluate` says they are finite /
/// infinite, in_sew and wrench_feasible counts agreeing with the summary.
#[test]
fn grid_csv_has_one_row_per_point_and_empty_fields_where_singular() {
    let dir = TempDir::new().unwrap();
    let (_, design, grid) = write_general_design(dir.path());
    let mut d = general_design_json();
    d["tension_limits"] = json!({"min": LIMITS.0, "max": LIMITS.1});
    d["wrench_set"] = json!({"payload": PAYLOAD, "acceleration": ACCELERATION});
    d["workspace"] = grid.spec();
    let path = write_json(dir.path(), "general-limits.json", &d);
    let csv_path = dir.path().join("grid.csv");
    let r = run_json(&[
        OsStr::new("workspace"),
        path.as_os_str(),
        OsStr::new("--grid-out"),
        csv_path.as_os_str(),
    ]);
    let csv = std::fs::read_to_string(&csv_path).unwrap();
    let lower = csv.to_lowercase();
    for bad in ["nan", "inf"] {
        assert!(!lower.contains(bad), "CSV contains {bad}");
    }
    let mut lines = csv.lines();
    let header: Vec<&str> = lines.next().unwrap().split(',').collect();
    assert_eq!(
        header,
        [
            "x_mm",
            "y_mm",
            "z_mm",
            "sigma_p",
            "sigma_r_rad_per_mm",
            "singularity",
            "in_sew",
            "min_tension_N",
            "margin_N",
            "wrench_feasible"
        ]
    );
    let rows: Vec<Vec<&str>> = lines.map(|l| l.split(',').collect()).collect();
    assert_eq!(rows.len(), grid.len());
    assert_eq!(rows.len(), count(&r["points"], "points"));
    let scale = grid.max.iter().chain(&grid.min).fold(0.0_f64, |m, v| m.max(v.abs()));
    let (mut in_sew, mut feasible, mut singular, mut near) = (0, 0, 0, 0);
    let mut worst_rel: f64 = 0.0;
    for (i, row) in rows.iter().enumerate() {
        assert_eq!(row.len(), header.len(), "row {i}: {row:?}");
        let p = grid.point(i);
        for k in 0..3 {
            let v: f64 = row[k].parse().unwrap();
            assert!((v - p[k]).abs() <= 1e-12 * scale, "row {i}: position {row:?} vs {p:?}");
        }
        let e = evaluate(&design, &p);
        let mut field = |k: usize, want: Option<f64>, what: &str| match want {
            None => assert_eq!(row[k], "", "row {i}: {what} should be empty: {row:?}"),
            Some(w) => {
                let g: f64 = row[k].parse().unwrap_or_else(|_| panic!("row {i}: {what} {row:?}"));
                worst_rel = worst_rel.max(assert_close(g, w, REL, &format!("row {i} {what}")));
            }
        };
        field(3, e.position_indices.map(|x| x.sigma), "sigma_p");
        field(4, e.rotation_indices.map(|x| x.sigma), "sigma_r");
        let kind = match e.singularity() {
            None => "",
            Some(cspr::pose::Singularity::Actuation) => "actuation",
            Some(cspr::pose::Singularity::Constraint) => "constraint",
        };
        assert_eq!(row[5], kind, "row {i}");
        assert_eq!(row[6], if e.in_sew { "true" } else { "false" }, "row {i}");
        field(7, e.tensions.map(|t| smallest(&t)), "min_tension_N");
        let t = margin_by_vertices(&design, &e, LIMITS, PAYLOAD, ACCELERATION);
        field(8, t, "margin_N");
        if let Some(t) = t {
            if t.abs() < 1e-6 {
                near += 1;
            } else {
                assert_eq!(row[9], if t >= 0.0 { "true" } else { "false" }, "row {i}");
            }
        } else {
            assert_eq!(row[9], "false", "row {i}: singular points are not feasible");
            singular += 1;
        }
        in_sew += (row[6] == "true") as usize;
        feasible += (row[9] == "true") as usize;
    }
    eprintln!(
        "grid CSV: {} rows, {singular} singular, largest relative difference {worst_rel:e}",
        rows.len()
    );
    assert!(singular >= 1, "the grid should contain the actuation-singular centroid");
    assert_eq!(near, 0);
    assert!(in_sew > 0 && feasible > 0);
    assert_eq!(in_sew, count(&r["in_sew"], "in_sew"));
    assert_eq!(feasible, count(&r["wrench_feasible"], "wrench_feasible"));
    assert_eq!(
        singular,
        count(&r["singular"]["actuation"], "actuation") + count(&r["singular"]["constraint"], "constraint")
    );
}

fn assert_png(path: &Path) {
    let bytes = std::fs::read(path).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
    assert!(bytes.starts_with(b"\x89PNG\r\n\x1a\n"), "{}: not a PNG", path.display());
    assert_eq!(&bytes[12..16], b"IHDR", "{}: no IHDR chunk", path.display());
    let w = u32::from_be_bytes(bytes[16..20].try_into().unwrap());
    let h = u32::from_be_bytes(bytes[20..24].try_into().unwrap());
    assert!(w >= 100 && h >= 100, "{}: {w} x {h}", path.display());
    assert!(bytes.len() > 5_000, "{}: only {} bytes", path.display(), bytes.len());
}

/// `cspr map --plot DIR` (DIR created) writes both PNGs; the JSON has ny rows
/// of nx values with nulls exactly where `evaluate` finds the index infinite.
#[test]
fn map_json_and_plots() {
    let dir = TempDir::new().unwrap();
    let plain = write_json(dir.path(), "general.json", &general_design_json());
    let design = load(&plain);
    let c = a_star_centroid(&design);
    // the slice through the A* centroid, centred on it: the middle node is on
    // plane Pi (actuation-singular, sigma_p null)
    let (nx, ny) = (27, 25);
    let plots = dir.path().join("figures/new");
    let r = run_json(&[
        OsStr::new("map"),
        plain.as_os_str(),
        format!("--z={}", c.z).as_ref(),
        format!(
            "--box2d={},{},{},{}",
            c.x - 1300.0,
            c.y - 1200.0,
            c.x + 1300.0,
            c.y + 1200.0
        )
        .as_ref(),
        format!("--n={nx},{ny}").as_ref(),
        OsStr::new("--plot"),
        plots.as_os_str(),
    ]);
    for f in ["sigma_r.png", "sigma_p.png", "tension_margin.png", "cable_distance.png"] {
        assert_png(&plots.join(f));
    }
    let xs: Vec<f64> = r["x"].as_array().unwrap().iter().map(|v| num(v, "x")).collect();
    let ys: Vec<f64> = r["y"].as_array().unwrap().iter().map(|v| num(v, "y")).collect();
    assert_eq!((xs.len(), ys.len()), (nx, ny));
    assert!(r["wrench_feasible"].is_null());
    let z = num(&r["z"], "z");
    let (mut nulls, mut sew) = (0, 0);
    let mut worst_rel: f64 = 0.0;
    for key in ["sigma_p", "sigma_r", "in_sew"] {
        let rows = r[key].as_array().unwrap_or_else(|| panic!("{key} rows"));
        assert_eq!(rows.len(), ny, "{key}: rows");
        for (iy, row) in rows.iter().enumerate() {
            let row = row.as_array().unwrap();
            assert_eq!(row.len(), nx, "{key}[{iy}]");
            for (ix, v) in row.iter().enumerate() {
                let e = evaluate(&design, &Vec3::new(xs[ix], ys[iy], z));
                let want = match key {
                    "sigma_p" => e.position_indices.map(|i| i.sigma),
                    "sigma_r" => e.rotation_indices.map(|i| i.sigma),
                    _ => {
                        assert_eq!(v.as_bool(), Some(e.in_sew), "in_sew[{iy}][{ix}]");
                        sew += e.in_sew as usize;
                        continue;
                    }
                };
                match want {
                    None => {
                        assert!(e.singular.any());
                        assert!(v.is_null(), "{key}[{iy}][{ix}] = {v}, want null");
                        nulls += 1;
                    }
                    Some(w) => {
                        worst_rel = worst_rel.max(assert_close(num(v, key), w, REL, &format!("{key}[{iy}][{ix}]")));
                    }
                }
            }
        }
    }
    eprintln!("map: {nulls} nulls, largest relative difference {worst_rel:e}");
    assert!(nulls >= 1, "the slice should contain the singular centroid");
    assert!(sew > 0 && sew < nx * ny);
}

/// `cspr profile --plot F.svg` writes an SVG and still prints the JSON.
#[test]
fn profile_plot_is_an_svg() {
    let dir = TempDir::new().unwrap();
    let svg = dir.path().join("profile.svg");
    let proto = manifest("designs/prototype-mm.json");
    let r = run_json(&[
        OsStr::new("profile"),
        proto.as_os_str(),
        "--x=0".as_ref(),
        "--y=0".as_ref(),
        "--z-min=-1600".as_ref(),
        "--z-max=-200".as_ref(),
        "--n=50".as_ref(),
        OsStr::new("--plot"),
        svg.as_os_str(),
    ]);
    assert_eq!(r["points"].as_array().unwrap().len(), 50);
    let s = std::fs::read_to_string(&svg).unwrap();
    assert!(
        s.trim_start().starts_with("<svg") || s.trim_start().starts_with("<?xml"),
        "not an SVG"
    );
    assert!(s.contains("<svg") && s.trim_end().ends_with("</svg>"), "SVG not closed");
    assert!(s.len() > 2_000, "SVG of only {} bytes", s.len());
    assert!(s.contains("<path") || s.contains("<polyline"), "SVG has no lines");
}

// ------------------------------- 7. what the profile plot says (item 18)

/// `cspr profile DESIGN --x X --y Y --z-min Z0 --z-max Z1 --n N --plot F.svg`:
/// the JSON report and the SVG's text.
fn profile_with_plot(design: &Path, x: f64, y: f64, z: (f64, f64), n: usize) -> (Value, String) {
    let dir = TempDir::new().unwrap();
    let svg = dir.path().join("profile.svg");
    let r = run_json(&[
        OsStr::new("profile"),
        design.as_os_str(),
        format!("--x={x}").as_ref(),
        format!("--y={y}").as_ref(),
        format!("--z-min={}", z.0).as_ref(),
        format!("--z-max={}", z.1).as_ref(),
        format!("--n={n}").as_ref(),
        OsStr::new("--plot"),
        svg.as_os_str(),
    ]);
    let s = std::fs::read_to_string(&svg).unwrap();
    assert!(s.contains("<svg") && s.trim_end().ends_with("</svg>"), "not an SVG");
    (r, s)
}

/// The contents of every `<text>` element, unescaped.
fn svg_texts(svg: &str) -> Vec<String> {
    svg.split("<text")
        .skip(1)
        .map(|t| {
            let body = &t[t.find('>').expect("<text> tag closed") + 1..];
            let body = &body[..body.find("</text>").expect("</text>")];
            body.trim()
                .replace("&lt;", "<")
                .replace("&gt;", ">")
                .replace("&quot;", "\"")
                .replace("&apos;", "'")
                .replace("&amp;", "&")
        })
        .collect()
}

/// The value of attribute `name` of every `<tag ...>` element.
fn svg_attrs<'a>(svg: &'a str, tag: &str, name: &str) -> Vec<&'a str> {
    let open = format!("<{tag} ");
    let key = format!(" {name}=\"");
    svg.split(open.as_str())
        .skip(1)
        .filter_map(|t| {
            let head = &t[..t.find('>').unwrap_or(t.len())];
            let at = head.find(key.as_str())? + key.len();
            Some(&head[at..at + head[at..].find('"')?])
        })
        .collect()
}

fn points_of(r: &Value) -> &Vec<Value> {
    r["points"].as_array().expect("points")
}

/// Runs of consecutive samples outside the static equilibrium workspace.
fn runs_outside_sew(r: &Value) -> usize {
    let out: Vec<bool> = points_of(r).iter().map(|p| p["in_sew"] == false).collect();
    (0..out.len()).filter(|&i| out[i] && (i == 0 || !out[i - 1])).count()
}

/// The fill the profile plot shades points outside the SEW with (RGB 210, 210, 210).
const SEW_SHADE: &str = "#D2D2D2";
const SEW_SHADE_LABEL: &str = "outside the static equilibrium workspace (SEW)";

/// Item 18: samples outside the SEW are shaded, one band per run of such
/// samples in each of the two panels (plus the legend's swatch), and the
/// legend says what the shading means; a profile inside the SEW has none.
#[test]
fn profile_plot_shades_points_outside_the_static_workspace() {
    let proto = manifest("designs/prototype-mm.json");
    // the exit points lie in z = 0: below it the line is in the SEW, above not
    let (r, svg) = profile_with_plot(&proto, 0.0, 0.0, (-1000.0, 1000.0), 400);
    let pts = points_of(&r);
    let inside = pts.iter().filter(|p| p["in_sew"] == true).count();
    assert!(inside > 0 && inside < pts.len(), "{inside} of {} in the SEW", pts.len());
    let runs = runs_outside_sew(&r);
    assert!(runs >= 1);
    let shaded = svg_attrs(&svg, "rect", "fill")
        .into_iter()
        .filter(|&f| f == SEW_SHADE)
        .count();
    assert_eq!(
        shaded,
        2 * (runs + 1),
        "{runs} runs outside the SEW, 2 panels, + legend swatches"
    );
    let texts = svg_texts(&svg);
    assert_eq!(texts.iter().filter(|t| *t == SEW_SHADE_LABEL).count(), 2, "{texts:?}");

    let (r, svg) = profile_with_plot(&proto, 0.0, 0.0, (-3000.0, -50.0), 100);
    assert_eq!(runs_outside_sew(&r), 0);
    assert!(!svg.contains(SEW_SHADE), "shading without a point outside the SEW");
    assert!(!svg_texts(&svg).iter().any(|t| t == SEW_SHADE_LABEL));
}

const ACTUATION_LABEL: &str = "actuation singularity (det M_sup = 0)";
const CONSTRAINT_LABEL: &str = "constraint singularity (pi_A = 0)";

/// Whether the samples show a singularity of each kind: a sample classified
/// so, or a sign change of det M_sup (actuation) / pi_A (constraint) between
/// consecutive non-singular samples (the surface crossed between them).
fn singular_kinds(r: &Value) -> (bool, bool) {
    let pts = points_of(r);
    let kind = |k: &str| pts.iter().any(|p| p["singularity"] == k);
    let crosses = |key: &str| {
        let v: Vec<f64> = pts
            .iter()
            .filter(|p| p["singularity"].is_null())
            .map(|p| num(&p[key], key))
            .collect();
        v.windows(2)
            .any(|w| (w[0] < 0.0 && w[1] > 0.0) || (w[0] > 0.0 && w[1] < 0.0))
    };
    (
        kind("actuation") || crosses("det_m_sup"),
        kind("constraint") || crosses("pi_a"),
    )
}

/// The legend labels of the singularity marks, each once per panel when the
/// samples show that kind and never otherwise.
fn assert_singular_marks(svg: &str, (actuation, constraint): (bool, bool), what: &str) {
    let texts = svg_texts(svg);
    for (label, expected) in [(ACTUATION_LABEL, actuation), (CONSTRAINT_LABEL, constraint)] {
        let n = texts.iter().filter(|t| *t == label).count();
        assert_eq!(
            n,
            if expected { 2 } else { 0 },
            "{what}: '{label}' {n} times: {texts:?}"
        );
    }
}

/// Item 18: singular points are marked on both panels, with their kind in
/// the legend: a sample on plane Pi (z = 0 of the prototype: classified
/// actuation; Sigma degenerates to the same plane but pi_A only touches zero
/// there), crossings of Pi between samples, of quadric Sigma alone and of
/// both (asymmetric design), and none on a line clear of both.
#[test]
fn profile_plot_marks_singular_points_by_kind() {
    let proto = manifest("designs/prototype-mm.json");
    let (r, svg) = profile_with_plot(&proto, 0.0, 0.0, (-1000.0, 1000.0), 401);
    let at0 = &points_of(&r)[200];
    assert_eq!(num(&at0["z"], "z"), 0.0);
    assert_eq!(at0["singularity"], "actuation", "{at0}");
    assert_eq!(singular_kinds(&r), (true, false));
    assert_singular_marks(&svg, (true, false), "a sample on Pi");
    // no sample at z = 0: det M_sup changes sign between two samples
    let (r, svg) = profile_with_plot(&proto, 0.0, 0.0, (-1000.0, 1000.0), 400);
    assert!(points_of(&r).iter().all(|p| p["singularity"].is_null()));
    assert_eq!(singular_kinds(&r), (true, false));
    assert_singular_marks(&svg, (true, false), "Pi between samples");

    let asym = manifest("tests/cases/asymmetric-mm/design.json");
    let (r, svg) = profile_with_plot(&asym, 0.0, 0.0, (-500.0, -20.0), 200);
    assert!(points_of(&r).iter().all(|p| p["singularity"].is_null()));
    assert_eq!(singular_kinds(&r), (false, true), "the line crosses Sigma only");
    assert_singular_marks(&svg, (false, true), "Sigma between samples");
    let (r, svg) = profile_with_plot(&asym, 0.0, 0.0, (-500.0, 500.0), 200);
    assert_eq!(singular_kinds(&r), (true, true), "the line crosses both");
    assert_singular_marks(&svg, (true, true), "both between samples");

    let (r, svg) = profile_with_plot(&proto, 0.0, 0.0, (-3000.0, -50.0), 100);
    assert_eq!(singular_kinds(&r), (false, false));
    assert_singular_marks(&svg, (false, false), "clear of both");
}

/// The legend text of the located minimum of `index` ("sigma_p" or
/// "sigma_r"): "N: min sigma_r = V rad/mm at z = Z mm[, flags]".
fn minimum_label<'a>(texts: &'a [String], index: &str) -> Option<&'a str> {
    let key = format!("min {index} = ");
    let found: Vec<&str> = texts
        .iter()
        .filter_map(|t| t.find(key.as_str()).map(|_| t.as_str()))
        .collect();
    assert!(found.len() <= 1, "{found:?}");
    found.first().copied()
}

/// (value, z) parsed from a minimum label, after checking its units.
fn minimum_in_label(label: &str, index: &str, value_unit: &str, unit: &str) -> (f64, f64) {
    let rest = &label[label.find(&format!("min {index} = ")).unwrap() + index.len() + 7..];
    let (value, rest) = rest
        .split_once(&format!(" {value_unit} at z = "))
        .unwrap_or_else(|| panic!("{label}: no '{value_unit} at z = '"));
    let z = rest
        .split_once(&format!(" {unit}"))
        .unwrap_or_else(|| panic!("{label}: z without ' {unit}'"))
        .0;
    let parse = |s: &str| s.parse::<f64>().unwrap_or_else(|e| panic!("{label}: {s}: {e}"));
    (parse(value), parse(z))
}

/// Item 18: the minima in the legend carry units (sigma_p in unit/unit,
/// sigma_r in rad/unit, z in the design unit; README's table) and the
/// report's values to the printed five digits, in mm and in m.
#[test]
fn profile_plot_legend_values_carry_units() {
    for (design, z, unit) in [
        ("designs/prototype-mm.json", (-3000.0, -50.0), "mm"),
        ("tests/cases/reference-m/design.json", (-3.0, -0.05), "m"),
    ] {
        let (r, svg) = profile_with_plot(&manifest(design), 0.0, 0.0, z, 200);
        let texts = svg_texts(&svg);
        for (index, value_unit) in [
            ("sigma_p", format!("{unit}/{unit}")),
            ("sigma_r", format!("rad/{unit}")),
        ] {
            let label =
                minimum_label(&texts, index).unwrap_or_else(|| panic!("{design}: no {index} minimum: {texts:?}"));
            let (v, z) = minimum_in_label(label, index, &value_unit, unit);
            let m = &r[format!("minimum_{index}")];
            assert_close(v, num(&m["value"], "value"), 1e-4, &format!("{design}: {label}"));
            assert_close(z, num(&m["z"], "z"), 1e-4, &format!("{design}: {label}"));
            assert!(!label.contains("end of the sampled interval"), "{label}");
        }
    }
}

/// Item 18: a minimum at an end of the sampled interval is flagged (in the
/// report and the legend); with no sample in the SEW the plot says so
/// instead of drawing a minimum; a minimum outside the SEW says so.
#[test]
fn profile_plot_flags_minima_at_the_interval_end_and_outside_the_workspace() {
    let proto = manifest("designs/prototype-mm.json");
    // sigma_p is smallest near z = -845 mm, sigma_r near -1699 mm (README)
    let (r, svg) = profile_with_plot(&proto, 0.0, 0.0, (-1200.0, -50.0), 200);
    let (mp, mr) = (&r["minimum_sigma_p"], &r["minimum_sigma_r"]);
    assert_eq!(mp["at_interval_end"], false, "{mp}");
    assert_eq!(mr["at_interval_end"], true, "{mr}");
    assert_eq!(num(&mr["z"], "z"), -1200.0);
    assert_eq!((mp["in_sew"].clone(), mr["in_sew"].clone()), (json!(true), json!(true)));
    let texts = svg_texts(&svg);
    let lp = minimum_label(&texts, "sigma_p").expect("sigma_p minimum");
    let lr = minimum_label(&texts, "sigma_r").expect("sigma_r minimum");
    assert!(!lp.contains("end of the sampled interval"), "{lp}");
    assert!(lr.contains("at the end of the sampled interval"), "{lr}");
    assert!(!lp.contains("outside") && !lr.contains("outside"), "{lp} / {lr}");

    // far outside the frame: no sample in the SEW, both "minima" at z-min
    let (r, svg) = profile_with_plot(&proto, 5000.0, 0.0, (-2000.0, -50.0), 400);
    assert!(points_of(&r).iter().all(|p| p["in_sew"] == false));
    for key in ["minimum_sigma_p", "minimum_sigma_r"] {
        assert_eq!(r[key]["at_interval_end"], true, "{key}: {}", r[key]);
        assert_eq!(r[key]["in_sew"], false, "{key}: {}", r[key]);
    }
    let texts = svg_texts(&svg);
    assert!(
        !texts.iter().any(|t| t.contains("min ")),
        "a minimum is drawn: {texts:?}"
    );
    let note = "no sampled point is in the static equilibrium workspace";
    assert_eq!(texts.iter().filter(|t| t.contains(note)).count(), 2, "{texts:?}");

    // the line mirrors about z = 0 (the exit points' plane): sigma_p is
    // smallest near z = +845 mm, outside the SEW, which holds below z = 0
    let (r, svg) = profile_with_plot(&proto, 0.0, 0.0, (-200.0, 1000.0), 300);
    let mp = &r["minimum_sigma_p"];
    assert!(num(&mp["z"], "z") > 0.0 && mp["in_sew"] == false, "{mp}");
    assert_eq!(mp["at_interval_end"], false);
    let texts = svg_texts(&svg);
    let lp = minimum_label(&texts, "sigma_p").expect("sigma_p minimum");
    assert!(lp.contains("(outside the SEW)"), "{lp}");
}

/// README, "Outputs": SVG text is `<text>` naming DejaVu Sans (the font the
/// labels were measured with) and the generic sans-serif; the font itself
/// is not embedded.
#[test]
fn profile_svg_text_names_dejavu_sans_with_a_generic_fallback() {
    let (_, svg) = profile_with_plot(&manifest("designs/prototype-mm.json"), 0.0, 0.0, (-3000.0, -50.0), 50);
    let families = svg_attrs(&svg, "text", "font-family");
    assert!(!families.is_empty() && families.len() == svg_texts(&svg).len());
    assert!(families.iter().all(|&f| f == "DejaVu Sans, sans-serif"), "{families:?}");
    assert!(
        !svg.contains("@font-face") && !svg.contains("<font"),
        "a font is embedded"
    );
}

/// `cspr workspace --coupled` against a brute force written here: at every
/// grid point of the reference path in the SEW, the 6 x 6 Jacobian applied
/// to the 8 common-mode and the 8 mismatch vertices (d rho_i = c_k + m_k/2,
/// d rho_j = c_k - m_k/2). The SEW count equals the kernel's; common mode
/// never rotates; without the flag `coupled` is null.
#[test]
fn coupled_indices_over_the_workspace_match_brute_force() {
    let dir = TempDir::new().unwrap();
    let (path, design, grid) = write_general_design(dir.path());
    let r = parse_report(&run_ok(&[
        OsStr::new("workspace"),
        path.as_os_str(),
        OsStr::new("--coupled"),
    ]));
    let c = &r["coupled"];
    assert_eq!(count(&c["in_sew"], "in_sew"), count(&r["in_sew"], "in_sew"));
    let vertex_norm = |j: &nalgebra::Matrix6<f64>, mismatch: bool| -> (f64, f64) {
        let (mut p, mut q) = (0.0f64, 0.0f64);
        for bits in 0u32..8 {
            let mut d = nalgebra::Vector6::zeros();
            for k in 0..3 {
                let s = if bits >> k & 1 == 1 { -1.0 } else { 1.0 };
                let (cm, mm) = if mismatch { (0.0, s) } else { (s, 0.0) };
                d[2 * k] = cm + mm / 2.0;
                d[2 * k + 1] = cm - mm / 2.0;
            }
            let dx = j * d;
            p = p.max(dx.fixed_rows::<3>(0).norm());
            q = q.max(dx.fixed_rows::<3>(3).norm());
        }
        (p, q)
    };
    let points: Vec<Vec3> = (0..grid.len()).map(|i| grid.point(i)).collect();
    let (mut pc, mut pm, mut rm) = (Vec::new(), Vec::new(), Vec::new());
    let mut rc_max = 0.0f64;
    for res in evaluate_all(&design, &points).iter().filter(|r| r.in_sew) {
        let j = res.jacobian.full().expect("finite J in the SEW");
        let (p_common, r_common) = vertex_norm(&j, false);
        let (p_mismatch, r_mismatch) = vertex_norm(&j, true);
        pc.push(p_common);
        pm.push(p_mismatch);
        rm.push(r_mismatch);
        rc_max = rc_max.max(r_common / r_mismatch);
    }
    assert_eq!(pc.len(), count(&c["in_sew"], "in_sew"));
    for (values, key) in [
        (&pc, "sigma_p_common"),
        (&pm, "sigma_p_mismatch"),
        (&rm, "sigma_r_mismatch"),
    ] {
        let mean = values.iter().sum::<f64>() / values.len() as f64;
        let max = values.iter().copied().fold(0.0, f64::max);
        assert_close(num(&c[key]["mean"], key), mean, 1e-12, key);
        assert_close(num(&c[key]["max"], key), max, 1e-12, key);
        assert_close(num(&c[key]["p95"], key), p95_by_sorting(values), 1e-12, key);
    }
    // the general design's offset platform couples mismatch into position
    let max = |key: &str| num(&c[key]["max"], key);
    assert!(max("sigma_p_mismatch") > 1e-3 * max("sigma_p_common"));
    assert!(rc_max <= 1e-12 && num(&c["max_sigma_r_common"], "max_sigma_r_common") <= 1e-12 * max("sigma_r_mismatch"));
    let plain = parse_report(&run_ok(&[OsStr::new("workspace"), path.as_os_str()]));
    assert!(plain["coupled"].is_null());
}
