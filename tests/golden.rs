//! The general (non-midpoint) reference case `tests/cases/general-m` through
//! `cspr analyse`, against values computed in this file by an independent
//! route (the two other cases in `tests/cases/` are midpoint designs, whose
//! J has the closed forms (15)-(18); this one needs the general eqs. 8-10).
//!
//! Nothing here comes from cspr's numerics or from a stored output:
//!
//! - the statics matrix M (eq. 3: columns [e_i; b_i x e_i], e_i the unit
//!   vector from B_i to A_i of each cable's own points) is built from its
//!   definition and checked against finite differences of the inverse
//!   kinematics rho_i(p, phi) = |a_i - p - R(phi) b_i| (4th-order central
//!   differences of exact rotations about x, y, z): d rho = -M^T [dp; dphi];
//! - J = M^-T by Gauss-Jordan elimination with partial pivoting written here;
//! - sigma_p, sigma_r and their xy / z splits by brute force over all 64 sign
//!   vectors; spectral norms by Jacobi eigenvalues of B B^T; inf norms as row
//!   sums;
//! - det M_sup and pi_A from their definitions (eqs. 7a, 7b, with
//!   pi_i = e_i x b_i), checked against |det M| = |det M_sup| |pi_A| (block
//!   triangular form of M, see `docs/paper-notes.md`);
//! - tensions by solving M tau = [0, 0, m g, 0, 0, 0] (a separate
//!   elimination), the tension margin by enumerating every vertex of the
//!   wrench set and solving M tau = [f; 0] at each.
//!
//! Every key of every pose is compared (the key sets must be equal), numbers
//! to 1e-9 relative to the magnitude of their array (as the other golden
//! cases), booleans, strings and nulls exactly.

// the eliminations below read as the textbook's index loops
#![allow(clippy::needless_range_loop)]

mod common;
use common::{num, read_json, BIN};

use std::path::{Path, PathBuf};
use std::process::Command;

use serde_json::{json, Map, Value};

const REL: f64 = 1e-9;

type V3 = [f64; 3];
type M6 = [[f64; 6]; 6];

fn case(file: &str) -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("tests/cases/general-m")
        .join(file)
}

fn v3(v: &Value) -> V3 {
    let a = v.as_array().expect("[x, y, z]");
    assert_eq!(a.len(), 3);
    [a[0].as_f64().unwrap(), a[1].as_f64().unwrap(), a[2].as_f64().unwrap()]
}

fn sub(a: V3, b: V3) -> V3 {
    [a[0] - b[0], a[1] - b[1], a[2] - b[2]]
}

fn add(a: V3, b: V3) -> V3 {
    [a[0] + b[0], a[1] + b[1], a[2] + b[2]]
}

fn dot(a: V3, b: V3) -> f64 {
    a[0] * b[0] + a[1] * b[1] + a[2] * b[2]
}

fn cross(a: V3, b: V3) -> V3 {
    [
        a[1] * b[2] - a[2] * b[1],
        a[2] * b[0] - a[0] * b[2],
        a[0] * b[1] - a[1] * b[0],
    ]
}

fn norm(a: V3) -> f64 {
    dot(a, a).sqrt()
}

fn scale(a: V3, s: f64) -> V3 {
    [a[0] * s, a[1] * s, a[2] * s]
}

/// b rotated by angle t about coordinate axis `axis` (exact rotation matrix).
fn rotate(axis: usize, t: f64, b: V3) -> V3 {
    let (c, s) = (t.cos(), t.sin());
    match axis {
        0 => [b[0], c * b[1] - s * b[2], s * b[1] + c * b[2]],
        1 => [c * b[0] + s * b[2], b[1], -s * b[0] + c * b[2]],
        _ => [c * b[0] - s * b[1], s * b[0] + c * b[1], b[2]],
    }
}

/// The inverse kinematics: cable lengths at P = p, the platform turned by
/// angle t about axis `rot` (t = 0: the translational pose).
fn lengths_at(a: &[V3; 6], b: &[V3; 6], p: V3, rot: Option<(usize, f64)>) -> [f64; 6] {
    std::array::from_fn(|i| {
        let bi = match rot {
            Some((axis, t)) => rotate(axis, t, b[i]),
            None => b[i],
        };
        norm(sub(sub(a[i], p), bi))
    })
}

/// d rho_i / d x_k, x = (p_x, p_y, p_z, phi_x, phi_y, phi_z), by 4th-order
/// central differences with step h (design unit, rad).
fn ik_derivatives(a: &[V3; 6], b: &[V3; 6], p: V3, h: f64) -> M6 {
    let mut d = [[0.0; 6]; 6];
    for k in 0..6 {
        let at = |t: f64| {
            if k < 3 {
                let mut q = p;
                q[k] += t;
                lengths_at(a, b, q, None)
            } else {
                lengths_at(a, b, p, Some((k - 3, t)))
            }
        };
        let (p1, m1, p2, m2) = (at(h), at(-h), at(2.0 * h), at(-2.0 * h));
        for i in 0..6 {
            d[i][k] = (8.0 * (p1[i] - m1[i]) - (p2[i] - m2[i])) / (12.0 * h);
        }
    }
    d
}

/// Solve A x = rhs by Gaussian elimination with partial pivoting.
fn solve(a: &M6, rhs: [f64; 6]) -> [f64; 6] {
    let mut m = *a;
    let mut r = rhs;
    for c in 0..6 {
        let piv = (c..6).max_by(|&i, &j| m[i][c].abs().total_cmp(&m[j][c].abs())).unwrap();
        m.swap(c, piv);
        r.swap(c, piv);
        assert!(m[c][c] != 0.0, "singular matrix");
        for i in c + 1..6 {
            let f = m[i][c] / m[c][c];
            for j in c..6 {
                m[i][j] -= f * m[c][j];
            }
            r[i] -= f * r[c];
        }
    }
    let mut x = [0.0; 6];
    for i in (0..6).rev() {
        let s: f64 = (i + 1..6).map(|j| m[i][j] * x[j]).sum();
        x[i] = (r[i] - s) / m[i][i];
    }
    x
}

/// A^-1 by Gauss-Jordan elimination with partial pivoting.
fn inverse(a: &M6) -> M6 {
    let mut m = *a;
    let mut inv = [[0.0; 6]; 6];
    for (i, row) in inv.iter_mut().enumerate() {
        row[i] = 1.0;
    }
    for c in 0..6 {
        let piv = (c..6).max_by(|&i, &j| m[i][c].abs().total_cmp(&m[j][c].abs())).unwrap();
        m.swap(c, piv);
        inv.swap(c, piv);
        let d = m[c][c];
        assert!(d != 0.0, "singular matrix");
        for j in 0..6 {
            m[c][j] /= d;
            inv[c][j] /= d;
        }
        for i in 0..6 {
            if i != c {
                let f = m[i][c];
                for j in 0..6 {
                    m[i][j] -= f * m[c][j];
                    inv[i][j] -= f * inv[c][j];
                }
            }
        }
    }
    inv
}

fn det6(a: &M6) -> f64 {
    let mut m = *a;
    let mut det = 1.0;
    for c in 0..6 {
        let piv = (c..6).max_by(|&i, &j| m[i][c].abs().total_cmp(&m[j][c].abs())).unwrap();
        if piv != c {
            m.swap(c, piv);
            det = -det;
        }
        det *= m[c][c];
        for i in c + 1..6 {
            let f = m[i][c] / m[c][c];
            for j in c..6 {
                m[i][j] -= f * m[c][j];
            }
        }
    }
    det
}

/// Eigenvalues of a symmetric 3 x 3 matrix by cyclic Jacobi rotations.
fn sym_eigenvalues(mut s: [[f64; 3]; 3]) -> [f64; 3] {
    for _ in 0..100 {
        let off = s[0][1].powi(2) + s[0][2].powi(2) + s[1][2].powi(2);
        let diag = s[0][0].powi(2) + s[1][1].powi(2) + s[2][2].powi(2);
        if off <= 1e-34 * diag {
            break;
        }
        for (p, q) in [(0, 1), (0, 2), (1, 2)] {
            if s[p][q] == 0.0 {
                continue;
            }
            let theta = (s[q][q] - s[p][p]) / (2.0 * s[p][q]);
            let t = theta.signum() / (theta.abs() + (theta * theta + 1.0).sqrt());
            let t = if theta == 0.0 { 1.0 } else { t };
            let c = 1.0 / (t * t + 1.0).sqrt();
            let sn = t * c;
            // S <- G^T S G with G the rotation in the (p, q) plane
            let mut g = [[0.0; 3]; 3];
            for (i, row) in g.iter_mut().enumerate() {
                row[i] = 1.0;
            }
            g[p][p] = c;
            g[q][q] = c;
            g[p][q] = sn;
            g[q][p] = -sn;
            let mut tmp = [[0.0; 3]; 3];
            for i in 0..3 {
                for j in 0..3 {
                    tmp[i][j] = (0..3).map(|k| s[i][k] * g[k][j]).sum();
                }
            }
            for i in 0..3 {
                for j in 0..3 {
                    s[i][j] = (0..3).map(|k| g[k][i] * tmp[k][j]).sum();
                }
            }
        }
    }
    [s[0][0], s[1][1], s[2][2]]
}

/// max over all 64 sign vectors s of |rows . s|_2, and a maximiser with s_1 = +1.
fn sigma_brute_force(rows: &[[f64; 6]]) -> (f64, [f64; 6]) {
    let mut best = (f64::NEG_INFINITY, [0.0; 6]);
    for bits in 0..64u32 {
        let s: [f64; 6] = std::array::from_fn(|c| if bits >> c & 1 == 1 { -1.0 } else { 1.0 });
        let v: f64 = rows
            .iter()
            .map(|r| (0..6).map(|c| r[c] * s[c]).sum::<f64>().powi(2))
            .sum::<f64>()
            .sqrt();
        if v > best.0 {
            best = (v, s);
        }
    }
    if best.1[0] < 0.0 {
        best.1 = best.1.map(|x| -x);
    }
    best
}

fn spectral(rows: &[[f64; 6]; 3]) -> f64 {
    let bbt: [[f64; 3]; 3] =
        std::array::from_fn(|i| std::array::from_fn(|j| (0..6).map(|c| rows[i][c] * rows[j][c]).sum()));
    sym_eigenvalues(bbt).into_iter().fold(0.0, f64::max).sqrt()
}

fn inf_norm(rows: &[[f64; 6]; 3]) -> f64 {
    rows.iter()
        .map(|r| r.iter().map(|x| x.abs()).sum::<f64>())
        .fold(0.0, f64::max)
}

/// The block indices of three rows of J.
fn indices(rows: &[[f64; 6]; 3]) -> (f64, f64, f64, f64, f64, [f64; 6]) {
    let (sigma, worst) = sigma_brute_force(rows);
    let (xy, _) = sigma_brute_force(&rows[..2]);
    let (z, _) = sigma_brute_force(&rows[2..]);
    (sigma, xy, z, spectral(rows), inf_norm(rows), worst)
}

struct Expected {
    pose: Value,
    /// the J rows, to check the reported worst sign vectors with
    j: M6,
}

/// Everything `cspr analyse` reports at a regular pose, from the definitions.
fn expected_pose(spec: &Value, p: V3, worst_fd: &mut f64) -> Expected {
    let pts = |key: &str| -> [V3; 6] { std::array::from_fn(|i| v3(&spec[key][i])) };
    let (a, b) = (pts("exit_points"), pts("attachment_points"));
    let mass = spec["mass"].as_f64().unwrap();
    let g = spec["gravity"].as_f64().unwrap();
    let l: [V3; 6] = std::array::from_fn(|i| sub(sub(a[i], p), b[i]));
    let rho: [f64; 6] = std::array::from_fn(|i| norm(l[i]));
    let e: [V3; 6] = std::array::from_fn(|i| scale(l[i], 1.0 / rho[i]));
    // M (eq. 3): column i = [e_i; b_i x e_i]
    let mut m = [[0.0; 6]; 6];
    for i in 0..6 {
        let mom = cross(b[i], e[i]);
        for r in 0..3 {
            m[r][i] = e[i][r];
            m[r + 3][i] = mom[r];
        }
    }
    // ... which is -(d rho / d x)^T: finite differences of the inverse kinematics
    let d = ik_derivatives(&a, &b, p, 1e-3);
    let big = m.iter().flatten().fold(0.0_f64, |s, x| s.max(x.abs()));
    for i in 0..6 {
        for k in 0..6 {
            let err = (d[i][k] + m[k][i]).abs();
            *worst_fd = worst_fd.max(err / big);
            assert!(
                err <= 1e-10 * big,
                "at {p:?}: d rho_{}/d x_{k} = {} by finite differences, -M^T gives {}",
                i + 1,
                d[i][k],
                -m[k][i]
            );
        }
    }
    // J = M^-T
    let minv = inverse(&m);
    let j: M6 = std::array::from_fn(|r| std::array::from_fn(|c| minv[c][r]));
    let jp = [j[0], j[1], j[2]];
    let jr = [j[3], j[4], j[5]];
    let (sp, sp_xy, sp_z, spec_p, inf_p, _) = indices(&jp);
    let (sr, sr_xy, sr_z, spec_r, inf_r, _) = indices(&jr);
    // singularity measures (eqs. 7a, 7b), d_k = b_i - b_j
    let det_m_sup = dot(cross(e[0], e[2]), e[4]);
    let dk: [V3; 3] = std::array::from_fn(|k| sub(b[2 * k], b[2 * k + 1]));
    let pi: [V3; 6] = std::array::from_fn(|i| cross(e[i], b[i]));
    let pi_a = dot(cross(sub(pi[0], pi[1]), sub(pi[2], pi[3])), sub(pi[4], pi[5]));
    let det_m = det6(&m);
    assert!(
        (det_m.abs() - (det_m_sup * pi_a).abs()).abs() <= 1e-12 * det_m.abs(),
        "at {p:?}: |det M| = {det_m:e} but |det M_sup pi_A| = {:e}",
        (det_m_sup * pi_a).abs()
    );
    let ratio = pi_a.abs() / (norm(dk[0]) * norm(dk[1]) * norm(dk[2]));
    let clearance = det_m_sup.abs().min(ratio);
    assert!(
        clearance > 1e-3,
        "the golden poses are regular, {p:?} is not: {clearance}"
    );
    // statics: M tau = W
    let tau = solve(&m, [0.0, 0.0, mass * g, 0.0, 0.0, 0.0]);
    let in_sew = tau.iter().all(|&t| t > 0.0);
    // the tension margin over every vertex of the wrench set
    let lim = &spec["tension_limits"];
    let (tmin, tmax) = (lim["min"].as_f64().unwrap(), lim["max"].as_f64().unwrap());
    let ws = &spec["wrench_set"];
    let payload = [ws["payload"][0].as_f64().unwrap(), ws["payload"][1].as_f64().unwrap()];
    let acc = v3(&ws["acceleration"]);
    let mut margin = f64::INFINITY;
    for dm in payload {
        for signs in 0..8u32 {
            let s = |k: usize| if signs >> k & 1 == 1 { -1.0 } else { 1.0 };
            let f = scale(
                add([s(0) * acc[0], s(1) * acc[1], s(2) * acc[2]], [0.0, 0.0, g]),
                mass + dm,
            );
            let t = solve(&m, [f[0], f[1], f[2], 0.0, 0.0, 0.0]);
            for x in t {
                margin = margin.min(x - tmin).min(tmax - x);
            }
        }
    }
    // coupled actuation: d rho_i = c_k + m_k / 2, d rho_j = c_k - m_k / 2 for
    // pair k = (2k, 2k+1), J applied to every vertex of the c- and m-cubes
    let coupled = |mismatch: bool| -> (f64, f64) {
        let (mut wp, mut wr) = (0.0_f64, 0.0_f64);
        for bits in 0..8u32 {
            let mut d = [0.0; 6];
            for k in 0..3 {
                let s = if bits >> k & 1 == 1 { -1.0 } else { 1.0 };
                let (c, m) = if mismatch { (0.0, s) } else { (s, 0.0) };
                d[2 * k] = c + m / 2.0;
                d[2 * k + 1] = c - m / 2.0;
            }
            let dx: [f64; 6] = std::array::from_fn(|r| (0..6).map(|c| j[r][c] * d[c]).sum());
            wp = wp.max(norm([dx[0], dx[1], dx[2]]));
            wr = wr.max(norm([dx[3], dx[4], dx[5]]));
        }
        (wp, wr)
    };
    let ((p_common, r_common), (p_mismatch, r_mismatch)) = (coupled(false), coupled(true));
    // the closest two cables (segments p + b_i to a_i), by nested golden
    // sections on the convex squared distance
    let (mut closest, mut pair) = (f64::INFINITY, [0, 0]);
    for i in 0..6 {
        for j in i + 1..6 {
            let at = |k: usize, t: f64| add(add(p, b[k]), scale(l[k], t));
            let d = golden(&|s| golden(&|t| norm(sub(at(i, s), at(j, t)))));
            if d < closest {
                (closest, pair) = (d, [i + 1, j + 1]);
            }
        }
    }
    let pose = json!({
        "coupled": {
            "sigma_p_common": p_common, "sigma_p_mismatch": p_mismatch,
            "sigma_r_common": r_common, "sigma_r_mismatch": r_mismatch,
        },
        "position": p,
        "lengths": lengths_at(&a, &b, p, None),
        "jacobian": j,
        "sigma_p": sp, "sigma_r": sr,
        "sigma_p_xy": sp_xy, "sigma_p_z": sp_z, "sigma_r_xy": sr_xy, "sigma_r_z": sr_z,
        "spectral_p": spec_p, "spectral_r": spec_r, "inf_p": inf_p, "inf_r": inf_r,
        "det_m_sup": det_m_sup, "pi_a": pi_a, "pi_a_ratio": ratio, "clearance": clearance,
        "pair_tensions": [tau[0] + tau[1], tau[2] + tau[3], tau[4] + tau[5]],
        "tensions": tau,
        "in_sew": in_sew,
        "tension_margin": margin,
        "wrench_feasible": margin >= 0.0,
        "singularity": null,
        "min_cable_distance": closest,
        "closest_cables": pair,
        // checked separately (a maximiser need not be unique)
        "worst_errors": {"position": null, "rotation": null},
    });
    Expected { pose, j }
}

/// The minimum over [0, 1] of a convex function, by golden sections to
/// 1e-13 of the interval.
fn golden(f: &dyn Fn(f64) -> f64) -> f64 {
    let g = 0.5 * (5f64.sqrt() - 1.0);
    let (mut lo, mut hi) = (0.0, 1.0);
    while hi - lo > 1e-13 {
        let (x1, x2) = (hi - g * (hi - lo), lo + g * (hi - lo));
        if f(x1) < f(x2) {
            hi = x2;
        } else {
            lo = x1;
        }
    }
    f(0.5 * (lo + hi)).min(f(0.0)).min(f(1.0))
}

/// Numbers to REL relative to their innermost array's magnitude (or their
/// own); objects must have exactly the expected keys.
fn compare(expected: &Value, got: &Value, at: &str, worst: &mut f64) {
    match expected {
        Value::Number(n) => {
            let (e, g) = (
                n.as_f64().unwrap(),
                got.as_f64().unwrap_or_else(|| panic!("{at}: {got}")),
            );
            let err = (g - e).abs();
            *worst = worst.max(err / e.abs());
            assert!(err <= REL * e.abs(), "{at}: expected {e:e}, got {g:e}");
        }
        Value::Array(items) => {
            let g = got
                .as_array()
                .unwrap_or_else(|| panic!("{at}: expected an array, got {got}"));
            assert_eq!(g.len(), items.len(), "{at}: length");
            if items.iter().all(Value::is_number) {
                let mag = items.iter().fold(0.0_f64, |m, x| m.max(x.as_f64().unwrap().abs()));
                for (i, (x, y)) in items.iter().zip(g).enumerate() {
                    let (x, y) = (
                        x.as_f64().unwrap(),
                        y.as_f64().unwrap_or_else(|| panic!("{at}[{i}]: {y}")),
                    );
                    *worst = worst.max((y - x).abs() / mag);
                    assert!((y - x).abs() <= REL * mag, "{at}[{i}]: expected {x:e}, got {y:e}");
                }
            } else {
                for (i, (x, y)) in items.iter().zip(g).enumerate() {
                    compare(x, y, &format!("{at}[{i}]"), worst);
                }
            }
        }
        Value::Object(map) => {
            let g: &Map<String, Value> = got.as_object().unwrap_or_else(|| panic!("{at}: expected an object"));
            let mut ek: Vec<&String> = map.keys().collect();
            let mut gk: Vec<&String> = g.keys().collect();
            ek.sort();
            gk.sort();
            assert_eq!(gk, ek, "{at}: keys");
            for (k, x) in map {
                // (coupled: checked separately, against the block's scale:
                // sigma_r_common is 0 up to rounding)
                if at.is_empty() && (k == "worst_errors" || k == "coupled") {
                    continue;
                }
                compare(x, &g[k], &format!("{at}.{k}"), worst);
            }
        }
        other => assert_eq!(got, other, "{at}"),
    }
}

/// A reported worst sign vector: six signs, s_1 = +1, |rows s|_2 = sigma.
fn check_worst(got: &Value, rows: &[[f64; 6]], sigma: f64, at: &str) {
    let s: Vec<f64> = got
        .as_array()
        .unwrap_or_else(|| panic!("{at}: {got}"))
        .iter()
        .map(|x| x.as_f64().unwrap())
        .collect();
    assert!(
        s.len() == 6 && s[0] == 1.0 && s.iter().all(|x| x.abs() == 1.0),
        "{at}: {s:?}"
    );
    let v: f64 = rows
        .iter()
        .map(|r| (0..6).map(|c| r[c] * s[c]).sum::<f64>().powi(2))
        .sum::<f64>()
        .sqrt();
    assert!(
        (v - sigma).abs() <= REL * sigma,
        "{at}: |J s| = {v:e}, sigma = {sigma:e}"
    );
}

#[test]
fn general_case_matches_an_independent_computation() {
    let spec = read_json(&case("design.json"));
    // the case is what it claims: parallelograms, P at no segment's middle,
    // three different segment middles (not a midpoint design seen from
    // another reference point)
    let pts = |key: &str| -> Vec<V3> { (0..6).map(|i| v3(&spec[key][i])).collect() };
    let (a, b) = (pts("exit_points"), pts("attachment_points"));
    let mut middles = Vec::new();
    for k in 0..3 {
        let (i, j) = (2 * k, 2 * k + 1);
        assert!(
            norm(sub(sub(a[j], a[i]), sub(b[j], b[i]))) < 1e-12,
            "pair {k} is a parallelogram"
        );
        let mid = scale(add(b[i], b[j]), 0.5);
        assert!(norm(mid) > 1e-3, "pair {k}: P is not the middle of its segment");
        middles.push(mid);
    }
    assert!(norm(sub(middles[0], middles[1])) > 1e-3 && norm(sub(middles[1], middles[2])) > 1e-3);

    let out = Command::new(BIN)
        .args([
            "analyse".as_ref(),
            case("design.json").as_os_str(),
            "--points".as_ref(),
            case("points.json").as_os_str(),
        ])
        .output()
        .expect("cspr runs");
    assert_eq!(out.status.code(), Some(0), "{}", String::from_utf8_lossy(&out.stderr));
    let report: Value = serde_json::from_slice(&out.stdout).expect("a JSON report");
    assert_eq!(report["design"], spec["name"]);
    assert_eq!(report["unit"], spec["unit"]);
    let points: Vec<V3> = read_json(&case("points.json"))["points"]
        .as_array()
        .unwrap()
        .iter()
        .map(v3)
        .collect();
    let poses = report["poses"].as_array().expect("poses");
    assert_eq!(poses.len(), points.len());
    let (mut worst, mut worst_fd) = (0.0_f64, 0.0_f64);
    let mut kinds = (0, 0, 0);
    for (i, (p, got)) in points.iter().zip(poses).enumerate() {
        let e = expected_pose(&spec, *p, &mut worst_fd);
        let at = format!("poses[{i}]");
        compare(&e.pose, got, "", &mut worst);
        let jp = [e.j[0], e.j[1], e.j[2]];
        let jr = [e.j[3], e.j[4], e.j[5]];
        check_worst(
            &got["worst_errors"]["position"],
            &jp,
            e.pose["sigma_p"].as_f64().unwrap(),
            &format!("{at}.worst_errors.position"),
        );
        check_worst(
            &got["worst_errors"]["rotation"],
            &jr,
            e.pose["sigma_r"].as_f64().unwrap(),
            &format!("{at}.worst_errors.rotation"),
        );
        for (key, scale) in [
            ("sigma_p_common", "sigma_p"),
            ("sigma_p_mismatch", "sigma_p"),
            ("sigma_r_common", "sigma_r"),
            ("sigma_r_mismatch", "sigma_r"),
        ] {
            let (want, have) = (e.pose["coupled"][key].as_f64().unwrap(), num(&got["coupled"][key], key));
            let s = e.pose[scale].as_f64().unwrap();
            assert!(
                (have - want).abs() <= REL * s,
                "{at}.coupled.{key}: expected {want:e}, got {have:e}"
            );
        }
        match (
            e.pose["in_sew"].as_bool().unwrap(),
            e.pose["wrench_feasible"].as_bool().unwrap(),
        ) {
            (false, _) => kinds.0 += 1,
            (true, false) => kinds.1 += 1,
            (true, true) => kinds.2 += 1,
        }
    }
    eprintln!(
        "general-m: {} poses, largest relative difference {worst:e}; finite differences within {worst_fd:e} of -M^T",
        points.len()
    );
    assert!(
        kinds.0 > 0 && kinds.1 > 0 && kinds.2 > 0,
        "the poses cover slack, taut-but-infeasible and feasible poses: {kinds:?}"
    );
}
